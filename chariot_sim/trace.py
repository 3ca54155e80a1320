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
Recorded state of a scenario run: one :class:`TraceRow` per gait cycle, and its CSV form.

Row ``k`` (``k = 1, 2, ...``) holds the state after the gait step that ends at ``t = k * dt``.
Feet are in the body frame (x forward, y left, origin at the wheel-axle midpoint; ``z`` is the
height above the ground, 0 when supporting).
"""

from __future__ import annotations

from collections.abc import Sequence
import csv
from dataclasses import dataclass
import math
from pathlib import Path

BODY_COLUMNS = ('t', 'cmd_v', 'cmd_omega', 'v', 'omega', 'x', 'y', 'yaw')
LEG_FIELDS = ('phase', 'x', 'y', 'z', 'lnorm')
# after the legs: locomotion mode, body pitch and roll [rad] (measured through PyBullet; 0 for
# the kinematic engine) and whether the body touched the ground in the step (0/1)
MODE_COLUMNS = ('mode', 'pitch', 'roll', 'body_contact')
SUPPORT = 'support'


@dataclass(frozen=True)
class LegSample:
    """One leg at the end of a cycle: phase name, foot position [m] and ``l / l_max``."""

    name: str
    phase: str
    x: float
    y: float
    z: float
    l_norm: float


@dataclass(frozen=True)
class TraceRow:
    """The robot at the end of one gait cycle."""

    t: float            # [s]
    cmd_v: float        # [m/s] command over the step
    cmd_omega: float    # [rad/s]
    v: float            # [m/s] restricted velocity applied over the step
    omega: float        # [rad/s]
    x: float            # [m] body pose in the world after the step
    y: float            # [m]
    yaw: float          # [rad]
    legs: tuple[LegSample, ...]
    stability_margin: float  # [m]
    swing_count: int
    mode: str = 'leg_wheel'
    pitch: float = 0.0       # [rad]
    roll: float = 0.0        # [rad]
    body_contact: bool = False

    def phase(self, leg: str) -> str:
        """Phase name of leg ``leg`` in this row."""
        for sample in self.legs:
            if sample.name == leg:
                return sample.phase
        raise KeyError(leg)


def trace_header(leg_names: Sequence[str]) -> list[str]:
    """Return the ``trace.csv`` column names for legs ``leg_names`` (config order)."""
    header = list(BODY_COLUMNS)
    for name in leg_names:
        header.extend(f'{name}_{key}' for key in LEG_FIELDS)
    header.extend(MODE_COLUMNS)
    return header


def _num(value: float) -> str:
    if math.isfinite(value):
        return f'{value:.9g}'
    return 'inf' if value > 0 else ('-inf' if value < 0 else 'nan')


def trace_line(row: TraceRow) -> list[str]:
    """Format one row as CSV cells, in :func:`trace_header` order."""
    cells = [_num(getattr(row, key)) for key in BODY_COLUMNS]
    for sample in row.legs:
        cells.extend([sample.phase, _num(sample.x), _num(sample.y), _num(sample.z),
                      _num(sample.l_norm)])
    cells.extend([row.mode, _num(row.pitch), _num(row.roll), str(int(row.body_contact))])
    return cells


def write_trace(path: str | Path, rows: Sequence[TraceRow], leg_names: Sequence[str]) -> None:
    """Write ``rows`` to ``path`` as ``trace.csv``."""
    with Path(path).open('w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream, lineterminator='\n')
        writer.writerow(trace_header(leg_names))
        for row in rows:
            writer.writerow(trace_line(row))
