# Copyright 2026 Chariot contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.


"""
The joint-board CAN protocol: frames of the DBC file, board IDs and checksums.

:class:`Protocol` loads ``config/chariot3_can.dbc`` with cantools and packs / unpacks the raw
signals of the three frames (IDs of board 0 in the DBC; board ``b`` adds ``b``):

- ``BOARD_CMD`` (host -> board, every cycle): three raw torques, enable bits, clear-faults,
  4-bit rolling counter, checksum
- ``BOARD_FB`` (board -> host, answering each valid command): three 16-bit wrapping encoder
  counts, status bits, the counter echoed, checksum
- ``BOARD_HB`` (board -> host, every heartbeat period): state, faults, rejected frames, alive

Physical scaling is not here but in :mod:`chariot_hw.codec`.  Decoding never raises on bad
input: a frame of the wrong length or with a bad checksum decodes to ``None``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can
import cantools

from chariot_hw.codec import checksum
from chariot_model.resources import share_file

DBC_FILE = 'config/chariot3_can.dbc'
ID_SPAN = 0x80                   # board IDs 0..127 per frame kind


def _raw_signals(message: Any, data: bytes | bytearray) -> dict[str, int]:
    """Decode a frame's raw (unscaled, integer) signals with cantools."""
    signals = message.decode(bytes(data), scaling=False, decode_choices=False)
    return {name: int(value) for name, value in signals.items()}


@dataclass(frozen=True)
class Command:
    """Raw content of a BOARD_CMD frame."""

    torques: tuple[int, int, int]    # raw, +-32767
    enable: int                      # bit i: channel i enabled
    clear_faults: bool
    counter: int


@dataclass(frozen=True)
class Feedback:
    """Raw content of a BOARD_FB frame."""

    counts: tuple[int, int, int]     # 16-bit wrapping encoder counts
    enabled: bool
    watchdog_tripped: bool
    driver_fault: bool
    encoder_fault: bool
    counter_echo: int

    @property
    def faulted(self) -> bool:
        """Tell whether any fault bit is set."""
        return self.watchdog_tripped or self.driver_fault or self.encoder_fault


@dataclass(frozen=True)
class Heartbeat:
    """Raw content of a BOARD_HB frame."""

    state: int                       # 0 boot, 1 ready, 2 enabled, 3 fault
    faults: int
    rejected: int
    alive: int


class Protocol:
    """Frames of the DBC file for boards with IDs in ``0..ID_SPAN - 1``."""

    def __init__(self, dbc_file: str | Path = '') -> None:
        """Load the DBC file (default: the installed ``config/chariot3_can.dbc``)."""
        path = Path(dbc_file) if dbc_file else share_file(DBC_FILE)
        db = cantools.database.load_file(str(path))
        if not isinstance(db, cantools.database.can.Database):
            raise ValueError(f'{path} is not a CAN database (DBC)')
        self.db = db
        self._cmd = self.db.get_message_by_name('BOARD_CMD')
        self._fb = self.db.get_message_by_name('BOARD_FB')
        self._hb = self.db.get_message_by_name('BOARD_HB')
        self.path = path

    # -- IDs -------------------------------------------------------------------------------

    def command_id(self, board_id: int) -> int:
        """Arbitration ID of the command frame of ``board_id``."""
        return self._cmd.frame_id + board_id

    def feedback_id(self, board_id: int) -> int:
        """Arbitration ID of the feedback frame of ``board_id``."""
        return self._fb.frame_id + board_id

    def heartbeat_id(self, board_id: int) -> int:
        """Arbitration ID of the heartbeat frame of ``board_id``."""
        return self._hb.frame_id + board_id

    def classify(self, arbitration_id: int) -> tuple[str, int] | None:
        """Return ``('cmd' | 'fb' | 'hb', board_id)`` for a protocol ID, else None."""
        for kind, base in (('cmd', self._cmd.frame_id), ('fb', self._fb.frame_id),
                           ('hb', self._hb.frame_id)):
            if base <= arbitration_id < base + ID_SPAN:
                return kind, arbitration_id - base
        return None

    @property
    def lengths(self) -> dict[str, int]:
        """Return the data length of each frame kind."""
        return {'cmd': self._cmd.length, 'fb': self._fb.length, 'hb': self._hb.length}

    # -- frames ----------------------------------------------------------------------------

    @staticmethod
    def _seal(frame_id: int, data: bytes) -> bytes:
        payload = bytearray(data)
        payload[-1] = checksum(frame_id, payload[:-1])
        return bytes(payload)

    @staticmethod
    def _intact(frame_id: int, data: bytes | bytearray, length: int) -> bool:
        return len(data) == length and data[-1] == checksum(frame_id, data[:-1])

    def encode_command(self, board_id: int, cmd: Command) -> can.Message:
        """Build the command frame of ``board_id``."""
        frame_id = self.command_id(board_id)
        data = self._cmd.encode({
            'Torque0': cmd.torques[0], 'Torque1': cmd.torques[1], 'Torque2': cmd.torques[2],
            'Enable': cmd.enable, 'ClearFaults': int(cmd.clear_faults),
            'Counter': cmd.counter, 'Checksum': 0}, scaling=False)
        return can.Message(arbitration_id=frame_id, data=self._seal(frame_id, data),
                           is_extended_id=False)

    def decode_command(self, msg: can.Message) -> Command | None:
        """Parse a command frame; None if malformed."""
        if not self._intact(msg.arbitration_id, msg.data, self._cmd.length):
            return None
        s = _raw_signals(self._cmd, msg.data)
        return Command(torques=(int(s['Torque0']), int(s['Torque1']), int(s['Torque2'])),
                       enable=int(s['Enable']), clear_faults=bool(s['ClearFaults']),
                       counter=int(s['Counter']))

    def encode_feedback(self, board_id: int, fb: Feedback) -> can.Message:
        """Build the feedback frame of ``board_id``."""
        frame_id = self.feedback_id(board_id)
        data = self._fb.encode({
            'Encoder0': fb.counts[0], 'Encoder1': fb.counts[1], 'Encoder2': fb.counts[2],
            'Enabled': int(fb.enabled), 'WatchdogTripped': int(fb.watchdog_tripped),
            'DriverFault': int(fb.driver_fault), 'EncoderFault': int(fb.encoder_fault),
            'CounterEcho': fb.counter_echo, 'Checksum': 0}, scaling=False)
        return can.Message(arbitration_id=frame_id, data=self._seal(frame_id, data),
                           is_extended_id=False)

    def decode_feedback(self, msg: can.Message) -> Feedback | None:
        """Parse a feedback frame; None if malformed."""
        if not self._intact(msg.arbitration_id, msg.data, self._fb.length):
            return None
        s = _raw_signals(self._fb, msg.data)
        return Feedback(counts=(int(s['Encoder0']), int(s['Encoder1']), int(s['Encoder2'])),
                        enabled=bool(s['Enabled']), watchdog_tripped=bool(s['WatchdogTripped']),
                        driver_fault=bool(s['DriverFault']),
                        encoder_fault=bool(s['EncoderFault']),
                        counter_echo=int(s['CounterEcho']))

    def encode_heartbeat(self, board_id: int, hb: Heartbeat) -> can.Message:
        """Build the heartbeat frame of ``board_id``."""
        data = self._hb.encode({'State': hb.state, 'Faults': hb.faults & 0xFF,
                                'RejectedFrames': min(hb.rejected, 0xFF),
                                'Alive': hb.alive & 0xFF}, scaling=False)
        return can.Message(arbitration_id=self.heartbeat_id(board_id), data=data,
                           is_extended_id=False)

    def decode_heartbeat(self, msg: can.Message) -> Heartbeat | None:
        """Parse a heartbeat frame; None if malformed."""
        if len(msg.data) != self._hb.length:
            return None
        s = _raw_signals(self._hb, msg.data)
        if int(s['State']) > 3:
            return None
        return Heartbeat(state=int(s['State']), faults=int(s['Faults']),
                         rejected=int(s['RejectedFrames']), alive=int(s['Alive']))
