#!/usr/bin/env python3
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
Soak over DDS: chariot-hil and the gait node as an operator runs them, for a long sim time.

The processes of ``test/test_hil.py``'s chain (``python -m chariot_ros.hil_node`` and
``python -m chariot_ros.gait_node``, config/chariot3.yaml, ``use_sim_time``), and from this
process the soak's random joystick-like command (:class:`bench_soak.JoystickCommand`, on the
sim time of /clock) on cmd_vel at 33 Hz of the wall clock.  chariot-hil runs at most at real
time, so 30 sim minutes take at least 30 minutes.  Printed every sim minute and at the end:
the bridge's faults (``bridge_mode`` changes to ``safe``, ERROR statuses on /diagnostics),
non-finite joint states, the resident memory of both processes, and the odometry drift (the
bridge's wheel odometry on ``wheel_odom`` and the integral of cmd_vel_limited, each against
the physics' ground truth on ``odom``: end error, path length, heading error).
``make bench`` runs 3 sim minutes; the half-hour soak is ``bench/bench_soak_dds.py --minutes 30``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
import random
import subprocess
import sys
import tempfile
import time
from typing import Any

from bench_gait_node import memory_kib
from bench_isolation_dds import stop_stack
from bench_soak import JoystickCommand
from diagnostic_msgs.msg import DiagnosticStatus

from chariot_model.odometry import Pose2D, quaternion_tilt, quaternion_yaw

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'
RATE = 33.0              # [Hz] cmd_vel, wall clock
BRIDGE_STATUS = 'hw_bridge: bridge'


def stamp_s(msg: Any) -> float:
    """Return a message's header stamp [s]."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def planar(msg: Any) -> Pose2D:
    """Return an Odometry message's pose as (x, y, yaw)."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return Pose2D(p.x, p.y, quaternion_yaw(q.x, q.y, q.z, q.w))


def tilt_deg(msg: Any) -> float:
    """Return the angle [deg] between the body's z axis and the vertical."""
    q = msg.pose.pose.orientation
    return math.degrees(quaternion_tilt(q.x, q.y, q.z, q.w))


@dataclass
class Watch:
    """What the probe heard."""

    truth: Any = None                     # newest odom (ground truth)
    truth0: Pose2D | None = None
    wheels: Any = None                    # newest wheel_odom
    wheels0: Pose2D | None = None
    path: float = 0.0                     # [m] ground-truth path length
    tilt_max: float = 0.0                 # [deg]
    nonfinite: int = 0                    # joint_states with a non-finite value
    joint_states: int = 0
    safe_entries: int = 0                 # bridge_mode -> safe
    modes: list[str] = field(default_factory=list)
    errors: int = 0                       # ERROR statuses of the bridge
    last_error: str = ''
    dead: Pose2D = field(default_factory=lambda: Pose2D(0.0, 0.0, 0.0))
    limited_last: Any = None              # previous cmd_vel_limited (its v, omega, stamp)
    limited_count: int = 0

    def on_truth(self, msg: Any) -> None:
        """Take a ground-truth odometry message."""
        if self.truth is not None:
            a, b = self.truth.pose.pose.position, msg.pose.pose.position
            self.path += math.hypot(b.x - a.x, b.y - a.y)
        else:
            self.truth0 = planar(msg)
        self.truth = msg
        self.tilt_max = max(self.tilt_max, tilt_deg(msg))

    def on_wheels(self, msg: Any) -> None:
        """Take a wheel-odometry message of the bridge."""
        if self.wheels0 is None:
            self.wheels0 = planar(msg)
        self.wheels = msg

    def on_joints(self, msg: Any) -> None:
        """Count joint states with a non-finite value."""
        self.joint_states += 1
        if not all(math.isfinite(v) for v in (*msg.position, *msg.velocity, *msg.effort)):
            self.nonfinite += 1

    def on_mode(self, msg: Any) -> None:
        """Count the bridge's entries into its safe state."""
        safe = msg.data.split(' ', 1)[0] == 'safe'     # 'safe' or 'safe (out: fl)'
        if safe and (not self.modes or self.modes[-1].split(' ', 1)[0] != 'safe'):
            self.safe_entries += 1
        self.modes.append(msg.data)

    def on_diagnostics(self, msg: Any) -> None:
        """Count the bridge's ERROR statuses."""
        for status in msg.status:
            if status.name == BRIDGE_STATUS and status.level == DiagnosticStatus.ERROR:
                self.errors += 1
                self.last_error = status.message

    def on_limited(self, msg: Any) -> None:
        """Integrate the restricted command over its stamps (dead reckoning)."""
        last = self.limited_last
        if last is not None and self.truth0 is not None:
            dt = stamp_s(msg) - stamp_s(last)
            if 0.0 < dt < 1.0:
                self.dead = self.dead.integrate(last.twist.linear.x, last.twist.angular.z, dt)
        self.limited_last = msg
        self.limited_count += 1


def rss_mb(pid: int) -> float:
    """Return a process's resident memory [MB]."""
    return memory_kib(pid).get('VmRSS', 0) / 1024.0


def main() -> int:
    """Run the soak and print its figures; non-zero exit on a fault, NaN or a dead process."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--minutes', type=float, default=3.0,
                        help='sim minutes (3 in make bench; the soak of issue 10: 30)')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--domain', type=int, default=33, help='ROS_DOMAIN_ID')
    args = parser.parse_args()
    os.environ.update({'FASTDDS_BUILTIN_TRANSPORTS': 'SHM',
                       'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                       'ROS_DOMAIN_ID': str(args.domain)})
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist, TwistStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    logs = Path(tempfile.mkdtemp(prefix='soak_dds_'))
    procs = {}
    for name, module in (('hil', 'chariot_ros.hil_node'), ('gait', 'chariot_ros.gait_node')):
        with (logs / f'{name}.log').open('wb') as out:
            procs[name] = subprocess.Popen(
                [sys.executable, '-m', module, '--ros-args', '--params-file', str(CONFIG),
                 '-p', 'use_sim_time:=true'], cwd=ROOT, env=dict(os.environ), stdout=out,
                stderr=subprocess.STDOUT)
    print(f'machine: {os.uname().machine}, {os.cpu_count()} cpus; logs in {logs}', flush=True)
    rclpy.init()
    node = rclpy.create_node('soak_probe')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    watch = Watch()
    node.create_subscription(Odometry, 'odom', watch.on_truth, 100)
    node.create_subscription(Odometry, 'wheel_odom', watch.on_wheels, 100)
    node.create_subscription(JointState, 'joint_states', watch.on_joints, 100)
    node.create_subscription(DiagnosticArray, '/diagnostics', watch.on_diagnostics, 100)
    node.create_subscription(TwistStamped, 'cmd_vel_limited', watch.on_limited, 100)
    node.create_subscription(String, 'bridge_mode', watch.on_mode, QoSProfile(
        depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    pub = node.create_publisher(Twist, 'cmd_vel', 10)
    command = JoystickCommand(random.Random(args.seed))
    alive = True
    try:
        end_up = time.monotonic() + 60.0
        while (watch.truth is None or watch.wheels is None) and time.monotonic() < end_up:
            executor.spin_once(timeout_sec=0.05)
        if watch.truth is None or watch.wheels is None:
            print('chariot-hil / gait node did not come up; see ' + str(logs))
            return 1
        mem0 = {name: rss_mb(p.pid) for name, p in procs.items()}
        t_start = stamp_s(watch.truth)
        t_last = t_start
        wall0 = time.monotonic()
        next_pub = time.monotonic()
        next_report = 1
        while True:
            now = time.monotonic()
            if now >= next_pub:
                t = stamp_s(watch.truth)
                v, omega = command.step(t - t_start, max(0.0, t - t_last))
                t_last = t
                msg = Twist()
                msg.linear.x, msg.angular.z = v, omega
                pub.publish(msg)
                next_pub += 1.0 / RATE
            executor.spin_once(timeout_sec=max(0.0, min(0.01, next_pub - time.monotonic())))
            alive = all(p.poll() is None for p in procs.values())
            elapsed = stamp_s(watch.truth) - t_start
            if elapsed >= 60.0 * next_report or not alive or elapsed >= 60.0 * args.minutes:
                truth = planar(watch.truth).relative_to(watch.truth0)
                wheels = planar(watch.wheels).relative_to(watch.wheels0)
                dead = watch.dead
                mem = ', '.join(f'{name} {rss_mb(p.pid):.1f} MB (start {mem0[name]:.1f})'
                                for name, p in procs.items() if p.poll() is None)
                print(f'{elapsed / 60.0:5.1f} min: bridge safe entries {watch.safe_entries}, '
                      f'ERROR statuses {watch.errors}, non-finite joint states '
                      f'{watch.nonfinite}/{watch.joint_states}, rss {mem}, path '
                      f'{watch.path:.1f} m, wheel odom end error '
                      f'{math.hypot(wheels.x - truth.x, wheels.y - truth.y):.2f} m heading '
                      f'{math.degrees(math.remainder(wheels.yaw - truth.yaw, math.tau)):+.1f} '
                      f'deg, command integral end error '
                      f'{math.hypot(dead.x - truth.x, dead.y - truth.y):.2f} m heading '
                      f'{math.degrees(math.remainder(dead.yaw - truth.yaw, math.tau)):+.1f} '
                      f'deg, peak tilt {watch.tilt_max:.2f} deg, sim/wall '
                      f'{elapsed / max(1e-9, time.monotonic() - wall0):.2f}', flush=True)
                next_report += 1
                if watch.last_error:
                    print(f'  bridge ERROR: {watch.last_error}')
                if not alive or elapsed >= 60.0 * args.minutes:
                    break
        failed = not alive or watch.safe_entries or watch.errors or watch.nonfinite
        if not alive:
            print('a process died; see ' + str(logs))
        return 1 if failed else 0
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        stop_stack(list(procs.values()))


if __name__ == '__main__':
    sys.exit(main())
