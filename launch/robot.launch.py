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
Launch the gait node and the CAN hardware bridge (hw_bridge).

Arguments: ``namespace`` (default: none) and ``joystick`` (true: also ``joy`` and
``teleop_twist_joy`` with config/teleop_joy.yaml).  Parameters come from
config/chariot3.yaml: the shared ``/**`` section and each node's own section, passed as
dictionaries so that they apply under any namespace.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
import yaml

PACKAGE = 'chariot'


def _section(doc: dict, name: str) -> dict:
    """Return the ros__parameters of section ``name`` of a parameter file (or {})."""
    return (doc.get(name) or {}).get('ros__parameters') or {}


def generate_launch_description() -> LaunchDescription:
    """Build the launch description."""
    share = get_package_share_directory(PACKAGE)
    with open(os.path.join(share, 'config', 'chariot3.yaml'), encoding='utf-8') as stream:
        doc = yaml.safe_load(stream)
    shared = _section(doc, '/**')
    namespace = LaunchConfiguration('namespace')
    joystick = IfCondition(LaunchConfiguration('joystick'))
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of every node'),
        DeclareLaunchArgument('joystick', default_value='false',
                              description='true: drive with a joystick (joy + teleop_twist_joy)'),
        Node(package=PACKAGE, executable='gait_node', name='gait', namespace=namespace,
             parameters=[shared, _section(doc, 'gait')], output='screen'),
        Node(package=PACKAGE, executable='hw_bridge', name='hw_bridge', namespace=namespace,
             parameters=[shared, _section(doc, 'hw_bridge')], output='screen'),
        Node(package='joy', executable='joy_node', name='joy', namespace=namespace,
             condition=joystick),
        Node(package='teleop_twist_joy', executable='teleop_node',
             name='teleop_twist_joy_node', namespace=namespace, condition=joystick,
             parameters=[os.path.join(share, 'config', 'teleop_joy.yaml')]),
    ])
