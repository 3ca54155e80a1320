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
Fault injection into the emulated boards and the IMU from text commands (ROS-free).

The commands of ``chariot-hil``'s ``/sim/inject_fault`` topic (docs/hardware.md, "Fault
injection"), parsed by :func:`parse_injection`; the board ones applied by :func:`inject` to a
:class:`chariot_hw.emulator.BoardEmulator` (under its lock):

``silent <board>``, ``frozen <board>``, ``encoder_jump <board> <joint>``,
``encoder_fault <board>``, ``driver_fault <board>``, ``drop <board> <fraction 0..1>``,
``checksum <board>``, ``bus_off``, ``clear <board>``, ``clear all``; ``<board>`` a name of
``board_names``, ``<joint>`` ``yaw``, ``hip`` or ``knee`` (on the wheel board channel 0 and 1:
``yaw`` / ``left`` and ``hip`` / ``right``).

The IMU ones (issue 19's faults of wheel mode) applied by :meth:`ImuFault.apply` to the
robot's own IMU, in chariot-hil and in the sim node alike (the sim node has no boards: it
parses with ``boards=None`` and ignores the board commands): ``imu silent`` (the robot's
``imu/data`` stops), ``imu nan`` (its samples carry NaN), ``clear imu`` and ``clear all``
(``imu/data`` as before).  A malformed command raises :class:`InjectionError` saying why; the
caller logs it and ignores the command.  May import: :mod:`chariot_hw.emulator`,
:mod:`chariot_hw.faults`, :mod:`chariot_model.imu`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
import math

import can

from chariot_hw.emulator import BoardEmulator
from chariot_hw.faults import CAN_ERR_BUSOFF
from chariot_model.imu import ImuSample

BOARD_KINDS = ('silent', 'frozen', 'encoder_jump', 'encoder_fault', 'driver_fault', 'drop',
               'checksum')
KINDS = BOARD_KINDS + ('bus_off', 'clear', 'imu')
IMU = 'imu'                      # ``imu <fault>``, ``clear imu``
IMU_FAULTS = ('silent', 'nan')
JOINTS = {'yaw': 0, 'hip': 1, 'knee': 2, 'left': 0, 'right': 1}
JUMP_COUNTS = 20000              # an encoder jump: 0.3 rad of a hip or knee within a cycle


class InjectionError(ValueError):
    """A malformed fault-injection command (the message says why)."""


@dataclass(frozen=True)
class Injection:
    """One parsed command: its kind, board ('all' for ``clear all``), channel, fraction."""

    kind: str
    board: str = ''                  # 'imu' for ``clear imu``
    channel: int = -1
    fraction: float = 0.0
    imu: str = ''                    # ``imu <fault>``: one of IMU_FAULTS

    @property
    def on_imu(self) -> bool:
        """Tell whether the command acts on the IMU (``imu ...``, ``clear imu|all``)."""
        return self.kind == IMU or (self.kind == 'clear' and self.board in (IMU, 'all'))

    @property
    def on_boards(self) -> bool:
        """Tell whether the command acts on the boards (all but ``imu ...``, ``clear imu``)."""
        return self.kind != IMU and not (self.kind == 'clear' and self.board == IMU)

    def __str__(self) -> str:
        """Return the command as it is spelt."""
        if self.kind == IMU:
            return f'{IMU} {self.imu}'
        words = [self.kind] + ([self.board] if self.board else [])
        if self.kind == 'encoder_jump':
            words.append(('yaw', 'hip', 'knee')[self.channel])
        if self.kind == 'drop':
            words.append(f'{self.fraction:g}')
        return ' '.join(words)


def parse_injection(text: str, boards: Sequence[tuple[str, int]] | None) -> Injection:
    """
    Parse one command; ``boards`` are (name, channel count) of ``board_names``.

    ``boards`` None: no boards are known (the sim node), a board command is checked for its
    form only (any board name, the joints of a leg board).  Raises :class:`InjectionError`
    for an unknown kind, board, joint or IMU fault, a missing or extra word or a fraction
    that is not a number in 0..1.
    """
    words = text.split()
    if not words:
        raise InjectionError('empty fault command')
    kind, args = words[0], words[1:]
    if kind not in KINDS:
        raise InjectionError(f'unknown fault {kind!r} (one of {", ".join(KINDS)})')
    if kind == 'bus_off':
        if args:
            raise InjectionError('bus_off takes no argument')
        return Injection(kind)
    want = {'encoder_jump': 2, 'drop': 2}.get(kind, 1)
    if len(args) != want:
        raise InjectionError(f'{kind} takes {want} argument(s), got {len(args)}')
    board = args[0]
    if kind == IMU:
        if board not in IMU_FAULTS:
            raise InjectionError(f'unknown IMU fault {board!r} (one of {", ".join(IMU_FAULTS)})')
        return Injection(kind, imu=board)
    if kind == 'clear' and board in ('all', IMU):
        return Injection(kind, board)
    if board in ('all', IMU):
        raise InjectionError(f'{kind} takes a board, not {board!r}')
    channels = dict(boards) if boards is not None else {board: 3}
    if board not in channels:
        raise InjectionError(f'unknown board {board!r} (one of {", ".join(channels)})')
    if kind == 'encoder_jump':
        channel = JOINTS.get(args[1], -1)
        if not 0 <= channel < channels[board]:
            raise InjectionError(f'board {board} has no joint {args[1]!r}')
        return Injection(kind, board, channel=channel)
    if kind == 'drop':
        try:
            fraction = float(args[1])
        except ValueError:
            raise InjectionError(f'drop fraction {args[1]!r} is not a number') from None
        if not (math.isfinite(fraction) and 0.0 <= fraction <= 1.0):
            raise InjectionError(f'drop fraction {args[1]} is not within 0..1')
        return Injection(kind, board, fraction=fraction)
    return Injection(kind, board)


def board_channels(emulator: BoardEmulator) -> list[tuple[str, int]]:
    """Return (name, channel count) of the emulator's boards (:func:`parse_injection`'s)."""
    return [(name, len(board.spec.joints)) for name, board in emulator.boards.items()]


def inject(emulator: BoardEmulator, injection: Injection) -> None:
    """
    Apply a parsed command to the emulated boards (the caller holds the emulator's lock).

    An IMU command (``imu ...``, ``clear imu``) leaves the boards as they are
    (:class:`ImuFault` applies it); ``clear all`` clears every board.
    """
    if not injection.on_boards:
        return
    kind = injection.kind
    if kind == 'bus_off':
        emulator.send_error(can.Message(arbitration_id=CAN_ERR_BUSOFF, is_error_frame=True,
                                        is_extended_id=False, dlc=8))
        return
    if kind == 'clear':
        names = list(emulator.boards) if injection.board == 'all' else [injection.board]
        for name in names:
            clear(emulator, name)
        return
    board = emulator.boards[injection.board]
    if kind == 'silent':
        board.silent = True
    elif kind == 'frozen':
        board.frozen = True
    elif kind == 'encoder_jump':
        board.count_offset[injection.channel] += JUMP_COUNTS
        board.injected_offset[injection.channel] += JUMP_COUNTS
    elif kind == 'encoder_fault':
        board.encoder_fault = True
    elif kind == 'driver_fault':
        board.driver_fault = True
    elif kind == 'drop':
        board.drop = injection.fraction
    elif kind == 'checksum':
        board.bad_checksum = True


def clear(emulator: BoardEmulator, name: str) -> None:
    """Take every injected fault off board ``name`` (an encoder jump jumps back)."""
    board = emulator.boards[name]
    board.silent = board.frozen = board.encoder_fault = board.driver_fault = False
    board.bad_checksum = False
    board.frozen_frame = None
    board.drop = 0.0
    for c, offset in enumerate(board.injected_offset):
        board.count_offset[c] -= offset
    board.injected_offset = [0, 0, 0]


def inject_text(emulator: BoardEmulator, text: str) -> Injection:
    """Parse and apply one command under the emulator's lock; raise InjectionError if bad."""
    injection = parse_injection(text, board_channels(emulator))
    with emulator.lock:
        inject(emulator, injection)
    return injection


class ImuFault:
    """
    The injected fault of the robot's own IMU: its samples as ``imu/data`` gets them.

    Its owner (chariot-hil's and the sim node's IMU output) passes every released sample
    through :meth:`filter`; :meth:`apply` takes a parsed command from any thread (one
    attribute is set).
    """

    def __init__(self) -> None:
        """Start healthy (no fault)."""
        self.fault = ''            # '' or one of IMU_FAULTS
        self.dropped = 0           # samples withheld (``imu silent``)
        self.corrupted = 0         # samples given NaN (``imu nan``)

    def apply(self, injection: Injection) -> bool:
        """Apply ``injection`` if it acts on the IMU; tell whether it did."""
        if not injection.on_imu:
            return False
        self.fault = injection.imu if injection.kind == IMU else ''
        return True

    def filter(self, samples: list[ImuSample]) -> list[ImuSample]:
        """Return what the IMU gives of ``samples``: none (silent), NaN ones, or themselves."""
        fault = self.fault
        if not fault or not samples:
            return samples
        if fault == 'silent':
            self.dropped += len(samples)
            return []
        self.corrupted += len(samples)
        return [nan_sample(s) for s in samples]


def nan_sample(sample: ImuSample) -> ImuSample:
    """Return ``sample`` with NaN orientation, angular velocity and acceleration (its stamp)."""
    nan = math.nan
    return replace(sample, orientation=(nan, nan, nan, nan), angular_velocity=(nan, nan, nan),
                   linear_acceleration=(nan, nan, nan))
