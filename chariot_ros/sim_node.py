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
from trajectory_msgs.msg import MultiDOFJointTrajectory

from chariot_model.feet import FootTarget
from chariot_model.frames import frames_from_params
from chariot_model.geometry import robot_from_params, ROBOT_PARAMETERS
from chariot_model.imu import check_rate, imu_from_params, ImuModel
from chariot_model.schema import nest
from chariot_ros.messages import joint_state_msg
from chariot_ros.params import declare_all
from chariot_ros.process import ros_process
from chariot_ros.sim_outputs import SimOutputs
from chariot_sim.params import sim_from_params, SIM_PARAMETERS
from chariot_sim.physics import ChariotSim

NODE_NAME = 'sim'
WARN_THROTTLE = 2.0   # [s] between repeated warnings of one kind


class SimNode(Node):
    """PyBullet simulation of Chariot 3 as a ROS node (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        """Declare and validate the parameters, build the world, create the topics."""
        super().__init__(NODE_NAME, **kwargs)
        shared = declare_all(self, ROBOT_PARAMETERS)   # the shared geometry, as the gait node's
        values = declare_all(self, SIM_PARAMETERS)
        self.robot = robot_from_params(nest(shared))
        self.params = sim_from_params(values)
        self.rtf = float(values['real_time_factor'])
        self.publish_period = float(values['publish_period'])
        self.diagnostics_period = float(values['diagnostics_period'])
        imu = imu_from_params(values)
        check_rate(imu, self.params.physics_dt)
        self.imu = ImuModel(imu, self.robot.imu_offset)
        self.sim = ChariotSim(self.robot, self.params)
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
        if not self.sim.set_wheels(msg.twist.linear.x, msg.twist.angular.z):
            self._warn('cmd', 'non-finite cmd_vel_limited ignored')

    # -- outputs -----------------------------------------------------------------------

    def step(self) -> None:
        """Advance the physics one step; publish the IMU samples it releases."""
        self.sim.step()
        samples = self.imu.update(self.sim.t, self.sim.body_state)
        if samples:
            self.outputs.publish_imu(self.sim.t, samples)

    def publish_state(self) -> None:
        """Publish joint_states, odom and (with use_sim_time) /clock."""
        stamp = self.outputs.publish_state(self.sim.t, self.sim.base())
        joints = self.sim.joints()
        self._pub_joints.publish(joint_state_msg(stamp, joints.names, joints.position,
                                                 joints.velocity, joints.effort))

    def publish_diagnostics(self) -> None:
        """Publish the sim's status on /diagnostics."""
        status = DiagnosticStatus(name='sim: physics', hardware_id='pybullet')
        warn = self.sim.holding or self.sim.wheels_stopped()
        status.level = DiagnosticStatus.WARN if warn else DiagnosticStatus.OK
        status.message = ('inputs timed out: legs hold, wheels stopped' if warn else 'running')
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
                  'imu_published': str(self.outputs.imu_published)}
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
