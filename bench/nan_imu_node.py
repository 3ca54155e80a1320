#!/usr/bin/env python3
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
A second publisher on imu/data for bench_wheel_mode_dds.py (not a benchmark itself).

Publishes sensor_msgs/Imu in ``imu_link`` whose angular velocity and orientation are NaN, at
``--rate`` Hz of the wall clock, until interrupted: the intruder of issue 19's fault "NaN
samples published on imu/data by a second node".
"""

import argparse
import math

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import Imu

from chariot_ros.process import ros_process, spin_and_destroy


def main() -> None:
    """Publish NaN samples until interrupted."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--rate', type=float, default=400.0, help='[Hz]')
    args, ros_args = parser.parse_known_args()
    with ros_process('nan_imu', ros_args):
        spin_and_destroy(nan_imu_node(args.rate))


def nan_imu_node(rate: float) -> Node:
    """Return the node publishing the NaN samples at ``rate`` [Hz]."""
    node = rclpy.create_node('nan_imu')
    pub = node.create_publisher(Imu, 'imu/data', 50)
    msg = Imu()
    msg.header.frame_id = 'imu_link'
    msg.orientation.x = msg.orientation.y = msg.orientation.z = msg.orientation.w = math.nan
    msg.angular_velocity.x = msg.angular_velocity.y = msg.angular_velocity.z = math.nan

    def publish() -> None:
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)

    node.create_timer(1.0 / rate, publish)
    return node


if __name__ == '__main__':
    main()
