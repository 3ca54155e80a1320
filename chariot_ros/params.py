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
ROS parameters from the ROS-free schema: descriptors, declaration, the gait node's settings.

Every node declares the :class:`chariot_model.schema.ParamSpec` tuples of the layers it runs
(:data:`chariot_model.geometry.ROBOT_PARAMETERS` for all, then its own) with
:func:`declare_all`: a default, a description and, for numbers, a range.  The values are then
validated by the same ROS-free builders as a YAML file read without ROS, so the nodes and the
ROS-free runners accept and reject the same values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
import math
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from chariot_gait.config import (gait_from_params, GAIT_PARAMETERS, GAIT_TYPES, GaitParams,
                                 swing_from_params, SwingParams)
from chariot_model.balance import balance_from_params, BalanceParams, WHEEL_MODE_PARAMETERS
from chariot_model.frames import BASE_FRAME_PARAMETERS, Frames, frames_from_params
from chariot_model.geometry import robot_from_params, ROBOT_PARAMETERS, RobotGeometry
from chariot_model.modes import MODE_PARAMETERS, ModeParams, modes_from_params
from chariot_model.schema import default_of, nest, ParamSpec
from chariot_model.validation import ConfigError


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """Build the ROS parameter descriptor of a spec: description, range, read-only flag."""
    desc = ParameterDescriptor(name=spec.name, description=spec.description,
                               read_only=spec.read_only)
    if spec.low is not None and spec.high is not None and not spec.is_list:
        if spec.kind is int:
            desc.integer_range = [IntegerRange(from_value=int(spec.low),
                                               to_value=int(spec.high), step=0)]
        elif spec.kind is float:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    constraints = []
    if spec.choices:
        constraints.append('one of: ' + ', '.join(spec.choices))
    if spec.low is not None and spec.high is not None and spec.is_list:
        constraints.append(f'each element in [{spec.low:g}, {spec.high:g}]')
    if spec.read_only:
        constraints.append('read-only: set it at start-up (restart to change)')
    desc.additional_constraints = '; '.join(constraints)
    return desc


# The gait node's own settings (the rest of the ``gait:`` section, after the gait's).
NODE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('cmd_vel_timeout', 0.5,
              '[s] without a fresh valid command for this long the target ramps to zero '
              '(must be > 0)', 0.0, 60.0),
    ParamSpec('cmd_vel_stamped', False,
              'subscribe cmd_vel as geometry_msgs/TwistStamped instead of Twist',
              read_only=True),
    ParamSpec('max_linear_speed', 1.0, '[m/s] commands are clamped to this |linear.x|',
              0.0, 10.0),
    ParamSpec('max_angular_speed', 1.0, '[rad/s] commands are clamped to this |angular.z|',
              0.0, 10.0),
    ParamSpec('timeout_ramp_time', 0.5,
              '[s] ramp of the target to zero after the command timeout (0: at once)',
              0.0, 60.0),
    ParamSpec('diagnostics_period', 1.0, '[s] period of the /diagnostics summary',
              0.01, 60.0, True),
    ParamSpec('publish_markers', True, 'publish foot_markers (MarkerArray) for RViz'),
    ParamSpec('markers_period', 0.2,
              '[s] period of foot_markers (RViz needs a few Hz, not the gait rate)',
              0.01, 60.0, True),
    ParamSpec('mode_button', -1,
              'joystick button (sensor_msgs/Joy on joy, buttons index) that toggles wheel / '
              'leg-wheel mode on its press; -1: off (no joy subscription)', -1, 127, True),
    ParamSpec('mode_state_timeout', 0.5,
              '[s] no locomotion_state from the robot this long: it is not following (mode '
              'requests refused; in a balancing phase the kickstand)', 0.01, 60.0),
) + BASE_FRAME_PARAMETERS   # frame of foot_targets, cmd_vel_limited, markers


def param_specs() -> tuple[ParamSpec, ...]:
    """All parameters of the gait node, shared geometry and wheel mode first."""
    return ROBOT_PARAMETERS + WHEEL_MODE_PARAMETERS + MODE_PARAMETERS + GAIT_PARAMETERS + \
        NODE_PARAMETERS


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@dataclass(frozen=True)
class NodeSettings:
    """The gait node's own settings (not part of the gait library)."""

    cmd_vel_timeout: float = default_of(NODE_PARAMETERS, 'cmd_vel_timeout')         # [s]
    cmd_vel_stamped: bool = default_of(NODE_PARAMETERS, 'cmd_vel_stamped')
    max_linear_speed: float = default_of(NODE_PARAMETERS, 'max_linear_speed')       # [m/s]
    max_angular_speed: float = default_of(NODE_PARAMETERS, 'max_angular_speed')     # [rad/s]
    timeout_ramp_time: float = default_of(NODE_PARAMETERS, 'timeout_ramp_time')     # [s]
    diagnostics_period: float = default_of(NODE_PARAMETERS, 'diagnostics_period')   # [s]
    publish_markers: bool = default_of(NODE_PARAMETERS, 'publish_markers')
    markers_period: float = default_of(NODE_PARAMETERS, 'markers_period')           # [s]
    mode_button: int = default_of(NODE_PARAMETERS, 'mode_button')     # -1: off
    mode_state_timeout: float = default_of(NODE_PARAMETERS, 'mode_state_timeout')   # [s]
    base_frame_id: str = default_of(NODE_PARAMETERS, 'base_frame_id')
    tf_prefix: str = default_of(NODE_PARAMETERS, 'tf_prefix')

    def __post_init__(self) -> None:
        """Validate the settings; raise :class:`ConfigError` naming the parameter."""
        self.frames()
        for key in ('cmd_vel_timeout', 'max_linear_speed', 'max_angular_speed',
                    'diagnostics_period', 'markers_period', 'mode_state_timeout'):
            value = getattr(self, key)
            if not (_number(value) and math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{key} must be a finite number > 0, got {value!r}')
        if not (isinstance(self.mode_button, int) and self.mode_button >= -1):
            raise ConfigError(f'mode_button must be an integer >= -1, got {self.mode_button!r}')
        ramp = self.timeout_ramp_time
        if not (_number(ramp) and math.isfinite(ramp) and ramp >= 0.0):
            raise ConfigError(f'timeout_ramp_time must be a finite number >= 0, got {ramp!r}')

    def frames(self) -> Frames:
        """Return the frames the node writes (only the base frame is used)."""
        return frames_from_params({'base_frame_id': self.base_frame_id,
                                   'tf_prefix': self.tf_prefix})


NODE_SETTING_KEYS = tuple(f.name for f in fields(NodeSettings))


@dataclass(frozen=True)
class NodeConfig:
    """Everything the gait node runs with, validated."""

    robot: RobotGeometry
    swing: SwingParams
    gait: GaitParams
    settings: NodeSettings
    balance: BalanceParams          # wheel mode's law (its command bounds)
    modes: ModeParams               # the mode machine


def build_config(values: Mapping[str, Any]) -> NodeConfig:
    """Validate a full set of parameter values (dotted names); raise :class:`ConfigError`."""
    tree = nest(values)
    robot = robot_from_params(tree)
    swing = swing_from_params(tree)
    gait_type = values['gait_type']
    if gait_type not in GAIT_TYPES:
        raise ConfigError(f'gait_type must be one of {GAIT_TYPES}, got {gait_type!r}')
    gait = gait_from_params(tree, gait_type, robot)
    if gait.t_cr < gait.period:
        raise ConfigError(f't_cr ({gait.t_cr} s) must be >= gait_period ({gait.period} s), '
                          'or support feet can pass their limit between two cycles')
    settings = NodeSettings(**{key: values[key] for key in NODE_SETTING_KEYS})
    return NodeConfig(robot=robot, swing=swing, gait=gait, settings=settings,
                      balance=balance_from_params(tree), modes=modes_from_params(tree))


def declare_all(node: Node, specs: Sequence[ParamSpec] | None = None) -> dict[str, Any]:
    """
    Declare parameters on ``node`` (default: the gait node's); return their values.

    Overrides are applied.  Raises the rclpy parameter exceptions for overrides of the wrong
    type or out of range.
    """
    values: dict[str, Any] = {}
    for spec in param_specs() if specs is None else specs:
        param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        values[spec.name] = to_python(param)
    return values


def to_python(param: Parameter) -> Any:
    """Return the value of an rclpy parameter as plain Python (lists, not arrays)."""
    value = param.value
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        return list(value)
    return value
