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
The control thread: one callable run every period, paced by absolute deadlines (ROS-free).

Deadlines are ``start + k * period``, so the cadence never drifts; a cycle that ends past the
next deadline is an overrun, and the missed deadlines are skipped rather than run in a burst.
The thread asks for ``SCHED_FIFO`` at the configured priority and logs clearly whether it got
it (without ``CAP_SYS_NICE`` it runs on the default scheduler, with more jitter).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
import os
import threading
import time


@dataclass
class LoopStats:
    """Cadence of the loop: cycles, overruns and the lateness of each wake-up."""

    cycles: int = 0
    overruns: int = 0
    late_max: float = 0.0            # [s] worst wake-up after its deadline
    late_sum: float = 0.0            # [s]
    realtime: bool = False           # SCHED_FIFO granted
    lateness: list[float] = field(default_factory=list)   # [s] when recording

    def clear(self) -> None:
        """Zero the figures in place, keeping :attr:`realtime` (the loop runs on)."""
        self.cycles, self.overruns, self.late_max, self.late_sum = 0, 0, 0.0, 0.0
        self.lateness.clear()

    @property
    def late_mean(self) -> float:
        """Mean wake-up lateness [s]."""
        return self.late_sum / self.cycles if self.cycles else 0.0


def request_fifo(priority: int) -> tuple[bool, str]:
    """Ask SCHED_FIFO at ``priority`` for the calling thread; return (granted, log line)."""
    if priority <= 0:
        return False, 'control loop: SCHED_FIFO not requested (sched_priority 0)'
    if not hasattr(os, 'sched_setscheduler'):
        return False, 'control loop: SCHED_FIFO unavailable on this platform'
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return False, (f'control loop: could NOT get SCHED_FIFO priority {priority} '
                       f'({exc.strerror}); running on the default scheduler, expect more '
                       'jitter (needs root or CAP_SYS_NICE / rtprio in limits.conf)')
    return True, f'control loop: SCHED_FIFO priority {priority}'


class ControlLoop:
    """Run ``step`` every ``period`` [s] in a thread of its own."""

    def __init__(self, step: Callable[[], object], period: float, priority: int = 0,
                 log: Callable[[str], None] = print, record: bool = False,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        """Prepare the loop (nothing runs before :meth:`start`); ``clock``/``sleep`` injectable."""
        self.step = step
        self.period = period
        self.priority = priority
        self.log = log
        self.record = record
        self.clock = clock
        self.sleep = sleep
        self.stats = LoopStats()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        """Start the thread (stats reset)."""
        self.stats = LoopStats()
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, daemon=True, name='control-loop')
        self._thread.start()

    def stop(self) -> None:
        """Stop the thread after its current cycle."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    @property
    def running(self) -> bool:
        """Tell whether the thread runs."""
        return self._thread is not None and self._thread.is_alive()

    def run(self, cycles: int | None = None) -> LoopStats:
        """Run in the calling thread for ``cycles`` (None: until :meth:`stop`)."""
        granted, line = request_fifo(self.priority)
        self.stats.realtime = granted
        self.log(line)
        stats = self.stats
        period = self.period
        deadline = self.clock() + period
        while not self._stop.is_set() and (cycles is None or stats.cycles < cycles):
            delay = deadline - self.clock()
            if delay > 0.0:
                self.sleep(delay)
            late = max(0.0, self.clock() - deadline)
            stats.cycles += 1
            stats.late_sum += late
            stats.late_max = max(stats.late_max, late)
            if self.record:
                stats.lateness.append(late)
            self.step()
            deadline += period
            now = self.clock()
            if now > deadline:
                stats.overruns += 1
                skipped = int((now - deadline) // period) + 1
                deadline += skipped * period
        return stats

    def _run(self) -> None:
        self.run()
