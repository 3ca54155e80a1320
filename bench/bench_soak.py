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
Soak benchmark: the HIL chain under a random joystick-like command for a long sim time.

Hand-stepped and ROS-free (the free gait's targets -> the bridge's controller -> emulated
boards on a virtual CAN bus -> PyBullet, as ``test/test_hil.py``), so it runs faster than
real time.  The command: a new random (v, omega) every 2-6 s (v in [-0.3, 0.4] m/s, omega in
[-0.4, 0.4] rad/s, one in five a stop), approached with joystick-like ramps.  Printed every
sim minute and at the end: faults, non-finite joint states, resident memory, and the
odometry drift (the bridge's wheel odometry and the integral of the restricted command,
each against the physics' ground truth: end error, path length, heading error).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
import random
import resource
import time

from bench_faults import GAIT_PERIOD, make_chain

from chariot_hw.snapshot import Mode
from chariot_model.odometry import Pose2D

RAMP = 1.0           # [m/s^2] and [rad/s^2]: joystick-like changes


def rss_mb() -> float:
    """Return the current resident set size [MB] (Linux /proc)."""
    for line in Path('/proc/self/status').read_text(encoding='utf-8').splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class JoystickCommand:
    """
    The soak's random command: a new goal every 2-6 s, one in five a stop, ramped.

    v in [-0.3, 0.4] m/s, omega in [-0.4, 0.4] rad/s, approached at ``RAMP`` like a thumb
    stick; :meth:`step` advances it by ``dt`` [s] at sim time ``t`` and returns (v, omega).
    """

    def __init__(self, rng: random.Random) -> None:
        """Start at rest; draws come from ``rng``."""
        self.rng = rng
        self.v = self.omega = self.goal_v = self.goal_w = 0.0
        self.next_change = 0.0

    def step(self, t: float, dt: float) -> tuple[float, float]:
        """Return the command at sim time ``t``, ``dt`` after the previous call."""
        rng = self.rng
        if t >= self.next_change:
            self.next_change = t + rng.uniform(2.0, 6.0)
            stop = rng.random() < 0.2
            self.goal_v = 0.0 if stop else rng.uniform(-0.3, 0.4)
            self.goal_w = 0.0 if stop else rng.uniform(-0.4, 0.4)
        self.v += max(-RAMP * dt, min(RAMP * dt, self.goal_v - self.v))
        self.omega += max(-RAMP * dt, min(RAMP * dt, self.goal_w - self.omega))
        return self.v, self.omega


def main() -> None:
    """Run the soak and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--minutes', type=float, default=30.0, help='sim minutes')
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    chain = make_chain()
    ctrl, sim = chain.ctrl, chain.sim
    robot = ctrl.robot
    names = list(robot.leg_names)
    per_cycle = round(GAIT_PERIOD / ctrl.config.control_period)
    steps = round(ctrl.config.control_period / sim.params.physics_dt)
    command = JoystickCommand(rng)
    dead = Pose2D(0.0, 0.0, 0.0)
    start = sim.base()
    origin = Pose2D(start.position[0], start.position[1], start.yaw)
    path, nonfinite, sent = 0.0, 0, 0
    wall0 = time.perf_counter()
    mem0 = rss_mb()
    try:
        total = round(args.minutes * 60.0 / GAIT_PERIOD)
        for k in range(total):
            v, omega = command.step(k * GAIT_PERIOD, GAIT_PERIOD)
            out = chain.gait.step(v, omega, GAIT_PERIOD)
            dead = dead.integrate(out.v, out.omega, GAIT_PERIOD)
            path += abs(out.v) * GAIT_PERIOD
            sent += 1
            ctrl.offer_targets(names, [(leg.x, leg.y, leg.z - robot.wheel_radius)
                                       for leg in out.legs],
                               [(leg.vx, leg.vy, leg.vz) for leg in out.legs], sequence=sent)
            ctrl.offer_wheels(out.v, out.omega)
            for _ in range(per_cycle):
                snap = ctrl.step()
                for _ in range(steps):
                    chain.hil.step()
            if not all(math.isfinite(q) for q in snap.position + snap.velocity + snap.effort):
                nonfinite += 1
            if (k + 1) % round(60.0 / GAIT_PERIOD) == 0 or k + 1 == total:
                base = sim.base()
                truth = Pose2D(base.position[0], base.position[1], base.yaw).relative_to(origin)
                gx, gy, gyaw = truth.x, truth.y, truth.yaw
                odom = snap.odom
                print(f'{(k + 1) * GAIT_PERIOD / 60.0:5.1f} min: mode {snap.mode.value}, '
                      f'faults {ctrl.counters.faults}, non-finite {nonfinite}, rss '
                      f'{rss_mb():.1f} MB (start {mem0:.1f}), path {path:.1f} m, wheel odom '
                      f'end error {math.hypot(odom.x - gx, odom.y - gy):.2f} m heading '
                      f'{math.degrees(math.remainder(odom.yaw - gyaw, math.tau)):+.1f} deg, '
                      f'command integral end error {math.hypot(dead.x - gx, dead.y - gy):.2f} '
                      f'm heading {math.degrees(math.remainder(dead.yaw - gyaw, math.tau)):+.1f}'
                      f' deg, tilt {math.degrees(base.tilt):.2f} deg, wall '
                      f'{time.perf_counter() - wall0:.0f} s', flush=True)
                if snap.mode is not Mode.ACTIVE:
                    print(f'left ACTIVE: {snap.reason}')
                    break
    finally:
        for bus in chain.buses:
            bus.shutdown()
        sim.close()


if __name__ == '__main__':
    main()
