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
The shared memory between the bridge node and its control process (ROS-free).

One :class:`multiprocessing.shared_memory.SharedMemory` holds three blocks with a fixed
``struct`` layout, each with a single writer:

- the inputs (node -> control process): the validated foot targets (with their cached IK),
  the wheel command, the intake's last issue and second-source fault, and the locomotion
  mode the gait node asks for (``locomotion_mode``);
- the snapshot (control process -> node): what :class:`chariot_hw.snapshot.Snapshot` holds
  (with wheel mode's :class:`chariot_model.wheel_driver.RobotReport`), plus the loop's
  cadence (:class:`chariot_hw.loop.LoopStats`);
- the IMU (node -> control process): the newest accepted ``imu/data`` sample with its receive
  time (:class:`chariot_hw.imu_intake.ImuInput`) and the IMU intake's second-source fault.

Each block is a sequence lock (:class:`SeqBlock`): the writer stores a begin counter, the
payload, its CRC-32 and an end counter; the reader loads the end counter, copies the payload,
then the CRC and the begin counter, and accepts the copy only if both counters agree and the
CRC matches.  A read that overlaps a write is therefore retried (or reported as None), never
half old and half new, even where the CPU reorders stores; the counter tells the reader
whether anything new was written.  Nothing is pickled on this path.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing import shared_memory
import struct
from typing import Any, cast
import zlib

from chariot_hw.boards import BoardState
from chariot_hw.config import HwConfig
from chariot_hw.counters import COUNTER_NAMES
from chariot_hw.imu_intake import ImuInput
from chariot_hw.intake import TargetSet, WheelCommand
from chariot_hw.loop import LoopStats
from chariot_hw.protocol import FB_SIGNALS
from chariot_hw.safe_state import SafeKind
from chariot_hw.snapshot import Mode, Snapshot
from chariot_model.feet import FootTarget
from chariot_model.imu import Cov9, ImuSample
from chariot_model.kinematics import IKResult
from chariot_model.modes import Phase
from chariot_model.wheel_driver import RobotReport
from chariot_model.wheels import WheelOdometryState

READ_RETRIES = 100                # a read overlapping writes this often gives up (None)
ISSUE_BYTES = 1024                # text capacities [bytes of UTF-8], longer texts cut
REASON_BYTES = 2048
BUS_STATE_BYTES = 64
BOARD_FAULT_BYTES = 256
LEG_VALUES = 16                   # per leg in the inputs: target (6), IK (7), IK point (3)
IMU_VALUES = 39                   # received, stamp, orientation (4), rates (3), accel (3), 3 x 9
IMU_FAULT_BYTES = 256             # the IMU's source fault (short: the block is read each cycle)
LOCOMOTION_BYTES = 16             # the locomotion mode asked for (``leg_wheel`` / ``wheel``)
MODE_TEXT_BYTES = 512             # wheel mode's latched fault and note
_COUNTER = struct.Struct('<Q')
_CRC = struct.Struct('<I')
_MODES = tuple(Mode)
_KINDS = tuple(SafeKind)
_PHASES = tuple(Phase)


def _text(capacity: int) -> str:
    """Struct format of a text field: a length and ``capacity`` bytes."""
    return f'H{capacity}s'


def encode_text(text: str, capacity: int) -> tuple[int, bytes]:
    """Return (length, UTF-8 bytes) of ``text``, cut to ``capacity`` bytes on a character."""
    data = text.encode('utf-8')
    if len(data) > capacity:
        data = data[:capacity].decode('utf-8', errors='ignore').encode('utf-8')
    return len(data), data


def decode_text(length: int, data: bytes) -> str:
    """Return the text of a field written by :func:`encode_text`."""
    return data[:length].decode('utf-8')


class SeqBlock:
    """
    One single-writer block of a shared buffer, guarded by a sequence lock and a CRC.

    Layout at ``offset``: begin counter (u64), payload, CRC-32 of the payload (u32, padded to
    8 bytes), end counter (u64).  Counter 0 means never written.
    """

    def __init__(self, buf: memoryview, offset: int, payload: struct.Struct) -> None:
        """Use ``buf`` from ``offset`` for ``payload`` (see :meth:`size_of`)."""
        self._buf = buf
        self._payload = payload
        self._begin = offset
        self._data = offset + _COUNTER.size
        self._crc = self._data + payload.size
        self._end = self._crc + 8
        self._written = self.version()

    @staticmethod
    def size_of(payload: struct.Struct) -> int:
        """Return the bytes a block of ``payload`` takes (a multiple of 8)."""
        return (2 * _COUNTER.size + 8 + payload.size + 7) // 8 * 8

    def version(self) -> int:
        """Return the end counter: how many writes completed (cheap; 0: none yet)."""
        value: int = _COUNTER.unpack_from(self._buf, self._end)[0]
        return value

    def write(self, values: Sequence[Any]) -> int:
        """Write one payload (the single writer's call); return its sequence number."""
        data = self._payload.pack(*values)
        seq = self._written + 1
        buf = self._buf
        _COUNTER.pack_into(buf, self._begin, seq)
        buf[self._data:self._crc] = data
        _CRC.pack_into(buf, self._crc, zlib.crc32(data))
        _COUNTER.pack_into(buf, self._end, seq)
        self._written = seq
        return seq

    def read(self) -> tuple[int, tuple[Any, ...]] | None:
        """
        Return (sequence number, payload values) of a complete write.

        None if nothing was written yet, or if every one of :data:`READ_RETRIES` attempts
        overlapped a write.
        """
        buf = self._buf
        for _ in range(READ_RETRIES):
            end = _COUNTER.unpack_from(buf, self._end)[0]
            if end == 0:
                return None
            data = bytes(buf[self._data:self._crc])
            crc = _CRC.unpack_from(buf, self._crc)[0]
            begin = _COUNTER.unpack_from(buf, self._begin)[0]
            if begin == end and zlib.crc32(data) == crc:
                return end, self._payload.unpack(data)
        return None


@dataclass(frozen=True)
class Inputs:
    """What the node hands the control process (:class:`chariot_hw.intake.Intake` state)."""

    targets: TargetSet | None
    wheels: WheelCommand | None
    issue: str
    source_fault: str
    locomotion: str = ''          # the mode locomotion_mode asks for ('' : none yet)


@dataclass(frozen=True)
class Shape:
    """The sizes the layout depends on, the same on both sides (from the configuration)."""

    legs: int
    names: tuple[str, ...]                          # joint names, controller order
    board_names: tuple[tuple[str, int], ...]        # (name, board_id), configuration order
    heartbeat_period: float

    @classmethod
    def of(cls, config: HwConfig, legs: int) -> Shape:
        """Return the shape of a bridge of ``config`` with ``legs`` legs."""
        return cls(legs, tuple(j for spec in config.boards for j in spec.joints),
                   tuple((spec.name, spec.board_id) for spec in config.boards),
                   config.heartbeat_period)

    def inputs_struct(self) -> struct.Struct:
        """Layout of the inputs (see :meth:`Exchange.write_inputs`)."""
        # target position + velocity; IK q, reachable, point; the IK point (TargetSet.points)
        leg = 'dddddd' + 'ddd?ddd' + 'ddd'
        return struct.Struct('<?d' + leg * self.legs + '?ddd' + _text(ISSUE_BYTES) * 2
                             + _text(LOCOMOTION_BYTES))

    def snapshot_struct(self) -> struct.Struct:
        """Layout of the snapshot and the loop's cadence (see :meth:`Exchange.write_snapshot`)."""
        joints = len(self.names)
        board = 'qqddqq?q' + _text(BOARD_FAULT_BYTES) + '?' + 'q' * len(FB_SIGNALS)
        return struct.Struct(
            '<dBb?' + _text(REASON_BYTES) + _text(BUS_STATE_BYTES) + 'd' * (3 * joints)
            + 'ddddd??' + board * len(self.board_names) + 'q' * len(COUNTER_NAMES)
            + 'qqdd?' + 'b' + _text(MODE_TEXT_BYTES) + 'd???d?' + _text(MODE_TEXT_BYTES))

    @staticmethod
    def imu_struct() -> struct.Struct:
        """Layout of the IMU block (see :meth:`Exchange.write_imu`)."""
        return struct.Struct('<?' + 'd' * IMU_VALUES + _text(IMU_FAULT_BYTES))


class Exchange:
    """The two blocks of one bridge in a shared memory segment (see the module docstring)."""

    def __init__(self, memory: shared_memory.SharedMemory, shape: Shape, owner: bool) -> None:
        """Lay the blocks over ``memory`` (``owner``: this side unlinks it on close)."""
        self.memory = memory
        self.shape = shape
        self._owner = owner
        buf = memory.buf
        assert buf is not None
        inputs, snapshot = shape.inputs_struct(), shape.snapshot_struct()
        self.inputs = SeqBlock(buf, 0, inputs)
        self.snapshot = SeqBlock(buf, SeqBlock.size_of(inputs), snapshot)
        self.imu = SeqBlock(buf, SeqBlock.size_of(inputs) + SeqBlock.size_of(snapshot),
                            shape.imu_struct())
        self._no_raw = (0,) * len(FB_SIGNALS)

    @staticmethod
    def size(shape: Shape) -> int:
        """Return the bytes the segment needs."""
        return (SeqBlock.size_of(shape.inputs_struct()) + SeqBlock.size_of(shape.snapshot_struct())
                + SeqBlock.size_of(shape.imu_struct()))

    @classmethod
    def create(cls, shape: Shape) -> Exchange:
        """Create a new zeroed segment (the node's side, which unlinks it on close)."""
        memory = shared_memory.SharedMemory(create=True, size=cls.size(shape))
        assert memory.buf is not None
        memory.buf[:] = bytes(len(memory.buf))
        return cls(memory, shape, owner=True)

    @classmethod
    def attach(cls, name: str, shape: Shape) -> Exchange:
        """Open the segment ``name`` made by :meth:`create` (the control process's side)."""
        return cls(shared_memory.SharedMemory(name=name), shape, owner=False)

    @property
    def name(self) -> str:
        """Name of the segment (to attach to it)."""
        return self.memory.name

    def close(self) -> None:
        """Unmap the segment; the creator also removes it."""
        self.inputs = self.snapshot = self.imu = None  # type: ignore[assignment]  # the views
        self.memory.close()
        if self._owner:
            self.memory.unlink()

    # -- inputs: node -> control process ---------------------------------------------------

    def write_inputs(self, inputs: Inputs) -> int:
        """Write the node's inputs; return their sequence number."""
        values: list[Any] = []
        targets = inputs.targets
        values += [targets is not None, targets.t if targets is not None else 0.0]
        for i in range(self.shape.legs):
            if targets is None:
                values += [0.0] * 9 + [False] + [0.0] * 6
                continue
            leg, ik = targets.legs[i], targets.ik[i]
            values += [leg.x, leg.y, leg.z, leg.vx, leg.vy, leg.vz, *ik.q, ik.reachable,
                       *ik.target, *targets.points[i]]
        wheels = inputs.wheels
        values += ([True, wheels.t, wheels.v, wheels.omega] if wheels is not None
                   else [False, 0.0, 0.0, 0.0])
        values += [*encode_text(inputs.issue, ISSUE_BYTES),
                   *encode_text(inputs.source_fault, ISSUE_BYTES),
                   *encode_text(inputs.locomotion, LOCOMOTION_BYTES)]
        return self.inputs.write(values)

    def read_inputs(self) -> tuple[int, Inputs] | None:
        """Return (sequence number, inputs) of the last complete write (None: none)."""
        got = self.inputs.read()
        if got is None:
            return None
        seq, v = got
        targets = None
        if v[0]:
            legs, iks, points = [], [], []
            for i in range(self.shape.legs):
                x = v[2 + LEG_VALUES * i:2 + LEG_VALUES * (i + 1)]
                legs.append(FootTarget(*x[:6]))
                iks.append(IKResult((x[6], x[7], x[8]), x[9], (x[10], x[11], x[12])))
                points.append((x[13], x[14], x[15]))
            targets = TargetSet(v[1], tuple(legs), tuple(iks), tuple(points))
        k = 2 + LEG_VALUES * self.shape.legs
        wheels = WheelCommand(v[k + 1], v[k + 2], v[k + 3]) if v[k] else None
        return seq, Inputs(targets, wheels, decode_text(v[k + 4], v[k + 5]),
                           decode_text(v[k + 6], v[k + 7]), decode_text(v[k + 8], v[k + 9]))

    # -- the IMU: node -> control process --------------------------------------------------

    def write_imu(self, latest: ImuInput | None, source_fault: str) -> int:
        """Write the newest accepted IMU sample (None: none) and the source fault."""
        if latest is None:
            values: list[Any] = [False] + [0.0] * IMU_VALUES
        else:
            s = latest.sample
            values = [True, latest.received, s.stamp, *s.orientation, *s.angular_velocity,
                      *s.linear_acceleration, *s.orientation_covariance,
                      *s.angular_velocity_covariance, *s.linear_acceleration_covariance]
        values += [*encode_text(source_fault, IMU_FAULT_BYTES)]
        return self.imu.write(values)

    def read_imu(self) -> tuple[int, ImuInput | None, str] | None:
        """Return (sequence number, IMU input, source fault) of the last write (None: none)."""
        got = self.imu.read()
        if got is None:
            return None
        seq, v = got
        fault = decode_text(v[1 + IMU_VALUES], v[2 + IMU_VALUES])
        if not v[0]:
            return seq, None, fault
        sample = ImuSample(stamp=v[2], orientation=(v[3], v[4], v[5], v[6]),
                           angular_velocity=(v[7], v[8], v[9]),
                           linear_acceleration=(v[10], v[11], v[12]),
                           orientation_covariance=cast(Cov9, v[13:22]),
                           angular_velocity_covariance=cast(Cov9, v[22:31]),
                           linear_acceleration_covariance=cast(Cov9, v[31:40]))
        return seq, ImuInput(sample, v[1]), fault

    # -- snapshot: control process -> node -------------------------------------------------

    def write_snapshot(self, snap: Snapshot, stats: LoopStats) -> int:
        """Write a cycle's snapshot and the loop's cadence; return the sequence number."""
        kind = -1 if snap.safe_kind is None else _KINDS.index(snap.safe_kind)
        values: list[Any] = [snap.t, _MODES.index(snap.mode), kind, snap.waiting_for_targets,
                             *encode_text(snap.reason, REASON_BYTES),
                             *encode_text(snap.bus_state, BUS_STATE_BYTES),
                             *snap.position, *snap.velocity, *snap.effort]
        odom = snap.odom
        values += [odom.x, odom.y, odom.yaw, odom.v, odom.omega, odom.known,
                   bool(snap.board_states)]
        states = snap.board_states or ((0, 0, 0.0, 0.0, 0, 0, False, 0, '', None),) * len(
            self.shape.board_names)
        for state in states:
            *numbers, fault, raw = state
            values += [*numbers, *encode_text(fault, BOARD_FAULT_BYTES), raw is not None,
                       *(raw if raw is not None else self._no_raw)]
        values += [*snap.counter_values, stats.cycles, stats.overruns, stats.late_max,
                   stats.late_sum, stats.realtime]
        report = snap.locomotion
        if report is None:
            values += [-1, *encode_text('', MODE_TEXT_BYTES), 0.0, False, False, False, 0.0,
                       False, *encode_text('', MODE_TEXT_BYTES)]
        else:
            values += [_PHASES.index(report.phase),
                       *encode_text(report.fault or '', MODE_TEXT_BYTES), report.speed,
                       report.feet_down, report.legs_tucked, report.still, report.pitch,
                       report.available, *encode_text(report.note, MODE_TEXT_BYTES)]
        return self.snapshot.write(values)

    def read_snapshot(self) -> tuple[int, Snapshot, LoopStats] | None:
        """
        Return (sequence number, snapshot, cadence) of the last complete write (None: none).

        The snapshot's ``target_issue`` is empty: the intake's issue is the node's own.
        """
        got = self.snapshot.read()
        if got is None:
            return None
        seq, v = got
        shape = self.shape
        n = len(shape.names)
        k = 8
        position, velocity, effort = v[k:k + n], v[k + n:k + 2 * n], v[k + 2 * n:k + 3 * n]
        k += 3 * n
        odom = WheelOdometryState(*v[k:k + 6])
        has_boards = v[k + 6]
        k += 7
        states: list[BoardState] = []
        width = 11 + len(FB_SIGNALS)
        for _ in shape.board_names:
            b = v[k:k + width]
            raw = tuple(b[11:]) if b[10] else None
            states.append((b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7],
                           decode_text(b[8], b[9]), raw))
            k += width
        counters = tuple(v[k:k + len(COUNTER_NAMES)])
        k += len(COUNTER_NAMES)
        stats = LoopStats(cycles=v[k], overruns=v[k + 1], late_max=v[k + 2], late_sum=v[k + 3],
                          realtime=v[k + 4])
        k += 5
        locomotion = None
        if v[k] >= 0:
            locomotion = RobotReport(
                phase=_PHASES[v[k]], fault=decode_text(v[k + 1], v[k + 2]) or None,
                speed=v[k + 3], feet_down=v[k + 4], legs_tucked=v[k + 5], still=v[k + 6],
                pitch=v[k + 7], available=v[k + 8], note=decode_text(v[k + 9], v[k + 10]))
        snap = Snapshot(
            t=v[0], mode=_MODES[v[1]], reason=decode_text(v[4], v[5]), names=shape.names,
            position=position, velocity=velocity, effort=effort, odom=odom,
            bus_state=decode_text(v[6], v[7]), waiting_for_targets=v[3],
            board_names=shape.board_names if has_boards else (),
            board_states=tuple(states) if has_boards else (),
            heartbeat_period=shape.heartbeat_period, counter_values=counters,
            safe_kind=None if v[2] < 0 else _KINDS[v[2]], locomotion=locomotion)
        return seq, snap, stats
