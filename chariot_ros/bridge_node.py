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
The hardware bridge ``hw_bridge``: the sim node's topics, served by the real joint boards.

A lifecycle node (managed like ros2/demos ``lifecycle_py/talker.py``); the control loop and
all fault logic live in the ROS-free :class:`chariot_hw.controller.Controller`, run every
``control_period`` by :class:`chariot_hw.loop.ControlLoop`.  With ``loop_process`` (the
robot's default) the two run in a control process of their own that opens the bus
(:mod:`chariot_hw.loop_process`: shared memory, away from this process's GIL; the foot targets
are validated here); without it, in a thread of this node (chariot-hil, which also sets the
timebase, and tests whose virtual bus lives in this process).

- configure: open the bus (``can_interface``, ``can_channel``) and wait for every board's
  heartbeat (failure names the silent boards); in the control process with ``loop_process``
- activate: enable the drivers and start the control loop
- deactivate: stop the loop, send zero torque once with the drivers disabled
- cleanup / shutdown: close the bus (and stop the control process)

A control process that dies is reported at once as ERROR on /diagnostics (the boards zero
their torques after their own ``board_timeout``); a control process whose node dies sends
zero torque with the drivers disabled and exits.

Topics, as :mod:`chariot_ros.sim_node`: ``foot_targets`` (trajectory_msgs/
MultiDOFJointTrajectory) and ``cmd_vel_limited`` (geometry_msgs/TwistStamped) in;
``joint_states`` (sensor_msgs/JointState, rad, rad/s, N m), ``odom`` (nav_msgs/Odometry from
the wheel encoders, ``odom`` -> ``base_link``; the same transform on ``/tf`` with
``enable_odom_tf``), ``/diagnostics`` (at once on a change of level, then every
``diagnostics_period``) and ``bridge_mode`` (std_msgs/String, transient local: ``active`` /
``safe`` / ``disabled`` on every change, ``safe (out: fl)`` naming the isolated boards; the
gait node restarts its stance when the bridge leaves ``safe``) out. ``imu/data``
(sensor_msgs/Imu, from the robot's IMU driver; from the physics in chariot-hil) in: each sample
is checked (:mod:`chariot_hw.imu_intake`: not finite or from a second publisher, rejected
without refreshing the watchdog) and the newest handed to the control cycle (through the shared
memory with ``loop_process``); the status ``hw_bridge: imu`` on /diagnostics says fresh / stale
(``imu_timeout``) / missing, the rejections and the publishers of imu/data (in leg-wheel mode a
stale IMU is reported, not a fault). ``~/reset`` (std_srvs/Trigger) leaves the latched safe
state (refused while an isolated board's feedback has not been healthy for ``rejoin_cycles``).
``locomotion_clear_fault`` (std_srvs/Trigger, called by the gait node's ``~/clear_fault``)
clears the cycle's latched wheel-mode fault in the kickstand's hold (through the control
process's pipe with ``loop_process``; refused with the reason elsewhere, and while the safe
state is latched: ``~/reset`` clears both), after which the machine follows ``leg_wheel`` out
of the hold.  ``locomotion_mode`` (std_msgs/String, transient local, from the gait node) in:
the mode the control cycle's wheel-mode driver is asked for (:mod:`chariot_hw.wheel_cycle`,
the one :class:`chariot_model.wheel_driver.WheelDriver` the sim runs too: the balance law on
the IMU intake's newest sample and the wheel encoders, the legs in joint space, the kickstand;
through the shared memory with ``loop_process``); ``locomotion_state`` (DiagnosticStatus) out
every 0.1 s: the cycle's phase, latched fault and measurements, available while the bridge is
active (else not, with the reason: the gait node then refuses wheel mode). The ``wheel_mode.*``
parameters are the shared ones of the sim and the gait node. ``autostart`` configures and
activates at start-up.
"""

from __future__ import annotations

from collections.abc import Callable
import math
import sys
import time
from typing import Any

import can
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry as OdometryMsg
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import Node as LifecycleNode
from rclpy.lifecycle import State, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from chariot_hw.config import hw_from_params, HW_PARAMETERS, HwConfig
from chariot_hw.controller import Controller
from chariot_hw.intake import Verdict
from chariot_hw.loop import ControlLoop, LoopStats
from chariot_hw.loop_process import BusFactory, ControlProcessError, open_bus, ProcessController
from chariot_hw.snapshot import Mode, Snapshot
from chariot_model.balance import balance_from_params, WHEEL_MODE_PARAMETERS
from chariot_model.frames import frames_from_params
from chariot_model.geometry import robot_from_params, ROBOT_PARAMETERS, RobotGeometry
from chariot_model.modes import Decision, MODE_PARAMETERS, modes_from_params, Phase
from chariot_model.schema import nest
from chariot_ros.locomotion import (answer_trigger, CLEAR_FAULT_SERVICE, LOCOMOTION_QOS,
                                    LOCOMOTION_TOPIC, log_decision, report_status,
                                    requested_mode, RobotReport, STATE_TOPIC)
from chariot_ros.messages import imu_sample, joint_state_msg, odometry_msg
from chariot_ros.odom_tf import OdomTf
from chariot_ros.params import declare_all
from chariot_ros.process import ros_process

NODE_NAME = 'hw_bridge'
WARN_THROTTLE = 2.0     # [s]
SWITCH_INTERVAL = 0.0005  # [s] GIL switch interval: the control thread waits at most this
IMU_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
LOCOMOTION_PERIOD = 0.1   # [s] between locomotion_state reports (the gait node's timeout 0.5)
CLEAR_TIMEOUT = 1.0       # [s] of wall time for the control cycle to take a fault's clear


def _quaternion(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


class BridgeNode(LifecycleNode):
    """The ``hw_bridge`` lifecycle node (see the module docstring)."""

    def __init__(self, bus_factory: BusFactory = open_bus, **kwargs: Any) -> None:
        """
        Declare and validate the parameters; configure + activate with ``autostart``.

        With ``loop_process`` the control process calls ``bus_factory``: a module-level
        function (pickled), e.g. :func:`chariot_hw.loop_process.emulated_bus` for benches.
        """
        super().__init__(NODE_NAME, **kwargs)
        self._guard_change_state()
        self._hw_clock: Callable[[], float] = time.monotonic      # see set_timebase
        self._loop_sleep: Callable[[float], None] = time.sleep
        # the shared geometry and wheel mode, as the other nodes
        shared = nest(declare_all(self, ROBOT_PARAMETERS + WHEEL_MODE_PARAMETERS
                                  + MODE_PARAMETERS))
        values = declare_all(self, HW_PARAMETERS)
        self.robot: RobotGeometry = robot_from_params(shared)
        self.wheel_mode = (balance_from_params(shared), modes_from_params(shared))
        self.config: HwConfig = hw_from_params(values, self.robot)
        self.frames = frames_from_params(values)
        self._bus_factory = bus_factory
        self.bus: can.BusABC | None = None
        self.controller: Controller | ProcessController | None = None
        self.loop: ControlLoop | None = None          # the thread's loop (not loop_process)
        self.loop_process = self.config.loop_process
        self._active = False
        self._pub_joints: Any = None
        self._pub_odom: Any = None
        self._tf: OdomTf | None = None
        self._timer: Any = None
        self._switch_interval: float | None = None   # to restore when the loop is gone
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._diag_timer = self.create_timer(self.config.diagnostics_period, self._diagnostics)
        # a level change in the control cycle publishes at once (the cycle triggers this)
        self._diag_now = self.create_guard_condition(self._on_level_change)
        # the mode (active / safe / disabled) for the gait node's re-sync, latched
        self._pub_mode = self.create_publisher(
            String, 'bridge_mode',
            QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._mode_sent = ''
        self._wanted_mode: str | None = None     # what locomotion_mode asks for
        self.create_subscription(MultiDOFJointTrajectory, 'foot_targets', self._on_targets, 10)
        self.create_subscription(TwistStamped, 'cmd_vel_limited', self._on_cmd, 10)
        # best effort (an IMU driver's sensor-data QoS and a reliable publisher alike), the
        # sensor-data profile's depth 5: the balance law wants the newest sample, and a deeper
        # queue that a busy executor works through oldest first hands it samples up to 125 ms
        # old (50 deep: wheel mode fell in chariot-hil under load); dropped ones are old
        self.create_subscription(Imu, 'imu/data', self._on_imu, IMU_QOS)
        self.create_service(Trigger, '~/reset', self._on_reset)
        # wheel mode runs in the control cycle; its machine reports on locomotion_state
        self._pub_locomotion = self.create_publisher(DiagnosticStatus, STATE_TOPIC, 10)
        self._locomotion_timer = self.create_timer(LOCOMOTION_PERIOD, self._report_locomotion)
        self.create_subscription(String, LOCOMOTION_TOPIC, self._on_locomotion_mode,
                                 LOCOMOTION_QOS)
        # the gait node's ~/clear_fault asks this first (the machine runs in the cycle)
        self.create_service(Trigger, CLEAR_FAULT_SERVICE, self._on_clear_fault)
        self._status = 'unconfigured'
        self.add_on_set_parameters_callback(self._on_set_parameters)
        if self.config.autostart:
            if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
                self.trigger_activate()

    def _guard_change_state(self) -> None:
        """
        Refuse a ``~/change_state`` request for a transition the current state does not have.

        rclpy's lifecycle service raises RCLError for such an id out of the executor's spin,
        which ended the node's process (found by bench/bench_ros_fuzz.py); a request with a
        label it cannot resolve it refuses itself.  (rclpy's own attributes: the service
        and the state machine of LifecycleNodeMixin.)
        """
        service = self._service_change_state
        change = service.callback

        def checked(request: Any, response: Any) -> Any:
            available = {t[0] for t in self._state_machine.available_transitions}
            if not request.transition.label and request.transition.id not in available:
                self.get_logger().warn(
                    f'~/change_state: no transition {request.transition.id} from state '
                    f'{self._state_machine.current_state[1]} (available: '
                    f'{", ".join(str(t) for t in sorted(available))}); refused',
                    throttle_duration_sec=WARN_THROTTLE)
                response.success = False
                return response
            return change(request, response)
        service.callback = checked

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """
        Refuse ``use_sim_time`` at run time (the other parameters are read-only).

        Switched on without a /clock its timers stop: no joint_states, no /diagnostics (found
        by bench/bench_ros_fuzz.py).  It is set at start-up, as chariot-hil and the launch
        files do.
        """
        if any(p.name == 'use_sim_time' for p in params):
            return SetParametersResult(successful=False, reason='use_sim_time is set at '
                                       'start-up only: without /clock the outputs would stop')
        return SetParametersResult(successful=True)

    def set_timebase(self, clock: Callable[[], float],
                     loop_sleep: Callable[[float], None]) -> None:
        """
        Replace the wall clock [s] of the controller and its loop, and the loop's sleep.

        Only before configure (so not with ``autostart``); chariot-hil runs the bridge on the
        HIL time this way.
        """
        if self.controller is not None:
            raise RuntimeError('set_timebase: the bridge is already configured')
        self._hw_clock = clock
        self._loop_sleep = loop_sleep
        if self.loop_process:
            self.get_logger().info('loop_process off: the control loop runs on this '
                                   "process's timebase, in a thread")
            self.loop_process = False

    # -- lifecycle -------------------------------------------------------------------------

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        """Open the bus and check that every board answers."""
        cfg = self.config
        log = self.get_logger()
        try:
            missing = self._open_process() if self.loop_process else self._open_thread()
        except (can.CanError, OSError, ValueError, ControlProcessError) as exc:
            log.error(f'cannot open CAN {cfg.can_interface}:{cfg.can_channel}: {exc}')
            self._close_bus()
            self.controller = None
            self._status = f'configure failed: {exc}'
            return TransitionCallbackReturn.FAILURE
        if missing:
            log.error(f'boards not answering within {cfg.configure_timeout} s on '
                      f'{cfg.can_interface}:{cfg.can_channel}: {", ".join(missing)}')
            self._close_bus()
            self.controller = None
            self._status = f'configure failed: no heartbeat from {", ".join(missing)}'
            return TransitionCallbackReturn.FAILURE
        if not self.loop_process:
            assert isinstance(self.controller, Controller)
            # The control thread needs the GIL within a fraction of its period (default 5 ms).
            self._switch_interval = sys.getswitchinterval()
            sys.setswitchinterval(min(self._switch_interval, SWITCH_INTERVAL))
            self.loop = ControlLoop(self.controller.step, cfg.control_period,
                                    cfg.sched_priority, log=log.info, clock=self._hw_clock,
                                    sleep=self._loop_sleep)
        self._pub_joints = self.create_lifecycle_publisher(JointState, 'joint_states', 10)
        self._pub_odom = self.create_lifecycle_publisher(OdometryMsg, 'odom', 10)
        self._tf = OdomTf(self, self.frames, self.create_lifecycle_publisher)
        self._timer = self.create_timer(cfg.publish_period, self._publish)
        where = (f'control process {self.controller.pid}'
                 if isinstance(self.controller, ProcessController) else 'control thread')
        log.info(f'configured: {len(cfg.boards)} boards on {cfg.can_interface}:'
                 f'{cfg.can_channel} ({self._protocol_name()}; {where})')
        self._status = 'configured'
        return TransitionCallbackReturn.SUCCESS

    def _open_thread(self) -> list[str]:
        """Open the bus here; return the boards that sent no heartbeat."""
        cfg = self.config
        self.bus = self._bus_factory(cfg)
        controller = Controller(self.bus, self._hw_clock, cfg, self.robot,
                                wheel_mode=self.wheel_mode)
        controller.on_level_change = self._diag_now.trigger
        self.controller = controller
        if self._wanted_mode is not None:
            controller.offer_locomotion(self._wanted_mode)
        return controller.wait_for_boards(cfg.configure_timeout, time.sleep)

    def _open_process(self) -> list[str]:
        """Start the control process, which opens the bus; return the silent boards."""
        controller = ProcessController(self.config, self.robot, self._bus_factory,
                                       self._hw_clock, log=self.get_logger().info,
                                       wheel_mode=self.wheel_mode)
        controller.on_level_change = self._diag_now.trigger
        self.controller = controller
        if self._wanted_mode is not None:
            controller.offer_locomotion(self._wanted_mode)
        missing = controller.start()
        if missing:
            controller.close()
        return missing

    def _protocol_name(self) -> str:
        ctrl = self.controller
        if isinstance(ctrl, ProcessController):
            return ctrl.protocol_name
        return ctrl.protocol.path.name if ctrl is not None else ''

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        """Enable the drivers and start the control loop."""
        assert self.controller is not None
        self.controller.enable()
        if self.loop is not None:
            self.loop.start()
        self._active = True
        self._status = 'active'
        self.get_logger().info('active: motors enabled')
        return super().on_activate(state)

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        """Stop the control thread, send zero torque once and disable the drivers."""
        self._stop_driving()
        self._status = 'inactive'
        self.get_logger().info('inactive: zero torque sent, motors disabled')
        return super().on_deactivate(state)

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        """Close the bus."""
        self._teardown()
        self._status = 'unconfigured'
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        """Stop driving and close the bus."""
        self._stop_driving()
        self._teardown()
        self._status = 'finalized'
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: State) -> TransitionCallbackReturn:
        """Stop driving and close the bus after a failed transition."""
        self._stop_driving()
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def _stop_driving(self) -> None:
        self._active = False
        if self.loop is not None:
            self.loop.stop()
        if self.controller is not None and self.controller.mode is not Mode.DISABLED:
            self.controller.disable()

    def _teardown(self) -> None:
        if isinstance(self.controller, ProcessController):
            self.controller.close()
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None
        tf_pub = self._tf.publisher if self._tf is not None else None
        for pub in (self._pub_joints, self._pub_odom, tf_pub):
            if pub is not None:
                self.destroy_lifecycle_publisher(pub)
        self._pub_joints = self._pub_odom = self._tf = None
        self.controller = None
        self.loop = None
        if self._switch_interval is not None:    # the control thread is gone
            sys.setswitchinterval(self._switch_interval)
            self._switch_interval = None
        self._close_bus()

    def _close_bus(self) -> None:
        if self.bus is not None:
            self.bus.shutdown()
            self.bus = None

    def shutdown_bridge(self) -> None:
        """Leave the hardware safe whatever the state (process exit)."""
        self._stop_driving()
        self._teardown()

    # -- inputs ----------------------------------------------------------------------------

    def _on_targets(self, msg: MultiDOFJointTrajectory, info: Any) -> None:
        ctrl = self.controller
        if ctrl is None:
            return
        if not msg.points:
            if isinstance(ctrl, ProcessController):
                ctrl.reject('foot_targets without a point')
            else:
                ctrl.intake.reject('foot_targets without a point')
            return
        point = msg.points[0]
        positions = [(t.translation.x, t.translation.y, t.translation.z)
                     for t in point.transforms]
        velocities = [(v.linear.x, v.linear.y, v.linear.z) for v in point.velocities]
        sequence = info.get('publication_sequence_number') if isinstance(info, dict) else None
        verdict = ctrl.offer_targets(list(msg.joint_names), positions, velocities,
                                     sequence=sequence if isinstance(sequence, int) else None)
        if verdict is Verdict.REJECTED:
            extra = ''
            if 'second gait source' in ctrl.target_issue:
                extra = f' (publishers: {", ".join(self._target_publishers())})'
            self.get_logger().warn(f'foot_targets {ctrl.target_issue}{extra}',
                                   throttle_duration_sec=WARN_THROTTLE)
        elif verdict is Verdict.CLAMPED:
            self.get_logger().warn(f'foot_targets {ctrl.target_issue}',
                                   throttle_duration_sec=WARN_THROTTLE)

    def _target_publishers(self) -> list[str]:
        """Return the nodes publishing foot_targets (namespace/name)."""
        return self._publisher_names('foot_targets')

    def _publisher_names(self, name: str) -> list[str]:
        """Return the nodes publishing topic ``name`` (namespace/name)."""
        topic = self.resolve_topic_name(name)
        return [f'{p.node_namespace.rstrip("/")}/{p.node_name}'
                for p in self.get_publishers_info_by_topic(topic)]

    def _on_cmd(self, msg: TwistStamped) -> None:
        ctrl = self.controller
        if ctrl is not None and not ctrl.offer_wheels(msg.twist.linear.x, msg.twist.angular.z):
            self.get_logger().warn('non-finite cmd_vel_limited ignored',
                                   throttle_duration_sec=WARN_THROTTLE)

    def _on_imu(self, msg: Imu, info: Any) -> None:
        ctrl = self.controller
        if ctrl is None:
            return
        sequence = info.get('publication_sequence_number') if isinstance(info, dict) else None
        if not ctrl.offer_imu(imu_sample(msg), sequence if isinstance(sequence, int) else None):
            issue = ctrl.imu_intake.issue
            extra = ''
            if 'second publisher' in issue:
                extra = f' (publishers: {", ".join(self._publisher_names("imu/data"))})'
            self.get_logger().warn(f'imu/data {issue}{extra}',
                                   throttle_duration_sec=WARN_THROTTLE)

    def _report_locomotion(self) -> None:
        """Report the control cycle's wheel-mode machine on locomotion_state."""
        ctrl = self.controller
        snap = ctrl.snapshot if ctrl is not None else None
        report = snap.locomotion if snap is not None else None
        if report is None or not self._active:
            speed = snap.odom.v if snap is not None and self._active else 0.0
            report = RobotReport(phase=Phase.WALK if report is None else report.phase,
                                 speed=speed if math.isfinite(speed) else 0.0,
                                 available=False, note=f'hw_bridge not active ({self._status})')
        self._pub_locomotion.publish(report_status(report))

    def _on_locomotion_mode(self, msg: String) -> None:
        wanted = requested_mode(msg.data)
        if wanted is None:
            self.get_logger().warn(f'locomotion_mode {msg.data!r} unknown: ignored',
                                   throttle_duration_sec=WARN_THROTTLE)
            return
        self._wanted_mode = wanted
        if self.controller is not None:
            self.controller.offer_locomotion(wanted)

    def _on_clear_fault(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        """
        ``locomotion_clear_fault``: clear the cycle's wheel-mode fault (in the hold only).

        Carried to the control cycle (the control process's, through its pipe, with
        ``loop_process``) and answered with the machine's decision: cleared, or why not (not
        in the hold; the bridge not active, or its safe state latched: ``~/reset`` first).
        """
        ctrl = self.controller
        if ctrl is None or not self._active:
            decision = Decision(False, f'hw_bridge not active ({self._status})')
        elif ctrl.request_clear_fault(timeout=CLEAR_TIMEOUT):
            decision = ctrl.clear_answer
        else:
            decision = Decision(False, f'the control loop did not take the clear within '
                                f'{CLEAR_TIMEOUT:g} s: nothing cleared')
        log_decision(self.get_logger(), CLEAR_FAULT_SERVICE, decision)
        return answer_trigger(decision, response)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        ctrl = self.controller
        if ctrl is None or not self._active:
            response.success, response.message = False, f'not active ({self._status})'
            return response
        was = ctrl.reason if ctrl.mode is Mode.SAFE else ''
        done = ctrl.request_reset(timeout=20 * self.config.control_period)
        refused = ctrl.reset_refusal if done else ''
        response.success = done and not refused
        if refused:
            response.message = f'reset refused: {refused}'
        elif done:
            response.message = f'reset; was: {was}' if was else 'reset (no latched fault)'
        else:
            response.message = 'control loop did not take the reset'
        self.get_logger().info(f'~/reset: {response.message}')
        return response

    # -- outputs ---------------------------------------------------------------------------

    def _publish(self) -> None:
        ctrl = self.controller
        if ctrl is None or not self._active or self._pub_joints is None:
            return
        snap = ctrl.snapshot
        if snap.t == 0.0:
            return
        stamp = self.get_clock().now().to_msg()
        self._pub_joints.publish(joint_state_msg(stamp, snap.names, snap.position,
                                                 snap.velocity, snap.effort))
        wheels = snap.odom
        odom = odometry_msg(stamp, (wheels.x, wheels.y, 0.0), _quaternion(wheels.yaw),
                            (wheels.v, 0.0, 0.0), (0.0, 0.0, wheels.omega), self.frames,
                            known=wheels.known)
        self._pub_odom.publish(odom)
        if self._tf is not None:
            self._tf.publish(odom)

    def _on_level_change(self) -> None:
        """Publish /diagnostics and the mode at once (triggered by the control cycle)."""
        self._diagnostics()
        ctrl = self.controller
        mode = ctrl.snapshot.bridge_mode if ctrl is not None else 'unconfigured'
        if mode != self._mode_sent:
            self._mode_sent = mode
            self._pub_mode.publish(String(data=mode))

    def _diagnostics(self) -> None:
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        ctrl = self.controller
        if ctrl is None:
            status = DiagnosticStatus(name=f'{NODE_NAME}: bridge', hardware_id='can',
                                      level=DiagnosticStatus.WARN, message=self._status)
            msg.status = [status]
            self._pub_diag.publish(msg)
            return
        snap = ctrl.snapshot
        msg.status = [self._bridge_status(snap), self._imu_status(ctrl)] + \
            self._board_statuses(snap)
        self._pub_diag.publish(msg)

    def _imu_status(self, ctrl: Controller | ProcessController) -> DiagnosticStatus:
        """Return the IMU's status: fresh / stale / missing, rejections, imu/data's publishers."""
        intake = ctrl.imu_intake
        values = intake.report(self._hw_clock())
        publishers = self._publisher_names('imu/data')
        values['imu_publishers'] = ', '.join(publishers)
        status = DiagnosticStatus(name=f'{NODE_NAME}: imu', hardware_id='imu/data')
        problems = []
        if values['imu'] != 'fresh':
            problems.append(f'IMU {values["imu"]} (imu_timeout {intake.timeout:g} s)')
        if len(publishers) > 1:
            problems.append(f'imu/data has {len(publishers)} publishers: '
                            + ', '.join(publishers))
        if intake.source_fault:
            problems.append(intake.source_fault)
        status.level = DiagnosticStatus.WARN if problems else DiagnosticStatus.OK
        status.message = '; '.join(problems) if problems else 'fresh'
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status

    def _bridge_status(self, snap: Snapshot) -> DiagnosticStatus:
        cfg = self.config
        status = DiagnosticStatus(name=f'{NODE_NAME}: bridge',
                                  hardware_id=f'{cfg.can_interface}:{cfg.can_channel}')
        status.level = bytes([snap.level])
        ctrl = self.controller
        if isinstance(ctrl, ProcessController) and ctrl.failure:
            status.message = f'CONTROL PROCESS DIED: {ctrl.failure}'
        elif snap.mode is Mode.SAFE:
            kind = snap.safe_kind.value if snap.safe_kind is not None else 'damping'
            if snap.isolated:
                kind = f'board {", ".join(n for n, _ in snap.isolated)} isolated, the rest hold'
            status.message = f'SAFE STATE ({kind}, latched; ~/reset): {snap.reason}'
        elif not self._active:
            status.message = self._status
        elif snap.waiting_for_targets:
            status.message = 'active, holding: waiting for foot_targets'
        else:
            status.message = 'active'
        stats = self._loop_stats()
        values = {'mode': snap.mode.value, 'reason': snap.reason, 'bus_state': snap.bus_state,
                  'lifecycle': self._status,
                  'safe_state': snap.safe_kind.name.lower() if snap.safe_kind else '',
                  'isolated_boards': ' '.join(n for n, _ in snap.isolated),
                  'bridge_mode': snap.bridge_mode,
                  'last_target_issue': snap.target_issue,
                  'foot_targets_publishers': ', '.join(self._target_publishers())}
        values.update({k: str(v) for k, v in snap.counters.items()})
        if stats is not None:
            values.update({'loop_cycles': str(stats.cycles), 'loop_overruns': str(stats.overruns),
                           'loop_late_max_ms': f'{stats.late_max * 1e3:.3f}',
                           'loop_late_mean_ms': f'{stats.late_mean * 1e3:.3f}',
                           'sched_fifo': str(stats.realtime)})
        values['loop_process'] = str(isinstance(ctrl, ProcessController))
        if isinstance(ctrl, ProcessController):
            values['control_pid'] = str(ctrl.pid)
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status

    def _loop_stats(self) -> LoopStats | None:
        """Return the control loop's cadence (from the control process with loop_process)."""
        if isinstance(self.controller, ProcessController):
            return self.controller.stats
        return self.loop.stats if self.loop is not None else None

    def _board_statuses(self, snap: Snapshot) -> list[DiagnosticStatus]:
        out = []
        isolated = {name for name, _ in snap.isolated}
        actions = dict(zip((name for name, _ in snap.board_names), snap.board_actions,
                           strict=True))
        for board in snap.boards:
            message = (f'ISOLATED: {board.message}' if board.name in isolated
                       else board.message)
            status = DiagnosticStatus(name=f'{NODE_NAME}: board {board.name}',
                                      hardware_id=f'board 0x{board.board_id:02x}',
                                      level=bytes([board.level]), message=message)
            values = {'feedback_rate_hz': f'{board.feedback_rate:.1f}',
                      'feedback_frames': str(board.feedback_frames),
                      'heartbeat_frames': str(board.heartbeat_frames),
                      'malformed_frames': str(board.malformed),
                      'missed_cycles': str(board.missed_cycles), 'lost': str(board.lost),
                      'encoder_jumps': str(board.jumps), 'fault_bits': board.fault_bits,
                      'isolated': str(board.name in isolated),
                      'safe_action': actions.get(board.name, ''),
                      'bus_state': snap.bus_state}
            status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
            out.append(status)
        return out


def main(args: list[str] | None = None, bus_factory: BusFactory = open_bus) -> int:
    """Run the bridge until shut down; exit code 1 for invalid parameters."""
    with ros_process(NODE_NAME, args) as status:
        node = None
        executor = SingleThreadedExecutor()
        try:
            node = BridgeNode(bus_factory=bus_factory)
            executor.add_node(node)
            executor.spin()
        finally:
            if node is not None:
                node.shutdown_bridge()
                node.destroy_node()
            executor.shutdown()
    return status.code


if __name__ == '__main__':
    sys.exit(main())
