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
shared ``/**`` section plus each node's own section, passed as parameter overrides, so they
apply under any ``--namespace``.  Further ``--ros-args`` go to rclpy as usual.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from pathlib import Path
import sys
import threading
from typing import Any

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from chariot_model.params_file import read_parameter_file
from chariot_model.resources import default_config_path
from chariot_model.validation import ConfigError
from chariot_ros.gait_node import GaitNode
from chariot_ros.params import flatten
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


def overrides(doc: Mapping[str, Any], node_name: str) -> list[Parameter]:
    """Return the parameters of ``node_name`` in a parameter file: ``/**``, then its section."""
    values: dict[str, Any] = {}
    for key in ('/**', node_name):
        block = doc.get(key) or {}
        params = block.get('ros__parameters') or {} if isinstance(block, Mapping) else {}
        values.update(flatten(params))
    return [Parameter(name, value=value) for name, value in values.items()]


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
        doc = read_parameter_file(path)     # strict: UTF-8, no duplicated keys
    except ConfigError as exc:
        print(f'chariot-run: error: {exc}', file=sys.stderr)
        return 2
    with ros_process('chariot_run', argv) as status:
        nodes: list[Node] = []
        try:
            executor = MultiThreadedExecutor(num_threads=args.threads)
            sim: Any = None
            for name in args.nodes:
                node = node_factory(name)(namespace=args.namespace,
                                          parameter_overrides=overrides(doc, name))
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
