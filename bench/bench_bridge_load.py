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
``--cycles`` cycles in this process, no ROS.  Then the bridge node, once per ``--mode``, with
its control loop recording the lateness of every wake-up, while a load node in the same
executor publishes foot_targets at 1 kHz and subscribes joint_states and /diagnostics:

- ``thread`` (``loop_process: false``): the loop is a thread of the rclpy process;
- ``process`` (``loop_process: true``, the robot's default): the loop runs in the control
  process (:mod:`chariot_hw.loop_process`); the lateness is taken inside that process.

In both the emulated boards sit on a virtual CAN bus beside the loop, stepped by its reads
(:func:`chariot_hw.loop_process.emulated_bus`, no thread of their own).  ``--sched-priority``
(default: the bridge's, 80) asks SCHED_FIFO for the floors and the bridge's loop alike (0:
the default scheduler; the log says whether it was granted).

Printed: p50 / p99 / max lateness of each and the ratio of its p99 to the floor's (target: at
most 1.5), against the floor measured before and against a second empty loop run at the same
time in a process of its own (the machine's cadence then, since the VM's stalls and the other
load come and go).
"""

from __future__ import annotations

import argparse
import multiprocessing
from multiprocessing.connection import Connection
import os
import threading
import time

from bench_hw import CONFIG, percentile
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from chariot_gait.config import load_config
from chariot_hw.config import HW_PARAMETERS
from chariot_hw.loop import ControlLoop
from chariot_hw.loop_process import emulated_bus, ProcessController
from chariot_model.schema import default_of
from chariot_ros.bridge_node import BridgeNode

PERIOD = 0.005   # [s]


def figures(name: str, lateness: list[float]) -> float:
    """Print p50 / p99 / max [ms] of ``lateness`` [s]; return the p99 [s]."""
    p50, p99 = percentile(lateness, 0.5), percentile(lateness, 0.99)
    print(f'{name:<34} {len(lateness):>6} cycles  p50 {p50 * 1e3:6.3f} ms  p99 '
          f'{p99 * 1e3:6.3f} ms  max {max(lateness) * 1e3:7.3f} ms', flush=True)
    return p99


def empty_loop(cycles: int, priority: int) -> float:
    """Run the empty loop (in a thread, at ``priority``); return its p99 lateness [s]."""
    loop = ControlLoop(lambda: None, PERIOD, priority, record=True, log=print)
    out: list[float] = []
    worker = threading.Thread(target=lambda: out.extend(loop.run(cycles=cycles).lateness))
    worker.start()
    worker.join()
    return figures('empty 5 ms loop (no ROS)', out)


def run_empty(cycles: int, priority: int, out: Connection) -> None:
    """Run an empty loop and send its lateness [s] (a process of its own: the same-time floor)."""
    loop = ControlLoop(lambda: None, PERIOD, priority, record=True, log=lambda line: None)
    out.send(loop.run(cycles=cycles).lateness)


class ConcurrentFloor:
    """An empty 5 ms loop in a spawned process of its own, run while the bridge is measured."""

    def __init__(self, cycles: int, priority: int) -> None:
        """Start the loop."""
        context = multiprocessing.get_context('spawn')
        self._result, child = context.Pipe(duplex=False)
        self._process = context.Process(target=run_empty, args=(cycles, priority, child),
                                        daemon=True)
        self._process.start()
        child.close()

    def result(self) -> float:
        """Wait for the loop; print its figures and return its p99 [s]."""
        lateness = self._result.recv()
        self._process.join()
        return figures('  empty loop, own process, same time', lateness)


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


def bridge_under_load(cycles: int, domain: int, mode: str,
                      priority: int) -> tuple[float, float]:
    """Run the bridge with 1 kHz foot_targets; return its loop's and the same-time p99 [s]."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    robot = load_config(CONFIG).robot
    channel = f'bench-load-{os.getpid()}-{mode}'
    in_process = mode == 'process'
    values = {'can_interface': 'virtual', 'can_channel': channel, 'sched_priority': priority,
              'configure_timeout': 0.5, 'target_timeout': 0.5, 'feedback_timeout_cycles': 5,
              'loop_process': in_process}
    node = BridgeNode(bus_factory=emulated_bus, context=context, parameter_overrides=[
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
        ctrl = node.controller
        if isinstance(ctrl, ProcessController):
            ctrl.record(True)
        else:
            assert node.loop is not None
            node.loop.record = True
        spinner.start()
        assert node.trigger_activate() == TransitionCallbackReturn.SUCCESS
        floor = ConcurrentFloor(cycles, priority)
        while (ctrl.snapshot and ctrl.stats.cycles if isinstance(ctrl, ProcessController)
               else node.loop.stats.cycles) < cycles:     # progress via the shared memory
            time.sleep(0.5)
        got_stats = ctrl.loop_stats() if isinstance(ctrl, ProcessController) else node.loop.stats
        if got_stats is None:
            raise RuntimeError('the control process does not answer')
        stats = got_stats
        lateness = list(stats.lateness[:cycles])
        assert ctrl is not None
        print(f'  load: {ctrl.counters.targets_accepted} foot_targets accepted, '
              f'{got["joint_states"]} joint_states and {got["diagnostics"]} /diagnostics '
              f'received, mode {ctrl.mode.value} {ctrl.reason}, {stats.overruns} overruns',
              flush=True)
        where = 'control process' if in_process else 'node thread'
        loaded = figures(f'hw_bridge loop ({where})', lateness)
        return loaded, floor.result()
    finally:
        stop.set()
        spinner.join(timeout=5.0)
        node.shutdown_bridge()
        executor.shutdown()
        node.destroy_node()
        load.destroy_node()
        rclpy.try_shutdown(context=context)


def main() -> None:
    """Measure both and print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--cycles', type=int, default=10000)
    parser.add_argument('--domain', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', '0')))
    parser.add_argument('--sched-priority', type=int,
                        default=default_of(HW_PARAMETERS, 'sched_priority'),
                        help='SCHED_FIFO priority of both loops, as hw_bridge.sched_priority '
                             '(0: the default scheduler; refused without CAP_SYS_NICE)')
    parser.add_argument('--mode', choices=('both', 'thread', 'process'), default='both',
                        help='where the control loop runs (loop_process false / true)')
    args = parser.parse_args()
    # DDS stays on this machine (shared memory, localhost discovery), as make bench sets it
    os.environ.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'SHM')
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    print(f'machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}')
    floor = empty_loop(args.cycles, args.sched_priority)
    modes = ('thread', 'process') if args.mode == 'both' else (args.mode,)
    for mode in modes:
        loaded, same_time = bridge_under_load(args.cycles, args.domain, mode, args.sched_priority)
        print(f'p99 ratio bridge ({mode}) / empty loop: {loaded / floor:.2f} before, '
              f'{loaded / same_time:.2f} same time (target <= 1.5)', flush=True)


if __name__ == '__main__':
    main()
