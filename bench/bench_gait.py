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
Speed of the gait library: one gait step (target p99 <= 100 us) and a 20 s scenario (< 1 s).

Prints median / p99 / max of single free-gait steps on the Fig. 7 profile (constant commands)
and on a joystick-like command that changes every cycle (every step recomputes the momentary
trajectories), the same on ``chariot-sweep``'s joystick family for the paper's rule (``free``)
and the velocity-aware one (``free_va``), each beside the reference workload of this run, and
the wall time of the 20 s kinematic Fig. 7 scenario, with the machine named.
"""

import json
import math
import os
from pathlib import Path
import platform
import statistics
import tempfile
import time

from chariot_gait.config import load_config
from chariot_gait.gait import blended_path, FreeGait
from chariot_gait.velocity_aware import prepare, support_of
from chariot_model.resources import default_config_path
from chariot_sim.scenario import main as scenario_main
from chariot_sim.sweep_families import commands

DT = 0.03
REPEATS = 3          # timed runs of the joystick family per rule
STEP_P99 = 100e-6    # [s] the gait step's target
# [s] the reference workload's median on the quiet runs the target was met against
# (2026-12-15: 32.8-33.0 us): the p99 target in references is STEP_P99 / QUIET_REFERENCE, so
# a slower machine (the same run's reference slower) is judged by the same ratio
QUIET_REFERENCE = 33e-6


def percentiles(samples: list[float]) -> tuple[float, float, float]:
    """Return median, p99 and max of ``samples``."""
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, int(math.ceil(0.99 * len(ordered))) - 1)]
    return statistics.median(ordered), p99, ordered[-1]


def time_steps(gait_name: str, command, cycles: int) -> list[float]:  # noqa: ANN001
    """Time ``cycles`` gait steps [s each] under ``command(k) -> (v, omega)``."""
    cfg = load_config(default_config_path())
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait(gait_name))
    clock = time.perf_counter
    samples = []
    for k in range(cycles):
        v, omega = command(k)
        start = clock()
        gait.step(v, omega, DT)
        samples.append(clock() - start)
    return samples


def reference_work() -> float:
    """Run fixed Python arithmetic costing about one gait step (the machine's own jitter)."""
    total = 0.0
    for i in range(900):
        total += i * 0.5
    return total


def time_reference(cycles: int) -> list[float]:
    """Time ``cycles`` runs of :func:`reference_work` [s each]."""
    clock = time.perf_counter
    samples = []
    for _ in range(cycles):
        start = clock()
        reference_work()
        samples.append(clock() - start)
    return samples


def fig7(k: int) -> tuple[float, float]:
    """Fig. 7 command at cycle ``k`` (repeats every 20 s)."""
    t = (k * DT) % 20.0
    return (0.25, 0.0) if t < 10.0 else (0.10, -math.radians(10.0))


def joystick(k: int) -> tuple[float, float]:
    """Return a command that changes a little every cycle, as a joystick's does."""
    t = k * DT
    return 0.3 + 0.1 * math.sin(0.7 * t), 0.3 * math.sin(0.23 * t)


def joystick_family(runs: int, cycles: int) -> list[tuple[float, float]]:
    """Commands of ``runs`` runs of chariot-sweep's joystick family (seed 0), one after another."""
    out: list[tuple[float, float]] = []
    for index in range(runs):
        out += commands('joystick', 0, index, cycles, DT)
    return out


def main() -> None:
    """Run and print the benchmarks."""
    print(f'machine: {platform.machine()} {platform.processor() or ""} '
          f'{os.cpu_count()} cpus, Python {platform.python_version()}')
    for label, gait_name, command in (('free, Fig. 7 profile', 'free', fig7),
                                      ('free, joystick (new direction each cycle)', 'free',
                                       joystick),
                                      ('creep, Fig. 7 profile', 'creep', fig7)):
        samples = time_steps(gait_name, command, 20000)
        med, p99, worst = percentiles(samples[200:])
        print(f'gait step [{label}]: median {med * 1e6:.1f} us, p99 {p99 * 1e6:.1f} us, '
              f'max {worst * 1e6:.1f} us over {len(samples) - 200} steps (target p99 <= 100 us)')
    med, p99, worst = percentiles(time_reference(20000))
    print(f'reference (fixed arithmetic, no gait): median {med * 1e6:.1f} us, p99 '
          f'{p99 * 1e6:.1f} us, max {worst * 1e6:.1f} us: p99 / median = {p99 / med:.1f} is '
          'the jitter of this machine itself')
    family = joystick_family(10, 2000)
    cfg = load_config(default_config_path())
    va = cfg.gait('free_va')
    start = time.perf_counter()
    bins = prepare([leg.workspace for leg in cfg.robot.legs], cfg.swing,
                   blended_path(cfg.swing, va), va, support_of(cfg.robot))
    print(f'free_va landing tables: {bins} direction bins x {len(cfg.robot.legs)} legs '
          f'tabulated in {time.perf_counter() - start:.2f} s at start-up (once per process)')
    for gait_name in ('free', 'free_va'):
        rows = []
        for _ in range(REPEATS):     # the machine's stalls differ run to run: the median run
            ref = percentiles(time_reference(20000))
            med, p99, worst = percentiles(time_steps(gait_name, family.__getitem__,
                                                     len(family))[200:])
            rows.append((p99, med, worst, ref))
        for p99, med, worst, ref in sorted(rows):
            print(f'gait step [{gait_name}, chariot-sweep joystick family]: median '
                  f'{med * 1e6:.1f} us, '
                  f'p99 {p99 * 1e6:.1f} us, max {worst * 1e6:.1f} us over {len(family) - 200} '
                  f'steps (target p99 <= 100 us); reference median {ref[0] * 1e6:.1f} / p99 '
                  f'{ref[1] * 1e6:.1f} us: median / reference median = {med / ref[0]:.2f}, '
                  f'p99 / reference p99 = {p99 / ref[1]:.1f}')
        p99, med, _, ref = sorted(rows)[len(rows) // 2]
        limit = STEP_P99 / QUIET_REFERENCE
        print(f'gait step [{gait_name}, chariot-sweep joystick family], median of {REPEATS} '
              f'runs: median {med * 1e6:.1f} us, p99 {p99 * 1e6:.1f} us (target p99 <= '
              f'{STEP_P99 * 1e6:.0f} us: {"met" if p99 <= STEP_P99 else "NOT met"}; in '
              f'references of the median, reference here {ref[0] * 1e6:.1f} us, quiet '
              f'{QUIET_REFERENCE * 1e6:.0f} us, <= {limit:.1f}: '
              f'{"met" if p99 / ref[0] <= limit else "NOT met"}), {med / ref[0]:.2f} / '
              f'{p99 / ref[1]:.1f} references')
    runs, totals = [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(5):
            start = time.perf_counter()
            code = scenario_main(['--gait', 'free', '--profile', 'paper-fig7', '--out', out])
            totals.append(time.perf_counter() - start)
            assert code == 0, f'chariot-scenario failed with {code}'
            summary = json.loads((Path(out) / 'summary.json').read_text())
            runs.append(summary['wall_time_s'])
    print(f'20 s Fig. 7 scenario (kinematic): simulation median {statistics.median(runs):.3f} s, '
          f'max {max(runs):.3f} s wall over {len(runs)} runs (target < 1 s); with files and '
          f'plots median {statistics.median(totals):.2f} s')


if __name__ == '__main__':
    main()
