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

import itertools
import math

from hypothesis import given, HealthCheck, settings, strategies as st
from reference_blended import (ref_advance, ref_air_time, ref_full_time, ref_remaining_time,
                               ref_velocity)
from reference_trajectory import _ref_circle_crossings, reference_trajectory

from chariot_gait.blended_swing import BlendedPath
from chariot_gait.config import ChariotConfig
from chariot_gait.stability import convex_hull, stability_margin
from chariot_gait.trajectory import (_EPS_PARAM, Direction, landing_point, momentary_trajectory,
                                     TWO_PI)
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


def _bits(values: object) -> object:
    """Every float as its exact bits (tells -0.0 from 0.0), for tuples of them too."""
    if isinstance(values, float):
        return values.hex()
    if isinstance(values, tuple):
        return tuple(_bits(v) for v in values)
    return values


@st.composite
def blended_paths(draw: st.DrawFn) -> BlendedPath:
    """Draw a blended swing of any valid shape (config/chariot3.yaml's among them)."""
    if draw(st.booleans()):
        return BlendedPath(h_lift=0.15, h_clear=0.03, run=0.25, v_up=0.5, v_down=0.5, speed=0.5)
    h_lift = draw(st.floats(min_value=0.02, max_value=0.4))
    h_clear = h_lift * draw(st.floats(min_value=0.05, max_value=0.95))
    v_up, v_r, v_down = (draw(st.floats(min_value=0.05, max_value=2.0)) for _ in range(3))
    return BlendedPath(h_lift=h_lift, h_clear=h_clear,
                       run=draw(st.floats(min_value=0.005, max_value=0.6)), v_up=v_up,
                       v_down=v_down, speed=max(v_up, v_r, v_down))


@st.composite
def swing_states(draw: st.DrawFn, path: BlendedPath) -> tuple[float, float, float]:
    """Draw (rem, z, peak) anywhere in a swing, on its events' edges too."""
    rem = draw(st.one_of(st.floats(min_value=0.0, max_value=1.5),
                         st.sampled_from([0.0, path.run, 2.0 * path.run, 1e-12])))
    z = draw(st.one_of(st.floats(min_value=-0.01, max_value=path.h_lift + 0.01),
                       st.sampled_from([0.0, path.h_clear, path.h_lift, path.h_lift - 1e-9,
                                        path.h_lift - 2e-9, path.h_clear + 1e-9])))
    peak = draw(st.one_of(st.just(-1.0), st.floats(min_value=0.0, max_value=1.5),
                          st.sampled_from([0.0, rem, path.run, 2.0 * path.run])))
    return rem, z, peak


@FAST
@given(data=st.data())
def test_blended_timing_is_the_reference(data: st.DataObject) -> None:
    """air_time, full_time and remaining_time return the reference's floats, bit for bit."""
    path = data.draw(blended_paths())
    rem, z, peak = data.draw(swing_states(path))
    high = max(z, path.h_clear)
    assert _bits(path.air_time(rem, high, peak)) == _bits(ref_air_time(path, rem, high, peak))
    assert _bits(path.full_time(rem)) == _bits(ref_full_time(path, rem))
    for phase in ('lift', 'swing', 'place'):
        assert _bits(path.remaining_time(phase, z, rem, peak)) == _bits(
            ref_remaining_time(path, phase, z, rem, peak)), phase


@FAST
@given(data=st.data(), heading=st.floats(min_value=-math.pi, max_value=math.pi),
       dt=st.sampled_from([0.03, 0.001, 0.5]))
def test_blended_path_is_the_reference(data: st.DataObject, heading: float, dt: float) -> None:
    """BlendedPath.velocity and advance (its event pieces) give the reference's floats."""
    path = data.draw(blended_paths())
    rem, z, peak = data.draw(swing_states(path))
    x, y = 0.3, -0.2
    target = (x + rem * math.cos(heading), y + rem * math.sin(heading))
    for phase in ('lift', 'swing', 'place'):
        assert _bits(path.velocity(phase, x, y, z, peak, target)) == _bits(
            ref_velocity(path, phase, x, y, z, peak, target)), phase
        state = (phase, x, y, max(z, 0.0), peak)
        for _ in range(200):          # a whole swing, cycle by cycle
            got = path.advance(*state, target, dt)
            assert _bits(got) == _bits(ref_advance(path, *state, target, dt)), (phase, state)
            if got[0] == 'support':
                break
            state = got[:5]


def _hull_margin(support: list[tuple[float, float]], cog: tuple[float, float]) -> float:
    """Return the margin as defined: the least signed distance to convex_hull's edges."""
    hull = convex_hull(support)
    if len(hull) < 3:
        return -math.inf
    margin = math.inf
    for (ax, ay), (bx, by) in zip(hull, hull[1:] + hull[:1], strict=True):
        dist = (((bx - ax) * (cog[1] - ay) - (by - ay) * (cog[0] - ax))
                / math.hypot(bx - ax, by - ay))
        if dist < margin:
            margin = dist
    return margin


COORD = st.one_of(st.floats(min_value=-1.0, max_value=1.0, allow_nan=False),
                  st.sampled_from([0.0, 0.29, -0.29, 0.5, -0.5]))


@FAST
@given(feet=st.lists(st.tuples(COORD, COORD), max_size=6), repeat=st.booleans(),
       cog=st.tuples(COORD, COORD))
def test_stability_margin_is_the_hull_margin(feet: list[tuple[float, float]], repeat: bool,
                                             cog: tuple[float, float]) -> None:
    """stability_margin equals the margin over convex_hull's edges bit for bit, any points."""
    support = [(0.0, 0.29), (0.0, -0.29), *feet]
    if repeat and feet:
        support.append(feet[0])        # a repeated point, and collinear ones from the grid
    assert _bits(stability_margin(support, cog)) == _bits(_hull_margin(support, cog))
    assert _bits(stability_margin(feet, cog)) == _bits(_hull_margin(feet, cog))


def test_repeated_crossings_equal_the_reference(cfg: ChariotConfig) -> None:
    """
    Circles a few ulps from tangent to a border arc: every field as the reference's.

    There acos clamps to 0 and a crossing comes twice (the reference walks a set, the fast
    walk skips a crossing equal to the one before); the grid makes sure such cases occur.
    """
    repeated = 0
    for leg in cfg.robot.legs:
        ws = leg.workspace
        for centre, turn in itertools.product((-2.0, -0.5, 0.0, 0.3, 1.5, 3.0), (1.0, -1.0)):
            direction = Direction.of(centre * turn, turn)
            oy = direction.v / direction.omega             # the centre border_trajectory uses
            sense = -1.0 if direction.omega > 0.0 else 1.0
            d = math.hypot(ws.base_x, ws.base_y - oy)
            for tangent, steps, k in itertools.product(
                    (d + ws.r_min, abs(d - ws.r_min), d + ws.r_max, abs(d - ws.r_max)),
                    range(-3, 4), range(6)):
                rho = tangent
                for _ in range(abs(steps)):
                    rho = math.nextafter(rho, math.copysign(math.inf, steps))
                angle = -math.pi + k * math.tau / 6 + 0.1
                x, y = rho * math.cos(angle), oy + rho * math.sin(angle)
                alpha0 = math.atan2(y - oy, x)
                turns = [(sense * (a - alpha0)) % TWO_PI for a in
                         _ref_circle_crossings(ws, 0.0, oy, math.hypot(x, y - oy))]
                turns = [u for u in turns if _EPS_PARAM < u < TWO_PI - _EPS_PARAM]
                repeated += len(set(turns)) < len(turns)
                got = momentary_trajectory(ws, direction, x, y)
                want = reference_trajectory(ws, direction, x, y)
                assert _bits(tuple(got)) == _bits(tuple(want)), (leg.name, x, y)
    assert repeated > 100
