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
The bridge's IK cache: the reach check's IK reused by the cycle, with the same frames.

:meth:`Intake.offer_targets` computes each leg's IK once per target set; the cycle reuses
it while the target is not extrapolated (standing, or at age 0) and computes its own otherwise.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
import math
from typing import Any

from hw_rig import active_rig, Rig
import pytest

from chariot_hw import control_law
from chariot_hw.intake import Verdict
from chariot_hw.protocol import Command
from chariot_hw.snapshot import Mode
from chariot_model.kinematics import IKResult, LegKinematics

Targets = tuple[list[tuple[float, float, float]], list[tuple[float, float, float]]]


@pytest.fixture
def ik_calls(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Count every LegKinematics.inverse call (one list entry per call)."""
    calls: list[int] = []
    inverse = LegKinematics.inverse

    def counting(self: LegKinematics, x: float, y: float, z: float) -> IKResult:
        calls.append(1)
        return inverse(self, x, y, z)

    monkeypatch.setattr(LegKinematics, 'inverse', counting)
    return calls


@pytest.fixture
def rig() -> Iterator[Rig]:
    yield from active_rig()


def stance(rig: Rig) -> Targets:
    """Standing targets a little off the power-up pose (so the PD law pushes)."""
    legs = rig.robot.legs
    return ([(leg.workspace.centre[0] + 0.03, leg.workspace.centre[1] - 0.02,
              -rig.robot.wheel_radius + 0.02) for leg in legs], [(0.0, 0.0, 0.0)] * len(legs))


def swaying(rig: Rig, k: int) -> Targets:
    """Targets moving with a velocity (every leg), as a walking gait's."""
    positions, velocities = [], []
    for i, leg in enumerate(rig.robot.legs):
        x, y = leg.workspace.centre
        phase = 0.3 * k + i
        positions.append((x + 0.04 * math.sin(phase), y, -rig.robot.wheel_radius + 0.01))
        velocities.append((0.1 * math.cos(phase), 0.02, -0.05))
    return positions, velocities


def test_standing_targets_cost_no_ik_in_the_cycle(rig: Rig, ik_calls: list[int]) -> None:
    names = list(rig.robot.leg_names)
    positions, velocities = stance(rig)
    rig.ctrl.offer_targets(names, positions, velocities)
    assert len(ik_calls) == len(names)           # the reach check, once per leg
    ik_calls.clear()
    snap = rig.cycle(10)
    assert ik_calls == [] and snap.mode is Mode.ACTIVE, snap.reason


def test_moving_targets_get_their_ik_every_cycle(rig: Rig, ik_calls: list[int]) -> None:
    names = list(rig.robot.leg_names)
    rig.ctrl.offer_targets(names, *swaying(rig, 0))
    ik_calls.clear()
    rig.cycle(1)                                   # arrived this cycle: age 0, cached
    rig.cycle(3)                                   # extrapolated: a new goal every cycle
    assert len(ik_calls) == 3 * len(names)


def just_outside(rig: Rig) -> list[tuple[float, float, float]]:
    """Targets 3 cm radially beyond each workspace (clamped; far ones are rejected)."""
    out = []
    for leg in rig.robot.legs:
        ws = leg.workspace
        cx, cy = ws.centre
        scale = (ws.r_max + 0.03) / math.hypot(cx - ws.base_x, cy - ws.base_y)
        out.append((ws.base_x + (cx - ws.base_x) * scale, ws.base_y + (cy - ws.base_y) * scale,
                    rig.robot.ground_z))
    return out


def test_clamped_targets_cached_at_the_clamped_point(rig: Rig, ik_calls: list[int]) -> None:
    names = list(rig.robot.leg_names)
    verdict = rig.ctrl.offer_targets(names, just_outside(rig),
                                     [(0.0, 0.0, 0.0)] * len(names))
    assert verdict is Verdict.CLAMPED
    ik_calls.clear()
    rig.cycle(5)
    assert ik_calls == []


def run(rig: Rig, offers: Callable[[int], Targets | None], cycles: int) -> list[Command]:
    """Run ``cycles`` with the offers of each cycle; return every command frame sent."""
    names = list(rig.robot.leg_names)
    rig.sent.clear()
    for k in range(cycles):
        targets = offers(k)
        if targets is not None:
            rig.ctrl.offer_targets(names, *targets)
        rig.cycle()
    return [cmd for _, cmd in rig.sent]


@pytest.mark.parametrize('scenario', ['stance', 'moving', 'clamped'])
def test_frames_identical_with_and_without_the_cache(monkeypatch: pytest.MonkeyPatch,
                                                     scenario: str) -> None:
    def offers_for(rig: Rig) -> Callable[[int], Targets | None]:
        if scenario == 'stance':
            return lambda k: stance(rig)
        if scenario == 'moving':
            return lambda k: swaying(rig, k) if k % 6 == 0 else None
        near = just_outside(rig)
        return lambda k: (near, [(0.1, 0.0, 0.0)] * 4) if k % 6 == 0 else None

    def uncached(law: Any, leg: int, kin: LegKinematics, point: Any, targets: Any) -> Any:
        return kin.inverse(*point)    # the cached IKs dropped

    frames = []
    for cached in (True, False):
        if not cached:   # every cycle computes its own IK, as before the cache
            monkeypatch.setattr(control_law.ControlLaw, '_ik_at', uncached)
        gen = active_rig()
        rig = next(gen)
        try:
            frames.append(run(rig, offers_for(rig), 60))
        finally:
            gen.close()
    assert len(frames[0]) == 60 * 5
    assert any(c.torques != (0, 0, 0) for c in frames[0])
    assert frames[0] == frames[1]
