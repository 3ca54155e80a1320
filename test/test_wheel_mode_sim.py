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
Wheel mode in PyBullet: it must balance (tests, not timings; the figures are bench's).

One robot per test, 1 ms physics, the default IMU noise: switch to wheel mode at rest,
stand, drive, switch back and walk; a profile with a ``mode`` column through
chariot-scenario.  These fail if the balance law, the mode machine or the sim's wheel mode
stop working.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from chariot_gait.config import load_config
from chariot_sim.profiles import CommandProfile, ProfileError
from chariot_sim.pybullet_engine import PyBulletEngine
from chariot_sim.scenario import main

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'
DT = 0.03


def drive(engine: PyBulletEngine, seconds: float, v: float = 0.0, omega: float = 0.0
          ) -> list:  # noqa: ANN001
    return [engine.step(v, omega, DT) for _ in range(round(seconds / DT))]


@pytest.fixture(scope='module')
def engine():  # noqa: ANN201
    e = PyBulletEngine(load_config(CONFIG), 'free', wheel_mode=True)
    yield e
    e.close()


def test_wheel_mode_balances_standing_and_at_speed(engine: PyBulletEngine) -> None:
    assert engine.request_mode('wheel').accepted
    steps = drive(engine, 2.0)
    assert steps[-1].mode == 'wheel'
    assert engine.driver is not None and engine.driver.legs_tucked()
    feet = engine.sim.foot_positions()
    assert min(z for _, _, z in feet) > engine.config.robot.ground_z + 0.2   # well up
    standing = drive(engine, 5.0)
    assert max(abs(s.pitch) for s in standing) < math.radians(0.5)
    x0 = standing[0].x
    assert abs(standing[-1].x - x0) < 0.05
    law = engine.driver.law
    moving = drive(engine, 0.5 / law.accel_limit + 4.0, 0.5)
    assert max(abs(s.pitch) for s in moving) < math.radians(6.0)
    tail = moving[-30:]
    speed = (tail[-1].x - tail[0].x) / (DT * (len(tail) - 1))
    assert speed == pytest.approx(0.5, rel=0.05)
    assert all(s.mode == 'wheel' for s in moving)
    assert not any(s.body_contact for s in standing + moving)


def test_back_on_the_legs_the_gait_walks_on(engine: PyBulletEngine) -> None:
    drive(engine, 0.5 / engine.driver.law.accel_limit + 3.0)     # stop first
    assert engine.request_mode('leg_wheel').accepted
    steps = drive(engine, 2.0)
    assert steps[-1].mode == 'leg_wheel'
    assert all(engine.sim.foot_contacts())
    walk = drive(engine, 4.0, 0.2)
    assert walk[-1].x - walk[0].x > 0.4
    assert not any(s.body_contact for s in steps + walk)
    assert max(abs(s.pitch) for s in steps + walk) < math.radians(5.0)
    changes = [(r.source, r.target) for r in engine.transitions]
    assert changes == [('leg_wheel', 'to_wheel'), ('to_wheel', 'wheel'),
                       ('wheel', 'to_leg_wheel'), ('to_leg_wheel', 'leg_wheel')]
    assert all(r.duration <= 2.0 for r in engine.transitions if r.source.startswith('to_'))


def test_the_legs_counterweight_an_acceleration_of_1_mps2() -> None:
    """0 -> 1.5 m/s at the mode's 1 m/s^2 and back to rest: the legs shift, the body stays up."""
    e = PyBulletEngine(load_config(CONFIG), 'free', wheel_mode=True)
    try:
        assert e.request_mode('wheel').accepted
        drive(e, 2.0)
        driver = e.driver
        assert driver is not None and driver.phase.value == 'balance'
        law = driver.law
        assert law.accel_limit >= 1.0
        samples = []
        for v in (1.5, 0.0):
            for _ in range(round(3.0 / DT)):
                s = e.step(v, 0.0, DT)
                samples.append((s, driver.last.accel_ref, driver.com_shift()))
        at_limit = [(s, shift) for s, a, shift in samples if abs(a) >= 0.99 * law.accel_limit]
        assert len(at_limit) >= 20              # both ways, at the limit for a while
        # the legs carry the acceleration: without them 1 m/s^2 needs a 34 deg lean
        assert max(shift for _, shift in at_limit) > 0.03
        assert min(shift for _, shift in at_limit) < -0.03
        assert max(abs(s.pitch) for s, _, _ in samples) < math.radians(5.5)
        assert all(s.mode == 'wheel' and not s.body_contact for s, _, _ in samples)
        assert abs(samples[-1][0].pitch) < math.radians(2.0) and abs(samples[-1][2]) < 0.005
    finally:
        e.close()


def test_a_15_n_s_push_is_recovered_in_wheel_mode() -> None:
    """150 N x 0.1 s at the body, standing: peak <= 10 deg, balanced on its wheels again."""
    e = PyBulletEngine(load_config(CONFIG), 'free', wheel_mode=True)
    try:
        assert e.request_mode('wheel').accepted
        before = drive(e, 3.0)
        level = sum(s.pitch for s in before[-30:]) / 30
        e.sim.push((150.0, 0.0, 0.0), 0.1)
        after = drive(e, 4.0)
        assert max(abs(s.pitch - level) for s in after) < math.radians(10.0)
        assert all(s.mode == 'wheel' and not s.body_contact for s in after)
        # bench_wheel_mode measures within 2 deg after 2.5-2.8 s, within 1 deg after 3.6-3.9 s
        late = after[round(3.0 / DT):]
        assert max(abs(s.pitch - level) for s in late) < math.radians(2.0)
        assert e.driver is not None and e.driver.machine.fault is None
    finally:
        e.close()


def test_a_push_it_cannot_absorb_calls_the_kickstand() -> None:
    e = PyBulletEngine(load_config(CONFIG), 'free', wheel_mode=True)
    try:
        e.request_mode('wheel')
        drive(e, 2.0)
        e.sim.push((1000.0, 0.0, 0.0), 0.1)
        steps = drive(e, 2.0)
        assert e.driver is not None and e.driver.machine.fault is not None
        assert 'pitch' in e.driver.machine.fault
        assert steps[-1].mode == 'leg_wheel' and e.driver.phase.value == 'hold'
        assert not any(s.body_contact for s in steps)
        refused = e.request_mode('wheel')
        assert not refused.accepted and 'fault latched' in refused.reason
    finally:
        e.close()


def test_a_profile_mode_column(tmp_path: Path) -> None:
    path = tmp_path / 'modes.csv'
    path.write_text('t,v,omega,mode\n0,0,0,leg_wheel\n0.3,0,0,wheel\n3,0,0,leg_wheel\n',
                    encoding='utf-8')
    profile = CommandProfile.from_csv(path)
    assert profile.has_modes and profile.mode_at(1.0) == 'wheel'
    out = tmp_path / 'out'
    assert main(['--gait', 'free', '--profile', str(path), '--engine', 'pybullet',
                 '--duration', '5', '--config', str(CONFIG), '--out', str(out)]) == 0
    summary = json.loads((out / 'summary.json').read_text(encoding='utf-8'))
    assert set(summary['modes']) == {'leg_wheel', 'to_wheel', 'wheel', 'to_leg_wheel'}
    assert summary['falls'] == 0 and not summary['body_contact']
    assert [c['to'] for c in summary['transitions']] == ['to_wheel', 'wheel', 'to_leg_wheel',
                                                         'leg_wheel']
    assert summary['transitions'][0]['t'] == pytest.approx(0.33, abs=0.04)
    header = (out / 'trace.csv').read_text(encoding='utf-8').splitlines()[0].split(',')
    assert header[-4:] == ['mode', 'pitch', 'roll', 'body_contact']
    assert (out / 'modes.png').read_bytes()[:4] == b'\x89PNG'
    assert (out / 'robot_wheel.png').exists()


def test_a_mode_column_needs_the_pybullet_engine_and_known_modes(tmp_path: Path) -> None:
    path = tmp_path / 'modes.csv'
    path.write_text('t,v,omega,mode\n0,0,0,wheel\n', encoding='utf-8')
    assert main(['--gait', 'free', '--profile', str(path), '--config', str(CONFIG),
                 '--out', str(tmp_path / 'o')]) == 2
    path.write_text('t,v,omega,mode\n0,0,0,hover\n', encoding='utf-8')
    with pytest.raises(ProfileError, match='mode must be one of'):
        CommandProfile.from_csv(path)
    path.write_text('t,v,omega,mode\n0,0,0,leg_wheel\n1,3.0,0,wheel\n', encoding='utf-8')
    assert main(['--gait', 'free', '--profile', str(path), '--engine', 'pybullet',
                 '--config', str(CONFIG), '--out', str(tmp_path / 'o')]) == 2   # too fast


def test_the_sweep_family_modes_is_seeded_and_needs_pybullet(tmp_path: Path) -> None:
    from chariot_sim.sweep import main as sweep
    from chariot_sim.sweep_families import commands, mode_requests
    cycles = round(60.0 / DT)
    modes = mode_requests('modes', 3, 1, cycles, DT)
    assert modes == mode_requests('modes', 3, 1, cycles, DT)
    assert len(modes) == len(commands('modes', 3, 1, cycles, DT)) == cycles
    assert modes[0] == 'leg_wheel' and set(modes) == {'leg_wheel', 'wheel'}
    for (v, omega), mode in zip(commands('modes', 3, 1, cycles, DT), modes, strict=True):
        assert abs(v) <= (2.0 if mode == 'wheel' else 0.3)
        assert abs(omega) <= (1.5 if mode == 'wheel' else 0.4)
    assert mode_requests('piecewise', 3, 1, 10, DT) == [None] * 10
    assert sweep(['--gait', 'free', '--family', 'modes', '--runs', '1', '--config', str(CONFIG),
                  '--out', str(tmp_path)]) == 2


def test_a_wheel_request_while_walking_lifts_no_leg_and_the_feet_find_the_ground() -> None:
    """From the request on the gait runs at zero command; settle's feet search the ground."""
    config = load_config(CONFIG)
    e = PyBulletEngine(config, 'free', wheel_mode=True)
    try:
        drive(e, 2.0, 0.25)
        assert e.request_mode('wheel').accepted
        e.step(1.5, 0.5, DT)                   # the wheel-mode command, the request's cycle
        assert e.last_output is not None
        assert e.last_output.v == 0.0 and e.last_output.omega == 0.0
        assert e.mode == 'to_wheel'
        # settle: a support foot that does not touch goes down (at most settle_press)
        ground, deepest = config.robot.ground_z, config.modes.settle_press
        for _ in range(5):
            touching = e.sim.foot_contacts()
            e.step(1.5, 0.5, DT)
            if e.driver is None or e.driver.phase.value != 'settle':
                break
            for t, leg, down in zip(e.sim.targets(), e.last_output.legs, touching,
                                    strict=True):
                if leg.phase.value == 'support':
                    assert ground - deepest - 1e-9 <= t.z <= ground + 1e-9
                    if not down:
                        assert t.z < ground
        changes = []
        for _ in range(round(3.0 / DT)):
            e.step(1.5, 0.5, DT)
            changes = [(r.source, r.target) for r in e.transitions]
            if e.mode == 'wheel':
                break
        assert changes == [('leg_wheel', 'to_wheel'), ('to_wheel', 'wheel')]
        assert e.transitions[-1].duration <= 2.0
    finally:
        e.close()


def test_transitions_asked_while_moving_end_within_their_budgets() -> None:
    """
    Wheel asked mid-swing while walking, leg_wheel asked at 1 m/s: each within its budget.

    The budget (mode_report): 2.0 s from the request, plus the slowing the machine commands
    (the swinging feet placed, h_lift / v_down; the law's reference from 1 m/s to rest).
    """
    config = load_config(CONFIG)
    e = PyBulletEngine(config, 'free', wheel_mode=True)
    try:
        drive(e, 1.0, 0.25)
        for _ in range(100):          # ask while a foot is high in its swing
            if e.last_output is not None and any(
                    leg.phase.value == 'swing' and leg.z > 0.08 for leg in e.last_output.legs):
                break
            e.step(0.25, 0.0, DT)
        assert e.last_output is not None and e.last_output.swing_count > 0
        assert e.request_mode('wheel').accepted
        drive(e, 2.5, 0.8)
        assert e.mode == 'wheel'
        drive(e, 2.5, 1.0)
        assert e.driver is not None and e.driver.law.stepper.v_ref == pytest.approx(1.0, abs=0.05)
        assert e.request_mode('leg_wheel').accepted
        steps = drive(e, 8.0, 1.0)
        assert e.mode == 'leg_wheel'
        report = e.mode_report()
        done = [c for c in report['transitions'] if c['within_budget'] is not None]
        assert [c['from'] for c in done] == ['to_wheel', 'to_leg_wheel']
        wheel, legs = done
        place = config.swing.h_lift / config.swing.v_down
        assert wheel['slow_down_s'] == pytest.approx(place)
        assert wheel['budget_s'] == pytest.approx(2.0 + place)
        assert wheel['since_request_s'] <= 2.0      # placed at once: within the standstill time
        assert legs['speed_at_request_mps'] == pytest.approx(1.0, abs=0.05)
        assert legs['slow_down_floor_s'] == pytest.approx(1.0, abs=0.05)
        assert legs['slow_down_s'] >= legs['slow_down_floor_s']
        assert legs['budget_s'] == pytest.approx(2.0 + legs['slow_down_s'])
        assert list(wheel['phases_s']) == ['request', 'settle', 'unload', 'lift']
        assert wheel['phases_s']['settle'] <= place + 0.6 + 0.2    # placed; a foot's search
        assert list(legs['phases_s']) == ['request', 'slow', 'lower', 'share']
        assert wheel['max_tilt_deg'] < 5.0       # the transition targets, within each
        assert 0.0 <= wheel['tilt_at_request_deg'] <= wheel['max_tilt_deg'] + 1.0
        assert legs['max_tilt_deg'] < 5.5        # braking from 1 m/s at the acceleration limit
        for change in done:
            assert sum(change['phases_s'].values()) == pytest.approx(change['since_request_s'])
            assert change['body_contact'] is False
            assert 0.0 < change['max_leg_joint_speed_ratio'] <= 1.0
            assert change['within_budget'], change
            assert change['since_request_s'] <= change['budget_s']
        assert report['transitions_timed'] == 2 and report['transitions_late'] == 0
        assert not any(s.body_contact for s in steps)
        assert max(abs(s.pitch) for s in steps) < math.radians(5.0)
    finally:
        e.close()


def test_a_modes_sweep_row_times_each_requested_transition() -> None:
    from chariot_model.params_file import read_parameter_file
    from chariot_sim import sweep
    spec = sweep.RunSpec(gait='free', family='modes', index=0, seed=0, duration=12.0,
                         engine='pybullet', document=read_parameter_file(CONFIG))
    row = sweep.run_one(spec)
    assert row['transitions_timed'] == len(row['transition_times']) >= 1
    for entry in row['transition_times']:
        since, budget = entry['since_request_s'], entry['budget_s']
        assert entry['kind'] in ('to_wheel', 'to_leg_wheel') and 0.0 < since <= entry['t']
        assert entry['within_budget'] is (since <= budget) and budget >= 2.0
        assert budget == pytest.approx(2.0 + entry['slow_down_s'])
        assert sum(entry['phases_s'].values()) == pytest.approx(since)
        assert entry['body_contact'] is False and 0.0 <= entry['max_tilt_deg'] < 10.0
    assert row['transitions_late'] == sum(not entry['within_budget']
                                          for entry in row['transition_times'])
    assert row['transitions_over_floor'] == sum(
        entry['since_request_s'] > 2.0 + entry['slow_down_floor_s']
        for entry in row['transition_times'])
    assert row['max_to_wheel_since_request_s'] == max(
        entry['since_request_s'] for entry in row['transition_times']
        if entry['kind'] == 'to_wheel')


@pytest.mark.parametrize('speed, within', [(0.1, 1.5), (1.5, 2.0 + 1.5)])
def test_the_slow_phase_has_no_tail(speed: float, within: float) -> None:
    """
    leg_wheel asked at 0.1 and 1.5 m/s: ``slow`` brakes to rest in finite time, then lowers.

    Before the stop (``BalanceStep.step(stop=True)``) slow's reference decayed first order and
    the transition took 2.69 s of slowing from 0.1 m/s (4.69 s from 1.5 m/s) plus lower and
    share (0.6 s).  Now the whole transition is within ``within``: from 0.1 m/s the brake's
    ``2 sqrt(v / stop_jerk)`` = 0.52 s, the body's settling below ``stop_speed`` and the
    0.6 s of a transition from standstill; from 1.5 m/s 2.0 s plus the least any slowing
    takes (speed / acceleration limit).  Body tilt within wheel mode's bound for braking at
    its limit (5 deg), no body contact, every leg joint within its speed limit.
    """
    e = PyBulletEngine(load_config(CONFIG), 'free', wheel_mode=True)
    try:
        assert e.request_mode('wheel').accepted
        drive(e, 2.0)
        assert e.mode == 'wheel' and e.driver is not None
        drive(e, speed / e.driver.law.accel_limit + 3.0, speed)
        assert e.driver.law.stepper.v_ref == pytest.approx(speed, abs=0.01)
        assert e.request_mode('leg_wheel').accepted
        steps = drive(e, within + 1.0, speed)       # the command is the gait's again after
        assert e.mode == 'leg_wheel'
        legs = [c for c in e.mode_report()['transitions'] if c['from'] == 'to_leg_wheel']
        assert len(legs) == 1
        change = legs[0]
        print(f'to_leg_wheel from {speed} m/s: {change["since_request_s"]:.3f} s '
              f'(phases {change["phases_s"]}), budget {change["budget_s"]:.3f} s, tilt '
              f'{change["max_tilt_deg"]:.2f} deg, leg joint '
              f'{change["max_leg_joint_speed_ratio"]:.2f} of its limit')
        assert change['since_request_s'] < within
        assert change['phases_s']['slow'] < change['slow_down_s'] + 0.6
        assert change['within_budget']
        assert change['max_tilt_deg'] <= 5.0
        assert change['body_contact'] is False and not any(s.body_contact for s in steps)
        assert 0.0 < change['max_leg_joint_speed_ratio'] <= 1.0
    finally:
        e.close()
