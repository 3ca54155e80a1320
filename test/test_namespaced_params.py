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
A parameter file applies to a namespaced node: ``-r __ns:=/r1 --params-file F``.

F is config/chariot3.yaml with one gait setting changed (``swing.h_lift``) and the frame
prefix set; the node in ``/r1`` must report both through its parameter service and stamp its
outputs with the prefixed frame.  (With an un-prefixed ``gait:`` section, as before, the
namespaced node ran on its defaults.)
"""

from __future__ import annotations

from pathlib import Path

from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from ros_helpers import CONFIG, environment, Probe, shifted_domain, spawn_node
from trajectory_msgs.msg import MultiDOFJointTrajectory

DOMAIN_ID = shifted_domain(141)
NAMESPACE = '/r1'


def changed_file(tmp_path: Path) -> Path:
    """Return config/chariot3.yaml with h_lift 0.12 m and tf_prefix r1/ in the gait section."""
    text = CONFIG.read_text(encoding='utf-8')
    gait_at = text.index('/**/gait:')
    head, gait = text[:gait_at], text[gait_at:]
    assert 'h_lift: 0.15 ' in gait and "tf_prefix: ''" in gait
    gait = gait.replace('h_lift: 0.15 ', 'h_lift: 0.12 ', 1).replace(
        "tf_prefix: ''", "tf_prefix: 'r1/'", 1)
    path = tmp_path / 'r1.yaml'
    path.write_text(head + gait, encoding='utf-8')
    return path


def test_namespaced_node_takes_its_section(tmp_path: Path) -> None:
    node = spawn_node(DOMAIN_ID, tmp_path / 'gait.log', '-r', f'__ns:={NAMESPACE}',
                      params_file=changed_file(tmp_path))
    probe = Probe(DOMAIN_ID)
    targets: list[MultiDOFJointTrajectory] = []
    try:
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            client = probe.node.create_client(GetParameters, f'{NAMESPACE}/gait/get_parameters')
            probe.node.create_subscription(MultiDOFJointTrajectory, f'{NAMESPACE}/foot_targets',
                                           targets.append, 10)
        assert probe.wait_for(lambda: client.service_is_ready() or not node.alive(), 30.0) \
            and node.alive(), 'no parameter service of /r1/gait:\n' + node.output()
        names = ['swing.h_lift', 'tf_prefix', 'swing.v_up']
        future = client.call_async(GetParameters.Request(names=names))
        probe.executor.spin_until_future_complete(future, timeout_sec=10.0)
        assert future.done(), 'get_parameters timed out'
        values = [parameter_value_to_python(v) for v in future.result().values]
        assert values == [0.12, 'r1/', 0.5]        # the changed ones, and the file's others
        assert probe.wait_for(lambda: bool(targets), 10.0), node.output()
        assert targets[-1].header.frame_id == 'r1/base_link'
        assert node.alive(), node.output()
    finally:
        probe.close()
        node.stop()
