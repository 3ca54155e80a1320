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
Frame names from parameters and the odom -> base_link transform, without tf2.

The transform is built from the same odometry message the node publishes (values, stamp and
frames equal); the broadcaster is exercised with a stand-in message type and a recording
node, since the PyPI wheels carry no tf2_msgs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any

from nav_msgs.msg import Odometry
import pytest

from chariot_hw.config import HW_PARAMETERS
from chariot_model.frames import (Frames, frames_from_params, ODOM_FRAME_PARAMETERS,
                                  UNKNOWN_COVARIANCE, UNKNOWN_VARIANCE)
from chariot_model.validation import ConfigError
from chariot_ros import odom_tf
from chariot_ros.messages import odometry_msg, stamp_msg
from chariot_ros.odom_tf import odom_transform, OdomTf, TF_TOPIC
from chariot_ros.params import param_specs
from chariot_ros.sim_outputs import ground_truth_odometry
from chariot_sim.params import SIM_PARAMETERS
from chariot_sim.physics import BaseState


def test_frames_default_prefixed_and_rejected() -> None:
    assert frames_from_params({}) == Frames('odom', 'base_link', True)
    got = frames_from_params({'tf_prefix': 'r1/', 'odom_frame_id': 'wheel_odom',
                              'enable_odom_tf': False})
    assert got == Frames('r1/wheel_odom', 'r1/base_link', False, 'r1/imu_link')
    for bad, words in (({'tf_prefix': '/r1/'}, 'tf_prefix'), ({'odom_frame_id': ''}, 'odom'),
                       ({'base_frame_id': 'base link'}, 'base_frame_id'),
                       ({'enable_odom_tf': 'yes'}, 'enable_odom_tf'),
                       ({'base_frame_id': 3}, 'base_frame_id')):
        with pytest.raises(ConfigError, match=words):
            frames_from_params(bad)


def test_every_robot_side_node_declares_the_frame_parameters() -> None:
    """sim, hw_bridge (and so chariot-hil) declare all four; the gait node its base frame."""
    names = [spec.name for spec in ODOM_FRAME_PARAMETERS]
    assert set(names) <= {s.name for s in SIM_PARAMETERS}
    assert set(names) <= {spec.name for spec in HW_PARAMETERS}
    gait = {s.name for s in param_specs()}
    assert {'base_frame_id', 'tf_prefix'} <= gait and 'odom_frame_id' not in gait


def _sim_odom(frames: Frames) -> Odometry:
    yaw = 0.7
    base = BaseState(position=(2.0, -1.0, 0.31),
                     orientation=(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
                     linear=(0.2, 0.0, 0.0), angular=(0.0, 0.0, 0.1))
    return ground_truth_odometry(base, (0.5, 0.5, 0.3), stamp_msg(12.345678901), frames)


def test_transform_equals_the_odometry() -> None:
    """Same stamp, parent = odom frame, child = base frame, translation and rotation."""
    frames = frames_from_params({'tf_prefix': 'r2/'})
    odom = _sim_odom(frames)
    assert (odom.header.frame_id, odom.child_frame_id) == ('r2/odom', 'r2/base_link')
    tf = odom_transform(odom)
    assert tf.header.stamp == odom.header.stamp
    assert (tf.header.stamp.sec, tf.header.stamp.nanosec) == (12, 345678901)
    assert (tf.header.frame_id, tf.child_frame_id) == ('r2/odom', 'r2/base_link')
    t, r = tf.transform.translation, tf.transform.rotation
    assert (t.x, t.y, t.z) == (1.5, -1.5, 0.31)
    assert (r.x, r.y, r.z, r.w) == (0.0, 0.0, math.sin(0.35), math.cos(0.35))


def test_odometry_unknown_carries_the_unknown_covariance() -> None:
    """The odom of lost wheel encoders: both covariances say 'not measured'."""
    frames = Frames()
    args = (stamp_msg(3.0), (0.4, 0.1, 0.0), (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0), frames)
    known, lost = odometry_msg(*args), odometry_msg(*args, known=False)
    assert tuple(known.pose.covariance) == frames.pose_covariance
    assert tuple(known.twist.covariance) == frames.twist_covariance
    for cov in (lost.pose.covariance, lost.twist.covariance):
        assert tuple(cov) == UNKNOWN_COVARIANCE
        assert [cov[7 * i] for i in range(6)] == [UNKNOWN_VARIANCE] * 6


def test_transform_of_wheel_odometry() -> None:
    """The bridge's message (odometry_msg) goes through the same builder."""
    odom = odometry_msg(stamp_msg(3.0), (0.4, 0.1, 0.0), (0.0, 0.0, 0.0, 1.0),
                        (0.1, 0.0, 0.0), (0.0, 0.0, 0.0), Frames())
    tf = odom_transform(odom)
    assert (tf.header.frame_id, tf.child_frame_id) == ('odom', 'base_link')
    assert (tf.transform.translation.x, tf.transform.translation.y) == (0.4, 0.1)
    assert tf.transform.rotation.w == 1.0


@dataclass
class _Logger:
    lines: list[tuple[str, str]] = field(default_factory=list)

    def info(self, text: str) -> None:
        self.lines.append(('info', text))

    def warning(self, text: str) -> None:
        self.lines.append(('warning', text))


@dataclass
class _Publisher:
    sent: list[Any] = field(default_factory=list)

    def publish(self, msg: Any) -> None:
        self.sent.append(msg)


@dataclass
class _Node:
    """Records the publishers asked for and the log lines."""

    logger: _Logger = field(default_factory=_Logger)
    created: list[tuple[Any, str, Any]] = field(default_factory=list)
    publisher: _Publisher = field(default_factory=_Publisher)

    def get_logger(self) -> _Logger:
        return self.logger

    def create_publisher(self, kind: Any, topic: str, qos: Any) -> _Publisher:
        self.created.append((kind, topic, qos))
        return self.publisher


@dataclass
class _TFMessage:
    transforms: list[Any]


def test_broadcaster_without_tf2_logs_once_and_stays_quiet(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(odom_tf, 'tf_message_type', lambda: None)
    node = _Node()
    tf = OdomTf(node, Frames())   # type: ignore[arg-type]
    for _ in range(3):
        tf.publish(_sim_odom(Frames()))
    assert not tf.enabled and node.created == []
    assert len(node.logger.lines) == 1
    level, text = node.logger.lines[0]
    assert level == 'warning' and 'TF off' in text and 'tf2_msgs' in text


def test_broadcaster_off_by_parameter(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(odom_tf, 'tf_message_type', lambda: _TFMessage)
    node = _Node()
    tf = OdomTf(node, Frames(odom_tf=False))   # type: ignore[arg-type]
    tf.publish(_sim_odom(Frames()))
    assert not tf.enabled and node.created == []
    assert 'enable_odom_tf is false' in node.logger.lines[0][1]


def test_broadcaster_publishes_the_transform_on_tf(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(odom_tf, 'tf_message_type', lambda: _TFMessage)
    node = _Node()
    frames = frames_from_params({'tf_prefix': 'r1/'})
    tf = OdomTf(node, frames)   # type: ignore[arg-type]
    odom = _sim_odom(frames)
    tf.publish(odom)
    assert tf.enabled and node.logger.lines == []
    ((kind, topic, qos),) = node.created
    assert kind is _TFMessage and topic == TF_TOPIC == '/tf' and qos.depth == 100
    ((msg,),) = [m.transforms for m in node.publisher.sent]
    assert msg == odom_transform(odom)
    assert msg.child_frame_id == 'r1/base_link'


def test_broadcaster_uses_the_given_publisher_factory(monkeypatch: pytest.MonkeyPatch) -> None:
    """hw_bridge passes create_lifecycle_publisher, so /tf follows its lifecycle."""
    monkeypatch.setattr(odom_tf, 'tf_message_type', lambda: _TFMessage)
    node = _Node()
    asked: list[str] = []
    publisher = _Publisher()

    def lifecycle_publisher(kind: Any, topic: str, qos: Any) -> _Publisher:
        asked.append(topic)
        return publisher

    tf = OdomTf(node, Frames(), lifecycle_publisher)   # type: ignore[arg-type]
    tf.publish(_sim_odom(Frames()))
    assert asked == ['/tf'] and node.created == [] and len(publisher.sent) == 1


def test_tf_message_type_is_none_here_or_the_real_type() -> None:
    kind = odom_tf.tf_message_type()
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        assert kind is None
    else:
        assert kind is TFMessage
