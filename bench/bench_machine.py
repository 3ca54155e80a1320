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
- two processes doing the same at once: how many of one's stalls overlap the other's (on an
  otherwise idle 2-core machine, overlapping stalls mean the whole machine was paused);
- the bridge's own :class:`chariot_hw.loop.ControlLoop` at 5 ms with an empty step, without
  and with SCHED_FIFO: lateness after the absolute deadline, p50 / p99 / max.

On a real-time computer (PREEMPT_RT, isolated cores) the p99 figures are tens of
microseconds; a virtual machine that steals its vCPUs shows milliseconds.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import platform
import subprocess
import sys
import tempfile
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


def record_stalls(seconds: float, path: Path, nap: float = 0.001, stall: float = STALL) -> None:
    """
    Sleep ``nap`` over and over for ``seconds``; write the stalls as JSON.

    A stall is a wake-up more than ``stall`` [s] late, written as its (start, end) on
    ``time.monotonic``, which other processes of this machine share.
    """
    stalls = []
    last = time.monotonic()
    end = last + seconds
    while last < end:
        time.sleep(nap)
        now = time.monotonic()
        if now - last > nap + stall:
            stalls.append((last, now))
        last = now
    path.write_text(json.dumps(stalls), encoding='utf-8')


def shared_stalls(seconds: float) -> None:
    """Record stalls in two processes at once; print how many coincide."""
    with tempfile.TemporaryDirectory() as tmp:
        paths = [Path(tmp) / f'stalls{k}.json' for k in range(2)]
        procs = [subprocess.Popen([sys.executable, __file__, '--seconds', str(seconds),
                                   '--record-stalls', str(path)]) for path in paths]
        for proc in procs:
            proc.wait()
        first, second = (json.loads(path.read_text(encoding='utf-8')) for path in paths)
    both = sum(1 for a in first if any(min(a[1], b[1]) > max(a[0], b[0]) for b in second))
    print(f'  two processes sleeping side by side: {len(first)} and {len(second)} stalls > '
          f'{STALL * 1e3:g} ms; {both} of the first {len(first)} overlap one of the second '
          '(the whole machine paused)')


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
    parser.add_argument('--record-stalls', type=Path, help=argparse.SUPPRESS)
    parser.add_argument('--stall-ms', type=float, default=STALL * 1e3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.record_stalls is not None:          # a sentinel (shared_stalls, bench_gait_node)
        record_stalls(args.seconds, args.record_stalls, stall=args.stall_ms * 1e-3)
        return 0
    print(f'machine: {platform.machine()}, nproc {os.cpu_count()}, '
          f'{platform.platform()}, Python {platform.python_version()}, load average '
          f'{os.getloadavg()[0]:.2f}')
    sleeps(args.seconds)
    shared_stalls(args.seconds)
    empty_loop(args.cycles, 0)
    empty_loop(args.cycles, args.priority)
    return 0


if __name__ == '__main__':
    sys.exit(main())
