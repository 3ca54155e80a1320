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
Wheel mode's faults over DDS (issue 19): each injected while balancing, the kickstand's answer.

Per case fresh processes, started as an operator starts them (bench_isolation_dds.py's
:func:`start_stack`): ``--robot sim`` the sim node (``wheel_mode_physics: true``) and the gait
node; ``--robot hil`` chariot-hil (hw_bridge + emulated boards + PyBullet) and the gait node;
config/chariot3.yaml, ``use_sim_time``.  This process asks ``/gait/wheel_mode`` true, waits for
the robot's ``balance`` phase (``locomotion_state``), drives ``--speed`` m/s on cmd_vel (33 Hz
of the wall clock) for ``--before`` s of sim time, injects the fault and records ``--after``
s of sim time:

- ``imu_silent``: ``imu silent`` on /sim/inject_fault (the robot's imu/data stops);
- ``imu_nan``: a second node (bench/nan_imu_node.py, its own process) publishes NaN samples on
  imu/data (the injection time: the first of them this process hears);
- ``imu_own_nan``: ``imu nan`` on /sim/inject_fault (the robot's own IMU gives NaN samples:
  what the sim node can see of a NaN sample);
- ``wheels_silent``: ``silent wheels`` on /sim/inject_fault (the wheel board's CAN stops;
  chariot-hil only: the sim node has no boards);
- ``commands_stopped``: this process stops publishing cmd_vel (the gait node's
  ``cmd_vel_timeout`` ramps its command to zero; a robot watching its own command staleness
  would kickstand if cmd_vel_limited itself stopped);
- ``gait_killed``: the gait node killed (SIGKILL): cmd_vel_limited itself stops, the robot's
  command staleness (``commands stale``) must bring the kickstand.

Measured (sim time, the newest ``/clock`` when a message arrives: ``publish_period``, 10 ms,
resolution): the detection (the first ``locomotion_state`` with the robot's fault latched),
from it the ``kickstand`` phase (target <= 0.35 s) and the ``hold`` (every foot down: the
body caught), the peak tilt from the injection on and when (``/sim/ground_truth``, the
physics' body; target <= 15 deg) and the body's ground contacts over the whole run
(``body_contacts``: physics steps; target none); the fastest leg joint from the injection
on over its ``robot.joint_speed_max`` (``leg_speed_ratio``, from the robot's ``joint_states``: on
chariot-hil the bridge's encoder rates, every 10 ms, so a peak between two is missed;
reported, not judged).  A case passes with a detection, the kickstand within 0.35 s of
it, the ``hold`` reached (the legs down) within the ``--after`` s, tilt <= 15 deg, no body
contact; ``commands_stopped`` passes either so or with no fault
and the robot stopped (speed below ``wheel_mode.stop_speed``, still balancing).  A case the
robot cannot see (``wheels_silent`` and ``gait_killed`` on the sim node; ``imu_nan`` on the sim
node, whose balance law reads its own IMU model in-process, not imu/data) is run where it can
be and reported
``N/A`` with the reason, never as a pass.  These are sim-time figures of one run each, not
timing ratios (no machine floor applies: the physics and the law run on the sim clock).
``--out`` writes the JSON (with each case's ``phases``: the reported (time, phase, fault)
changes).  ``--robot hil`` passes chariot-hil ``sim.wheel_mode_physics`` (round wheels, no
default damping) as test/test_wheel_mode_hil.py does.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass, field
import json
import math
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Any

from bench_isolation_dds import CONFIG, open_probe, ProbeNode, RATE, ROOT, start_stack, stop_stack

CASES = ('imu_silent', 'imu_nan', 'imu_own_nan', 'wheels_silent', 'commands_stopped',
         'gait_killed')
HIL_ONLY = {'wheels_silent': 'chariot-hil only: the sim node has no boards',
            'gait_killed': "chariot-hil only: the sim node's driver does not watch its "
                           'command (it feeds the IMU and pitch inputs only)'}
KICKSTAND_WITHIN = 0.35     # [s] of sim time from the detection to the kickstand phase
TILT_LIMIT = 15.0           # [deg]
STOP_SPEED = 0.05           # [m/s] wheel_mode.stop_speed (config/chariot3.yaml)
SWITCH_WITHIN = 3.0         # [s] of sim time for the switch to wheel mode before a case
ASK_TRIES = 6               # ~/wheel_mode asked again while refused 'bridge not active'


@dataclass
class Heard:
    """What the bench's node heard, each with the sim time it came at."""

    clock: float = 0.0
    states: list[tuple[float, dict[str, str]]] = field(default_factory=list)
    truth: list[tuple[float, dict[str, str]]] = field(default_factory=list)
    first_nan: float | None = None      # sim time of the first NaN imu/data heard
    limits: dict[str, float] = field(default_factory=dict)   # leg joint -> its speed limit
    speeds: list[tuple[float, float, str]] = field(default_factory=list)  # (t, ratio, joint)

    def on_clock(self, msg: Any) -> None:
        """Take /clock."""
        self.clock = msg.clock.sec + 1e-9 * msg.clock.nanosec

    def on_state(self, msg: Any) -> None:
        """Take the robot's locomotion_state."""
        self.states.append((self.clock, {kv.key: kv.value for kv in msg.values}))

    def on_truth(self, msg: Any) -> None:
        """Take /sim/ground_truth."""
        self.truth.append((self.clock, {kv.key: kv.value for kv in msg.values}))

    def on_joints(self, msg: Any) -> None:
        """Note the fastest leg joint of joint_states (its speed over its limit)."""
        ratios = [(abs(v) / self.limits[name], name) for name, v in
                  zip(msg.name, msg.velocity, strict=False) if name in self.limits]
        if ratios:
            self.speeds.append((self.clock, *max(ratios)))

    def on_imu(self, msg: Any) -> None:
        """Note the first non-finite imu/data sample."""
        if self.first_nan is None and not math.isfinite(msg.angular_velocity.y):
            self.first_nan = self.clock

    def phase(self) -> str:
        """Return the newest phase the robot reported (empty before any)."""
        return self.states[-1][1].get('phase', '') if self.states else ''


@dataclass
class Outcome:
    """One case's figures (sim time [s], tilt [deg]) and verdict."""

    case: str
    robot: str
    injected: str
    t_inject: float | None = None
    t_detect: float | None = None
    t_kickstand: float | None = None
    t_hold: float | None = None
    fault: str = ''
    phases: list[tuple[float, str, str]] = field(default_factory=list)   # (t, phase, fault)
    speed_at_inject: float = 0.0          # [m/s] the robot's measured speed
    detect_after_inject: float | None = None
    kickstand_after_detect: float | None = None
    hold_after_detect: float | None = None
    peak_tilt_deg: float = 0.0
    peak_tilt_after_inject: float | None = None   # [s] when that peak came
    leg_speed_ratio: float = 0.0          # fastest leg joint / its limit, from the injection on
    leg_speed_at: str = ''                # that joint, and when (s after the injection)
    body_contacts: int = -1               # physics steps, whole run (-1: never reported)
    final_phase: str = ''
    final_speed: float = 0.0
    verdict: str = 'FAIL'                 # PASS, FAIL or N/A
    note: str = ''


def first(states: list[tuple[float, dict[str, str]]], since: float, test: Any) -> float | None:
    """Return the sim time of the first report at or after ``since`` that passes ``test``."""
    for t, values in states:
        if t >= since and test(values):
            return t
    return None


def judge(out: Outcome, heard: Heard) -> None:
    """Fill the figures of ``out`` from what was heard; give the verdict."""
    t0 = out.t_inject
    if heard.truth:
        out.body_contacts = int(heard.truth[-1][1]['body_contacts'])
        if t0 is not None:
            tilts = [(float(v['tilt_deg']), t - t0) for t, v in heard.truth if t >= t0]
            if tilts:
                out.peak_tilt_deg, out.peak_tilt_after_inject = max(tilts)
    if t0 is not None:
        after = [(ratio, name, t - t0) for t, ratio, name in heard.speeds if t >= t0]
        if after:
            ratio, name, dt = max(after)
            out.leg_speed_ratio, out.leg_speed_at = ratio, f'{name} +{dt:.2f} s'
    for t, values in heard.states:
        now = (values.get('phase', ''), values.get('fault', ''))
        if not out.phases or out.phases[-1][1:] != now:
            out.phases.append((t, *now))
    if heard.states:
        out.final_phase = heard.states[-1][1]['phase']
        out.final_speed = float(heard.states[-1][1]['speed'])
    if t0 is None:
        out.note = out.note or 'not injected'
        return
    out.t_detect = first(heard.states, t0, lambda v: bool(v.get('fault')))
    if out.t_detect is not None:
        detected = [v for t, v in heard.states if t == out.t_detect]
        out.fault = detected[0]['fault']
        out.t_kickstand = first(heard.states, out.t_detect,
                                lambda v: v['phase'] in ('kickstand', 'hold'))
        out.t_hold = first(heard.states, out.t_detect, lambda v: v['phase'] == 'hold')
        out.detect_after_inject = out.t_detect - t0
        if out.t_kickstand is not None:
            out.kickstand_after_detect = out.t_kickstand - out.t_detect
        if out.t_hold is not None:
            out.hold_after_detect = out.t_hold - out.t_detect
    safe = out.peak_tilt_deg <= TILT_LIMIT and out.body_contacts == 0
    caught = out.kickstand_after_detect is not None and \
        out.kickstand_after_detect <= KICKSTAND_WITHIN and out.hold_after_detect is not None
    if out.note:                  # a case the robot cannot see (set before the run)
        out.verdict = 'N/A'
    elif out.case == 'commands_stopped' and out.t_detect is None:
        stopped = abs(out.final_speed) < STOP_SPEED and out.final_phase == 'balance'
        out.verdict = 'PASS' if safe and stopped else 'FAIL'
        out.note = ('no fault: the gait node ramped its command to zero and the robot '
                    f'stopped balancing ({out.final_speed:+.3f} m/s, {out.final_phase})'
                    if stopped else 'no fault and not stopped')
    else:
        out.verdict = 'PASS' if safe and caught else 'FAIL'


def run_case(case: str, robot: str, args: argparse.Namespace, logs: Path) -> Outcome:
    """Run one case in fresh processes; return its outcome."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from geometry_msgs.msg import Twist
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import String
    from std_srvs.srv import SetBool

    from chariot_model.geometry import load_robot
    from chariot_model.kinematics import robot_kinematics
    from chariot_ros.locomotion import STATE_TOPIC

    injected = {'imu_silent': 'imu silent', 'imu_nan': 'NaN imu/data from a second node',
                'imu_own_nan': 'imu nan', 'wheels_silent': 'silent wheels',
                'commands_stopped': 'cmd_vel stopped', 'gait_killed': 'gait node killed'}[case]
    out = Outcome(case=case, robot=robot, injected=injected)
    if robot == 'sim' and case in HIL_ONLY:
        out.verdict, out.note = 'N/A', HIL_ONLY[case]
        return out
    if robot == 'sim' and case == 'imu_nan':
        out.note = ("the sim node's balance law reads its IMU model in-process; imu/data is "
                    'its output, a second publisher there reaches only the subscribers')
    robot_args = ('-p', 'sim:wheel_mode_physics:=true', '-p',
                  f'sim:real_time_factor:={float(args.rtf)!r}',
                  *(a for value in args.robot_param for a in ('-p', value)))
    procs = start_stack(robot, logs, case, args.domain, robot_args=robot_args)
    probe: ProbeNode = open_probe('wheel_mode_bench', args.domain)
    node, heard = probe.node, Heard()
    node.create_subscription(Clock, '/clock', heard.on_clock, 10)
    node.create_subscription(DiagnosticStatus, STATE_TOPIC, heard.on_state, 100)
    node.create_subscription(DiagnosticStatus, '/sim/ground_truth', heard.on_truth, 100)
    node.create_subscription(Imu, 'imu/data', heard.on_imu, 100)
    node.create_subscription(JointState, 'joint_states', heard.on_joints, 100)
    geometry = load_robot(CONFIG)
    heard.limits = {name: geometry.joint_speed_max[k] for kin in robot_kinematics(geometry)
                    for k, name in enumerate(kin.joint_names)}
    cmd = node.create_publisher(Twist, 'cmd_vel', 10)
    inject = node.create_publisher(String, '/sim/inject_fault', 10)
    client = node.create_client(SetBool, '/gait/wheel_mode')
    intruder: subprocess.Popen[bytes] | None = None

    def alive() -> bool:
        killed = case == 'gait_killed' and out.t_inject is not None    # the gait node, on purpose
        return all(p.poll() is None for p in (procs[:1] if killed else procs))

    def drive(v: float | None, seconds: float) -> None:
        """Publish ``v`` (None: nothing) for ``seconds`` of sim time."""
        t0 = heard.clock
        while heard.clock - t0 < seconds and alive():
            if v is not None:
                msg = Twist()
                msg.linear.x = v
                cmd.publish(msg)
            probe.spin_for(1.0 / RATE)

    try:
        end = time.monotonic() + 60.0
        while not (heard.clock > 1.0 and heard.states and client.service_is_ready()
                   and inject.get_subscription_count()) and time.monotonic() < end:
            probe.spin_for(0.05)
        if not alive() or not heard.states:
            out.note = f'the stack did not come up ({logs})'
            return out
        answer = None
        for _ in range(ASK_TRIES):      # the gait node hears the robot a little after us
            future = client.call_async(SetBool.Request(data=True))
            probe.executor.spin_until_future_complete(future, timeout_sec=10.0)
            answer = future.result() if future.done() else None
            if answer is None or answer.success or 'bridge not active' not in answer.message:
                break
            drive(0.0, 0.5)
        t_ask = heard.clock
        while heard.phase() != 'balance' and heard.clock < t_ask + SWITCH_WITHIN and alive():
            drive(0.0, 0.1)
        if heard.phase() != 'balance':
            out.note = (f'no balance phase within {SWITCH_WITHIN} s of sim time: '
                        f'{answer.message if answer else "no answer"!r}, phase {heard.phase()!r}')
            return out
        drive(args.speed, args.before)
        out.speed_at_inject = float(heard.states[-1][1]['speed'])
        if case == 'imu_nan':
            with (logs / f'nan_imu-{case}.log').open('wb') as log:
                intruder = subprocess.Popen(
                    [sys.executable, str(ROOT / 'bench' / 'nan_imu_node.py')], cwd=ROOT,
                    env=dict(os.environ, ROS_DOMAIN_ID=str(args.domain)), stdout=log,
                    stderr=subprocess.STDOUT)
            wall = time.monotonic() + 30.0
            while heard.first_nan is None and time.monotonic() < wall and alive():
                drive(args.speed, 0.05)
            out.t_inject = heard.first_nan
        elif case == 'commands_stopped':
            out.t_inject = heard.clock
        elif case == 'gait_killed':
            procs[1].kill()
            out.t_inject = heard.clock
        else:
            out.t_inject = heard.clock
            inject.publish(String(data=injected))
        drive(None if case in ('commands_stopped', 'gait_killed') else args.speed, args.after)
        probe.spin_for(0.2)
        if not alive():
            out.note = f'a process died ({logs})'
        return out
    finally:
        judge(out, heard)
        if intruder is not None:
            stop_stack([intruder])
        probe.close()
        stop_stack(procs)


def line(o: Outcome) -> str:
    """Return one case as a printed line."""
    def s(value: float | None) -> str:
        return '-' if value is None else f'{value:.3f} s'
    return (f'{o.case:<17} {o.verdict:<4} injected at {s(o.t_inject)} at '
            f'{o.speed_at_inject:+.2f} m/s; detected +{s(o.detect_after_inject)} '
            f'({o.fault or "no fault"}); kickstand +{s(o.kickstand_after_detect)}, hold '
            f'+{s(o.hold_after_detect)} after the detection; peak tilt '
            f'{o.peak_tilt_deg:.2f} deg (+{s(o.peak_tilt_after_inject)}); body contacts '
            f'{o.body_contacts}; leg joints at most '
            f'{100 * o.leg_speed_ratio:.0f} % of their speed limit ({o.leg_speed_at}); final '
            f'{o.final_phase} {o.final_speed:+.3f} m/s' + (f'; {o.note}' if o.note else ''))


def main() -> int:
    """Run the cases; non-zero exit if any failed (N/A is no failure, nor a pass)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--robot', choices=('sim', 'hil'), default='sim')
    parser.add_argument('--cases', nargs='*', default=list(CASES), choices=CASES)
    parser.add_argument('--speed', type=float, default=0.5, help='[m/s] driven in wheel mode')
    parser.add_argument('--before', type=float, default=2.0, help='[s] of sim time driven')
    parser.add_argument('--after', type=float, default=3.0, help='[s] of sim time recorded')
    parser.add_argument('--rtf', type=float, default=1.0, help="the sim node's real_time_factor")
    parser.add_argument('--domain', type=int, default=62, help='ROS_DOMAIN_ID')
    parser.add_argument('--robot-param', action='append', default=[], metavar='SECTION:NAME:=V',
                        help="one more '-p' for the robot's process (e.g. "
                             'hw_bridge:tuck_speed_max:=100.0); repeatable')
    parser.add_argument('--out', type=Path, help='write the outcomes as JSON here')
    args = parser.parse_args()
    os.environ.update({'FASTDDS_BUILTIN_TRANSPORTS': 'SHM',
                       'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                       'ROS_DOMAIN_ID': str(args.domain), 'RAY_USAGE_STATS_ENABLED': '0'})
    import rclpy.executors  # noqa: F401 (after the environment: rclpy reads it at import)
    logs = Path(tempfile.mkdtemp(prefix='wheel_mode_dds_'))
    print(f'wheel-mode faults over DDS, --robot {args.robot}, {args.speed:g} m/s, sim-time '
          f'figures (10 ms resolution), logs in {logs}', flush=True)
    outcomes = []
    for case in args.cases:
        outcome = run_case(case, args.robot, args, logs)
        outcomes.append(outcome)
        print(line(outcome), flush=True)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({
            'command': ' '.join(['bench/bench_wheel_mode_dds.py', *sys.argv[1:]]),
            'robot': args.robot, 'speed_mps': args.speed, 'before_s': args.before,
            'after_s': args.after, 'real_time_factor': args.rtf,
            'robot_params': args.robot_param,
            'figures': 'sim time (the /clock of the robot), one run per case; no ratio',
            'targets': {'kickstand_after_detect_s': KICKSTAND_WITHIN,
                        'peak_tilt_deg': TILT_LIMIT, 'body_contacts': 0},
            'cases': [asdict(o) for o in outcomes]}, indent=2) + '\n')
        print(f'wrote {args.out}')
    return 1 if any(o.verdict == 'FAIL' for o in outcomes) else 0


if __name__ == '__main__':
    sys.exit(main())
