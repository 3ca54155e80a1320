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
The launch descriptions of ``sim.launch.py`` and ``robot.launch.py``, built in one place.

Both start the gait node, ``robot_state_publisher`` (the URDF generated from the parameter
file's geometry, so ``/tf`` carries every leg link from ``joint_states``), optionally
``joy`` + ``teleop_twist_joy`` and ``rviz2`` (``config/chariot.rviz``), and the node that
stands for the robot: ``sim`` (PyBullet) or ``hw_bridge`` (the CAN boards).  ``hw_bridge`` is
a managed node: with ``activate:=true`` (default) the launch drives it through configure and
then activate, and reports in the launch output whether it became active or why not (a
failed configure names the silent boards in the bridge's own error line just above).

Launch arguments (:data:`ARGUMENTS`): ``params_file`` (default: the installed
``config/chariot3.yaml``; its ``/**/<node>`` sections apply under any namespace),
``use_sim_time`` (sim: true, every node follows the sim's ``/clock``), ``namespace``,
``joystick``, ``rviz``, ``cmd_vel_stamped`` and, for the robot, ``activate``.

Imported only by the launch files (it needs ``launch`` and ``launch_ros``, which the PyPI
wheels of this repository's venv do not carry).
"""

from __future__ import annotations

import os
from typing import Any

from ament_index_python.packages import get_package_share_directory
from launch import LaunchContext, LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction,
                            RegisterEventHandler)
from launch.conditions import IfCondition, UnlessCondition
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from launch_ros.parameter_descriptions import ParameterValue
from lifecycle_msgs.msg import Transition

from chariot_model.frames import frames_from_params
from chariot_model.geometry import load_robot
from chariot_model.params_file import node_section, read_parameter_file
from chariot_model.urdf import build_urdf

PACKAGE = 'chariot'
SIM, ROBOT = 'sim', 'robot'
BRIDGE = 'hw_bridge'
# name: (default, description); params_file's default is filled in at build time.
ARGUMENTS: dict[str, tuple[str, str]] = {
    'params_file': ('', 'Chariot parameter file (default: the installed config/chariot3.yaml)'),
    'use_sim_time': ('false', 'true: every node follows /clock (the sim publishes it)'),
    'namespace': ('', 'namespace of every node (the parameter file applies under any)'),
    'joystick': ('false', 'true: drive with a joystick (joy + teleop_twist_joy)'),
    'rviz': ('false', 'true: start rviz2 with config/chariot.rviz'),
    'cmd_vel_stamped': ('false', 'true: cmd_vel is geometry_msgs/TwistStamped (gait node and '
                        'teleop_twist_joy), else Twist'),
}
ACTIVATE = ('activate', 'true', 'true: configure and activate hw_bridge at launch; false: '
            'bring it up by hand (ros2 lifecycle set /hw_bridge configure, then activate)')


def share_path(*parts: str) -> str:
    """Return a path in the installed share directory of the package."""
    return os.path.join(get_package_share_directory(PACKAGE), *parts)


def arguments(robot_side: str) -> list[DeclareLaunchArgument]:
    """Return the declared launch arguments of the ``sim`` or ``robot`` launch."""
    defaults = {'params_file': share_path('config', 'chariot3.yaml')}
    if robot_side == SIM:
        defaults['use_sim_time'] = 'true'
    declared = [DeclareLaunchArgument(name, default_value=defaults.get(name, default),
                                      description=text)
                for name, (default, text) in ARGUMENTS.items()]
    if robot_side == ROBOT:
        name, default, text = ACTIVATE
        declared.append(DeclareLaunchArgument(name, default_value=default, description=text))
    return declared


def _config(name: str) -> LaunchConfiguration:
    return LaunchConfiguration(name)


def _flag(name: str) -> ParameterValue:
    """Return launch argument ``name`` as a boolean parameter value."""
    return ParameterValue(_config(name), value_type=bool)


def _common_parameters() -> list[Any]:
    """Return the parameters of every Chariot node: the file, then use_sim_time."""
    return [_config('params_file'), {'use_sim_time': _flag('use_sim_time')}]


def gait_node() -> Node:
    """Return the gait node (cmd_vel in, foot targets out)."""
    return Node(package=PACKAGE, executable='gait_node', name='gait',
                namespace=_config('namespace'), output='screen',
                parameters=_common_parameters() + [{'cmd_vel_stamped': _flag('cmd_vel_stamped')}])


def joystick_nodes() -> list[Node]:
    """Return joy + teleop_twist_joy (config/teleop_joy.yaml), started with joystick:=true."""
    joystick = IfCondition(_config('joystick'))
    return [
        Node(package='joy', executable='joy_node', name='joy', namespace=_config('namespace'),
             condition=joystick, parameters=[{'use_sim_time': _flag('use_sim_time')}]),
        Node(package='teleop_twist_joy', executable='teleop_node',
             name='teleop_twist_joy_node', namespace=_config('namespace'), condition=joystick,
             parameters=[share_path('config', 'teleop_joy.yaml'),
                         {'publish_stamped_twist': _flag('cmd_vel_stamped'),
                          'use_sim_time': _flag('use_sim_time')}]),
    ]


def robot_state_publisher(context: LaunchContext, robot_side: str) -> list[Node]:
    """
    Return robot_state_publisher with the URDF of the parameter file's geometry.

    Its ``frame_prefix`` is the ``tf_prefix`` of the robot node's section, so the leg links
    hang under the same ``base_link`` as the ``odom`` transform.
    """
    path = _config('params_file').perform(context)
    doc = read_parameter_file(path)
    prefix = node_section(doc, SIM if robot_side == SIM else BRIDGE).get('tf_prefix', '')
    frames_from_params({'tf_prefix': prefix})      # ConfigError for a malformed prefix
    use_sim_time = _config('use_sim_time').perform(context).lower() == 'true'
    return [Node(package='robot_state_publisher', executable='robot_state_publisher',
                 name='robot_state_publisher', namespace=_config('namespace'), output='screen',
                 parameters=[{'robot_description': ParameterValue(
                     build_urdf(load_robot(path)), value_type=str),
                     'frame_prefix': prefix, 'use_sim_time': use_sim_time}])]


def rviz_node() -> Node:
    """Return rviz2 with config/chariot.rviz, started with rviz:=true."""
    return Node(package='rviz2', executable='rviz2', name='rviz2',
                arguments=['-d', share_path('config', 'chariot.rviz')],
                condition=IfCondition(_config('rviz')),
                parameters=[{'use_sim_time': _flag('use_sim_time')}])


def sim_node() -> Node:
    """Return the PyBullet sim node."""
    return Node(package=PACKAGE, executable='sim_node', name=SIM,
                namespace=_config('namespace'), output='screen',
                parameters=_common_parameters())


def node_path(context: LaunchContext, name: str) -> str:
    """Return the fully qualified name of node ``name`` in the launch's ``namespace``."""
    namespace = _config('namespace').perform(context).strip('/')
    return f'/{namespace}/{name}' if namespace else f'/{name}'


def _configure_failed(context: LaunchContext) -> list[LogInfo]:
    bridge = node_path(context, BRIDGE)
    return [LogInfo(msg=f'{bridge} configure FAILED (its error above names the silent boards):'
                    ' the robot is NOT ready and will not move. Fix the bus or the boards, '
                    f'then: ros2 lifecycle set {bridge} configure && ros2 lifecycle set '
                    f'{bridge} activate')]


def _by_hand(context: LaunchContext) -> list[LogInfo]:
    bridge = node_path(context, BRIDGE)
    return [LogInfo(msg=f'{bridge} left unconfigured (activate:=false): bring it up with ros2 '
                    f'lifecycle set {bridge} configure && ros2 lifecycle set {bridge} activate')]


def bridge_actions() -> list[Any]:
    """
    Return hw_bridge as a managed node and the actions that bring it up.

    With ``activate``: a configure request at start, activate once it reached ``inactive``.
    Whatever ``activate`` says, the launch output tells when the bridge became active and
    when a configure failed (the robot is then not ready, and nothing goes further).
    """
    bridge = LifecycleNode(package=PACKAGE, executable=BRIDGE, name=BRIDGE,
                           namespace=_config('namespace'), output='screen',
                           # the launch drives the lifecycle: a file's autostart would race it
                           parameters=_common_parameters() + [{'autostart': False}])
    activate = IfCondition(_config(ACTIVATE[0]))

    def change(transition: int) -> EmitEvent:
        return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(bridge),
                                           transition_id=transition))

    return [
        bridge,
        RegisterEventHandler(OnStateTransition(
            target_lifecycle_node=bridge, start_state='configuring', goal_state='inactive',
            entities=[LogInfo(msg='hw_bridge configured (every board answered): activating'),
                      change(Transition.TRANSITION_ACTIVATE)]), condition=activate),
        RegisterEventHandler(OnStateTransition(
            target_lifecycle_node=bridge, start_state='configuring', goal_state='unconfigured',
            entities=[OpaqueFunction(function=_configure_failed)])),
        RegisterEventHandler(OnStateTransition(
            target_lifecycle_node=bridge, start_state='activating', goal_state='active',
            entities=[LogInfo(msg='hw_bridge active: motors enabled, the robot walks on '
                              'cmd_vel')])),
        EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(bridge),
                                    transition_id=Transition.TRANSITION_CONFIGURE),
                  condition=activate),
        OpaqueFunction(function=_by_hand, condition=UnlessCondition(_config(ACTIVATE[0]))),
    ]


def chariot_launch(robot_side: str) -> LaunchDescription:
    """Return the launch description of ``sim.launch.py`` (``sim``) or ``robot.launch.py``."""
    if robot_side not in (SIM, ROBOT):
        raise ValueError(f'robot_side must be {SIM!r} or {ROBOT!r}, got {robot_side!r}')
    entities: list[Any] = list(arguments(robot_side))
    entities.append(gait_node())
    entities.extend(joystick_nodes())
    entities.append(OpaqueFunction(function=robot_state_publisher, args=[robot_side]))
    entities.append(rviz_node())
    if robot_side == SIM:
        entities.append(sim_node())
    else:
        entities.extend(bridge_actions())
    return LaunchDescription(entities)
