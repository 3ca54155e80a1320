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
Velocity commands: validation, clamping, timeout and ramp to zero (ROS-free).

Times are plain seconds of the node clock, passed in by the caller; nothing here reads a clock.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import enum
import math


class Verdict(str, enum.Enum):
    """What happened to one offered command."""

    ACCEPTED = 'accepted'
    CLAMPED = 'clamped'            # accepted, scaled down to the configured maxima
    REJECTED = 'rejected'          # a NaN or Inf component
    STALE = 'stale'                # a stamped command older than the timeout


@dataclass(frozen=True)
class CommandLimits:
    """Limits applied to the commands."""

    max_linear: float = 1.0     # [m/s] |linear.x|
    max_angular: float = 1.0    # [rad/s] |angular.z|
    timeout: float = 0.5        # [s]
    ramp_time: float = 0.5      # [s] from the last command to zero after the timeout


@dataclass
class CommandStats:
    """Counters since start-up."""

    received: int = 0
    accepted: int = 0
    clamped: int = 0
    rejected: int = 0
    stale: int = 0
    ignored_axes: int = 0      # commands with nonzero components the robot cannot follow


@dataclass(frozen=True)
class Offer:
    """Result of :meth:`CommandFilter.offer`."""

    verdict: Verdict
    v: float = 0.0
    omega: float = 0.0
    ignored_axes: bool = False


class CommandFilter:
    """Hold the last valid command and derive the target velocity at any time."""

    def __init__(self, limits: CommandLimits) -> None:
        """Start with no command (target zero)."""
        self.limits = limits
        self.stats = CommandStats()
        self._v = 0.0
        self._omega = 0.0
        self._time: float | None = None     # node-clock time of the last valid command

    def offer(self, now: float, linear: Sequence[float], angular: Sequence[float],
              stamp: float | None = None) -> Offer:
        """
        Offer a command (linear, angular: x, y, z) received at ``now`` [s].

        ``stamp`` is the header time of a stamped command (None or 0: unstamped).  NaN/Inf
        components reject the whole command; a stamp older than the timeout drops it; speeds
        beyond the maxima are scaled down together, so the turning radius is kept.  Only an
        accepted command refreshes the timeout.
        """
        self.stats.received += 1
        values = list(linear) + list(angular)
        if not all(math.isfinite(c) for c in values):
            self.stats.rejected += 1
            return Offer(Verdict.REJECTED)
        if stamp is not None and stamp > 0.0 and now - stamp > self.limits.timeout:
            self.stats.stale += 1
            return Offer(Verdict.STALE)
        ignored = any(c != 0.0 for c in (linear[1], linear[2], angular[0], angular[1]))
        if ignored:
            self.stats.ignored_axes += 1
        v, omega = float(linear[0]), float(angular[2])
        k = 1.0
        if abs(v) > self.limits.max_linear:
            k = min(k, self.limits.max_linear / abs(v))
        if abs(omega) > self.limits.max_angular:
            k = min(k, self.limits.max_angular / abs(omega))
        verdict = Verdict.ACCEPTED
        if k < 1.0:
            v, omega = v * k, omega * k
            # rounding must never leave a clamped value above its maximum
            v = math.copysign(min(abs(v), self.limits.max_linear), v)
            omega = math.copysign(min(abs(omega), self.limits.max_angular), omega)
            verdict = Verdict.CLAMPED
            self.stats.clamped += 1
        self.stats.accepted += 1
        self._v, self._omega, self._time = v, omega, now
        return Offer(verdict, v, omega, ignored)

    def clear(self) -> None:
        """Forget the last command (a clock jump: its time means nothing any more)."""
        self._v, self._omega, self._time = 0.0, 0.0, None

    def age(self, now: float) -> float:
        """Seconds since the last valid command (inf before the first one)."""
        return math.inf if self._time is None else now - self._time

    def factor(self, now: float) -> float:
        """Scale of the last command at ``now``: 1 while fresh, ramping to 0 after timeout."""
        age = self.age(now)
        if age < 0.0:          # the clock went back (simulation reset): treat as stale
            return 0.0
        late = age - self.limits.timeout
        if late <= 0.0:
            return 1.0
        if self.limits.ramp_time <= 0.0:
            return 0.0
        return max(0.0, 1.0 - late / self.limits.ramp_time)

    def timed_out(self, now: float) -> bool:
        """Whether the last valid command is older than the timeout (or there is none)."""
        return self.factor(now) < 1.0

    def target(self, now: float) -> tuple[float, float]:
        """Target (v [m/s], omega [rad/s]) for the gait at ``now``."""
        k = self.factor(now)
        if k <= 0.0:
            return 0.0, 0.0
        return self._v * k, self._omega * k

    @property
    def last(self) -> tuple[float, float]:
        """Return the last valid command (after clamping)."""
        return self._v, self._omega
