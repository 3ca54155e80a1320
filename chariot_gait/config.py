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
Gait settings as frozen, validated dataclasses, and the loader of a whole parameter file.

Values come from Sec. 3 of the paper (swing parameters) and the open points of READING.md,
stored in ``config/chariot3.yaml`` in the ROS 2 parameter-file layout so that the nodes and the
ROS-free library read one file.  The robot geometry is :mod:`chariot_model.geometry`'s.
Every dataclass checks its values on construction and raises :class:`ConfigError` naming the
offending key.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from chariot_model.geometry import robot_from_params, RobotGeometry
from chariot_model.params_file import node_section, read_parameter_file, SHARED
from chariot_model.validation import ConfigError, finite, get, positive, require

GAIT_TYPES = ('free', 'creep', 'free_va')
LIFT_RULES = ('paper', 'velocity_aware')
SWING_PATHS = ('rectangular', 'blended')
LIFT_RULE_SPEEDS = ('max_previous_allowed', 'restricted', 'command')
HALT_REMEDIES = ('none', 'land_early')

__all__ = ['ChariotConfig', 'ConfigError', 'GaitParams', 'SwingParams', 'load_config']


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
            positive(f'swing.{key}', getattr(self, key))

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
    lift_rule: str = 'paper'        # paper (Eqs. 3-7, centre landing) | velocity_aware
    landing_candidates: int = 9     # [-] velocity_aware: grid size per axis (VA-2)
    landing_inset: float = 0.02     # [m] velocity_aware: candidates this far inside
    landing_shift: float = 0.005    # [m] velocity_aware: landing this far past Q
    direction_bin_deg: float = 1.0  # [deg] velocity_aware: landing table resolution
    landing_spread_deg: float = 0.0  # [deg] velocity_aware: robustness to turns (VA-3)
    landing_min_gain: float = 0.02  # [-] velocity_aware: (VA-2) only if k beats the centre's
    steady_tolerance_deg: float = 3.0  # [deg] velocity_aware: steady command band (VA-4)
    steady_time: float = 1.0        # [s] velocity_aware: steady this long before (VA-2)
    swing_path: str = 'rectangular'  # rectangular (Eq. 3) | blended (chariot_gait.blended_swing)
    blend_clearance: float = 0.03   # [m] blended: height cleared before moving toward x_d
    blend_run: float = 0.25         # [m] blended: horizontal run of each ramp

    def __post_init__(self) -> None:
        """Validate the gait settings."""
        require(len(self.groups) >= 1 and all(len(g) >= 1 for g in self.groups),
                f'{self.name}.groups must be non-empty groups of legs, got {self.groups}')
        flat = [leg for group in self.groups for leg in group]
        require(len(set(flat)) == len(flat),
                f'{self.name}.groups: a leg may belong to one group only, got {self.groups}')
        positive('gait_period', self.period)
        finite('t_cr', self.t_cr)
        require(self.t_cr >= 0.0, f't_cr must be >= 0, got {self.t_cr}')
        require(self.lift_rule_speed in LIFT_RULE_SPEEDS,
                f'lift_rule_speed must be one of {LIFT_RULE_SPEEDS}, '
                f'got {self.lift_rule_speed!r}')
        require(self.halt_remedy in HALT_REMEDIES,
                f'halt_remedy must be one of {HALT_REMEDIES}, got {self.halt_remedy!r}')
        finite('halt_speed_ratio', self.halt_speed_ratio)
        require(0.0 <= self.halt_speed_ratio < 1.0,
                f'halt_speed_ratio must be in [0, 1), got {self.halt_speed_ratio}')
        finite('land_early_stroke', self.land_early_stroke)
        require(self.land_early_stroke > 0.0,
                f'land_early_stroke must be > 0, got {self.land_early_stroke}')
        require(self.lift_rule in LIFT_RULES,
                f'{self.name}.lift_rule must be one of {LIFT_RULES}, got {self.lift_rule!r}')
        require(isinstance(self.landing_candidates, int) and 2 <= self.landing_candidates <= 64,
                f'{self.name}.landing_candidates must be an integer in [2, 64], '
                f'got {self.landing_candidates!r}')
        finite('landing_inset', self.landing_inset)
        require(0.0 < self.landing_inset <= 0.05,
                f'{self.name}.landing_inset must be in (0, 0.05] m, got {self.landing_inset}')
        finite('landing_shift', self.landing_shift)
        require(0.0 < self.landing_shift <= 0.05,
                f'{self.name}.landing_shift must be in (0, 0.05] m, got {self.landing_shift}')
        finite('direction_bin_deg', self.direction_bin_deg)
        require(0.0 < self.direction_bin_deg <= 10.0,
                f'{self.name}.direction_bin_deg must be in (0, 10], '
                f'got {self.direction_bin_deg}')
        finite('landing_spread_deg', self.landing_spread_deg)
        require(0.0 <= self.landing_spread_deg <= 90.0,
                f'{self.name}.landing_spread_deg must be in [0, 90], '
                f'got {self.landing_spread_deg}')
        finite('landing_min_gain', self.landing_min_gain)
        require(0.0 <= self.landing_min_gain <= 1.0,
                f'{self.name}.landing_min_gain must be in [0, 1], got {self.landing_min_gain}')
        finite('steady_tolerance_deg', self.steady_tolerance_deg)
        require(0.0 <= self.steady_tolerance_deg <= 180.0,
                f'{self.name}.steady_tolerance_deg must be in [0, 180], '
                f'got {self.steady_tolerance_deg}')
        require(self.swing_path in SWING_PATHS,
                f'{self.name}.swing_path must be one of {SWING_PATHS}, got {self.swing_path!r}')
        finite('blend_clearance', self.blend_clearance)
        require(self.blend_clearance > 0.0,
                f'{self.name}.blend_clearance must be > 0, got {self.blend_clearance}')
        finite('blend_run', self.blend_run)
        require(self.blend_run > 0.0, f'{self.name}.blend_run must be > 0, got {self.blend_run}')
        finite('steady_time', self.steady_time)
        require(0.0 <= self.steady_time <= 60.0,
                f'{self.name}.steady_time must be in [0, 60] s, got {self.steady_time}')

    def check_legs(self, robot: RobotGeometry) -> None:
        """Check that the groups name exactly the robot's legs."""
        flat = sorted(leg for group in self.groups for leg in group)
        require(flat == sorted(robot.leg_names),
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


def swing_from_params(params: Mapping[str, Any]) -> SwingParams:
    """Build the :class:`SwingParams` from the gait node's ``swing.*`` parameters."""
    return SwingParams(**{key: positive(f'swing.{key}', get(params, f'swing.{key}'))
                          for key in ('h_lift', 'v_up', 'v_r', 'v_down')})


def _groups(value: Any, key: str) -> tuple[tuple[str, ...], ...]:
    require(isinstance(value, Sequence) and not isinstance(value, str) and bool(value),
            f'{key} must be a list of groups such as ["fl fr", "hl hr"], got {value!r}')
    groups = []
    for item in value:
        if isinstance(item, str):
            groups.append(tuple(item.split()))
        else:
            require(isinstance(item, Sequence) and all(isinstance(n, str) for n in item),
                    f'{key}: each group is a string of leg names, got {item!r}')
            groups.append(tuple(item))
    return tuple(groups)


def _integer(value: Any, key: str) -> int:
    require(isinstance(value, int) and not isinstance(value, bool),
            f'{key} must be an integer, got {value!r}')
    return int(value)


def gait_from_params(params: Mapping[str, Any], name: str,
                     robot: RobotGeometry) -> GaitParams:
    """Build the :class:`GaitParams` of gait ``name`` from the ``gait`` node parameters."""
    gait = GaitParams(
        name=name,
        groups=_groups(get(params, f'{name}.groups'), f'{name}.groups'),
        restrict_always=bool(get(params, f'{name}.restrict_always', False)),
        period=positive('gait_period', get(params, 'gait_period')),
        t_cr=finite('t_cr', get(params, 't_cr')),
        lift_rule_speed=str(get(params, 'lift_rule_speed', 'max_previous_allowed')),
        workspace_guard=bool(get(params, 'workspace_guard', True)),
        halt_remedy=str(get(params, f'{name}.halt_remedy',
                            get(params, 'halt_remedy', 'land_early'))),
        halt_speed_ratio=finite('halt_speed_ratio', get(params, 'halt_speed_ratio', 0.05)),
        land_early_stroke=finite('land_early_stroke',
                                 get(params, 'land_early_stroke', 0.10)),
        lift_rule=str(get(params, f'{name}.lift_rule', 'paper')),
        landing_candidates=_integer(get(params, f'{name}.landing_candidates', 9),
                                    f'{name}.landing_candidates'),
        landing_inset=finite(f'{name}.landing_inset',
                             get(params, f'{name}.landing_inset', 0.02)),
        landing_shift=finite(f'{name}.landing_shift',
                             get(params, f'{name}.landing_shift', 0.005)),
        direction_bin_deg=finite(f'{name}.direction_bin_deg',
                                 get(params, f'{name}.direction_bin_deg', 1.0)),
        landing_spread_deg=finite(f'{name}.landing_spread_deg',
                                  get(params, f'{name}.landing_spread_deg', 0.0)),
        landing_min_gain=finite(f'{name}.landing_min_gain',
                                get(params, f'{name}.landing_min_gain', 0.02)),
        steady_tolerance_deg=finite(f'{name}.steady_tolerance_deg',
                                    get(params, f'{name}.steady_tolerance_deg', 3.0)),
        steady_time=finite(f'{name}.steady_time', get(params, f'{name}.steady_time', 1.0)),
        swing_path=str(get(params, f'{name}.swing_path', 'rectangular')),
        blend_clearance=finite(f'{name}.blend_clearance',
                               get(params, f'{name}.blend_clearance', 0.03)),
        blend_run=finite(f'{name}.blend_run', get(params, f'{name}.blend_run', 0.25)))
    gait.check_legs(robot)
    return gait


def config_from_document(doc: Mapping[str, Any]) -> ChariotConfig:
    """Build a :class:`ChariotConfig` from a parsed parameter file."""
    require(isinstance(doc, Mapping), 'configuration must be a YAML mapping')
    shared = node_section(doc, SHARED)
    gait_params = node_section(doc, 'gait')
    robot = robot_from_params(shared)
    swing = swing_from_params(gait_params)
    gaits = {name: gait_from_params(gait_params, name, robot)
             for name in GAIT_TYPES if name in gait_params}
    require(bool(gaits), f'the gait section defines none of the gaits {GAIT_TYPES}')
    for gait in gaits.values():
        require(gait.swing_path != 'blended' or gait.blend_clearance < swing.h_lift,
                f'{gait.name}.blend_clearance ({gait.blend_clearance} m) must be below '
                f'swing.h_lift ({swing.h_lift} m)')
    default = str(get(gait_params, 'gait_type', 'free'))
    require(default in gaits, f'gait_type {default!r} is not defined; known: {sorted(gaits)}')
    return ChariotConfig(robot=robot, swing=swing, gaits=gaits, default_gait=default)


def load_config(path: str | Path) -> ChariotConfig:
    """Read and validate a Chariot parameter file."""
    doc = read_parameter_file(path)
    try:
        return config_from_document(doc)
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from exc
