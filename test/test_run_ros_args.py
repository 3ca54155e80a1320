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
``chariot-run`` hands its ``--ros-args`` to its nodes as ``ros2 run`` would.

One ``chariot-run gait`` process, with a Chariot parameter file whose ``t_cr`` is changed and
``--ros-args -p cmd_vel_timeout:=3.0 -r cmd_vel:=teleop/cmd_vel --log-level debug``: the node
reports both values through its ``get_parameters`` service, read from another node (the
command line's ``-p`` wins over the file's 0.5, the file's other values stay), subscribes to
the remapped topic and logs at debug level.
"""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from ros_helpers import CONFIG, environment, node_env, NodeProcess, Probe, ROOT, shifted_domain

from chariot_ros.run import parameter_yaml, ros_arguments

DOMAIN_ID = shifted_domain(85)


def test_ros_arguments_are_the_ros_args_blocks() -> None:
    argv = ['chariot-run', 'gait', '--ros-args', '-p', 'a:=1', '--', '--namespace', 'x',
            '--ros-args', '-r', 'b:=c']
    assert ros_arguments(argv) == ['--ros-args', '-p', 'a:=1', '--ros-args', '-r', 'b:=c']
    assert ros_arguments(['chariot-run', 'gait']) == []


def test_parameter_yaml_nests_dotted_names() -> None:
    from rclpy.parameter import Parameter
    text = parameter_yaml([Parameter('swing.h_lift', value=0.15), Parameter('tf_prefix', value=''),
                           Parameter('robot.leg_names', value=['fl', 'fr'])])
    assert text.splitlines() == ['/**:', '  ros__parameters:', '    swing:', '      h_lift: 0.15',
                                 "    tf_prefix: ''", '    robot:', '      leg_names:',
                                 '      - fl', '      - fr']


def test_chariot_run_passes_ros_args_to_the_node(tmp_path: Path) -> None:
    text = CONFIG.read_text(encoding='utf-8')
    assert text.count('t_cr: 0.06 ') == 1 and 'cmd_vel_timeout: 0.5 ' in text
    params = tmp_path / 'p.yaml'
    params.write_text(text.replace('t_cr: 0.06 ', 't_cr: 0.09 '), encoding='utf-8')
    log = tmp_path / 'run.log'
    with log.open('wb') as stream:
        popen = subprocess.Popen(
            [sys.executable, '-m', 'chariot_ros.run', 'gait', '--params-file', str(params),
             '--ros-args', '-p', 'cmd_vel_timeout:=3.0', '-r', 'cmd_vel:=teleop/cmd_vel',
             '--log-level', 'debug'],
            cwd=ROOT, env=node_env(DOMAIN_ID), stdout=stream, stderr=subprocess.STDOUT)
    node = NodeProcess(popen=popen, log=log)
    probe = Probe(DOMAIN_ID)
    try:
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            client = AsyncParameterClient(probe.node, 'gait')
        up = probe.wait_for(lambda: client.services_are_ready() or not node.alive(), 30.0)
        assert up and node.alive(), node.output()
        future = client.get_parameters(['cmd_vel_timeout', 't_cr', 'gait_period'])
        probe.executor.spin_until_future_complete(future, timeout_sec=10.0)
        assert future.done(), 'get_parameters timed out'
        values = [parameter_value_to_python(v) for v in future.result().values]
        assert values == [3.0, 0.09, 0.03], values
        subscribed = probe.wait_for(lambda: any(
            info.node_name == 'gait'
            for info in probe.node.get_subscriptions_info_by_topic('/teleop/cmd_vel')), 10.0)
        assert subscribed, probe.node.get_topic_names_and_types()
        assert not probe.node.get_subscriptions_info_by_topic('/cmd_vel')
        assert '[DEBUG]' in node.output()
    finally:
        probe.close()
        code = node.stop()
    assert code == 0, node.output()
    assert 'Traceback' not in node.output()
