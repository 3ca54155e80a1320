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
``chariot-scenario``: run a gait under a command profile and record what it does.

Usage::

    chariot-scenario --gait {free,creep} --profile {paper-fig7,paper-fig9,PATH.csv}
                     [--duration S] [--engine {kinematic,pybullet}] [--config PATH.yaml] [--dt S]
                     --out DIR

The run steps the gait every ``dt`` seconds (default: the gait period) for
``round(duration / dt)`` cycles.  Cycle ``k`` runs the command in force at ``(k - 1) * dt``
and is recorded at ``t = k * dt`` (computed from the cycle count, no float accumulation).
The duration defaults to the profile's own default (20 s for ``paper-fig7``, 40 s for
``paper-fig9``, last ``t`` + 10 s for a CSV file).

Writes into ``DIR``: ``summary.json`` (metrics), ``trace.csv`` (one row per cycle) and the
plots ``velocity.png``, ``foot_positions.png`` and ``cog_trace.png``.  Bad input gives a
one-line ``chariot-scenario: error: ...`` on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass, replace
import json
import math
import os
from pathlib import Path
import shutil
import sys
import tempfile
import time
from typing import Any, NoReturn, TextIO

from chariot_gait.config import ChariotConfig, load_config
from chariot_model.params_file import node_section, read_parameter_file
from chariot_model.resources import default_config_path
from chariot_model.validation import ConfigError
from chariot_sim import metrics
from chariot_sim.engine import Engine
from chariot_sim.engines import ENGINES
from chariot_sim.profiles import BUILTIN_NAMES, CommandProfile, load_profile, ProfileError
from chariot_sim.trace import LegSample, TraceRow, write_trace

PROG = 'chariot-scenario'
GAITS = ('free', 'creep', 'free_va')
PROGRESS_WALL_PERIOD = 2.0  # [s] wall time between progress updates
PROGRESS_AFTER = 2.0        # [s] wall time before the first progress update
# [m] slack of the workspace check per engine: the kinematic feet are the gait's own; the
# PyBullet feet are measured and track their targets within about a centimetre.
WORKSPACE_TOLERANCE = {'kinematic': 1e-6, 'pybullet': 0.01}
# The gait node's command limits (gait.max_linear_speed / max_angular_speed) and their
# defaults when the file does not set them (chariot_ros/params.py declares the same).
COMMAND_LIMITS = (('max_linear_speed', 'v', 'm/s', 1.0),
                  ('max_angular_speed', 'omega', 'rad/s', 1.0))
# What a run writes into --out; a failed run leaves none of them behind.
OUTPUT_FILES = ('summary.json', 'trace.csv', 'velocity.png', 'foot_positions.png',
                'cog_trace.png', 'robot.png', 'modes.png', 'robot_leg_wheel.png',
                'robot_wheel.png')


class UsageError(Exception):
    """Bad command-line input; reported as one line with exit code 2."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (no usage block) and exit 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``chariot-scenario: error: message`` and exit with code 2."""
        self.exit(2, f'{self.prog}: error: {message}\n')


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'must be finite, got {text!r}')
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text!r}')
    return value


def build_parser() -> argparse.ArgumentParser:
    """Build the ``chariot-scenario`` argument parser."""
    parser = _Parser(prog=PROG, description='Run the Chariot gait under a command profile '
                     'and write summary.json, trace.csv and plots.')
    parser.add_argument('--gait', required=True, choices=GAITS, help='gait to run')
    builtins = ','.join(BUILTIN_NAMES)
    parser.add_argument('--profile', required=True, metavar=f'{{{builtins},PATH.csv}}',
                        help='builtin command profile or a CSV file with header t,v,omega')
    parser.add_argument('--duration', type=_seconds, default=None, metavar='S',
                        help='run length [s] (default: 20 for paper-fig7, 40 for paper-fig9, '
                        'last t + 10 for a CSV profile)')
    parser.add_argument('--engine', choices=sorted(ENGINES), default='kinematic',
                        help='simulation engine (default: kinematic)')
    parser.add_argument('--config', type=Path, default=None, metavar='PATH.yaml',
                        help='parameter file (default: the installed chariot3.yaml)')
    parser.add_argument('--dt', type=_seconds, default=None, metavar='S',
                        help='step [s] (default: the gait period)')
    parser.add_argument('--out', required=True, type=Path, metavar='DIR',
                        help='output directory (created if missing)')
    return parser


@dataclass(frozen=True)
class Scenario:
    """A fully validated run request."""

    gait: str
    profile: CommandProfile
    profile_spec: str
    duration: float   # [s]
    dt: float         # [s]
    cycles: int
    engine: str
    config: ChariotConfig
    config_path: Path
    out: Path


def check_command_limits(profile: CommandProfile, config_path: str | Path,
                         config: ChariotConfig | None = None) -> None:
    """
    Reject a profile whose commands exceed the gait node's own limits (never clamp).

    The node would clamp such a command; a scenario that asks for it measures something
    else than it says, so it is refused with the segment named.  Segments in wheel mode
    (``mode`` = ``wheel``, or after one) are bounded by ``wheel_mode.speed_max`` and
    ``yaw_rate_max`` instead.
    """
    try:
        params = node_section(read_parameter_file(config_path), 'gait')
    except ConfigError as exc:
        raise UsageError(f'bad configuration: {exc}') from None
    for key, field_name, unit, default in COMMAND_LIMITS:
        limit = params.get(key, default)
        if isinstance(limit, bool) or not isinstance(limit, (int, float)) or \
                not math.isfinite(limit) or limit <= 0.0:
            raise UsageError(f'bad configuration: gait.{key} must be a number > 0, '
                             f'got {limit!r}')
        wheel_limit = None
        if config is not None:
            wheel_limit = (config.balance.speed_max if field_name == 'v'
                           else config.balance.yaw_rate_max)
        mode = None
        for i, seg in enumerate(profile.segments):
            mode = seg.mode or mode
            value = getattr(seg, field_name)
            if mode == 'wheel' and wheel_limit is not None:
                if abs(value) > wheel_limit:
                    raise UsageError(
                        f'profile {profile.name}: segment {i} (t = {seg.t:g} s): {field_name} '
                        f'{value:g} {unit} beyond wheel_mode speed limit {wheel_limit:g} '
                        '(rejected, not clamped)')
                continue
            if abs(value) > limit:
                raise UsageError(
                    f'profile {profile.name}: segment {i} (t = {seg.t:g} s): {field_name} '
                    f"{value:g} {unit} beyond the gait node's {key} {limit:g} (rejected, "
                    'not clamped)')


def resolve(args: argparse.Namespace) -> Scenario:
    """Validate the parsed arguments; raise :class:`UsageError` naming the problem."""
    try:
        profile = load_profile(args.profile)
    except ProfileError as exc:
        raise UsageError(str(exc)) from None
    try:
        config_path = args.config if args.config is not None else default_config_path()
    except FileNotFoundError as exc:
        raise UsageError(f'no default configuration: {exc}') from None
    try:
        config = load_config(config_path)
        gait_params = config.gait(args.gait)
    except ConfigError as exc:
        raise UsageError(f'bad configuration: {exc}') from None
    check_command_limits(profile, config_path, config)
    if profile.has_modes and args.engine != 'pybullet':
        raise UsageError(f'profile {profile.name} requests locomotion modes: they need '
                         '--engine pybullet')
    duration = args.duration if args.duration is not None else profile.default_duration
    dt = args.dt if args.dt is not None else gait_params.period
    if dt > duration:
        raise UsageError(f'--dt {dt:g} s is longer than the duration {duration:g} s')
    cycles = round(duration / dt)
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f'--out {args.out} exists and is not a directory')
    return Scenario(gait=args.gait, profile=profile, profile_spec=args.profile,
                    duration=duration, dt=dt, cycles=cycles, engine=args.engine,
                    config=config, config_path=Path(config_path), out=args.out)


class Progress:
    """A single updating progress line on a stream, shown only for runs that take a while."""

    def __init__(self, total: int, stream: TextIO) -> None:
        """Track ``total`` cycles, writing to ``stream``."""
        self._total = total
        self._stream = stream
        self._start = time.perf_counter()
        self._last_wall = self._start
        self._last_tenth = 0
        self._shown = False

    def update(self, done: int, t: float) -> None:
        """Report ``done`` cycles finished at simulated time ``t`` [s], if it is time to."""
        now = time.perf_counter()
        tenth = (10 * done) // self._total
        if now - self._start < PROGRESS_AFTER:
            return
        if not self._shown or tenth > self._last_tenth or \
                now - self._last_wall >= PROGRESS_WALL_PERIOD:
            self._stream.write(f'\r{PROG}: {100 * done // self._total:3d}% '
                               f'(t = {t:.1f} s, {now - self._start:.0f} s wall)')
            self._stream.flush()
            self._shown = True
            self._last_tenth = tenth
            self._last_wall = now

    def finish(self) -> None:
        """End the progress line, if one was shown."""
        if self._shown:
            self._stream.write('\n')
            self._stream.flush()


def record(t: float, cmd_v: float, cmd_omega: float, step: Any) -> TraceRow:
    """Turn one engine step into a :class:`TraceRow`."""
    out = step.gait
    legs = tuple(LegSample(name=leg.name, phase=leg.phase.value, x=float(leg.x),
                           y=float(leg.y), z=float(leg.z), l_norm=float(leg.l_norm))
                 for leg in out.legs)
    return TraceRow(t=t, cmd_v=cmd_v, cmd_omega=cmd_omega, v=float(out.v),
                    omega=float(out.omega), x=step.x, y=step.y, yaw=step.yaw, legs=legs,
                    stability_margin=float(out.stability_margin),
                    swing_count=int(out.swing_count), mode=step.mode,
                    pitch=float(step.pitch), roll=float(step.roll),
                    body_contact=bool(step.body_contact))


def simulate(engine: Engine, profile: CommandProfile, dt: float, cycles: int,
             progress: Progress | None = None) -> list[TraceRow]:
    """Run ``cycles`` steps of ``dt`` [s] under ``profile``; return one row per cycle."""
    rows = []
    asked = pending = None
    for k in range(1, cycles + 1):
        cmd_v, cmd_omega = profile.command_at((k - 1) * dt)
        mode = profile.mode_at((k - 1) * dt)
        if mode is not None and mode != asked:
            asked = pending = mode
        if pending is not None:      # a request refused as busy is asked again next cycle
            decision = engine.request_mode(pending)   # type: ignore[attr-defined]  # resolve
            if decision.accepted or not decision.reason.startswith('busy'):
                pending = None
        step = engine.step(cmd_v, cmd_omega, dt)
        t = k * dt
        rows.append(record(t, cmd_v, cmd_omega, step))
        if progress is not None:
            progress.update(k, t)
    return rows


def _tolerance_note(tolerance: float) -> str:
    if tolerance <= WORKSPACE_TOLERANCE['kinematic']:
        return ''
    return f' (feet measured, {tolerance * 1e3:g} mm tolerance)'


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def summarize(scenario: Scenario, rows: Sequence[TraceRow], wall_time: float) -> dict[str, Any]:
    """Metrics of a run as the ``summary.json`` mapping."""
    robot = scenario.config.robot
    gait_params = scenario.config.gait(scenario.gait)
    end = scenario.cycles * scenario.dt

    tolerance = WORKSPACE_TOLERANCE.get(scenario.engine, WORKSPACE_TOLERANCE['kinematic'])

    def contains(leg: str, x: float, y: float) -> bool:
        return robot.leg(leg).workspace.contains(x, y, tolerance)

    windows = []
    for start, stop, seg in scenario.profile.windows(end):
        windows.append({
            't_start': start, 't_end': stop, 'cmd_v': seg.v, 'cmd_omega': seg.omega,
            'mean_v': _finite_or_none(metrics.mean_v(rows, start, stop)),
            'mean_abs_omega': _finite_or_none(metrics.mean_abs_omega(rows, start, stop)),
        })
    last = rows[-1]
    longest = metrics.longest_halt(rows)
    walking = [row for row in rows if row.mode == 'leg_wheel']   # the gait's own metrics
    summary = {
        'gait': scenario.gait,
        'profile': scenario.profile_spec,
        'duration_s': scenario.duration,
        'cycles': len(rows),
        'mean_v': _finite_or_none(metrics.mean_v(rows)),
        'mean_abs_omega': _finite_or_none(metrics.mean_abs_omega(rows)),
        'min_stability_margin_m': _finite_or_none(metrics.min_stability_margin(walking)),
        'max_swing_legs': metrics.max_swing_legs(rows),
        'group_violations': metrics.group_violations(walking, gait_params.groups),
        'workspace_violations': metrics.workspace_violations(walking, contains),
        'workspace_tolerance_m': tolerance,
        'halted': longest > metrics.HALT_MIN_TIME,
        'wall_time_s': round(wall_time, 3),
        'engine': scenario.engine,
        'config': str(scenario.config_path),
        'dt': scenario.dt,
        'simulated_s': end,
        'mean_cmd_v': _finite_or_none(metrics.time_mean(rows, lambda row: row.cmd_v)),
        'mean_abs_cmd_omega': _finite_or_none(
            metrics.time_mean(rows, lambda row: abs(row.cmd_omega))),
        'longest_halt_s': longest,
        'restricted_fraction': metrics.restricted_fraction(rows),
        'final_pose': {'x': last.x, 'y': last.y, 'yaw': last.yaw},
        'groups': [list(group) for group in gait_params.groups],
        'windows': windows,
    }
    if scenario.profile.has_modes:
        summary.update(metrics.mode_summary(rows))
    return summary


def write_outputs(scenario: Scenario, rows: Sequence[TraceRow],
                  summary: dict[str, Any]) -> list[Path]:
    """Write summary.json, trace.csv and the plots; return the files written."""
    from chariot_sim import plots
    out = scenario.out
    summary_path = out / 'summary.json'
    trace_path = out / 'trace.csv'
    summary_path.write_text(json.dumps(summary, indent=2, allow_nan=False) + '\n',
                            encoding='utf-8')
    write_trace(trace_path, rows, scenario.config.robot.leg_names)
    title = f'{scenario.gait} gait, profile {scenario.profile_spec}'
    robot = scenario.config.robot
    written = [summary_path, trace_path]
    written.append(plots.plot_velocity(rows, out / 'velocity.png', title))
    written.append(plots.plot_foot_positions(rows, robot.leg_names, out / 'foot_positions.png',
                                             title))
    written.append(plots.plot_cog_trace(rows, out / 'cog_trace.png', title,
                                        cog=(robot.cog_x, robot.cog_y)))
    if scenario.profile.has_modes:
        written.append(plots.plot_modes(rows, out / 'modes.png', title))
    return written


def report(summary: dict[str, Any], out: Path, stream: TextIO) -> None:
    """Print a short human summary of a run."""
    def fmt(value: float | None, scale: float = 1.0, spec: str = '.3f') -> str:
        return 'n/a' if value is None else format(value * scale, spec)

    stream.write(
        f'{summary["gait"]} gait, profile {summary["profile"]}: {summary["cycles"]} cycles '
        f'({summary["simulated_s"]:g} s) in {summary["wall_time_s"]:.2f} s wall\n'
        f'  mean v {fmt(summary["mean_v"])} m/s (command {fmt(summary["mean_cmd_v"])}), '
        f'mean |omega| {fmt(summary["mean_abs_omega"], 180.0 / math.pi, ".2f")} deg/s, '
        f'restricted {100.0 * summary["restricted_fraction"]:.0f}% of the time\n'
        f'  min stability margin {fmt(summary["min_stability_margin_m"])} m, '
        f'max swing legs {summary["max_swing_legs"]}, '
        f'group violations {summary["group_violations"]}, '
        f'workspace violations {summary["workspace_violations"]}'
        f'{_tolerance_note(summary["workspace_tolerance_m"])}, '
        f'halted {"yes" if summary["halted"] else "no"} '
        f'(longest {summary["longest_halt_s"]:.2f} s)\n'
        f'  wrote {out}/: summary.json trace.csv velocity.png foot_positions.png '
        f'cog_trace.png{"".join(" " + name for name in summary.get("extra_outputs", []))}\n')
    if 'modes' in summary:
        stream.write('  and modes.png; per mode:\n')
        for mode, entry in summary['modes'].items():
            stream.write(f'  {mode:12s} {entry["time_s"]:7.2f} s, mean speed '
                         f'{fmt(entry["mean_speed_mps"])} m/s, max |pitch| '
                         f'{entry["max_abs_pitch_deg"]:.2f} deg, falls {entry["falls"]}\n')
        for change in summary.get('transitions', []):
            timed = ''
            if change.get('within_budget') is not None:
                timed = (f'; {change["since_request_s"]:.2f} s from the request, budget '
                         f'{change["budget_s"]:.2f} s: '
                         f'{"within" if change["within_budget"] else "LATE"}')
            stream.write(f'  {change["t"]:7.2f} s {change["from"]} -> {change["to"]} '
                         f'(after {change["duration_s"]:.2f} s: {change["cause"]}{timed})\n')
        for refusal in summary.get('refusals', []):
            stream.write(f'  {refusal["t"]:7.2f} s {refusal["mode"]} refused: '
                         f'{refusal["reason"]}\n')


def run(scenario: Scenario, stderr: TextIO) -> dict[str, Any]:
    """
    Run a validated scenario, write its outputs and return the summary.

    The outputs are written into a temporary folder beside ``--out`` and moved in only when
    every one is written; a failed run removes the previous run's outputs from ``--out``
    (:data:`OUTPUT_FILES`), so the folder never mixes two runs.
    """
    try:
        scenario.out.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f'.{scenario.out.name}.', dir=scenario.out))
    except OSError as exc:
        raise UsageError(f'cannot create output directory {scenario.out}: '
                         f'{exc.strerror}') from None
    try:
        summary = _run_into(replace(scenario, out=staging), stderr)
        for name in OUTPUT_FILES:
            if not (staging / name).exists():
                (scenario.out / name).unlink(missing_ok=True)
        for path in staging.iterdir():
            os.replace(path, scenario.out / path.name)
    except BaseException:
        for name in OUTPUT_FILES:
            (scenario.out / name).unlink(missing_ok=True)
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return summary


def _run_into(scenario: Scenario, stderr: TextIO) -> dict[str, Any]:
    """Run the scenario, writing its outputs into ``scenario.out`` (an empty folder)."""
    try:
        options = {'wheel_mode': True} if scenario.profile.has_modes else {}
        engine = ENGINES[scenario.engine](scenario.config, scenario.gait, **options)
    except ConfigError as exc:
        raise UsageError(f'bad configuration: {exc}') from None
    progress = Progress(scenario.cycles, stderr)
    start = time.perf_counter()
    try:
        rows = simulate(engine, scenario.profile, scenario.dt, scenario.cycles, progress)
        wall = time.perf_counter() - start
        progress.finish()
        summary = summarize(scenario, rows, wall)
        report = getattr(engine, 'mode_report', None)   # the pybullet engine's mode changes
        if scenario.profile.has_modes and report is not None:
            summary.update(report())
        try:
            write_outputs(scenario, rows, summary)
            extra = getattr(engine, 'write_outputs', None)  # e.g. the pybullet robot.png
            if extra is not None:
                summary['extra_outputs'] = [path.name for path in extra(scenario.out)]
        except OSError as exc:
            raise UsageError(f'cannot write outputs to {scenario.out}: '
                             f'{exc.strerror}') from None
    finally:
        close = getattr(engine, 'close', None)   # engines holding resources (physics)
        if close is not None:
            close()
    return summary


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``chariot-scenario``; returns the exit code (2 on bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2, already printed)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        scenario = resolve(args)
        summary = run(scenario, sys.stderr)
    except UsageError as exc:
        message = ' '.join(str(exc).split())  # one line, even for multi-line YAML errors
        sys.stderr.write(f'{PROG}: error: {message}\n')
        return 2
    report(summary, scenario.out, sys.stdout)
    return 0


if __name__ == '__main__':
    sys.exit(main())
