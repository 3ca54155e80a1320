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
The gait node ``gait``: velocity commands in, foot targets and the restricted velocity out.

Runs :class:`chariot_gait.gait.FreeGait` whenever a new valid command arrives and otherwise
``gait_period`` after the previous step, on a node-clock timer (honours ``use_sim_time``);
each step covers the time elapsed since the previous one.  A command step restarts the timer,
so a joystick publishing at the gait rate or faster costs one step per command, not two; while
commands come that often the timer steps only when one is overdue (1.5 periods), which keeps
one step per command on sim time too, where a tick and a command share one clock instant.
Topics (all relative, so namespaces and remapping apply):

- ``cmd_vel`` (in): geometry_msgs/Twist, or TwistStamped with ``cmd_vel_stamped: true``
- ``foot_targets``: trajectory_msgs/MultiDOFJointTrajectory in ``base_link`` (the frame ID is
  ``tf_prefix`` + ``base_frame_id``, as on every output)
- ``cmd_vel_limited``: geometry_msgs/TwistStamped, the body velocity after the restriction
- ``gait_state``: diagnostic_msgs/DiagnosticArray, every cycle (at most once per
  ``gait_period``)
- ``foot_markers``: visualization_msgs/MarkerArray for RViz, every ``markers_period``
- ``/diagnostics``: the summary, every ``diagnostics_period`` and at once when its level
  changes
- ``bridge_mode`` (in, std_msgs/String from hw_bridge, transient local): when the bridge
  leaves its safe state (``safe`` or ``safe (out: fl)`` -> ``active``) the gait restarts
  from the measured stance: the feet of the latest ``joint_states`` (in,
  sensor_msgs/JointState) through the forward kinematics, clamped into each leg's workspace
  (the nominal stance without joint states)
- wheel mode (:mod:`chariot_ros.locomotion`): the service ``~/wheel_mode`` (std_srvs/SetBool:
  true = wheel, false = leg-wheel; the response says accepted or why not), ``~/clear_fault``
  (std_srvs/Trigger: in the leg-wheel hold after the kickstand, clears the latched fault,
  the robot's first through its ``locomotion_clear_fault``; otherwise says why not) and, with
  ``mode_button`` >= 0, that button of ``joy`` (sensor_msgs/Joy, in; toggles on its press)
  ask the mode machine (:class:`chariot_model.modes.ModeMachine`, the one chariot-scenario
  runs) for a mode; its mode goes out on ``locomotion_mode`` (std_msgs/String, reliable,
  transient local, depth 1), which the robot (sim node, bridge) follows.  The machine steps
  with every gait step on what the robot measured (``locomotion_state``, in:
  diagnostic_msgs/DiagnosticStatus).  In ``settle`` the gait runs at zero command, its
  swinging feet placed straight down (:meth:`FreeGait.land_swings`); in the wheel-mode
  phases the gait stands aside: ``foot_targets`` carry the tucked pose (``unload``, ``lift``,
  ``balance``, ``slow``) or the stance (``lower``, ``share``, ``kickstand``, ``hold``),
  ``cmd_vel_limited`` the command within wheel mode's bounds (``balance``; zero
  otherwise); back in ``walk`` the gait restarts from the measured stance.  ``gait_state``,
  ``/diagnostics`` and the markers carry the mode.

``gait_state`` and ``foot_markers`` are built only while something subscribes to them.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
import sys
from typing import Any

from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Quaternion, Transform, Twist, TwistStamped, Vector3
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.clock import Clock, ClockType, JumpThreshold, TimeJump
from rclpy.duration import Duration as RclDuration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.time import Time
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint
from visualization_msgs.msg import MarkerArray

from chariot_gait.gait import FreeGait, GaitOutput, LegOutput, Phase as LegPhase
from chariot_model.balance import pendulum_model, reference_bounds, tucked_positions
from chariot_model.feet import FootTarget
from chariot_model.kinematics import LegKinematics, robot_kinematics
from chariot_model.modes import Decision, GAIT_PHASES, Mode, ModeInputs, ModeMachine, Phase
from chariot_model.urdf import build_urdf
from chariot_model.validation import ConfigError
from chariot_ros import diagnostics
from chariot_ros.command import CommandFilter, CommandLimits, Verdict
from chariot_ros.locomotion import (answer_trigger, CLEAR_FAULT_SERVICE, clear_refusal, cleared,
                                    JoyToggle, LOCOMOTION_QOS, LOCOMOTION_TOPIC, log_decision,
                                    mirror_inputs, report_of, RobotReport, STATE_TOPIC,
                                    TUCKED_PHASES, wheel_mode_feet)
from chariot_ros.markers import MarkerBuilder
from chariot_ros.params import build_config, declare_all, NodeConfig, NodeSettings, to_python
from chariot_ros.process import ros_process, spin_and_destroy

NODE_NAME = 'gait'
# A step never covers more than this many periods (a late timer, a sim-time jump).
MAX_STEP_PERIODS = 4.0
# gait_state after a command step once this fraction of a period passed since the last one.
STATE_PERIOD_FRACTION = 0.9
# A timer step later than this many periods after the previous step is a cycle overrun.
OVERRUN_PERIODS = 1.5
WARN_THROTTLE = 2.0    # [s] between repeated warnings of one kind
MIN_COMMAND_STEP = 1e-6  # [s] step for a command arriving at the instant of the last step
WATCHDOG_PERIOD = 1.0    # [s] of wall time between checks that the node clock advances
# [s] of wall time ~/clear_fault waits for the robot's locomotion_clear_fault (the bridge's own
# wait for its control cycle is 1 s)
CLEAR_ANSWER_TIMEOUT = 2.0
# Commands at least this often (in periods) drive the gait alone: the timer only steps after
# OVERRUN_PERIODS without one.  On sim time a timer tick and a command share one instant of
# the quantized clock, so restarting the timer cannot keep them apart.
COMMAND_DRIVEN_PERIODS = 1.1


def limits_of(settings: NodeSettings, wheel: NodeConfig | None = None) -> CommandLimits:
    """
    Return the command limits of the node settings.

    With ``wheel`` (wheel mode, its configuration): commands pass up to wheel mode's speeds
    too (``wheel_mode.speed_max`` / ``yaw_rate_max``; the balance law's bounds follow).
    """
    linear, angular = settings.max_linear_speed, settings.max_angular_speed
    if wheel is not None:
        linear = max(linear, wheel.balance.speed_max)
        angular = max(angular, wheel.balance.yaw_rate_max)
    return CommandLimits(max_linear=linear, max_angular=angular,
                         timeout=settings.cmd_vel_timeout,
                         ramp_time=settings.timeout_ramp_time)


def _toward(value: float, goal: float, step: float) -> float:
    """``value`` moved toward ``goal`` by at most ``step``."""
    return value + min(max(goal - value, -step), step)


def output_finite(out: GaitOutput) -> bool:
    """Whether every published number of ``out`` is finite."""
    values = [out.v, out.omega]
    for leg in out.legs:
        values += [leg.x, leg.y, leg.z, leg.vx, leg.vy, leg.vz]
    return all(math.isfinite(v) for v in values)


def measured_stance(kinematics: Sequence[LegKinematics], names: Sequence[str],
                    positions: Sequence[float]) -> list[tuple[float, float]] | None:
    """
    Foot xy [m] (base_link) of every leg from measured joint angles (forward kinematics).

    ``names`` / ``positions`` as in a sensor_msgs/JointState; None when a leg joint is
    missing or an angle is not finite (the caller keeps the nominal stance then).
    """
    angles = dict(zip(names, positions, strict=False))
    feet = []
    for kin in kinematics:
        q = [angles.get(name, math.nan) for name in kin.joint_names]
        if len(q) != 3 or not all(math.isfinite(a) for a in q):
            return None
        x, y, _ = kin.forward((q[0], q[1], q[2]))
        if not (math.isfinite(x) and math.isfinite(y)):
            return None
        feet.append((x, y))
    return feet


class GaitNode(Node):
    """The ``gait`` node (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        """
        Declare and validate the parameters, then start the gait.

        Raises :class:`ConfigError` or an rclpy ``ParameterException`` for bad parameters.
        ``kwargs`` go to :class:`rclpy.node.Node` (namespace, parameter_overrides, ...).
        """
        super().__init__(NODE_NAME, **kwargs)
        self._values = declare_all(self)
        self._config: NodeConfig = build_config(self._values)
        cfg = self._config
        self._gait = FreeGait(cfg.robot, cfg.swing, cfg.gait)
        self._filter = CommandFilter(limits_of(cfg.settings))
        self._frame = cfg.settings.frames().base      # read-only: fixed for the node's life
        self._markers = MarkerBuilder(cfg.robot, self._frame)
        self._leg_names = list(cfg.robot.leg_names)
        self._robot = cfg.robot
        self._cycles = 0
        self._overruns = 0
        self._errors = 0
        self._reported = (0, 0, 0)          # rejected, overruns, errors at the last summary
        self._level: Any = None             # level of the last summary published
        self._target_publishers = 1         # on foot_targets, as of the last summary
        self._robot_publishers = 1          # on locomotion_state, as of the last count
        self._last_out: GaitOutput | None = None
        self._time_jumps = 0
        self._command_t: Time | None = None     # node time of the last accepted command
        self._command_interval = math.inf       # [s] between the last two accepted commands
        self._deferred = False                  # a timer tick left to the commands
        self._resyncs = 0                   # gait restarts after the bridge left safe
        self._bridge_mode = ''
        self._clock_stalled = 0.0           # [s] of wall time, while commands arrive
        self._watch = (self.get_clock().now(), 0)   # node time, commands at the last check
        # wheel mode: the shared mode machine, the law's command bounds, the legs' poses
        self._machine = ModeMachine(cfg.modes)
        # (the bounds only: no gains, no Riccati solve, no scipy in this process)
        self._wheel_bounds = reference_bounds(cfg.robot, pendulum_model(
            cfg.robot, build_urdf(cfg.robot),
            tucked_positions(cfg.robot, cfg.modes.tuck_hip, cfg.modes.tuck_knee)), cfg.balance)
        self._tucked, self._stance = wheel_mode_feet(cfg.robot, cfg.modes)
        self._wheel_cmd = (0.0, 0.0)        # wheel mode's body command, acceleration-bounded
        self._report: RobotReport | None = None     # the robot's, from locomotion_state
        self._report_t: Time | None = None          # node time it arrived
        self._mode_refused = 0

        self._pub_targets = self.create_publisher(MultiDOFJointTrajectory, 'foot_targets', 10)
        self._pub_limited = self.create_publisher(TwistStamped, 'cmd_vel_limited', 10)
        self._pub_state = self.create_publisher(DiagnosticArray, 'gait_state', 10)
        self._pub_markers = self.create_publisher(MarkerArray, 'foot_markers', 10)
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        if cfg.settings.cmd_vel_stamped:
            self._sub = self.create_subscription(TwistStamped, 'cmd_vel', self._on_stamped, 10)
        else:
            self._sub = self.create_subscription(Twist, 'cmd_vel', self._on_twist, 10)

        self._last_step = self.get_clock().now()
        self._last_state = self._last_step      # the last gait_state
        self._timer = self.create_timer(cfg.gait.period, self._on_timer)
        self._diag_timer = self.create_timer(cfg.settings.diagnostics_period,
                                             self._on_diagnostics)
        self._marker_timer = self.create_timer(cfg.settings.markers_period, self._on_markers)
        self.create_subscription(String, 'bridge_mode', self._on_bridge_mode, QoSProfile(
            depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._kinematics = robot_kinematics(cfg.robot)
        self._joint_states: JointState | None = None    # the latest, for a re-sync
        self.create_subscription(JointState, 'joint_states', self._on_joint_states, 10)
        self._pub_mode = self.create_publisher(String, LOCOMOTION_TOPIC, LOCOMOTION_QOS)
        self._pub_mode.publish(String(data=self._machine.mode.value))
        self._sub_state = self.create_subscription(DiagnosticStatus, STATE_TOPIC,
                                                   self._on_robot_state, 10)
        self.create_service(SetBool, '~/wheel_mode', self._on_wheel_mode)
        # ~/clear_fault awaits the robot's answer in a callback group of its own (the gait
        # steps on meanwhile); the answer and its timeout in another (they come while it waits)
        self.create_service(Trigger, '~/clear_fault', self._on_clear_fault,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self._answer_group = MutuallyExclusiveCallbackGroup()
        self._robot_clear = self.create_client(Trigger, CLEAR_FAULT_SERVICE,
                                               callback_group=self._answer_group)
        self._joy = JoyToggle(cfg.settings.mode_button)
        if cfg.settings.mode_button >= 0:
            self.create_subscription(Joy, 'joy', self._on_joy, 10)
        # a backward jump (sim restart, bag loop) clears the command and restarts the gait
        self._jump_handle = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=None, min_backward=RclDuration(nanoseconds=-1),
                          on_clock_change=False), post_callback=self._on_jump)
        # on the wall clock: says so when the node clock stands while commands arrive
        self._watchdog = self.create_timer(WATCHDOG_PERIOD, self._on_watchdog,
                                           clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.get_logger().info(
            f'{cfg.gait.name} gait at {1.0 / cfg.gait.period:.3g} Hz, legs '
            f'{" ".join(self._leg_names)}, cmd_vel as '
            f'{"TwistStamped" if cfg.settings.cmd_vel_stamped else "Twist"}')

    # -- parameters ------------------------------------------------------------------------

    def _validate_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Reject a change that would make the configuration invalid, with the reason."""
        candidate = dict(self._values)
        for param in params:
            if param.name in candidate:
                candidate[param.name] = to_python(param)
        try:
            build_config(candidate)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=f'rejected: {exc}')
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params: list[Parameter]) -> None:
        """Take accepted changes into use (read-only ones cannot reach this point)."""
        changed = False
        for param in params:
            if param.name in self._values:
                self._values[param.name] = to_python(param)
                changed = True
        if not changed:
            return
        cfg = build_config(self._values)
        self._config = cfg
        self._gait.swing = cfg.swing
        self._gait.params = cfg.gait
        self._filter.limits = self._limits()
        self.get_logger().info('parameters updated: ' + ', '.join(p.name for p in params))

    # -- commands --------------------------------------------------------------------------

    def _on_twist(self, msg: Twist) -> None:
        self._offer(msg, None)

    def _on_stamped(self, msg: TwistStamped) -> None:
        stamp = Time.from_msg(msg.header.stamp).nanoseconds * 1e-9
        self._offer(msg.twist, stamp)

    def _offer(self, twist: Twist, stamp: float | None) -> None:
        now = self.get_clock().now()
        lin, ang = twist.linear, twist.angular
        offer = self._filter.offer(now.nanoseconds * 1e-9, (lin.x, lin.y, lin.z),
                                   (ang.x, ang.y, ang.z), stamp)
        log = self.get_logger()
        if offer.verdict is Verdict.REJECTED:
            log.warn('cmd_vel with NaN/Inf rejected (%d so far)' % self._filter.stats.rejected,
                     throttle_duration_sec=WARN_THROTTLE)
            self._check_level(now)
            return
        if offer.verdict is Verdict.STALE:
            log.warn('stamped cmd_vel older than cmd_vel_timeout dropped (%d so far)'
                     % self._filter.stats.stale, throttle_duration_sec=WARN_THROTTLE)
            return
        if offer.verdict is Verdict.CLAMPED:
            limits = self._filter.limits
            log.warn(f'cmd_vel beyond max_linear_speed {limits.max_linear} m/s / '
                     f'max_angular_speed {limits.max_angular} rad/s clamped',
                     throttle_duration_sec=WARN_THROTTLE)
        if offer.ignored_axes:
            log.warn('cmd_vel: only linear.x and angular.z are used (non-holonomic robot); '
                     'other nonzero components ignored', throttle_duration_sec=WARN_THROTTLE)
        if self._command_t is not None:
            self._command_interval = (now - self._command_t).nanoseconds * 1e-9
        self._command_t = now
        self._step(now, from_timer=False)

    # -- the gait cycle --------------------------------------------------------------------

    def _on_timer(self) -> None:
        self._step(self.get_clock().now(), from_timer=True)

    def _step(self, now: Time, from_timer: bool) -> None:
        """Run the gait over the time since the last step and publish the results."""
        elapsed = (now - self._last_step).nanoseconds * 1e-9
        if elapsed < 0.0:              # the clock went back: restart the step timing
            self._last_step = now
            return
        if elapsed == 0.0:
            if from_timer:
                return
            elapsed = MIN_COMMAND_STEP  # a new command at the same instant: reflect it now
        period = self._config.gait.period
        if from_timer and self._command_t == self._last_step and \
                self._command_interval <= COMMAND_DRIVEN_PERIODS * period and \
                elapsed < OVERRUN_PERIODS * period:
            self._deferred = True       # commands come at the gait rate: one step each
            return
        if from_timer and self._cycles > 0 and elapsed > OVERRUN_PERIODS * period and \
                not self._deferred:
            self._overruns += 1
        self._deferred = False
        self._last_step = now
        dt = min(elapsed, MAX_STEP_PERIODS * period)
        v, omega = self._filter.target(now.nanoseconds * 1e-9)
        phase = self._machine.phase
        if phase in GAIT_PHASES:
            # every foot down before wheel mode; from the request on (the machine steps after
            # the gait): no leg lifts on the wheel-mode command, and a swing is placed straight
            # down where its foot is, not finished to its landing point (FreeGait.land_swings,
            # as chariot-scenario's engine does)
            if phase is Phase.SETTLE or self._machine.pending is Mode.WHEEL:
                v = omega = 0.0
                self._gait.land_swings()
            try:
                out = self._gait.step(v, omega, dt)
            except ValueError as exc:
                self._fail(now, f'gait step failed: {exc}')
                return
            if not output_finite(out):
                self._fail(now, 'gait step produced non-finite values')
                return
        else:
            out = self._wheel_output(phase, v, omega, dt)
        self._cycles += 1
        self._last_out = out
        stamp = now.to_msg()
        self._pub_limited.publish(self._limited(out.v, out.omega, stamp))
        self._pub_targets.publish(self._targets(out, stamp))
        if not from_timer:  # the next periodic step is a full period after this one
            self._timer.reset()
        self._step_mode(now, out.swing_count > 0, dt)
        self._check_level(now)
        # the per-cycle state, at most once per period however often commands arrive
        since_state = (now - self._last_state).nanoseconds * 1e-9
        if from_timer or since_state >= STATE_PERIOD_FRACTION * period:
            self._last_state = now
            if self._pub_state.get_subscription_count() > 0:   # built only when watched
                machine = self._machine
                self._pub_state.publish(diagnostics.gait_state(out, stamp, diagnostics.mode_status(
                    machine.mode.value, machine.phase.value, machine.fault)))

    def _on_markers(self) -> None:
        out = self._last_out
        if out is not None and self._config.settings.publish_markers and \
                self._pub_markers.get_subscription_count() > 0:
            self._pub_markers.publish(self._markers.build(out, self.get_clock().now().to_msg(),
                                                          self._machine.mode.value))

    # -- wheel mode ------------------------------------------------------------------------

    def _limits(self) -> CommandLimits:
        """Return the command limits of the current phase (wheel mode's speeds while balancing)."""
        cfg = self._config
        return limits_of(cfg.settings, cfg if self._machine.phase is Phase.BALANCE else None)

    def _wheel_output(self, phase: Phase, cmd_v: float, cmd_omega: float,
                      dt: float) -> GaitOutput:
        """
        Return what the gait node publishes in a wheel-mode phase (the gait stands aside).

        The feet: the tucked pose or the stance, as the phase asks.  The body command: in
        ``balance`` the command within the balance law's own bounds (speeds, wheel speed
        headroom) and its acceleration bounds; zero in every other phase (``slow``: the robot
        stops), reached at those bounds.
        """
        law = self._wheel_bounds
        tucked = phase in TUCKED_PHASES
        if phase is Phase.BALANCE:
            goal = law.speed_bounds(cmd_v, cmd_omega)
        else:
            goal = (0.0, 0.0)
        v, omega = self._wheel_cmd
        self._wheel_cmd = (_toward(v, goal[0], law.accel_limit * dt),
                           _toward(omega, goal[1], law.yaw_accel_limit * dt))
        ground = self._robot.ground_z
        leg_phase = LegPhase.SWING if tucked else LegPhase.SUPPORT
        legs = tuple(LegOutput(name=name, phase=leg_phase, x=f.x, y=f.y, z=f.z - ground,
                               vx=0.0, vy=0.0, vz=0.0, l_norm=math.nan, t_m=math.inf,
                               t_r=math.inf)
                     for name, f in zip(self._leg_names, self._tucked if tucked else
                                        self._stance, strict=True))
        return GaitOutput(cmd_v=cmd_v, cmd_omega=cmd_omega, v=self._wheel_cmd[0],
                          omega=self._wheel_cmd[1], scale=1.0, legs=legs, groups=(),
                          stability_margin=math.nan, swing_count=0, guard_active=False)

    def _report_age(self, now: Time) -> float:
        """Return the age [s] of the robot's latest report (inf: none yet)."""
        if self._report is None or self._report_t is None:
            return math.inf
        return (now - self._report_t).nanoseconds * 1e-9

    def _fresh_report(self, now: Time) -> RobotReport | None:
        """Return the robot's latest report, None when there is none within mode_state_timeout."""
        fresh = self._report_age(now) <= self._config.settings.mode_state_timeout
        return self._report if fresh else None

    def _mode_inputs(self, now: Time, swinging: bool) -> ModeInputs:
        """Return the machine's inputs: what the robot measured (chariot_ros.locomotion)."""
        timeout = self._config.settings.mode_state_timeout
        out = self._last_out
        return mirror_inputs(self._fresh_report(now), self._machine.phase, swinging,
                             active=self._bridge_mode in ('', 'active'),
                             speed=out.v if out is not None else 0.0,
                             silent=f'no locomotion_state from the robot for {timeout:g} s')

    def _step_mode(self, now: Time, swinging: bool, dt: float) -> None:
        """Step the mode machine after a gait step; publish and act on a change."""
        machine = self._machine
        before = machine.phase
        records = machine.step(self._mode_inputs(now, swinging), dt)
        if machine.phase is not before:
            self._enter_phase(before, machine.phase)
        for record in records:
            self._pub_mode.publish(String(data=record.target))
            self.get_logger().info(f'locomotion mode {record.source} -> {record.target} after '
                                   f'{record.duration:.2f} s ({record.cause})')
        if records:
            self._publish_summary(now)

    def _enter_phase(self, before: Phase, phase: Phase) -> None:
        """Act on entering ``phase``: command bounds, the gait's restart."""
        self._filter.limits = self._limits()
        if phase is Phase.UNLOAD:
            self._wheel_cmd = (0.0, 0.0)
        if phase is Phase.WALK and before not in GAIT_PHASES:   # back on the legs
            stance = self._measured_stance()
            self._restart_gait(stance)
            where = 'the measured stance' if stance is not None else \
                'its nominal stance (no joint_states yet)'
            self.get_logger().info(f'{before.value} -> walk: gait restarted from {where}')
        if self._machine.fault is not None and phase is Phase.KICKSTAND:
            self.get_logger().error(f'kickstand: {self._machine.fault}')

    def request_mode(self, mode: str, source: str) -> Decision:
        """
        Ask the machine for ``mode``; log and return its decision (the reason completed).

        Refused while more than one node publishes ``locomotion_state``: the machine follows
        what the robot measured, and two robots' reports mixed would drive it from either.
        """
        now = self.get_clock().now()
        robots = self._count_robots()
        if robots > 1:
            decision = Decision(False, f'{robots} publishers on {STATE_TOPIC}: another robot '
                                'on this ROS domain (one robot per gait node)')
        else:
            decision = self._machine.request(mode, self._mode_inputs(now, False))
        reason = decision.reason
        log = self.get_logger()
        if decision.accepted:
            log.info(f'{source}: {mode} accepted: {reason}')
            return decision
        self._mode_refused += 1
        report = self._fresh_report(now)
        if report is None:
            reason += (' (no locomotion_state from the robot within '
                       f'{self._config.settings.mode_state_timeout:g} s: is the sim node or a '
                       'wheel-mode bridge running?)')
        elif not report.available:
            reason += f' ({report.note})'
        elif self._bridge_mode not in ('', 'active'):
            reason += f' (bridge_mode {self._bridge_mode})'
        log.warn(f'{source}: {mode} refused: {reason}')
        self._publish_summary(now)
        return Decision(False, reason)

    def _on_wheel_mode(self, request: SetBool.Request,
                       response: SetBool.Response) -> SetBool.Response:
        decision = self.request_mode(Mode.WHEEL.value if request.data else Mode.LEG_WHEEL.value,
                                     '~/wheel_mode')
        response.success = decision.accepted
        response.message = decision.reason
        return response

    async def _on_clear_fault(self, request: Trigger.Request,
                              response: Trigger.Response) -> Trigger.Response:
        """
        ``~/clear_fault``: clear the latched fault in the hold, the robot's first.

        Refused (with the reason) outside the hold, when no robot serves
        ``locomotion_clear_fault``, when the robot does not answer within
        :data:`CLEAR_ANSWER_TIMEOUT` (wall time), or when the robot refuses; the hold stays
        until leg_wheel is asked (``~/wheel_mode`` false).
        """
        del request
        decision = clear_refusal(self._machine)
        if decision is None and not self._robot_clear.service_is_ready():
            decision = Decision(False, f'no robot serves {CLEAR_FAULT_SERVICE} (is the sim '
                                'node or hw_bridge running?): nothing cleared')
        if decision is None:
            future = self._robot_clear.call_async(Trigger.Request())
            timer = self.create_timer(CLEAR_ANSWER_TIMEOUT, future.cancel,
                                      callback_group=self._answer_group,
                                      clock=Clock(clock_type=ClockType.STEADY_TIME))
            try:
                answer = await future           # None: cancelled by the timer
            finally:
                self.destroy_timer(timer)
            if answer is None:
                self._robot_clear.remove_pending_request(future)
                decision = Decision(False, f'the robot did not answer {CLEAR_FAULT_SERVICE} '
                                    f'within {CLEAR_ANSWER_TIMEOUT:g} s: nothing cleared')
            else:
                decision = cleared(self._machine, bool(answer.success), answer.message)
        log_decision(self.get_logger(), '~/clear_fault', decision)
        self._publish_summary(self.get_clock().now())
        return answer_trigger(decision, response)

    def _on_joy(self, msg: Joy) -> None:
        """Toggle the mode on the press of ``mode_button`` (not while it is held)."""
        if self._joy.pressed(list(msg.buttons)):
            going = self._machine.mode in (Mode.WHEEL, Mode.TO_WHEEL)
            self.request_mode(Mode.LEG_WHEEL.value if going else Mode.WHEEL.value,
                              f'joy button {self._joy.button}')

    def _on_robot_state(self, msg: DiagnosticStatus) -> None:
        report = report_of(msg)
        if report is None:
            self.get_logger().warn('malformed locomotion_state ignored',
                                   throttle_duration_sec=WARN_THROTTLE)
            return
        self._report, self._report_t = report, self.get_clock().now()

    def _fail(self, now: Time, message: str) -> None:
        """Count a failed step, stop the body (zero restricted velocity) and log."""
        self._errors += 1
        self._pub_limited.publish(self._limited(0.0, 0.0, now.to_msg()))
        self.get_logger().error(message, throttle_duration_sec=WARN_THROTTLE)
        self._check_level(now)

    def _limited(self, v: float, omega: float, stamp: Any) -> TwistStamped:
        msg = TwistStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self._frame
        msg.twist.linear.x = float(v)
        msg.twist.angular.z = float(omega)
        return msg

    def _targets(self, out: GaitOutput, stamp: Any) -> MultiDOFJointTrajectory:
        msg = MultiDOFJointTrajectory()
        msg.header.stamp = stamp
        msg.header.frame_id = self._frame
        msg.joint_names = self._leg_names
        point = MultiDOFJointTrajectoryPoint()
        feet = [FootTarget.from_height(leg.x, leg.y, leg.z, leg.vx, leg.vy, leg.vz, self._robot)
                for leg in out.legs]
        point.transforms = [Transform(translation=Vector3(x=f.x, y=f.y, z=f.z),
                                      rotation=Quaternion(w=1.0)) for f in feet]
        point.velocities = [Twist(linear=Vector3(x=f.vx, y=f.vy, z=f.vz)) for f in feet]
        point.time_from_start = Duration(sec=0, nanosec=0)
        msg.points = [point]
        return msg

    # -- time faults -----------------------------------------------------------------------

    def _on_jump(self, jump: TimeJump) -> None:
        """Forget the command and restart the gait and the timers: the clock went back."""
        self._time_jumps += 1
        self._filter.clear()
        self._command_t, self._command_interval = None, math.inf
        self._restart_gait()
        self._machine = ModeMachine(self._config.modes)     # the robot restarted on its legs
        self._report = self._report_t = None
        self._wheel_cmd = (0.0, 0.0)
        self._filter.limits = self._limits()
        self._pub_mode.publish(String(data=self._machine.mode.value))
        now = self.get_clock().now()
        self._last_step = self._last_state = now
        self._watch = (now, self._filter.stats.received)
        for timer in (self._timer, self._diag_timer, self._marker_timer):
            timer.reset()       # their next call was due at the old time
        self.get_logger().warn(f'clock jumped back by {-jump.delta.nanoseconds * 1e-9:.3f} s: '
                               'last command cleared, gait restarted from its stance')

    def _restart_gait(self, stance: Sequence[tuple[float, float]] | None = None) -> None:
        """Start the gait afresh from ``stance`` (clamped; None: every foot at its centre)."""
        cfg = self._config
        self._gait = FreeGait(cfg.robot, cfg.swing, cfg.gait, stance=stance,
                              clamp_stance=stance is not None)
        self._last_out = None

    def _on_joint_states(self, msg: JointState) -> None:
        """Keep the latest joint states (used when the bridge leaves its safe state)."""
        self._joint_states = msg

    def _measured_stance(self) -> list[tuple[float, float]] | None:
        """Foot xy of the latest joint states (None without usable ones)."""
        msg = self._joint_states
        if msg is None:
            return None
        return measured_stance(self._kinematics, list(msg.name), list(msg.position))

    def _on_bridge_mode(self, msg: String) -> None:
        """Re-sync: the bridge left its safe state, the legs blend to the restarted stance."""
        before, self._bridge_mode = self._bridge_mode, msg.data
        if msg.data == 'active' and before.split(' ', 1)[0] in ('safe', 'disabled') and \
                self._machine.phase in GAIT_PHASES:
            self._resyncs += 1
            stance = self._measured_stance()
            self._restart_gait(stance)
            where = 'the measured stance' if stance is not None else \
                'its nominal stance (no joint_states yet)'
            self.get_logger().info(f'bridge {before} -> active: gait restarted from {where}')

    def _on_watchdog(self) -> None:
        """Wall-clock check that the node clock advances while commands arrive."""
        now = self.get_clock().now()
        received = self._filter.stats.received
        last_time, last_received = self._watch
        self._watch = (now, received)
        if now > last_time or received == last_received:
            self._clock_stalled = 0.0
            return
        self._clock_stalled += WATCHDOG_PERIOD
        self.get_logger().warn(f'node clock stopped for {self._clock_stalled:.1f} s while '
                               'cmd_vel arrives (is /clock published?)',
                               throttle_duration_sec=WARN_THROTTLE)
        self._on_diagnostics()      # its own timer runs on the stopped clock

    # -- diagnostics -----------------------------------------------------------------------

    def _on_diagnostics(self) -> None:
        """Publish the summary (every ``diagnostics_period``); refresh the publisher count."""
        self._target_publishers = self.count_publishers(self._pub_targets.topic_name)
        self._count_robots()
        if self._target_publishers > 1:
            self.get_logger().warn(
                f'{self._target_publishers} publishers on foot_targets: another gait node? '
                '(the bridge follows one source and holds on a second)',
                throttle_duration_sec=WARN_THROTTLE)
        self._publish_summary(self.get_clock().now())

    def _count_robots(self) -> int:
        """Count (and keep) the publishers on ``locomotion_state``; warn of a second."""
        self._robot_publishers = self.count_publishers(self._sub_state.topic_name)
        if self._robot_publishers > 1:
            self.get_logger().warn(
                f'{self._robot_publishers} publishers on {STATE_TOPIC}: another robot on this '
                'ROS domain? (wheel-mode requests are refused)',
                throttle_duration_sec=WARN_THROTTLE)
        return self._robot_publishers

    def _check_level(self, now: Time) -> None:
        """Publish the summary at once when its level changed since the last one."""
        if self._summary_status(now).level != self._level:
            self._publish_summary(now)

    def _publish_summary(self, now: Time) -> None:
        status = self._summary_status(now)
        stats = self._filter.stats
        self._reported = (stats.rejected, self._overruns, self._errors)
        self._level = status.level
        self._pub_diag.publish(diagnostics.summary_array(status, now.to_msg()))

    def _summary_status(self, now: Time) -> DiagnosticStatus:
        t = now.nanoseconds * 1e-9
        stats = self._filter.stats
        prev_rejected, prev_overruns, prev_errors = self._reported
        out = self._last_out
        summary = diagnostics.Summary(
            command_age=self._filter.age(t), timed_out=self._filter.timed_out(t),
            commanded=stats.accepted > 0, received=stats.received, rejected=stats.rejected,
            stale=stats.stale, clamped=stats.clamped,
            restriction_active=out is not None and out.scale < 1.0
            and (out.cmd_v != 0.0 or out.cmd_omega != 0.0),
            overruns=self._overruns, errors=self._errors,
            new_rejected=stats.rejected - prev_rejected,
            new_overruns=self._overruns - prev_overruns, new_errors=self._errors - prev_errors,
            gait_type=self._config.gait.name, cycles=self._cycles,
            clock_stalled=self._clock_stalled, time_jumps=self._time_jumps,
            resyncs=self._resyncs, target_publishers=self._target_publishers,
            robot_publishers=self._robot_publishers,
            mode=self._machine.mode.value, phase=self._machine.phase.value,
            mode_fault=self._machine.fault, mode_refused=self._mode_refused,
            report_age=self._report_age(now))
        return diagnostics.summary_status(self.get_name(), summary)


def main(args: list[str] | None = None) -> int:
    """Run the gait node until shut down; exit code 1 for invalid parameters."""
    with ros_process(NODE_NAME, args) as status:
        spin_and_destroy(GaitNode())
    return status.code


if __name__ == '__main__':
    sys.exit(main())
