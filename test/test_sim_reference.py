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
The sim's leg references updated every ``sim.reference_period``, not every physics step.

A leg that follows its target at the target's rate moves its joint references on at that rate
between updates (:meth:`chariot_sim.physics.ChariotSim.step`); the walk is the same as with an
update every step (``reference_period = physics_dt``), and the updates are fewer.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import pytest

from chariot_gait.config import ChariotConfig
from chariot_sim.params import SimParams
import chariot_sim.physics
from chariot_sim.pybullet_engine import PyBulletEngine

DT = 0.03


@dataclass
class Walk:
    """The end of a straight-and-turn walk and how often the references were updated."""

    x: float
    y: float
    yaw: float
    max_tilt: float
    feet: list[tuple[float, float, float]]     # every cycle's measured feet, flattened
    updates: int                               # leg_command calls (one per leg update)
    steps: int                                 # physics steps


def walk(cfg: ChariotConfig, reference_period: float, monkeypatch: pytest.MonkeyPatch,
         seconds: float = 4.0) -> Walk:
    """Walk 0.2 m/s straight, then turning, counting the reference updates."""
    calls = [0]
    original = chariot_sim.physics.leg_command

    def counted(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        calls[0] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(chariot_sim.physics, 'leg_command', counted)
    engine = PyBulletEngine(cfg, 'free', SimParams(reference_period=reference_period))
    feet: list[tuple[float, float, float]] = []
    try:
        cycles = round(seconds / DT)
        for k in range(cycles):
            step = engine.step(0.2, 0.0 if k < cycles // 2 else 0.1, DT)
            feet.extend((leg.x, leg.y, leg.z) for leg in step.gait.legs)
        base = engine.base()
        steps = cycles * round(DT / engine.sim.params.physics_dt)
        return Walk(x=base.position[0], y=base.position[1], yaw=base.yaw,
                    max_tilt=engine.max_tilt, feet=feet, updates=calls[0], steps=steps)
    finally:
        engine.close()


def test_references_between_updates_walk_the_same(cfg: ChariotConfig,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    every_step = walk(cfg, 0.001, monkeypatch)
    coasting = walk(cfg, 0.005, monkeypatch)
    assert every_step.updates == 4 * every_step.steps       # every leg, every step
    assert coasting.updates < 0.4 * coasting.steps * 4      # mostly one in five steps
    assert coasting.updates > 0.2 * coasting.steps * 4      # landings, new targets: each step
    assert every_step.x > 0.5
    assert math.hypot(coasting.x - every_step.x, coasting.y - every_step.y) < 0.005
    assert coasting.yaw == pytest.approx(every_step.yaw, abs=0.005)
    assert coasting.max_tilt == pytest.approx(every_step.max_tilt, abs=math.radians(0.3))
    off = sorted(math.dist(a, b) for a, b in zip(coasting.feet, every_step.feet, strict=True))
    # measured feet, every cycle: 25 um typical, 0.2 mm p99, 3.5 mm worst (a swinging foot)
    assert off[len(off) // 2] < 1e-4 and off[int(0.99 * len(off))] < 1e-3, off[-10:]
    assert off[-1] < 0.01, f'a foot {off[-1] * 1e3:.1f} mm off the every-step walk'


def test_reference_period_validated() -> None:
    with pytest.raises(ValueError, match='reference_period'):
        SimParams(reference_period=0.0)
