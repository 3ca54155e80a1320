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
Coordinate frame names of the robot (REP 105: ``odom`` -> ``base_link``), ROS-free.

Every node writes its frame IDs from these parameters: the gait node stamps ``foot_targets``,
``cmd_vel_limited`` and ``foot_markers`` with the base frame; the robot side (sim node,
chariot-hil, hw_bridge) stamps ``odom`` and broadcasts the odom -> base transform on ``/tf``
unless ``enable_odom_tf`` is false (as diff_drive_controller's parameter of that name).
``tf_prefix`` is put in front of both names (as robot_state_publisher's ``frame_prefix``),
so two robots can share one TF tree: ``tf_prefix: r1/`` gives ``r1/odom``, ``r1/base_link``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from chariot_model.schema import ParamSpec
from chariot_model.validation import ConfigError

ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'

BASE_FRAME_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('base_frame_id', BASE_FRAME, 'frame of the robot body (REP 105), before tf_prefix',
              read_only=True),
    ParamSpec('tf_prefix', '', "put in front of every frame ID (e.g. 'r1/'; as "
              "robot_state_publisher's frame_prefix)", read_only=True),
)
ODOM_FRAME_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('odom_frame_id', ODOM_FRAME, 'frame of the odometry (REP 105), before tf_prefix',
              read_only=True),
    ParamSpec('enable_odom_tf', True, 'broadcast odom_frame_id -> base_frame_id on /tf (off: '
              'odom topic only, e.g. when a localisation node publishes it)', read_only=True),
) + BASE_FRAME_PARAMETERS


@dataclass(frozen=True)
class Frames:
    """The frame IDs a node writes, prefix applied."""

    odom: str = ODOM_FRAME
    base: str = BASE_FRAME
    odom_tf: bool = True


def _frame_text(name: str, value: Any, empty_ok: bool) -> str:
    """Check a frame ID or prefix: a string, no whitespace, no leading '/' (tf2 rejects it)."""
    if not isinstance(value, str) or (not value and not empty_ok):
        raise ConfigError(f'{name} must be a {"" if empty_ok else "non-empty "}string, '
                          f'got {value!r}')
    if value.startswith('/') or any(c.isspace() for c in value):
        raise ConfigError(f'{name} must not start with "/" nor hold whitespace, got {value!r}')
    return value


def frames_from_params(params: Mapping[str, Any]) -> Frames:
    """
    Return the :class:`Frames` of parameter values (names of the rows above).

    Absent names take their defaults; raises :class:`ConfigError` naming the parameter.
    """
    values = {spec.name: params.get(spec.name, spec.default) for spec in ODOM_FRAME_PARAMETERS}
    prefix = _frame_text('tf_prefix', values['tf_prefix'], empty_ok=True)
    odom_tf = values['enable_odom_tf']
    if not isinstance(odom_tf, bool):
        raise ConfigError(f'enable_odom_tf must be true or false, got {odom_tf!r}')
    return Frames(odom=prefix + _frame_text('odom_frame_id', values['odom_frame_id'], False),
                  base=prefix + _frame_text('base_frame_id', values['base_frame_id'], False),
                  odom_tf=odom_tf)
