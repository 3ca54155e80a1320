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

"""chariot-sweep: command families, run rows, aggregates, outputs, pool and Ray executors."""

from __future__ import annotations

import io
import json
import math
import os
from pathlib import Path
import sys

import pytest

from chariot_model.params_file import read_parameter_file
from chariot_sim import sweep
from chariot_sim.sweep_families import commands, FAMILIES

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'
DT = 0.03
TIMINGS = set(sweep.TIMING_KEYS)


def untimed(report: dict) -> dict:  # type: ignore[type-arg]
    """sweep.json without the wall-clock fields (the only ones that vary run to run)."""
    rows = [{k: v for k, v in row.items() if k not in TIMINGS} for row in report['rows']]
    agg = {g: {f: {k: v for k, v in a.items() if not k.startswith('step_')}
               for f, a in fams.items()} for g, fams in report['aggregate'].items()}
    return {'rows': rows, 'aggregate': agg}


@pytest.mark.parametrize('family', sorted(FAMILIES))
def test_families_are_seeded(family: str) -> None:
    """Same seed and index: the same commands; another index or seed: others (but saturation)."""
    a = commands(family, 3, 5, 400, DT)
    assert a == commands(family, 3, 5, 400, DT)
    assert len(a) == 400 and all(math.isfinite(v) and math.isfinite(w) for v, w in a)
    if family != 'saturation':
        assert a != commands(family, 3, 6, 400, DT)
        assert a != commands(family, 4, 5, 400, DT)


def test_family_shapes() -> None:
    """Joystick changes every cycle; piecewise goes beyond saturation; flips reverse."""
    stick = commands('joystick', 0, 0, 500, DT)
    assert all(a != b for a, b in zip(stick, stick[1:], strict=False))
    assert max(abs(v - w) for (v, _), (w, _) in zip(stick, stick[1:], strict=False)) < 0.06
    piece = [c for i in range(20) for c in commands('piecewise', 0, i, 1333, DT)]
    assert max(abs(v) for v, _ in piece) > 1.0 and max(abs(w) for _, w in piece) > 1.2
    flips = commands('spin_flip', 0, 0, 1333, DT)
    assert all(v == 0.0 for v, _ in flips) and {w > 0 for _, w in flips} == {True, False}
    rev = commands('reversal', 0, 0, 1333, DT)
    assert {v > 0 for v, _ in rev} == {True, False}
    assert commands('saturation', 0, 0, 3, DT) == [(2.0, 0.0)] * 3
    assert commands('saturation', 0, 1, 3, DT) == [(0.0, 3.0)] * 3


def spec(gait: str, family: str, index: int = 0, duration: float = 6.0) -> sweep.RunSpec:
    """One kinematic run of the shipped configuration."""
    return sweep.RunSpec(gait=gait, family=family, index=index, seed=1, duration=duration,
                         engine='kinematic', document=read_parameter_file(CONFIG))


def test_run_row() -> None:
    """A run row: no violations, finite output, tracking between 0 and 1, timings."""
    row = sweep.run_one(spec('free_va', 'saturation', 0, 20.0))
    assert row['cycles'] == round(20.0 / DT)
    assert row['group_violations'] == 0 and row['workspace_violations'] == 0
    assert row['finite_output'] and not row['halt_over_1s']
    assert row['cmd_distance_m'] == pytest.approx(2.0 * row['duration_s'])
    assert 0.15 < row['tracking_distance'] < 0.25          # ~0.4 m/s of a 2 m/s command
    assert row['travel_vs_restricted'] == pytest.approx(1.0)   # kinematic: exactly as told
    assert row['tracking_turn'] is None and row['turn_vs_restricted'] is None
    turn = sweep.run_one(spec('free_va', 'saturation', 1, 20.0))
    assert turn['turn_vs_restricted'] == pytest.approx(1.0)
    assert 0.1 < turn['tracking_turn'] < 0.2              # ~0.5 rad/s of a 3 rad/s command
    assert row['min_margin_m'] > 0.06
    assert row['step_p99_us'] >= row['step_p50_us'] > 0.0


def test_aggregate_counts() -> None:
    """The aggregate counts runs with halts and violations and sums tracking."""
    rows = [sweep.run_one(spec('free', 'reversal', i, 4.0)) for i in range(3)]
    rows[1] = dict(rows[1], halt_over_1s=True, longest_stall_s=2.5, group_violations=3)
    agg = sweep.aggregate(rows)['free']['reversal']
    assert agg['runs'] == 3 and agg['runs_halt_over_1s'] == 1
    assert agg['longest_stall_s'] == 2.5 and agg['runs_group_violations'] == 1
    assert agg['min_margin_m'] == min(r['min_margin_m'] for r in rows)
    assert agg['tracking_distance'] == pytest.approx(
        sum(r['distance_m'] for r in rows) / sum(r['cmd_distance_m'] for r in rows))


def run_main(tmp_path: Path, *extra: str) -> tuple[int, dict, str]:  # type: ignore[type-arg]
    """Run chariot-sweep on a small campaign; return code, sweep.json and stderr."""
    err = io.StringIO()
    code = sweep.main(['--gait', 'free,free_va', '--family', 'joystick,spin_flip',
                       '--runs', '2', '--duration', '3', '--seed', '7', '--config', str(CONFIG),
                       '--out', str(tmp_path), *extra], stderr=err)
    report = json.loads((tmp_path / 'sweep.json').read_text()) if code == 0 else {}
    return code, report, err.getvalue()


def test_cli_outputs_and_pool_equals_serial(tmp_path: Path) -> None:
    """sweep.json, the plots and the progress bar; a pool of 2 gives the serial result."""
    code, serial, err = run_main(tmp_path / 'serial', '--workers', '1')
    assert code == 0
    assert '8/8 runs' in err
    assert (tmp_path / 'serial' / 'stalls.png').stat().st_size > 0
    assert (tmp_path / 'serial' / 'tracking.png').stat().st_size > 0
    assert [(r['gait'], r['family'], r['index']) for r in serial['rows']] == [
        (g, f, i) for g in ('free', 'free_va') for f in ('joystick', 'spin_flip')
        for i in range(2)]
    assert set(serial['aggregate']) == {'free', 'free_va'}
    # rows.jsonl: each row as its run finished (here in plan order: one process)
    lines = (tmp_path / 'serial' / 'rows.jsonl').read_text(encoding='utf-8').splitlines()
    assert [json.loads(line) for line in lines] == serial['rows']
    code, pooled, _ = run_main(tmp_path / 'pool', '--workers', '2', '--no-plots')
    assert code == 0 and pooled['executor'] == 'pool'
    assert untimed(pooled) == untimed(serial)


def test_ray_local_cluster_equals_pool(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """--ray local: a small Ray cluster on this machine gives the pool's result."""
    pytest.importorskip('ray', reason='ray is in requirements-dev.txt (the [ray] extra)')
    monkeypatch.setenv('RAY_USAGE_STATS_ENABLED', '0')
    code, pooled, _ = run_main(tmp_path / 'pool', '--workers', '2', '--no-plots')
    assert code == 0
    code, rayed, err = run_main(tmp_path / 'ray', '--workers', '2', '--no-plots',
                                '--ray', 'local')
    assert code == 0, err
    assert rayed['executor'] == 'ray'
    assert untimed(rayed) == untimed(pooled)


def test_ray_usage_reporting_is_off_unless_the_user_says(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """--ray sets RAY_USAGE_STATS_ENABLED=0 before Ray is imported; a user's value is kept."""
    monkeypatch.setitem(sys.modules, 'ray', None)      # import ray fails: no cluster started
    monkeypatch.delenv('RAY_USAGE_STATS_ENABLED', raising=False)
    with pytest.raises(sweep.UsageError, match='needs Ray'):
        sweep.run_ray([], 'local', 1, lambda done: None)
    assert os.environ['RAY_USAGE_STATS_ENABLED'] == '0'
    monkeypatch.setenv('RAY_USAGE_STATS_ENABLED', '1')
    with pytest.raises(sweep.UsageError):
        sweep.run_ray([], 'local', 1, lambda done: None)
    assert os.environ['RAY_USAGE_STATS_ENABLED'] == '1'


@pytest.mark.parametrize('args, message', [
    (['--family', 'zigzag'], 'unknown family'),
    (['--gait', 'fast'], 'unknown gait'),
    (['--runs', '0'], 'must be > 0'),
    (['--duration', 'nan'], 'must be > 0'),
])
def test_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str],
                   message: str) -> None:
    """Bad arguments: one line on stderr, exit code 2."""
    base = {'--gait': 'free', '--family': 'joystick', '--runs': '1', '--duration': '1'}
    for key, value in zip(args[::2], args[1::2], strict=True):
        base[key] = value
    argv = [item for pair in base.items() for item in pair] + ['--out', str(tmp_path)]
    assert sweep.main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count('\n') == 1 and err.startswith('chariot-sweep: error:')


def test_bad_config(tmp_path: Path) -> None:
    """A configuration that does not load is a one-line error, exit code 2."""
    bad = tmp_path / 'bad.yaml'
    bad.write_text('gait: [1, 2\n', encoding='utf-8')
    err = io.StringIO()
    assert sweep.main(['--gait', 'free', '--family', 'joystick', '--runs', '1', '--config',
                       str(bad), '--out', str(tmp_path / 'o')], stderr=err) == 2
    assert err.getvalue().startswith('chariot-sweep: error: bad configuration')


def test_the_modes_aggregate_counts_late_transitions() -> None:
    """transitions_late: every requested transition over its budget, summed; printed."""
    base = sweep.run_one(spec('free', 'reversal', 0, 2.0))
    modes = {'falls': 0, 'transitions': 4, 'max_to_wheel_s': 0.9, 'max_to_leg_wheel_s': 2.5,
             'kickstand': None, 'refusals': 0, 'max_leg_joint_speed_ratio': 0.5}
    rows = [dict(base, family='modes', index=i, **modes, transitions_timed=2,
                 transitions_late=late, transitions_over_floor=late + 1,
                 max_to_wheel_since_request_s=wheel,
                 max_to_leg_wheel_since_request_s=2.6,
                 transition_times=[{'kind': 'to_wheel', 'max_tilt_deg': 1.0 + i,
                                    'max_leg_joint_speed_ratio': 0.5, 'body_contact': i == 1}])
            for i, (late, wheel) in enumerate([(0, 0.93), (1, 2.4), (0, 1.2)])]
    agg = sweep.aggregate(rows)['free']['modes']
    assert agg['transitions_timed'] == 6 and agg['transitions_late'] == 1
    assert agg['runs_late'] == 1 and agg['max_to_wheel_since_request_s'] == 2.4
    stream = io.StringIO()
    sweep.print_summary({'aggregate': {'free': {'modes': agg}}, 'wall_time_s': 1.0,
                         'executor': 'pool'}, Path('out'), stream)
    assert agg['transitions_over_floor'] == 4
    assert agg['max_to_wheel_tilt_deg'] == 3.0 and agg['max_to_leg_wheel_tilt_deg'] == 0.0
    assert agg['transitions_with_body_contact'] == 1
    assert 'transitions_late 1 of 6 requested (in 1 runs; over 2 s + speed / acceleration ' \
        'limit: 4)' in stream.getvalue()


def test_a_walking_halt_is_timed_by_the_rows_of_every_mode() -> None:
    """One halted walking cycle after 10 s of wheel mode is a 0.03 s halt, not 10 s."""
    from chariot_sim import metrics
    from chariot_sim.trace import TraceRow
    rows = [TraceRow(t=k * DT, cmd_v=1.0, cmd_omega=0.0, v=1.0 if mode == 'wheel' else 0.0,
                     omega=0.0, x=0.0, y=0.0, yaw=0.0, legs=(), stability_margin=0.1,
                     swing_count=0, mode=mode)
            for k, mode in enumerate(['leg_wheel'] * 2 + ['wheel'] * 333 + ['leg_wheel'], 1)]
    walking = lambda row: row.mode == 'leg_wheel'    # noqa: E731
    assert metrics.longest_halt(rows, counts=walking) == pytest.approx(2 * DT)
    assert metrics.longest_halt([r for r in rows if walking(r)]) > 9.0    # what it was
