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
The IMU's frame (``imu_link``, :data:`chariot_model.imu.IMU_FRAME`) takes the same prefix.

``odom``'s covariances come from ``pose_covariance_diagonal`` and
``twist_covariance_diagonal`` (:data:`ODOM_COVARIANCE_PARAMETERS`: x, y, z, roll, pitch, yaw,
as diff_drive_controller's parameters of those names), so that robot_localization can fuse
``odom`` with ``imu/data``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from chariot_model.imu import IMU_FRAME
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
# the diagonals of odom's 6x6 covariances (x, y, z, roll, pitch, yaw), diff_drive_controller's
ODOM_COVARIANCE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('pose_covariance_diagonal', [0.001, 0.001, 0.001, 0.001, 0.001, 0.01],
              "[m^2, rad^2] diagonal of odom's pose covariance: x, y, z, roll, pitch, yaw (as "
              "diff_drive_controller's)", 0.0, 1e6, True),
    ParamSpec('twist_covariance_diagonal', [0.001, 0.001, 0.001, 0.001, 0.001, 0.01],
              "[(m/s)^2, (rad/s)^2] diagonal of odom's twist covariance: vx, vy, vz, wx, wy, wz "
              "(as diff_drive_controller's)", 0.0, 1e6, True),
)


UNKNOWN_VARIANCE = 1e10      # [m^2, rad^2, ...] a variance that says "not measured"


def covariance_6x6(diagonal: Any, name: str) -> tuple[float, ...]:
    """Return the row-major 6x6 covariance (36 values) with ``diagonal`` (6 values >= 0)."""
    values = list(diagonal)
    if len(values) != 6 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                   and 0.0 <= v < float('inf') for v in values):
        raise ConfigError(f'{name} must be six finite numbers >= 0, got {diagonal!r}')
    matrix = [0.0] * 36
    for i, v in enumerate(values):
        matrix[7 * i] = float(v)
    return tuple(matrix)


# odom's covariances while the wheel encoders are lost: a large finite variance, as ROS drivers
# mark what they do not measure (kobuki's 1e10, lowered from 1e308 for robot_localization and
# RViz); a NaN would propagate into whatever fuses or draws odom
UNKNOWN_COVARIANCE = covariance_6x6([UNKNOWN_VARIANCE] * 6, 'UNKNOWN_COVARIANCE')


@dataclass(frozen=True)
class Frames:
    """The frame IDs a node writes, prefix applied, and ``odom``'s covariances."""

    odom: str = ODOM_FRAME
    base: str = BASE_FRAME
    odom_tf: bool = True
    imu: str = IMU_FRAME
    pose_covariance: tuple[float, ...] = covariance_6x6(       # row-major 6x6
        ODOM_COVARIANCE_PARAMETERS[0].default, 'pose_covariance_diagonal')
    twist_covariance: tuple[float, ...] = covariance_6x6(
        ODOM_COVARIANCE_PARAMETERS[1].default, 'twist_covariance_diagonal')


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
    values = {spec.name: params.get(spec.name, spec.default)
              for spec in ODOM_FRAME_PARAMETERS + ODOM_COVARIANCE_PARAMETERS}
    prefix = _frame_text('tf_prefix', values['tf_prefix'], empty_ok=True)
    odom_tf = values['enable_odom_tf']
    if not isinstance(odom_tf, bool):
        raise ConfigError(f'enable_odom_tf must be true or false, got {odom_tf!r}')
    return Frames(odom=prefix + _frame_text('odom_frame_id', values['odom_frame_id'], False),
                  base=prefix + _frame_text('base_frame_id', values['base_frame_id'], False),
                  odom_tf=odom_tf, imu=prefix + IMU_FRAME,
                  pose_covariance=covariance_6x6(values['pose_covariance_diagonal'],
                                                 'pose_covariance_diagonal'),
                  twist_covariance=covariance_6x6(values['twist_covariance_diagonal'],
                                                  'twist_covariance_diagonal'))
