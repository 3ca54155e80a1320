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
The scenario engines by name, for ``chariot-scenario --engine NAME``.

``kinematic`` (:mod:`chariot_sim.engine`) and ``pybullet`` (:mod:`chariot_sim.pybullet_engine`,
imported only when asked for, so the kinematic runner needs no physics).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from chariot_gait.config import ChariotConfig
from chariot_gait.gait import FreeGait
from chariot_model.odometry import Pose2D
from chariot_sim.engine import Engine, KinematicEngine


def make_kinematic(config: ChariotConfig, gait_name: str) -> KinematicEngine:
    """Build the kinematic engine running gait ``gait_name`` of ``config``."""
    gait = FreeGait(config.robot, config.swing, config.gait(gait_name))
    return KinematicEngine(gait, Pose2D(0.0, 0.0, 0.0))


def make_pybullet(config: ChariotConfig, gait_name: str, wheel_mode: bool = False) -> Engine:
    """
    Build the PyBullet engine (gait + physics, :mod:`chariot_sim.pybullet_engine`).

    ``wheel_mode``: the run requests locomotion modes (round wheels, docs/wheel-mode.md).
    """
    from chariot_sim.pybullet_engine import PyBulletEngine
    return PyBulletEngine(config, gait_name, wheel_mode=wheel_mode)


EngineFactory = Callable[..., Engine]   # (config, gait name[, wheel_mode=...]) -> engine
ENGINES: Mapping[str, EngineFactory] = {
    'kinematic': make_kinematic,
    'pybullet': make_pybullet,
}
