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
Machine floor: how late this computer wakes a sleeping thread, with no ROS and no work.

Every latency and jitter target of the other benchmarks sits on top of this.  Two probes:

- 1 ms sleeps for ``--seconds``: oversleep p50 / p99 / p99.9 / max, and the share of wall
  time lost in stalls longer than 5 ms (a stall that long spoils any 5 ms latency target
  whose samples fall in it);
- the bridge's own :class:`chariot_hw.loop.ControlLoop` at 5 ms with an empty step, without
  and with SCHED_FIFO: lateness after the absolute deadline, p50 / p99 / max.

On a real-time computer (PREEMPT_RT, isolated cores) the p99 figures are tens of
microseconds; a virtual machine that steals its vCPUs shows milliseconds.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

from chariot_hw.loop import ControlLoop

STALL = 0.005         # [s] a wake-up later than this spoils a 5 ms target


def percentile(values: list[float], q: float) -> float:
    """Return the q-quantile (0..1) of ``values`` (nearest rank)."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def sleeps(seconds: float, nap: float = 0.001) -> None:
    """Sleep ``nap`` [s] over and over; print the oversleep figures."""
    late: list[float] = []
    start = time.perf_counter()
    end = start + seconds
    while True:
        t = time.perf_counter()
        if t >= end:
            break
        time.sleep(nap)
        late.append(time.perf_counter() - t - nap)
    wall = time.perf_counter() - start
    lost = sum(x for x in late if x > STALL)
    stalls = sum(1 for x in late if x > STALL)
    print(f'  {nap * 1e3:g} ms sleeps, {len(late)} over {wall:.0f} s: oversleep p50 '
          f'{percentile(late, 0.5) * 1e3:.3f} ms, p99 {percentile(late, 0.99) * 1e3:.3f} ms, '
          f'p99.9 {percentile(late, 0.999) * 1e3:.3f} ms, max {max(late) * 1e3:.1f} ms')
    print(f'  stalls > {STALL * 1e3:g} ms: {stalls / wall:.2f} per second, '
          f'{lost / wall * 100:.1f} % of wall time lost in them')


def empty_loop(cycles: int, priority: int) -> None:
    """Run the control loop with an empty step; print its lateness figures."""
    lines: list[str] = []
    loop = ControlLoop(lambda: None, 0.005, priority, log=lines.append, record=True)
    stats = loop.run(cycles)
    late = stats.lateness
    label = 'SCHED_FIFO' if stats.realtime else 'default scheduler'
    print(f'  {lines[0]}')
    print(f'  empty 5 ms loop ({label}, {stats.cycles} cycles): lateness p50 '
          f'{percentile(late, 0.5) * 1e3:.3f} ms, p99 {percentile(late, 0.99) * 1e3:.3f} ms, '
          f'max {max(late) * 1e3:.1f} ms, overruns {stats.overruns}')


def main() -> int:
    """Run the probes."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--cycles', type=int, default=2000)
    parser.add_argument('--priority', type=int, default=80)
    args = parser.parse_args()
    print(f'machine: {platform.machine()}, nproc {os.cpu_count()}, '
          f'{platform.platform()}, Python {platform.python_version()}, load average '
          f'{os.getloadavg()[0]:.2f}')
    sleeps(args.seconds)
    empty_loop(args.cycles, 0)
    empty_loop(args.cycles, args.priority)
    return 0


if __name__ == '__main__':
    sys.exit(main())
