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

"""The paper's comparisons (Figs. 2, 3, 7) with the kinematic engine."""

from __future__ import annotations

import math

import pytest

from chariot_gait.config import ChariotConfig
from chariot_sim.paper import compare, run, window_mean


@pytest.fixture(scope='module')
def report(cfg: ChariotConfig) -> dict[str, float]:
    """Compare the default free and creep gaits."""
    return compare(cfg, cfg.gait('creep'), cfg.gait('free'))


def test_free_gait_tracks_fig7(cfg: ChariotConfig) -> None:
    """Fig. 7: after a start-up transient (< 2 s) the free gait runs at the command."""
    rows = run(cfg, cfg.gait('free'), [(10.0, 0.25, 0.0), (10.0, 0.10, -math.radians(10))],
               0.03)
    assert window_mean(rows, 1, 2.0, 10.0, 0.03) == pytest.approx(0.25, rel=0.02)
    assert window_mean(rows, 2, 10.5, 20.0, 0.03) == pytest.approx(math.radians(10), rel=0.02)


def test_free_gait_is_faster_than_creep_on_fig7(report: dict[str, float]) -> None:
    """Fig. 7 ratios exceed 1 clearly (the paper reports 3.59 and 4.40; see docs)."""
    assert report['fig7_ratio_v'] > 2.0
    assert report['fig7_ratio_omega'] > 1.4


def test_sustained_speed_ratio_is_near_three(report: dict[str, float]) -> None:
    """Fig. 3: two returning legs sustain about three times the creep's speed."""
    assert 2.5 < report['sustained_straight_ratio'] < 3.5
    assert 2.5 < report['sustained_turn_in_place_ratio'] < 3.5


def test_minimum_stability_margin_is_the_same(report: dict[str, float]) -> None:
    """Fig. 2: both gaits keep the same minimum static stability margin (within 5 mm)."""
    assert report['fig7_free_min_margin_m'] > 0.05
    assert report['fig7_free_min_margin_m'] == pytest.approx(report['fig7_creep_min_margin_m'],
                                                             abs=0.005)
