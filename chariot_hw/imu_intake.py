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
The bridge's IMU input (ROS-free): ``imu/data`` samples checked and handed to the cycle.

The bridge node's ``imu/data`` callback (any thread) offers each sample
(:class:`chariot_model.imu.ImuSample`) with its publication sequence number (rclpy's message
info; Jazzy's gives no publisher GID per message) to :meth:`ImuIntake.offer`; an accepted
sample is kept as one immutable :class:`ImuInput` (the sample and its receive time on the
bridge's clock) that the control cycle reads (in the control process, through the shared
memory: :mod:`chariot_hw.shared_state`).

- A sample with a NaN or an infinity anywhere is rejected (counted, the cause kept in
  :attr:`ImuIntake.issue`) and never refreshes the watchdog.
- A sample from a second publisher (a publication sequence number not above the last
  accepted one's while that is fresh: each publisher numbers its own messages, so two
  interleave) is rejected and latches :attr:`ImuIntake.source_fault` until
  :meth:`ImuIntake.restart`.  The node also reports the publishers of ``imu/data`` it
  discovers (rclpy's ``get_publishers_info_by_topic``), which sees a second publisher even
  before its numbers give it away.
- The watchdog: :meth:`ImuIntake.stale` when no sample was accepted within ``imu_timeout``.
  In leg-wheel mode a stale or missing IMU is reported on /diagnostics, not a fault.

It may import :mod:`chariot_model` only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from chariot_model.imu import ImuSample


@dataclass(frozen=True)
class ImuInput:
    """An accepted IMU sample and when it arrived [s, the bridge's clock]."""

    sample: ImuSample
    received: float


class ImuIntake:
    """Check ``imu/data`` samples and keep the newest (see the module docstring)."""

    def __init__(self, clock: Callable[[], float], timeout: float) -> None:
        """Stamp arrivals with ``clock()`` [s]; stale after ``timeout`` [s] without one."""
        self.clock = clock
        self.timeout = timeout
        self.latest: ImuInput | None = None
        self.accepted = 0
        self.rejected_nonfinite = 0
        self.rejected_second_source = 0
        self.issue = ''                   # cause of the last rejected sample
        self.source_fault = ''            # a second publisher seen (until restart)
        self._sequence: int | None = None    # publication number of the last accepted
        self.gap_max = 0.0                # [s] longest between two accepted, since the report

    def offer(self, sample: ImuSample, sequence: int | None = None) -> bool:
        """
        Take one sample; tell whether it was accepted (see the module docstring).

        ``sequence`` is the message's publication sequence number (None: not known).
        """
        now = self.clock()
        fresh = self.latest is not None and now - self.latest.received <= self.timeout
        if fresh and sequence is not None and self._sequence is not None and \
                sequence <= self._sequence:
            return self._second_source(f'imu/data from a second publisher (publication '
                                       f'{sequence} after {self._sequence})')
        if not sample.is_finite():
            self.rejected_nonfinite += 1
            self.issue = 'rejected: imu/data sample not finite (NaN or Inf)'
            return False
        if self.latest is not None:
            self.gap_max = max(self.gap_max, now - self.latest.received)
        self.latest = ImuInput(sample, now)
        self._sequence = sequence
        self.accepted += 1
        return True

    def _second_source(self, cause: str) -> bool:
        self.rejected_second_source += 1
        self.issue = f'rejected: {cause}'
        self.source_fault = self.source_fault or cause
        return False

    def age(self, now: float) -> float | None:
        """Return the age [s] of the newest accepted sample at ``now`` (None: none yet)."""
        return None if self.latest is None else now - self.latest.received

    def stale(self, now: float) -> bool:
        """Tell whether no sample was accepted within ``timeout`` of ``now`` (or ever)."""
        age = self.age(now)
        return age is None or age > self.timeout

    def restart(self) -> None:
        """Forget the publication number and a second-source fault (activation, reset)."""
        self._sequence = None
        self.source_fault = ''

    def report(self, now: float) -> dict[str, str]:
        """
        Return the key/values of the IMU's /diagnostics status.

        ``imu_gap_max_ms`` is the longest time between two accepted samples since the last
        report (it restarts here).
        """
        age = self.age(now)
        state = 'missing' if age is None else ('stale' if age > self.timeout else 'fresh')
        gap, self.gap_max = self.gap_max, 0.0
        return {'imu': state, 'imu_age_ms': '' if age is None else f'{age * 1e3:.1f}',
                'imu_gap_max_ms': f'{gap * 1e3:.1f}',
                'imu_timeout_ms': f'{self.timeout * 1e3:g}',
                'imu_accepted': str(self.accepted),
                'imu_rejected_nonfinite': str(self.rejected_nonfinite),
                'imu_rejected_second_source': str(self.rejected_second_source),
                'imu_source_fault': self.source_fault, 'imu_last_issue': self.issue}
