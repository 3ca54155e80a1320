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
The launch files: sim.launch.py and robot.launch.py, built by chariot_ros.bringup.

The AST tests run everywhere (the PyPI venv has no ``launch``/``launch_ros``); the tests that
build the launch descriptions, expand the nodes' parameters and check hw_bridge's lifecycle
handlers run where ``launch_ros`` is importable (a ROS 2 Jazzy install) and are skipped,
named as such, elsewhere.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path
import py_compile
from typing import Any

import pytest
import yaml

from chariot_model.geometry import load_robot
from chariot_model.urdf import build_urdf

ROOT = Path(__file__).resolve().parent.parent
BRINGUP = ROOT / 'chariot_ros' / 'bringup.py'
CONFIG = ROOT / 'config' / 'chariot3.yaml'
LAUNCH_ARGS = {'params_file', 'use_sim_time', 'namespace', 'joystick', 'rviz',
               'cmd_vel_stamped'}
COMMON_NODES = {('chariot', 'gait_node'), ('joy', 'joy_node'),
                ('teleop_twist_joy', 'teleop_node'),
                ('robot_state_publisher', 'robot_state_publisher'), ('rviz2', 'rviz2')}


def module_constants(tree: ast.Module) -> dict[str, Any]:
    """Return the module-level ``NAME = <literal>`` (and ``A, B = <literals>``) of a module."""
    out: dict[str, Any] = {}
    for node in tree.body:
        if isinstance(node, ast.Assign):
            targets, value = node.targets, node.value
        elif isinstance(node, ast.AnnAssign) and node.value is not None:
            targets, value = [node.target], node.value
        else:
            continue
        try:
            literal = ast.literal_eval(value)
        except ValueError:
            continue
        for target in targets:
            if isinstance(target, ast.Name):
                out[target.id] = literal
            elif isinstance(target, ast.Tuple):
                out.update({t.id: v for t, v in zip(target.elts, literal, strict=True)
                            if isinstance(t, ast.Name)})
    return out


def node_calls(path: Path) -> list[dict[str, Any]]:
    """Return the keyword arguments of every Node(...) / LifecycleNode(...) call in a file."""
    tree = ast.parse(path.read_text(encoding='utf-8'))
    constants = module_constants(tree)
    nodes = []
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', None) in (
                'Node', 'LifecycleNode'):
            kwargs: dict[str, Any] = {'call': call.func.id}     # type: ignore[attr-defined]
            for kw in call.keywords:
                if isinstance(kw.value, ast.Constant):
                    kwargs[kw.arg] = kw.value.value
                elif isinstance(kw.value, ast.Name) and kw.value.id in constants:
                    kwargs[kw.arg] = constants[kw.value.id]
                else:
                    kwargs[kw.arg] = ast.unparse(kw.value)
            nodes.append(kwargs)
    return nodes


@pytest.mark.parametrize('name, side', [('sim.launch.py', 'SIM'), ('robot.launch.py', 'ROBOT')])
def test_launch_files_use_the_shared_description(name: str, side: str, tmp_path: Path) -> None:
    """Each launch file compiles and returns chariot_launch(SIM | ROBOT), nothing of its own."""
    path = ROOT / 'launch' / name
    py_compile.compile(str(path), cfile=str(tmp_path / 'x.pyc'), doraise=True)
    tree = ast.parse(path.read_text(encoding='utf-8'))
    (function,) = [f for f in tree.body if isinstance(f, ast.FunctionDef)]
    assert function.name == 'generate_launch_description'
    assert ast.unparse(function.body[-1]) == f'return chariot_launch({side})'
    assert not node_calls(path)


def test_bringup_nodes_and_arguments() -> None:
    """The shared module starts the contract's executables, each in the namespace argument."""
    tree = ast.parse(BRINGUP.read_text(encoding='utf-8'))
    constants = module_constants(tree)
    assert set(constants['ARGUMENTS']) == LAUNCH_ARGS
    assert constants['ACTIVATE'][:2] == ('activate', 'true')
    nodes = {(n['package'], n['executable']): n for n in node_calls(BRINGUP)}
    assert set(nodes) == COMMON_NODES | {('chariot', 'sim_node'), ('chariot', 'hw_bridge')}
    assert nodes[('chariot', 'gait_node')]['name'] == 'gait'
    assert nodes[('chariot', 'sim_node')]['name'] == 'sim'
    assert nodes[('chariot', 'hw_bridge')]['name'] == 'hw_bridge'
    assert nodes[('chariot', 'hw_bridge')]['call'] == 'LifecycleNode'
    for key, node in nodes.items():
        if key != ('rviz2', 'rviz2'):
            assert node['namespace'] == "_config('namespace')", key
    assert 'teleop_joy.yaml' in str(nodes[('teleop_twist_joy', 'teleop_node')]['parameters'])
    yaml.safe_load((ROOT / 'config' / 'teleop_joy.yaml').read_text(encoding='utf-8'))
    assert 'chariot.rviz' in str(nodes[('rviz2', 'rviz2')]['arguments'])
    text = BRINGUP.read_text(encoding='utf-8')
    for transition in ('TRANSITION_CONFIGURE', 'TRANSITION_ACTIVATE'):
        assert f'Transition.{transition}' in text


# -- with launch_ros (a ROS 2 install) ----------------------------------------------------


@pytest.fixture
def share_index(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Make the ament index find package ``chariot`` with this checkout as its share."""
    prefix = tmp_path / 'prefix'
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True)
    (index / 'chariot').write_text('', encoding='utf-8')
    os.symlink(ROOT, prefix / 'share' / 'chariot')
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join(
        [str(prefix)] + [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
                         if p]))
    return prefix


def _context(robot_side: str, **arguments: str) -> Any:
    """Return a LaunchContext with the launch's declared defaults, then ``arguments``."""
    from launch import LaunchContext

    from chariot_ros.bringup import arguments as declared
    context = LaunchContext()
    for argument in declared(robot_side):
        default = ''.join(s.perform(context) for s in argument.default_value)
        context.launch_configurations[argument.name] = default
    context.launch_configurations.update(arguments)
    return context


def _parameters(node: Any, context: Any) -> dict[str, Any]:
    """Expand a launch_ros Node's parameters as its process would get them (files merged)."""
    from chariot_model.params_file import node_section, read_parameter_file
    node._perform_substitutions(context)
    values: dict[str, Any] = {}
    name = node.node_name.split('/')[-1]
    for path, is_file in node._Node__expanded_parameter_arguments:
        assert is_file
        doc = read_parameter_file(path)
        values.update(node_section(doc, '/**'))
        values.update(node_section(doc, name))
        for key, block in doc.items():      # the launch-made files: keyed by the full name
            if key == node.node_name:
                values.update(block['ros__parameters'])
    return values


def _entities(description: Any) -> list[Any]:
    return list(description.entities)


def test_sim_description(share_index: Path) -> None:
    """sim.launch.py: its arguments, the nodes it starts, their parameters."""
    pytest.importorskip('launch_ros')
    from launch.actions import OpaqueFunction
    from launch_ros.actions import LifecycleNode, Node

    from chariot_ros.bringup import chariot_launch, robot_state_publisher, SIM
    description = chariot_launch(SIM)
    args = {a.name: a for a in description.get_launch_arguments()}
    assert set(args) == LAUNCH_ARGS
    context = _context(SIM, namespace='r1', cmd_vel_stamped='true')
    assert context.launch_configurations['use_sim_time'] == 'true'
    assert context.launch_configurations['params_file'] == str(
        share_index / 'share' / 'chariot' / 'config' / 'chariot3.yaml')
    nodes = [e for e in _entities(description) if isinstance(e, Node)]
    assert not [n for n in nodes if isinstance(n, LifecycleNode)]
    by_exe = {n.node_executable: n for n in nodes}
    assert set(by_exe) == {'gait_node', 'sim_node', 'joy_node', 'teleop_node', 'rviz2'}
    gait = _parameters(by_exe['gait_node'], context)
    assert by_exe['gait_node'].node_name == '/r1/gait'
    assert gait['use_sim_time'] is True and gait['cmd_vel_stamped'] is True
    assert gait['swing']['h_lift'] == 0.15          # from the file's /**/gait section
    sim = _parameters(by_exe['sim_node'], context)
    assert sim['use_sim_time'] is True and sim['physics_dt'] == 0.001
    assert len([e for e in _entities(description) if isinstance(e, OpaqueFunction)]) == 1
    (rsp,) = robot_state_publisher(context, SIM)
    rsp_params = _parameters(rsp, context)
    assert rsp_params['robot_description'] == build_urdf(load_robot(CONFIG))
    assert rsp_params['frame_prefix'] == '' and rsp_params['use_sim_time'] is True


def test_robot_description_walks_hw_bridge_through_its_lifecycle(share_index: Path) -> None:
    """robot.launch.py: hw_bridge managed, configure requested, activate once inactive."""
    pytest.importorskip('launch_ros')
    from launch.actions import EmitEvent, OpaqueFunction, RegisterEventHandler
    from launch_ros.actions import LifecycleNode

    from chariot_ros.bringup import chariot_launch, ROBOT
    description = chariot_launch(ROBOT)
    args = {a.name: a for a in description.get_launch_arguments()}
    assert set(args) == LAUNCH_ARGS | {'activate'}
    context = _context(ROBOT)
    assert context.launch_configurations['use_sim_time'] == 'false'
    entities = _entities(description)
    (bridge,) = [e for e in entities if isinstance(e, LifecycleNode)]
    assert bridge.node_executable == 'hw_bridge'
    params = _parameters(bridge, context)
    assert params['use_sim_time'] is False and params['can_interface'] == 'socketcan'
    assert params['autostart'] is False                        # the launch drives it
    (configure,) = [e for e in entities if isinstance(e, EmitEvent)]
    assert configure.event.transition_id == 1                   # TRANSITION_CONFIGURE
    assert configure.condition.evaluate(context)
    (by_hand,) = [e for e in entities if isinstance(e, OpaqueFunction) and e.condition]
    assert not by_hand.condition.evaluate(context)
    context.launch_configurations['activate'] = 'false'
    assert not configure.condition.evaluate(context)
    assert by_hand.condition.evaluate(context)        # says how to bring it up by hand
    handlers = [e for e in entities if isinstance(e, RegisterEventHandler)]
    described = [str(h.event_handler.describe()) for h in handlers]
    assert len(handlers) == 3, described
