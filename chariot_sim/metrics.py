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
Metrics of a scenario run, as small pure functions over recorded :class:`TraceRow` s.

Every row covers the step ``(t_prev, t]`` (``t_prev`` = the previous row's ``t``, 0 for the
first row), so time averages weight each row by its step length.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
import math
from typing import Any

from chariot_sim.trace import SUPPORT, TraceRow

HALT_RATIO = 0.01      # restricted speed below 1% of a nonzero command ...
HALT_MIN_TIME = 1.0    # [s] ... for longer than this counts as a halt
RESTRICTED_RATIO = 1.0 - 1e-6  # below this fraction of the command a cycle is "restricted"


def step_lengths(rows: Sequence[TraceRow]) -> list[float]:
    """Length [s] of each row's step."""
    previous = 0.0
    lengths = []
    for row in rows:
        lengths.append(row.t - previous)
        previous = row.t
    return lengths


def time_mean(rows: Sequence[TraceRow], value: Callable[[TraceRow], float],
              start: float = -math.inf, stop: float = math.inf) -> float:
    """
    Time average of ``value(row)`` over the rows whose step lies in ``[start, stop]``.

    A step belongs to the window when its midpoint does; NaN when no step does.
    """
    total = 0.0
    weight = 0.0
    for row, length in zip(rows, step_lengths(rows), strict=True):
        middle = row.t - 0.5 * length
        if start <= middle <= stop:
            total += value(row) * length
            weight += length
    return total / weight if weight > 0.0 else math.nan


def mean_v(rows: Sequence[TraceRow], start: float = -math.inf, stop: float = math.inf) -> float:
    """Time-averaged restricted straight speed [m/s]."""
    return time_mean(rows, lambda row: row.v, start, stop)


def mean_abs_omega(rows: Sequence[TraceRow], start: float = -math.inf,
                   stop: float = math.inf) -> float:
    """Time-averaged absolute restricted yaw rate [rad/s]."""
    return time_mean(rows, lambda row: abs(row.omega), start, stop)


def _commanded(row: TraceRow) -> bool:
    return row.cmd_v != 0.0 or row.cmd_omega != 0.0


def _below(row: TraceRow, ratio: float) -> bool:
    """Whether every nonzero command component is restricted below ``ratio`` of itself."""
    if not _commanded(row):
        return False
    checks = []
    if row.cmd_v != 0.0:
        checks.append(abs(row.v) < ratio * abs(row.cmd_v))
    if row.cmd_omega != 0.0:
        checks.append(abs(row.omega) < ratio * abs(row.cmd_omega))
    return all(checks)


def is_halted_row(row: TraceRow, ratio: float = HALT_RATIO) -> bool:
    """Whether the robot stands (below ``ratio`` of a nonzero command) in this row."""
    return _below(row, ratio)


def longest_halt(rows: Sequence[TraceRow], ratio: float = HALT_RATIO,
                 counts: Callable[[TraceRow], bool] | None = None) -> float:
    """
    Longest continuous time [s] spent halted (see :func:`is_halted_row`).

    ``counts`` (None: every row) picks the rows that may count as halted; the others break
    a halt (e.g. the walking rows of a run that changes modes: the rows of the other modes
    must not be dropped instead, since a row's step is the time since the row before).
    """
    longest = 0.0
    current = 0.0
    for row, length in zip(rows, step_lengths(rows), strict=True):
        if (counts is None or counts(row)) and is_halted_row(row, ratio):
            current += length
            longest = max(longest, current)
        else:
            current = 0.0
    return longest


def halted(rows: Sequence[TraceRow], ratio: float = HALT_RATIO,
           min_time: float = HALT_MIN_TIME) -> bool:
    """Whether the robot halted for more than ``min_time`` [s] continuously."""
    return longest_halt(rows, ratio) > min_time


def restricted_fraction(rows: Sequence[TraceRow]) -> float:
    """Fraction of the commanded time during which the gait restricted the command."""
    total = 0.0
    restricted = 0.0
    for row, length in zip(rows, step_lengths(rows), strict=True):
        if _commanded(row):
            total += length
            if _below(row, RESTRICTED_RATIO):
                restricted += length
    return restricted / total if total > 0.0 else 0.0


def group_violations(rows: Sequence[TraceRow], groups: Iterable[Sequence[str]]) -> int:
    """Cycles in which two or more legs of one group are off the ground."""
    members = [tuple(group) for group in groups]
    count = 0
    for row in rows:
        phases = {sample.name: sample.phase for sample in row.legs}
        if any(sum(1 for leg in group if phases[leg] != SUPPORT) >= 2 for group in members):
            count += 1
    return count


def workspace_violations(rows: Sequence[TraceRow],
                         contains: Callable[[str, float, float], bool]) -> int:
    """
    Cycles in which a supporting foot lies outside its workspace.

    ``contains(leg, x, y)`` tells whether body-frame point (x, y) is in leg ``leg``'s workspace.
    """
    return sum(1 for row in rows
               if any(sample.phase == SUPPORT and not contains(sample.name, sample.x, sample.y)
                      for sample in row.legs))


def min_stability_margin(rows: Sequence[TraceRow]) -> float:
    """Smallest static stability margin [m] over the run (NaN without rows)."""
    return min((row.stability_margin for row in rows), default=math.nan)


def max_swing_legs(rows: Sequence[TraceRow]) -> int:
    """Largest number of legs off the ground in one cycle."""
    return max((row.swing_count for row in rows), default=0)


def falls(rows: Sequence[TraceRow]) -> int:
    """Count the times the body came down on the ground (rows where a contact starts)."""
    count, before = 0, False
    for row in rows:
        if row.body_contact and not before:
            count += 1
        before = row.body_contact
    return count


def mode_summary(rows: Sequence[TraceRow]) -> dict[str, Any]:
    """
    Summarise each locomotion mode: time, mean speed, max |pitch|, falls (``modes``).

    The speed is measured: the body's travel along its heading over each step.
    """
    stats: dict[str, dict[str, float]] = {}
    previous = (0.0, 0.0, 0.0, 0.0)     # t, x, y of the row before
    before: TraceRow | None = None
    for row in rows:
        t0, x0, y0, _ = previous
        length = row.t - t0
        entry = stats.setdefault(row.mode, {'time_s': 0.0, 'distance_m': 0.0,
                                            'max_abs_pitch_rad': 0.0, 'falls': 0})
        entry['time_s'] += length
        entry['distance_m'] += (row.x - x0) * math.cos(row.yaw) + \
            (row.y - y0) * math.sin(row.yaw)
        entry['max_abs_pitch_rad'] = max(entry['max_abs_pitch_rad'], abs(row.pitch))
        if row.body_contact and not (before is not None and before.body_contact):
            entry['falls'] += 1
        previous = (row.t, row.x, row.y, row.yaw)
        before = row
    modes = {}
    for mode, entry in stats.items():
        time = entry['time_s']
        modes[mode] = {'time_s': time,
                       'mean_speed_mps': entry['distance_m'] / time if time > 0.0 else None,
                       'max_abs_pitch_deg': math.degrees(entry['max_abs_pitch_rad']),
                       'falls': int(entry['falls'])}
    return {'modes': modes, 'falls': falls(rows),
            'body_contact': any(row.body_contact for row in rows)}
