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

"""Eqs. 1-5, 8, 10, 11 and the landing-point rule on hand-computed cases."""

from __future__ import annotations

import math

import pytest

from chariot_gait.config import ChariotConfig, SwingParams
from chariot_gait.restriction import (guard_scale_limit, omega_max_turning, scale_command,
                                      speed_scale_limit, v_max_straight)
from chariot_gait.stability import stability_margin
from chariot_gait.timing import (t_down, t_r_complete, t_r_support_leg, t_r_swing_leg,
                                 t_up_remaining)
from chariot_gait.trajectory import (Direction, landing_point, momentary_trajectory,
                                     path_speed)
from chariot_model.odometry import Pose2D

SWING = SwingParams(h_lift=0.15, v_up=0.5, v_r=0.5, v_down=0.5)


def fl_centre() -> tuple[float, float]:
    """Workspace centre of the front-left leg by hand: base + 0.45 m at 70 deg."""
    return 0.46 + 0.45 * math.cos(math.radians(70.0)), 0.20 + 0.45 * math.sin(math.radians(70.0))


def test_workspace_centre_and_sector(cfg: ChariotConfig) -> None:
    """Front-left sector spans 30..110 deg (body frame), radii 0.30..0.60 m about (0.46, 0.2)."""
    ws = cfg.robot.leg('fl').workspace
    cx, cy = fl_centre()
    assert ws.centre == pytest.approx((cx, cy), abs=1e-12)
    assert ws.contains(0.46 + 0.59 * math.cos(math.radians(31)),
                       0.20 + 0.59 * math.sin(math.radians(31)))
    assert not ws.contains(0.46 + 0.45 * math.cos(math.radians(25)),
                           0.20 + 0.45 * math.sin(math.radians(25)))
    assert not ws.contains(0.46 + 0.61, 0.20 + 0.1)
    hr = cfg.robot.leg('hr').workspace     # mirrored twice: -70..-150 deg about (-0.46, -0.2)
    assert hr.contains(-0.46 + 0.45 * math.cos(math.radians(-110)),
                       -0.20 + 0.45 * math.sin(math.radians(-110)))
    assert not hr.contains(-0.46 + 0.45 * math.cos(math.radians(-60)),
                           -0.20 + 0.45 * math.sin(math.radians(-60)))


def test_straight_forward_trajectory(cfg: ChariotConfig) -> None:
    """Straight: the line y = const from the r_max arc (Q, front) to the 110 deg ray (R)."""
    ws = cfg.robot.leg('fl').workspace
    cx, cy = fl_centre()
    traj = momentary_trajectory(ws, Direction(0.2, 0.0), cx, cy)
    dy = cy - 0.20
    qx = 0.46 + math.sqrt(0.60 ** 2 - dy ** 2)
    rx = 0.46 + dy / math.tan(math.radians(110.0))
    assert traj.point_at(0.0) == pytest.approx((qx, cy), abs=1e-9)
    assert traj.point_at(traj.l_max) == pytest.approx((rx, cy), abs=1e-9)
    assert traj.l == pytest.approx(qx - cx, abs=1e-9)
    assert traj.l_max == pytest.approx(qx - rx, abs=1e-9)
    # Eq. 1 and Eq. 2 at v = 0.2 m/s
    assert path_speed(Direction(0.2, 0.0), cx, cy) == pytest.approx(0.2)
    assert traj.time_to_limit(0.0, 1.0) == pytest.approx((qx - rx - (qx - cx)) / 0.2)
    # at half the speed the time doubles; with 5 cm travelled it shrinks by 0.05 / l_dot
    assert traj.time_to_limit(0.0, 0.5) == pytest.approx(2 * (cx - rx) / 0.2)
    assert traj.time_to_limit(0.05, 1.0) == pytest.approx((cx - rx - 0.05) / 0.2)


def test_straight_backward_swaps_ends(cfg: ChariotConfig) -> None:
    """Backward: the feet run forward, so Q and R swap and l becomes l_max - l."""
    ws = cfg.robot.leg('fl').workspace
    cx, cy = fl_centre()
    fwd = momentary_trajectory(ws, Direction(0.2, 0.0), cx, cy)
    back = momentary_trajectory(ws, Direction(-0.2, 0.0), cx, cy)
    assert back.l_max == pytest.approx(fwd.l_max, abs=1e-12)
    assert back.l == pytest.approx(fwd.l_max - fwd.l, abs=1e-12)
    assert back.point_at(0.0) == pytest.approx(fwd.point_at(fwd.l_max), abs=1e-12)
    assert landing_point(ws, Direction(-0.2, 0.0)) == pytest.approx(fwd.point_at(fwd.l_max))


def _sampled_piece(ws, ox: float, oy: float, rho: float, alpha0: float, sense: float,
                   n: int = 200000) -> tuple[float, float]:
    """Find the piece by brute force: walk the circle in small steps both ways from the foot."""
    step = 2 * math.pi / n
    ahead = behind = 0
    while ahead < n and ws.contains(ox + rho * math.cos(alpha0 + sense * (ahead + 1) * step),
                                    oy + rho * math.sin(alpha0 + sense * (ahead + 1) * step)):
        ahead += 1
    while behind < n and ws.contains(
            ox + rho * math.cos(alpha0 - sense * (behind + 1) * step),
            oy + rho * math.sin(alpha0 - sense * (behind + 1) * step)):
        behind += 1
    return behind * step * rho, (ahead + behind) * step * rho


@pytest.mark.parametrize('leg', ['fl', 'fr', 'hl', 'hr'])
@pytest.mark.parametrize('v, omega', [(0.0, 0.3), (0.0, -0.3), (0.1, -math.radians(10)),
                                      (-0.15, 0.2), (0.25, 0.05)])
def test_turning_trajectory_matches_brute_force(cfg: ChariotConfig, leg: str, v: float,
                                                omega: float) -> None:
    """Turning (in place and on a curve): arc about O = (0, v/omega), piece found by sampling."""
    ws = cfg.robot.leg(leg).workspace
    cx, cy = ws.centre
    direction = Direction(v, omega)
    traj = momentary_trajectory(ws, direction, cx, cy)
    oy = v / omega
    rho = math.hypot(cx, cy - oy)
    assert (traj.ox, traj.oy, traj.rho) == pytest.approx((0.0, oy, rho))
    assert path_speed(direction, cx, cy) == pytest.approx(rho * abs(omega))   # Eq. 1
    sense = -1.0 if omega > 0 else 1.0   # ground points turn against the body
    ref_l, ref_lmax = _sampled_piece(ws, 0.0, oy, rho, math.atan2(cy - oy, cx), sense)
    tol = 2 * (2 * math.pi / 200000) * rho + 1e-6      # two sampling steps
    assert traj.l == pytest.approx(ref_l, abs=tol)
    assert traj.l_max == pytest.approx(ref_lmax, abs=tol)
    for length in (0.0, traj.l_max):      # Q and R lie on the circle and on the border
        px, py = traj.point_at(length)
        assert math.hypot(px, py - oy) == pytest.approx(rho, abs=1e-9)
        assert ws.contains(px, py, tol=1e-6)


def test_zero_command_has_no_direction_and_infinite_tm(cfg: ChariotConfig) -> None:
    """Zero command: no momentary trajectory direction; Eq. 2 gives t_m = inf at zero speed."""
    with pytest.raises(ValueError, match='zero command'):
        Direction(0.0, 0.0)
    ws = cfg.robot.leg('fl').workspace
    traj = momentary_trajectory(ws, Direction(0.2, 0.0), *ws.centre)
    assert traj.time_to_limit(0.0, 0.0) == math.inf
    assert traj.time_to_limit(traj.l_max, 0.0) == 0.0   # at the limit: no time left


def test_foot_outside_workspace_has_empty_piece(cfg: ChariotConfig) -> None:
    """A foot outside its sector gets l = l_max = 0, so t_m = 0 and it must lift."""
    ws = cfg.robot.leg('fl').workspace
    traj = momentary_trajectory(ws, Direction(0.2, 0.0), 1.5, 1.5)
    assert not traj.inside
    assert traj.time_to_limit(0.0, 1.0) == 0.0


def test_landing_point_passes_the_centre(cfg: ChariotConfig) -> None:
    """x_d is on the border, and its trajectory passes the workspace centre."""
    for leg in cfg.robot.legs:
        ws = leg.workspace
        for direction in (Direction(0.2, 0.0), Direction(0.0, 0.4), Direction(0.1, -0.17)):
            xd = landing_point(ws, direction)
            from_xd = momentary_trajectory(ws, direction, *xd)
            assert from_xd.l == pytest.approx(0.0, abs=1e-9)          # x_d is the entry Q
            through = momentary_trajectory(ws, direction, *ws.centre)
            assert from_xd.l_max == pytest.approx(through.l_max, abs=1e-9)
            assert through.point_at(0.0) == pytest.approx(xd, abs=1e-9)


def test_swing_timing_equations() -> None:
    """Eqs. 3, 4, 5 and 8 with h_lift = 0.15 m, v_up = v_r = v_down = 0.5 m/s."""
    assert SWING.t_up == pytest.approx(0.3) and SWING.t_down == pytest.approx(0.3)
    assert t_down(0.10, SWING) == pytest.approx(0.2)                         # Eq. 4
    assert t_r_swing_leg(False, 0.0, SWING, 0.06) == pytest.approx(0.06)     # Eq. 5
    assert t_r_swing_leg(True, 0.10, SWING, 0.06) == pytest.approx(0.26)
    # Eq. 3: 0.26 + 0.3 + 0.4 / 0.5 + 0.3
    assert t_r_support_leg(0.26, 0.4, SWING) == pytest.approx(1.66)
    assert t_r_support_leg(math.inf, 0.4, SWING) == math.inf
    # Eq. 8 per phase
    assert t_r_complete('support', 0.0, 0.0, SWING, 0.06) == pytest.approx(0.06)
    assert t_up_remaining(0.05, SWING) == pytest.approx(0.2)
    assert t_r_complete('lift', 0.05, 0.4, SWING, 0.06) == pytest.approx(0.2 + 0.8 + 0.3 + 0.06)
    assert t_r_complete('swing', 0.15, 0.4, SWING, 0.06) == pytest.approx(0.8 + 0.3 + 0.06)
    assert t_r_complete('place', 0.05, 0.0, SWING, 0.06) == pytest.approx(0.1 + 0.06)


def test_velocity_restriction_equations() -> None:
    """Eqs. 10, 11 and their scale form; the scaled command keeps its direction."""
    assert v_max_straight(0.12, 0.6) == pytest.approx(0.2)                     # Eq. 10
    assert omega_max_turning(0.12, 0.8, 0.6) == pytest.approx(0.25)            # Eq. 11
    # scale form: straight, l_dot = |v| = 0.4 -> k = 0.2 / 0.4
    assert speed_scale_limit(0.12, 0.4, 0.6) == pytest.approx(0.5)
    # turning, l_dot = rho |omega| = 0.8 * 0.5 -> k = omega_max / |omega| = 0.25 / 0.5
    assert speed_scale_limit(0.12, 0.8 * 0.5, 0.6) == pytest.approx(0.5)
    assert speed_scale_limit(0.12, 0.0, 0.6) == math.inf                       # at rest
    assert guard_scale_limit(0.003, 0.2, 0.03) == pytest.approx(0.5)
    v, omega = scale_command(0.3, -0.2, 0.5)
    assert (v, omega) == pytest.approx((0.15, -0.1))
    assert v / omega == pytest.approx(0.3 / -0.2)          # turning centre unchanged
    assert scale_command(0.3, -0.2, 7.0) == (0.3, -0.2)    # never faster than commanded


def test_stability_margin_of_a_square() -> None:
    """Margin of a 1 m square about its centre is 0.5 m; outside it is negative."""
    square = [(0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (0.5, -0.5), (0.0, 0.5)]
    assert stability_margin(square, (0.0, 0.0)) == pytest.approx(0.5)
    assert stability_margin(square, (0.3, 0.0)) == pytest.approx(0.2)
    assert stability_margin(square, (0.8, 0.0)) == pytest.approx(-0.3)
    assert stability_margin([(0.0, 0.0), (1.0, 0.0)], (0.5, 0.0)) == -math.inf


def test_odometry_integrates_lines_and_arcs() -> None:
    """Pose2D: straight 1 s at 0.5 m/s; a quarter circle of radius 2 m."""
    assert Pose2D().integrate(0.5, 0.0, 1.0) == Pose2D(0.5, 0.0, 0.0)
    quarter = Pose2D().integrate(2.0 * math.pi / 2.0, math.pi / 2.0, 1.0)
    assert (quarter.x, quarter.y, quarter.yaw) == pytest.approx((2.0, 2.0, math.pi / 2))
