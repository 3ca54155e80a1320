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
ROS-side fuzz: random foot_targets, cmd_vel_limited and service calls at a running hw_bridge.

chariot-hil (``python -m chariot_ros.hil_node``, config/chariot3.yaml: the unchanged
``hw_bridge`` node on emulated boards and PyBullet, lockstep) in a process of its own, and in
this process the fuzzer node of :mod:`chariot_ros.ros_fuzz` (seeded): ``--messages`` messages
(5,000 in ``make bench``; the full run ``--messages 100000``) at ``--rate`` per second of the
wall clock, a ``--services`` share of them service calls (lifecycle transitions among them:
every 1,000 messages the bridge is brought back to active, so that most of the fuzz meets an
active bridge).  Then the bridge is brought back to active (lifecycle transitions as needed,
``~/reset``) and must publish again.  Passes when the
process stays alive throughout, every joint_states message is finite with its efforts within
``robot.joint_torque_max``, and joint_states and the bridge's /diagnostics arrive after the
fuzz.  Prints the counts; ``--out`` writes them as JSON.
"""

from __future__ import annotations

import argparse
from collections import Counter
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'
AFTER = 5.0              # [s] of wall time the bridge has to publish again after the fuzz
UP_TIMEOUT = 60.0        # [s] for chariot-hil to come up
RESTORE_EVERY = 1000     # messages between two returns to active (lifecycle, ~/reset)
SPIN_EVERY = 5           # messages between two spins of the probe's executor when behind


def main() -> int:
    """Run the fuzz against chariot-hil; print the counts; 1 if the bridge broke."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--messages', type=int, default=5000,
                        help='messages and service calls (the full run: 100000)')
    parser.add_argument('--rate', type=float, default=1000.0, help='[1/s] messages, wall clock')
    parser.add_argument('--services', type=float, default=0.02,
                        help='share of service calls among them')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--domain', type=int, default=37, help='ROS_DOMAIN_ID')
    parser.add_argument('--out', type=Path, help='write the counts as JSON here')
    args = parser.parse_args()
    os.environ.update({'FASTDDS_BUILTIN_TRANSPORTS': 'SHM',
                       'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                       'ROS_DOMAIN_ID': str(args.domain)})
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from chariot_model.geometry import load_robot
    from chariot_ros.ros_fuzz import OutputWatch, RosFuzzer

    robot = load_robot(CONFIG)
    logs = Path(tempfile.mkdtemp(prefix='ros_fuzz_'))
    with (logs / 'hil.log').open('wb') as out:
        proc = subprocess.Popen([sys.executable, '-m', 'chariot_ros.hil_node', '--ros-args',
                                 '--params-file', str(CONFIG)], cwd=ROOT, env=dict(os.environ),
                                stdout=out, stderr=subprocess.STDOUT)
    print(f'machine: {os.uname().machine}, {os.cpu_count()} cpus; seed {args.seed}; '
          f'chariot-hil pid {proc.pid}, log {logs / "hil.log"}', flush=True)
    rclpy.init()
    node = rclpy.create_node('ros_fuzzer')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    watch = OutputWatch(robot.joint_torque_max)
    node.create_subscription(JointState, 'joint_states', watch.on_joints, 100)
    node.create_subscription(DiagnosticArray, '/diagnostics', watch.on_diagnostics, 100)
    fuzzer = RosFuzzer(node, robot, args.seed)
    figures: dict[str, Any] = {}
    try:
        end_up = time.monotonic() + UP_TIMEOUT
        while not watch.joint_states and proc.poll() is None and time.monotonic() < end_up:
            executor.spin_once(timeout_sec=0.05)
        if not watch.joint_states:
            print(f'chariot-hil did not come up; see {logs}')
            return 1
        alive = True
        restored: Counter[str] = Counter()        # the states bring_up found
        wall0 = time.monotonic()
        next_send = wall0
        for i in range(args.messages):
            while time.monotonic() < next_send:
                executor.spin_once(timeout_sec=max(0.0, next_send - time.monotonic()))
            fuzzer.send(args.services)
            if i % SPIN_EVERY == 0:       # a spin costs more than a message (~0.3 ms)
                executor.spin_once(timeout_sec=0.0)
            next_send += 1.0 / args.rate
            if i % RESTORE_EVERY == 0:
                if proc.poll() is not None:
                    alive = False
                    break
                restored[fuzzer.bring_up(executor)] += 1
                next_send = max(next_send, time.monotonic())
        fuzz_wall = time.monotonic() - wall0
        during = watch.joint_states
        alive = alive and proc.poll() is None
        state = fuzzer.bring_up(executor) if alive else 'dead'
        before, diag_before = watch.joint_states, watch.diagnostics
        end = time.monotonic() + AFTER
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        alive = alive and proc.poll() is None
        after, diag_after = watch.joint_states - before, watch.diagnostics - diag_before
        counters = {k: watch.last_bridge.get(k, '?') for k in (
            'targets_accepted', 'targets_clamped', 'targets_rejected', 'targets_rejected_speed',
            'targets_rejected_distance', 'wheel_rejected', 'faults', 'torques_clamped',
            'torques_nonfinite', 'mode')}
        figures = {
            'messages': sum(fuzzer.sent.values()), 'sent': dict(fuzzer.sent),
            'services_answered': dict(fuzzer.answered), 'services_pending': fuzzer.pending,
            'fuzz_wall_s': fuzz_wall, 'rate_per_s': sum(fuzzer.sent.values()) / fuzz_wall,
            'alive': alive, 'joint_states_during': during, 'joint_states_after': after,
            'diagnostics_after': diag_after, 'nonfinite': watch.nonfinite,
            'over_tau': watch.over_tau, 'peak_effort_ratio': watch.peak_effort_ratio,
            'bridge_levels': {str(k): v for k, v in watch.bridge_levels.items()},
            'bridge_counters': counters, 'lifecycle_before_bring_up': state,
            'restored_from': dict(restored), 'targets_seen': watch.targets_seen,
            'targets_total': watch.targets_total,
            'bridge_message': watch.last_message}
        passed = alive and watch.bounded() and after > 0 and diag_after > 0
        figures['passed'] = passed
        print(f'messages {figures["messages"]} in {fuzz_wall:.1f} s '
              f'({figures["rate_per_s"]:.0f}/s): ' +
              ', '.join(f'{k} {v}' for k, v in sorted(fuzzer.sent.items())))
        print('services answered: ' + (', '.join(f'{k} {v}' for k, v in
                                                 sorted(fuzzer.answered.items())) or 'none')
              + f'; unanswered {figures["services_pending"]}')
        print(f'chariot-hil alive {alive}; joint_states {during} during the fuzz, {after} in '
              f'the {AFTER:.0f} s after (lifecycle was {state}), bridge /diagnostics {diag_after} '
              f'after; non-finite joint_states {watch.nonfinite}, effort over tau_max '
              f'{watch.over_tau} (peak |effort| / tau_max {watch.peak_effort_ratio:.3f})')
        print(f'foot_targets the bridge counted: at least {watch.targets_total} (its counters '
              f'restart with a cleanup; most between two: {watch.targets_seen}); '
              f'brought back to active every {RESTORE_EVERY} messages from: '
              + ', '.join(f'{k} {v}' for k, v in sorted(restored.items())))
        print('bridge counters at the end: ' + ', '.join(f'{k} {v}' for k, v in counters.items()))
        print(f'bridge status: {watch.last_message}')
        print('PASS' if passed else f'FAIL; see {logs}')
        return 0 if passed else 1
    finally:
        if args.out is not None and figures:
            args.out.write_text(json.dumps(figures, indent=1) + '\n', encoding='utf-8')
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        if proc.poll() is None:
            proc.send_signal(2)
            try:
                proc.wait(10.0)
            except subprocess.TimeoutExpired:
                proc.kill()


if __name__ == '__main__':
    sys.exit(main())
