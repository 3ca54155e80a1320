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
What a simulated robot publishes besides its joints, for the sim node and chariot-hil alike.

``robot_description`` (std_msgs/String, transient local: the URDF), ``odom``
(nav_msgs/Odometry, the ground truth from the start pose, ``odom`` -> ``base_link``),
``/clock`` (rosgraph_msgs/Clock, only with ``use_sim_time``: the simulation is the clock),
``/diagnostics``, and ``odom`` again on ``/tf`` (:mod:`chariot_ros.odom_tf`), all stamped
with the simulated time under ``use_sim_time``, else the node's clock.  ``imu/data``
(sensor_msgs/Imu in ``imu_link``, REP 145) carries the samples of the IMU model
(:class:`chariot_model.imu.ImuModel`, run on the sim clock by its owner): each stamped with its
measurement time (under ``use_sim_time``; else the node clock less the sample's age).
``~/ground_truth`` (diagnostic_msgs/DiagnosticStatus, ``/sim/ground_truth``: what only the
physics knows, for benches and tests; with every odom): ``sim_time`` [s], ``tilt_deg``,
``pitch_deg`` (the body's, nose down positive) and ``body_contacts``, the physics steps so far
in which the body touched the ground (it never should: a count, so no contact between two
messages is missed).  One class, so the two nodes that stand for the robot in simulation
cannot drift apart.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
import math

from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import String

from chariot_model.frames import Frames
from chariot_model.imu import ImuSample, pitch_of
from chariot_ros.messages import imu_msg, odometry_msg, stamp_msg
from chariot_ros.odom_tf import OdomTf
from chariot_sim.physics import BaseState

GROUND_TRUTH_TOPIC = '~/ground_truth'
GROUND_TRUTH_NAME = 'sim: ground truth'


def ground_truth_odometry(base: BaseState, start: Sequence[float], stamp: TimeMsg,
                          frames: Frames) -> Odometry:
    """Return the simulated body as nav_msgs/Odometry, ``odom`` (the start) -> ``base_link``."""
    position = (base.position[0] - start[0], base.position[1] - start[1], base.position[2])
    return odometry_msg(stamp, position, base.orientation, base.linear, base.angular, frames)


class SimOutputs:
    """The publishers of a simulated robot (see the module docstring)."""

    def __init__(self, node: Node, urdf: str, start: Sequence[float], frames: Frames) -> None:
        """Create the publishers on ``node``; publish the URDF once (latched)."""
        self.node = node
        self.frames = frames
        self.sim_time = bool(node.get_parameter('use_sim_time').value)
        self.start = tuple(start)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._description = node.create_publisher(String, 'robot_description', latched)
        self._description.publish(String(data=urdf))
        self._odom = node.create_publisher(Odometry, 'odom', 10)
        self._tf = OdomTf(node, frames)
        self._diag = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._clock = node.create_publisher(Clock, '/clock', 10) if self.sim_time else None
        self._imu = node.create_publisher(Imu, 'imu/data', 50)
        self.imu_published = 0
        self._truth = node.create_publisher(DiagnosticStatus, GROUND_TRUTH_TOPIC, 10)

    def stamp(self, sim_t: float) -> TimeMsg:
        """Return the stamp of outputs: ``sim_t`` [s] with use_sim_time, else the node clock."""
        if self.sim_time:
            return stamp_msg(sim_t)
        return self.node.get_clock().now().to_msg()

    def publish_state(self, sim_t: float, base: BaseState) -> TimeMsg:
        """Publish /clock (with use_sim_time) and the ground-truth odom; return the stamp."""
        stamp = self.stamp(sim_t)
        if self._clock is not None:
            self._clock.publish(Clock(clock=stamp))
        odom = ground_truth_odometry(base, self.start, stamp, self.frames)
        self._odom.publish(odom)
        self._tf.publish(odom)
        return stamp

    def publish_ground_truth(self, sim_t: float, base: BaseState, body_contacts: int) -> None:
        """Publish ``~/ground_truth``: tilt, pitch, the body's ground-contact step count."""
        values = {'sim_time': f'{sim_t:.4f}', 'tilt_deg': f'{math.degrees(base.tilt):.3f}',
                  'pitch_deg': f'{math.degrees(pitch_of(base.orientation)):.3f}',
                  'body_contacts': str(body_contacts)}
        self._truth.publish(DiagnosticStatus(
            level=DiagnosticStatus.ERROR if body_contacts else DiagnosticStatus.OK,
            name=GROUND_TRUTH_NAME, message='body touched the ground' if body_contacts else
            'ok', hardware_id='pybullet',
            values=[KeyValue(key=k, value=v) for k, v in values.items()]))

    def publish_imu(self, sim_t: float, samples: Iterable[ImuSample]) -> None:
        """Publish IMU samples released at sim time ``sim_t`` [s] on ``imu/data``."""
        for sample in samples:
            if self.sim_time:
                stamp = stamp_msg(sample.stamp)
            else:
                age = Duration(nanoseconds=round((sim_t - sample.stamp) * 1e9))
                stamp = (self.node.get_clock().now() - age).to_msg()
            self._imu.publish(imu_msg(sample, stamp, self.frames.imu))
            self.imu_published += 1

    def publish_status(self, sim_t: float, status: DiagnosticStatus,
                       values: Mapping[str, str]) -> None:
        """Publish one status on /diagnostics with its key/values."""
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.stamp(sim_t)
        self._diag.publish(msg)
