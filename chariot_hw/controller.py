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
The bridge's control cycle, ROS-free: foot targets in, CAN frames out.

:class:`Controller` takes an injected python-can bus, a clock function (seconds) and the
configuration, and wires the units of one cycle together; :meth:`Controller.step` is one
control cycle (the thread of :mod:`chariot_hw.loop` calls it every ``control_period``; tests
call it by hand):

1. read every pending frame (bounded): feedback, heartbeats, error frames; malformed or unknown
   frames are counted and dropped;
2. update the joint states from the 16-bit counts (:mod:`chariot_hw.joints`) and the wheel
   odometry (:mod:`chariot_model.wheels`);
3. check the faults (:mod:`chariot_hw.faults`), latching the safe state (:attr:`Mode.SAFE`):
   a posture hold when the sensors are fine; a fault confined to one board isolates that
   board (its joints off, or damped while its feedback is trusted) and the healthy legs
   hold; damping everywhere for a bus-wide fault (:mod:`chariot_hw.safe_state`: the safe
   state is an action per board, and only escalates);
4. compute the torques (:mod:`chariot_hw.control_law`: joint references within the joint
   speed limits, torques cross-faded at a mode change);
5. encode (:mod:`chariot_hw.codec`, saturating) and send one command frame per board.

ROS callbacks only hand over validated, immutable inputs (:mod:`chariot_hw.intake`, bounded
by :mod:`chariot_model.motion_limits`; the IMU's samples through :mod:`chariot_hw.imu_intake`,
read with :attr:`Controller.imu` and :meth:`Controller.imu_stale`), picked up at the start of
the next cycle; the cycle
publishes an immutable :class:`chariot_hw.snapshot.Snapshot` and calls
:attr:`Controller.on_level_change` when its level, mode or safe state changes.  The fault
list and the safe states are documented in docs/hardware.md.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import threading

import can

from chariot_hw import codec
from chariot_hw import safe_state
from chariot_hw.board_config import board_frames, config_frames
from chariot_hw.boards import Board, BoardReport
from chariot_hw.config import HwConfig, WHEEL_BOARD
from chariot_hw.control_law import ControlLaw
from chariot_hw.counters import Counters
from chariot_hw.faults import BusHealth, check_faults
from chariot_hw.imu_intake import ImuInput, ImuIntake
from chariot_hw.intake import Intake, TargetSet, Verdict, WheelCommand
from chariot_hw.joints import Joint
from chariot_hw.protocol import Feedback, Protocol
from chariot_hw.safe_state import BoardAction, Fault, HoldPlan, RANK, SafeKind
from chariot_hw.snapshot import Mode, Snapshot
from chariot_hw.wheel_cycle import BridgeWheel
from chariot_model.balance import BalanceParams
from chariot_model.feet import gait_swinging, grounded, home_pose
from chariot_model.geometry import RobotGeometry
from chariot_model.imu import ImuSample
from chariot_model.kinematics import LegKinematics, robot_kinematics
from chariot_model.modes import Decision, Mode as LocomotionMode, ModeParams, Phase
from chariot_model.validation import require
from chariot_model.wheel_driver import RobotReport
from chariot_model.wheels import WHEEL_NAMES, WheelOdometry

MAX_FRAMES_PER_CYCLE = 256       # bound the read phase so the cycle keeps its cadence
SEND_TIMEOUT = 0.001             # [s] a full transmit queue fails the send, never blocks


class Controller:
    """One bridge: boards on ``bus``, joints and faults (see the module docstring)."""

    def __init__(self, bus: can.BusABC, clock: Callable[[], float], config: HwConfig,
                 robot: RobotGeometry, protocol: Protocol | None = None,
                 wheel_mode: tuple[BalanceParams, ModeParams] | None = None) -> None:
        """
        Set the bridge up, drivers disabled; nothing is sent until :meth:`enable`.

        ``wheel_mode`` (the balance law's and the mode machine's settings) gives the cycle
        wheel mode (:mod:`chariot_hw.wheel_cycle`); None: leg-wheel mode only.
        """
        self.bus = bus
        self.clock = clock
        self.config = config
        self.robot = robot
        self.protocol = protocol or Protocol(config.dbc_file)
        self.kinematics: tuple[LegKinematics, ...] = robot_kinematics(robot)
        self.counters = Counters()
        self.intake = Intake(robot, self.kinematics, clock, self.counters,
                             config.target_timeout, config.clamp_timeout)
        self.imu_intake = ImuIntake(clock, config.imu_timeout)
        self._joints: list[Joint] = []
        self._boards: list[Board] = []
        self._by_feedback: dict[int, tuple[Board, list[Joint]]] = {}   # with its joints
        self._by_heartbeat: dict[int, Board] = {}
        homes = home_pose(robot, self.kinematics)
        for spec in config.boards:
            board = Board(spec.name, spec.board_id, [])
            for joint, kind in zip(spec.joints, spec.kinds, strict=True):
                board.joints.append(len(self._joints))
                self._joints.append(Joint(
                    name=joint, kind=kind, home=homes[joint],
                    per_rad=codec.counts_per_radian(config.encoder_cpr[kind],
                                                    config.gear_ratio[kind]),
                    gear=config.gear_ratio[kind],
                    raw_limit=codec.raw_limit(config.tau_max[kind] / config.gear_ratio[kind],
                                              config.torque_lsb)))
            board.command_id = self.protocol.command_id(spec.board_id)
            board.enable_mask = (1 << len(board.joints)) - 1
            self._boards.append(board)
            self._by_feedback[self.protocol.feedback_id(spec.board_id)] = (
                board, [self._joints[j] for j in board.joints])
            self._by_heartbeat[self.protocol.heartbeat_id(spec.board_id)] = board
        self.names = tuple(j.name for j in self._joints)
        self._all_read = False         # every joint read since power-up / rehome
        # every board with its joints as (index, Joint, gear, raw limit): the send loop's
        self._outputs = [(b, tuple((j, self._joints[j], self._joints[j].gear,
                                    min(self._joints[j].raw_limit, codec.TORQUE_RAW_MAX))
                                   for j in b.joints)) for b in self._boards]
        self._board_names = tuple((b.name, b.board_id) for b in self._boards)
        self._read_limits = (config.control_period, config.max_joint_speed)   # Joint.read's
        self._odometry_input: tuple[float, float, float, float] | None = None
        leg_joints = [[self.names.index(j) for j in kin.joint_names] for kin in self.kinematics]
        self._wheel_joints = [self.names.index(name) for name in WHEEL_NAMES]
        self._wheels = (self._joints[self._wheel_joints[0]], self._joints[self._wheel_joints[1]])
        self.law = ControlLaw(robot, self.kinematics, config, self.counters, leg_joints,
                              self._wheel_joints)
        # per board: its role for the support rule, and per leg / the wheels: their board
        legs = {name: i for i, name in enumerate(robot.leg_names)}
        self._roles = tuple('wheels' if b.name == WHEEL_BOARD else
                            'front' if robot.legs[legs[b.name]].base_x > 0.0 else 'hind'
                            for b in self._boards)
        self._leg_boards = [next(k for k, b in enumerate(self._boards) if idx[0] in b.joints)
                            for idx in leg_joints]
        self._wheel_board = next(k for k, b in enumerate(self._boards)
                                 if self._wheel_joints[0] in b.joints)
        self.actions: tuple[BoardAction, ...] = ()    # per board, in the safe state
        self._leg_actions: list[BoardAction] = []
        self._wheel_action = BoardAction.HOLD
        self._config_frames = config_frames(self.protocol, config)
        # the wheel board's watchdog setting, as ever / while the wheels carry the pitch
        # (wheel mode's balancing phases: damping, not hold's brake; board_config's docstring)
        wheels = config.boards[self._wheel_board]
        self._wheel_watchdog_frames = (board_frames(self.protocol, config, wheels),
                                       board_frames(self.protocol, config, wheels, True))
        self._wheel_watchdog = False   # the wheel board was last sent its wheel-mode setting
        self.reset_refusal = ''       # why the last ~/reset was refused ('' taken)
        self._clear_isolated = 0      # cycles of ClearFaults to the isolated boards
        self._changed = False         # the safe state changed this cycle (boards isolated)
        self._swinging: list[int] = []  # legs swinging at an isolation's latch (no fade)
        self.odometry = WheelOdometry(robot)
        self.health = BusHealth()
        self.mode = Mode.DISABLED
        self.reason = ''
        self._armed_at = 0.0                          # inputs before this are not ours
        self.safe_kind: SafeKind | None = None
        self._plan: HoldPlan | None = None
        self.on_level_change: Callable[[], None] | None = None   # called from the cycle
        self._counter = 0
        self._clear_cycles = 0
        self._reset_request = threading.Event()
        self._reset_done = threading.Event()
        self._clear_request = threading.Event()
        self._clear_done = threading.Event()
        # the answer to the last clear of wheel mode's latched fault (request_clear_fault)
        self.clear_answer = Decision(False, 'no clear asked yet')
        self.wheel: BridgeWheel | None = None
        if wheel_mode is not None:
            balance, modes = wheel_mode
            require(abs(balance.control_period - config.control_period) < 1e-9,
                    f'wheel_mode.control_period {balance.control_period:g} s must be the '
                    f"bridge's control_period {config.control_period:g} s")
            self.wheel = BridgeWheel(robot, self.kinematics, balance, modes, config, clock())
        self.snapshot = self._snapshot(0.0)

    # -- inputs (any thread) ---------------------------------------------------------------

    def offer_targets(self, names: Sequence[str],
                      positions: Sequence[tuple[float, float, float]],
                      velocities: Sequence[tuple[float, float, float]],
                      sequence: int | None = None) -> Verdict:
        """Validate the foot targets of a foot_targets message (:meth:`Intake.offer_targets`)."""
        return self.intake.offer_targets(names, positions, velocities, sequence)

    @property
    def target_issue(self) -> str:
        """Cause of the last rejected or clamped foot target ('' if none yet)."""
        return self.intake.issue

    @property
    def reference_rates(self) -> tuple[float, ...]:
        """Rates [rad/s] of the leg joint references last cycle (0 for the wheels)."""
        return tuple(self.law.ref_rate)

    def offer_wheels(self, v: float, omega: float) -> bool:
        """Hand the body velocity for the wheels to the next cycle; False if not finite."""
        return self.intake.offer_wheels(v, omega)

    def offer_imu(self, sample: ImuSample, sequence: int | None = None) -> bool:
        """Hand an imu/data sample to the cycle (:meth:`ImuIntake.offer`); False: rejected."""
        return self.imu_intake.offer(sample, sequence)

    @property
    def imu(self) -> ImuInput | None:
        """Return the newest accepted IMU sample and its receive time (None: none yet)."""
        return self.imu_intake.latest

    def imu_stale(self, now: float) -> bool:
        """Tell whether no IMU sample was accepted within ``imu_timeout`` of ``now`` [s]."""
        return self.imu_intake.stale(now)

    def offer_locomotion(self, mode: str) -> bool:
        """
        Ask the cycle's mode machine for ``mode`` (``leg_wheel`` or ``wheel``) from now on.

        False (nothing asked): not a mode, or the bridge has no wheel mode.
        """
        if self.wheel is None or mode not in (LocomotionMode.LEG_WHEEL.value,
                                              LocomotionMode.WHEEL.value):
            return False
        self.wheel.wanted = mode
        return True

    def request_reset(self, timeout: float = 0.0) -> bool:
        """Ask the next cycle to leave the safe state; wait up to ``timeout`` [s] for it."""
        self._reset_done.clear()
        self._reset_request.set()
        return self._reset_done.wait(timeout) if timeout > 0.0 else True

    def request_clear_fault(self, timeout: float = 0.0) -> bool:
        """
        Ask the next cycle to clear wheel mode's latched fault; wait up to ``timeout`` [s].

        True: taken within ``timeout`` (0: asked, not waited for); :attr:`clear_answer` then
        says whether it was cleared or why not (:meth:`_clear_fault`).
        """
        self._clear_done.clear()
        self._clear_request.set()
        return self._clear_done.wait(timeout) if timeout > 0.0 else True

    # -- life cycle (control thread stopped) -----------------------------------------------

    def home_pose(self) -> dict[str, float]:
        """Joint angles of the power-up pose (:func:`chariot_model.feet.home_pose`)."""
        return home_pose(self.robot, self.kinematics)

    def rehome(self, joint_names: Sequence[str]) -> None:
        """Read the next count of these joints as a power-up reading (a board restarted)."""
        for joint in self._joints:
            if joint.name in joint_names:
                joint.raw = None
                self._all_read = False
        if any(name in joint_names for name in WHEEL_NAMES):
            self.odometry = WheelOdometry(self.robot)
            self._odometry_input = None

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
        """
        Start driving (clears latched faults; the legs hold until targets arrive).

        Wheel mode's machine starts again in ``walk`` (the drivers were off: whatever it did
        then, the robot is on its legs or on the ground now).
        """
        wheel = self.wheel
        if wheel is not None and wheel.driver.phase is not Phase.WALK:
            self.wheel = BridgeWheel(self.robot, self.kinematics, wheel.driver.law.params,
                                     wheel.driver.params, self.config, self.clock())
            self.wheel.wanted = LocomotionMode.LEG_WHEEL.value
        self._restart('enabled')

    def disable(self) -> None:
        """Send zero torque with the drivers disabled, once, and stop driving."""
        self.mode = Mode.DISABLED
        self.reason = 'disabled'
        self.law.stop()
        self._send_all(None, False, False, off=True)
        for board in self._boards:
            board.expect = False
        self._publish_snapshot(self.clock())

    def _restart(self, reason: str) -> None:
        now = self.clock()
        self.mode = Mode.ACTIVE
        self.reason = reason
        self._armed_at = now
        self.law.restart(now)          # blend from the measured pose, torques cross-faded
        self.safe_kind, self._plan, self.actions = None, None, ()
        self.law.isolate(())
        self.intake.restart()
        self.imu_intake.restart()
        self._clear_cycles = self.config.feedback_timeout_cycles + 1
        self._clear_isolated = 0
        self.health.clear()
        for board in self._boards:
            board.clear_fault()
        wheel = self.wheel
        if wheel is not None and wheel.driver.phase is Phase.HOLD:   # the kickstand's hold
            wheel.driver.machine.clear_fault()
            self._leave_hold(wheel)
        self._send_config()

    @staticmethod
    def _leave_hold(wheel: BridgeWheel) -> None:
        """Take the machine, its fault cleared, out of the kickstand's hold onto the legs."""
        wheel.driver.request(LocomotionMode.LEG_WHEEL.value)
        wheel.wanted = LocomotionMode.LEG_WHEEL.value     # wheel mode: asked anew

    def _clear_fault(self) -> Decision:
        """
        Clear wheel mode's latched fault (``locomotion_clear_fault``), in the hold only.

        The machine's own answer (:meth:`chariot_model.modes.ModeMachine.clear_fault`: outside
        the hold, why not); refused while the bridge is not active (its safe state latched:
        ``~/reset`` clears both).  Cleared, the machine leaves the hold onto the legs, as it
        follows ``locomotion_mode``'s ``leg_wheel`` (the gait node's hold) and as after a
        reset.
        """
        wheel = self.wheel
        if wheel is None:
            return Decision(False, 'hw_bridge runs without wheel mode: no fault to clear')
        fault = wheel.driver.machine.fault
        if self.mode is Mode.SAFE:
            both = ' and the kickstand fault' if fault is not None else ''
            return Decision(False, f'hw_bridge safe (latched: {self.reason}): ~/reset clears '
                            f'it{both}')
        if self.mode is not Mode.ACTIVE:
            return Decision(False, f'hw_bridge {self.mode.value}')
        decision = wheel.driver.machine.clear_fault()
        if decision.accepted and fault is not None:
            self._leave_hold(wheel)
        return decision

    def _send_config(self) -> None:
        """Send every board its watchdog setting (BOARD_CFG, :mod:`chariot_hw.board_config`)."""
        self._send_frames(self._config_frames)
        self._wheel_watchdog = False

    def _send_wheel_watchdog(self, balancing: bool) -> None:
        """
        Send the wheel board its watchdog setting for wheel mode's phase, when that changes.

        ``balancing`` (the wheels carry the pitch, :attr:`Phase.balancing`): damping with
        ``wheel_mode_watchdog_damping``; else ``board_watchdog_mode``'s, as at activation.
        """
        if balancing is not self._wheel_watchdog:
            self._send_frames(self._wheel_watchdog_frames[balancing])
            self._wheel_watchdog = balancing

    def _send_frames(self, frames: Sequence[can.Message]) -> None:
        """Send BOARD_CFG ``frames`` (a failed send counted)."""
        for msg in frames:
            try:
                self.bus.send(msg, timeout=SEND_TIMEOUT)
            except can.CanError:
                self.counters.send_errors += 1

    def _rejoin_refusal(self) -> str:
        """
        Say why a reset cannot take the faulty boards back yet ('' when it can).

        With ``isolate_boards``, every board with a fault must have sent healthy feedback in
        the last ``rejoin_cycles`` cycles in a row (:func:`chariot_hw.faults.check_faults`)
        and miss no more than ``drop_limit`` of its frames.
        """
        if not self.config.isolate_boards or self.mode is not Mode.SAFE:
            return ''
        need, limit = self.config.rejoin_cycles, self.config.drop_limit
        waiting = [f'{b.name} (healthy for {b.healthy} of {need} cycles, '
                   f'{100 * b.miss_rate:.0f} % of the frames missing, limit '
                   f'{100 * limit:.0f} %)'
                   for b in self._boards if b.fault and (b.healthy < need or b.miss_rate > limit)]
        return f'not rejoined: {", ".join(waiting)}' if waiting else ''

    # -- the cycle (control thread) --------------------------------------------------------

    def step(self) -> Snapshot:
        """Run one control cycle (see the module docstring); return its snapshot."""
        now = self.clock()
        if self._reset_request.is_set():
            self._reset_request.clear()
            if self.mode is not Mode.DISABLED:
                self.reset_refusal = self._rejoin_refusal()
                if self.reset_refusal:     # latched fault bits cleared for the next attempt
                    self._clear_isolated = self.config.feedback_timeout_cycles + 1
                    for board in self._boards:
                        raw = board.feedback_raw
                        board.clear_pending = board.isolated and raw is not None and bool(
                            raw[5] or raw[6])     # driver, encoder; not a tripped watchdog
                else:
                    self._restart('reset')
            self._reset_done.set()
        if self._clear_request.is_set():
            self._clear_request.clear()
            self.clear_answer = self._clear_fault()
            self._clear_done.set()
        self._read()
        self.counters.cycles += 1
        if self.mode is Mode.DISABLED:
            self.snapshot = self._snapshot(now)
            return self.snapshot
        clearing = self._clear_cycles > 0
        # the driver's legs (wheel mode) use no foot targets: the kickstand watches commands
        targets = None if self.wheel is not None and self.wheel.joint_space else \
            self.intake.targets
        self._latch(now, check_faults(self.config, self._boards, self.health, self.bus,
                                      clearing, targets, self._armed_at,
                                      self.mode is Mode.ACTIVE, now, self.intake.issue,
                                      self.intake.source_fault))
        self._send_all(self._torques(now), self.mode is Mode.ACTIVE, clearing)
        if clearing:
            self._clear_cycles -= 1
        if self._clear_isolated > 0:
            self._clear_isolated -= 1
        self._counter = codec.next_counter(self._counter)
        return self._publish_snapshot(now)

    def _publish_snapshot(self, now: float) -> Snapshot:
        """Make this cycle's snapshot; tell :attr:`on_level_change` if the level changed."""
        before = self.snapshot
        self.snapshot = self._snapshot(now)
        changed = (self.snapshot.level, self.snapshot.mode, self.snapshot.safe_kind) != \
            (before.level, before.mode, before.safe_kind) or self._changed
        self._changed = False
        if changed and self.on_level_change is not None:
            self.on_level_change()
        return self.snapshot

    def _latch(self, now: float, faults: list[Fault]) -> None:
        """
        Enter the safe state its faults call for, or escalate the latched one.

        With ``isolate_boards`` a fault confined to a board isolates it (OFF, or DAMP while
        its feedback is trusted) and the rest holds (:attr:`SafeKind.ISOLATE`), unless the
        healthy boards cannot carry the body (:func:`chariot_hw.safe_state.supported`) or the
        bus itself failed: damping.  Without it, as before: hold, or damping when any fault
        leaves the feedback untrusted.  A latched safe state never de-escalates; the
        reasons of what changed it are added to :attr:`reason`.
        """
        if not faults:
            return
        boards = self._boards
        isolating = self.config.isolate_boards
        isolated: dict[int, bool] = {b: board.trusted for b, board in enumerate(boards)
                                     if board.isolated}
        if isolating:
            for f in faults:
                if f.board >= 0:
                    isolated[f.board] = f.trusted and isolated.get(f.board, True)
            if any(f.board < 0 and not f.trusted for f in faults) or (
                    isolated and not safe_state.supported(list(isolated), self._roles)):
                kind = SafeKind.DAMP
            else:
                kind = SafeKind.ISOLATE if isolated else SafeKind.HOLD
        else:
            kind = safe_state.kind_of(faults)
            isolated = {}
        held = self.mode is Mode.SAFE and self.safe_kind is not None
        if held:
            assert self.safe_kind is not None
            if RANK[kind] < RANK[self.safe_kind]:
                kind = self.safe_kind          # never de-escalate
        actions = safe_state.board_actions(kind, isolated, len(boards))
        if self.mode is Mode.ACTIVE:
            self.mode = Mode.SAFE
            self.reason = '; '.join(f.reason for f in faults)
            self.counters.faults += 1
        elif not held or (kind is self.safe_kind and actions == self.actions):
            return
        else:
            changed = {b for b, a in enumerate(actions) if a is not self.actions[b]}
            added = [f.reason for f in faults if f.reason not in self.reason and (
                (f.board in changed and isolating)
                or (not f.trusted and (kind is SafeKind.DAMP or not isolating)))]
            self.reason = '; '.join([self.reason] + added)
        before = self.safe_kind if held else None
        self.safe_kind, self.actions, self._changed = kind, actions, True
        for b, board in enumerate(boards):
            board.isolated = b in isolated and kind is SafeKind.ISOLATE
            board.off = actions[b] is BoardAction.OFF
        self._leg_actions = [actions[b] for b in self._leg_boards]
        self._wheel_action = actions[self._wheel_board]
        if kind is SafeKind.DAMP:
            self._plan = None
            self.law.isolate(())
            self.law.no_fade()
            return
        if self._plan is None:
            postures = []
            for idx in self.law.leg_joints:
                q = [self._joints[j].q for j in idx]
                postures.append((q[0], q[1], q[2]))
            ground = self.robot.ground_z + self.robot.foot_radius
            self._plan = HoldPlan.at(now, self.kinematics, postures, ground)
        if before is None:
            self.law.fade(now)         # ramp the torques into the hold
        # at once: the isolated boards' joints and, isolating from the active state, the
        # swinging legs (their torques at the latch were accelerating a swing; only the
        # supporting legs carry the body); a plain hold cross-fades every leg, as before
        if before is None:
            targets = self.intake.targets
            self._swinging = [] if (kind is not SafeKind.ISOLATE or targets is None
                                    or targets.t < self._armed_at) else [
                i for i, leg in enumerate(targets.legs) if not grounded(leg, self.robot)]
        self.law.isolate([j for b, board in enumerate(boards)
                          if actions[b] is not BoardAction.HOLD for j in board.joints]
                         + [j for i in self._swinging for j in self.law.leg_joints[i]])

    def _sense_wheel(self, wheel: BridgeWheel, now: float, command: WheelCommand | None) -> None:
        """Hand the driver this cycle's measurements (:meth:`BridgeWheel.sense`)."""
        joints = self._joints
        legs = self.law.leg_joints
        ref = self.law.ref
        left, right = self._wheels
        board = self._boards[self._wheel_board]
        wheel.sense(now, [[joints[j].q for j in idx] for idx in legs],
                    [[joints[j].qd for j in idx] for idx in legs],
                    None if ref is None else [[ref[j] for j in idx] for idx in legs],
                    (left.q, right.q, left.qd, right.qd), self.imu_intake.latest,
                    bool(self.imu_intake.source_fault),
                    not (board.lost or board.off or board.isolated or bool(board.fault)),
                    command, self.odometry.state.v)

    def _wheel_torques(self, wheel: BridgeWheel, now: float, targets: TargetSet | None,
                       command: WheelCommand | None) -> list[float] | None:
        """
        Step wheel mode's driver (active); return the torques of its phase (None: the gait's).

        In ``walk`` and ``settle`` the machine steps on the foot targets (a leg swings unless
        its target supports, :func:`chariot_model.feet.gait_swinging`: placing is swinging;
        every foot down: none swings) and the odometry's speed; in the driver's phases it runs the
        balance law and the legs in joint space on every measurement
        (:meth:`chariot_hw.control_law.ControlLaw.joint_space`).
        """
        if wheel.joint_space:            # the command's own age: the kickstand's command_timeout
            self._sense_wheel(wheel, now, self._armed_command())
        else:                            # the gait's phases: the machine reads the speed only
            wheel.note_speed(self.odometry.state.v)
        wheel.follow(active=True)
        driver, period = wheel.driver, self.config.control_period
        if wheel.joint_space:
            v, omega = (command.v, command.omega) if command is not None else (0.0, 0.0)
            driver.tick(v, omega)
            if not wheel.joint_space:    # back on the legs: the gait's targets again, blended
                wheel.release()          # from the measured pose as after an activation
                self.law.restart(now)
        else:
            swinging = targets is not None and gait_swinging(targets.legs, self.robot)
            driver.gait_step(swinging, period, feet_down=targets is not None and not swinging)
        self._send_wheel_watchdog(driver.phase.balancing)
        if not wheel.joint_space:
            return None
        if wheel.goals is None:
            wheel.hold_legs()
        assert wheel.goals is not None
        return self.law.joint_space(self._joints, wheel.goals, wheel.goal_speed, wheel.torques,
                                    accel=wheel.goal_accel)

    def _armed_command(self) -> WheelCommand | None:
        """
        Return the newest ``cmd_vel_limited`` since the activation, however old (None: none).

        Wheel mode's kickstand judges its age against ``wheel_mode.command_timeout``
        (``commands stale``); beyond ``target_timeout`` the law is already given a zero
        command (the command the cycle drives with, :meth:`_torques`).
        """
        wheels = self.intake.wheels
        return None if wheels is None or wheels.t < self._armed_at else wheels

    def _torques(self, now: float) -> list[float]:
        joints = self._joints
        wheel = self.wheel
        if self.mode is Mode.SAFE and wheel is not None and wheel.joint_space:
            # wheel mode's kickstand, in the boards' safe state (DAMP: damping, as ever)
            self._sense_wheel(wheel, now, self.intake.wheels)
            for i, action in enumerate(self._leg_actions):
                if action is not BoardAction.HOLD:
                    wheel.landed[i] = True    # an isolated leg lands nowhere: not waited for
            wheel.driver.tick(0.0, 0.0, fault=self.reason)
            self._send_wheel_watchdog(wheel.driver.phase.balancing)
            if self.safe_kind is not SafeKind.DAMP:
                if wheel.goals is None:
                    wheel.hold_legs()
                assert wheel.goals is not None
                return self.law.finish(self.law.joint_space(
                    joints, wheel.goals, wheel.goal_speed, wheel.torques, self._leg_actions,
                    self._wheel_action, accel=wheel.goal_accel), joints, now)
        if self.mode is Mode.SAFE:
            return self.law.finish(self.law.safe(joints, self._leg_actions,
                                                 self._wheel_action, self._plan, now),
                                   joints, now)
        if not self._all_read:
            self._all_read = all(joint.raw is not None for joint in joints)
            if not self._all_read:     # the first feedback gives the pose to hold
                return self.law.finish([0.0] * len(joints), joints, now)
        targets, wheels = self.intake.targets, self.intake.wheels
        if targets is not None and targets.t < self._armed_at:
            targets = None
        if wheels is not None and (wheels.t < self._armed_at
                                   or now - wheels.t > self.config.target_timeout):
            wheels = None
        if wheel is not None:
            out = self._wheel_torques(wheel, now, targets, wheels)
            if out is not None:
                return self.law.finish(out, joints, now)
        return self.law.finish(self.law.active(joints, targets, wheels, now), joints, now)

    # -- frames ----------------------------------------------------------------------------

    def _read(self) -> None:
        self.health.error_this_cycle = False
        for board in self._boards:
            board.fresh = board.suspect = False
            board.frames_cycle = 0
        recv, by_feedback, feedback_raw = self.bus.recv, self._by_feedback, \
            self.protocol.feedback_raw
        for _ in range(MAX_FRAMES_PER_CYCLE):
            msg = recv(0.0)
            if msg is None:
                break
            fed = by_feedback.get(msg.arbitration_id)
            if fed is None or msg.is_error_frame or msg.is_extended_id or msg.is_remote_frame:
                self._frame(msg)        # every frame but a plain feedback frame
                continue
            raw = feedback_raw(msg)
            if raw is None:
                self._malformed(fed[0])
            elif fed[0].answers(raw[7]):         # raw[7]: CounterEcho
                self._feedback(fed[0], fed[1], raw)
            else:
                self._unanswered(fed[0], raw)

    def _frame(self, msg: can.Message) -> None:
        """Take a frame other than a plain feedback frame (:meth:`_read` takes those)."""
        if msg.is_error_frame:
            self.counters.error_frames += 1
            self.health.error_frame(msg.arbitration_id)
            return
        board = self._by_heartbeat.get(msg.arbitration_id)
        if board is not None and not msg.is_extended_id and not msg.is_remote_frame:
            if self.protocol.decode_heartbeat(msg) is None:
                self._malformed(board)
            else:
                board.heartbeat_frames += 1
                board.heartbeat_t = self.clock()
            return
        self.counters.unknown_frames += 1

    def _unanswered(self, board: Board, raw: tuple[int, ...]) -> None:
        """
        Count a feedback frame that answers no command of ours (:meth:`Board.answers`).

        It never moves the joints.  The frame taken last, sent again in a cycle the board gave
        no answer while its drivers are enabled, is a frozen board's (its counts and counter
        echo stuck): it counts towards ``frozen_cycles`` (a real answer in the same cycle
        resets the count, so a replay beside the answers cannot freeze a healthy board);
        anything else is not the board's (``unknown_frames``).
        """
        self.counters.unknown_frames += 1
        if raw == board.feedback_raw and not board.fresh:
            board.suspect = True
            board.repeats = board.repeats + 1 if board.enabled_sent else 0

    def _malformed(self, board: Board) -> None:
        board.malformed += 1
        board.malformed_run += 1
        board.suspect = True
        self.counters.malformed_frames += 1

    def _feedback(self, board: Board, joints: Sequence[Joint], raw: tuple[int, ...]) -> None:
        """
        Take a feedback frame's raw signals (``FB_SIGNALS`` order: the counts first).

        The counts were sampled when the command it answers was sent (``board.answered_t``),
        not when this cycle reads them: a frame read late after a host stall, then the next
        one a cycle later, are the stall apart, and timing them by the reads would make the
        wheels' motion over the stall an encoder jump and a rate spike.
        """
        now = board.answered_t
        board.feedback_frames += 1
        board.fresh = True
        board.frames_cycle += 1
        board.malformed_run = 0
        if raw == board.feedback_raw:  # the counter echo moves every cycle: a stale frame
            board.suspect = True
            board.repeats = board.repeats + 1 if board.enabled_sent else 0
        else:
            board.repeats = 0
        board.feedback_raw = raw
        board.faulted = Feedback.raw_faulted(raw)
        period, max_speed = self._read_limits
        for joint, count in zip(joints, raw, strict=False):
            jump = joint.read(count, now, period, max_speed)
            if jump is not None:
                board.jumps += 1
                board.suspect, board.trusted = True, False
                self.counters.encoder_jumps += 1
                board.fault = board.fault or f'encoder jump of {jump} counts on {joint.name}'

    def _send_all(self, torques: Sequence[float] | None, active: bool, clear: bool,
                  off: bool = False) -> None:
        """
        Send every board its command frame: ``torques[j]`` of its joints (None: zero).

        A board is enabled when ``active`` or not lost (a lost board gets zero torque with
        its drivers disabled), none with ``off``; ``board.expect`` says whether its frame
        went out.  Per joint: codec.joint_to_motor_torque, torque_to_raw (saturating; its
        common case, within the limit, spelt out), then the joint torque the raw value applies
        (raw_to_torque, motor_to_joint_torque), inlined.
        """
        lsb = self.config.torque_lsb
        to_raw, command_frame, send = codec.torque_to_raw, self.protocol.command_frame, \
            self.bus.send
        counter, clear_bit = self._counter, 1 if clear else 0
        clear_isolated = self._clear_isolated > 0
        sent_t = self.clock()      # the boards sample their encoders on receipt (answered_t)
        raws = [0, 0, 0]
        for board, channels in self._outputs:
            enable = not off and (active or not (board.lost or board.off))
            board.enabled_sent = enable
            wanted = torques if enable else None
            for c, (j, joint, gear, limit) in enumerate(channels):
                motor = (0.0 if wanted is None else wanted[j]) / gear
                scaled = motor / lsb
                # torque_to_raw(motor, lsb, limit): limit <= TORQUE_RAW_MAX, False for NaN
                raw = round(scaled) if -limit < scaled < limit else to_raw(motor, lsb, limit)
                raws[c] = raw
                joint.effort = raw * lsb * gear
            msg = command_frame(board.command_id, raws[0], raws[1], raws[2],
                                board.enable_mask if enable else 0,
                                1 if clear_isolated and board.clear_pending else clear_bit,
                                counter)
            raws[0] = raws[1] = raws[2] = 0
            try:
                send(msg, timeout=SEND_TIMEOUT)
            except can.CanError:
                self.counters.send_errors += 1
                self.health.send_failures += 1
                board.expect = False
                continue
            self.health.send_failures = 0
            board.expect = True
            board.sent_counters = (board.sent_counters[1], counter)
            board.sent_times = (board.sent_times[1], sent_t)

    # -- outputs ---------------------------------------------------------------------------

    def board_reports(self, now: float) -> tuple[BoardReport, ...]:
        """Health of every board (frame rates since the previous call)."""
        return tuple(board.report(now, self.config.diagnostics_period,
                                  self.config.heartbeat_period) for board in self._boards)

    def _snapshot(self, now: float) -> Snapshot:
        joints = self._joints
        left, right = self._wheels
        board = self._boards[self._wheel_board]
        if board.lost or not board.trusted:       # no counts to trust: the twist unknown
            if self.odometry.state.known:         # (a reading since makes it known again)
                self.odometry.lose()
                self._odometry_input = None
        elif left.raw is not None and right.raw is not None:
            wheels = (left.q, right.q, left.qd, right.qd)
            if wheels != self._odometry_input:     # the same input again: the same odometry
                self.odometry.update(*wheels)
                self._odometry_input = wheels
        targets = self.intake.targets
        config = self.config
        period = config.diagnostics_period
        states = tuple([b.capture(now, period) for b in self._boards]) if now > 0.0 else ()
        return Snapshot.of(
            t=now, mode=self.mode, reason=self.reason, names=self.names,
            position=tuple([j.q for j in joints]), velocity=tuple([j.qd for j in joints]),
            effort=tuple([j.effort for j in joints]), odom=self.odometry.state,
            bus_state=self.health.state_name(self.bus),
            waiting_for_targets=targets is None or targets.t < self._armed_at,
            board_names=self._board_names if now > 0.0 else (), board_states=states,
            heartbeat_period=config.heartbeat_period, counter_values=self.counters.values(),
            safe_kind=self.safe_kind if self.mode is Mode.SAFE else None,
            target_issue=self.intake.issue, locomotion=self._locomotion_report())

    def _locomotion_report(self) -> RobotReport | None:
        """Return wheel mode's report (None: no wheel mode): available while active."""
        wheel = self.wheel
        if wheel is None:
            return None
        available = self.mode is Mode.ACTIVE
        note = wheel.refusal if available else f'hw_bridge {self.mode.value}: {self.reason}'
        return wheel.driver.report(available, note)
