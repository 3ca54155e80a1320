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
Simulation engines that carry out the gait's output.

An engine is anything with :class:`Engine`'s ``step``: it advances the gait by one cycle under
a command and reports the gait output and the body pose in the world.  Engines are created by
name through :data:`chariot_sim.engines.ENGINES` (name -> factory), so a physics engine can be
added without touching the scenario runner.

The ``kinematic`` engine simply applies the gait output: the body follows the restricted
``(v, omega)`` by exact arc integration and the feet are where the gait says.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol


@dataclass(frozen=True)
class EngineStep:
    """Result of one engine step: the gait output and the body pose after the step."""

    gait: Any   # chariot_gait.gait.GaitOutput
    x: float    # [m] body pose in the world
    y: float    # [m]
    yaw: float  # [rad]
    mode: str = 'leg_wheel'      # locomotion mode after the step (chariot_model.modes.Mode)
    pitch: float = 0.0           # [rad] body pitch (the kinematic engine: level ground)
    roll: float = 0.0            # [rad]
    body_contact: bool = False   # the body touched the ground during the step


class Engine(Protocol):
    """What the scenario runner needs from a simulation engine."""

    name: str

    def step(self, cmd_v: float, cmd_omega: float, dt: float) -> EngineStep:
        """Advance by ``dt`` [s] under the command ``(cmd_v, cmd_omega)``."""
        ...


class KinematicEngine:
    """Ideal kinematics: the body moves exactly as the gait's restricted velocity says."""

    name = 'kinematic'

    def __init__(self, gait: Any, pose: Any) -> None:
        """Wrap ``gait`` (has ``step(v, omega, dt)``) starting at ``pose`` (a Pose2D)."""
        self._gait = gait
        self._pose = pose

    def step(self, cmd_v: float, cmd_omega: float, dt: float) -> EngineStep:
        """Step the gait, then integrate the body pose with the restricted velocity."""
        out = self._gait.step(cmd_v, cmd_omega, dt)
        self._pose = self._pose.integrate(out.v, out.omega, dt)
        return EngineStep(gait=out, x=self._pose.x, y=self._pose.y, yaw=self._pose.yaw)
