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
Message builders shared by the nodes that stand for the robot (sim, HIL, hardware bridge).

``sim_node``, ``chariot-hil`` and ``hw_bridge`` publish the same ``joint_states`` and
``odom`` contract (``odom`` with the covariances of the node's :class:`Frames`); building the
messages in one place keeps them identical.  ``imu/data`` (sensor_msgs/Imu, REP 145) is built
from and read back into :class:`chariot_model.imu.ImuSample` here too.
"""

from __future__ import annotations

from collections.abc import Sequence

from builtin_interfaces.msg import Time as TimeMsg
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from chariot_model.frames import Frames, UNKNOWN_COVARIANCE
from chariot_model.imu import covariance, ImuSample


def stamp_msg(seconds: float) -> TimeMsg:
    """Return ``seconds`` as a builtin_interfaces/Time."""
    sec, nsec = divmod(int(round(seconds * 1e9)), 1_000_000_000)
    return TimeMsg(sec=sec, nanosec=nsec)


def joint_state_msg(stamp: TimeMsg, names: Sequence[str], position: Sequence[float],
                    velocity: Sequence[float], effort: Sequence[float]) -> JointState:
    """Return sensor_msgs/JointState (rad, rad/s, N m) with plain float lists."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    msg.effort = [float(v) for v in effort]
    return msg


def odometry_msg(stamp: TimeMsg, position: Sequence[float], orientation: Sequence[float],
                 linear: Sequence[float], angular: Sequence[float],
                 frames: Frames, known: bool = True) -> Odometry:
    """
    Return nav_msgs/Odometry ``frames.odom`` -> ``frames.base``: pose in odom, twist in base.

    ``known`` False (the wheel encoders lost): both covariances are
    :data:`chariot_model.frames.UNKNOWN_COVARIANCE`, the pose held and the twist not measured.
    """
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.odom
    msg.child_frame_id = frames.base
    pose = msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
    (pose.orientation.x, pose.orientation.y, pose.orientation.z,
     pose.orientation.w) = (float(v) for v in orientation)
    twist = msg.twist.twist
    twist.linear.x, twist.linear.y, twist.linear.z = (float(v) for v in linear)
    twist.angular.x, twist.angular.y, twist.angular.z = (float(v) for v in angular)
    msg.pose.covariance = frames.pose_covariance if known else UNKNOWN_COVARIANCE
    msg.twist.covariance = frames.twist_covariance if known else UNKNOWN_COVARIANCE
    return msg


def seconds_of(stamp: TimeMsg) -> float:
    """Return a builtin_interfaces/Time as seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def imu_msg(sample: ImuSample, stamp: TimeMsg, frame_id: str) -> Imu:
    """Return sensor_msgs/Imu of ``sample`` in ``frame_id`` (``imu_link``), stamped ``stamp``."""
    msg = Imu()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    o = msg.orientation
    o.x, o.y, o.z, o.w = sample.orientation
    w = msg.angular_velocity
    w.x, w.y, w.z = sample.angular_velocity
    a = msg.linear_acceleration
    a.x, a.y, a.z = sample.linear_acceleration
    msg.orientation_covariance = sample.orientation_covariance
    msg.angular_velocity_covariance = sample.angular_velocity_covariance
    msg.linear_acceleration_covariance = sample.linear_acceleration_covariance
    return msg


def imu_sample(msg: Imu) -> ImuSample:
    """Return the :class:`ImuSample` of a sensor_msgs/Imu (values as they are, unchecked)."""
    o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    return ImuSample(
        stamp=seconds_of(msg.header.stamp), orientation=(o.x, o.y, o.z, o.w),
        angular_velocity=(w.x, w.y, w.z), linear_acceleration=(a.x, a.y, a.z),
        orientation_covariance=covariance(msg.orientation_covariance),
        angular_velocity_covariance=covariance(msg.angular_velocity_covariance),
        linear_acceleration_covariance=covariance(msg.linear_acceleration_covariance))
