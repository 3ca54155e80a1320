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
The gait step's fast forms (issue 12) answer exactly as their reference definitions.

Each fast form replaces a readable function on the gait's per-cycle path; hypothesis draws
inputs anywhere (and on the edges: a floor equal to the margin, points on a border) and the
answers must be equal bit for bit.  test_gait_golden.py pins the gait's outputs on recorded runs.
"""

from __future__ import annotations

import math

from hypothesis import given, HealthCheck, settings, strategies as st

from chariot_gait.config import ChariotConfig
from chariot_gait.trajectory import Direction, landing_point, momentary_trajectory
from chariot_gait.velocity_aware import (foot_margin, MARGIN_SAMPLES, path_keeps_floor,
                                         path_margin, support_of, wheel_terms)

FAST = settings(max_examples=400, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
UNIT = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
LEG = st.integers(min_value=0, max_value=3)
# a point relative to the workspace: (radius, angle) fractions, slightly past every border
FRACTION = st.floats(min_value=-0.2, max_value=1.2, allow_nan=False)


def _direction(v: float, omega: float, straight: bool) -> Direction:
    if straight or omega == 0.0:
        return Direction.of(1.0 if v >= 0.0 else -1.0, 0.0)
    return Direction.of(v, omega)


def _point(cfg: ChariotConfig, leg: int, fr: float, fa: float) -> tuple[float, float]:
    ws = cfg.robot.legs[leg].workspace
    r = ws.r_min + fr * (ws.r_max - ws.r_min)
    phi = ws.zero_angle + ws.turn * (ws.a_min + fa * (ws.a_max - ws.a_min))
    return ws.base_x + r * math.cos(phi), ws.base_y + r * math.sin(phi)


@FAST
@given(leg=LEG, v=UNIT, omega=UNIT, straight=st.booleans(), fr=FRACTION, fa=FRACTION,
       on_landing=st.booleans(),
       offset=st.floats(min_value=-0.05, max_value=0.05, allow_nan=False))
def test_path_keeps_floor_is_path_margin(cfg: ChariotConfig, leg: int, v: float, omega: float,
                                         straight: bool, fr: float, fa: float,
                                         on_landing: bool, offset: float) -> None:
    """path_keeps_floor(traj, floor) == (path_margin(traj) >= floor), floors on the edge too."""
    if v == 0.0 and omega == 0.0:
        v = 1.0
    direction = _direction(v, omega, straight)
    ws = cfg.robot.legs[leg].workspace
    x, y = landing_point(ws, direction) if on_landing else _point(cfg, leg, fr, fa)
    traj = momentary_trajectory(ws, direction, x, y)
    support = support_of(cfg.robot)
    terms = wheel_terms(support)
    margin = path_margin(traj, support)
    ends = [foot_margin(*traj.point_at(traj.l_max * k / MARGIN_SAMPLES), support)
            for k in (0, MARGIN_SAMPLES)]
    floors = [margin, math.nextafter(margin, math.inf), math.nextafter(margin, -math.inf),
              margin + offset, *ends, -math.inf, math.inf]
    for floor in floors:
        assert path_keeps_floor(traj, floor, terms) is (margin >= floor), floor
