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
Trivial rclpy node for the latency baseline of bench_gait_node.py (not a benchmark itself).

Answers every cmd_vel (Twist) at once with the same velocity on cmd_vel_limited
(TwistStamped) and, like the gait node, also publishes on a 30 ms timer.
"""

from geometry_msgs.msg import Twist, TwistStamped
import rclpy
from rclpy.node import Node

from chariot_ros.process import ros_process, spin_and_destroy


def main() -> None:
    """Echo cmd_vel until interrupted."""
    with ros_process('echo'):
        spin_and_destroy(echo_node())


def echo_node() -> Node:
    """Return the node: cmd_vel back as cmd_vel_limited, the last one again every 30 ms."""
    node = rclpy.create_node('echo')
    pub = node.create_publisher(TwistStamped, 'cmd_vel_limited', 10)
    last = TwistStamped()

    def answer(msg: Twist) -> None:
        last.twist = msg
        pub.publish(last)

    node.create_subscription(Twist, 'cmd_vel', answer, 10)
    node.create_timer(0.03, lambda: pub.publish(last))
    return node


if __name__ == '__main__':
    main()
