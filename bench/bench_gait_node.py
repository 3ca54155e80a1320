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
process and, from this one, publishes cmd_vel at 33 Hz for 30 s, flipping between
+0.02 m/s and -0.02 m/s.  At that speed no foot reaches its workspace limit, so the free gait
never restricts and cmd_vel_limited equals the command: the latency of a command is the time
from its publication to the first cmd_vel_limited with its value.  Meanwhile the node's CPU
time and resident memory are read from /proc/<pid>/stat and /proc/<pid>/status.
Targets: latency p99 <= 5 ms, CPU <= 10 % of one core, RSS <= 150 MB.  The same measurement
of a trivial echo node (bench/echo_node.py) shows the floor of rclpy and Fast DDS here.

A sentinel process (``bench_machine.py --record-stalls``) sleeps 1 ms at a time meanwhile,
free to run on any CPU; a command during which it woke more than 2 ms late overlapped a
moment when no CPU was free for it (on an idle VM: the host stopping the vCPUs).  Besides the
figures over all commands, the report gives them over the commands that no such pause
touched.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import math
import os
from pathlib import Path
import platform
import signal
import statistics
import subprocess
import sys
import tempfile
import time

DOMAIN_ID = 88
RATE = 33.0          # [Hz] command rate
DURATION = 30.0      # [s]
SPEED = 0.02         # [m/s]
ROOT = Path(__file__).resolve().parent.parent
SENTINEL_STALL = 0.002  # [s] a sentinel wake-up this late marks a machine pause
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


@dataclass
class Figures:
    """What one measured node did."""

    latencies: list[float]        # [s] per command; inf: no answer within its period
    paused: list[bool]            # per command: the sentinel saw the machine pause meanwhile
    cpu_share: float
    rss_mb: float
    peak_mb: float
    watched: int = 0              # gait_state / foot_markers messages received


def measure(command: list[str], name: str, watch: bool = False) -> Figures | None:
    """
    Start ``command`` as the node under test and measure it (None if it did not come up).

    ``watch``: also subscribe to ``gait_state`` and ``foot_markers``, as ``ros2 topic echo``
    and RViz would (the node builds them only while watched).
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist, TwistStamped
    from rclpy.executors import SingleThreadedExecutor
    from visualization_msgs.msg import MarkerArray

    env = dict(os.environ, **DDS)
    node = subprocess.Popen(command, cwd=ROOT, env=env)
    stall_log = Path(tempfile.mkdtemp()) / 'stalls.json'
    sentinel = None
    rclpy.init()
    probe = rclpy.create_node(f'bench_{name}')
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    received: list[tuple[float, float]] = []
    probe.create_subscription(
        TwistStamped, 'cmd_vel_limited',
        lambda msg: received.append((time.monotonic(), msg.twist.linear.x)), 100)
    pub = probe.create_publisher(Twist, 'cmd_vel', 10)
    watched: list[object] = []
    if watch:
        probe.create_subscription(DiagnosticArray, 'gait_state', watched.append, 10)
        probe.create_subscription(MarkerArray, 'foot_markers', watched.append, 10)
    try:
        end = time.monotonic() + 20.0
        while not received and time.monotonic() < end and node.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        if not received:
            return None
        while pub.get_subscription_count() < 1:
            executor.spin_once(timeout_sec=0.05)
        sentinel = subprocess.Popen(
            [sys.executable, str(ROOT / 'bench' / 'bench_machine.py'), '--record-stalls',
             str(stall_log), '--seconds', str(DURATION + 1.0), '--stall-ms',
             str(SENTINEL_STALL * 1e3)])
        sent = 0
        latencies: list[float] = []
        windows: list[tuple[float, float]] = []      # per command: publish .. answer/deadline
        period = 1.0 / RATE
        cpu0, wall0 = cpu_seconds(node.pid), time.monotonic()
        start = time.monotonic()
        while time.monotonic() - start < DURATION:
            v = SPEED if sent % 2 == 0 else -SPEED
            msg = Twist()
            msg.linear.x = v
            t_pub = time.monotonic()
            mark = len(received)
            pub.publish(msg)
            deadline = start + (sent + 1) * period
            answered_at = None
            while time.monotonic() < deadline:
                executor.spin_once(timeout_sec=max(0.0, deadline - time.monotonic()))
                if answered_at is None:
                    answered_at = next((t_rx for t_rx, value in received[mark:] if value == v),
                                       None)
            latencies.append(math.inf if answered_at is None else answered_at - t_pub)
            windows.append((t_pub, deadline if answered_at is None else answered_at))
            sent += 1
        cpu1, wall1 = cpu_seconds(node.pid), time.monotonic()
        mem = memory_kib(node.pid)
        sentinel.wait(10.0)
        stalls = json.loads(stall_log.read_text(encoding='utf-8'))
        paused = [any(min(b, s1) > max(a, s0) for s0, s1 in stalls) for a, b in windows]
    finally:
        if sentinel is not None and sentinel.poll() is None:
            sentinel.kill()
        probe.destroy_node()
        rclpy.try_shutdown()
        node.send_signal(signal.SIGINT)
        try:
            node.wait(10)
        except subprocess.TimeoutExpired:
            node.kill()
    return Figures(latencies, paused, (cpu1 - cpu0) / (wall1 - wall0),
                   mem['VmRSS'] / 1024, mem['VmHWM'] / 1024, len(watched))


def report(label: str, figures: Figures) -> None:
    """Print the figures of one node."""
    sent = len(figures.latencies)
    lat = [x for x in figures.latencies if math.isfinite(x)]
    missed = sent - len(lat)
    med, p99 = statistics.median(lat), percentile(lat, 0.99)
    # a command not answered within its period counts as slower than the period
    p99_all = percentile(figures.latencies, 0.99)
    print(f'{label}: {sent} commands at {RATE:.0f} Hz over {DURATION:.0f} s, '
          f'answered {len(lat)}, missed {missed} (no answer within one command period)')
    print(f'  latency cmd_vel -> cmd_vel_limited: median {med * 1e3:.2f} ms, p99 '
          f'{p99 * 1e3:.2f} ms, max {max(lat) * 1e3:.2f} ms over answered commands; p99 over '
          f'all commands {p99_all * 1e3:.2f} ms (target p99 <= 5 ms)')
    clear = [x for x, hit in zip(figures.latencies, figures.paused, strict=True) if not hit]
    hits = sum(figures.paused)
    print(f'  the machine paused (sentinel woke > {SENTINEL_STALL * 1e3:g} ms late) during '
          f'{hits} of {sent} commands; over the other {len(clear)}: median '
          f'{statistics.median(clear) * 1e3:.2f} ms, p99 {percentile(clear, 0.99) * 1e3:.2f} ms '
          f'(unanswered counted as infinite)')
    print(f'  CPU {figures.cpu_share * 100:.1f} % of one core (target <= 10 %), RSS '
          f'{figures.rss_mb:.1f} MB, peak {figures.peak_mb:.1f} MB (target <= 150 MB)')
    if figures.watched:
        print(f'  {figures.watched} gait_state / foot_markers messages received meanwhile')


def main() -> int:
    """Run the benchmark and print its figures; exit code 1 if it could not run."""
    os.environ.update(DDS)
    print(f'machine: {platform.machine()} {platform.processor() or "?"}, nproc '
          f'{os.cpu_count()}, Python {platform.python_version()}, load average '
          f'{os.getloadavg()[0]:.2f}')
    command = [sys.executable, '-m', 'chariot_ros.gait_node', '--ros-args',
               '--params-file', str(ROOT / 'config' / 'chariot3.yaml'), '--log-level', 'warn']
    gait = measure(command, 'gait_node')
    if gait is None:
        print('gait node did not come up')
        return 1
    report('gait node (nobody on gait_state / foot_markers)', gait)
    watched = measure(command, 'gait_node_watched', watch=True)
    if watched is None:
        print('gait node did not come up')
        return 1
    report('gait node with gait_state and foot_markers watched', watched)
    echo = measure([sys.executable, str(ROOT / 'bench' / 'echo_node.py')], 'echo')
    if echo is None:
        print('echo node did not come up')
        return 1
    report('baseline: trivial rclpy echo node (the floor of rclpy + Fast DDS here)', echo)
    return 0


if __name__ == '__main__':
    sys.exit(main())
