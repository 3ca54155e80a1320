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
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from chariot_model.balance import balance_from_params, BalanceParams, WHEEL_MODE_PARAMETERS
from chariot_model.geometry import robot_from_params, RobotGeometry
from chariot_model.modes import MODE_PARAMETERS, ModeParams, modes_from_params
from chariot_model.params_file import node_section, read_parameter_file, SHARED
from chariot_model.schema import check_values, default_of, flatten, ParamSpec
from chariot_model.validation import ConfigError, finite, get, positive, require

GAIT_TYPES = ('free', 'creep', 'free_va')
LIFT_RULES = ('paper', 'velocity_aware')
SWING_PATHS = ('rectangular', 'blended')
LIFT_RULE_SPEEDS = ('max_previous_allowed', 'restricted', 'command')
HALT_REMEDIES = ('none', 'land_early')
LAND_EARLY_PAIRINGS = ('same_side', 'any')   # (VA-7); any: (VA-6) alone

# The gait's parameters (the ``gait:`` section); the gait node adds its own
# (chariot_ros.params.NODE_PARAMETERS).  Per-gait keys are ``<gait>.<key>``.
GAIT_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('gait_period', 0.03, '[s] gait cycle (timer period of the node)',
              0.001, 1.0, True),
    ParamSpec('gait_type', 'free', 'gait to run: ' + ' | '.join(GAIT_TYPES),
              read_only=True, choices=GAIT_TYPES),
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
              'creep gait: its own halt_remedy (none: the rules of ref. [4] alone)',
              choices=HALT_REMEDIES),
    ParamSpec('free_va.groups', ['fl fr', 'hl hr'],
              'velocity-aware free gait: leg groups, each a string of leg names',
              read_only=True),
    ParamSpec('free_va.restrict_always', False,
              'velocity-aware free gait: restrict also groups without a swinging leg'),
    ParamSpec('free_va.lift_rule', 'velocity_aware',
              'velocity-aware free gait: lift and landing rule: ' + ' | '.join(LIFT_RULES),
              choices=LIFT_RULES),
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
              'velocity-aware free gait: swing path: ' + ' | '.join(SWING_PATHS),
              choices=SWING_PATHS),
    ParamSpec('free_va.blend_clearance', 0.03,
              '[m] blended swing: height cleared before moving toward x_d', 0.001, 2.0),
    ParamSpec('free_va.blend_run', 0.25,
              '[m] blended swing: horizontal run of each ramp', 0.001, 2.0),
    ParamSpec('free_va.landing_spread_deg', 0.0,
              '[deg] velocity-aware free gait: landing must hold for turns this far (VA-3)',
              0.0, 90.0),
    ParamSpec('free_va.landing_min_gain', 0.005,
              '[-] velocity-aware free gait: land by (VA-2) only where its k beats the '
              "centre landing's by this fraction", 0.0, 1.0),
    ParamSpec('free_va.steady_tolerance_deg', 3.0,
              '[deg] velocity-aware free gait: band of a steady command direction (VA-4)',
              0.0, 180.0),
    ParamSpec('free_va.steady_time', 1.0,
              '[s] velocity-aware free gait: steady this long before landing by (VA-2)',
              0.0, 60.0),
    ParamSpec('free_va.margin_slack', 0.003,
              '[m] velocity-aware free gait: a (VA-2) landing path may keep its foot this much '
              "nearer the support polygon's edge than the centre landing's path (VA-5)",
              0.0, 1.0),
    ParamSpec('free_va.land_early_gain', 0.25,
              '[-] velocity-aware free gait: a swinging leg places where it is once that '
              "raises its group's bound on the speed by this fraction (VA-6)", 0.0, 10.0),
    ParamSpec('free_va.land_early_pairing', 'same_side',
              'velocity-aware free gait: (VA-6) places a leg early only if its partner then '
              "lifts on the same side as the other group's swinging leg (same_side, VA-7), "
              'or whatever the pair (any): ' + ' | '.join(LAND_EARLY_PAIRINGS),
              choices=LAND_EARLY_PAIRINGS),
    ParamSpec('lift_rule_speed', 'max_previous_allowed',
              'speed of the lift rule: ' + ' | '.join(LIFT_RULE_SPEEDS),
              choices=LIFT_RULE_SPEEDS),
    ParamSpec('workspace_guard', True,
              'slow the body so that no support foot leaves its workspace in a cycle'),
    ParamSpec('halt_remedy', 'land_early', 'remedy for halts: ' + ' | '.join(HALT_REMEDIES),
              choices=HALT_REMEDIES),
    ParamSpec('halt_speed_ratio', 0.05, '[-] halt threshold as a fraction of the command',
              0.0, 1.0),
    ParamSpec('land_early_stroke', 0.10, '[m] path a foot landing early must have ahead',
              0.001, 2.0),
)
_SPECS = {spec.name: spec for spec in GAIT_PARAMETERS}


def _default(name: str) -> Any:
    return default_of(GAIT_PARAMETERS, name)


@dataclass(frozen=True)
class SwingParams:
    """Rectangular swing of Sec. 2.2: lift, horizontal return, place (Eq. 3)."""

    h_lift: float = _default('swing.h_lift')   # [m]
    v_up: float = _default('swing.v_up')       # [m/s]
    v_r: float = _default('swing.v_r')         # [m/s]
    v_down: float = _default('swing.v_down')   # [m/s]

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
    period: float = _default('gait_period')                # [s] gait cycle
    t_cr: float = _default('t_cr')                         # [s] time margin of Eqs. 5, 8
    lift_rule_speed: str = _default('lift_rule_speed')
    workspace_guard: bool = _default('workspace_guard')
    halt_remedy: str = _default('halt_remedy')
    halt_speed_ratio: float = _default('halt_speed_ratio')    # [-]
    land_early_stroke: float = _default('land_early_stroke')  # [m]
    # The options of the velocity-aware rule and the blended swing (docs/free-gait.md): a gait
    # runs the paper's rule and swing unless its block says otherwise; the tuning values are
    # the free_va block's.
    lift_rule: str = LIFT_RULES[0]       # paper (Eqs. 3-7, centre landing) | velocity_aware
    landing_candidates: int = _default('free_va.landing_candidates')       # [-] (VA-2)
    landing_inset: float = _default('free_va.landing_inset')               # [m]
    landing_shift: float = _default('free_va.landing_shift')               # [m]
    direction_bin_deg: float = _default('free_va.direction_bin_deg')       # [deg]
    landing_spread_deg: float = _default('free_va.landing_spread_deg')     # [deg] (VA-3)
    landing_min_gain: float = _default('free_va.landing_min_gain')         # [-]
    steady_tolerance_deg: float = _default('free_va.steady_tolerance_deg')  # [deg] (VA-4)
    steady_time: float = _default('free_va.steady_time')                   # [s]
    margin_slack: float = _default('free_va.margin_slack')                 # [m] (VA-5)
    land_early_gain: float = _default('free_va.land_early_gain')           # [-] (VA-6)
    land_early_pairing: str = _default('free_va.land_early_pairing')       # (VA-7)
    swing_path: str = SWING_PATHS[0]     # rectangular (Eq. 3) | blended
    blend_clearance: float = _default('free_va.blend_clearance')           # [m]
    blend_run: float = _default('free_va.blend_run')                       # [m]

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
        finite('margin_slack', self.margin_slack)
        require(0.0 <= self.margin_slack <= 1.0,
                f'{self.name}.margin_slack must be in [0, 1] m, got {self.margin_slack}')
        finite('land_early_gain', self.land_early_gain)
        require(0.0 <= self.land_early_gain <= 10.0,
                f'{self.name}.land_early_gain must be in [0, 10], got {self.land_early_gain}')
        require(self.land_early_pairing in LAND_EARLY_PAIRINGS,
                f'{self.name}.land_early_pairing must be one of {LAND_EARLY_PAIRINGS}, '
                f'got {self.land_early_pairing!r}')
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
    # wheel mode (the shared section's wheel_mode block): the balance law, the mode machine
    balance: BalanceParams = field(default_factory=BalanceParams)
    modes: ModeParams = field(default_factory=ModeParams)

    def gait(self, name: str | None = None) -> GaitParams:
        """Return the settings of gait ``name`` (default: the file's ``gait_type``)."""
        key = self.default_gait if name is None else name
        if key not in self.gaits:
            raise ConfigError(f'unknown gait {key!r}; known: {sorted(self.gaits)}')
        return self.gaits[key]


def _value(params: Mapping[str, Any], name: str, spec_name: str | None = None) -> Any:
    """Return gait parameter ``name`` of ``params`` checked by its spec (default if absent)."""
    spec = _SPECS[spec_name or name]
    value = get(params, name, None) if _present(params, name) else spec.default
    return spec.check(value)


_FIELD_DEFAULTS = {f.name: f.default for f in fields(GaitParams)}


def _present(params: Mapping[str, Any], dotted: str) -> bool:
    node: Any = params
    for part in dotted.split('.'):
        if not isinstance(node, Mapping) or part not in node:
            return False
        node = node[part]
    return True


def swing_from_params(params: Mapping[str, Any]) -> SwingParams:
    """Build the :class:`SwingParams` from the gait node's ``swing.*`` parameters."""
    return SwingParams(**{key: _value(params, f'swing.{key}')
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


GAIT_OPTIONS = ('lift_rule', 'landing_candidates', 'landing_inset', 'landing_shift',
                'direction_bin_deg', 'landing_spread_deg', 'landing_min_gain',
                'steady_tolerance_deg', 'steady_time', 'margin_slack', 'land_early_gain',
                'land_early_pairing',
                'swing_path', 'blend_clearance', 'blend_run')


_REQUIRED = object()     # a per-gait key without a default


def _per_gait(params: Mapping[str, Any], name: str, key: str, template: str,
              otherwise: Any = _REQUIRED) -> Any:
    """
    Return the per-gait key ``<name>.<key>``: the file's value, else the default, one rule.

    A value in the file is checked by the gait's own spec, or by ``template`` (the spec of the
    same key elsewhere) when the schema has none for this gait.  Absent, the gait's own spec
    default applies (the value the gait node declares), else ``otherwise`` (required when
    that is not given).
    """
    own = _SPECS.get(f'{name}.{key}')
    if _present(params, f'{name}.{key}'):
        return (own or _SPECS[template]).check(get(params, f'{name}.{key}'))
    if own is not None:
        return own.default
    require(otherwise is not _REQUIRED, f'missing parameter {name}.{key}')
    return otherwise


def gait_from_params(params: Mapping[str, Any], name: str,
                     robot: RobotGeometry) -> GaitParams:
    """
    Build the :class:`GaitParams` of gait ``name`` from the ``gait`` node parameters.

    Every per-gait key follows one rule (:func:`_per_gait`): the file's value, else the
    gait's spec default (what the gait node declares), else for a gait the schema does not
    know: ``groups`` required, ``restrict_always`` False, ``halt_remedy`` the shared one, the
    options of the velocity-aware rule and the blended swing the paper's rule and swing.
    """
    groups = _per_gait(params, name, 'groups', 'free.groups')
    gait = GaitParams(
        name=name,
        groups=_groups(groups, f'{name}.groups'),
        restrict_always=_per_gait(params, name, 'restrict_always', 'free.restrict_always',
                                  False),
        period=_value(params, 'gait_period'),
        t_cr=_value(params, 't_cr'),
        lift_rule_speed=_value(params, 'lift_rule_speed'),
        workspace_guard=_value(params, 'workspace_guard'),
        halt_remedy=_per_gait(params, name, 'halt_remedy', 'halt_remedy',
                              _value(params, 'halt_remedy')),
        halt_speed_ratio=_value(params, 'halt_speed_ratio'),
        land_early_stroke=_value(params, 'land_early_stroke'),
        **{key: _per_gait(params, name, key, f'free_va.{key}', _FIELD_DEFAULTS[key])
           for key in GAIT_OPTIONS})
    gait.check_legs(robot)
    return gait


def config_from_document(doc: Mapping[str, Any]) -> ChariotConfig:
    """Build a :class:`ChariotConfig` from a parsed parameter file."""
    require(isinstance(doc, Mapping), 'configuration must be a YAML mapping')
    shared = node_section(doc, SHARED)
    gait_params = node_section(doc, 'gait')
    robot = robot_from_params(shared)
    wheel_mode = shared.get('wheel_mode', {})
    require(isinstance(wheel_mode, Mapping), f'wheel_mode must be a mapping, got {wheel_mode!r}')
    check_values(WHEEL_MODE_PARAMETERS + MODE_PARAMETERS,
                 flatten(wheel_mode, 'wheel_mode.'), 'wheel_mode')     # unknown names
    balance, modes = balance_from_params(shared), modes_from_params(shared)
    swing = swing_from_params(gait_params)
    gaits = {name: gait_from_params(gait_params, name, robot)
             for name in GAIT_TYPES if name in gait_params}
    require(bool(gaits), f'the gait section defines none of the gaits {GAIT_TYPES}')
    for gait in gaits.values():
        require(gait.swing_path != 'blended' or gait.blend_clearance < swing.h_lift,
                f'{gait.name}.blend_clearance ({gait.blend_clearance} m) must be below '
                f'swing.h_lift ({swing.h_lift} m)')
    default = str(get(gait_params, 'gait_type', _default('gait_type')))
    require(default in gaits, f'gait_type {default!r} is not defined; known: {sorted(gaits)}')
    return ChariotConfig(robot=robot, swing=swing, gaits=gaits, default_gait=default,
                         balance=balance, modes=modes)


def load_config(path: str | Path) -> ChariotConfig:
    """Read and validate a Chariot parameter file."""
    doc = read_parameter_file(path)
    try:
        return config_from_document(doc)
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from exc
