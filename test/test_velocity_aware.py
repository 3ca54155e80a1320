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

"""The velocity-aware rule of gait ``free_va``: Eqs. VA-1 to VA-7 and its sustained speeds."""

from __future__ import annotations

import dataclasses
import math

import pytest

from chariot_gait.config import ChariotConfig, ConfigError, GaitParams, load_config, SwingParams
from chariot_gait.gait import blended_path, FreeGait, Phase
from chariot_gait.stability import stability_margin, worst_margin
from chariot_gait.trajectory import Direction, landing_point, momentary_trajectory
from chariot_gait.velocity_aware import (bin_direction, candidate_points, centre_landing,
                                         diagonal_pair, direction_bin, early_landing_bound,
                                         foot_margin, keeps_margin,
                                         landing_point as va_landing, margin_floor,
                                         MARGIN_SAMPLES, path_margin, prepare,
                                         same_side_pairing, Steadiness, support_of,
                                         sustained_scale, swing_time)
from chariot_sim.paper import run, window_mean
from chariot_sim.profiles import CommandProfile

SWING = SwingParams(h_lift=0.15, v_up=0.5, v_r=0.5, v_down=0.5)
DIRECTIONS = [Direction.of(1.0, 0.0), Direction.of(-1.0, 0.0), Direction.of(0.0, 1.0),
              Direction.of(0.0, -1.0), Direction.of(0.3, 0.5), Direction.of(-0.6, 0.2),
              Direction.of(1.0, 1.5)]


def test_sustained_scale_by_hand(cfg: ChariotConfig) -> None:
    """(VA-1) for a straight stroke: k = l_max / (l_dot (T_up + L / v_r + T_down + T_cr))."""
    ws = cfg.robot.legs[0].workspace
    traj = momentary_trajectory(ws, Direction.of(1.0, 0.0), 0.46, 0.50)   # lateral 0.30 m
    stroke = math.sqrt(0.6 ** 2 - 0.3 ** 2) + 0.3 * math.tan(math.radians(20.0))
    assert traj.l_max == pytest.approx(stroke, abs=1e-9)
    assert swing_time(traj, SWING, None, 0.06) == pytest.approx(0.3 + stroke / 0.5 + 0.3 + 0.06)
    assert sustained_scale(traj, SWING, None, 0.06) == pytest.approx(
        stroke / (0.66 + stroke / 0.5))
    outside = momentary_trajectory(ws, Direction.of(1.0, 0.0), 0.0, 0.0)
    assert sustained_scale(outside, SWING, None, 0.06) == 0.0


def test_candidates_lie_inside(cfg: ChariotConfig) -> None:
    """The (VA-2) grid keeps ``inset`` from every border."""
    ws = cfg.robot.legs[3].workspace
    points = candidate_points(ws, 5, 0.02)
    assert len(points) == 25
    for x, y in points:
        assert ws.contains(x, y, tol=-0.02 + 1e-9)


@pytest.mark.parametrize('direction', DIRECTIONS, ids=str)
def test_va_landing_sustains_at_least_the_centre(cfg: ChariotConfig,
                                                 direction: Direction) -> None:
    """(VA-2) picks a landing whose stroke sustains at least the paper's centre landing."""
    params = cfg.gait('free_va')
    for leg in cfg.robot.legs:
        ws = leg.workspace
        index = direction_bin(direction, params.direction_bin_deg)
        exact = bin_direction(index, params.direction_bin_deg)
        xd = va_landing(ws, index, SWING, None, params, True)
        assert ws.contains(*xd)
        k_va = sustained_scale(momentary_trajectory(ws, exact, *xd), SWING, None, params.t_cr)
        centre = momentary_trajectory(ws, exact, *ws.centre)
        k_paper = sustained_scale(momentary_trajectory(ws, exact, *centre.point_at(0.0)),
                                  SWING, None, params.t_cr)
        assert k_va >= k_paper * 0.99, (leg.name, k_va, k_paper)


def test_va_landing_straight_takes_the_long_chord(cfg: ChariotConfig) -> None:
    """Straight ahead the longest chord runs next to r_min: lateral offset about 0.30 m."""
    params = cfg.gait('free_va')
    ws = cfg.robot.legs[0].workspace
    x, y = va_landing(ws, direction_bin(Direction.of(1.0, 0.0), 1.0), SWING, None, params, True)
    assert 0.30 <= y - ws.base_y <= 0.30 + 2 * params.landing_inset
    paper = landing_point(ws, Direction.of(1.0, 0.0))
    assert paper[1] - ws.base_y == pytest.approx(0.45 * math.cos(math.radians(20.0)))


def test_centre_landing_is_the_papers_within_the_bin(cfg: ChariotConfig) -> None:
    """While the command changes (VA-4), x_d is the paper's, for the bin's direction."""
    ws = cfg.robot.legs[1].workspace
    direction = Direction.of(0.4, 0.3)
    index = direction_bin(direction, 1.0)
    exact = bin_direction(index, 1.0)
    q = landing_point(ws, exact)
    xd = centre_landing(ws, index, 1.0, 0.005)
    assert math.dist(q, xd) == pytest.approx(0.005, abs=1e-6)
    assert math.dist(xd, landing_point(ws, direction)) < 0.02


def test_prepare_fills_the_tables(cfg: ChariotConfig) -> None:
    """prepare() tabulates every bin; a gait's landings are then table look-ups."""
    params = cfg.gait('free_va')
    path = blended_path(cfg.swing, params)
    workspaces = [leg.workspace for leg in cfg.robot.legs]
    assert prepare(workspaces, cfg.swing, path, params) == 361
    gait = FreeGait(cfg.robot, cfg.swing, params)
    direction = Direction.of(0.2, -0.7)
    index = direction_bin(direction, params.direction_bin_deg)
    assert gait.landing_points(direction) == [
        va_landing(ws, index, cfg.swing, path, params, False) for ws in workspaces]


def test_direction_bins() -> None:
    """Bins of atan2(omega, v) round-trip to the direction at their middle."""
    for direction in DIRECTIONS:
        index = direction_bin(direction, 1.0)
        middle = bin_direction(index, 1.0)
        assert abs(math.degrees(math.atan2(middle.omega, middle.v))
                   - math.degrees(math.atan2(direction.omega, direction.v))) <= 0.5 + 1e-9


def test_steadiness() -> None:
    """(VA-4): steady after ``hold`` within the band; a turn beyond it starts over."""
    steady = Steadiness(tolerance=math.radians(3.0), hold=0.09)
    straight, slight, turned = Direction.of(1, 0), Direction.of(1, 0.03), Direction.of(1, 0.2)
    assert [steady.update(d, 0.03) for d in (straight, slight, straight, slight)] == \
        [False, False, False, True]
    assert not steady.update(turned, 0.03)
    assert steady.time == 0.0


def test_config_rejects_bad_settings(cfg: ChariotConfig) -> None:
    """Unknown rule or path names and out-of-range values are one-line ConfigErrors."""
    base = cfg.gait('free_va')
    for change in ({'lift_rule': 'fast'}, {'swing_path': 'round'}, {'landing_candidates': 1},
                   {'landing_inset': 0.0}, {'landing_shift': 0.2}, {'direction_bin_deg': 0.0},
                   {'steady_time': -1.0}, {'blend_clearance': 0.0}, {'blend_run': -0.1},
                   {'margin_slack': -0.001}, {'margin_slack': math.nan},
                   {'land_early_gain': -0.1}, {'land_early_gain': math.inf},
                   {'land_early_pairing': 'diagonal'}):
        with pytest.raises(ConfigError):
            dataclasses.replace(base, **change)


def test_blend_clearance_below_lift_height(tmp_path, cfg: ChariotConfig) -> None:  # noqa: ANN001
    """A clearance at or above h_lift is rejected when the file is loaded."""
    from conftest import ROOT
    text = (ROOT / 'config' / 'chariot3.yaml').read_text(encoding='utf-8')
    bad = text.replace('blend_clearance: 0.03', 'blend_clearance: 0.15')
    assert bad != text
    path = tmp_path / 'bad.yaml'
    path.write_text(bad, encoding='utf-8')
    with pytest.raises(ConfigError, match='blend_clearance'):
        load_config(path)


def test_paper_rule_is_the_default_of_free(cfg: ChariotConfig) -> None:
    """``free`` runs the paper's rule and swing; ``free_va`` the new ones."""
    assert (cfg.gait('free').lift_rule, cfg.gait('free').swing_path) == ('paper', 'rectangular')
    assert (cfg.gait('free_va').lift_rule, cfg.gait('free_va').swing_path) == \
        ('velocity_aware', 'blended')
    assert blended_path(cfg.swing, cfg.gait('free')) is None


def sustained(cfg: ChariotConfig, params: GaitParams) -> tuple[float, float]:
    """chariot-paper's sustained straight speed and turn in place (mean over 20-60 s)."""
    dt = params.period
    v = window_mean(run(cfg, params, [(60.0, 2.0, 0.0)], dt), 1, 20.0, 60.0, dt)
    w = window_mean(run(cfg, params, [(60.0, 0.0, 3.0)], dt), 2, 20.0, 60.0, dt)
    return v, w


def test_sustained_speeds_beat_the_paper(cfg: ChariotConfig) -> None:
    """Table 1's swing, lift height, workspace and t_cr: >= 0.40 m/s and >= 0.47 rad/s."""
    paper = sustained(cfg, cfg.gait('free'))
    new = sustained(cfg, cfg.gait('free_va'))
    rule_only = sustained(cfg, dataclasses.replace(cfg.gait('free_va'),
                                                   swing_path='rectangular'))
    assert paper == pytest.approx((0.322, 0.376), abs=0.002)
    assert new[0] >= 0.40 and new[1] >= 0.47
    assert rule_only[0] >= paper[0] and rule_only[1] >= paper[1]


def test_same_command_same_output(cfg: ChariotConfig) -> None:
    """The landing tables are per process; two gaits under one command agree exactly."""
    a = FreeGait(cfg.robot, cfg.swing, cfg.gait('free_va'))
    b = FreeGait(cfg.robot, cfg.swing, cfg.gait('free_va'))
    for k in range(400):
        command = (0.5, 0.4 * math.sin(0.01 * k))
        assert a.step(*command, 0.03) == b.step(*command, 0.03)


def test_worst_margin_is_the_papers_minimum(cfg: ChariotConfig) -> None:
    """Fig. 2's bound: wheels + one foot per group at its worst point; both rules reach it."""
    bound = worst_margin(cfg.robot, cfg.gait('free').groups, 9)
    assert 0.06 < bound < 0.075
    params = cfg.gait('free')
    rows = run(cfg, params, [(10.0, 0.25, 0.0), (10.0, 0.10, -math.radians(10.0))],
               params.period)
    assert min(row[3] for row in rows) >= bound - 1e-9
    with pytest.raises(ValueError, match='too many'):
        worst_margin(cfg.robot, cfg.gait('creep').groups, 13)


def test_foot_margin_by_hand(cfg: ChariotConfig) -> None:
    """(VA-5): d(p) is the distance from the CoG to the line from the far wheel to the foot."""
    support = support_of(cfg.robot)
    assert support.wheels == ((0.0, 0.29), (0.0, -0.29)) and support.cog == (0.0, 0.0)
    x, y = 0.37, 0.79                      # front-left foot; far wheel (0, -0.29)
    assert foot_margin(x, y, support) == pytest.approx(0.29 * x / math.hypot(x, y + 0.29))
    assert foot_margin(x, -y, support) == pytest.approx(foot_margin(x, y, support))
    assert foot_margin(0.0, 0.29, support) == 0.0


@pytest.mark.parametrize('foot', [(0.37, 0.79), (0.26, 0.76), (0.70, 0.45), (0.55, -0.62)])
def test_foot_margin_is_the_polygon_margin_it_binds(cfg: ChariotConfig,
                                                    foot: tuple[float, float]) -> None:
    """A foot with its diagonal partner (one foot per group): the polygon's margin is d(p)."""
    support = support_of(cfg.robot)
    x, y = foot
    polygon = [*support.wheels, (x, y), (-x, -y)]
    assert stability_margin(polygon, support.cog) == pytest.approx(foot_margin(x, y, support))


def test_path_margin_is_the_least_over_the_path(cfg: ChariotConfig) -> None:
    """(VA-5): path_margin is the least d(p) over Q..R; -inf for a path outside."""
    support = support_of(cfg.robot)
    ws = cfg.robot.legs[0].workspace
    traj = momentary_trajectory(ws, Direction.of(0.0, 1.0), *ws.centre)
    samples = [foot_margin(*traj.point_at(traj.l_max * k / MARGIN_SAMPLES), support)
               for k in range(MARGIN_SAMPLES + 1)]
    assert path_margin(traj, support) == min(samples)
    assert path_margin(traj, support) <= foot_margin(*ws.centre, support)
    # turning in place the paper's arc binds at its inner end: the 0.094 m of the sweeps
    assert path_margin(traj, support) == pytest.approx(0.0935, abs=0.001)
    outside = momentary_trajectory(ws, Direction.of(1.0, 0.0), 0.0, 0.0)
    assert path_margin(outside, support) == -math.inf


@pytest.mark.parametrize('direction', DIRECTIONS, ids=str)
def test_va_landing_keeps_the_centre_paths_margin(cfg: ChariotConfig,
                                                  direction: Direction) -> None:
    """(VA-5): every (VA-2) landing's path has d(p) >= the centre path's - margin_slack."""
    params = cfg.gait('free_va')
    support = support_of(cfg.robot)
    path = blended_path(cfg.swing, params)
    index = direction_bin(direction, params.direction_bin_deg)
    exact = bin_direction(index, params.direction_bin_deg)
    for leg in cfg.robot.legs:
        ws = leg.workspace
        xd = va_landing(ws, index, cfg.swing, path, params, True, support)
        traj = momentary_trajectory(ws, exact, *xd)
        centre = momentary_trajectory(ws, exact, *ws.centre)
        floor = margin_floor(ws, index, params.direction_bin_deg, support, params.margin_slack)
        assert floor == pytest.approx(path_margin(centre, support) - params.margin_slack)
        assert path_margin(traj, support) >= floor - 1e-12, leg.name
        assert keeps_margin(traj, ws, exact, support, params)


def test_margin_floor_binds_turning_in_place(cfg: ChariotConfig) -> None:
    """Without (VA-5) the longest in-place arc passes 24 mm nearer the edge than the paper's."""
    params = cfg.gait('free_va')
    support = support_of(cfg.robot)
    path = blended_path(cfg.swing, params)
    ws = cfg.robot.legs[0].workspace
    index = direction_bin(Direction.of(0.0, 1.0), params.direction_bin_deg)
    exact = bin_direction(index, params.direction_bin_deg)
    centre = path_margin(momentary_trajectory(ws, exact, *ws.centre), support)
    free = va_landing(ws, index, cfg.swing, path, params, True)          # (VA-2)-(VA-3) only
    held = va_landing(ws, index, cfg.swing, path, params, True, support)
    assert path_margin(momentary_trajectory(ws, exact, *free), support) < centre - 0.02
    kept = momentary_trajectory(ws, exact, *held)
    assert path_margin(kept, support) >= centre - params.margin_slack
    assert sustained_scale(kept, cfg.swing, path, params.t_cr) >= sustained_scale(
        momentary_trajectory(ws, exact, *centre_landing(ws, index, 1.0, 0.005)), cfg.swing,
        path, params.t_cr)


def test_early_landing_bound_by_hand() -> None:
    """(VA-6): min of the partner's bound while the leg places and the landed leg's stroke."""
    # partner 0.05 m from its limit at 0.12 m/s; place 0.3 s; T_cr 0.06 s
    k1 = 0.05 / (0.12 * (0.3 + 0.06))
    # landed foot 0.30 m of stroke at 0.12 m/s, partner's return 1.5 s
    k2 = 0.30 / (0.12 * 1.5)
    assert early_landing_bound(0.05, 0.12, 0.3, 0.30, 0.12, 1.5, 0.06) == pytest.approx(
        min(k1, k2))
    assert early_landing_bound(0.5, 0.12, 0.3, 0.05, 0.12, 1.5, 0.06) == pytest.approx(
        0.05 / (0.12 * 1.5))
    assert early_landing_bound(0.05, 0.0, 0.3, 0.3, 0.0, 1.5, 0.06) == math.inf


def fig9_mean_speed(cfg: ChariotConfig, params: GaitParams, start: float,
                    end: float) -> float:
    """Mean restricted straight speed of the Fig. 9 profile over [start, end] s."""
    profile = CommandProfile.builtin('paper-fig9')
    gait = FreeGait(cfg.robot, cfg.swing, params)
    speeds = []
    for k in range(1, round(40.0 / params.period) + 1):
        out = gait.step(*profile.command_at((k - 1) * params.period), params.period)
        if start <= k * params.period <= end:
            speeds.append(out.v)
    return sum(speeds) / len(speeds)


def test_early_landing_after_the_fig9_curve(cfg: ChariotConfig) -> None:
    """
    (VA-6) on Fig. 9's straight after the 10 s right curve (25-28 s, 0.12 m/s commanded).

    Before (VA-5)-(VA-6) free_va ran it at 0.078 m/s: the hind support leg had 5 cm of
    straight stroke left while its partner flew 1.3 s to the new landing point.
    """
    params = cfg.gait('free_va')
    assert fig9_mean_speed(cfg, cfg.gait('free'), 25.0, 28.0) == pytest.approx(0.12, abs=1e-3)
    assert fig9_mean_speed(cfg, params, 25.0, 28.0) >= 0.115
    assert fig9_mean_speed(cfg, params, 0.0, 40.0) >= fig9_mean_speed(cfg, cfg.gait('free'),
                                                                      0.0, 40.0)
    # (VA-6) alone fixes it; without (VA-5) and (VA-6) the stall of the straight is back
    no_floor = dataclasses.replace(params, margin_slack=1.0)
    assert fig9_mean_speed(cfg, no_floor, 25.0, 28.0) >= 0.115
    neither = dataclasses.replace(no_floor, land_early_gain=10.0)
    assert fig9_mean_speed(cfg, neither, 25.0, 28.0) < 0.09


def test_diagonal_pair_by_hand(cfg: ChariotConfig) -> None:
    """(VA-7): x_a x_b < 0 and y_a y_b < 0: fl + hr and fr + hl, nothing else."""
    legs = {leg.name: leg for leg in cfg.robot.legs}
    diagonal = {frozenset(('fl', 'hr')), frozenset(('fr', 'hl'))}
    for a in legs:
        for b in legs:
            assert diagonal_pair(legs[a], legs[b]) == (frozenset((a, b)) in diagonal), (a, b)
    assert same_side_pairing(legs['fl'], [legs['hl']])
    assert same_side_pairing(legs['fl'], [])
    assert not same_side_pairing(legs['fl'], [legs['hr']])
    assert not same_side_pairing(legs['hl'], [legs['hl'], legs['fr']])


def diagonal_fraction(cfg: ChariotConfig, params: GaitParams, v: float,
                      omega: float) -> tuple[float, float]:
    """Share of the cycles of 20-40 s that swing a diagonal pair; mean restricted speed."""
    gait = FreeGait(cfg.robot, cfg.swing, params)
    legs = {leg.name: leg for leg in cfg.robot.legs}
    diagonal, speeds = 0, []
    cycles = round(40.0 / params.period)
    for k in range(cycles):
        out = gait.step(v, omega, params.period)
        if k >= cycles // 2:
            swinging = [legs[leg.name] for leg in out.legs if leg.phase is not Phase.SUPPORT]
            diagonal += len(swinging) == 2 and diagonal_pair(*swinging)
            speeds.append(math.hypot(out.v, out.omega))
    return diagonal / len(speeds), sum(speeds) / len(speeds)


def test_same_side_pairing_from_a_standing_start(cfg: ChariotConfig) -> None:
    """
    (VA-7) at 2 m/s from the standing start: the groups keep swinging on the same side.

    With (VA-6) alone an early landing in the first second swings hr beside fl, and the
    groups then swing diagonal pairs in about 40% of the steady cycles (the PyBullet body
    tilts on them), against 8% without (VA-6); (VA-7) keeps the 8% and the speed.
    """
    params = cfg.gait('free_va')
    assert params.land_early_pairing == 'same_side'
    paired, speed = diagonal_fraction(cfg, params, 2.0, 0.0)
    alone, speed_alone = diagonal_fraction(
        cfg, dataclasses.replace(params, land_early_pairing='any'), 2.0, 0.0)
    off, _ = diagonal_fraction(cfg, dataclasses.replace(params, land_early_gain=10.0,
                                                        land_early_pairing='any'), 2.0, 0.0)
    assert alone > 0.3
    assert paired <= off + 1e-9 and paired < 0.15
    assert speed >= 0.40 and speed >= speed_alone - 0.001
