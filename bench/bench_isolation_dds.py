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
Board isolation over DDS: chariot-hil and the gait node walking, a board fault mid-stride.

Per case a fresh ``python -m chariot_ros.hil_node`` and ``python -m chariot_ros.gait_node``
(config/chariot3.yaml, ``use_sim_time``), commanded 0.2 m/s on cmd_vel from this process:
after 3 s of walking the fault goes to ``/sim/inject_fault`` (mid-stride), the command goes
on for ``--after`` (10) s of sim time, then ``clear <board>``, 1 s, ``/hw_bridge/reset``
(retried while refused), 2 s standing (cmd_vel zero) and 3 s walking again.  Printed per
case: the peak tilt over the ``--after`` s (ground truth, ``odom``), whether the isolated
board was named on /diagnostics (``isolated_boards``, the board's ``isolated``), whether any
other board was ever in damping (its ``safe_action``), ``bridge_mode`` as published, the
reset's answer, the fastest leg joint of ``joint_states`` while standing up after the reset
(the bridge's encoder estimate; bound: ``recovery_governor_speed`` x the limit = 7 rad/s),
the tilt after standing up and the distance walked afterwards.  Pass: tilt <= 5 deg, named,
no other board damping, the reset taken, stand-up within 7 rad/s, walking again.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Any

from chariot_model.odometry import quaternion_tilt

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'
CASES = ('silent fl', 'encoder_jump fr knee', 'frozen hl', 'driver_fault hr', 'silent wheels')
TILT_LIMIT = 5.0          # [deg]
RECOVERY_SPEED = 7.0      # [rad/s] recovery_governor_speed 0.7 x robot.joint_speed_max 10
RATE = 33.0               # [Hz] cmd_vel, wall clock


def stamp_s(msg: Any) -> float:
    """Return a message's header stamp [s]."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


@dataclass
class Watch:
    """What the probe heard."""

    odom: list[Any] = field(default_factory=list)
    modes: list[str] = field(default_factory=list)
    named: bool = False               # the injected board isolated on /diagnostics
    others_damping: list[str] = field(default_factory=list)
    board: str = ''
    tilt_max: float = 0.0
    speed_max: float = 0.0            # [rad/s] fastest leg joint of joint_states
    speed_joint: str = ''
    track_tilt: bool = False
    track_speed: bool = False

    def on_odom(self, msg: Any) -> None:
        """Take a ground-truth odometry message."""
        self.odom.append(msg)
        if self.track_tilt:
            q = msg.pose.pose.orientation
            self.tilt_max = max(self.tilt_max,
                                math.degrees(quaternion_tilt(q.x, q.y, q.z, q.w)))

    def on_joints(self, msg: Any) -> None:
        """Track the fastest leg joint while standing up."""
        if not self.track_speed:
            return
        for name, qd in zip(msg.name, msg.velocity, strict=False):
            if not name.startswith('wheel') and abs(qd) > self.speed_max:
                self.speed_max, self.speed_joint = abs(qd), name

    def on_mode(self, msg: Any) -> None:
        """Record bridge_mode."""
        self.modes.append(msg.data)

    def on_diagnostics(self, msg: Any) -> None:
        """Look for the isolated board and for other boards in damping."""
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name == 'hw_bridge: bridge' and values.get('safe_state') == 'damp':
                self.others_damping.append('all (safe_state damp)')
            if not status.name.startswith('hw_bridge: board '):
                continue
            name = status.name.split()[-1]
            if name == self.board and values.get('isolated') == 'True':
                self.named = True
            elif name != self.board and values.get('safe_action') in ('damp', 'isolated'):
                self.others_damping.append(name)

    def tilt_now(self) -> float:
        """Return the tilt [deg] of the newest odometry."""
        q = self.odom[-1].pose.pose.orientation
        return math.degrees(quaternion_tilt(q.x, q.y, q.z, q.w))

    def xy(self) -> tuple[float, float]:
        """Return the newest position."""
        p = self.odom[-1].pose.pose.position
        return p.x, p.y


ROBOTS = {'hil': 'chariot_ros.hil_node',      # chariot-hil: hw_bridge + emulated boards
          'sim': 'chariot_ros.sim_node'}      # the sim node (PyBullet, the sim's own control)
GAIT = 'chariot_ros.gait_node'


def start_stack(robot: str, logs: Path, tag: str, domain: int,
                robot_args: tuple[str, ...] = (), gait_args: tuple[str, ...] = (),
                ) -> list[subprocess.Popen[bytes]]:
    """
    Start the robot (a key of :data:`ROBOTS`) and the gait node as an operator does.

    ``python -m <module>`` from the repository, config/chariot3.yaml, ``use_sim_time``, on
    ``domain``; each process' output in ``logs/<name>-<tag>.log``; ``robot_args`` /
    ``gait_args`` further ``--ros-args`` of each.
    """
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    procs = []
    for name, module, extra in ((robot, ROBOTS[robot], robot_args), ('gait', GAIT, gait_args)):
        with (logs / f'{name}-{tag}.log').open('wb') as out:
            procs.append(subprocess.Popen(
                [sys.executable, '-m', module, '--ros-args', '--params-file', str(CONFIG),
                 '-p', 'use_sim_time:=true', *extra], cwd=ROOT, env=env, stdout=out,
                stderr=subprocess.STDOUT))
    return procs


def stop_stack(procs: list[subprocess.Popen[bytes]]) -> None:
    """Stop the processes with SIGINT (Ctrl-C); kill one that hangs."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(2)
            try:
                p.wait(10.0)
            except subprocess.TimeoutExpired:
                p.kill()


@dataclass
class ProbeNode:
    """The bench's own rclpy node, in a context of its own on the stack's domain."""

    context: Any
    node: Any
    executor: Any

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for ``seconds`` of the wall clock."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)

    def close(self) -> None:
        """Shut the node and its context down."""
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def open_probe(name: str, domain: int) -> ProbeNode:
    """Create the bench's node ``name`` on ``domain`` (rclpy imported after the environment)."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node(name, context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    return ProbeNode(context, node, executor)


def run_case(command: str, after: float, domain: int, logs: Path) -> tuple[bool, str]:
    """Run one case in fresh processes; return (passed, its line)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from std_srvs.srv import Trigger

    board = command.split()[1]
    procs = start_stack('hil', logs, board, domain)
    probe = open_probe('isolation_probe', domain)
    node, executor = probe.node, probe.executor
    watch = Watch(board=board)
    node.create_subscription(Odometry, 'odom', watch.on_odom, 100)
    node.create_subscription(JointState, 'joint_states', watch.on_joints, 100)
    node.create_subscription(DiagnosticArray, '/diagnostics', watch.on_diagnostics, 100)
    node.create_subscription(String, 'bridge_mode', watch.on_mode, QoSProfile(
        depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    cmd = node.create_publisher(Twist, 'cmd_vel', 10)
    inject = node.create_publisher(String, '/sim/inject_fault', 10)
    reset = node.create_client(Trigger, '/hw_bridge/reset')

    def alive() -> bool:
        return all(p.poll() is None for p in procs)

    def sim_now() -> float:
        return stamp_s(watch.odom[-1])

    def drive(v: float, seconds: float) -> None:
        t0 = sim_now()
        while sim_now() - t0 < seconds and alive():
            msg = Twist()
            msg.linear.x = v
            cmd.publish(msg)
            probe.spin_for(1.0 / RATE)

    try:
        end = time.monotonic() + 60.0
        while (not watch.odom or 'active' not in watch.modes) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        if not watch.odom or not alive():
            return False, f'{command}: chariot-hil / gait node did not come up ({logs})'
        drive(0.2, 3.0)
        watch.track_tilt = True
        inject.publish(String(data=command))
        drive(0.2, after)
        watch.track_tilt = False
        inject.publish(String(data=f'clear {board}'))
        drive(0.0, 1.0)
        answer = 'no answer'
        taken = False
        for _ in range(5):
            if not reset.wait_for_service(timeout_sec=5.0):
                break
            future = reset.call_async(Trigger.Request())
            executor.spin_until_future_complete(future, timeout_sec=10.0)
            if future.done():
                answer = future.result().message
                taken = future.result().success
            if taken:
                break
            drive(0.0, 0.5)
        watch.track_speed = True
        drive(0.0, 2.0)
        watch.track_speed = False
        stood = watch.tilt_now()
        x0, y0 = watch.xy()
        drive(0.2, 3.0)
        x1, y1 = watch.xy()
        walked = math.hypot(x1 - x0, y1 - y0)
        modes = sorted(set(watch.modes), key=watch.modes.index)
        others = sorted(set(watch.others_damping))
        ok = (watch.tilt_max <= TILT_LIMIT and watch.named and not others and taken
              and watch.speed_max <= RECOVERY_SPEED and walked > 0.3 and alive())
        line = (f'{command:<22} peak tilt {watch.tilt_max:5.2f} deg, named {watch.named}, '
                f'others damping {others or "none"}, bridge_mode {modes}; reset: '
                f'{answer[:60]!r}; stand-up peak {watch.speed_max:.2f} rad/s '
                f'({watch.speed_joint}), tilt {stood:.2f} deg, then walked {walked:.2f} m '
                f'in 3 s: {"PASS" if ok else "FAIL"}')
        return ok, line
    finally:
        probe.close()
        stop_stack(procs)


def main() -> int:
    """Run the cases; non-zero exit if any failed."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--after', type=float, default=10.0, help='[s] of sim time after')
    parser.add_argument('--cases', nargs='*', default=list(CASES))
    parser.add_argument('--domain', type=int, default=62, help='ROS_DOMAIN_ID')
    args = parser.parse_args()
    os.environ.update({'FASTDDS_BUILTIN_TRANSPORTS': 'SHM',
                       'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                       'ROS_DOMAIN_ID': str(args.domain), 'RAY_USAGE_STATS_ENABLED': '0'})
    import rclpy.executors  # noqa: F401 (after the environment: rclpy reads it at import)
    logs = Path(tempfile.mkdtemp(prefix='isolation_dds_'))
    print(f'board isolation over DDS, logs in {logs}', flush=True)
    failed = 0
    for command in args.cases:
        ok, line = run_case(command, args.after, args.domain, logs)
        failed += not ok
        print(line, flush=True)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
