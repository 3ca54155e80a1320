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
CAN fuzzing of the HIL chain (ROS-free): random and mutated frames on the bus while it walks.

The chain of bench/bench_faults.py, stepped by hand on the HIL clock: the bridge's
:class:`chariot_hw.controller.Controller`, the emulated boards and the PyBullet robot
(:class:`chariot_hil.lockstep.Hil`) on one python-can ``virtual`` channel, fed the foot targets
and the wheel command of the caller's gait (the free gait in bench/bench_can_fuzz.py and
test/test_can_fuzz.py) as the gait node sends them
(:func:`chariot_sim.pybullet_engine.foot_targets`).  A third bus on the channel sniffs the
real frames and injects the fuzz of :class:`FrameFuzzer` (seeded, deterministic) at random
physics steps within each control cycle, in bursts of one kind of :data:`KINDS`:

- ``random_id``: any 11-bit ID (a tenth 29-bit), DLC 0-8, random payload;
- ``own_id``: the boards' own command, feedback, heartbeat and configuration IDs, DLC 0-8,
  random payload;
- ``cmd_resealed`` / ``fb_resealed``: a real command / feedback frame of the last
  :data:`HISTORY` with one signal changed (any value of its width), the checksum recomputed;
- ``cmd_stale_checksum`` / ``fb_stale_checksum``: the same, the checksum left as it was;
- ``hb_field``: a real heartbeat with one signal changed (heartbeats carry no checksum);
- ``cmd_replay`` / ``fb_replay`` / ``hb_replay``: a real frame of the last :data:`HISTORY`
  sent again as it was (its counter replayed);
- ``flag_flip``: a real frame sent as a 29-bit, a remote or an error frame.

With ``reach='bridge'`` (the default) the frames reach the bridge only (the boards' bus drops
them, :class:`BoardSide`): the bridge is what is fuzzed.  With ``reach='all'`` they reach the
boards too, as on a shared bus, where a command frame with a valid checksum and a fresh
counter drives the motors whatever the bridge does.  Checked every cycle (the
bridge) and every physics step (the robot), :meth:`FuzzFigures.passed`: nothing raises; the
bridge's joint states and the torques it computes and sends are finite and within
``tau_max``; the physics' joints stay within their position limits (the legs' IK ranges,
which the URDF's limits are) and speed limits (``robot.joint_speed_max``).  After each burst
and ``settle_cycles``, a latched safe state is counted against the burst's kind (its reason
split into the faults of :func:`fault_category`) and left as ``~/reset`` leaves it
(:meth:`Controller.request_reset`), the gait restarted as the gait node restarts on
``bridge_mode``; the chain then recovers for ``recover_cycles`` without fuzz.

May import chariot_model, chariot_sim and chariot_hw (the caller brings the gait); never rclpy.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
import itertools
import math
from pathlib import Path
import random
import re
import time
import traceback
from typing import Any

import can

from chariot_hil.lockstep import Hil
from chariot_hw.codec import checksum, raw_limit
from chariot_hw.config import HwConfig, load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.protocol import Protocol
from chariot_hw.snapshot import Mode
from chariot_model.geometry import load_robot
from chariot_model.kinematics import robot_kinematics
from chariot_sim.params import SimParams
from chariot_sim.physics import ChariotSim
from chariot_sim.pybullet_engine import foot_targets

KINDS = ('random_id', 'own_id', 'cmd_resealed', 'cmd_stale_checksum', 'fb_resealed',
         'fb_stale_checksum', 'hb_field', 'cmd_replay', 'fb_replay', 'hb_replay', 'flag_flip')
REACH = ('bridge', 'all')        # who hears the fuzz: the bridge only, or the boards too
HISTORY = 64                     # real frames kept per frame type (about 13 cycles)
EXTENDED_SHARE = 0.1             # of the random_id frames: 29-bit IDs
GAIT_PERIOD = 0.03               # [s] between two foot-target messages (the gait's period)
EXCEPTIONS_KEPT = 5              # tracebacks kept for the report
_CHANNELS = itertools.count()
_NUMBER = re.compile(r'-?\d+(\.\d+)?')


# A gait stepped every GAIT_PERIOD: called with that period [s], it returns a gait output
# (chariot_gait.gait.GaitOutput: its legs' foot targets, v and omega); a new one after a reset.
GaitStep = Callable[[float], Any]


def frame_key(msg: can.Message) -> tuple[int, bool, bool, bool, bytes]:
    """Return what tells two frames apart on the bus (ID, flags, data)."""
    return (msg.arbitration_id, msg.is_extended_id, msg.is_remote_frame, msg.is_error_frame,
            bytes(msg.data))


class BoardSide(can.BusABC):
    """
    The boards' bus with ``reach='bridge'``: the frames the fuzzer injected never reach them.

    The fuzzer counts what it sends in ``injected``; a frame received with such a key is
    dropped (and its count consumed): the boards see exactly the host's frames.
    """

    def __init__(self, inner: can.BusABC, injected: Counter[tuple[Any, ...]]) -> None:
        """Wrap the boards' ``inner`` bus."""
        self.inner = inner
        self.injected = injected
        super().__init__(channel=inner.channel_info)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Send on the inner bus."""
        self.inner.send(msg, timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        injected = self.injected
        while True:
            msg = self.inner.recv(timeout)
            if msg is None:
                return None, False
            key = frame_key(msg)
            if not injected[key]:
                return msg, False
            injected[key] -= 1
            if not injected[key]:
                del injected[key]

    def shutdown(self) -> None:
        """Close the inner bus."""
        self.inner.shutdown()
        super().shutdown()


class FrameFuzzer:
    """Fuzz frames of the kinds of :data:`KINDS` from a seeded generator and sniffed frames."""

    def __init__(self, rng: random.Random, protocol: Protocol, board_ids: Sequence[int]) -> None:
        """Fuzz around the boards ``board_ids`` of ``protocol``."""
        self.rng = rng
        self.protocol = protocol
        self.own_ids = [make(b) for b in board_ids for make in
                        (protocol.command_id, protocol.feedback_id, protocol.heartbeat_id,
                         protocol.config_id)]
        self.history: dict[str, deque[can.Message]] = {
            kind: deque(maxlen=HISTORY) for kind in ('cmd', 'fb', 'hb')}
        self.layouts = protocol.layouts
        self.fields = {kind: [s for s in layout.signals if s.name != 'Checksum']
                       for kind, layout in self.layouts.items()}

    def record(self, msg: can.Message) -> None:
        """Keep a real frame seen on the bus (data frames of the protocol only)."""
        if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
            return
        kind = self.protocol.classify(msg.arbitration_id)
        if kind is not None and kind[0] in self.history:     # BOARD_CFG: random payloads only
            self.history[kind[0]].append(msg)

    def ready(self) -> bool:
        """Tell whether a real frame of every type was seen (mutations need them)."""
        return all(self.history.values())

    def frame(self, kind: str) -> can.Message:
        """Return one fuzz frame of ``kind`` (:meth:`ready` must hold for the mutations)."""
        rng = self.rng
        if kind == 'random_id':
            extended = rng.random() < EXTENDED_SHARE
            return can.Message(arbitration_id=rng.getrandbits(29 if extended else 11),
                               is_extended_id=extended,
                               data=rng.randbytes(rng.randint(0, 8)))
        if kind == 'own_id':
            return can.Message(arbitration_id=rng.choice(self.own_ids), is_extended_id=False,
                               data=rng.randbytes(rng.randint(0, 8)))
        if kind == 'flag_flip':
            src = rng.choice(self.history[rng.choice(('cmd', 'fb', 'hb'))])
            flag = rng.choice(('extended', 'remote', 'error'))
            if flag == 'remote':
                return can.Message(arbitration_id=src.arbitration_id, is_extended_id=False,
                                   is_remote_frame=True, dlc=src.dlc)
            return can.Message(arbitration_id=src.arbitration_id,
                               is_extended_id=flag == 'extended',
                               is_error_frame=flag == 'error', data=bytes(src.data))
        frame_type, _, how = kind.partition('_')
        src = rng.choice(self.history[frame_type])
        if how == 'replay':
            return can.Message(arbitration_id=src.arbitration_id, is_extended_id=False,
                               data=bytes(src.data))
        return self.mutated(frame_type, src, reseal=how == 'resealed')

    def mutated(self, frame_type: str, src: can.Message, reseal: bool) -> can.Message:
        """Return ``src`` with one signal changed; its checksum recomputed if ``reseal``."""
        layout = self.layouts[frame_type]
        signal = self.rng.choice(self.fields[frame_type])
        value = int.from_bytes(src.data, 'little')
        flip = self.rng.randint(1, signal.mask) << signal.shift   # a different value
        data = bytearray((value ^ flip).to_bytes(layout.length, 'little'))
        if reseal and frame_type != 'hb':
            data[-1] = checksum(src.arbitration_id, data[:-1])
        return can.Message(arbitration_id=src.arbitration_id, is_extended_id=False, data=data)


def fault_category(part: str) -> str:
    """
    Name one latched cause (one ``'; '``-separated part of the bridge's reason) by its kind.

    The board's name and the numbers are dropped: ``fl: encoder jump of 812 counts on
    fl_knee`` -> ``encoder jump``.
    """
    text = part.split(': ', 1)[1] if ': ' in part else part
    for key, name in (('encoder jump', 'encoder jump'), ('no feedback', 'no feedback (lost)'),
                      ('board reports', None), ('bus off', 'bus off'),
                      ('error frames', 'error frames'), ('send failures', 'send failures'),
                      ('stale', 'foot targets stale'), ('second gait source', 'second source')):
        if key in text:
            return name or text      # board reports <bits>: the bits say which
    return _NUMBER.sub('N', text)


@dataclass
class FuzzFigures:
    """What a fuzz run injected and found (JSON keys: :meth:`as_dict`)."""

    seed: int
    reach: str
    frames_per_cycle: int
    burst_cycles: int
    frames: Counter[str] = field(default_factory=Counter)
    bursts: Counter[str] = field(default_factory=Counter)
    faults: dict[str, Counter[str]] = field(default_factory=dict)   # kind -> category -> n
    examples: dict[str, str] = field(default_factory=dict)          # category -> a reason
    # kind of the burst (its settling and recovery included) -> check -> cycles / steps
    violations: dict[str, Counter[str]] = field(default_factory=dict)
    exceptions: int = 0
    exception_texts: list[str] = field(default_factory=list)
    nonfinite: int = 0               # cycles / physics steps with a non-finite value
    torque_over_limit: int = 0       # cycles with a bridge torque beyond tau_max
    position_over_limit: int = 0     # physics steps with a joint beyond its range
    speed_over_limit: int = 0        # physics steps with a joint over its speed limit
    board_torque_over_limit: int = 0  # physics steps with a board applying beyond tau_max
    peak_leg_speed: float = 0.0      # [rad/s] physics
    peak_wheel_speed: float = 0.0    # [rad/s] physics
    worst_position_excess: float = 0.0   # [rad] beyond a joint's range (0: never)
    peak_tilt: float = 0.0           # [deg]
    resets: int = 0
    cycles: int = 0
    fuzz_cycles: int = 0             # cycles with frames injected
    sim_time: float = 0.0            # [s]
    wall_time: float = 0.0           # [s]
    walked: float = 0.0              # [m] distance of the body from its start

    @property
    def total_frames(self) -> int:
        """Return the frames injected."""
        return sum(self.frames.values())

    def passed(self) -> bool:
        """No exception, no non-finite value, no torque, position or speed over its limit."""
        return not (self.exceptions or self.nonfinite or self.torque_over_limit
                    or self.position_over_limit or self.speed_over_limit)

    def violated(self, kind: str, check: str) -> None:
        """Count one cycle or physics step that failed ``check`` in a burst of ``kind``."""
        setattr(self, check, getattr(self, check) + 1)
        self.violations.setdefault(kind or 'warmup', Counter())[check] += 1

    def latch(self, kind: str, reason: str) -> None:
        """Count the safe state latched in a burst of ``kind`` with ``reason``."""
        for part in reason.split('; '):
            category = fault_category(part)
            self.faults.setdefault(kind, Counter())[category] += 1
            self.examples.setdefault(category, part)

    def as_dict(self) -> dict[str, Any]:
        """Return the figures as plain JSON values."""
        rate = self.total_frames / self.wall_time if self.wall_time > 0.0 else 0.0
        return {
            'seed': self.seed, 'reach': self.reach, 'frames_per_cycle': self.frames_per_cycle,
            'burst_cycles': self.burst_cycles, 'frames_total': self.total_frames,
            'frames': dict(self.frames), 'bursts': dict(self.bursts),
            'faults_latched': {k: dict(v) for k, v in self.faults.items()},
            'fault_examples': self.examples,
            'violations': {k: dict(v) for k, v in self.violations.items()},
            'exceptions': self.exceptions,
            'exception_texts': self.exception_texts, 'nonfinite': self.nonfinite,
            'torque_over_limit': self.torque_over_limit,
            'position_over_limit': self.position_over_limit,
            'speed_over_limit': self.speed_over_limit,
            'board_torque_over_limit': self.board_torque_over_limit,
            'peak_leg_speed': self.peak_leg_speed, 'peak_wheel_speed': self.peak_wheel_speed,
            'worst_position_excess': self.worst_position_excess, 'peak_tilt_deg': self.peak_tilt,
            'resets': self.resets, 'cycles': self.cycles, 'fuzz_cycles': self.fuzz_cycles,
            'sim_time': self.sim_time, 'wall_time': self.wall_time,
            'frames_per_second': rate, 'walked_m': self.walked, 'passed': self.passed()}


@dataclass(frozen=True)
class JointLimit:
    """The bounds checked on one physics joint."""

    index: int                   # in ChariotSim.joints()
    lower: float                 # [rad] (-inf: a wheel)
    upper: float
    speed: float                 # [rad/s]
    leg: bool


class FuzzRun:
    """The hand-stepped HIL chain with a fuzzer on its bus (see the module docstring)."""

    def __init__(self, config_path: str | Path, new_gait: Callable[[], GaitStep], seed: int,
                 frames_per_cycle: int = 100, burst_cycles: int = 20, settle_cycles: int = 10,
                 recover_cycles: int = 100, reach: str = 'bridge',
                 sim_params: SimParams | None = None) -> None:
        """
        Build the chain on a channel of its own, enabled and standing.

        ``reach``: ``bridge`` (the fuzz reaches the bridge only: the boards' bus drops it,
        :class:`BoardSide`) or ``all`` (the bridge and the boards, as on a shared bus).
        """
        if reach not in REACH:
            raise ValueError(f'reach must be one of {REACH}, got {reach!r}')
        self.robot = load_robot(config_path)
        self.hw: HwConfig = load_hw_config(config_path, self.robot)
        self.channel = f'can-fuzz-{next(_CHANNELS)}'
        self.injected: Counter[tuple[Any, ...]] = Counter()
        self.buses: list[can.BusABC] = [can.Bus(interface='virtual', channel=self.channel)
                                        for _ in range(3)]
        if reach == 'bridge':
            self.buses[1] = BoardSide(self.buses[1], self.injected)
        host, boards, self.tap = self.buses
        self.reach = reach
        self.sim = ChariotSim(self.robot, sim_params or SimParams())
        self.hil = Hil(self.sim, self.hw, boards)
        self.ctrl = Controller(host, self.hil.clock, self.hw, self.robot)
        self.rng = random.Random(seed)
        self.fuzzer = FrameFuzzer(self.rng, self.ctrl.protocol,
                                  [b.board_id for b in self.hw.boards])
        self.new_gait = new_gait
        self.gait = new_gait()
        self.leg_names = list(self.robot.leg_names)
        self.figures = FuzzFigures(seed=seed, reach=reach, frames_per_cycle=frames_per_cycle,
                                   burst_cycles=burst_cycles)
        self.settle_cycles = settle_cycles
        self.recover_cycles = recover_cycles
        self.kind = ''                 # the burst the checks are counted against
        self.steps = round(self.hw.control_period / self.sim.params.physics_dt)
        self.gait_every = round(GAIT_PERIOD / self.hw.control_period)
        self._sequence = 0
        self._limits = self._joint_limits()
        tau = {joint: self.hw.tau_max[kind] for b in self.hw.boards
               for joint, kind in zip(b.joints, b.kinds, strict=True)}
        self._tau = [tau[name] for name in self.ctrl.names]
        self._board_limits = [
            (board, [raw_limit(self.hw.tau_max[kind] / self.hw.gear_ratio[kind],
                               self.hw.torque_lsb) for kind in board.spec.kinds])
            for board in self.hil.emulator.boards.values()]
        self._start = self.sim.base().position
        self.hil.step()
        missing = self.ctrl.wait_for_boards(0.0)
        if missing:
            raise RuntimeError(f'boards without a heartbeat: {missing}')
        self.ctrl.enable()

    def _joint_limits(self) -> list[JointLimit]:
        names = self.sim.joints().names
        out = []
        for kin in robot_kinematics(self.robot):
            for k, (name, (lower, upper)) in enumerate(zip(kin.joint_names, kin.limits,
                                                           strict=True)):
                out.append(JointLimit(names.index(name), lower, upper,
                                      self.robot.joint_speed_max[k], True))
        for i, name in enumerate(names):
            if name.startswith('wheel'):
                out.append(JointLimit(i, -math.inf, math.inf, self.robot.joint_speed_max[3],
                                      False))
        return out

    def close(self) -> None:
        """Shut the buses and the physics down."""
        for bus in self.buses:
            bus.shutdown()
        self.sim.close()

    # -- running ---------------------------------------------------------------------------

    def run(self, total_frames: int, warmup: float = 1.0) -> FuzzFigures:
        """Stand and walk ``warmup`` [s], then fuzz ``total_frames`` in bursts; the figures."""
        fig = self.figures
        wall0 = time.perf_counter()
        for _ in range(round(warmup / self.hw.control_period)):
            self.cycle(0, '')
        order: list[str] = []
        while fig.total_frames < total_frames:
            if not order:
                order = list(KINDS)
                self.rng.shuffle(order)
            kind = self.kind = order.pop()
            fig.bursts[kind] += 1
            for _ in range(fig.burst_cycles):
                left = total_frames - fig.total_frames
                if left <= 0:
                    break
                self.cycle(min(fig.frames_per_cycle, left), kind)
            for _ in range(self.settle_cycles):
                self.cycle(0, '')
            if self.ctrl.mode is Mode.SAFE:
                fig.latch(kind, self.ctrl.reason)
                self.reset()
        fig.wall_time = time.perf_counter() - wall0
        fig.sim_time = self.hil.clock.t
        end = self.sim.base().position
        fig.walked = math.hypot(end[0] - self._start[0], end[1] - self._start[1])
        return fig

    def reset(self) -> None:
        """Leave the safe state as ``~/reset`` does, restart the targets, recover."""
        self.figures.resets += 1
        self.ctrl.request_reset()
        self.gait = self.new_gait()
        for _ in range(self.recover_cycles):
            self.cycle(0, '')

    def cycle(self, frames: int, kind: str) -> None:
        """One control cycle and its physics steps, ``frames`` of ``kind`` injected."""
        fig = self.figures
        slots = [0] * (self.steps + 1)
        if frames:
            fig.fuzz_cycles += 1
            fig.frames[kind] += frames
            randint = self.rng.randint
            for _ in range(frames):
                slots[randint(0, self.steps)] += 1
        try:    # a fuzzer counts what raises (and goes on: the next cycle may raise too)
            if fig.cycles % self.gait_every == 0:
                self._offer()
            self._inject(slots[0], kind)
            self.ctrl.step()
            self._check_bridge()
            for slot in range(1, self.steps + 1):
                self.hil.step()
                self._check_physics()
                self._inject(slots[slot], kind)
        except Exception:
            fig.violated(self.kind, 'exceptions')
            if len(fig.exception_texts) < EXCEPTIONS_KEPT:
                fig.exception_texts.append(traceback.format_exc())
        fig.cycles += 1
        recv, record = self.tap.recv, self.fuzzer.record
        while (msg := recv(0.0)) is not None:
            record(msg)

    def _offer(self) -> None:
        out = self.gait(GAIT_PERIOD)
        targets = foot_targets(out, self.robot)
        self._sequence += 1
        self.ctrl.offer_targets(self.leg_names, [t.position for t in targets],
                                [t.velocity for t in targets], sequence=self._sequence)
        self.ctrl.offer_wheels(out.v, out.omega)

    def _inject(self, frames: int, kind: str) -> None:
        if frames and self.fuzzer.ready():
            send, make = self.tap.send, self.fuzzer.frame
            injected = self.injected if self.reach == 'bridge' else None
            for _ in range(frames):
                msg = make(kind)
                if injected is not None:
                    injected[frame_key(msg)] += 1
                send(msg)

    def _check_bridge(self) -> None:
        """Check the bridge's joint states and torques: finite, the torques within tau_max."""
        fig, snap = self.figures, self.ctrl.snapshot
        values = (*snap.position, *snap.velocity, *snap.effort, *self.ctrl.law.last)
        if not all(map(math.isfinite, values)):
            fig.violated(self.kind, 'nonfinite')
        if any(abs(tau) > limit for tau, limit in zip(snap.effort, self._tau, strict=True)) \
                or any(abs(tau) > limit
                       for tau, limit in zip(self.ctrl.law.last, self._tau, strict=True)):
            fig.violated(self.kind, 'torque_over_limit')
        fig.peak_tilt = max(fig.peak_tilt, math.degrees(self.sim.base().tilt))

    def _check_physics(self) -> None:
        """Check the robot's joints (finite, within range and speed) and the boards' torques."""
        fig = self.figures
        joints = self.sim.joints()
        position, velocity = joints.position, joints.velocity
        if not all(map(math.isfinite, (*position, *velocity))):
            fig.violated(self.kind, 'nonfinite')
        over_position = over_speed = False
        for lim in self._limits:
            q, speed = position[lim.index], abs(velocity[lim.index])
            excess = max(lim.lower - q, q - lim.upper)
            if excess > 0.0:
                over_position = True
                fig.worst_position_excess = max(fig.worst_position_excess, excess)
            if speed > lim.speed:
                over_speed = True
            if lim.leg:
                fig.peak_leg_speed = max(fig.peak_leg_speed, speed)
            else:
                fig.peak_wheel_speed = max(fig.peak_wheel_speed, speed)
        if over_position:
            fig.violated(self.kind, 'position_over_limit')
        if over_speed:
            fig.violated(self.kind, 'speed_over_limit')
        for board, limits in self._board_limits:
            if board.enabled and any(abs(raw) > limit
                                     for raw, limit in zip(board.torques_raw, limits,
                                                           strict=False)):
                fig.violated(self.kind, 'board_torque_over_limit')
                break
