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
The bridge's control cycle and fault logic, ROS-free: foot targets in, CAN frames out.

:class:`Controller` takes an injected python-can bus, a clock function (seconds) and the
configuration; :meth:`Controller.step` is one control cycle (the thread of
:mod:`chariot_hw.loop` calls it every ``control_period``; tests call it by hand):

1. read every pending frame: feedback (encoder counts, status bits), heartbeats, error frames,
   malformed or unknown frames (counted and dropped);
2. update the joint states (16-bit counts unwrapped; a change faster than ``max_joint_speed``
   is an encoder jump) and the wheel odometry;
3. check the faults, latching the safe state (:attr:`Mode.SAFE`) on any of them: a posture
   hold when the sensors are fine, damping when the feedback cannot be trusted
   (:mod:`chariot_hw.safe_state`);
4. compute the joint torques: in :attr:`Mode.ACTIVE` the shared IK + PD law
   (:mod:`chariot_model.kinematics`, :mod:`chariot_model.joint_control`) towards the latest foot
   targets, the joint references speed- and acceleration-limited from the measured pose
   (:func:`chariot_model.motion_limits.track`), and a velocity loop on the wheels; in
   :attr:`Mode.SAFE` the safe state's torques; clamped to ``tau_max``, never NaN, and
   cross-faded from the torques sent at a mode change for ``torque_ramp_time``;
5. encode (:mod:`chariot_hw.codec`, saturating) and send one command frame per board.

ROS callbacks only hand over immutable values (:meth:`offer_targets`, validated by
:func:`chariot_model.motion_limits.check_foot_target`; :meth:`offer_wheels`), swapped in at the
start of the next cycle; the cycle publishes an immutable :class:`Snapshot` and calls
:attr:`Controller.on_level_change` when its level changes.  The fault list and the safe
states are documented in docs/hardware.md.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
import enum
import math
import threading

import can

from chariot_hw import codec
from chariot_hw import safe_state
from chariot_hw.config import HwConfig, JOINT_KINDS, WHEEL_BOARD
from chariot_hw.protocol import Command, Feedback, Protocol
from chariot_hw.safe_state import Fault, HoldPlan, SafeKind
from chariot_model.geometry import RobotGeometry
from chariot_model.joint_control import JointCommand, JointGains, leg_command, pd_torque
from chariot_model.kinematics import LegKinematics, robot_kinematics
from chariot_model.motion_limits import check_foot_target, clamp_rates, TargetStatus, track

CAN_ERR_BUSOFF = 0x40            # SocketCAN error class bit of bus-off (linux/can/error.h)
MAX_FRAMES_PER_CYCLE = 256       # bound the read phase so the cycle keeps its cadence
MAX_EXTRAPOLATION = 0.1          # [s] a target is advanced by its velocity at most this long
JUMP_MARGIN = 1.5                # allowed change = margin * max_joint_speed * elapsed + 2
OK, WARN, ERROR = 0, 1, 2        # the levels of diagnostic_msgs/DiagnosticStatus


class Mode(enum.Enum):
    """State of the bridge's output."""

    DISABLED = 'disabled'        # drivers off, nothing sent
    ACTIVE = 'active'            # tracking the foot targets
    SAFE = 'safe'                # latched hold or damping; left by reset() or enable()


class Verdict(enum.Enum):
    """What :meth:`Controller.offer_targets` did with a message."""

    ACCEPTED = 'accepted'
    CLAMPED = 'clamped'          # accepted after clamping to the workspace / reach
    REJECTED = 'rejected'        # not used, the target watchdog not refreshed


@dataclass(frozen=True)
class LegTarget:
    """One foot target in base_link (ground at z = -wheel_radius) and its velocity."""

    position: tuple[float, float, float]
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class TargetSet:
    """Accepted foot targets of every leg (configuration order) and their arrival time."""

    t: float
    legs: tuple[LegTarget, ...]


@dataclass(frozen=True)
class BoardReport:
    """Health of one board as published on /diagnostics."""

    name: str
    board_id: int
    level: int
    message: str
    feedback_frames: int
    heartbeat_frames: int
    feedback_rate: float          # [Hz] since the last report
    malformed: int
    missed_cycles: int
    lost: bool
    jumps: int
    fault_bits: str


@dataclass(frozen=True)
class Odometry:
    """Wheel odometry: pose in odom, twist in base_link."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    v: float = 0.0
    omega: float = 0.0


@dataclass(frozen=True)
class Snapshot:
    """Everything the node publishes, as of the end of one cycle."""

    t: float
    mode: Mode
    reason: str
    names: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]
    odom: Odometry
    boards: tuple[BoardReport, ...]
    counters: dict[str, int]
    bus_state: str
    waiting_for_targets: bool
    safe_kind: SafeKind | None = None      # which safe state (Mode.SAFE only)
    target_issue: str = ''                 # cause of the last rejected / clamped target

    @property
    def level(self) -> int:
        """Overall level: ERROR in the safe state, else the worst board."""
        if self.mode is Mode.SAFE:
            return ERROR
        return max([b.level for b in self.boards] + [OK])


@dataclass
class _Joint:
    kind: int
    home: float
    per_rad: float               # encoder counts per joint radian
    gear: float
    raw_limit: int               # largest raw torque within tau_max
    raw: int | None = None       # last 16-bit count
    unwrapped: int = 0
    q: float = 0.0
    qd: float = 0.0
    effort: float = 0.0
    t: float = 0.0


@dataclass
class _Board:
    name: str
    board_id: int
    joints: list[int]            # indices into Controller._joints
    feedback_frames: int = 0
    heartbeat_frames: int = 0
    heartbeat_t: float = -math.inf
    fresh: bool = False          # feedback since the last cycle
    expect: bool = False         # a command went out last cycle
    missed: int = 0
    lost: bool = False
    malformed: int = 0
    jumps: int = 0
    feedback: Feedback | None = None
    reported_frames: int = 0
    reported_t: float = 0.0
    rate: float = 0.0
    fault: str = ''


@dataclass
class _Counters:
    cycles: int = 0
    targets_accepted: int = 0
    targets_clamped: int = 0
    targets_rejected: int = 0
    targets_rejected_speed: int = 0      # foot velocity over max_foot_speed
    targets_rejected_distance: int = 0   # beyond target_reject_distance of the reachable set
    targets_second_source: int = 0       # publication numbers not increasing: two sources
    joint_slew_limited: int = 0          # cycles with a leg joint reference speed-limited
    torques_ramped: int = 0        # cycles with a torque rate-limited (transitions)
    wheel_rejected: int = 0
    torques_clamped: int = 0
    torques_nonfinite: int = 0
    send_errors: int = 0
    error_frames: int = 0
    unknown_frames: int = 0
    malformed_frames: int = 0
    encoder_jumps: int = 0
    faults: int = 0
    extra: dict[str, int] = field(default_factory=dict)


class Controller:
    """One bridge: boards on ``bus``, joints and faults (see the module docstring)."""

    def __init__(self, bus: can.BusABC, clock: Callable[[], float], config: HwConfig,
                 robot: RobotGeometry, protocol: Protocol | None = None) -> None:
        """Set the bridge up, drivers disabled; nothing is sent until :meth:`enable`."""
        self.bus = bus
        self.clock = clock
        self.config = config
        self.robot = robot
        self.protocol = protocol or Protocol(config.dbc_file)
        self.kinematics: tuple[LegKinematics, ...] = robot_kinematics(robot)
        self.gains = JointGains(kp=config.kp[:3], kd=config.kd[:3], tau_max=config.tau_max[:3])
        self.limits = config.motion_limits
        self.hold_gains = safe_state.hold_gains(config)
        self._legs = {kin.name: i for i, kin in enumerate(self.kinematics)}
        self._joints: list[_Joint] = []
        self._boards: list[_Board] = []
        self._by_feedback: dict[int, _Board] = {}
        self._by_heartbeat: dict[int, _Board] = {}
        homes = self.home_pose()
        names = []
        for spec in config.boards:
            board = _Board(spec.name, spec.board_id, [])
            for joint, kind in zip(spec.joints, spec.kinds, strict=True):
                board.joints.append(len(self._joints))
                self._joints.append(_Joint(
                    kind=kind, home=homes[joint],
                    per_rad=codec.counts_per_radian(config.encoder_cpr[kind],
                                                    config.gear_ratio[kind]),
                    gear=config.gear_ratio[kind],
                    raw_limit=codec.raw_limit(config.tau_max[kind] / config.gear_ratio[kind],
                                              config.torque_lsb)))
                names.append(joint)
            self._boards.append(board)
            self._by_feedback[self.protocol.feedback_id(spec.board_id)] = board
            self._by_heartbeat[self.protocol.heartbeat_id(spec.board_id)] = board
        self.names = tuple(names)
        self._leg_joints = {kin.name: [names.index(j) for j in kin.joint_names]
                            for kin in self.kinematics}
        self._wheel_joints = [names.index('wheel_left'), names.index('wheel_right')]
        self.mode = Mode.DISABLED
        self.reason = ''
        self.counters = _Counters()
        self._targets: TargetSet | None = None       # latest accepted (swapped in by ROS)
        self._wheels: tuple[float, float, float] | None = None   # t, v, omega
        self._armed_at = 0.0                          # targets before this are not ours
        self._ref: list[float] | None = None          # speed/accel-limited joint references
        self._ref_rate = [0.0] * len(self._joints)    # their rates [rad/s]
        self._last_torques = [0.0] * len(self._joints)   # as sent last cycle
        self._transition_torques = list(self._last_torques)  # the torque ramp's start
        self._transition_t = -math.inf                # last mode change (torque ramp)
        self.safe_kind: SafeKind | None = None
        self._plan: HoldPlan | None = None
        self._faults: list[Fault] = []
        self._target_issue = ''
        self._sequence: tuple[int, float] | None = None   # last publication number, time
        self._source_fault = ''                       # a second gait source seen
        self._counter = 0
        self._clear_cycles = 0
        self._send_failures = 0
        self._error_cycles = 0
        self._error_this_cycle = False
        self._bus_off = False
        self._odom = Odometry()
        self._wheel_angles: tuple[float, float] | None = None
        self._reset_request = threading.Event()
        self.on_level_change: Callable[[], None] | None = None   # called from the cycle
        self._reset_done = threading.Event()
        self.snapshot = self._snapshot(0.0)

    # -- configuration-derived values ------------------------------------------------------

    def home_pose(self) -> dict[str, float]:
        """
        Joint angles of the power-up pose, where the boards zero their encoder counts.

        Every foot on the ground at its workspace centre (knee up), wheels at zero.
        """
        homes = {'wheel_left': 0.0, 'wheel_right': 0.0}
        z = -self.robot.wheel_radius + self.config.foot_radius
        for kin, leg in zip(self.kinematics, self.robot.legs, strict=True):
            x, y = leg.workspace.centre
            for name, q in zip(kin.joint_names, kin.inverse(x, y, z).q, strict=True):
                homes[name] = q
        return homes

    # -- inputs (any thread) ---------------------------------------------------------------

    def offer_targets(self, names: Sequence[str],
                      positions: Sequence[tuple[float, float, float]],
                      velocities: Sequence[tuple[float, float, float]],
                      sequence: int | None = None) -> Verdict:
        """
        Validate foot targets of a foot_targets message and hand them to the next cycle.

        Rejected (watchdog not refreshed): not every leg exactly once, any NaN/Inf, a foot
        velocity over ``max_foot_speed``, a target beyond ``target_reject_distance`` of what
        the leg can reach (:func:`chariot_model.motion_limits.check_foot_target`), or a
        publication ``sequence`` number (rclpy message info) that does not increase within
        ``target_timeout`` of the last: a second gait source, which is also a fault (posture
        hold).  Clamped: nearer, outside the workspace or the reach of the leg (velocity
        dropped).
        """
        now = self.clock()
        if sorted(names) != sorted(self._legs) or len(positions) != len(names):
            return self._reject('not every leg exactly once')
        if sequence is not None:
            last, self._sequence = self._sequence, (sequence, now)
            if last is not None and sequence <= last[0] and \
                    now - last[1] <= self.config.target_timeout:
                self.counters.targets_second_source += 1
                cause = (f'second gait source on foot_targets (publication {sequence} after '
                         f'{last[0]})')
                self._source_fault = self._source_fault or cause
                return self._reject(cause)
        vels = list(velocities) + [(0.0, 0.0, 0.0)] * (len(names) - len(velocities))
        legs: list[LegTarget | None] = [None] * len(self._legs)
        issues = []
        for name, pos, vel in zip(names, positions, vels, strict=False):
            i = self._legs[name]
            check = check_foot_target(self.robot.legs[i], self.kinematics[i], pos, vel,
                                      self.limits, self.config.foot_radius)
            if check.status is TargetStatus.REJECTED:
                if check.cause.startswith('foot speed'):
                    self.counters.targets_rejected_speed += 1
                elif 'reject beyond' in check.cause:
                    self.counters.targets_rejected_distance += 1
                return self._reject(f'{name}: {check.cause}')
            if check.status is TargetStatus.CLAMPED:
                issues.append(f'{name}: {check.cause}')
            legs[i] = LegTarget(check.position, check.velocity)
        self._targets = TargetSet(now, tuple(leg for leg in legs if leg is not None))
        if issues:
            self._target_issue = '; '.join(issues)
            self.counters.targets_clamped += 1
            return Verdict.CLAMPED
        self.counters.targets_accepted += 1
        return Verdict.ACCEPTED

    def _reject(self, cause: str) -> Verdict:
        self.counters.targets_rejected += 1
        self._target_issue = f'rejected: {cause}'
        return Verdict.REJECTED

    @property
    def reference_rates(self) -> tuple[float, ...]:
        """Rates [rad/s] of the leg joint references last cycle (0 for the wheels)."""
        return tuple(self._ref_rate)

    @property
    def target_issue(self) -> str:
        """Cause of the last rejected or clamped foot target ('' if none yet)."""
        return self._target_issue

    def offer_wheels(self, v: float, omega: float) -> bool:
        """Hand the body velocity for the wheels to the next cycle; False if not finite."""
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.counters.wheel_rejected += 1
            return False
        self._wheels = (self.clock(), float(v), float(omega))
        return True

    def request_reset(self, timeout: float = 0.0) -> bool:
        """Ask the next cycle to leave the safe state; wait up to ``timeout`` [s] for it."""
        self._reset_done.clear()
        self._reset_request.set()
        return self._reset_done.wait(timeout) if timeout > 0.0 else True

    # -- life cycle (control thread stopped) -----------------------------------------------

    def wait_for_boards(self, timeout: float,
                        sleep: Callable[[float], None] | None = None) -> list[str]:
        """Read frames until every board sent a heartbeat; return the silent boards."""
        end = self.clock() + timeout
        while True:
            self._read()
            missing = [b.name for b in self._boards if b.heartbeat_frames == 0]
            if not missing or self.clock() >= end:
                return missing
            if sleep is not None:
                sleep(min(0.005, max(0.0, end - self.clock())))

    def enable(self) -> None:
        """Start driving (clears latched faults; the legs hold until targets arrive)."""
        self._restart('enabled')

    def disable(self) -> None:
        """Send zero torque with the drivers disabled, once, and stop driving."""
        self.mode = Mode.DISABLED
        self.reason = 'disabled'
        self._last_torques = [0.0] * len(self._joints)
        for board in self._boards:
            self._send(board, [0.0] * len(board.joints), enable=False)
            board.expect = False
        self._publish_snapshot(self.clock())

    def _restart(self, reason: str) -> None:
        now = self.clock()
        self.mode = Mode.ACTIVE
        self.reason = reason
        self._armed_at = now
        self._ref = None                # blend from the measured pose (first known cycle)
        self._transition_t = now
        self._transition_torques = list(self._last_torques)
        self.safe_kind, self._plan, self._faults = None, None, []
        self._sequence, self._source_fault = None, ''
        self._clear_cycles = self.config.feedback_timeout_cycles + 1
        self._send_failures = 0
        self._error_cycles = 0
        self._bus_off = False
        for board in self._boards:
            board.missed, board.lost, board.fault, board.expect = 0, False, '', False

    # -- the cycle (control thread) --------------------------------------------------------

    def step(self) -> Snapshot:
        """Run one control cycle (see the module docstring); return its snapshot."""
        now = self.clock()
        if self._reset_request.is_set():
            self._reset_request.clear()
            if self.mode is not Mode.DISABLED:
                self._restart('reset')
            self._reset_done.set()
        self._read()
        self.counters.cycles += 1
        if self.mode is Mode.DISABLED:
            self.snapshot = self._snapshot(now)
            return self.snapshot
        self._check_faults(now)
        torques = self._torques(now)
        clearing = self._clear_cycles > 0
        for board in self._boards:
            enable = self.mode is Mode.ACTIVE or not board.lost
            taus = [torques[j] for j in board.joints] if enable else [0.0] * len(board.joints)
            board.expect = self._send(board, taus, enable=enable, clear=clearing)
        if clearing:
            self._clear_cycles -= 1
        self._counter = codec.next_counter(self._counter)
        return self._publish_snapshot(now)

    def _publish_snapshot(self, now: float) -> Snapshot:
        """Make this cycle's snapshot; tell :attr:`on_level_change` if the level changed."""
        before = self.snapshot
        self.snapshot = self._snapshot(now)
        changed = (self.snapshot.level, self.snapshot.mode, self.snapshot.safe_kind) != \
            (before.level, before.mode, before.safe_kind)
        if changed and self.on_level_change is not None:
            self.on_level_change()
        return self.snapshot

    def _read(self) -> None:
        self._error_this_cycle = False
        for board in self._boards:
            board.fresh = False
        for _ in range(MAX_FRAMES_PER_CYCLE):
            msg = self.bus.recv(timeout=0.0)
            if msg is None:
                break
            self._frame(msg)

    def _frame(self, msg: can.Message) -> None:
        if msg.is_error_frame:
            self.counters.error_frames += 1
            self._error_this_cycle = True
            if msg.arbitration_id & CAN_ERR_BUSOFF:
                self._bus_off = True
            return
        board = self._by_feedback.get(msg.arbitration_id)
        if board is not None and not msg.is_extended_id and not msg.is_remote_frame:
            fb = self.protocol.decode_feedback(msg)
            if fb is None:
                board.malformed += 1
                self.counters.malformed_frames += 1
            else:
                self._feedback(board, fb)
            return
        board = self._by_heartbeat.get(msg.arbitration_id)
        if board is not None and not msg.is_extended_id and not msg.is_remote_frame:
            hb = self.protocol.decode_heartbeat(msg)
            if hb is None:
                board.malformed += 1
                self.counters.malformed_frames += 1
            else:
                board.heartbeat_frames += 1
                board.heartbeat_t = self.clock()
            return
        self.counters.unknown_frames += 1

    def _feedback(self, board: _Board, fb: Feedback) -> None:
        now = self.clock()
        board.feedback_frames += 1
        board.fresh = True
        board.feedback = fb
        for j, raw in zip(board.joints, fb.counts, strict=False):
            joint = self._joints[j]
            if joint.raw is None:
                joint.raw, joint.unwrapped, joint.t = raw, codec.counts_signed(raw), now
                joint.q = joint.home + joint.unwrapped / joint.per_rad
                continue
            delta = codec.counts_delta(raw, joint.raw)
            elapsed = max(now - joint.t, self.config.control_period)
            allowed = JUMP_MARGIN * self.config.max_joint_speed * elapsed * joint.per_rad + 2
            joint.raw, joint.unwrapped = raw, joint.unwrapped + delta
            joint.q = joint.home + joint.unwrapped / joint.per_rad
            if abs(delta) > allowed:
                board.jumps += 1
                self.counters.encoder_jumps += 1
                joint.qd = 0.0
                board.fault = board.fault or (f'encoder jump of {delta} counts on '
                                              f'{self.names[j]}')
            elif now > joint.t:
                joint.qd = delta / joint.per_rad / (now - joint.t)
            joint.t = now

    def _check_faults(self, now: float) -> None:
        faults: list[Fault] = []
        clearing = self._clear_cycles > 0
        for board in self._boards:
            if board.fresh:
                board.missed = 0
            elif board.expect:
                board.missed += 1
            if board.missed >= self.config.feedback_timeout_cycles and not board.lost:
                board.lost = True
                board.fault = board.fault or f'no feedback for {board.missed} cycles'
            fb = board.feedback
            if fb is not None and board.fresh and fb.faulted and not clearing:
                bits = self._fault_bits(fb)
                board.fault = board.fault or f'board reports {bits}'
            if board.fault:
                # the angles are unusable after a jump, without feedback, or an encoder fault
                trusted = not (board.lost or 'encoder' in board.fault)
                faults.append(Fault(f'{board.name}: {board.fault}', trusted))
        self._error_cycles = self._error_cycles + 1 if self._error_this_cycle else 0
        state = getattr(self.bus, 'state', can.BusState.ACTIVE)
        if self._bus_off or state is can.BusState.ERROR:
            faults.append(Fault('bus off', False))
        elif self._error_cycles >= self.config.feedback_timeout_cycles:
            faults.append(Fault(f'error frames in {self._error_cycles} consecutive cycles',
                                False))
        if self._send_failures >= self.config.send_error_limit:
            faults.append(Fault(f'{self._send_failures} consecutive send failures', False))
        targets = self._targets
        if (self.mode is Mode.ACTIVE and targets is not None and targets.t >= self._armed_at
                and now - targets.t > self.config.target_timeout):
            last = f' (last {self._target_issue})' if \
                self._target_issue.startswith('rejected') else ''
            faults.append(Fault(f'foot targets stale for {now - targets.t:.3f} s{last}', True))
        if self._source_fault:
            faults.append(Fault(self._source_fault, True))
        self._latch(now, faults)

    def _latch(self, now: float, faults: list[Fault]) -> None:
        """Enter the safe state its faults call for; escalate a hold to damping."""
        if not faults:
            return
        kind = safe_state.kind_of(faults)
        if self.mode is Mode.ACTIVE:
            self.mode = Mode.SAFE
            self.reason = '; '.join(f.reason for f in faults)
            self.counters.faults += 1
            self._faults = list(faults)
        elif self.mode is Mode.SAFE and self.safe_kind is SafeKind.HOLD and \
                kind is SafeKind.DAMP:
            new = [f.reason for f in faults if not f.trusted]
            self.reason = '; '.join([self.reason] + new)
        else:
            return
        self.safe_kind = kind
        # ramp the torques into a hold; damping is dissipative, so it applies at once
        self._transition_t = now if kind is SafeKind.HOLD else -math.inf
        self._transition_torques = list(self._last_torques)
        self._plan = None
        if kind is SafeKind.HOLD:
            postures = []
            for kin in self.kinematics:
                idx = self._leg_joints[kin.name]
                q = [self._joints[j].q for j in idx]
                postures.append((q[0], q[1], q[2]))
            ground = -self.robot.wheel_radius + self.config.foot_radius
            self._plan = HoldPlan.at(now, self.kinematics, postures, ground)

    @staticmethod
    def _fault_bits(fb: Feedback) -> str:
        bits = [name for name, on in (('watchdog', fb.watchdog_tripped),
                                      ('driver', fb.driver_fault),
                                      ('encoder', fb.encoder_fault)) if on]
        return '+'.join(bits)

    def _torques(self, now: float) -> list[float]:
        out = self._clamp(self._safe_torques(now) if self.mode is Mode.SAFE
                          else self._active_torques(now))
        ramp = self.config.torque_ramp_time
        elapsed = now - self._transition_t
        if 0.0 <= elapsed < ramp:   # cross-fade from the torques at the mode change
            s = elapsed / ramp
            faded = [(1.0 - s) * a + s * b
                     for a, b in zip(self._transition_torques, out, strict=True)]
            if any(abs(a - b) > 1e-9 for a, b in zip(faded, out, strict=True)):
                self.counters.torques_ramped += 1
            out = faded
        self._last_torques = list(out)
        return out

    def _safe_torques(self, now: float) -> list[float]:
        """Torques of the latched safe state (see :mod:`chariot_hw.safe_state`)."""
        joints = self._joints
        cfg = self.config
        plan = self._plan
        if self.safe_kind is not SafeKind.HOLD or plan is None:
            return [safe_state.damping_torque(cfg, joint.kind, joint.qd) for joint in joints]
        out = [0.0] * len(joints)
        for i, kin in enumerate(self.kinematics):
            idx = self._leg_joints[kin.name]
            ref = plan.reference(i, kin, now, cfg.hold_time, cfg.lowering_speed)
            taus = safe_state.hold_torques(self.hold_gains, ref, [joints[j].q for j in idx],
                                           [joints[j].qd for j in idx])
            for j, tau in zip(idx, taus, strict=True):
                out[j] = tau
        for j in self._wheel_joints:
            out[j] = safe_state.brake_torque(cfg, joints[j].qd)
        return out

    def _active_torques(self, now: float) -> list[float]:
        joints = self._joints
        cfg = self.config
        out = [0.0] * len(joints)
        known = all(joint.raw is not None for joint in joints)
        if not known:
            return out                      # the first feedback gives the pose to hold
        if self._ref is None:               # blend from the measured pose, at rest
            self._ref = [joint.q for joint in joints]
            self._ref_rate = [0.0] * len(joints)
        targets = self._targets
        use_targets = targets is not None and targets.t >= self._armed_at
        speeds, accels = self.limits.joint_speed, self.limits.joint_accel
        limited_any = False
        for i, kin in enumerate(self.kinematics):
            idx = self._leg_joints[kin.name]
            q = [joints[j].q for j in idx]
            qd = [joints[j].qd for j in idx]
            previous = [self._ref[j] for j in idx]
            if use_targets and targets is not None:
                leg = targets.legs[i]
                age = min(max(now - targets.t, 0.0), MAX_EXTRAPOLATION)
                goal = (leg.position[0] + leg.velocity[0] * age,
                        leg.position[1] + leg.velocity[1] * age,
                        leg.position[2] + leg.velocity[2] * age + cfg.foot_radius)
                wanted, _ = leg_command(kin, self.gains, q, goal, leg.velocity)
            else:
                wanted = JointCommand(q_ref=(previous[0], previous[1], previous[2]))
            ref, rates, limited = track(previous, [self._ref_rate[j] for j in idx],
                                        wanted.q_ref, clamp_rates(wanted.qd_ref, speeds),
                                        speeds, accels, cfg.control_period)
            limited_any = limited_any or limited
            command = JointCommand(q_ref=(ref[0], ref[1], ref[2]),
                                   qd_ref=(rates[0], rates[1], rates[2]))
            for k, j in enumerate(idx):
                self._ref[j], self._ref_rate[j] = ref[k], rates[k]
            for j, tau in zip(idx, pd_torque(self.gains, command, q, qd), strict=True):
                out[j] = tau
        if limited_any:
            self.counters.joint_slew_limited += 1
        v, omega = 0.0, 0.0
        wheels = self._wheels
        if wheels is not None and wheels[0] >= self._armed_at and \
                now - wheels[0] <= cfg.target_timeout:
            v, omega = wheels[1], wheels[2]
        radius, half = self.robot.wheel_radius, 0.5 * self.robot.tread
        for j, rate in zip(self._wheel_joints, ((v - omega * half) / radius,
                                                (v + omega * half) / radius), strict=True):
            out[j] = cfg.wheel_kp * (rate - joints[j].qd)
        return out

    def _clamp(self, torques: list[float]) -> list[float]:
        for j, tau in enumerate(torques):
            limit = self.config.tau_max[self._joints[j].kind]
            if not math.isfinite(tau):
                self.counters.torques_nonfinite += 1
                tau = 0.0
            if abs(tau) > limit:
                self.counters.torques_clamped += 1
                tau = math.copysign(limit, tau)
            torques[j] = tau
        return torques

    def _send(self, board: _Board, torques: Sequence[float], enable: bool,
              clear: bool = False) -> bool:
        raws = [0, 0, 0]
        for c, (j, tau) in enumerate(zip(board.joints, torques, strict=True)):
            joint = self._joints[j]
            raws[c] = codec.torque_to_raw(codec.joint_to_motor_torque(tau, joint.gear),
                                          self.config.torque_lsb, joint.raw_limit)
            joint.effort = codec.motor_to_joint_torque(
                codec.raw_to_torque(raws[c], self.config.torque_lsb), joint.gear)
        mask = (1 << len(board.joints)) - 1 if enable else 0
        msg = self.protocol.encode_command(board.board_id, Command(
            torques=(raws[0], raws[1], raws[2]), enable=mask, clear_faults=clear,
            counter=self._counter))
        try:
            self.bus.send(msg, timeout=0.001)
        except can.CanError:
            self.counters.send_errors += 1
            self._send_failures += 1
            return False
        self._send_failures = 0
        return True

    # -- outputs ---------------------------------------------------------------------------

    def _update_odometry(self, now: float) -> None:
        left, right = (self._joints[j] for j in self._wheel_joints)
        if left.raw is None or right.raw is None:
            return
        angles = (left.q, right.q)
        prev = self._wheel_angles
        self._wheel_angles = angles
        if prev is None:
            return
        radius, tread = self.robot.wheel_radius, self.robot.tread
        d_left = (angles[0] - prev[0]) * radius
        d_right = (angles[1] - prev[1]) * radius
        ds = 0.5 * (d_left + d_right)
        dyaw = (d_right - d_left) / tread
        odom = self._odom
        mid = odom.yaw + 0.5 * dyaw
        self._odom = Odometry(x=odom.x + ds * math.cos(mid), y=odom.y + ds * math.sin(mid),
                              yaw=math.atan2(math.sin(odom.yaw + dyaw),
                                             math.cos(odom.yaw + dyaw)),
                              v=0.5 * (left.qd + right.qd) * radius,
                              omega=(right.qd - left.qd) * radius / tread)

    def board_reports(self, now: float) -> tuple[BoardReport, ...]:
        """Health of every board (frame rates since the previous call)."""
        out = []
        for board in self._boards:
            dt = now - board.reported_t
            if dt >= 0.5 * self.config.diagnostics_period or board.reported_t == 0.0:
                if dt > 0.0:
                    board.rate = (board.feedback_frames - board.reported_frames) / dt
                board.reported_frames, board.reported_t = board.feedback_frames, now
            fb = board.feedback
            bits = self._fault_bits(fb) if fb is not None else ''
            hb_age = now - board.heartbeat_t
            if board.fault or board.lost:
                level, message = ERROR, board.fault or 'lost'
            elif board.malformed or hb_age > 3.0 * self.config.heartbeat_period:
                level = WARN
                message = (f'{board.malformed} malformed frames' if board.malformed else
                           f'no heartbeat for {hb_age:.2f} s')
            else:
                level, message = OK, 'ok'
            out.append(BoardReport(
                name=board.name, board_id=board.board_id, level=level, message=message,
                feedback_frames=board.feedback_frames, heartbeat_frames=board.heartbeat_frames,
                feedback_rate=board.rate, malformed=board.malformed, missed_cycles=board.missed,
                lost=board.lost, jumps=board.jumps, fault_bits=bits))
        return tuple(out)

    def _snapshot(self, now: float) -> Snapshot:
        self._update_odometry(now)
        joints = self._joints
        state = getattr(self.bus, 'state', can.BusState.ACTIVE)
        targets = self._targets
        c = self.counters
        counters = {k: v for k, v in vars(c).items() if isinstance(v, int)}
        return Snapshot(
            t=now, mode=self.mode, reason=self.reason, names=self.names,
            position=tuple(j.q for j in joints), velocity=tuple(j.qd for j in joints),
            effort=tuple(j.effort for j in joints), odom=self._odom,
            boards=self.board_reports(now) if now > 0.0 else (), counters=counters,
            bus_state='bus-off' if self._bus_off else state.name.lower(),
            waiting_for_targets=targets is None or targets.t < self._armed_at,
            safe_kind=self.safe_kind if self.mode is Mode.SAFE else None,
            target_issue=self._target_issue)

    @property
    def joint_kinds(self) -> tuple[str, ...]:
        """Kind (yaw, hip, knee, wheel) of every joint, in :attr:`names` order."""
        return tuple(JOINT_KINDS[j.kind] for j in self._joints)

    @property
    def wheel_board(self) -> str:
        """Name of the wheel board."""
        return WHEEL_BOARD
