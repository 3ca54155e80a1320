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
Speed of gait + PyBullet physics, headless (target: >= 5x real time at 1 ms physics).

Runs the ROS-free pybullet engine (free gait every 30 ms, physics every 1 ms) for 20 s of sim
time on flat ground and 10 s on rough ground; prints the real-time factor and the cost of one
physics step (including the kinematics and joint control), with the machine named, beside a
reference workload (bench_gait's fixed Python arithmetic) timed in the same run, so the ratio
travels to other machines.  Each step's cost is split into PyBullet's own ``stepSimulation``
and the rest (the gait, the sim's control in Python and its other PyBullet calls).  The
target is judged in real time and in references (the step cost it allows over the reference's
median on the quiet runs it was set against), since this VM's speed moves from run to run.
"""

import math
import os
import platform
import statistics
import time
from types import ModuleType
from typing import Any

from bench_gait import QUIET_REFERENCE, reference_work

from chariot_gait.config import load_config
from chariot_model.resources import default_config_path
from chariot_sim.params import SimParams
from chariot_sim.pybullet_engine import PyBulletEngine

DT = 0.03


class TimedPyBullet:
    """The pybullet module with ``stepSimulation`` timed (every other name as the module's)."""

    def __init__(self, module: ModuleType) -> None:
        """Copy the module's names (plain attribute lookups, no per-call indirection)."""
        self.__dict__.update(vars(module))
        del self.__dict__['stepSimulation']
        self._step = module.stepSimulation
        self.seconds = 0.0        # [s] spent in stepSimulation

    def stepSimulation(self, **kwargs: Any) -> Any:  # noqa: N802 (pybullet's name)
        """Step the physics, adding the time spent to :attr:`seconds`."""
        start = time.perf_counter()
        out = self._step(**kwargs)
        self.seconds += time.perf_counter() - start
        return out


def run(terrain: str, seconds: float) -> tuple[float, float, float, float]:
    """
    Return the real-time factor, us per step, the CPU-time factor, us per step in PyBullet.

    Of a straight-and-turn drive; the CPU-time factor counts only this process' own CPU time
    (other load on a shared machine stalls the wall clock, much less the CPU time); the last
    figure is the time in PyBullet's ``stepSimulation`` alone.
    """
    cfg = load_config(default_config_path())
    engine = PyBulletEngine(cfg, 'free', SimParams(terrain=terrain))
    timed = TimedPyBullet(engine.sim._p)
    engine.sim._p = timed
    cycles = round(seconds / DT)
    steps = cycles * round(DT / engine.sim.params.physics_dt)
    start, cpu = time.perf_counter(), time.process_time()
    for k in range(cycles):
        t = k * DT
        engine.step(0.2, 0.0 if t < 0.5 * seconds else 0.1, DT)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    engine.close()
    return seconds / wall, 1e6 * wall / steps, seconds / cpu, 1e6 * timed.seconds / steps


TARGET_RTF = 5.0                 # [x real time] at 1 ms physics steps
# the target as a step cost in references, over bench_gait's quiet reference (its
# QUIET_REFERENCE), so a slower machine is judged by the same ratio
LIMIT_IN_REFERENCES = 1e-3 / TARGET_RTF / QUIET_REFERENCE


def reference(runs: int = 2000) -> float:
    """Return the median time [us] of bench_gait's reference workload."""
    samples = []
    for _ in range(runs):
        start = time.perf_counter()
        reference_work()
        samples.append(time.perf_counter() - start)
    return 1e6 * statistics.median(samples)


def main() -> None:
    """Print the figures."""
    print(f'machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus, '
          f'python {platform.python_version()}')
    refs = [reference()]
    for terrain, seconds in (('flat', 20.0), ('rough', 10.0)):
        rtf, cost, cpu_rtf, stepping = run(terrain, seconds)
        refs.append(reference())
        verdict = 'ok' if rtf >= TARGET_RTF else 'BELOW TARGET'
        in_refs = cost / statistics.median(refs)
        limit = LIMIT_IN_REFERENCES
        print(f'gait + physics, {terrain:5s}: real-time factor {rtf:5.1f}x (target >= '
              f'{TARGET_RTF:g}x, {verdict}), {cost:6.1f} us per 1 ms physics step '
              f'({in_refs:.1f} references, target <= {limit:.1f}: '
              f'{"ok" if in_refs <= limit else "BELOW TARGET"}; PyBullet stepSimulation '
              f'{stepping:.1f} us, the rest {cost - stepping:.1f} us); on CPU time '
              f'{cpu_rtf:.1f}x')
        assert math.isfinite(rtf)
    print(f'reference workload (fixed arithmetic, before and after each run): median '
          f'{statistics.median(refs):.1f} us (runs {", ".join(f"{r:.1f}" for r in refs)})')


if __name__ == '__main__':
    main()
