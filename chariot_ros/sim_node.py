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
The sim node ``sim``: Chariot 3 in PyBullet, driven by the gait node's outputs.

Topics (relative names, so namespaces and remapping apply):

- ``foot_targets`` (in): trajectory_msgs/MultiDOFJointTrajectory in ``base_link`` (joint
  names = leg names, one point: ``transforms[i].translation`` the foot target with the ground
  at ``z = -wheel_radius``, ``velocities[i].linear`` its feed-forward velocity)
- ``cmd_vel_limited`` (in): geometry_msgs/TwistStamped, the body velocity for the wheels
- ``joint_states``: sensor_msgs/JointState, ``<leg>_yaw``, ``<leg>_hip``, ``<leg>_knee`` for
  each leg and ``wheel_left``, ``wheel_right`` (rad, rad/s, N m)
- ``odom``: nav_msgs/Odometry, ``odom`` -> ``base_link``, ground truth, with the
  covariances of ``pose_covariance_diagonal`` / ``twist_covariance_diagonal``
- ``imu/data``: sensor_msgs/Imu in ``imu_link`` (REP 145): the IMU model
  (:mod:`chariot_model.imu`, the ``imu.*`` parameters: noise, bias, latency) run on the
  physics every step, ``imu.rate_hz`` samples per second of sim time
- ``/tf``: the same ``odom`` -> ``base_link`` with the same stamp (``enable_odom_tf``; frame
  IDs ``tf_prefix`` + ``odom_frame_id`` / ``base_frame_id``; off where tf2_msgs is missing)
- ``robot_description``: std_msgs/String (transient local), the URDF
- ``/diagnostics``: diagnostic_msgs/DiagnosticArray
- ``/clock``: rosgraph_msgs/Clock, when ``use_sim_time`` is true (the node is the clock)
- ``~/ground_truth``: diagnostic_msgs/DiagnosticStatus, the body's tilt, pitch and ground
  contacts (:mod:`chariot_ros.sim_outputs`)
- ``~/inject_fault`` (in, std_msgs/String, ``/sim/inject_fault``): the IMU's fault commands
  of :mod:`chariot_hw.injection` (``imu silent``: the robot's IMU stops, on ``imu/data`` and
  for the balance law; ``imu nan``: its samples carry NaN; ``clear imu`` / ``clear all``:
  healthy again); a board command is logged and ignored (the sim node has no boards:
  chariot-hil has), a malformed one logged and ignored
- ``locomotion_mode`` (in, std_msgs/String, transient local, from the gait node): followed
  as the requests of the robot's own mode machine, run with the balance law and the kickstand
  by :class:`chariot_sim.wheel_mode.WheelModeDriver` (the code chariot-scenario runs) every
  ``wheel_mode.control_period`` on the pitch and pitch rate of the IMU model's samples (the
  ones published on ``imu/data``) and the wheel encoders; in its wheel-mode phases the legs
  move in joint space and ``foot_targets`` are not used, ``cmd_vel_limited`` is the balance
  law's command; in ``settle`` the machine reads the gait's swings from ``foot_targets`` (a
  leg whose target does not support: :func:`chariot_model.feet.gait_swinging`) and every foot
  down from the physics' contacts.  Wheel mode needs ``wheel_mode_physics: true`` (round
  wheels, no default damping); without it the robot stays on its legs and says so.
- ``locomotion_state``: diagnostic_msgs/DiagnosticStatus, the machine's mode, phase, latched
  fault and what it measured (:mod:`chariot_ros.locomotion`), every ``publish_period``
- ``locomotion_clear_fault`` (service, std_srvs/Trigger, called by the gait node's
  ``~/clear_fault``): clears the machine's latched fault in the hold; then it follows
  ``locomotion_mode``'s leg_wheel out of the hold

The physics runs in the main loop, paced to ``real_time_factor`` times the wall clock; with
``use_sim_time`` every stamp is the simulated time.  Parameters: the ``sim:`` section of
``config/chariot3.yaml`` and the shared ``robot.*`` geometry.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TwistStamped
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from chariot_hw.injection import ImuFault, InjectionError, parse_injection
from chariot_model.balance import balance_from_params, WHEEL_MODE_PARAMETERS
from chariot_model.feet import FootTarget, gait_swinging
from chariot_model.frames import frames_from_params
from chariot_model.geometry import robot_from_params, ROBOT_PARAMETERS
from chariot_model.imu import check_rate, imu_from_params, ImuModel, ImuSample
from chariot_model.modes import GAIT_PHASES, Mode, MODE_PARAMETERS, modes_from_params, Phase
from chariot_model.schema import nest
from chariot_ros.locomotion import (answer_trigger, CLEAR_FAULT_SERVICE, LOCOMOTION_QOS,
                                    LOCOMOTION_TOPIC, report_status, requested_mode,
                                    RobotReport, STATE_TOPIC)
from chariot_ros.messages import joint_state_msg
from chariot_ros.params import declare_all
from chariot_ros.process import ros_process
from chariot_ros.sim_outputs import SimOutputs
from chariot_sim.params import sim_from_params, SIM_PARAMETERS
from chariot_sim.physics import ChariotSim
from chariot_sim.wheel_mode import WheelModeDriver

NODE_NAME = 'sim'
WARN_THROTTLE = 2.0   # [s] between repeated warnings of one kind


class SimNode(Node):
    """PyBullet simulation of Chariot 3 as a ROS node (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        """Declare and validate the parameters, build the world, create the topics."""
        super().__init__(NODE_NAME, **kwargs)
        # the shared geometry and wheel mode, as the gait node's
        shared = nest(declare_all(self, ROBOT_PARAMETERS + WHEEL_MODE_PARAMETERS
                                  + MODE_PARAMETERS))
        values = declare_all(self, SIM_PARAMETERS)
        self.robot = robot_from_params(shared)
        self.params = sim_from_params(values)
        self.rtf = float(values['real_time_factor'])
        self.publish_period = float(values['publish_period'])
        self.diagnostics_period = float(values['diagnostics_period'])
        imu = imu_from_params(values)
        check_rate(imu, self.params.physics_dt)
        self.imu = ImuModel(imu, self.robot.imu_offset)
        self.sim = ChariotSim(self.robot, self.params)
        self.driver = WheelModeDriver(self.sim, self.robot, balance_from_params(shared),
                                      modes_from_params(shared), imu)
        self._physics_steps = 0
        self.imu_fault = ImuFault()             # /sim/inject_fault's IMU commands
        self.body_contacts = 0                  # physics steps with the body on the ground
        self._command = (0.0, 0.0, -math.inf)   # cmd_vel_limited: v, omega, sim time
        self._sample: ImuSample | None = None     # the newest finite IMU sample released
        self._unused_targets = 0            # foot_targets set aside in wheel-mode phases
        self._gait_swinging = False         # the last foot_targets show a leg off the ground
        self._wanted: str | None = None     # the mode locomotion_mode asks for
        self._refusal = ''                  # the reason of the last refused request
        self._leg_names = list(self.robot.leg_names)
        self._clamped = 0
        self._ignored = 0
        self._last_warn: dict[str, float] = {}
        self._measured_rtf = 0.0
        self.outputs = SimOutputs(self, self.sim.urdf, self.sim.base().position,
                                  frames_from_params(values))
        self._pub_joints = self.create_publisher(JointState, 'joint_states', 10)
        self.create_subscription(MultiDOFJointTrajectory, 'foot_targets', self._on_targets, 10)
        self.create_subscription(TwistStamped, 'cmd_vel_limited', self._on_cmd, 10)
        self.create_subscription(String, LOCOMOTION_TOPIC, self._on_mode, LOCOMOTION_QOS)
        self.create_subscription(String, '~/inject_fault', self._on_inject, 10)
        self.create_service(Trigger, CLEAR_FAULT_SERVICE, self._on_clear_fault)
        self._pub_state = self.create_publisher(DiagnosticStatus, STATE_TOPIC, 10)
        if not self.params.wheel_mode_physics:
            self.get_logger().info('wheel_mode_physics is false: leg-wheel mode only')
        self.get_logger().info(
            f'sim up: terrain {self.params.terrain}, physics {self.params.physics_dt * 1e3:g} ms'
            f', real_time_factor {self.rtf:g}, use_sim_time {self.outputs.sim_time}')

    # -- inputs ------------------------------------------------------------------------

    def _warn(self, key: str, message: str) -> None:
        now = time.monotonic()
        if now - self._last_warn.get(key, -math.inf) >= WARN_THROTTLE:
            self._last_warn[key] = now
            self.get_logger().warning(message)

    def _on_targets(self, msg: MultiDOFJointTrajectory) -> None:
        if self.driver.phase not in GAIT_PHASES:     # the legs move in joint space
            self._unused_targets += 1
            return
        if not msg.points:
            self._warn('empty', 'foot_targets without a point: ignored')
            return
        point = msg.points[0]
        current = self.sim.targets()
        targets = list(current)
        for i, name in enumerate(msg.joint_names):
            if name not in self._leg_names or i >= len(point.transforms):
                continue
            pos = point.transforms[i].translation
            vel = point.velocities[i].linear if i < len(point.velocities) else None
            vx, vy, vz = (vel.x, vel.y, vel.z) if vel is not None else (0.0, 0.0, 0.0)
            targets[self._leg_names.index(name)] = FootTarget(pos.x, pos.y, pos.z, vx, vy, vz)
        self._gait_swinging = gait_swinging(targets, self.robot)
        report = self.sim.set_targets(targets)
        if report.clamped:
            self._clamped += 1
            self._warn('clamped', 'foot targets out of the workspace or reach, clamped: '
                       + '; '.join(c for c in report.causes if 'clamped' in c))
        if report.ignored:
            self._ignored += 1
            self._warn('ignored', 'foot targets rejected (last good target holds): '
                       + '; '.join(c for c in report.causes if 'clamped' not in c))

    def _on_cmd(self, msg: TwistStamped) -> None:
        v, omega = msg.twist.linear.x, msg.twist.angular.z
        if not (math.isfinite(v) and math.isfinite(omega)):
            self._warn('cmd', 'non-finite cmd_vel_limited ignored')
            return
        self._command = (v, omega, self.sim.t)
        if self.driver.phase in GAIT_PHASES:
            self.sim.set_wheels(v, omega)

    def _on_inject(self, msg: String) -> None:
        """Apply an IMU fault command; a board command or a malformed one: logged, ignored."""
        log = self.get_logger()
        try:
            injection = parse_injection(msg.data, None)
        except InjectionError as exc:
            log.error(f'inject_fault {msg.data!r} ignored: {exc}')
            return
        if not self.imu_fault.apply(injection):
            log.warning(f'inject_fault {msg.data!r} ignored: the sim node has no boards '
                        '(chariot-hil has; here only the IMU commands apply)')
            return
        log.warning(f'inject_fault: {injection} at sim time {self.sim.t:.3f} s (imu fault: '
                    f'{self.imu_fault.fault or "none"})')

    def _on_mode(self, msg: String) -> None:
        """Follow ``locomotion_mode``: the mode the robot's machine is asked for from now on."""
        wanted = requested_mode(msg.data)
        if wanted is None:
            self.get_logger().warning(f'locomotion_mode {msg.data!r} unknown: ignored')
            return
        if wanted == Mode.WHEEL.value and not self.params.wheel_mode_physics:
            self.get_logger().error(
                'locomotion_mode asks for wheel mode, but wheel_mode_physics is false (the '
                'walking physics cannot balance): staying on the legs')
            return
        self._wanted = wanted
        self._follow()

    def _on_clear_fault(self, request: Trigger.Request,
                        response: Trigger.Response) -> Trigger.Response:
        """``locomotion_clear_fault``: clear the machine's latched fault (in the hold only)."""
        decision = self.driver.machine.clear_fault()
        self.get_logger().info(f'{CLEAR_FAULT_SERVICE}: {decision.reason}')
        return answer_trigger(decision, response)

    def _follow(self) -> None:
        """
        Ask the machine for the wanted mode while it is not in it or on its way there.

        Asked again every control period: a request refused while a transition runs (a sim
        restarted under a gait node in wheel mode) is served once it ended; a refusal is
        logged when its reason changes.
        """
        machine = self.driver.machine
        if self._wanted is None or (requested_mode(machine.mode.value) == self._wanted and
                                    machine.phase is not Phase.HOLD):
            return
        decision = self.driver.request(self._wanted)
        log = self.get_logger()
        if decision.accepted:
            log.info(f'locomotion_mode -> {self._wanted}: {decision.reason}')
            self._refusal = ''
        elif decision.reason != self._refusal:
            self._refusal = decision.reason
            log.warning(f'locomotion_mode -> {self._wanted} refused: {decision.reason}')

    def _wheel_command(self) -> tuple[float, float]:
        """Return the latest cmd_vel_limited, zero when older than ``target_timeout``."""
        v, omega, t = self._command
        if self.sim.t - t > self.params.target_timeout:
            return 0.0, 0.0
        return v, omega

    def _control_tick(self) -> None:
        """One control period of the mode machine (and of the balance law while it acts)."""
        driver, sim = self.driver, self.sim
        self._follow()
        if driver.phase in GAIT_PHASES:
            # the gait's swings as its foot targets show them: settle's grace (no swing for
            # settle_grace) counts only while every leg supports
            records = driver.gait_step(self._gait_swinging, driver.control_period)
        else:
            records = driver.tick(*self._wheel_command())
            if driver.walking():               # back on the legs: the foot targets again
                sim.release_legs()
                ground = self.robot.ground_z
                sim.set_targets([FootTarget(x, y, ground) for x, y, _ in sim.foot_positions()])
                sim.set_wheels(0.0, 0.0)
        for record in records:
            self.get_logger().info(f'{record.source} -> {record.target} after '
                                   f'{record.duration:.3f} s ({record.cause})')

    # -- outputs -----------------------------------------------------------------------

    def step(self) -> None:
        """Advance the physics one step; publish the IMU samples it releases (as injected)."""
        if self._physics_steps % self.driver.control_steps == 0:
            self._control_tick()
        self._physics_steps += 1
        self.sim.step()
        self.body_contacts += self.sim.body_ground_contact()
        samples = self.imu_fault.filter(self.imu.update(self.sim.t, self.sim.body_state))
        if samples:
            self.outputs.publish_imu(self.sim.t, samples)
            newest = self.driver.sample = samples[-1]        # the balance law's measurement
            if not self.imu_fault.fault or newest.is_finite():
                self._sample = newest         # locomotion_state's pitch: a finite one

    def report(self) -> RobotReport:
        """Return the robot's mode machine and what it measured (``locomotion_state``)."""
        driver = self.driver
        sample = self._sample
        available = self.params.wheel_mode_physics
        return RobotReport(
            phase=driver.phase, fault=driver.machine.fault, speed=driver.speed(),
            feet_down=driver.inputs.feet_down, legs_tucked=driver.legs_tucked(),
            still=driver.inputs.still,
            pitch=sample.pitch if sample is not None else 0.0, available=available,
            note='' if available else 'the sim runs without wheel_mode_physics: it cannot '
            'balance (start it with wheel_mode_physics: true)')

    def publish_state(self) -> None:
        """Publish joint_states, odom and (with use_sim_time) /clock."""
        base = self.sim.base()
        stamp = self.outputs.publish_state(self.sim.t, base)
        self.outputs.publish_ground_truth(self.sim.t, base, self.body_contacts)
        joints = self.sim.joints()
        self._pub_joints.publish(joint_state_msg(stamp, joints.names, joints.position,
                                                 joints.velocity, joints.effort))
        self._pub_state.publish(report_status(self.report()))

    def publish_diagnostics(self) -> None:
        """Publish the sim's status on /diagnostics."""
        status = DiagnosticStatus(name='sim: physics', hardware_id='pybullet')
        fault = self.driver.machine.fault
        walking = self.driver.phase in GAIT_PHASES
        warn = walking and (self.sim.holding or self.sim.wheels_stopped())
        status.level = DiagnosticStatus.WARN if warn or fault else DiagnosticStatus.OK
        status.message = ('inputs timed out: legs hold, wheels stopped' if warn else 'running')
        if fault is not None:
            status.message = f'kickstand: {fault}; on the legs (leg-wheel hold)'
        base = self.sim.base()
        values = {'sim_time': f'{self.sim.t:.3f}', 'real_time_factor': f'{self.rtf:g}',
                  'measured_real_time_factor': f'{self._measured_rtf:.2f}',
                  'terrain': self.params.terrain, 'legs_holding': str(self.sim.holding),
                  'wheels_stopped': str(self.sim.wheels_stopped()),
                  'clamped_target_messages': str(self._clamped),
                  'ignored_target_messages': str(self._ignored),
                  'tilt_deg': f'{math.degrees(base.tilt):.2f}',
                  'feet_in_contact': str(sum(self.sim.foot_contacts())),
                  'imu_rate_hz': f'{self.imu.params.rate_hz:g}',
                  'imu_published': str(self.outputs.imu_published),
                  'imu_fault': self.imu_fault.fault or 'none',
                  'locomotion_mode': self.driver.machine.mode.value,
                  'locomotion_phase': self.driver.phase.value,
                  'mode_fault': fault or '',
                  'foot_targets_unused_wheel_mode': str(self._unused_targets)}
        self.outputs.publish_status(self.sim.t, status, values)

    # -- the loop ----------------------------------------------------------------------

    def run(self, executor: SingleThreadedExecutor) -> None:
        """Step the physics, serve callbacks and publish, paced to ``real_time_factor``."""
        dt = self.params.physics_dt
        batch = max(1, round(self.publish_period / dt))
        diag_every = max(1, round(self.diagnostics_period / (batch * dt)))
        wall0 = time.monotonic()
        sim0 = self.sim.t
        k = 0
        while rclpy.ok(context=self.context):
            executor.spin_once(timeout_sec=0.0)
            for _ in range(batch):
                self.step()
            self.publish_state()
            k += 1
            elapsed = time.monotonic() - wall0
            if elapsed > 0.0:
                self._measured_rtf = (self.sim.t - sim0) / elapsed
            if k % diag_every == 0:
                self.publish_diagnostics()
            ahead = (self.sim.t - sim0) / self.rtf - (time.monotonic() - wall0)
            deadline = time.monotonic() + ahead
            while ahead > 0.0:   # serve callbacks while waiting for the wall clock
                executor.spin_once(timeout_sec=min(ahead, 0.005))
                ahead = deadline - time.monotonic()

    def destroy_node(self) -> None:
        """Disconnect the physics, then destroy the node."""
        self.sim.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Run the sim node until shut down; exit code 1 for invalid parameters."""
    with ros_process(NODE_NAME, args) as status:
        node = None
        executor = SingleThreadedExecutor()
        try:
            node = SimNode()
            executor.add_node(node)
            node.run(executor)
        finally:
            executor.shutdown()
            if node is not None:
                node.destroy_node()
    return status.code


if __name__ == '__main__':
    sys.exit(main())
