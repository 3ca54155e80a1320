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

"""The controller: lift rule (Eqs. 6-7), restriction (Eqs. 9-11), groups as data, settings."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from conftest import DT, run_segments
import pytest

from chariot_gait.config import ChariotConfig, load_config
from chariot_gait.gait import FreeGait, Phase
from chariot_gait.trajectory import Direction, momentary_trajectory
from chariot_model.validation import ConfigError

DATA = Path(__file__).resolve().parent / 'data'


def stance_at(cfg: ChariotConfig, direction: Direction,
              fractions: dict[str, float]) -> list[tuple[float, float]]:
    """Feet on the centre line of their workspace at l / l_max = fraction (else centre)."""
    feet = []
    for leg in cfg.robot.legs:
        traj = momentary_trajectory(leg.workspace, direction, *leg.workspace.centre)
        frac = fractions.get(leg.name, traj.l / traj.l_max)
        feet.append(traj.point_at(frac * traj.l_max))
    return feet


def test_early_lift_of_leg_one(cfg: ChariotConfig) -> None:
    """Eq. 7 with i = 2: leg 1 lifts before its limit when leg 2 would otherwise hit its own."""
    forward = Direction(0.25, 0.0)
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait('free'),
                    stance=stance_at(cfg, forward, {'fl': 0.55, 'fr': 0.50}))
    out = gait.step(0.25, 0.0, DT)
    fl, fr = out.legs[0], out.legs[1]
    assert fl.phase is Phase.LIFT, 'leg 1 (fl, nearer its limit) must lift at once'
    assert fr.phase is Phase.SUPPORT
    # it was far from its own limit: t_m(f,1) > t_r(f,0) = T_cr, so only i = 2 can fire
    traj = momentary_trajectory(cfg.robot.legs[0].workspace, forward,
                                *stance_at(cfg, forward, {'fl': 0.55})[0])
    assert traj.time_to_limit(0.0, 1.0) > 1.0 > cfg.gait('free').t_cr


def test_no_early_lift_when_legs_are_apart(cfg: ChariotConfig) -> None:
    """With leg 2 far behind, leg 1 keeps supporting until t_m(g,1) <= T_cr (Eq. 7, i = 1)."""
    forward = Direction(0.2, 0.0)
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait('free'),
                    stance=stance_at(cfg, forward, {'fl': 0.80, 'fr': 0.0,
                                                    'hl': 0.80, 'hr': 0.0}))
    lifted_at = None
    for k in range(200):
        out = gait.step(0.2, 0.0, DT)
        if out.legs[0].phase is not Phase.SUPPORT:
            lifted_at = k
            break
        last_tm = out.legs[0].t_m
    assert lifted_at is not None and lifted_at > 0
    assert out.legs[1].phase is Phase.SUPPORT
    assert last_tm <= cfg.gait('free').t_cr + DT + 1e-9   # lifted at its limit, not early
    assert out.scale == 1.0                               # no restriction needed


def test_waiting_for_landing_lifts_partner_next_cycle(cfg: ChariotConfig) -> None:
    """At a saturating speed, a group's second leg lifts as soon as the first lands."""
    stats = run_segments(cfg, cfg.gait('free'), [(30.0, 1.0, 0.0)])
    phases = [{leg.name: leg.phase for leg in out.legs} for out in stats.outputs]
    waits = []
    for k in range(1, len(phases)):
        for me, partner in (('fl', 'fr'), ('fr', 'fl'), ('hl', 'hr'), ('hr', 'hl')):
            if phases[k][me] is Phase.LIFT and phases[k - 1][me] is Phase.SUPPORT and k > 200:
                landed = max(j for j in range(k) if phases[j][partner] is not Phase.SUPPORT)
                waits.append(k - landed)
    assert waits, 'no lifts at all'
    assert max(waits) <= 2, f'lifts waited {max(waits)} cycles after the landing'
    assert stats.group_violations == 0


def test_restriction_scales_the_command(cfg: ChariotConfig) -> None:
    """Eqs. 9-11: a saturating command is scaled, direction kept, by the tightest group."""
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait('free'))
    restricted = 0
    for _ in range(600):
        out = gait.step(0.8, -0.4, DT)
        assert 0.0 <= out.scale <= 1.0
        assert out.v == pytest.approx(out.scale * 0.8)
        assert out.omega == pytest.approx(out.scale * -0.4)
        bounds = [g.speed_limit for g in out.groups]
        if not out.guard_active and out.scale < 1.0:
            restricted += 1
            assert out.scale == pytest.approx(min(bounds))
            assert any(g.restricting and g.restricted_by for g in out.groups)
        for group in out.groups:      # the free gait restricts only groups with a swing leg
            if group.restricted_by is None:
                assert group.speed_limit == math.inf
    assert restricted > 100


def test_creep_restricts_with_all_legs_supporting(cfg: ChariotConfig) -> None:
    """Ref. [4]'s creep restricts by its support legs even when none swings; free does not."""
    creep = FreeGait(cfg.robot, cfg.swing, cfg.gait('creep'))
    free = FreeGait(cfg.robot, cfg.swing, cfg.gait('free'))
    seen_creep = seen_free = False
    for _ in range(400):
        oc, of = creep.step(0.5, 0.0, DT), free.step(0.5, 0.0, DT)
        if oc.swing_count == 0 and oc.scale < 1.0 and not oc.guard_active:
            seen_creep = True
        for group in of.groups:
            if group.restricted_by is None:
                assert group.speed_limit == math.inf
                seen_free = True
        assert oc.swing_count <= 1 and of.swing_count <= 2
    assert seen_creep and seen_free


def test_zero_command_finishes_swings_and_stands(cfg: ChariotConfig) -> None:
    """After the command drops to zero, the swings complete and no new leg lifts."""
    stats = run_segments(cfg, cfg.gait('free'), [(2.0, 0.3, 0.0), (4.0, 0.0, 0.0)])
    tail = stats.outputs[-30:]
    assert all(out.swing_count == 0 and out.v == 0.0 for out in tail)
    assert all(leg.z == 0.0 for leg in tail[-1].legs)


def test_bad_step_arguments_are_rejected(cfg: ChariotConfig) -> None:
    """Reject NaN commands and non-positive dt with ValueError; the state is untouched."""
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait('free'))
    for v, omega, dt in ((math.nan, 0.0, DT), (0.1, math.inf, DT), (0.1, 0.0, 0.0),
                         (0.1, 0.0, -1.0), (0.1, 0.0, math.nan)):
        with pytest.raises(ValueError):
            gait.step(v, omega, dt)
    assert gait.direction is None


def test_six_legs_three_groups_from_config_only() -> None:
    """The same code runs a six-leg robot with three groups given only another config."""
    six = load_config(DATA / 'six_legs.yaml')
    assert [len(g) for g in six.gait('free').groups] == [2, 2, 2]
    stats = run_segments(six, six.gait('free'), [(6.0, 0.3, 0.0), (6.0, 0.1, 0.2),
                                                 (6.0, 0.0, -0.3)])
    assert stats.group_violations == 0
    assert stats.workspace_violations == 0
    assert stats.max_swing == 3                 # one leg per group at once
    assert stats.longest_halt < 1.0
    creep = run_segments(six, six.gait('creep'), [(6.0, 0.3, 0.0)])
    assert creep.max_swing == 1 and creep.group_violations == 0


def test_paper_rules_alone_can_halt_and_the_remedy_prevents_it(cfg: ChariotConfig) -> None:
    """A command change while both front legs sit near their new limits halts for > 1 s."""
    sequence = [(1.1, 0.0, 0.0), (1.5, 0.18, 0.01), (3.0, -0.3, 0.83)]
    paper = dataclasses.replace(cfg.gait('free'), halt_remedy='none')
    assert run_segments(cfg, paper, sequence).longest_halt > 1.0
    remedied = run_segments(cfg, cfg.gait('free'), sequence)
    assert remedied.longest_halt < 0.5
    assert remedied.group_violations == remedied.workspace_violations == 0


def test_workspace_guard_keeps_landing_feet_inside(cfg: ChariotConfig) -> None:
    """Reversing while a foot is placing: without the guard it leaves its workspace."""
    def reverse_during_place(guard: bool) -> int:
        params = dataclasses.replace(cfg.gait('free'), workspace_guard=guard,
                                     halt_remedy='none')
        gait = FreeGait(cfg.robot, cfg.swing, params)
        for _ in range(1000):
            out = gait.step(0.3, 0.0, DT)
            if any(leg.phase is Phase.PLACE and leg.z < 0.05 for leg in out.legs):
                break
        return run_segments(cfg, params, [(1.5, -0.3, 0.0)], gait=gait).workspace_violations
    assert reverse_during_place(guard=False) > 0
    assert reverse_during_place(guard=True) == 0


@pytest.mark.parametrize('key, value, message', [
    ('t_cr', -0.1, 't_cr must be >= 0'),
    ('lift_rule_speed', 'fastest', 'lift_rule_speed must be one of'),
    ('halt_remedy', 'pray', 'halt_remedy must be one of'),
    ('groups', (('fl', 'fr'), ('fr', 'hl')), 'a leg may belong to one group only'),
])
def test_gait_settings_are_validated(cfg: ChariotConfig, key: str, value: object,
                                     message: str) -> None:
    """Bad settings raise ConfigError naming the problem."""
    with pytest.raises(ConfigError, match=message):
        dataclasses.replace(cfg.gait('free'), **{key: value})


def test_config_file_errors_name_the_key(tmp_path: Path) -> None:
    """A malformed parameter file names the file and the bad key."""
    text = (DATA / 'six_legs.yaml').read_text().replace('workspace_r_max: 0.60',
                                                        'workspace_r_max: -0.60')
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text)
    with pytest.raises(ConfigError, match='bad.yaml: robot: robot.workspace_r_max must be in'):
        load_config(bad)
    with pytest.raises(ConfigError, match='cannot read configuration'):
        load_config(tmp_path / 'missing.yaml')
    groups = tmp_path / 'groups.yaml'
    groups.write_text((DATA / 'six_legs.yaml').read_text().replace('"ml mr", ', ''))
    with pytest.raises(ConfigError, match='must cover every leg'):
        load_config(groups)


@pytest.mark.parametrize('gait', ['free', 'free_va'])    # rectangular and blended swings
def test_land_swings_places_every_swinging_foot_where_it_is(cfg: ChariotConfig,
                                                            gait: str) -> None:
    """The mode switch's settle: feet straight down at v_down, no new lift, none moved."""
    g = FreeGait(cfg.robot, cfg.swing, cfg.gait(gait))
    out = g.step(0.3, 0.0, DT)
    for _ in range(200):
        if any(leg.phase is Phase.SWING and leg.z > 0.1 for leg in out.legs):
            break
        out = g.step(0.3, 0.0, DT)
    swinging = [i for i, leg in enumerate(out.legs) if leg.phase is not Phase.SUPPORT]
    assert swinging, 'no leg swung'
    before = [(out.legs[i].x, out.legs[i].y, out.legs[i].z) for i in swinging]
    assert g.land_swings() == len(swinging)
    cycles = 0
    while out.swing_count and cycles < 100:
        out = g.step(0.0, 0.0, DT)
        cycles += 1
        for i, (x, y, _) in zip(swinging, before, strict=True):
            assert (out.legs[i].x, out.legs[i].y) == pytest.approx((x, y), abs=1e-12)
    height = max(z for _, _, z in before)
    assert out.swing_count == 0
    assert cycles * DT <= height / cfg.swing.v_down + DT + 1e-9
    for _ in range(20):          # a zero command lifts no leg
        assert g.step(0.0, 0.0, DT).swing_count == 0


def test_land_swings_keeps_a_foot_outside_its_workspace_swinging(cfg: ChariotConfig) -> None:
    g = FreeGait(cfg.robot, cfg.swing, cfg.gait('free'))
    leg = g.legs[0]
    leg.phase, leg.z = Phase.SWING, 0.1
    leg.x, leg.y = leg.x + 5.0, leg.y     # far outside its sector
    assert g.land_swings() == 0 and leg.phase is Phase.SWING
