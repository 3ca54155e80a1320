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
Gait node across processes: command-to-output latency, CPU share and memory.

Starts the gait node (``python -m chariot_ros.gait_node``, config/chariot3.yaml) in its own
process and, from this one, publishes cmd_vel at 33 Hz for ~10 s, flipping between
+0.02 m/s and -0.02 m/s.  At that speed no foot reaches its workspace limit, so the free gait
never restricts and cmd_vel_limited equals the command: the latency of a command is the time
from its publication to the first cmd_vel_limited with its value.  Meanwhile the node's CPU
time and resident memory are read from /proc/<pid>/stat and /proc/<pid>/status.
Targets: latency p99 <= 5 ms, CPU <= 10 % of one core, RSS <= 150 MB.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import platform
import signal
import statistics
import subprocess
import sys
import time

DOMAIN_ID = 88
RATE = 33.0          # [Hz] command rate
DURATION = 10.0      # [s]
SPEED = 0.02         # [m/s]
ROOT = Path(__file__).resolve().parent.parent
DDS = {'FASTDDS_BUILTIN_TRANSPORTS': 'SHM', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
       'ROS_DOMAIN_ID': str(DOMAIN_ID)}


def cpu_seconds(pid: int) -> float:
    """Return user + system CPU time [s] of a process (/proc/<pid>/stat)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def memory_kib(pid: int) -> dict[str, int]:
    """Return VmRSS and VmHWM [KiB] of a process (/proc/<pid>/status)."""
    values = {}
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        key, _, rest = line.partition(':')
        if key in ('VmRSS', 'VmHWM'):
            values[key] = int(rest.split()[0])
    return values


def percentile(samples: list[float], q: float) -> float:
    """Return the q-quantile (0..1) of the samples, nearest rank."""
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))]


def main() -> int:
    """Run the benchmark and print its figures; exit code 1 if it could not run."""
    os.environ.update(DDS)
    import rclpy
    from geometry_msgs.msg import Twist, TwistStamped
    from rclpy.executors import SingleThreadedExecutor

    print(f'machine: {platform.machine()} {platform.processor() or "?"}, nproc '
          f'{os.cpu_count()}, Python {platform.python_version()}')
    env = dict(os.environ, **DDS)
    node = subprocess.Popen(
        [sys.executable, '-m', 'chariot_ros.gait_node', '--ros-args', '--params-file',
         str(ROOT / 'config' / 'chariot3.yaml'), '--log-level', 'warn'], cwd=ROOT, env=env)
    rclpy.init()
    probe = rclpy.create_node('bench_gait_node')
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    received: list[tuple[float, float]] = []
    probe.create_subscription(
        TwistStamped, 'cmd_vel_limited',
        lambda msg: received.append((time.perf_counter(), msg.twist.linear.x)), 100)
    pub = probe.create_publisher(Twist, 'cmd_vel', 10)
    try:
        end = time.monotonic() + 20.0
        while not received and time.monotonic() < end and node.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        if not received:
            print('gait node did not come up')
            return 1
        while pub.get_subscription_count() < 1:
            executor.spin_once(timeout_sec=0.05)
        sent: list[tuple[float, float]] = []
        latencies: list[float] = []
        period = 1.0 / RATE
        cpu0, wall0 = cpu_seconds(node.pid), time.monotonic()
        start = time.perf_counter()
        k = 0
        while time.perf_counter() - start < DURATION:
            v = SPEED if k % 2 == 0 else -SPEED
            msg = Twist()
            msg.linear.x = v
            t_pub = time.perf_counter()
            mark = len(received)
            pub.publish(msg)
            sent.append((t_pub, v))
            deadline = start + (k + 1) * period
            answered = False
            while time.perf_counter() < deadline:
                executor.spin_once(timeout_sec=max(0.0, deadline - time.perf_counter()))
                if not answered:
                    for t_rx, value in received[mark:]:
                        if value == v:
                            latencies.append(t_rx - t_pub)
                            answered = True
                            break
            k += 1
        cpu1, wall1 = cpu_seconds(node.pid), time.monotonic()
        mem = memory_kib(node.pid)
    finally:
        probe.destroy_node()
        rclpy.try_shutdown()
        node.send_signal(signal.SIGINT)
        try:
            node.wait(10)
        except subprocess.TimeoutExpired:
            node.kill()
    cpu_share = (cpu1 - cpu0) / (wall1 - wall0)
    missed = len(sent) - len(latencies)
    med, p99 = statistics.median(latencies), percentile(latencies, 0.99)
    # a command not answered within its period counts as slower than the period
    p99_all = percentile(latencies + [math.inf] * missed, 0.99)
    print(f'commands: {len(sent)} at {RATE:.0f} Hz over {DURATION:.0f} s, answered '
          f'{len(latencies)}, missed {missed} (no answer within one command period)')
    print(f'latency cmd_vel -> cmd_vel_limited: median {med * 1e3:.2f} ms, '
          f'p99 {p99 * 1e3:.2f} ms, max {max(latencies) * 1e3:.2f} ms over answered commands; '
          f'p99 over all commands {p99_all * 1e3:.2f} ms (target p99 <= 5 ms)')
    print(f'gait node CPU: {cpu_share * 100:.1f} % of one core (target <= 10 %)')
    print(f'gait node memory: RSS {mem["VmRSS"] / 1024:.1f} MB, peak {mem["VmHWM"] / 1024:.1f} '
          'MB (target <= 150 MB)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
