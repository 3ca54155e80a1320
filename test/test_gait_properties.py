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
speed below 1% of a nonzero command for more than 1 s).
"""

from __future__ import annotations

from conftest import run_segments
from hypothesis import given, HealthCheck, settings, strategies as st

from chariot_gait.config import ChariotConfig

SPEED = st.floats(min_value=-1.2, max_value=1.2, allow_nan=False)
RATE = st.floats(min_value=-1.5, max_value=1.5, allow_nan=False)
SEGMENT = st.tuples(
    st.floats(min_value=0.1, max_value=3.0),
    st.one_of(st.just(0.0), SPEED),
    st.one_of(st.just(0.0), RATE))
SEQUENCES = st.lists(SEGMENT, min_size=1, max_size=8)
PROPERTY = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@PROPERTY
@given(sequence=SEQUENCES)
def test_free_gait_properties(cfg: ChariotConfig,
                              sequence: list[tuple[float, float, float]]) -> None:
    """Two-leg-returning free gait under arbitrary commands."""
    stats = run_segments(cfg, cfg.gait('free'), sequence + [(2.0, 0.3, 0.0)])
    assert stats.group_violations == 0
    assert stats.max_swing <= 2
    assert stats.workspace_violations == 0
    assert stats.longest_halt <= 1.0, f'halted {stats.longest_halt:.2f} s'
    for out in stats.outputs:
        assert abs(out.v) <= abs(out.cmd_v) and abs(out.omega) <= abs(out.cmd_omega)
        assert out.stability_margin > 0.0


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
