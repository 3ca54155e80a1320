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
Command profiles: piecewise-constant (v, omega) commands over time.

A profile is a list of segments ``(t, v, omega)`` (s, m/s, rad/s).  Each segment's command
holds from its ``t`` until the next segment's ``t``; the last one holds to the end of the run.
Before the first segment (a CSV whose first ``t`` is > 0) the command is (0, 0).  A segment
starting within :data:`TIME_TOLERANCE` after the queried time already counts as started, so a
boundary that falls on a cycle time ``k * dt`` is not missed by float rounding.

CSV files have the header ``t,v,omega``; ``t`` must be non-negative and strictly increasing and
all values finite.  The default duration of a CSV profile is its last ``t`` + 10 s.  A fourth
column ``mode`` (header ``t,v,omega,mode``, values ``leg_wheel`` / ``wheel``) requests that
locomotion mode from the row's ``t`` on (:meth:`CommandProfile.mode_at`; the pybullet engine
runs it, docs/wheel-mode.md); speeds of ``wheel`` rows are bounded by the wheel mode's.

Builtin profiles (each sets its own default duration):

``paper-fig7`` (Fig. 7 of the paper), default duration 20 s:
    ====== ========= ===============
    t [s]  v [m/s]   omega [deg/s]
    ====== ========= ===============
    0      0.25      0
    10     0.10      -10 (right)
    ====== ========= ===============

``paper-fig9`` (a Fig. 9-like sequence; the figure itself is lost, the text gives only the
phases and the 0.12 -> 0.06 m/s ramp, so these magnitudes are this project's choice),
default duration 40 s:
    =========== ============================ ================================
    t [s]       v [m/s]                      omega [deg/s]
    =========== ============================ ================================
    0 - 5       0.12 (straight)              0
    5 - 10      0 (turn left in place)       +10
    10 - 15     0.12 (straight)              0
    15 - 25     0.12 (curve right)           -8
    25 - 28     0.12 (straight)              0
    28 - 33     0.12 -> 0.066 in 0.006 m/s   +8 (curve left)
                steps every 0.5 s
    33 - 40     0.06 (straight)              0
    =========== ============================ ================================

``modes`` (docs/wheel-mode.md: walk, switch, fast drive with turns, switch back, walk; the
pybullet engine; wheel mode accelerates at 1.0 m/s^2 with the legs as a counterweight: 2.0 m/s
after 2 s; the 23 s at 2.0 m/s were paced for the lean alone's 0.117 m/s^2), 78 s:
    =========== ============ ================ ============
    t [s]       v [m/s]      omega [rad/s]    mode
    =========== ============ ================ ============
    0 - 5       0.2          0                leg_wheel
    5 - 9       0            0                wheel
    9 - 32      2.0          0                wheel
    32 - 40     1.0          +0.5             wheel
    40 - 48     1.0          -0.5             wheel
    48 - 58     0            0                wheel
    58 - 64     0            +2.0 (in place)  wheel
    64 - 66     0            0                wheel
    66 - 70     0            0                leg_wheel
    70 - 78     0.2          0                leg_wheel
    =========== ============ ================ ============
"""

from __future__ import annotations

import bisect
import csv
from dataclasses import dataclass, field
import math
from pathlib import Path

TIME_TOLERANCE = 1e-9  # [s]
CSV_HEADER = ('t', 'v', 'omega')
CSV_EXTRA_DURATION = 10.0  # [s] default run length after the last CSV row
CSV_MODE_HEADER = ('t', 'v', 'omega', 'mode')
MODES = ('leg_wheel', 'wheel')
BUILTIN_NAMES = ('paper-fig7', 'paper-fig9', 'modes')


class ProfileError(ValueError):
    """A command profile is missing, malformed or unknown."""


@dataclass(frozen=True)
class Segment:
    """One command: ``v`` [m/s] and ``omega`` [rad/s] from time ``t`` [s] on."""

    t: float
    v: float
    omega: float
    mode: str | None = None     # the locomotion mode requested from ``t`` on (None: no change)


@dataclass(frozen=True)
class CommandProfile:
    """A piecewise-constant command profile with its default run duration."""

    name: str
    segments: tuple[Segment, ...]
    default_duration: float
    _starts: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Validate the segments."""
        if not self.segments:
            raise ProfileError(f'profile {self.name}: no commands')
        previous = -math.inf
        for i, seg in enumerate(self.segments):
            for key in ('t', 'v', 'omega'):
                if not math.isfinite(getattr(seg, key)):
                    raise ProfileError(f'profile {self.name}: segment {i}: {key} is not finite')
            if seg.t < 0.0:
                raise ProfileError(f'profile {self.name}: segment {i}: t must be >= 0, '
                                   f'got {seg.t}')
            if seg.t <= previous:
                raise ProfileError(f'profile {self.name}: segment {i}: t must be strictly '
                                   f'increasing, got {seg.t} after {previous}')
            previous = seg.t
            if seg.mode is not None and seg.mode not in MODES:
                raise ProfileError(f'profile {self.name}: segment {i}: mode must be one of '
                                   f'{", ".join(MODES)}, got {seg.mode!r}')
        if not (math.isfinite(self.default_duration) and self.default_duration > 0.0):
            raise ProfileError(f'profile {self.name}: default duration must be finite and > 0')
        object.__setattr__(self, '_starts', tuple(seg.t for seg in self.segments))

    def command_at(self, t: float) -> tuple[float, float]:
        """Return the command ``(v, omega)`` in force at time ``t`` [s]."""
        index = bisect.bisect_right(self._starts, t + TIME_TOLERANCE) - 1
        if index < 0:
            return (0.0, 0.0)
        seg = self.segments[index]
        return (seg.v, seg.omega)

    @property
    def has_modes(self) -> bool:
        """Tell whether any segment requests a locomotion mode."""
        return any(seg.mode is not None for seg in self.segments)

    def mode_at(self, t: float) -> str | None:
        """Return the mode requested by the segment in force at ``t`` [s] (None: none)."""
        index = bisect.bisect_right(self._starts, t + TIME_TOLERANCE) - 1
        return self.segments[index].mode if index >= 0 else None

    def windows(self, end: float) -> list[tuple[float, float, Segment]]:
        """Return ``(start, stop, segment)`` for every segment that starts before ``end``."""
        result = []
        for i, seg in enumerate(self.segments):
            if seg.t >= end:
                break
            stop = self.segments[i + 1].t if i + 1 < len(self.segments) else end
            result.append((seg.t, min(stop, end), seg))
        return result

    @classmethod
    def from_csv(cls, path: str | Path) -> CommandProfile:
        """Read a ``t,v,omega`` CSV file; raise :class:`ProfileError` naming the problem."""
        path = Path(path)
        try:
            with path.open(newline='', encoding='utf-8') as stream:
                rows = list(csv.reader(stream))
        except OSError as exc:
            raise ProfileError(f'cannot read profile {path}: {exc.strerror}') from exc
        except (UnicodeDecodeError, csv.Error) as exc:
            raise ProfileError(f'profile {path} is not a readable CSV file: {exc}') from exc
        rows = [row for row in rows if any(cell.strip() for cell in row)]
        if not rows:
            raise ProfileError(f'profile {path} is empty (expected header t,v,omega)')
        header = tuple(cell.strip() for cell in rows[0])
        if header not in (CSV_HEADER, CSV_MODE_HEADER):
            raise ProfileError(f'profile {path}: header must be t,v,omega or t,v,omega,mode, '
                               f'got {",".join(header)}')
        if len(rows) < 2:
            raise ProfileError(f'profile {path}: no command rows after the header')
        segments: list[Segment] = []
        for line, row in enumerate(rows[1:], start=2):
            if len(row) != len(header):
                raise ProfileError(f'profile {path}: line {line}: expected {len(header)} '
                                   f'values, got {len(row)}')
            mode = row[3].strip() if len(header) == 4 else None
            if mode is not None and mode not in MODES:
                raise ProfileError(f'profile {path}: line {line}: mode must be one of '
                                   f'{", ".join(MODES)}, got {mode!r}')
            values = []
            for key, cell in zip(CSV_HEADER, row[:3], strict=True):
                try:
                    value = float(cell)
                except ValueError:
                    raise ProfileError(f'profile {path}: line {line}: {key} is not a number: '
                                       f'{cell.strip()!r}') from None
                if not math.isfinite(value):
                    raise ProfileError(f'profile {path}: line {line}: {key} is not finite: '
                                       f'{cell.strip()!r}')
                values.append(value)
            t, v, omega = values
            if t < 0.0:
                raise ProfileError(f'profile {path}: line {line}: t must be >= 0, got {t}')
            if segments and t <= segments[-1].t:
                raise ProfileError(f'profile {path}: line {line}: t must be strictly '
                                   f'increasing, got {t} after {segments[-1].t}')
            segments.append(Segment(t, v, omega, mode))
        return cls(name=str(path), segments=tuple(segments),
                   default_duration=segments[-1].t + CSV_EXTRA_DURATION)

    @classmethod
    def builtin(cls, name: str) -> CommandProfile:
        """Return the builtin profile ``name`` (see the module docstring)."""
        if name == 'paper-fig7':
            return cls(name=name, default_duration=20.0, segments=(
                Segment(0.0, 0.25, 0.0),
                Segment(10.0, 0.10, math.radians(-10.0))))
        if name == 'paper-fig9':
            ramp = tuple(Segment(28.0 + 0.5 * k, round(0.12 - 0.006 * k, 6), math.radians(8.0))
                         for k in range(10))
            return cls(name=name, default_duration=40.0, segments=(
                Segment(0.0, 0.12, 0.0),
                Segment(5.0, 0.0, math.radians(10.0)),
                Segment(10.0, 0.12, 0.0),
                Segment(15.0, 0.12, math.radians(-8.0)),
                Segment(25.0, 0.12, 0.0),
                *ramp,
                Segment(33.0, 0.06, 0.0)))
        if name == 'modes':
            return cls(name=name, default_duration=MODES_DURATION, segments=MODES_PROFILE)
        raise ProfileError(f'unknown profile {name!r}; builtins: {", ".join(BUILTIN_NAMES)}, '
                           'or a path to a .csv file')


# ``modes``: walk, switch to wheel mode at rest, drive fast with turns, stop, switch back, walk
MODES_PROFILE = (
    Segment(0.0, 0.2, 0.0, 'leg_wheel'),
    Segment(5.0, 0.0, 0.0, 'wheel'),
    Segment(9.0, 2.0, 0.0, 'wheel'),
    Segment(32.0, 1.0, 0.5, 'wheel'),
    Segment(40.0, 1.0, -0.5, 'wheel'),
    Segment(48.0, 0.0, 0.0, 'wheel'),
    Segment(58.0, 0.0, 2.0, 'wheel'),
    Segment(64.0, 0.0, 0.0, 'wheel'),
    Segment(66.0, 0.0, 0.0, 'leg_wheel'),
    Segment(70.0, 0.2, 0.0, 'leg_wheel'),
)
MODES_DURATION = 78.0   # [s]


def load_profile(spec: str) -> CommandProfile:
    """Return the builtin profile named ``spec``, else read ``spec`` as a CSV path."""
    if spec in BUILTIN_NAMES:
        return CommandProfile.builtin(spec)
    if spec.lower().endswith('.csv') or Path(spec).exists():
        return CommandProfile.from_csv(spec)
    return CommandProfile.builtin(spec)
