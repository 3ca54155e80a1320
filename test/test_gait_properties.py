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
Property tests over random piecewise-constant command sequences (hypothesis).

Both gaits: never two legs of one group off the ground, never more swinging legs than groups,
no supporting foot outside its workspace (guard on); the free gait never halts (restricted
speed below 1% of a nonzero command for more than 1 s).  The velocity-aware gait ``free_va``
(with its blended swing and with the rectangular one) keeps every invariant of ``free``, and
its minimum stability margin stays within 5 mm of the paper's rule's under the same commands:
of the bound of Fig. 2 in general, and of the paper's own margin when it turns in place, where
the paper's arcs keep 0.094 m (VA-5).  Every early landing of (VA-6) lifts a partner on the
same side as the other group's swinging leg, never into a diagonal pair (VA-7).
"""

from __future__ import annotations

import dataclasses
import functools
import math

from conftest import run_segments, RunStats
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest

from chariot_gait.config import ChariotConfig, GaitParams
from chariot_gait.gait import FreeGait, Phase
from chariot_gait.stability import worst_margin
from chariot_gait.trajectory import Direction, momentary_trajectory
from chariot_gait.velocity_aware import diagonal_pair, path_margin, support_of
from chariot_model.geometry import RobotGeometry

SPEED = st.floats(min_value=-1.2, max_value=1.2, allow_nan=False)
RATE = st.floats(min_value=-1.5, max_value=1.5, allow_nan=False)
SEGMENT = st.tuples(
    st.floats(min_value=0.1, max_value=3.0),
    st.one_of(st.just(0.0), SPEED),
    st.one_of(st.just(0.0), RATE))
SEQUENCES = st.lists(SEGMENT, min_size=1, max_size=8)
PROPERTY = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
VA_PROPERTY = settings(max_examples=30, deadline=None,
                       suppress_health_check=[HealthCheck.function_scoped_fixture])


@PROPERTY
@given(sequence=SEQUENCES)
def test_free_gait_properties(cfg: ChariotConfig,
                              sequence: list[tuple[float, float, float]]) -> None:
    """Two-leg-returning free gait under arbitrary commands."""
    check_free_invariants(run_segments(cfg, cfg.gait('free'), sequence + [(2.0, 0.3, 0.0)]))


@PROPERTY
@given(sequence=SEQUENCES)
def test_creep_properties(cfg: ChariotConfig,
                          sequence: list[tuple[float, float, float]]) -> None:
    """Creep baseline: one leg at a time, feet inside their workspaces."""
    stats = run_segments(cfg, cfg.gait('creep'), sequence)
    assert stats.group_violations == 0
    assert stats.max_swing <= 1
    assert stats.workspace_violations == 0
    assert all(out.stability_margin > 0.0 for out in stats.outputs)


def check_free_invariants(stats: RunStats) -> None:
    """Check the invariants the paper's free gait keeps (one swing per group, no halt...)."""
    assert stats.group_violations == 0
    assert stats.max_swing <= 2
    assert stats.workspace_violations == 0
    assert stats.longest_halt <= 1.0, f'halted {stats.longest_halt:.2f} s'
    for out in stats.outputs:
        assert abs(out.v) <= abs(out.cmd_v) and abs(out.omega) <= abs(out.cmd_omega)
        assert math.isfinite(out.v) and math.isfinite(out.omega)
        assert out.stability_margin > 0.0
        for leg in out.legs:
            assert all(math.isfinite(value) for value in (leg.x, leg.y, leg.z, leg.vx, leg.vy,
                                                          leg.vz))
            assert 0.0 <= leg.z <= 0.15 + 1e-9
            assert math.hypot(leg.vx, leg.vy, leg.vz) <= 0.5 + 1e-9 or leg.phase.value == \
                'support'


@functools.lru_cache(maxsize=1)
def two_leg_margin(robot: RobotGeometry, groups: tuple[tuple[str, ...], ...]) -> float:
    """
    Return the paper's minimum margin (Fig. 2): wheels + one foot per group, worst points.

    Every gait with one swing per group and its feet in their workspaces keeps at least
    this; the paper's rule reaches it (0.068 m for Chariot 3, the sweeps' minimum margin).
    """
    return worst_margin(robot, groups, 13)


def va_params(cfg: ChariotConfig, swing_path: str) -> GaitParams:
    """Gait free_va with the given swing path."""
    return dataclasses.replace(cfg.gait('free_va'), swing_path=swing_path)


@VA_PROPERTY
@given(sequence=SEQUENCES)
@pytest.mark.parametrize('swing_path', ['blended', 'rectangular'])
def test_velocity_aware_properties(cfg: ChariotConfig, swing_path: str,
                                   sequence: list[tuple[float, float, float]]) -> None:
    """free_va under arbitrary commands: free's invariants, the paper's margin within 5 mm."""
    stats = run_segments(cfg, va_params(cfg, swing_path), sequence + [(2.0, 0.3, 0.0)])
    check_free_invariants(stats)
    bound = two_leg_margin(cfg.robot, cfg.gait('free').groups)
    assert min(o.stability_margin for o in stats.outputs) >= bound - 0.005


JOYSTICK = st.lists(st.tuples(st.floats(-0.05, 0.05), st.floats(-0.08, 0.08)),
                    min_size=50, max_size=400)


@VA_PROPERTY
@given(steps=JOYSTICK, start=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.5, 1.5)))
def test_velocity_aware_joystick(cfg: ChariotConfig, steps: list[tuple[float, float]],
                                 start: tuple[float, float]) -> None:
    """A command that changes every cycle (thumb stick) keeps the invariants too."""
    v, omega = start
    segments = []
    for dv, domega in steps:
        v, omega = max(-1.2, min(1.2, v + dv)), max(-1.5, min(1.5, omega + domega))
        segments.append((0.03, v, omega))
    check_free_invariants(run_segments(cfg, cfg.gait('free_va'), segments + [(2.0, 0.3, 0.0)]))


SPIN = st.lists(st.tuples(st.floats(min_value=0.5, max_value=3.0),
                          st.floats(min_value=0.2, max_value=1.5)), min_size=1, max_size=6)


def paper_spin_margin(cfg: ChariotConfig) -> float:
    """Return the least d(p) of (VA-5) over the paper's in-place arcs (0.094 m)."""
    support = support_of(cfg.robot)
    return min(path_margin(momentary_trajectory(leg.workspace, Direction.of(0.0, sense),
                                                *leg.workspace.centre), support)
               for leg in cfg.robot.legs for sense in (1.0, -1.0))


@VA_PROPERTY
@given(spins=SPIN)
def test_velocity_aware_spin_keeps_the_papers_margin(
        cfg: ChariotConfig, spins: list[tuple[float, float]]) -> None:
    """Turn-in-place flips: free_va's margin within 5 mm of what the paper's arcs keep."""
    segments = [(duration, 0.0, rate if k % 2 == 0 else -rate)
                for k, (duration, rate) in enumerate(spins)]
    va = run_segments(cfg, cfg.gait('free_va'), segments)
    check_free_invariants(va)
    assert min(o.stability_margin for o in va.outputs) >= paper_spin_margin(cfg) - 0.005


class EarlyLandings(FreeGait):
    """free_va that records every (VA-6) early landing: (placed leg, legs off the ground)."""

    def __init__(self, *args, **kwargs) -> None:  # noqa: ANN002, ANN003
        """Build the gait with an empty record."""
        super().__init__(*args, **kwargs)
        self.landings: list[tuple[int, list[int]]] = []

    def _land_early_va(self, cycle, scale):  # noqa: ANN001, ANN202
        swinging = [i for i, leg in enumerate(self.legs) if leg.phase is Phase.SWING]
        off_ground = [i for i, leg in enumerate(self.legs) if leg.phase is not Phase.SUPPORT]
        scale = super()._land_early_va(cycle, scale)
        self.landings += [(i, off_ground) for i in swinging if self.legs[i].phase is Phase.PLACE]
        return scale


@VA_PROPERTY
@given(sequence=SEQUENCES)
@pytest.mark.parametrize('pairing', ['same_side', 'any'])
def test_early_landing_keeps_same_side_pairs(cfg: ChariotConfig, pairing: str,
                                             sequence: list[tuple[float, float, float]]) -> None:
    """(VA-7): the partner an early landing lets lift is never diagonal to another's swing."""
    params = dataclasses.replace(cfg.gait('free_va'), land_early_pairing=pairing)
    gait = EarlyLandings(cfg.robot, cfg.swing, params)
    check_free_invariants(run_segments(cfg, params, [(1.2, 2.0, 0.0)] + sequence, gait=gait))
    legs = cfg.robot.legs
    group_of = {i: members for members in ((0, 1), (2, 3)) for i in members}
    assert [leg.name for leg in legs] == ['fl', 'fr', 'hl', 'hr']
    diagonal = []
    for placed, off_ground in gait.landings:
        partner = next(i for i in group_of[placed] if i != placed)
        others = [i for i in off_ground if i not in group_of[placed]]
        diagonal += [any(diagonal_pair(legs[partner], legs[i]) for i in others)]
    if pairing == 'same_side':
        assert not any(diagonal)
    else:         # (VA-6) alone: the standing start at 2 m/s lands hl early beside fl
        assert any(diagonal)
