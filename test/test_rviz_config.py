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
config/chariot.rviz names only topics and frames the nodes publish.

The file is parsed as YAML (RViz 2 writes YAML); every topic its displays subscribe to is
then received from the running gait and sim nodes (``chariot-run gait sim``) with the message
type the display expects, and every frame it names is a frame those messages carry.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
import subprocess
import sys
from typing import Any

from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile
from ros_helpers import environment, node_env, NodeProcess, Probe, ROOT, shifted_domain
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray
import yaml

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_model.frames import BASE_FRAME, ODOM_FRAME
from chariot_ros.diagnostics import gait_state
from chariot_ros.markers import MarkerBuilder

RVIZ = ROOT / 'config' / 'chariot.rviz'
CONFIG = ROOT / 'config' / 'chariot3.yaml'
DOMAIN_ID = shifted_domain(140)
# display class -> the message type of its topic
DISPLAY_TYPES = {
    'rviz_default_plugins/RobotModel': String,
    'rviz_default_plugins/MarkerArray': MarkerArray,
    'rviz_default_plugins/Odometry': Odometry,
}
FRAME_KEYS = ('Fixed Frame', 'Target Frame', 'Reference Frame')


def rviz() -> dict[str, Any]:
    """Return the parsed RViz configuration."""
    return yaml.safe_load(RVIZ.read_text(encoding='utf-8'))


def displays() -> list[dict[str, Any]]:
    """Return the displays of the configuration."""
    return rviz()['Visualization Manager']['Displays']


def topics() -> dict[str, Any]:
    """Return topic -> message type of every display that subscribes to a topic."""
    out = {}
    for display in displays():
        for key in ('Topic', 'Description Topic'):
            if key in display:
                out[display[key]['Value']] = DISPLAY_TYPES[display['Class']]
    return out


def _frames_in(tree: Any) -> Iterator[str]:
    if isinstance(tree, dict):
        for key, value in tree.items():
            if key in FRAME_KEYS:
                yield value
            else:
                yield from _frames_in(value)
    elif isinstance(tree, list):
        for item in tree:
            yield from _frames_in(item)


def frames() -> set[str]:
    """Return every frame the configuration names (fixed, target and reference frames)."""
    return set(_frames_in(rviz()))


def test_rviz_config_shows_model_tf_markers_odometry_in_odom() -> None:
    """The displays the bring-up needs, the fixed frame odom (REP 105)."""
    classes = {d['Class'] for d in displays()}
    assert {'rviz_default_plugins/RobotModel', 'rviz_default_plugins/TF',
            'rviz_default_plugins/MarkerArray', 'rviz_default_plugins/Odometry'} <= classes
    assert rviz()['Visualization Manager']['Global Options']['Fixed Frame'] == ODOM_FRAME
    assert set(topics()) == {'/robot_description', '/foot_markers', '/odom'}
    assert frames() <= {ODOM_FRAME, BASE_FRAME}


def test_rviz_marker_namespaces_are_the_gait_nodes() -> None:
    """The MarkerArray display lists exactly the namespaces the gait node's markers use."""
    cfg = load_config(CONFIG)
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait())
    out = gait.step(0.1, 0.0, 0.03)
    built = MarkerBuilder(cfg.robot).build(out, gait_state(out, None).header.stamp)
    namespaces = {m.ns for m in built.markers}
    (display,) = [d for d in displays() if d['Class'] == 'rviz_default_plugins/MarkerArray']
    assert set(display['Namespaces']) == namespaces


def test_rviz_topics_and_frames_are_published(tmp_path: Path) -> None:
    """Each topic arrives from ``chariot-run gait sim`` and carries the frames RViz names."""
    log = tmp_path / 'run.log'
    with log.open('wb') as stream:
        popen = subprocess.Popen([sys.executable, '-m', 'chariot_ros.run', 'gait', 'sim'],
                                 cwd=ROOT, env=node_env(DOMAIN_ID), stdout=stream,
                                 stderr=subprocess.STDOUT)
    node = NodeProcess(popen=popen, log=log)
    probe = Probe(DOMAIN_ID)
    got: dict[str, list[Any]] = {topic: [] for topic in topics()}
    try:
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            for topic, kind in topics().items():
                qos = latched if kind is String else 10
                probe.node.create_subscription(kind, topic, got[topic].append, qos)
        up = probe.wait_for(lambda: all(got.values()) or not node.alive(), 40.0)
        missing = [topic for topic, msgs in got.items() if not msgs]
        assert up and not missing, f'not received: {missing}\n' + node.output()
        odom = got['/odom'][-1]
        published = {odom.header.frame_id, odom.child_frame_id}
        published |= {m.header.frame_id for m in got['/foot_markers'][-1].markers}
        assert frames() <= published, published
        assert '<robot name="chariot3">' in got['/robot_description'][0].data
    finally:
        probe.close()
        node.stop()
