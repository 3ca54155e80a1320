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
Parameters of the gait node: declaration with descriptors, validation, conversion.

Every parameter is declared with a default (Table 1 of the paper, the values of
``config/chariot3.yaml``), a description and, for numbers, a range.  The whole set is
validated by building the ROS-free configuration objects of :mod:`chariot_gait.config` from it,
so the node and the kinematic scenario runner accept and reject the same values.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
import math
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from chariot_gait.config import (gait_from_params, GAIT_TYPES, GaitParams, swing_from_params,
                                 SwingParams)
from chariot_model.geometry import robot_from_params, RobotGeometry
from chariot_model.validation import ConfigError


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter: name, default, description and admissible range."""

    name: str
    default: Any
    description: str
    low: float | None = None        # inclusive range of a number parameter
    high: float | None = None
    read_only: bool = False         # needs a restart (geometry, topic types, timer periods)

    def descriptor(self) -> ParameterDescriptor:
        """Build the ROS parameter descriptor: description, range, read-only flag."""
        desc = ParameterDescriptor(name=self.name, description=self.description,
                                   read_only=self.read_only)
        if self.low is not None and self.high is not None:
            if isinstance(self.default, bool):
                pass
            elif isinstance(self.default, int):
                desc.integer_range = [IntegerRange(from_value=int(self.low),
                                                   to_value=int(self.high), step=0)]
            elif isinstance(self.default, float):
                desc.floating_point_range = [FloatingPointRange(
                    from_value=float(self.low), to_value=float(self.high), step=0.0)]
        if self.read_only:
            desc.additional_constraints = 'read-only: set it at start-up (restart to change)'
        return desc


def robot_specs() -> tuple[ParamSpec, ...]:
    """Return the shared ``robot.*`` geometry parameters (the ``/**`` section)."""
    ro = True
    return (
        ParamSpec('robot.leg_names', ['fl', 'fr', 'hl', 'hr'],
                  'leg names; per-leg lists follow this order', read_only=ro),
        ParamSpec('robot.leg_base_x', [0.46, 0.46, -0.46, -0.46],
                  '[m] x of each leg yaw axis in base_link', read_only=ro),
        ParamSpec('robot.leg_base_y', [0.20, -0.20, 0.20, -0.20],
                  '[m] y of each leg yaw axis in base_link; the sign is the side', read_only=ro),
        ParamSpec('robot.leg_base_z', [0.0, 0.0, 0.0, 0.0],
                  '[m] hip height of each leg above the wheel axle', read_only=ro),
        ParamSpec('robot.leg_toward', [1, 1, -1, -1],
                  '+1: workspace angle grows toward +x (front legs), -1: toward -x',
                  read_only=ro),
        ParamSpec('robot.link_lengths', [0.08, 0.30, 0.38],
                  '[m] lengths of the 1st (yaw), 2nd and 3rd (pitch) links', read_only=ro),
        ParamSpec('robot.workspace_r_min', 0.30, '[m] inner radius of the workspace sector',
                  0.0, 5.0, ro),
        ParamSpec('robot.workspace_r_max', 0.60, '[m] outer radius of the workspace sector',
                  0.0, 5.0, ro),
        ParamSpec('robot.workspace_angle_min_deg', -20.0,
                  '[deg] start angle of the workspace sector from lateral-outward',
                  -180.0, 180.0, ro),
        ParamSpec('robot.workspace_angle_max_deg', 60.0,
                  '[deg] end angle of the workspace sector from lateral-outward',
                  -180.0, 180.0, ro),
        ParamSpec('robot.wheel_diameter', 0.60,
                  '[m] wheel diameter; the ground is at z = -diameter / 2 in base_link',
                  0.01, 5.0, ro),
        ParamSpec('robot.tread', 0.58, '[m] distance between the wheel contacts',
                  0.01, 5.0, ro),
        ParamSpec('robot.mass', 65.0, '[kg] robot mass', 0.1, 10000.0, ro),
        ParamSpec('robot.cog_x', 0.0, '[m] centre of gravity x in base_link', -5.0, 5.0, ro),
        ParamSpec('robot.cog_y', 0.0, '[m] centre of gravity y in base_link', -5.0, 5.0, ro),
    )


def _gait_specs() -> tuple[ParamSpec, ...]:
    return (
        ParamSpec('gait_period', 0.03, '[s] gait cycle (timer period of the node)',
                  0.001, 1.0, True),
        ParamSpec('gait_type', 'free', 'gait to run: ' + ' | '.join(GAIT_TYPES),
                  read_only=True),
        ParamSpec('swing.h_lift', 0.15, '[m] lift height of the rectangular swing', 0.001, 2.0),
        ParamSpec('swing.v_up', 0.5, '[m/s] lifting speed', 0.001, 10.0),
        ParamSpec('swing.v_r', 0.5, '[m/s] horizontal return speed', 0.001, 10.0),
        ParamSpec('swing.v_down', 0.5, '[m/s] placing speed', 0.001, 10.0),
        ParamSpec('t_cr', 0.06, '[s] time margin of Eqs. 5 and 8 (>= one gait period)',
                  0.0, 10.0),
        ParamSpec('free.groups', ['fl fr', 'hl hr'],
                  'free gait: leg groups, each a string of leg names', read_only=True),
        ParamSpec('free.restrict_always', False,
                  'free gait: restrict also groups without a swinging leg'),
        ParamSpec('creep.groups', ['fl fr hl hr'],
                  'creep gait: leg groups, each a string of leg names', read_only=True),
        ParamSpec('creep.restrict_always', True,
                  'creep gait: restrict also groups without a swinging leg'),
        ParamSpec('creep.halt_remedy', 'none',
                  'creep gait: its own halt_remedy (none: the rules of ref. [4] alone)'),
        ParamSpec('free_va.groups', ['fl fr', 'hl hr'],
                  'velocity-aware free gait: leg groups, each a string of leg names',
                  read_only=True),
        ParamSpec('free_va.restrict_always', False,
                  'velocity-aware free gait: restrict also groups without a swinging leg'),
        ParamSpec('free_va.lift_rule', 'velocity_aware',
                  'velocity-aware free gait: lift and landing rule: paper | velocity_aware'),
        ParamSpec('free_va.landing_candidates', 9,
                  '[-] velocity-aware free gait: candidate grid per axis (Eq. VA-2)', 2, 64),
        ParamSpec('free_va.landing_inset', 0.02,
                  '[m] velocity-aware free gait: candidates this far inside the border',
                  0.0001, 0.05),
        ParamSpec('free_va.landing_shift', 0.005,
                  '[m] velocity-aware free gait: landing this far past the entry point Q',
                  0.0001, 0.05),
        ParamSpec('free_va.direction_bin_deg', 1.0,
                  '[deg] velocity-aware free gait: landing table resolution', 0.01, 10.0),
        ParamSpec('free_va.swing_path', 'blended',
                  'velocity-aware free gait: swing path: rectangular | blended'),
        ParamSpec('free_va.blend_clearance', 0.03,
                  '[m] blended swing: height cleared before moving toward x_d', 0.001, 2.0),
        ParamSpec('free_va.blend_run', 0.25,
                  '[m] blended swing: horizontal run of each ramp', 0.001, 2.0),
        ParamSpec('free_va.landing_spread_deg', 0.0,
                  '[deg] velocity-aware free gait: landing must hold for turns this far (VA-3)',
                  0.0, 90.0),
        ParamSpec('free_va.landing_min_gain', 0.02,
                  '[-] velocity-aware free gait: land by (VA-2) only where its k beats the '
                  "centre landing's by this fraction", 0.0, 1.0),
        ParamSpec('free_va.steady_tolerance_deg', 3.0,
                  '[deg] velocity-aware free gait: band of a steady command direction (VA-4)',
                  0.0, 180.0),
        ParamSpec('free_va.steady_time', 1.0,
                  '[s] velocity-aware free gait: steady this long before landing by (VA-2)',
                  0.0, 60.0),
        ParamSpec('lift_rule_speed', 'max_previous_allowed',
                  'speed of the lift rule: max_previous_allowed | restricted | command'),
        ParamSpec('workspace_guard', True,
                  'slow the body so that no support foot leaves its workspace in a cycle'),
        ParamSpec('halt_remedy', 'land_early', 'remedy for halts: none | land_early'),
        ParamSpec('halt_speed_ratio', 0.05, '[-] halt threshold as a fraction of the command',
                  0.0, 1.0),
        ParamSpec('land_early_stroke', 0.10, '[m] path a foot landing early must have ahead',
                  0.001, 2.0),
    )


def _node_specs() -> tuple[ParamSpec, ...]:
    return (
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
    )


def param_specs() -> tuple[ParamSpec, ...]:
    """All parameters of the gait node, shared geometry first."""
    return robot_specs() + _gait_specs() + _node_specs()


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@dataclass(frozen=True)
class NodeSettings:
    """The gait node's own settings (not part of the gait library)."""

    cmd_vel_timeout: float = 0.5       # [s]
    cmd_vel_stamped: bool = False
    max_linear_speed: float = 1.0      # [m/s]
    max_angular_speed: float = 1.0     # [rad/s]
    timeout_ramp_time: float = 0.5     # [s]
    diagnostics_period: float = 1.0    # [s]
    publish_markers: bool = True
    markers_period: float = 0.2        # [s]

    def __post_init__(self) -> None:
        """Validate the settings; raise :class:`ConfigError` naming the parameter."""
        for key in ('cmd_vel_timeout', 'max_linear_speed', 'max_angular_speed',
                    'diagnostics_period', 'markers_period'):
            value = getattr(self, key)
            if not (_number(value) and math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{key} must be a finite number > 0, got {value!r}')
        ramp = self.timeout_ramp_time
        if not (_number(ramp) and math.isfinite(ramp) and ramp >= 0.0):
            raise ConfigError(f'timeout_ramp_time must be a finite number >= 0, got {ramp!r}')


NODE_SETTING_KEYS = tuple(f.name for f in fields(NodeSettings))


@dataclass(frozen=True)
class NodeConfig:
    """Everything the gait node runs with, validated."""

    robot: RobotGeometry
    swing: SwingParams
    gait: GaitParams
    settings: NodeSettings


def nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Turn dotted names ``{'a.b': 1}`` into nested mappings ``{'a': {'b': 1}}``."""
    tree: dict[str, Any] = {}
    for name, value in flat.items():
        node = tree
        parts = name.split('.')
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return tree


def flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Inverse of :func:`nest`: nested mappings (a YAML section) to dotted names."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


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
    return NodeConfig(robot=robot, swing=swing, gait=gait, settings=settings)


def declare_all(node: Node, specs: Sequence[ParamSpec] | None = None) -> dict[str, Any]:
    """
    Declare parameters on ``node`` (default: the gait node's); return their values.

    Overrides are applied.  Raises the rclpy parameter exceptions for overrides of the wrong
    type or out of range.
    """
    values: dict[str, Any] = {}
    for spec in param_specs() if specs is None else specs:
        param = node.declare_parameter(spec.name, spec.default, spec.descriptor())
        values[spec.name] = to_python(param)
    return values


def to_python(param: Parameter) -> Any:
    """Return the value of an rclpy parameter as plain Python (lists, not arrays)."""
    value = param.value
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        return list(value)
    return value
