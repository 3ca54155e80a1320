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
The ``odom`` -> ``base_link`` transform on ``/tf`` (REP 105), from the published odometry.

:func:`odom_transform` builds the geometry_msgs/TransformStamped of a nav_msgs/Odometry
(same stamp, frames and pose); :class:`OdomTf` publishes it as tf2_msgs/TFMessage on
``/tf``, as tf2_ros's TransformBroadcaster does.  Where tf2_msgs is not importable (the PyPI
wheels carry no tf2 packages) it logs once that TF is off and does nothing else: the node
keeps publishing ``odom``.
"""

from __future__ import annotations

from collections.abc import Callable
import importlib
from typing import Any

from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile

from chariot_model.frames import Frames

TF_TOPIC = '/tf'
TF_QOS = QoSProfile(depth=100)     # tf2_ros's DynamicBroadcasterQoS: reliable, volatile


def odom_transform(odom: Odometry) -> TransformStamped:
    """Return the transform ``odom.header.frame_id`` -> ``odom.child_frame_id`` of ``odom``."""
    tf = TransformStamped()
    tf.header.stamp = odom.header.stamp
    tf.header.frame_id = odom.header.frame_id
    tf.child_frame_id = odom.child_frame_id
    pos, rot = odom.pose.pose.position, odom.pose.pose.orientation
    tf.transform.translation.x, tf.transform.translation.y = pos.x, pos.y
    tf.transform.translation.z = pos.z
    tf.transform.rotation.x, tf.transform.rotation.y = rot.x, rot.y
    tf.transform.rotation.z, tf.transform.rotation.w = rot.z, rot.w
    return tf


def tf_message_type() -> Any:
    """Return tf2_msgs/TFMessage, or None where tf2_msgs is not installed."""
    try:
        return importlib.import_module('tf2_msgs.msg').TFMessage
    except ImportError:
        return None


class OdomTf:
    """Broadcast every published odometry as ``/tf`` (see the module docstring)."""

    def __init__(self, node: Node, frames: Frames,
                 create_publisher: Callable[..., Any] | None = None) -> None:
        """
        Create the ``/tf`` publisher of ``node`` when ``frames.odom_tf`` and tf2_msgs allow.

        ``create_publisher`` defaults to ``node.create_publisher`` (a lifecycle node passes
        its ``create_lifecycle_publisher``).
        """
        self.publisher: Any = None
        log = node.get_logger()
        if not frames.odom_tf:
            log.info(f'TF off: enable_odom_tf is false (no {frames.odom} -> {frames.base} '
                     'on /tf)')
            return
        kind = tf_message_type()
        if kind is None:
            log.warning(f'TF off: tf2_msgs is not importable, no {frames.odom} -> '
                        f'{frames.base} on /tf (odom is still published)')
            return
        self._kind = kind
        create = create_publisher or node.create_publisher
        self.publisher = create(kind, TF_TOPIC, TF_QOS)

    @property
    def enabled(self) -> bool:
        """Whether the transform goes out on ``/tf``."""
        return self.publisher is not None

    def publish(self, odom: Odometry) -> None:
        """Broadcast the transform of ``odom`` (nothing when TF is off)."""
        if self.publisher is not None:
            self.publisher.publish(self._kind(transforms=[odom_transform(odom)]))
