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
Launch the simulated Chariot 3: the gait node, the PyBullet sim node and robot_state_publisher.

``ros2 launch chariot sim.launch.py [rviz:=true] [joystick:=true] [namespace:=r1]
[params_file:=FILE] [use_sim_time:=true] [cmd_vel_stamped:=false]``; ``use_sim_time``
defaults to true here (every node follows the sim's ``/clock``).  The description is built by
:func:`chariot_ros.bringup.chariot_launch`, shared with robot.launch.py.
"""

from launch import LaunchDescription

from chariot_ros.bringup import chariot_launch, SIM


def generate_launch_description() -> LaunchDescription:
    """Build the launch description."""
    return chariot_launch(SIM)
