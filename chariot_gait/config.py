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
Robot geometry and gait settings as frozen, validated dataclasses.

Values come from Table 1 of the paper (Chariot 3) and Sec. 3 (swing parameters), stored in
``config/chariot3.yaml`` in the ROS 2 parameter-file layout so that the nodes and the ROS-free
library read one file.  Every dataclass checks its values on construction and raises
:class:`ConfigError` naming the offending key.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

import yaml

GAIT_TYPES = ('free', 'creep')
LIFT_RULE_SPEEDS = ('max_previous_allowed', 'restricted', 'command')
HALT_REMEDIES = ('none', 'land_early')


class ConfigError(ValueError):
    """A configuration value is missing, malformed or out of range."""


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


def _finite(name: str, value: float) -> float:
    _require(isinstance(value, (int, float)) and not isinstance(value, bool),
             f'{name} must be a number, got {value!r}')
    _require(math.isfinite(value), f'{name} must be finite, got {value!r}')
    return float(value)


def _positive(name: str, value: float) -> float:
    value = _finite(name, value)
    _require(value > 0.0, f'{name} must be > 0, got {value!r}')
    return value


@dataclass(frozen=True)
class Workspace:
    """
    Annular-sector workspace of one leg in the horizontal plane (Sec. 2.2, Fig. 5).

    Centred on the leg's yaw axis ``(base_x, base_y)``.  A body-frame direction ``phi`` maps
    to the workspace angle ``a`` by ``phi = zero_angle + turn * a``.
    """

    base_x: float     # [m]
    base_y: float     # [m]
    r_min: float      # [m]
    r_max: float      # [m]
    zero_angle: float  # [rad] body-frame direction of workspace angle 0 (lateral, outward)
    turn: float       # +1: workspace angle grows counter-clockwise, -1: clockwise
    a_min: float      # [rad]
    a_max: float      # [rad]

    def __post_init__(self) -> None:
        """Validate the sector."""
        _require(0.0 <= self.r_min < self.r_max, 'workspace needs 0 <= r_min < r_max, got '
                 f'{self.r_min}, {self.r_max}')
        _require(self.a_min < self.a_max < self.a_min + math.pi,
                 'workspace angle range must be increasing and narrower than 180 deg, got '
                 f'{math.degrees(self.a_min)}..{math.degrees(self.a_max)} deg')
        _require(self.turn in (1.0, -1.0), f'workspace turn must be +1 or -1, got {self.turn}')

    @property
    def centre(self) -> tuple[float, float]:
        """Workspace centre: mid radius, mid angle (the landing-point rule's reference)."""
        r = 0.5 * (self.r_min + self.r_max)
        phi = self.zero_angle + self.turn * 0.5 * (self.a_min + self.a_max)
        return (self.base_x + r * math.cos(phi), self.base_y + r * math.sin(phi))

    def angle_of(self, x: float, y: float) -> float:
        """Workspace angle [rad] of body-frame point (x, y), wrapped about the sector middle."""
        phi = math.atan2(y - self.base_y, x - self.base_x)
        mid = 0.5 * (self.a_min + self.a_max)
        rel = (phi - self.zero_angle) * self.turn - mid
        rel = (rel + math.pi) % (2.0 * math.pi) - math.pi
        return rel + mid

    def contains(self, x: float, y: float, tol: float = 1e-6) -> bool:
        """Whether (x, y) lies in the sector, ``tol`` [m] of slack on every border."""
        r = math.hypot(x - self.base_x, y - self.base_y)
        if r < self.r_min - tol or r > self.r_max + tol:
            return False
        a = self.angle_of(x, y)
        slack = tol / max(r, 1e-9)
        return self.a_min - slack <= a <= self.a_max + slack


@dataclass(frozen=True)
class LegGeometry:
    """One leg: name, yaw-axis position and workspace."""

    name: str
    base_z: float     # [m] hip height above the wheel axle
    workspace: Workspace

    @property
    def base_x(self) -> float:
        """Yaw-axis x [m] in base_link."""
        return self.workspace.base_x

    @property
    def base_y(self) -> float:
        """Yaw-axis y [m] in base_link."""
        return self.workspace.base_y


@dataclass(frozen=True)
class RobotGeometry:
    """Table 1 of the paper: legs, links, wheels, mass."""

    legs: tuple[LegGeometry, ...]
    link_lengths: tuple[float, float, float]   # [m]
    wheel_diameter: float                       # [m]
    tread: float                                # [m]
    mass: float                                 # [kg]
    cog_x: float = 0.0                          # [m]
    cog_y: float = 0.0                          # [m]

    def __post_init__(self) -> None:
        """Validate the robot."""
        _require(len(self.legs) >= 2, 'robot needs at least two legs')
        names = [leg.name for leg in self.legs]
        _require(len(set(names)) == len(names), f'leg names must be unique, got {names}')
        _require(len(self.link_lengths) == 3 and all(v > 0 for v in self.link_lengths),
                 f'link_lengths must be three positive lengths, got {self.link_lengths}')
        _positive('robot.wheel_diameter', self.wheel_diameter)
        _positive('robot.tread', self.tread)
        _positive('robot.mass', self.mass)

    @property
    def wheel_radius(self) -> float:
        """Wheel radius [m]; the ground lies at z = -wheel_radius in base_link."""
        return 0.5 * self.wheel_diameter

    @property
    def leg_names(self) -> tuple[str, ...]:
        """Leg names in configuration order."""
        return tuple(leg.name for leg in self.legs)

    def leg(self, name: str) -> LegGeometry:
        """Look a leg up by name."""
        for leg in self.legs:
            if leg.name == name:
                return leg
        raise KeyError(name)


@dataclass(frozen=True)
class SwingParams:
    """Rectangular swing of Sec. 2.2: lift, horizontal return, place (Eq. 3)."""

    h_lift: float = 0.15   # [m]
    v_up: float = 0.5      # [m/s]
    v_r: float = 0.5       # [m/s]
    v_down: float = 0.5    # [m/s]

    def __post_init__(self) -> None:
        """Validate the swing."""
        for key in ('h_lift', 'v_up', 'v_r', 'v_down'):
            _positive(f'swing.{key}', getattr(self, key))

    @property
    def t_up(self) -> float:
        """T_up = h_lift / v_up [s] (Eq. 3)."""
        return self.h_lift / self.v_up

    @property
    def t_down(self) -> float:
        """T_down = h_lift / v_down [s] (Eq. 3)."""
        return self.h_lift / self.v_down


@dataclass(frozen=True)
class GaitParams:
    """
    Settings of one gait: its leg groups, restriction policy and the open points.

    ``groups`` is data: each group is a tuple of leg names of which at most one swings.
    The free gait is ``(('fl', 'fr'), ('hl', 'hr'))`` and restricts only groups with a
    swinging leg; the creep baseline is one group of four that restricts always.
    """

    name: str
    groups: tuple[tuple[str, ...], ...]
    restrict_always: bool
    period: float = 0.03            # [s] gait cycle
    t_cr: float = 0.06              # [s] time margin of Eqs. 5, 8
    lift_rule_speed: str = 'max_previous_allowed'
    workspace_guard: bool = True
    halt_remedy: str = 'land_early'
    halt_speed_ratio: float = 0.05  # [-]
    land_early_stroke: float = 0.10  # [m]

    def __post_init__(self) -> None:
        """Validate the gait settings."""
        _require(len(self.groups) >= 1 and all(len(g) >= 1 for g in self.groups),
                 f'{self.name}.groups must be non-empty groups of legs, got {self.groups}')
        flat = [leg for group in self.groups for leg in group]
        _require(len(set(flat)) == len(flat),
                 f'{self.name}.groups: a leg may belong to one group only, got {self.groups}')
        _positive('gait_period', self.period)
        _finite('t_cr', self.t_cr)
        _require(self.t_cr >= 0.0, f't_cr must be >= 0, got {self.t_cr}')
        _require(self.lift_rule_speed in LIFT_RULE_SPEEDS,
                 f'lift_rule_speed must be one of {LIFT_RULE_SPEEDS}, '
                 f'got {self.lift_rule_speed!r}')
        _require(self.halt_remedy in HALT_REMEDIES,
                 f'halt_remedy must be one of {HALT_REMEDIES}, got {self.halt_remedy!r}')
        _finite('halt_speed_ratio', self.halt_speed_ratio)
        _require(0.0 <= self.halt_speed_ratio < 1.0,
                 f'halt_speed_ratio must be in [0, 1), got {self.halt_speed_ratio}')
        _finite('land_early_stroke', self.land_early_stroke)
        _require(self.land_early_stroke > 0.0,
                 f'land_early_stroke must be > 0, got {self.land_early_stroke}')

    def check_legs(self, robot: RobotGeometry) -> None:
        """Check that the groups name exactly the robot's legs."""
        flat = sorted(leg for group in self.groups for leg in group)
        _require(flat == sorted(robot.leg_names),
                 f'{self.name}.groups must cover every leg of {list(robot.leg_names)} '
                 f'exactly once, got {[list(g) for g in self.groups]}')


@dataclass(frozen=True)
class ChariotConfig:
    """Everything the gait library needs, as loaded from one YAML file."""

    robot: RobotGeometry
    swing: SwingParams
    gaits: Mapping[str, GaitParams]
    default_gait: str = 'free'

    def gait(self, name: str | None = None) -> GaitParams:
        """Return the settings of gait ``name`` (default: the file's ``gait_type``)."""
        key = self.default_gait if name is None else name
        if key not in self.gaits:
            raise ConfigError(f'unknown gait {key!r}; known: {sorted(self.gaits)}')
        return self.gaits[key]


def _section(doc: Mapping[str, Any], node: str) -> Mapping[str, Any]:
    block = doc.get(node, {}) or {}
    _require(isinstance(block, Mapping), f'section {node!r} must be a mapping')
    params = block.get('ros__parameters', {}) or {}
    _require(isinstance(params, Mapping), f'section {node!r}.ros__parameters must be a mapping')
    return params


def _get(params: Mapping[str, Any], dotted: str, default: Any = None) -> Any:
    node: Any = params
    for part in dotted.split('.'):
        if not isinstance(node, Mapping) or part not in node:
            if default is None:
                raise ConfigError(f'missing parameter {dotted!r}')
            return default
        node = node[part]
    return node


def _per_leg(params: Mapping[str, Any], key: str, count: int) -> list[float]:
    values = _get(params, key)
    _require(isinstance(values, Sequence) and not isinstance(values, str)
             and len(values) == count,
             f'{key} must be a list of {count} values (one per leg), got {values!r}')
    return [_finite(f'{key}[{i}]', v) for i, v in enumerate(values)]


def robot_from_params(params: Mapping[str, Any]) -> RobotGeometry:
    """Build the :class:`RobotGeometry` from the shared ``robot.*`` parameters."""
    names = _get(params, 'robot.leg_names')
    _require(isinstance(names, Sequence) and not isinstance(names, str)
             and all(isinstance(n, str) and n for n in names),
             f'robot.leg_names must be a list of names, got {names!r}')
    count = len(names)
    xs = _per_leg(params, 'robot.leg_base_x', count)
    ys = _per_leg(params, 'robot.leg_base_y', count)
    zs = _per_leg(params, 'robot.leg_base_z', count)
    toward = _per_leg(params, 'robot.leg_toward', count)
    r_min = _finite('robot.workspace_r_min', _get(params, 'robot.workspace_r_min'))
    r_max = _finite('robot.workspace_r_max', _get(params, 'robot.workspace_r_max'))
    a_min = math.radians(_finite('robot.workspace_angle_min_deg',
                                 _get(params, 'robot.workspace_angle_min_deg')))
    a_max = math.radians(_finite('robot.workspace_angle_max_deg',
                                 _get(params, 'robot.workspace_angle_max_deg')))
    legs = []
    for name, x, y, z, tw in zip(names, xs, ys, zs, toward, strict=True):
        _require(y != 0.0, f'leg {name}: leg_base_y must be nonzero (its sign is the side)')
        _require(tw in (1.0, -1.0), f'leg {name}: leg_toward must be +1 or -1, got {tw}')
        side = 1.0 if y > 0.0 else -1.0
        legs.append(LegGeometry(
            name=name, base_z=z,
            workspace=Workspace(base_x=x, base_y=y, r_min=r_min, r_max=r_max,
                                zero_angle=side * math.pi / 2.0, turn=-side * tw,
                                a_min=a_min, a_max=a_max)))
    links = _get(params, 'robot.link_lengths')
    _require(isinstance(links, Sequence) and len(links) == 3,
             f'robot.link_lengths must be three lengths, got {links!r}')
    return RobotGeometry(
        legs=tuple(legs),
        link_lengths=(_positive('robot.link_lengths[0]', links[0]),
                      _positive('robot.link_lengths[1]', links[1]),
                      _positive('robot.link_lengths[2]', links[2])),
        wheel_diameter=_positive('robot.wheel_diameter', _get(params, 'robot.wheel_diameter')),
        tread=_positive('robot.tread', _get(params, 'robot.tread')),
        mass=_positive('robot.mass', _get(params, 'robot.mass')),
        cog_x=_finite('robot.cog_x', _get(params, 'robot.cog_x', 0.0)),
        cog_y=_finite('robot.cog_y', _get(params, 'robot.cog_y', 0.0)))


def swing_from_params(params: Mapping[str, Any]) -> SwingParams:
    """Build the :class:`SwingParams` from the gait node's ``swing.*`` parameters."""
    return SwingParams(**{key: _positive(f'swing.{key}', _get(params, f'swing.{key}'))
                          for key in ('h_lift', 'v_up', 'v_r', 'v_down')})


def _groups(value: Any, key: str) -> tuple[tuple[str, ...], ...]:
    _require(isinstance(value, Sequence) and not isinstance(value, str) and bool(value),
             f'{key} must be a list of groups such as ["fl fr", "hl hr"], got {value!r}')
    groups = []
    for item in value:
        if isinstance(item, str):
            groups.append(tuple(item.split()))
        else:
            _require(isinstance(item, Sequence) and all(isinstance(n, str) for n in item),
                     f'{key}: each group is a string of leg names, got {item!r}')
            groups.append(tuple(item))
    return tuple(groups)


def gait_from_params(params: Mapping[str, Any], name: str,
                     robot: RobotGeometry) -> GaitParams:
    """Build the :class:`GaitParams` of gait ``name`` from the ``gait`` node parameters."""
    gait = GaitParams(
        name=name,
        groups=_groups(_get(params, f'{name}.groups'), f'{name}.groups'),
        restrict_always=bool(_get(params, f'{name}.restrict_always', False)),
        period=_positive('gait_period', _get(params, 'gait_period')),
        t_cr=_finite('t_cr', _get(params, 't_cr')),
        lift_rule_speed=str(_get(params, 'lift_rule_speed', 'max_previous_allowed')),
        workspace_guard=bool(_get(params, 'workspace_guard', True)),
        halt_remedy=str(_get(params, f'{name}.halt_remedy',
                             _get(params, 'halt_remedy', 'land_early'))),
        halt_speed_ratio=_finite('halt_speed_ratio', _get(params, 'halt_speed_ratio', 0.05)),
        land_early_stroke=_finite('land_early_stroke',
                                  _get(params, 'land_early_stroke', 0.10)))
    gait.check_legs(robot)
    return gait


def config_from_document(doc: Mapping[str, Any]) -> ChariotConfig:
    """Build a :class:`ChariotConfig` from a parsed parameter file."""
    _require(isinstance(doc, Mapping), 'configuration must be a YAML mapping')
    shared = _section(doc, '/**')
    gait_params = _section(doc, 'gait')
    robot = robot_from_params(shared)
    swing = swing_from_params(gait_params)
    gaits = {name: gait_from_params(gait_params, name, robot)
             for name in GAIT_TYPES if name in gait_params}
    _require(bool(gaits), f'the gait section defines none of the gaits {GAIT_TYPES}')
    default = str(_get(gait_params, 'gait_type', 'free'))
    _require(default in gaits, f'gait_type {default!r} is not defined; known: {sorted(gaits)}')
    return ChariotConfig(robot=robot, swing=swing, gaits=gaits, default_gait=default)


def load_config(path: str | Path) -> ChariotConfig:
    """Read and validate a Chariot parameter file."""
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        raise ConfigError(f'cannot read configuration {path}: {exc.strerror}') from exc
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f'{path} is not valid YAML: {exc}') from exc
    try:
        return config_from_document(doc)
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from exc


def default_config_path() -> Path:
    """Path of the installed (or source-tree) ``chariot3.yaml``."""
    from chariot_gait.resources import share_file
    return share_file('config/chariot3.yaml')
