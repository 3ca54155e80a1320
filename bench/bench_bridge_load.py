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
The 5 ms loop of the running ``hw_bridge`` under ROS load, against an empty 5 ms loop.

First the floor: an empty 5 ms loop (same ControlLoop, ``step`` does nothing) for
``--cycles`` cycles in this process, no ROS.  Then the bridge node (emulated boards on a
virtual CAN bus, in a thread as in test/test_hw_node.py) with its control thread recording
the lateness of every wake-up, while a load node in the same executor publishes foot_targets
at 1 kHz and subscribes joint_states and /diagnostics.  Printed: p50 / p99 / max lateness of
both and the ratio of the p99s (target: at most 1.5).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import os
import threading
import time

from bench_hw import CONFIG, percentile
import can
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from chariot_gait.config import load_config
from chariot_hw.config import load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.emulator import BoardEmulator, SimplePlant
from chariot_hw.loop import ControlLoop
from chariot_ros.bridge_node import BridgeNode

PERIOD = 0.005   # [s]


def figures(name: str, lateness: list[float]) -> float:
    """Print p50 / p99 / max [ms] of ``lateness`` [s]; return the p99 [s]."""
    p50, p99 = percentile(lateness, 0.5), percentile(lateness, 0.99)
    print(f'{name:<34} {len(lateness):>6} cycles  p50 {p50 * 1e3:6.3f} ms  p99 '
          f'{p99 * 1e3:6.3f} ms  max {max(lateness) * 1e3:7.3f} ms', flush=True)
    return p99


def empty_loop(cycles: int) -> float:
    """Run the empty loop; return its p99 lateness [s]."""
    loop = ControlLoop(lambda: None, PERIOD, record=True, log=lambda line: None)
    return figures('empty 5 ms loop (no ROS)', loop.run(cycles=cycles).lateness)


def targets_msg(robot: object) -> MultiDOFJointTrajectory:
    """Build a standing foot_targets message."""
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = 'base_link'
    msg.joint_names = list(robot.leg_names)
    point = MultiDOFJointTrajectoryPoint()
    point.transforms = [Transform(translation=Vector3(
        x=leg.workspace.centre[0], y=leg.workspace.centre[1], z=-robot.wheel_radius),
        rotation=Quaternion(w=1.0)) for leg in robot.legs]
    point.velocities = [Twist() for _ in robot.legs]
    msg.points = [point]
    return msg


def bridge_under_load(cycles: int, domain: int) -> float:
    """Run the bridge with 1 kHz foot_targets; return its loop's p99 lateness [s]."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    robot = load_config(CONFIG).robot
    channel = f'bench-load-{os.getpid()}'
    emu_bus = can.Bus(interface='virtual', channel=channel)
    hw = replace(load_hw_config(CONFIG, robot), board_timeout=0.2)
    home = Controller(emu_bus, time.monotonic, hw, robot).home_pose()
    emu = BoardEmulator(emu_bus, time.monotonic, hw, SimplePlant(dict(home)), home)
    emu.start()
    values = {'can_interface': 'virtual', 'can_channel': channel, 'sched_priority': 0,
              'configure_timeout': 0.5, 'target_timeout': 0.5, 'feedback_timeout_cycles': 5}
    node = BridgeNode(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in values.items()])
    load = rclpy.create_node('load', context=context)
    got = {'joint_states': 0, 'diagnostics': 0}

    def count(key: str):  # noqa: ANN202
        def cb(_: object) -> None:
            got[key] += 1
        return cb
    load.create_subscription(JointState, 'joint_states', count('joint_states'), 10)
    load.create_subscription(DiagnosticArray, '/diagnostics', count('diagnostics'), 10)
    pub = load.create_publisher(MultiDOFJointTrajectory, 'foot_targets', 10)
    msg = targets_msg(robot)
    load.create_timer(0.001, lambda: pub.publish(msg))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(load)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.01)
    spinner = threading.Thread(target=spin, daemon=True)
    try:
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert node.loop is not None
        node.loop.record = True
        spinner.start()
        assert node.trigger_activate() == TransitionCallbackReturn.SUCCESS
        while node.loop.stats.cycles < cycles:
            time.sleep(0.1)
        lateness = list(node.loop.stats.lateness[:cycles])
        accepted = node.controller.counters.targets_accepted if node.controller else 0
        print(f'  load: {accepted} foot_targets accepted, {got["joint_states"]} joint_states '
              f'and {got["diagnostics"]} /diagnostics received, mode '
              f'{node.controller.mode.value if node.controller else "?"}', flush=True)
        return figures('hw_bridge loop, 1 kHz foot_targets', lateness)
    finally:
        stop.set()
        spinner.join(timeout=5.0)
        node.shutdown_bridge()
        executor.shutdown()
        node.destroy_node()
        load.destroy_node()
        emu.stop()
        emu_bus.shutdown()
        rclpy.try_shutdown(context=context)


def main() -> None:
    """Measure both and print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--cycles', type=int, default=10000)
    parser.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', '0')))
    args = parser.parse_args()
    # DDS stays on this machine (shared memory, localhost discovery), as make bench sets it
    os.environ.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'SHM')
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    print(f'machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}')
    floor = empty_loop(args.cycles)
    loaded = bridge_under_load(args.cycles, args.domain)
    print(f'p99 ratio bridge / empty loop: {loaded / floor:.2f} (target <= 1.5)')


if __name__ == '__main__':
    main()
