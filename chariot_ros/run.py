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
``chariot-run``: several Chariot nodes in one process (no ``ros2 launch`` needed).

Starts the named nodes (default: ``gait``) in one rclpy MultiThreadedExecutor; with ``sim``
the physics loop runs in the main thread and the other nodes in an executor thread beside it
(``chariot-run gait sim`` is the simulated robot with its gait, in one process).  Parameters
come from a Chariot parameter file (default: the installed ``config/chariot3.yaml``): the
shared ``/**`` section plus each node's own sections (``/**/gait``, ``/gait``, ``gait``, the
narrower winning), read by rclpy's ``parameter_dict_from_yaml_file``, so they apply under any
``--namespace``.

The ``--ros-args`` of the command line reach every node as they would under ``ros2 run``
(parameters ``-p``, ``--params-file``, remaps ``-r``, ``--log-level``; rcl parses them): each
node gets the file's parameters as its first, widest (``/**``) parameter file and the command
line's ROS arguments after it, as node arguments, so ``-p cmd_vel_timeout:=3.0`` wins over
the file's 0.5 (rcl applies parameter sources in order, the later winning).
"""

from __future__ import annotations

import argparse
import array
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
import sys
import tempfile
import threading
from typing import Any

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file
import yaml

from chariot_model.params_file import read_parameter_file, section_keys
from chariot_model.resources import default_config_path
from chariot_model.validation import ConfigError
from chariot_ros.gait_node import GaitNode
from chariot_ros.process import ros_process

NodeFactory = Callable[..., Node]


SIM = 'sim'
NODE_NAMES = ('gait', SIM)


def node_factory(name: str) -> NodeFactory:
    """Return the class of node ``name`` (one of :data:`NODE_NAMES`)."""
    if name == SIM:
        from chariot_ros.sim_node import SimNode    # pybullet is imported only when asked for
        return SimNode
    return GaitNode


def overrides(path: str | Path, node_name: str) -> list[Parameter]:
    """
    Return the parameters of ``node_name`` in a parameter file, for any namespace.

    The file is checked by the strict reader first (duplicate keys, UTF-8: ``ConfigError``);
    the sections that address the node (``/**``, ``/**/node``, ``/node``, ``node``, the
    narrower winning) then go through rclpy's own YAML-to-parameters conversion.
    """
    doc = read_parameter_file(path)
    keys = [key for key in section_keys(node_name) if key in doc]
    if not keys:       # rclpy would read every section for an empty list
        return []
    try:
        messages = parameter_dict_from_yaml_file(str(path), target_nodes=keys)
    except RuntimeError as exc:         # a section without ros__parameters
        raise ConfigError(f'{path}: {exc}') from None
    return [Parameter.from_parameter_msg(msg) for msg in messages.values()]


def ros_arguments(argv: Sequence[str]) -> list[str]:
    """Return the ROS arguments of a command line: each ``--ros-args`` block (up to ``--``)."""
    out: list[str] = []
    inside = False
    for arg in argv:
        if arg == '--ros-args':
            inside = True
            out.append(arg)
        elif arg == '--':
            inside = False
        elif inside:
            out.append(arg)
    return out


def parameter_yaml(params: Sequence[Parameter]) -> str:
    """Return parameters as a ROS parameter file of one ``/**`` section (dots nest)."""
    tree: dict[str, Any] = {}
    for param in params:
        *groups, leaf = param.name.split('.')
        branch = tree
        for group in groups:
            branch = branch.setdefault(group, {})
        value = param.value
        branch[leaf] = list(value) if isinstance(value, (array.array, tuple)) else value
    return yaml.safe_dump({'/**': {'ros__parameters': tree}}, sort_keys=False)


@contextmanager
def node_arguments(params: dict[str, list[Parameter]],
                   argv: Sequence[str]) -> Iterator[dict[str, list[str]]]:
    """
    Yield each node's arguments: its file parameters (a temporary file), then ``argv``'s.

    The temporary files exist for the block only: rcl reads them when a node is created.
    """
    ros_args = ros_arguments(argv)
    with tempfile.TemporaryDirectory(prefix='chariot-run-') as tmp:
        out = {}
        for name, node_params in params.items():
            path = Path(tmp) / f'{name}.yaml'
            path.write_text(parameter_yaml(node_params), encoding='utf-8')
            out[name] = ['--ros-args', '--params-file', str(path), *ros_args]
        yield out


def parse_args(argv: list[str]) -> argparse.Namespace:
    """Parse the command line (ROS arguments already removed)."""
    parser = argparse.ArgumentParser(prog='chariot-run', description=__doc__.split('\n')[1])
    parser.add_argument('nodes', nargs='*', default=['gait'],
                        help='nodes to start: ' + ', '.join(NODE_NAMES))
    parser.add_argument('--params-file', type=Path, default=None,
                        help='Chariot parameter file (default: installed chariot3.yaml)')
    parser.add_argument('--namespace', default='', help='namespace of every node')
    parser.add_argument('--threads', type=int, default=None,
                        help='executor threads (default: rclpy, one per CPU)')
    args = parser.parse_args(argv)
    unknown = [n for n in args.nodes if n not in NODE_NAMES]
    if unknown:
        parser.error(f'unknown node(s) {", ".join(unknown)}; known: '
                     f'{", ".join(NODE_NAMES)}')
    return args


def main(argv: list[str] | None = None) -> int:
    """Run the nodes until Ctrl-C; exit code 1 for bad parameters, 2 for bad arguments."""
    argv = sys.argv if argv is None else argv
    args = parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    path = args.params_file or default_config_path()
    try:
        params = {name: overrides(path, name) for name in args.nodes}
    except (OSError, ConfigError) as exc:
        print(f'chariot-run: error: cannot read {path}: {exc}', file=sys.stderr)
        return 2
    with ros_process('chariot_run', argv) as status:
        nodes: list[Node] = []
        try:
            executor = MultiThreadedExecutor(num_threads=args.threads)
            sim: Any = None
            with node_arguments(params, argv) as cli_args:
                for name in args.nodes:
                    node = node_factory(name)(namespace=args.namespace,
                                              cli_args=cli_args[name],
                                              use_global_arguments=False)
                    nodes.append(node)
                    if name == SIM:
                        sim = node
                    else:
                        executor.add_node(node)
            if sim is None:
                executor.spin()
            else:
                spinner = threading.Thread(target=executor.spin, daemon=True)
                spinner.start()
                sim_executor = SingleThreadedExecutor()
                sim_executor.add_node(sim)
                sim.run(sim_executor)
        finally:
            for node in nodes:
                node.destroy_node()
    return status.code


if __name__ == '__main__':
    sys.exit(main())
