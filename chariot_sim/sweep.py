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
``chariot-sweep``: robustness and performance campaigns over many random commands.

Usage::

    chariot-sweep --gait NAME[,NAME...] --family FAMILY[,FAMILY...] --runs N --duration S
                  [--engine {kinematic,pybullet}] [--seed K] [--config PATH.yaml] --out DIR
                  [--workers W] [--ray ADDRESS|local]

Every (gait, family, run index) is one run of ``duration`` seconds under the commands of
:mod:`chariot_sim.sweep_families` (seeded by ``seed``, family and index only: both gaits see
the same commands).  Runs go to a local process pool of ``workers`` processes (default: the
CPU count; 1 runs in this process), or with ``--ray ADDRESS`` to a running Ray cluster
(``--ray local`` starts one on this machine, without the dashboard; the nodes of a cluster need
the same ``chariot`` installed, the parsed parameter file travels with every run).  Results are
sorted by run, so ``sweep.json`` is the same for the same seed whichever way the runs went,
except the wall-clock fields ``wall_time_s``, ``executor`` and the gait step times
(``step_p50_us``, ``step_p99_us``, ``step_p99_max_us``: timings of this machine).

Writes into ``DIR``: ``sweep.json`` (``rows``: one per run; ``aggregate``: per gait and family:
runs with a halt over 1 s, the longest stall, runs with group or workspace violations, the
minimum stability margin, tracking = distance and turn achieved / commanded, gait step time
p50 / p99; for the ``modes`` family also falls, kickstands, transitions, the longest of each
kind, and each requested transition against its budget (docs/wheel-mode.md, "Each
transition's time"): ``transitions_timed``, ``transitions_late``, ``runs_late``, the longest
from the request of each kind, and per row ``transition_times``, one mapping per requested
transition: ``kind``, ``to`` and summary.json's :data:`TRANSITION_KEYS`),
``stalls.png`` (histogram of every run's longest stall) and ``tracking.png``;
``rows.jsonl`` gets each run's row as it finishes (a campaign cut short keeps its runs).
Bad input gives ``chariot-sweep: error: ...`` on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable, Mapping, Sequence
import concurrent.futures
from dataclasses import dataclass
import json
import math
import os
from pathlib import Path
import statistics
import sys
import time
from typing import Any, NoReturn, TextIO

from chariot_gait.config import config_from_document, GAIT_TYPES
from chariot_gait.gait import FreeGait, GaitOutput
from chariot_model.modes import TRANSITION_MODES, TRANSITION_TIME
from chariot_model.odometry import Pose2D
from chariot_model.params_file import read_parameter_file
from chariot_model.resources import default_config_path
from chariot_model.validation import ConfigError
from chariot_sim import metrics
from chariot_sim.engine import Engine, KinematicEngine
from chariot_sim.engines import ENGINES
from chariot_sim.scenario import record
from chariot_sim.sweep_families import commands, FAMILIES, MODE_FAMILIES, mode_requests

PROG = 'chariot-sweep'
WORKSPACE_TOLERANCE = {'kinematic': 0.002, 'pybullet': 0.01}   # [m]
MIN_TRACKED = 0.05       # [m], [rad] commanded distance / turn below this: no tracking ratio
PROGRESS_PERIOD = 0.5    # [s] wall time between progress-bar updates
BAR_WIDTH = 30


class UsageError(Exception):
    """Bad command-line input; reported as one line with exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """Print ``chariot-sweep: error: message`` and exit with code 2."""
        self.exit(2, f'{self.prog}: error: {message}\n')


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign; everything a worker needs (the parsed parameter file too)."""

    gait: str
    family: str
    index: int
    seed: int
    duration: float          # [s]
    engine: str
    document: Mapping[str, Any]


class TimedGait:
    """A gait whose every ``step`` is timed with ``time.perf_counter`` [s]."""

    def __init__(self, gait: FreeGait) -> None:
        """Wrap ``gait``."""
        self._gait = gait
        self.samples: list[float] = []

    def step(self, v: float, omega: float, dt: float) -> GaitOutput:
        """Step the wrapped gait and record how long it took."""
        start = time.perf_counter()
        out = self._gait.step(v, omega, dt)
        self.samples.append(time.perf_counter() - start)
        return out

    def land_swings(self) -> int:
        """Place the wrapped gait's swinging feet at once (the mode switch's settle)."""
        return self._gait.land_swings()


def _engine(spec: RunSpec, timed: Callable[[FreeGait], TimedGait]) -> tuple[Engine, TimedGait]:
    config = config_from_document(spec.document)
    if spec.engine == 'kinematic':
        gait = timed(FreeGait(config.robot, config.swing, config.gait(spec.gait)))
        return KinematicEngine(gait, Pose2D(0.0, 0.0, 0.0)), gait
    options = {'wheel_mode': True} if spec.family in MODE_FAMILIES else {}
    engine = ENGINES[spec.engine](config, spec.gait, **options)
    gait = timed(engine.gait)    # type: ignore[attr-defined]
    engine.gait = gait           # type: ignore[attr-defined]
    return engine, gait


def quantile(samples: Sequence[float], q: float) -> float:
    """Return the nearest-rank ``q`` quantile of ``samples``; NaN when empty."""
    if not samples:
        return math.nan
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))]


def _ratio(achieved: float, commanded: float) -> float | None:
    return achieved / commanded if commanded >= MIN_TRACKED else None


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run one campaign run; return its row of ``sweep.json``."""
    config = config_from_document(spec.document)
    params = config.gait(spec.gait)
    dt = params.period
    cycles = max(1, round(spec.duration / dt))
    engine, gait = _engine(spec, TimedGait)
    tolerance = WORKSPACE_TOLERANCE.get(spec.engine, WORKSPACE_TOLERANCE['kinematic'])
    rows = []
    distance = cmd_distance = turn = cmd_turn = restricted_distance = restricted_turn = 0.0
    prev = (0.0, 0.0, 0.0)
    finite = True
    requests = mode_requests(spec.family, spec.seed, spec.index, cycles, dt)
    asked = pending = None
    falls, before = 0, False
    try:
        for k, (cmd_v, cmd_omega) in enumerate(commands(spec.family, spec.seed, spec.index,
                                                        cycles, dt), start=1):
            mode = requests[k - 1]
            if mode is not None and mode != asked:
                asked = pending = mode
            if pending is not None:     # asked again while a transition is under way
                decision = engine.request_mode(pending)   # type: ignore[attr-defined]
                if decision.accepted or not decision.reason.startswith('busy'):
                    pending = None
            step = engine.step(cmd_v, cmd_omega, dt)
            falls += step.body_contact and not before
            before = step.body_contact
            out = step.gait
            finite = finite and math.isfinite(out.v) and math.isfinite(out.omega)
            rows.append(record(k * dt, cmd_v, cmd_omega, step))
            distance += math.hypot(step.x - prev[0], step.y - prev[1])
            turn += abs(math.remainder(step.yaw - prev[2], 2.0 * math.pi))
            prev = (step.x, step.y, step.yaw)
            cmd_distance += abs(cmd_v) * dt
            cmd_turn += abs(cmd_omega) * dt
            restricted_distance += abs(out.v) * dt
            restricted_turn += abs(out.omega) * dt
        extra = {'body_contact': bool(getattr(engine, 'body_touched', False)),
                 'max_tilt_rad': float(getattr(engine, 'max_tilt', 0.0))}
        if spec.family in MODE_FAMILIES:
            extra.update(_mode_row(engine, falls))
    finally:
        close = getattr(engine, 'close', None)
        if close is not None:
            close()
    robot = config.robot
    # the gait's figures: walking (a halt's length from the rows of every mode, timed right)
    longest = metrics.longest_halt(rows, counts=lambda row: row.mode == 'leg_wheel')
    rows = [row for row in rows if row.mode == 'leg_wheel']
    return {
        'gait': spec.gait, 'family': spec.family, 'index': spec.index, 'seed': spec.seed,
        'engine': spec.engine, 'duration_s': cycles * dt, 'cycles': cycles,
        'longest_stall_s': round(longest, 9),
        'halt_over_1s': longest > metrics.HALT_MIN_TIME,
        'group_violations': metrics.group_violations(rows, params.groups),
        'workspace_violations': metrics.workspace_violations(
            rows, lambda leg, x, y: robot.leg(leg).workspace.contains(x, y, tolerance)),
        'min_margin_m': metrics.min_stability_margin(rows),
        'finite_output': finite,
        'distance_m': distance, 'cmd_distance_m': cmd_distance,
        'restricted_distance_m': restricted_distance,
        'turn_rad': turn, 'cmd_turn_rad': cmd_turn, 'restricted_turn_rad': restricted_turn,
        'tracking_distance': _ratio(distance, cmd_distance),
        'tracking_turn': _ratio(turn, cmd_turn),
        'travel_vs_restricted': _ratio(distance, restricted_distance),
        'turn_vs_restricted': _ratio(turn, restricted_turn),
        'step_p50_us': quantile(gait.samples, 0.5) * 1e6,
        'step_p99_us': quantile(gait.samples, 0.99) * 1e6,
        **extra,
    }


# a requested transition's keys in a row's ``transition_times`` (as in summary.json)
TRANSITION_KEYS = ('t', 'speed_at_request_mps', 'since_request_s', 'slow_down_s',
                   'slow_down_floor_s', 'budget_s', 'within_budget', 'phases_s',
                   'tilt_at_request_deg', 'max_tilt_deg', 'max_leg_joint_speed_ratio',
                   'body_contact')


def _mode_row(engine: Any, falls: int) -> dict[str, Any]:
    """Return the mode figures of a run: falls, transitions, their longest durations."""
    report = engine.mode_report()
    durations: dict[str, float] = {}
    times: list[dict[str, Any]] = []      # every requested transition (TRANSITION_KEYS)
    for change in report['transitions']:
        key = f'max_{change["from"]}_s'
        durations[key] = max(durations.get(key, 0.0), change['duration_s'])
        if change['within_budget'] is not None:
            times.append({'kind': change['from'], 'to': change['to'],
                          **{k: change[k] for k in TRANSITION_KEYS}})
            key = f'max_{change["from"]}_since_request_s'
            durations[key] = max(durations.get(key, 0.0), change['since_request_s'])
    return {'falls': falls, 'transitions': len(report['transitions']),
            'max_to_wheel_s': durations.get('max_to_wheel_s'),
            'max_to_leg_wheel_s': durations.get('max_to_leg_wheel_s'),
            'kickstand': report['kickstand'], 'refusals': len(report['refusals']),
            'max_leg_joint_speed_ratio': report['max_leg_joint_speed_ratio'],
            'transitions_timed': report['transitions_timed'],
            'transitions_late': report['transitions_late'],
            # over 2.0 s plus the least slowing (speed / acceleration limit): the waste
            'transitions_over_floor': sum(
                entry['since_request_s'] > TRANSITION_TIME + entry['slow_down_floor_s'] + 1e-9
                for entry in times),
            'max_to_wheel_since_request_s': durations.get('max_to_wheel_since_request_s'),
            'max_to_leg_wheel_since_request_s':
                durations.get('max_to_leg_wheel_since_request_s'),
            'transition_times': times}


TIMING_KEYS = ('step_p50_us', 'step_p99_us')


def aggregate(rows: Iterable[Mapping[str, Any]]) -> dict[str, dict[str, dict[str, Any]]]:
    """Per gait and family: the campaign figures of the module docstring."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row['gait'], row['family']), []).append(row)
    result: dict[str, dict[str, dict[str, Any]]] = {}
    for (gait, family), members in sorted(groups.items()):
        def total(key: str, members: list[Mapping[str, Any]] = members) -> float:
            return sum(float(r[key]) for r in members)
        cmd_d, cmd_t = total('cmd_distance_m'), total('cmd_turn_rad')
        result.setdefault(gait, {})[family] = {
            'runs': len(members),
            'runs_halt_over_1s': sum(bool(r['halt_over_1s']) for r in members),
            'longest_stall_s': max(r['longest_stall_s'] for r in members),
            'runs_group_violations': sum(r['group_violations'] > 0 for r in members),
            'runs_workspace_violations': sum(r['workspace_violations'] > 0 for r in members),
            'runs_nonfinite': sum(not r['finite_output'] for r in members),
            'runs_body_contact': sum(bool(r['body_contact']) for r in members),
            'min_margin_m': min(r['min_margin_m'] for r in members),
            'tracking_distance': total('distance_m') / cmd_d if cmd_d > 0.0 else None,
            'tracking_turn': total('turn_rad') / cmd_t if cmd_t > 0.0 else None,
            'step_p50_us': statistics.median(r['step_p50_us'] for r in members),
            'step_p99_us': statistics.median(r['step_p99_us'] for r in members),
            'step_p99_max_us': max(r['step_p99_us'] for r in members),
        }
        if family in MODE_FAMILIES:
            result[gait][family].update({
                'falls': sum(r['falls'] for r in members),
                'runs_kickstand': sum(r['kickstand'] is not None for r in members),
                'transitions': sum(r['transitions'] for r in members),
                'max_to_wheel_s': max((r['max_to_wheel_s'] or 0.0) for r in members),
                'max_to_leg_wheel_s': max((r['max_to_leg_wheel_s'] or 0.0) for r in members),
                'max_leg_joint_speed_ratio': max(r['max_leg_joint_speed_ratio']
                                                 for r in members),
                'transitions_timed': sum(r['transitions_timed'] for r in members),
                'transitions_late': sum(r['transitions_late'] for r in members),
                'transitions_over_floor': sum(r['transitions_over_floor'] for r in members),
                'runs_late': sum(r['transitions_late'] > 0 for r in members),
                'max_to_wheel_since_request_s': max(
                    (r['max_to_wheel_since_request_s'] or 0.0) for r in members),
                'max_to_leg_wheel_since_request_s': max(
                    (r['max_to_leg_wheel_since_request_s'] or 0.0) for r in members),
                # within the requested transitions (request to mode), per kind
                **{f'max_{kind}_tilt_deg': max(
                    (e['max_tilt_deg'] for r in members for e in r['transition_times']
                     if e['kind'] == kind), default=0.0) for kind in TRANSITION_MODES},
                'max_transition_leg_joint_speed_ratio': max(
                    (e['max_leg_joint_speed_ratio'] for r in members
                     for e in r['transition_times']), default=0.0),
                'transitions_with_body_contact': sum(
                    bool(e['body_contact']) for r in members for e in r['transition_times']),
            })
    return result


class ProgressBar:
    """A one-line progress bar of finished runs on ``stream``."""

    def __init__(self, total: int, stream: TextIO) -> None:
        """Track ``total`` runs."""
        self._total = max(total, 1)
        self._stream = stream
        self._start = time.perf_counter()
        self._last = -math.inf

    def update(self, done: int) -> None:
        """Show ``done`` finished runs (at most every PROGRESS_PERIOD, and at the end)."""
        now = time.perf_counter()
        if done < self._total and now - self._last < PROGRESS_PERIOD:
            return
        self._last = now
        filled = BAR_WIDTH * done // self._total
        self._stream.write(f'\r{PROG}: [{"#" * filled}{"." * (BAR_WIDTH - filled)}] '
                           f'{done}/{self._total} runs, {now - self._start:.0f} s')
        if done >= self._total:
            self._stream.write('\n')
        self._stream.flush()


RowSink = Callable[[dict[str, Any]], None]


def run_pool(specs: Sequence[RunSpec], workers: int, progress: Callable[[int], None],
             on_row: RowSink | None = None) -> list[dict[str, Any]]:
    """
    Run ``specs`` in a local process pool (``workers`` == 1: in this process).

    ``on_row`` gets each row as its run finishes (``rows.jsonl``).
    """
    rows = []

    def done(row: dict[str, Any]) -> None:
        rows.append(row)
        if on_row is not None:
            on_row(row)
        progress(len(rows))

    if workers == 1:
        for spec in specs:
            done(run_one(spec))
        return rows
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_one, spec) for spec in specs]
        for future in concurrent.futures.as_completed(futures):
            done(future.result())
    return rows


def run_ray(specs: Sequence[RunSpec], address: str, workers: int,
            progress: Callable[[int], None], on_row: RowSink | None = None
            ) -> list[dict[str, Any]]:
    """Run ``specs`` on a Ray cluster at ``address`` (``local``: start one here)."""
    # Ray reports usage to its makers unless told not to; a user's own setting is kept
    os.environ.setdefault('RAY_USAGE_STATS_ENABLED', '0')
    try:
        import ray
    except ImportError:
        raise UsageError('--ray needs Ray: pip install "chariot[ray]"') from None
    if address == 'local':
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
    else:
        ray.init(address=address, log_to_driver=False, configure_logging=False)
    try:
        remote = ray.remote(run_one)
        pending = [remote.remote(spec) for spec in specs]
        rows: list[dict[str, Any]] = []
        while pending:
            done, pending = ray.wait(pending, num_returns=min(len(pending), 16), timeout=1.0)
            for row in ray.get(done):
                rows.append(row)
                if on_row is not None:
                    on_row(row)
            progress(len(rows))
        return rows
    finally:
        ray.shutdown()


def _names(text: str, known: Sequence[str], what: str) -> list[str]:
    names = [name.strip() for name in text.split(',') if name.strip()]
    unknown = [name for name in names if name not in known]
    if not names or unknown:
        raise argparse.ArgumentTypeError(f'unknown {what} {unknown or text!r}; '
                                         f'known: {", ".join(known)}')
    return names


def _positive(kind: type) -> Callable[[str], Any]:
    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f'must be > 0, got {text!r}')
        return value
    return parse


def build_parser() -> argparse.ArgumentParser:
    """Build the ``chariot-sweep`` argument parser."""
    parser = _Parser(prog=PROG, description='Run many random command runs of the Chariot '
                     'gait and write sweep.json and plots.')
    parser.add_argument('--gait', required=True, metavar='NAME[,NAME]',
                        type=lambda t: _names(t, GAIT_TYPES, 'gait'),
                        help=f'gait(s) to run: {", ".join(GAIT_TYPES)}')
    parser.add_argument('--family', required=True, metavar='FAMILY[,FAMILY]',
                        type=lambda t: _names(t, tuple(FAMILIES), 'family'),
                        help=f'command families: {", ".join(FAMILIES)}')
    parser.add_argument('--runs', required=True, type=_positive(int), metavar='N',
                        help='runs per gait and family')
    parser.add_argument('--duration', type=_positive(float), default=40.0, metavar='S',
                        help='run length [s] (default 40)')
    parser.add_argument('--engine', choices=sorted(ENGINES), default='kinematic',
                        help='simulation engine (default: kinematic)')
    parser.add_argument('--seed', type=int, default=0, help='campaign seed (default 0)')
    parser.add_argument('--config', type=Path, default=None, metavar='PATH.yaml',
                        help='parameter file (default: the installed chariot3.yaml)')
    parser.add_argument('--out', required=True, type=Path, metavar='DIR',
                        help='output directory (created if missing)')
    parser.add_argument('--workers', type=_positive(int), default=None, metavar='W',
                        help='worker processes (default: CPU count; 1: this process)')
    parser.add_argument('--ray', default=None, metavar='ADDRESS',
                        help='run on the Ray cluster at ADDRESS (local: start one here)')
    parser.add_argument('--no-plots', action='store_true', help='write sweep.json only')
    return parser


def plan(gaits: Sequence[str], families: Sequence[str], runs: int, duration: float,
         engine: str, seed: int, document: Mapping[str, Any]) -> list[RunSpec]:
    """Every run of a campaign, in the order of ``sweep.json``'s rows."""
    return [RunSpec(gait=gait, family=family, index=index, seed=seed, duration=duration,
                    engine=engine, document=document)
            for gait in gaits for family in families for index in range(runs)]


def sort_rows(rows: Iterable[dict[str, Any]], gaits: Sequence[str],
              families: Sequence[str]) -> list[dict[str, Any]]:
    """Rows in plan order, whatever order they finished in."""
    return sorted(rows, key=lambda r: (gaits.index(r['gait']), families.index(r['family']),
                                       r['index']))


def write_outputs(out: Path, report: Mapping[str, Any], plots: bool) -> list[Path]:
    """Write sweep.json and (unless ``plots`` is false) stalls.png and tracking.png."""
    path = out / 'sweep.json'
    path.write_text(json.dumps(report, indent=1, allow_nan=False, default=_json_default)
                    + '\n', encoding='utf-8')
    written = [path]
    if plots:
        from chariot_sim.sweep_plots import plot_stalls, plot_tracking
        written.append(plot_stalls(report['rows'], out / 'stalls.png'))
        written.append(plot_tracking(report['rows'], out / 'tracking.png'))
    return written


def _json_default(value: Any) -> Any:
    raise TypeError(f'not JSON serialisable: {value!r}')


def _clean(row: dict[str, Any]) -> dict[str, Any]:
    """Turn NaN / inf timings (no samples) into None, so sweep.json is strict JSON."""
    return {key: (None if isinstance(value, float) and not math.isfinite(value) else value)
            for key, value in row.items()}


def main(argv: list[str] | None = None, stderr: TextIO | None = None) -> int:
    """Entry point of ``chariot-sweep``; returns the exit code (2 on bad input)."""
    stream = stderr or sys.stderr
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2
    try:
        config_path = args.config or default_config_path()
        try:
            document = read_parameter_file(config_path)
            config = config_from_document(document)
            for gait in args.gait:
                config.gait(gait)
        except (ConfigError, OSError) as exc:
            raise UsageError(f'bad configuration: {exc}') from None
        try:
            args.out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f'cannot create output directory {args.out}: '
                             f'{exc.strerror}') from None
        if args.engine != 'pybullet' and set(args.family) & set(MODE_FAMILIES):
            raise UsageError('the modes family needs --engine pybullet')
        workers = args.workers or os.cpu_count() or 1
        specs = plan(args.gait, args.family, args.runs, args.duration, args.engine, args.seed,
                     document)
        bar = ProgressBar(len(specs), stream)
        start = time.perf_counter()
        with open(args.out / 'rows.jsonl', 'w', encoding='utf-8') as sink:
            def keep(row: dict[str, Any]) -> None:
                sink.write(json.dumps(_clean(row), allow_nan=False, default=_json_default)
                           + '\n')
                sink.flush()
            if args.ray is not None:
                rows = run_ray(specs, args.ray, workers, bar.update, keep)
            else:
                rows = run_pool(specs, workers, bar.update, keep)
        wall = time.perf_counter() - start
        rows = [_clean(row) for row in sort_rows(rows, args.gait, args.family)]
        report = {
            'gaits': args.gait, 'families': args.family, 'runs': args.runs,
            'duration_s': args.duration, 'engine': args.engine, 'seed': args.seed,
            'config': str(config_path), 'executor': 'ray' if args.ray else 'pool',
            'wall_time_s': round(wall, 3),
            'aggregate': {gait: {family: _clean(agg) for family, agg in families.items()}
                          for gait, families in aggregate(rows).items()},
            'rows': rows,
        }
        write_outputs(args.out, report, not args.no_plots)
    except UsageError as exc:
        stream.write(f'{PROG}: error: {" ".join(str(exc).split())}\n')
        return 2
    print_summary(report, args.out, sys.stdout)
    return 0


def print_summary(report: Mapping[str, Any], out: Path, stream: TextIO) -> None:
    """One line per gait and family."""
    for gait, families in report['aggregate'].items():
        for family, agg in families.items():
            def fmt(value: float | None, spec: str = '.3f') -> str:
                return 'n/a' if value is None else format(value, spec)
            stream.write(
                f'{gait:8s} {family:10s} runs {agg["runs"]}, halt>1s {agg["runs_halt_over_1s"]}'
                f', longest stall {agg["longest_stall_s"]:.2f} s, group/workspace violations '
                f'{agg["runs_group_violations"]}/{agg["runs_workspace_violations"]}, '
                f'min margin {agg["min_margin_m"]:.3f} m, tracking distance '
                f'{fmt(agg["tracking_distance"])} turn {fmt(agg["tracking_turn"])}, step p50 '
                f'{fmt(agg["step_p50_us"], ".0f")} p99 {fmt(agg["step_p99_us"], ".0f")} us\n')
            if 'falls' in agg:
                stream.write(
                    f'{"":8s} {"":10s} falls {agg["falls"]}, kickstands {agg["runs_kickstand"]},'
                    f' transitions {agg["transitions"]}, longest to_wheel '
                    f'{agg["max_to_wheel_s"]:.2f} s, to_leg_wheel {agg["max_to_leg_wheel_s"]:.2f}'
                    f' s, fastest leg joint {agg["max_leg_joint_speed_ratio"]:.2f} of its limit\n'
                    f'{"":8s} {"":10s} transitions_late {agg["transitions_late"]} of '
                    f'{agg["transitions_timed"]} requested (in {agg["runs_late"]} runs; '
                    f'over {TRANSITION_TIME:g} s + speed / acceleration limit: '
                    f'{agg["transitions_over_floor"]}), '
                    f'from the request: longest to_wheel '
                    f'{agg["max_to_wheel_since_request_s"]:.2f} s, to_leg_wheel '
                    f'{agg["max_to_leg_wheel_since_request_s"]:.2f} s; within them: tilt '
                    f'{agg["max_to_wheel_tilt_deg"]:.2f} / {agg["max_to_leg_wheel_tilt_deg"]:.2f}'
                    f' deg, fastest leg joint {agg["max_transition_leg_joint_speed_ratio"]:.2f}'
                    f', body contacts {agg["transitions_with_body_contact"]}\n')
    stream.write(f'wrote {out}/sweep.json ({report["wall_time_s"]:.1f} s wall, '
                 f'{report["executor"]})\n')


if __name__ == '__main__':
    sys.exit(main())
