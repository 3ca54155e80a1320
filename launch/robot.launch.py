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
Launch Chariot 3 on the robot: the gait node, hw_bridge (CAN boards) and robot_state_publisher.

``ros2 launch chariot robot.launch.py [activate:=true] [rviz:=true] [joystick:=true]
[namespace:=r1] [params_file:=FILE] [use_sim_time:=false] [cmd_vel_stamped:=false]``.
``hw_bridge`` is a managed node: with ``activate:=true`` (default) the launch configures it
(every board's heartbeat must arrive, else the configure fails naming the silent boards) and
then activates it; with ``activate:=false`` bring it up by hand with ``ros2 lifecycle set
/hw_bridge configure`` and ``activate``.  The description is built by
:func:`chariot_ros.bringup.chariot_launch`, shared with sim.launch.py.
"""

from launch import LaunchDescription

from chariot_ros.bringup import chariot_launch, ROBOT


def generate_launch_description() -> LaunchDescription:
    """Build the launch description."""
    return chariot_launch(ROBOT)
