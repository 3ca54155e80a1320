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
Settings of the simulation: the ``sim:`` section of config/chariot3.yaml, and its schema.

:data:`SIM_PARAMETERS` is the one definition of every sim setting (default, range,
description); :class:`SimParams` takes its defaults from there, and :func:`sim_from_params`
builds it from checked values (a YAML section read without ROS, or the sim node's declared
parameters).  The joint torque limits are the robot's (``robot.joint_torque_max``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
import math
from typing import Any

from chariot_model.frames import ODOM_COVARIANCE_PARAMETERS, ODOM_FRAME_PARAMETERS
from chariot_model.imu import IMU_PARAMETERS
from chariot_model.schema import check_values, default_of, ParamSpec
from chariot_model.validation import ConfigError

TERRAINS = ('flat', 'rough')
RO = True   # every sim parameter is set at start-up

SIM_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('physics_dt', 0.001, '[s] physics step', 1e-4, 0.01, RO),
    ParamSpec('gui', False, 'PyBullet GUI window (needs a display); false: headless DIRECT',
              read_only=RO),
    ParamSpec('real_time_factor', 1.0, '[-] sim speed over the wall clock (1.0 = real time)',
              0.01, 100.0, RO),
    ParamSpec('terrain', 'flat', f'ground: one of {", ".join(TERRAINS)}', read_only=RO,
              choices=TERRAINS),
    ParamSpec('terrain_seed', 0, 'seed of the rough terrain', 0, 2 ** 31 - 1, RO),
    ParamSpec('rough_height', 0.03, '[m] highest bump of the rough terrain', 0.0, 0.2, RO),
    ParamSpec('rough_cell', 0.2, '[m] collision heightfield cell of the rough terrain, snapped '
              'to a whole fraction of the bump spacing (every bump height is a vertex)',
              0.01, 1.0, RO),
    ParamSpec('solver_iterations', 20, 'PyBullet constraint-solver iterations per physics step '
              '(numSolverIterations; PyBullet default 50)', 1, 1000, RO),
    ParamSpec('rough_bump', 0.4, '[m] spacing of the random bump heights of the rough terrain',
              0.05, 5.0, RO),
    ParamSpec('rough_size', 16.0, '[m] side of the rough square, centred on the start',
              1.0, 200.0, RO),
    ParamSpec('friction', 1.0, '[-] friction of feet, wheels and ground', 0.0, 5.0, RO),
    ParamSpec('wheel_mode_physics', False, "wheel mode's physics: round wheels (PyBullet's "
              'implicit cylinder, not its convex hull, whose flats rock a balancing robot) and '
              "no default velocity damping (PyBullet's 0.04 on every link, a drag the balance "
              'would lean against); false: the walking physics of the goldens; '
              'chariot-scenario sets it for a profile with modes', read_only=RO),
    ParamSpec('kp', [800.0, 2500.0, 2500.0],
              "[N m/rad] the sim's leg PD for its 1 kHz loop: yaw, hip, knee", 0.0, 1e5, RO),
    ParamSpec('kd', [20.0, 40.0, 30.0],
              "[N m s/rad] the sim's leg PD for its 1 kHz loop: yaw, hip, knee", 0.0, 1e4, RO),
    ParamSpec('tuck_kd', [10.0, 15.0, 10.0],
              "[N m s/rad] the sim's leg damping in joint space (wheel mode: tuck, lowering, "
              'kickstand; kp as kp): the walking kd chatter at the step rate with the legs up',
              0.0, 1e4, RO),
    ParamSpec('landing_speed', 0.5, '[m/s] lowering speed of a foot searching for contact',
              0.01, 5.0, RO),
    ParamSpec('landing_max_depth', 0.08, '[m] deepest contact search below the target',
              0.0, 0.3, RO),
    ParamSpec('landing_preload', 0.005, '[m] a landed foot is held this far below its '
              'touchdown height (keeps it pressed)', 0.0, 0.05, RO),
    ParamSpec('reference_period', 0.005, '[s] of sim time between updates of the joint '
              'references of a leg (landing, IK, tracker) that follows its target at the '
              'rate of the target; between, they move on at that rate (physics_dt: every step)',
              1e-4, 0.05, RO),
    ParamSpec('target_timeout', 0.5, '[s] without inputs: legs hold, wheels stop',
              0.01, 60.0, RO),
    ParamSpec('publish_period', 0.01, '[s] of sim time between joint_states, odom and /clock',
              0.001, 1.0, RO),
    ParamSpec('diagnostics_period', 1.0, '[s] of sim time between /diagnostics',
              0.01, 60.0, RO),
) + IMU_PARAMETERS + ODOM_FRAME_PARAMETERS + ODOM_COVARIANCE_PARAMETERS
# imu.*: the simulated IMU (chariot_model.imu); frames, /tf, odom's covariances (frames.py)


def _default(name: str) -> Any:
    return default_of(SIM_PARAMETERS, name)


@dataclass(frozen=True)
class SimParams:
    """The physics' settings (the node's own: ``real_time_factor``, periods, stay there)."""

    physics_dt: float = _default('physics_dt')                    # [s]
    gui: bool = _default('gui')
    terrain: str = _default('terrain')                            # flat | rough
    terrain_seed: int = _default('terrain_seed')
    rough_height: float = _default('rough_height')                # [m]
    rough_cell: float = _default('rough_cell')                    # [m]
    rough_bump: float = _default('rough_bump')                    # [m]
    rough_size: float = _default('rough_size')                    # [m]
    friction: float = _default('friction')                        # [-]
    wheel_mode_physics: bool = _default('wheel_mode_physics')
    kp: tuple[float, float, float] = _default('kp')               # [N m/rad]
    kd: tuple[float, float, float] = _default('kd')               # [N m s/rad]
    tuck_kd: tuple[float, float, float] = _default('tuck_kd')     # [N m s/rad] joint space
    landing_speed: float = _default('landing_speed')              # [m/s]
    landing_max_depth: float = _default('landing_max_depth')      # [m]
    landing_preload: float = _default('landing_preload')          # [m]
    target_timeout: float = _default('target_timeout')            # [s]
    reference_period: float = _default('reference_period')        # [s]
    solver_iterations: int = _default('solver_iterations')        # PyBullet numSolverIterations

    def __post_init__(self) -> None:
        """Validate the settings."""
        if self.terrain not in TERRAINS:
            raise ConfigError(f'terrain must be one of {TERRAINS}, got {self.terrain!r}')
        for key in ('physics_dt', 'rough_cell', 'rough_bump', 'rough_size',
                    'landing_speed', 'target_timeout', 'reference_period'):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f'{key} must be > 0, got {value!r}')
        for key in ('rough_height', 'friction', 'landing_max_depth', 'landing_preload'):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f'{key} must be >= 0, got {value!r}')
        if not 1 <= self.solver_iterations <= 1000:
            raise ConfigError(f'solver_iterations must be 1..1000, got {self.solver_iterations!r}')
        for key in ('kp', 'kd', 'tuck_kd'):
            values = getattr(self, key)
            if len(values) != 3 or not all(math.isfinite(v) and v >= 0.0 for v in values):
                raise ConfigError(f'{key} must be three finite values >= 0, got {values!r}')


SIM_FIELDS = tuple(f.name for f in fields(SimParams))


def sim_from_params(values: Mapping[str, Any], section: str = 'sim') -> SimParams:
    """
    Build :class:`SimParams` from sim parameter values (dotted names; defaults fill in).

    Every name must be a sim parameter; the node's own settings are checked but not kept.
    """
    checked = check_values(SIM_PARAMETERS, values, section)
    kwargs: dict[str, Any] = {name: tuple(checked[name]) if isinstance(checked[name], list)
                              else checked[name] for name in SIM_FIELDS}
    return SimParams(**kwargs)
