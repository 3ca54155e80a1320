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
Settings of the simulation: the ``sim:`` section of config/chariot3.yaml, validated.

Used by the physics (:mod:`chariot_sim.physics`), its terrain and its landing search.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from chariot_model.joint_control import JointGains

TERRAINS = ('flat', 'rough')


@dataclass(frozen=True)
class SimParams:
    """Settings of the simulation (the ``sim:`` section of config/chariot3.yaml)."""

    physics_dt: float = 0.001           # [s]
    gui: bool = False
    terrain: str = 'flat'               # flat | rough
    terrain_seed: int = 0
    rough_height: float = 0.03          # [m] highest bump of the rough terrain
    rough_cell: float = 0.1             # [m] heightfield cell size
    rough_bump: float = 0.4             # [m] spacing of the random bump heights
    rough_size: float = 16.0            # [m] side of the rough square (centred on the start)
    friction: float = 1.0               # [-] feet, wheels and ground
    wheel_torque: float = 200.0         # [N m] wheel motor limit
    landing_speed: float = 0.5          # [m/s] lowering speed until contact
    landing_max_depth: float = 0.08     # [m] deepest search below the target
    landing_preload: float = 0.005      # [m] held below the touchdown height
    workspace_tolerance: float = 0.02   # [m] slack before a target counts as outside
    target_timeout: float = 0.5         # [s] of sim time without targets: hold, stop wheels
    gains: JointGains = field(default_factory=JointGains)

    def __post_init__(self) -> None:
        """Validate the settings."""
        if self.terrain not in TERRAINS:
            raise ValueError(f'terrain must be one of {TERRAINS}, got {self.terrain!r}')
        for key in ('physics_dt', 'rough_cell', 'rough_bump', 'rough_size', 'wheel_torque',
                    'landing_speed', 'target_timeout'):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{key} must be > 0, got {value!r}')
        for key in ('rough_height', 'friction', 'landing_max_depth', 'landing_preload',
                    'workspace_tolerance'):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{key} must be >= 0, got {value!r}')
