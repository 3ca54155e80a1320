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
- ``BOARD_CFG`` (host -> board, per channel at every activation and reset): what the board
  does on its own watchdog (zero torque, damping, hold) and its gains for it, checksum

Physical scaling is not here but in :mod:`chariot_hw.codec`.  Decoding never raises on bad
input: a frame of the wrong length or with a bad checksum decodes to ``None``.

The frames are packed by layouts compiled from the loaded DBC messages once
(:mod:`chariot_hw.layout`), bit-identical to cantools' strict raw encoding and with its range
rejections (test/test_hw_layout.py), at a fraction of its per-call cost.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import can
import cantools

from chariot_hw.codec import checksum
from chariot_hw.layout import FrameLayout
from chariot_model.resources import share_file

DBC_FILE = 'config/chariot3_can.dbc'
ID_SPAN = 0x80                   # board IDs 0..127 per frame kind
# The signals of each frame in the order the code packs them (must be the DBC's, all of them).
CMD_SIGNALS = ('Torque0', 'Torque1', 'Torque2', 'Enable', 'ClearFaults', 'Counter', 'Checksum')
FB_SIGNALS = ('Encoder0', 'Encoder1', 'Encoder2', 'Enabled', 'WatchdogTripped', 'DriverFault',
              'EncoderFault', 'CounterEcho', 'Checksum')
HB_SIGNALS = ('State', 'Faults', 'RejectedFrames', 'Alive')
CFG_SIGNALS = ('WatchdogMode', 'Channel', 'HoldKp', 'HoldKd', 'TorqueLimit', 'Checksum')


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

    @staticmethod
    def raw_faulted(raw: tuple[int, ...]) -> bool:
        """Tell whether any fault bit is set in raw signals in ``FB_SIGNALS`` order."""
        return bool(raw[4] or raw[5] or raw[6])

    @classmethod
    def from_raw(cls, raw: tuple[int, ...]) -> Feedback:
        """Build the feedback from its raw signals in ``FB_SIGNALS`` order."""
        c0, c1, c2, enabled, watchdog, driver, encoder, echo, _ = raw
        return cls(counts=(c0, c1, c2), enabled=bool(enabled), watchdog_tripped=bool(watchdog),
                   driver_fault=bool(driver), encoder_fault=bool(encoder), counter_echo=echo)


@dataclass(frozen=True)
class BoardConfig:
    """Raw content of a BOARD_CFG frame: one channel's watchdog behaviour."""

    mode: int                        # 0 zero torque, 1 damping, 2 hold
    channel: int
    kp: int                          # 2^-14 torque LSB per count
    kd: int                          # 2^-20 torque LSB per count/s
    torque_limit: int                # torque LSB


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
        self._cfg = self.db.get_message_by_name('BOARD_CFG')
        self.layouts = {'cmd': FrameLayout.from_message(self._cmd, CMD_SIGNALS),
                        'fb': FrameLayout.from_message(self._fb, FB_SIGNALS),
                        'hb': FrameLayout.from_message(self._hb, HB_SIGNALS),
                        'cfg': FrameLayout.from_message(self._cfg, CFG_SIGNALS)}
        self._cmd_layout = self.layouts['cmd']
        self._fb_layout = self.layouts['fb']
        self._hb_layout = self.layouts['hb']
        self._fb_length = self._fb.length
        self._cmd_pack = self._cmd_layout.pack       # the cycle's: no length checks
        self._fb_unpack = self._fb_layout.unpack
        for kind in ('cmd', 'fb', 'cfg'):
            layout = self.layouts[kind]
            last = layout.signals[-1]
            if last.name != 'Checksum' or (last.shift, last.length) != (8 * layout.length - 8, 8):
                raise ValueError(f'{path}: the {kind} frame must end in its 8-bit Checksum '
                                 'signal (the last byte)')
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

    def config_id(self, board_id: int) -> int:
        """Arbitration ID of the configuration frame of ``board_id``."""
        return self._cfg.frame_id + board_id

    def classify(self, arbitration_id: int) -> tuple[str, int] | None:
        """Return ``('cmd' | 'fb' | 'hb' | 'cfg', board_id)`` for a protocol ID, else None."""
        for kind, base in (('cmd', self._cmd.frame_id), ('fb', self._fb.frame_id),
                           ('hb', self._hb.frame_id), ('cfg', self._cfg.frame_id)):
            if base <= arbitration_id < base + ID_SPAN:
                return kind, arbitration_id - base
        return None

    @property
    def lengths(self) -> dict[str, int]:
        """Return the data length of each frame kind."""
        return {'cmd': self._cmd.length, 'fb': self._fb.length, 'hb': self._hb.length,
                'cfg': self._cfg.length}

    # -- frames ----------------------------------------------------------------------------

    @staticmethod
    def _seal(frame_id: int, data: bytes) -> bytearray:
        # a bytearray: can.Message keeps it as its data (any other type is copied into one)
        payload = bytearray(data)
        payload[-1] = checksum(frame_id, data[:-1])
        return payload

    @staticmethod
    def _intact(frame_id: int, data: bytes | bytearray, length: int) -> bool:
        return len(data) == length and data[-1] == checksum(frame_id, data[:-1])

    def encode_command(self, board_id: int, cmd: Command) -> can.Message:
        """Build the command frame of ``board_id``."""
        return self.command_frame(self.command_id(board_id), cmd.torques[0], cmd.torques[1],
                                  cmd.torques[2], cmd.enable, int(cmd.clear_faults),
                                  cmd.counter)

    def command_frame(self, frame_id: int, t0: int, t1: int, t2: int, enable: int, clear: int,
                      counter: int) -> can.Message:
        """
        Build a command frame from its raw values (the control cycle's path: no Command).

        ``frame_id`` is :meth:`command_id` of the board; ``clear`` is 0 or 1.
        """
        data = self._cmd_pack((t0, t1, t2, enable, clear, counter, 0))
        payload = bytearray(data)      # _seal(frame_id, data), without the call and the slice:
        payload[-1] = checksum(frame_id, data)     # the checksum byte is packed as 0
        return can.Message(arbitration_id=frame_id, data=payload, is_extended_id=False)

    def decode_command(self, msg: can.Message) -> Command | None:
        """Parse a command frame; None if malformed."""
        if not self._intact(msg.arbitration_id, msg.data, self._cmd.length):
            return None
        t0, t1, t2, enable, clear, counter, _ = self._cmd_layout.decode(msg.data)
        return Command(torques=(t0, t1, t2), enable=enable, clear_faults=bool(clear),
                       counter=counter)

    def encode_feedback(self, board_id: int, fb: Feedback) -> can.Message:
        """Build the feedback frame of ``board_id``."""
        frame_id = self.feedback_id(board_id)
        data = self._fb_layout.encode((
            fb.counts[0], fb.counts[1], fb.counts[2], int(fb.enabled), int(fb.watchdog_tripped),
            int(fb.driver_fault), int(fb.encoder_fault), fb.counter_echo, 0))
        return can.Message(arbitration_id=frame_id, data=self._seal(frame_id, data),
                           is_extended_id=False)

    def decode_feedback(self, msg: can.Message) -> Feedback | None:
        """Parse a feedback frame; None if malformed."""
        raw = self.feedback_raw(msg)
        return None if raw is None else Feedback.from_raw(raw)

    def feedback_raw(self, msg: can.Message) -> tuple[int, ...] | None:
        """Parse a feedback frame into its raw signals, ``FB_SIGNALS`` order; None if malformed."""
        data = msg.data                # _intact(msg.arbitration_id, data, length), inlined
        if len(data) != self._fb_length or data[-1] != checksum(msg.arbitration_id, data[:-1]):
            return None
        return self._fb_unpack(data)   # the layout's decode, its length checked here

    def encode_config(self, board_id: int, cfg: BoardConfig) -> can.Message:
        """Build the configuration frame of ``board_id`` (values out of range raise)."""
        frame_id = self.config_id(board_id)
        data = self.layouts['cfg'].encode((cfg.mode, cfg.channel, cfg.kp, cfg.kd,
                                           cfg.torque_limit, 0))
        return can.Message(arbitration_id=frame_id, data=self._seal(frame_id, data),
                           is_extended_id=False)

    def decode_config(self, msg: can.Message) -> BoardConfig | None:
        """Parse a configuration frame; None if malformed (length, checksum, mode)."""
        if not self._intact(msg.arbitration_id, msg.data, self._cfg.length):
            return None
        mode, channel, kp, kd, limit, _ = self.layouts['cfg'].decode(msg.data)
        if mode > 2 or channel > 2 or limit > 32767:
            return None
        return BoardConfig(mode=mode, channel=channel, kp=kp, kd=kd, torque_limit=limit)

    def encode_heartbeat(self, board_id: int, hb: Heartbeat) -> can.Message:
        """Build the heartbeat frame of ``board_id``."""
        data = self._hb_layout.encode((hb.state, hb.faults & 0xFF, min(hb.rejected, 0xFF),
                                       hb.alive & 0xFF))
        return can.Message(arbitration_id=self.heartbeat_id(board_id), data=data,
                           is_extended_id=False)

    def decode_heartbeat(self, msg: can.Message) -> Heartbeat | None:
        """Parse a heartbeat frame; None if malformed."""
        if len(msg.data) != self._hb.length:
            return None
        state, faults, rejected, alive = self._hb_layout.decode(msg.data)
        if state > 3:
            return None
        return Heartbeat(state=state, faults=faults, rejected=rejected, alive=alive)
