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


"""Tests of the chariot-scenario runner: metrics, bad input, and an end-to-end run."""

import csv
import json
import math
from pathlib import Path
from typing import Any

import pytest

from chariot_sim import metrics
from chariot_sim.scenario import main
from chariot_sim.trace import LegSample, trace_header, TraceRow

REPO = Path(__file__).resolve().parent.parent
CONFIG = REPO / 'config' / 'chariot3.yaml'
LEGS = ('fl', 'fr', 'hl', 'hr')
SUMMARY_KEYS = ('gait', 'profile', 'duration_s', 'cycles', 'mean_v', 'mean_abs_omega',
                'min_stability_margin_m', 'max_swing_legs', 'group_violations',
                'workspace_violations', 'halted', 'wall_time_s')


def row(t: float, v: float, cmd_v: float = 0.2, omega: float = 0.0, cmd_omega: float = 0.0,
        phases: tuple[str, ...] = ('support',) * 4, x: float = 0.5) -> TraceRow:
    """Build a synthetic trace row."""
    legs = tuple(LegSample(name, phase, x, 0.5, 0.0 if phase == 'support' else 0.1, 0.5)
                 for name, phase in zip(LEGS, phases, strict=True))
    swing = sum(1 for phase in phases if phase != 'support')
    return TraceRow(t=t, cmd_v=cmd_v, cmd_omega=cmd_omega, v=v, omega=omega, x=0.0, y=0.0,
                    yaw=0.0, legs=legs, stability_margin=0.1 - 0.01 * swing,
                    swing_count=swing)


def series(speeds: list[float], dt: float = 0.1, **kwargs: Any) -> list[TraceRow]:
    """Rows at t = k * dt with the given restricted straight speeds."""
    return [row((k + 1) * dt, v, **kwargs) for k, v in enumerate(speeds)]


# --- metrics on synthetic rows ---------------------------------------------------------------

def test_halted_true_for_long_stop() -> None:
    """1.5 s below 1% of a nonzero command is a halt."""
    rows = series([0.2] * 5 + [0.001] * 15 + [0.2] * 5)
    assert metrics.longest_halt(rows) == pytest.approx(1.5)
    assert metrics.halted(rows)


def test_halted_false_for_short_or_partial_stops() -> None:
    """Two 0.8 s stops, a slow-but-moving robot, or a zero command are not halts."""
    assert not metrics.halted(series([0.001] * 8 + [0.2] + [0.001] * 8))
    assert not metrics.halted(series([0.003] * 30))             # 1.5% of the command
    assert not metrics.halted(series([0.0] * 30, cmd_v=0.0))    # standing by command


def test_halted_turn_in_place() -> None:
    """An in-place turn command halts when the yaw rate is restricted to nearly zero."""
    rows = series([0.0] * 12, cmd_v=0.0, cmd_omega=0.2, omega=0.0)
    assert metrics.halted(rows)
    rows = series([0.0] * 12, cmd_v=0.0, cmd_omega=0.2, omega=0.1)
    assert not metrics.halted(rows)


def test_group_violation_counting() -> None:
    """Only cycles with two legs of one group off the ground count."""
    groups = (('fl', 'fr'), ('hl', 'hr'))
    rows = [row(0.03, 0.2, phases=('swing', 'support', 'lift', 'support')),   # ok: one each
            row(0.06, 0.2, phases=('swing', 'place', 'support', 'support')),  # front twice
            row(0.09, 0.2, phases=('support', 'support', 'lift', 'swing')),   # hind twice
            row(0.12, 0.2)]
    assert metrics.group_violations(rows, groups) == 2
    assert metrics.group_violations(rows, (LEGS,)) == 3
    assert metrics.max_swing_legs(rows) == 2


def test_workspace_violations_only_count_support_feet() -> None:
    """A swinging foot outside the workspace is fine, a supporting one is not."""
    rows = [row(0.03, 0.2, x=0.5),
            row(0.06, 0.2, x=5.0),
            row(0.09, 0.2, x=5.0, phases=('swing', 'swing', 'swing', 'swing'))]
    assert metrics.workspace_violations(rows, lambda leg, x, y: x < 1.0) == 1


def test_mean_v_is_time_weighted() -> None:
    """Uneven steps are weighted by their length; windows select by step midpoint."""
    rows = [row(1.0, 0.1), row(1.5, 0.4), row(4.0, 0.2)]
    # (0.1 * 1.0 + 0.4 * 0.5 + 0.2 * 2.5) / 4.0
    assert metrics.mean_v(rows) == pytest.approx(0.2)
    assert metrics.mean_v(rows, 1.0, 4.0) == pytest.approx((0.4 * 0.5 + 0.2 * 2.5) / 3.0)
    assert math.isnan(metrics.mean_v(rows, 10.0, 20.0))
    turning = [row(0.5, 0.0, omega=-0.2), row(1.0, 0.0, omega=0.1)]
    assert metrics.mean_abs_omega(turning) == pytest.approx(0.15)


def test_restricted_fraction() -> None:
    """Cycles below the command count as restricted; uncommanded cycles are left out."""
    rows = series([0.2, 0.1, 0.2, 0.0], cmd_v=0.2) + [row(0.5, 0.0, cmd_v=0.0)]
    assert metrics.restricted_fraction(rows) == pytest.approx(0.5)


def test_min_stability_margin() -> None:
    """The smallest margin of the run."""
    rows = [row(0.03, 0.2), row(0.06, 0.2, phases=('swing', 'support', 'lift', 'support'))]
    assert metrics.min_stability_margin(rows) == pytest.approx(0.08)


# --- bad input -------------------------------------------------------------------------------

def run_bad(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Run main(argv), expect exit code 2, return the single stderr line."""
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith('chariot-scenario: error: ')
    assert 'Traceback' not in captured.err
    return lines[0]


def test_bad_inputs(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """Every kind of bad input gives a one-line error naming the problem and exit code 2."""
    out = str(tmp_path / 'out')
    base = ['--gait', 'free', '--out', out, '--config', str(CONFIG)]
    bad_csv = tmp_path / 'bad.csv'
    bad_csv.write_text('t,v,omega\n0,0.1,0\n0,0.2,0\n', encoding='utf-8')
    header_csv = tmp_path / 'header.csv'
    header_csv.write_text('time,speed\n0,0.1\n', encoding='utf-8')
    bad_yaml = tmp_path / 'bad.yaml'
    bad_yaml.write_text('gait: [unclosed\n  - x: {\n', encoding='utf-8')
    wrong_yaml = tmp_path / 'wrong.yaml'
    wrong_yaml.write_text(CONFIG.read_text(encoding='utf-8').replace('v_r: 0.5', 'v_r: -1'),
                          encoding='utf-8')
    cases = [
        (base + ['--profile', str(tmp_path / 'missing.csv')], 'missing.csv'),
        (base + ['--profile', str(bad_csv)], 'strictly increasing'),
        (base + ['--profile', str(header_csv)], 'header'),
        (base + ['--profile', 'paper-fig8'], 'unknown profile'),
        (base + ['--profile', 'paper-fig7', '--duration', '-3'], '--duration'),
        (base + ['--profile', 'paper-fig7', '--duration', 'nan'], '--duration'),
        (base + ['--profile', 'paper-fig7', '--duration', 'inf'], '--duration'),
        (base + ['--profile', 'paper-fig7', '--dt', '0'], '--dt'),
        (base + ['--profile', 'paper-fig7', '--dt', 'abc'], '--dt'),
        (base + ['--profile', 'paper-fig7', '--dt', '30'], '--dt'),
        (base + ['--profile', 'paper-fig7', '--engine', 'bogus'], '--engine'),
        (['--gait', 'trot', '--profile', 'paper-fig7', '--out', out], '--gait'),
        (['--gait', 'free', '--profile', 'paper-fig7'], '--out'),
        (['--gait', 'free', '--profile', 'paper-fig7', '--out', out,
          '--config', str(tmp_path / 'none.yaml')], 'none.yaml'),
        (['--gait', 'free', '--profile', 'paper-fig7', '--out', out,
          '--config', str(bad_yaml)], 'YAML'),
        (['--gait', 'free', '--profile', 'paper-fig7', '--out', out,
          '--config', str(wrong_yaml)], 'v_r'),
    ]
    for argv, needle in cases:
        line = run_bad(capsys, argv)
        assert needle in line, (argv, line)
    assert not (tmp_path / 'out' / 'summary.json').exists()


def test_module_entry_point_bad_input(tmp_path: Path) -> None:
    """``python -m chariot_sim.scenario`` exits 2 with one line and no traceback."""
    import os
    import subprocess
    import sys
    env = dict(os.environ, PYTHONPATH=str(REPO))
    result = subprocess.run(
        [sys.executable, '-m', 'chariot_sim.scenario', '--gait', 'free', '--profile',
         str(tmp_path / 'missing.csv'), '--out', str(tmp_path / 'out')],
        capture_output=True, text=True, env=env, timeout=60, check=False)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert 'Traceback' not in result.stderr


# --- end to end (needs the real chariot_gait.gait) -------------------------------------------

@pytest.fixture(scope='module')
def fig7_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Run the free gait on paper-fig7 once; return the output directory."""
    out = tmp_path_factory.mktemp('fig7') / 'out'
    assert main(['--gait', 'free', '--profile', 'paper-fig7', '--config', str(CONFIG),
                 '--out', str(out)]) == 0
    return out


def test_end_to_end_files(fig7_run: Path) -> None:
    """All outputs are written; the PNGs are real PNG files."""
    for name in ('summary.json', 'trace.csv', 'velocity.png', 'foot_positions.png',
                 'cog_trace.png'):
        assert (fig7_run / name).is_file(), name
    for name in ('velocity.png', 'foot_positions.png', 'cog_trace.png'):
        assert (fig7_run / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_end_to_end_trace(fig7_run: Path) -> None:
    """trace.csv has the contract's header and one row per cycle at t = k * dt."""
    expected = ['t', 'cmd_v', 'cmd_omega', 'v', 'omega', 'x', 'y', 'yaw']
    for leg in LEGS:
        expected += [f'{leg}_phase', f'{leg}_x', f'{leg}_y', f'{leg}_z', f'{leg}_lnorm']
    expected += ['mode', 'pitch', 'roll', 'body_contact']
    assert trace_header(LEGS) == expected
    with (fig7_run / 'trace.csv').open(newline='', encoding='utf-8') as stream:
        rows = list(csv.reader(stream))
    assert rows[0] == expected
    body = rows[1:]
    assert len(body) == round(20.0 / 0.03)
    assert float(body[0][0]) == pytest.approx(0.03)
    assert float(body[-1][0]) == pytest.approx(len(body) * 0.03)
    phases = {cell for r in body for cell in r[8:-4:5]}
    assert {r[-4] for r in body} == {'leg_wheel'} and {r[-1] for r in body} == {'0'}
    assert phases <= {'support', 'lift', 'swing', 'place'}
    assert 'support' in phases and len(phases) > 1
    for r in body:
        for i in range(len(LEGS)):
            phase, z = r[8 + 5 * i], float(r[11 + 5 * i])
            if phase == 'support':
                assert z == pytest.approx(0.0, abs=1e-9)
    assert float(body[0][1]) == 0.25 and float(body[-1][1]) == 0.10


def test_end_to_end_summary(fig7_run: Path) -> None:
    """summary.json has the contract's keys and sane values."""
    summary = json.loads((fig7_run / 'summary.json').read_text(encoding='utf-8'))
    for key in SUMMARY_KEYS:
        assert key in summary, key
    assert summary['gait'] == 'free'
    assert summary['profile'] == 'paper-fig7'
    assert summary['duration_s'] == 20.0
    assert summary['cycles'] == round(summary['duration_s'] / summary['dt'])
    assert summary['engine'] == 'kinematic'
    assert 0.0 < summary['mean_v'] <= 0.25 * (1 + 1e-9)
    assert 0.0 < summary['mean_abs_omega'] <= math.radians(10.0) * (1 + 1e-9)
    assert summary['min_stability_margin_m'] > 0.0
    assert 1 <= summary['max_swing_legs'] <= 2
    assert summary['group_violations'] == 0
    assert summary['workspace_violations'] == 0
    assert isinstance(summary['halted'], bool)
    assert summary['wall_time_s'] >= 0.0
    assert 0.0 <= summary['restricted_fraction'] <= 1.0


def test_end_to_end_csv_profile_and_dt(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    """A CSV profile with --duration and --dt runs round(duration / dt) cycles (creep)."""
    path = tmp_path / 'p.csv'
    path.write_text('t,v,omega\n0,0.15,0\n1.5,0,0.1\n', encoding='utf-8')
    out = tmp_path / 'out'
    assert main(['--gait', 'creep', '--profile', str(path), '--duration', '3', '--dt', '0.06',
                 '--config', str(CONFIG), '--out', str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    summary = json.loads((out / 'summary.json').read_text(encoding='utf-8'))
    assert summary['cycles'] == 50
    assert summary['gait'] == 'creep'
    assert summary['group_violations'] == 0
    assert len(summary['windows']) == 2


@pytest.mark.parametrize(('rows', 'needle'), [
    ('0,1e308,0\n', "v 1e+308 m/s beyond the gait node's max_linear_speed 1"),
    ('0,0.2,0\n5,-50,0\n', "segment 1 (t = 5 s): v -50 m/s beyond the gait node's "
     'max_linear_speed 1'),
    ('0,0.2,3\n', "omega 3 rad/s beyond the gait node's max_angular_speed 1"),
])
def test_csv_beyond_the_command_limits_rejected(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path, rows: str, needle: str) -> None:
    """A command the gait node would clamp is refused, naming the segment and the limit."""
    path = tmp_path / 'p.csv'
    path.write_text('t,v,omega\n' + rows, encoding='utf-8')
    line = run_bad(capsys, ['--gait', 'free', '--profile', str(path), '--out',
                            str(tmp_path / 'out')])
    assert needle in line and 'rejected, not clamped' in line, line


def test_non_utf8_or_duplicated_config_one_line(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    text = CONFIG.read_text(encoding='utf-8')
    latin = tmp_path / 'latin.yaml'
    latin.write_bytes(text.replace('# Chariot 3', '# Chariot 3 caf\u00e9', 1).encode('latin-1'))
    dup = tmp_path / 'dup.yaml'
    dup.write_text(text.replace('    gait_period: 0.03', '    gait_period: 0.03\n'
                                '    gait_period: 0.05', 1), encoding='utf-8')
    for path, needle in ((latin, 'is not UTF-8'), (dup, "'gait_period' given twice")):
        line = run_bad(capsys, ['--gait', 'free', '--profile', 'paper-fig7', '--config',
                                str(path), '--out', str(tmp_path / 'out')])
        assert needle in line, line


def test_failed_run_leaves_no_stale_outputs(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """A run that fails while writing removes the previous run's files: never a mix."""
    out = tmp_path / 'out'
    args = ['--gait', 'free', '--profile', 'paper-fig7', '--duration', '1', '--config',
            str(CONFIG), '--out', str(out)]
    assert main(args) == 0
    assert (out / 'summary.json').exists() and (out / 'trace.csv').exists()
    from chariot_sim import scenario

    def broken(*_: Any) -> None:
        raise OSError(28, 'No space left on device')
    monkeypatch.setattr(scenario, 'write_trace', broken)
    assert main(args) == 2
    assert sorted(p.name for p in out.iterdir()) == []
