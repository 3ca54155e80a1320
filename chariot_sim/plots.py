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
The paper's plots of a scenario run (matplotlib, Agg backend, never a display).

- :func:`plot_velocity`: Fig. 7 / 9(a), command (dotted) and restricted straight speed (top)
  and yaw rate in deg/s (bottom) against time.
- :func:`plot_foot_positions`: Fig. 8 / 9(c), normalised foot position ``l / l_max`` of every
  leg against time, one subplot per leg.  Support phases are rising lines; a swing is drawn as
  a falling segment from the lift-off point to the landing point.  A support line is broken
  where ``l / l_max`` jumps by more than :data:`JUMP` in one cycle (a command change moves the
  momentary trajectory, Sec. 3.1), so such a discontinuity shows as a gap.
- :func:`plot_cog_trace`: Fig. 9(b), x-y trace of the centre of gravity in the world, equal
  axes, the start marked and a marker every few seconds.
- :func:`plot_modes`: a run with locomotion modes (docs/wheel-mode.md): measured speed and
  pitch against time, each mode's stretch shaded.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from pathlib import Path
from typing import Any

from chariot_sim.trace import SUPPORT, TraceRow

JUMP = 0.1  # [-] largest l/l_max change per cycle drawn as a connected support line

Polyline = tuple[list[float], list[float]]
SwingSegment = tuple[float, float, float, float]


def _pyplot() -> Any:
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    return pyplot


def _save(figure: Any, path: Path) -> Path:
    figure.savefig(path, dpi=120)
    _pyplot().close(figure)
    return path


def plot_velocity(rows: Sequence[TraceRow], path: str | Path, title: str = '') -> Path:
    """Write the velocity plot (Fig. 7 / 9(a)) of ``rows`` to ``path``."""
    plt = _pyplot()
    t = [0.0] + [row.t for row in rows]

    def series(values: list[float]) -> list[float]:
        return values[:1] + values  # steps-pre: value over (t_prev, t]

    figure, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8.0, 5.5))
    top.plot(t, series([row.cmd_v for row in rows]), ':', color='k', drawstyle='steps-pre',
             label='command')
    top.plot(t, series([row.v for row in rows]), '-', color='tab:blue', drawstyle='steps-pre',
             label='restricted')
    top.set_ylabel('straight speed [m/s]')
    top.legend(loc='best', fontsize='small')
    top.grid(True, alpha=0.3)
    bottom.plot(t, series([math.degrees(row.cmd_omega) for row in rows]), ':', color='k',
                drawstyle='steps-pre', label='command')
    bottom.plot(t, series([math.degrees(row.omega) for row in rows]), '-', color='tab:red',
                drawstyle='steps-pre', label='restricted')
    bottom.set_ylabel('yaw rate [deg/s]')
    bottom.set_xlabel('time [s]')
    bottom.legend(loc='best', fontsize='small')
    bottom.grid(True, alpha=0.3)
    if title:
        top.set_title(title)
    figure.tight_layout()
    return _save(figure, Path(path))


def foot_segments(rows: Sequence[TraceRow],
                  leg: str) -> tuple[list[Polyline], list[SwingSegment]]:
    """
    Split one leg's ``l / l_max`` history into support polylines and swing segments.

    Returns ``(support, swings)``: ``support`` is a list of ``(times, values)`` polylines
    (broken at jumps larger than :data:`JUMP`), ``swings`` a list of
    ``(t_lift, l_lift, t_land, l_land)`` from the last support sample before a swing to the
    first support sample after it.
    """
    support: list[Polyline] = []
    swings: list[SwingSegment] = []
    times: list[float] = []
    values: list[float] = []
    last_support: tuple[float, float] | None = None
    in_swing = False
    for row in rows:
        sample = next(s for s in row.legs if s.name == leg)
        if sample.phase != SUPPORT:
            if times:
                support.append((times, values))
                times, values = [], []
            in_swing = True
            continue
        point = (row.t, sample.l_norm)
        if in_swing:
            if last_support is not None:
                swings.append((*last_support, *point))
            in_swing = False
        elif values and abs(point[1] - values[-1]) > JUMP:
            support.append((times, values))
            times, values = [], []
        times.append(point[0])
        values.append(point[1])
        last_support = point
    if times:
        support.append((times, values))
    return support, swings


def plot_foot_positions(rows: Sequence[TraceRow], leg_names: Sequence[str], path: str | Path,
                        title: str = '') -> Path:
    """Write the normalised foot position plot (Fig. 8 / 9(c)) of ``rows`` to ``path``."""
    plt = _pyplot()
    count = max(len(leg_names), 1)
    figure, axes = plt.subplots(count, 1, sharex=True, squeeze=False,
                                figsize=(8.0, 1.6 * count + 1.0))
    for axis, leg in zip(axes[:, 0], leg_names, strict=True):
        support, swings = foot_segments(rows, leg)
        for times, values in support:
            axis.plot(times, values, '-', color='tab:blue', linewidth=1.2)
        for t_lift, l_lift, t_land, l_land in swings:
            axis.plot([t_lift, t_land], [l_lift, l_land], '-', color='tab:orange',
                      linewidth=0.8)
        axis.set_ylabel(f'{leg}\nl/l_max')
        axis.set_ylim(-0.05, 1.1)
        axis.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel('time [s]')
    axes[0, 0].set_title(title + ('\n' if title else '') + 'support (blue), swing (orange)',
                         fontsize='medium')
    figure.tight_layout()
    return _save(figure, Path(path))


def marker_interval(duration: float) -> float:
    """Seconds between time markers on the COG trace: about ten markers, a round number."""
    for step in (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0):
        if duration / step <= 12.0:
            return step
    return 1000.0


def plot_cog_trace(rows: Sequence[TraceRow], path: str | Path, title: str = '',
                   cog: tuple[float, float] = (0.0, 0.0)) -> Path:
    """
    Write the world x-y trace of the COG (Fig. 9(b)) to ``path``.

    ``cog`` is the centre of gravity in the body frame; the run starts at the origin facing +x.
    """
    plt = _pyplot()
    xs = [cog[0]]
    ys = [cog[1]]
    for row in rows:
        c, s = math.cos(row.yaw), math.sin(row.yaw)
        xs.append(row.x + c * cog[0] - s * cog[1])
        ys.append(row.y + s * cog[0] + c * cog[1])
    figure, axis = plt.subplots(figsize=(7.0, 7.0))
    axis.plot(xs, ys, '-', color='tab:blue', label='COG')
    axis.plot(xs[:1], ys[:1], 'o', color='tab:green', markersize=9, label='start')
    duration = rows[-1].t if rows else 0.0
    step = marker_interval(duration)
    next_mark = step
    for i, row in enumerate(rows, start=1):
        if row.t + 1e-9 >= next_mark:
            axis.plot(xs[i], ys[i], 'o', color='k', markersize=4)
            axis.annotate(f'{next_mark:g} s', (xs[i], ys[i]), textcoords='offset points',
                          xytext=(4, 4), fontsize='x-small')
            next_mark += step
    axis.set_aspect('equal', adjustable='datalim')
    axis.set_xlabel('x [m]')
    axis.set_ylabel('y [m]')
    axis.grid(True, alpha=0.3)
    axis.legend(loc='best', fontsize='small')
    axis.set_title(title + ('\n' if title else '') + f'markers every {step:g} s',
                   fontsize='medium')
    figure.tight_layout()
    return _save(figure, Path(path))


MODE_COLOURS = {'leg_wheel': '#ffffff', 'to_wheel': '#fde0b0', 'wheel': '#cfe3f7',
                'to_leg_wheel': '#f7d0d0'}


def mode_spans(rows: Sequence[TraceRow]) -> list[tuple[float, float, str]]:
    """Return ``(start, stop, mode)`` of every stretch of rows in one locomotion mode."""
    spans: list[tuple[float, float, str]] = []
    previous = 0.0
    for row in rows:
        if spans and spans[-1][2] == row.mode:
            spans[-1] = (spans[-1][0], row.t, row.mode)
        else:
            spans.append((previous, row.t, row.mode))
        previous = row.t
    return spans


def plot_modes(rows: Sequence[TraceRow], path: str | Path, title: str = '') -> Path:
    """
    Write the wheel-mode plot: speed (top) and pitch (bottom) over time, modes shaded.

    The speed is the measured one (the body's travel along its heading per step).
    """
    plt = _pyplot()
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    t = [row.t for row in rows]
    speed, previous = [], (0.0, 0.0, 0.0)
    for row in rows:
        length = row.t - previous[0]
        ds = (row.x - previous[1]) * math.cos(row.yaw) + \
            (row.y - previous[2]) * math.sin(row.yaw)
        speed.append(ds / length if length > 0.0 else 0.0)
        previous = (row.t, row.x, row.y)
    for start, stop, mode in mode_spans(rows):
        for axis in (top, bottom):
            axis.axvspan(start, stop, color=MODE_COLOURS.get(mode, '#eeeeee'), lw=0)
    top.plot(t, [row.cmd_v for row in rows], 'k:', label='command')
    top.plot(t, speed, 'b-', label='measured')
    top.set_ylabel('v [m/s]')
    top.legend(loc='upper right')
    bottom.plot(t, [math.degrees(row.pitch) for row in rows], 'r-')
    bottom.set_ylabel('pitch [deg]')
    bottom.set_xlabel('t [s]')
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, ec='grey') for c in MODE_COLOURS.values()]
    bottom.legend(handles, list(MODE_COLOURS), loc='upper right', fontsize='small', ncol=4)
    top.set_title(title)
    return _save(figure, Path(path))
