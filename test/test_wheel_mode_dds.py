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
Wheel mode over DDS: the gait node's ``~/wheel_mode`` and joystick button, the sim node following.

The gait node and the sim node (``wheel_mode_physics: true``, sim time) in their own
processes, a probe in this one.  Every time is sim time (the probe's newest ``/clock``):

- from standstill ``~/wheel_mode`` true: accepted; ``locomotion_mode`` goes ``to_wheel`` then
  ``wheel`` within 2 s of the request; the body's pitch (the sim's ground-truth odom) stays
  within 5 deg; the robot balances with its legs tucked (``locomotion_state``); then false:
  ``to_leg_wheel`` then ``leg_wheel`` within 2 s, and the gait walks on (odom moves forward
  under cmd_vel, legs swing);
- refusals, with their reason: the bridge not active (``bridge_mode`` ``safe``), a second
  robot (two publishers on ``locomotion_state``), a transition under way;
- the joystick button (``mode_button``) toggles on its press only: held through the whole
  transition it asks once; released and pressed again it switches back;
- wheel mode driven at 1 m/s, and asked back while moving (it slows first);
- ``~/clear_fault``: with no fault (both answers); the IMU silenced in wheel mode (kickstand,
  both machines in the hold), cleared on both sides, wheel mode again;
- cmd_vel stopping in wheel mode: no fault, the robot stops balanced, the summary says so.

chariot-hil (hw_bridge balancing over CAN and DDS imu/data): test/test_wheel_mode_hil.py.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
import math
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
import pytest
from ros_helpers import CONFIG, environment, gait_hears_robot, gait_summary, \
    gait_summary_status, NodeProcess, Probe, shifted_domain, spawn_node, status_values, \
    WHEEL_RADIUS
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Joy
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger

from chariot_gait.config import load_config
from chariot_model.balance import BalanceLaw, pendulum_model, tucked_positions
from chariot_model.imu import pitch_of
from chariot_model.urdf import build_urdf
from chariot_ros.locomotion import LOCOMOTION_QOS, report_of, RobotReport, wheel_mode_feet

DOMAIN_ID = shifted_domain(66)
BUTTON = 3
SWITCH_TIME = 2.0        # [s] of sim time from the request to the mode (issue 19)
TILT_MAX = 5.0           # [deg] body pitch throughout a transition from standstill
DRIVE_SPEED = 1.0        # [m/s] commanded in wheel mode


def wheel_law() -> BalanceLaw:
    """Return the balance law of config/chariot3.yaml (its acceleration bound)."""
    cfg = load_config(CONFIG)
    robot, modes = cfg.robot, cfg.modes
    return BalanceLaw(robot, pendulum_model(robot, build_urdf(robot), tucked_positions(
        robot, modes.tuck_hip, modes.tuck_knee)), cfg.balance)


@dataclass
class Robot:
    """The two processes, the probe and what it heard, each with the sim time it came at."""

    sim: NodeProcess
    gait: NodeProcess
    probe: Probe
    clock: list[float] = field(default_factory=lambda: [0.0])
    modes: list[tuple[float, str]] = field(default_factory=list)
    states: list[tuple[float, RobotReport]] = field(default_factory=list)
    odom: list[Odometry] = field(default_factory=list)
    pubs: dict[str, Any] = field(default_factory=dict)
    client: Any = None

    def now(self) -> float:
        """Return the newest sim time [s]."""
        return self.clock[0]

    def alive(self) -> bool:
        """Tell whether both processes run."""
        return self.sim.alive() and self.gait.alive()

    def output(self) -> str:
        """Return both processes' output."""
        return self.sim.output() + self.gait.output()

    def spin_sim(self, seconds: float, wall_timeout: float = 60.0) -> None:
        """Spin until ``seconds`` of sim time passed."""
        t0 = self.now()
        done = self.probe.wait_for(lambda: self.now() >= t0 + seconds or not self.alive(),
                                   wall_timeout)
        assert done and self.alive(), self.output()

    def wait_mode(self, mode: str, since: float, within: float) -> float:
        """Return the sim time ``mode`` came on locomotion_mode after ``since``; fail if late."""
        def seen() -> list[float]:
            return [t for t, m in self.modes if m == mode and t >= since]
        self.probe.wait_for(lambda: bool(seen()) or self.now() > since + within + 1.0
                            or not self.alive(), 60.0)
        assert seen(), (f'{mode} not within {within} s of sim time after {since:.2f} s: '
                        f'{self.modes}\n{self.output()[-4000:]}')
        return seen()[0]

    def request(self, wheel: bool) -> tuple[float, SetBool.Response]:
        """Call ~/wheel_mode; return the sim time of the call and the response."""
        t = self.now()
        future = self.client.call_async(SetBool.Request(data=wheel))
        assert self.probe.wait_for(future.done, 10.0), self.output()
        return t, future.result()

    def joy(self, pressed: bool, seconds: float) -> None:
        """Publish Joy at 20 Hz (the button held or not) for ``seconds`` of sim time."""
        t0 = self.now()
        buttons = [0] * 8
        buttons[BUTTON] = 1 if pressed else 0
        while self.now() < t0 + seconds:
            self.pubs['joy'].publish(Joy(buttons=buttons, axes=[0.0] * 4))
            self.probe.spin(0.05)
            assert self.alive(), self.output()

    def pitches_deg(self, t0: float, t1: float) -> list[float]:
        """Return the ground-truth pitch [deg] of every odom stamped within [t0, t1]."""
        out = []
        for msg in self.odom:
            t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            if t0 <= t <= t1:
                q = msg.pose.pose.orientation
                out.append(math.degrees(pitch_of((q.x, q.y, q.z, q.w))))
        return out

    def summary_message(self) -> str:
        """Return the message of the gait node's newest /diagnostics summary."""
        status = gait_summary_status(self.probe)
        assert status is not None, 'no gait summary on /diagnostics'
        return str(status.message)

    def summary(self) -> dict[str, str]:
        """Return the key/values of the gait node's newest /diagnostics summary."""
        summary = gait_summary(self.probe)
        assert summary is not None, 'no gait summary on /diagnostics'
        return summary


@pytest.fixture(scope='module')
def robot(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Robot]:
    """Start the sim node (wheel-mode physics) and the gait node (mode_button 3), sim time."""
    logs = tmp_path_factory.mktemp('wheel_mode_dds')
    sim = spawn_node(DOMAIN_ID, logs / 'sim.log', '-p', 'use_sim_time:=true',
                     '-p', 'sim:real_time_factor:=1.0', '-p', 'sim:wheel_mode_physics:=true',
                     module='chariot_ros.sim_node')
    gait = spawn_node(DOMAIN_ID, logs / 'gait.log', '-p', 'use_sim_time:=true',
                      '-p', f'gait:mode_button:={BUTTON}')
    probe = Probe(DOMAIN_ID)
    r = Robot(sim, gait, probe)
    with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
        node = probe.node
        node.create_subscription(Clock, '/clock', lambda m: r.clock.__setitem__(
            0, m.clock.sec + 1e-9 * m.clock.nanosec), 10)
        node.create_subscription(String, 'locomotion_mode',
                                 lambda m: r.modes.append((r.now(), m.data)), LOCOMOTION_QOS)
        node.create_subscription(DiagnosticStatus, 'locomotion_state', lambda m: r.states.append(
            (r.now(), report_of(m))), 10)
        node.create_subscription(Odometry, 'odom', r.odom.append, 100)
        r.pubs['joy'] = node.create_publisher(Joy, 'joy', 10)
        r.pubs['bridge_mode'] = node.create_publisher(String, 'bridge_mode', LOCOMOTION_QOS)
        r.client = node.create_client(SetBool, '/gait/wheel_mode')
    try:
        up = probe.wait_for(lambda: (r.now() > 1.5 and r.client.service_is_ready()
                                     and bool(r.states) and probe.cmd.get_subscription_count()
                                     and r.pubs['joy'].get_subscription_count()
                                     and gait_hears_robot(probe))
                            or not r.alive(), 60.0)
        assert up and r.alive(), r.output()
        yield r
    finally:
        probe.close()
        gait.stop()
        sim.stop()


def test_refused_with_reason(robot: Robot) -> None:
    # the bridge not active: refused, and nothing moves
    robot.pubs['bridge_mode'].publish(String(data='safe'))
    robot.spin_sim(0.2)
    t, response = robot.request(True)
    print(f'bridge safe: success={response.success} message={response.message!r}')
    assert not response.success
    assert 'bridge not active' in response.message
    robot.pubs['bridge_mode'].publish(String(data='active'))
    robot.spin_sim(0.3)
    assert [m for _, m in robot.modes][-1] == 'leg_wheel'
    assert int(robot.summary()['mode_requests_refused']) >= 1
    # a second robot on the domain (a second publisher on locomotion_state): refused, and the
    # summary says so; its publisher gone, accepted again (below)
    second = robot.probe.node.create_publisher(DiagnosticStatus, 'locomotion_state', 10)
    assert robot.probe.wait_for(lambda: robot.probe.node.count_publishers(
        'locomotion_state') >= 2, 10.0)
    t, response = robot.request(True)
    print(f'a second robot: success={response.success} message={response.message!r}')
    assert not response.success
    assert '2 publishers on locomotion_state' in response.message
    assert robot.probe.wait_for(lambda: (gait_summary(robot.probe) or {}).get(
        'robot_state_publishers') == '2', 5.0)
    assert 'another robot' in robot.summary_message()
    robot.probe.node.destroy_publisher(second)
    assert robot.probe.wait_for(lambda: robot.probe.node.count_publishers(
        'locomotion_state') == 1, 10.0)
    robot.spin_sim(0.5)
    # a transition under way: the second request is refused as busy
    t, response = robot.request(True)
    assert response.success, response.message
    robot.wait_mode('to_wheel', t, SWITCH_TIME)
    t2, response = robot.request(False)
    print(f'during to_wheel: success={response.success} message={response.message!r}')
    assert not response.success and 'to_wheel under way' in response.message
    robot.wait_mode('wheel', t, SWITCH_TIME)
    t, response = robot.request(False)
    assert response.success, response.message
    robot.wait_mode('leg_wheel', t, SWITCH_TIME)
    robot.spin_sim(0.5)


def test_switch_from_standstill_and_walk_on(robot: Robot) -> None:
    robot.spin_sim(0.5)
    assert robot.modes[-1][1] == 'leg_wheel'
    t_request, response = robot.request(True)
    assert response.success, response.message
    t_to = robot.wait_mode('to_wheel', t_request, SWITCH_TIME)
    t_wheel = robot.wait_mode('wheel', t_request, SWITCH_TIME)
    print(f'to wheel: request {t_request:.3f} s, to_wheel +{t_to - t_request:.3f} s, wheel '
          f'+{t_wheel - t_request:.3f} s of sim time')
    assert t_request <= t_to <= t_wheel <= t_request + SWITCH_TIME
    robot.spin_sim(1.0)                 # balancing on the wheels
    last = robot.states[-1][1]
    assert last.phase.value == 'balance' and last.legs_tucked and not last.feet_down
    assert robot.summary()['locomotion_mode'] == 'wheel'
    state = robot.probe.last('gait_state')
    mode = [st for st in state.status if st.name == 'locomotion']
    assert mode and status_values(mode[0])['mode'] == 'wheel'
    assert status_values(mode[0])['phase'] == 'balance'
    cfg = load_config(CONFIG)       # foot_targets carry the tucked pose the sim holds
    tucked, _ = wheel_mode_feet(cfg.robot, cfg.modes)
    published = robot.probe.last('foot_targets').points[0].transforms
    for want, got in zip(tucked, published, strict=True):
        assert (got.translation.x, got.translation.y, got.translation.z) == pytest.approx(
            (want.x, want.y, want.z), abs=1e-9)
    markers = robot.probe.last('foot_markers').markers
    assert [m.text for m in markers if m.ns == 'mode'] == ['wheel']
    t_back, response = robot.request(False)
    assert response.success, response.message
    t_to_leg = robot.wait_mode('to_leg_wheel', t_back, SWITCH_TIME)
    t_leg = robot.wait_mode('leg_wheel', t_back, SWITCH_TIME)
    print(f'to leg-wheel: request {t_back:.3f} s, to_leg_wheel +{t_to_leg - t_back:.3f} s, '
          f'leg_wheel +{t_leg - t_back:.3f} s of sim time')
    assert t_back <= t_to_leg <= t_leg <= t_back + SWITCH_TIME
    robot.spin_sim(0.3)
    pitches = robot.pitches_deg(t_request, robot.now())
    print(f'max |pitch| {max(abs(p) for p in pitches):.3f} deg over {len(pitches)} odom '
          f'messages ({t_request:.2f}-{robot.now():.2f} s of sim time)')
    assert len(pitches) > 100
    assert max(abs(p) for p in pitches) <= TILT_MAX
    assert robot.states[-1][1].phase.value == 'walk'
    # the gait walks on from the measured stance
    x0 = robot.odom[-1].pose.pose.position.x
    t0, wall0 = robot.now(), time.monotonic()
    while robot.now() < t0 + 3.0:
        robot.probe.drive(0.3, 0.0, 0.1)
        assert robot.alive(), robot.output()
    dx = robot.odom[-1].pose.pose.position.x - x0
    highest = max(max(t.translation.z for t in r.msg.points[0].transforms)
                  for r in robot.probe.msgs['foot_targets'] if r.t >= wall0)
    print(f'walking on: {dx:.3f} m in 3 s of sim time at 0.3 m/s commanded, highest foot '
          f'target z {highest:.3f} m')
    assert dx > 0.3
    assert highest > -WHEEL_RADIUS + 0.05      # a foot swings (the ground: z = -wheel radius)
    assert robot.summary()['locomotion_mode'] == 'leg_wheel'


def test_joystick_button_toggles_on_press_only(robot: Robot) -> None:
    robot.spin_sim(0.5)
    assert robot.modes[-1][1] == 'leg_wheel'
    refused = int(robot.summary()['mode_requests_refused'])
    t0 = robot.now()
    robot.joy(False, 0.2)
    # held through the whole transition and 0.5 s beyond: one request.  The switch's time is
    # test_switch_from_standstill's; here the hold lasts until wheel mode came (or a bound).
    t_press = robot.now()
    while not [m for t, m in robot.modes if t >= t_press and m == 'wheel'] and \
            robot.now() < t_press + 2.0 * SWITCH_TIME:
        robot.joy(True, 0.1)
    robot.joy(True, 0.5)
    after_hold = [m for t, m in robot.modes if t >= t0]
    print(f'button held {robot.now() - t_press:.2f} s: {after_hold}')
    assert after_hold == ['to_wheel', 'wheel']
    robot.joy(False, 0.3)                   # released: nothing
    assert [m for t, m in robot.modes if t >= t0] == ['to_wheel', 'wheel']
    t1 = robot.now()
    robot.joy(True, 0.2)                    # pressed again: back to leg-wheel
    robot.joy(False, 0.1)
    robot.wait_mode('leg_wheel', t1, SWITCH_TIME)
    assert [m for t, m in robot.modes if t >= t1] == ['to_leg_wheel', 'leg_wheel']
    robot.spin_sim(0.3)
    # held button messages never asked again (no refused 'busy' requests either)
    assert int(robot.summary()['mode_requests_refused']) == refused


def test_wheel_mode_drives_and_slows_before_the_legs_come_down(robot: Robot) -> None:
    robot.spin_sim(0.5)
    t_request, response = robot.request(True)
    assert response.success, response.message
    robot.wait_mode('wheel', t_request, SWITCH_TIME)
    law = wheel_law()
    duration = DRIVE_SPEED / law.accel_limit + 5.0 * law.params.speed_time_constant + 2.0
    t0, wall0 = robot.now(), time.monotonic()
    while robot.now() < t0 + duration:
        robot.probe.drive(DRIVE_SPEED, 0.0, 0.1)
        assert robot.alive(), robot.output()
    recent = [m.twist.twist.linear.x for m in robot.odom
              if m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec >= robot.now() - 2.0]
    speed = sum(recent) / len(recent)
    bins: dict[int, list[float]] = {}
    for m in robot.odom:
        t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
        if t >= t0:
            bins.setdefault(int((t - t0) // 1.0), []).append(m.twist.twist.linear.x)
    print('odom speed per second of the drive: '
          + ' '.join(f'{sum(v) / len(v):.2f}' for _, v in sorted(bins.items())))
    limited = [r.msg.twist.linear.x for r in robot.probe.msgs['cmd_vel_limited']
               if r.t >= wall0]
    pitches = robot.pitches_deg(t0, robot.now())
    print(f'wheel mode at {DRIVE_SPEED} m/s commanded (the law accelerates at '
          f'{law.accel_limit:.3f} m/s^2): mean odom speed {speed:.3f} m/s over the last 2 s '
          f'of {duration:.1f} s, cmd_vel_limited max {max(limited):.3f} m/s, max |pitch| '
          f'{max(abs(p) for p in pitches):.2f} deg')
    assert speed == pytest.approx(DRIVE_SPEED, rel=0.1)
    assert max(limited) <= DRIVE_SPEED + 1e-9
    assert max(abs(p) for p in pitches) <= TILT_MAX
    assert robot.summary()['locomotion_mode'] == 'wheel'
    # asked back while moving: it slows first, then the legs come down
    t_back = robot.now()
    wall_back = time.monotonic()
    future = robot.client.call_async(SetBool.Request(data=False))
    while not future.done() or robot.now() < t_back + 0.1:
        robot.probe.drive(DRIVE_SPEED, 0.0, 0.05)
    assert future.result().success, future.result().message
    t_leg = robot.wait_mode('leg_wheel', t_back, duration + SWITCH_TIME)
    slowed = [r.msg.twist.linear.x for r in robot.probe.msgs['cmd_vel_limited']
              if r.t >= wall_back]
    print(f'leg_wheel asked at 1 m/s: on the legs {t_leg - t_back:.2f} s of sim time later, '
          f'max |pitch| {max(abs(p) for p in robot.pitches_deg(t_back, t_leg)):.2f} deg')
    assert slowed[-1] == pytest.approx(0.0, abs=1e-6)
    assert robot.states[-1][1].fault is None
    assert robot.summary()['mode_fault'] == ''


def test_clear_fault_asks_the_robot_over_dds(robot: Robot) -> None:
    """~/clear_fault reaches the robot's locomotion_clear_fault and reports both answers."""
    client = robot.probe.node.create_client(Trigger, '/gait/clear_fault')
    assert robot.probe.wait_for(client.service_is_ready, 10.0), robot.output()
    future = client.call_async(Trigger.Request())
    assert robot.probe.wait_for(future.done, 10.0), robot.output()
    response = future.result()
    print(f'clear_fault: success={response.success} message={response.message!r}')
    assert response.success
    assert response.message == 'no fault latched; robot: no fault latched'


def test_cmd_vel_timeout_in_wheel_mode_stops_balanced(robot: Robot) -> None:
    """
    cmd_vel stopping in wheel mode is not a fault: the robot stops balanced on its wheels.

    The gait node's ``cmd_vel_timeout`` ramps cmd_vel_limited to zero (it keeps coming), the
    robot's machine stays in ``balance`` without a fault, and the gait node's summary says so.
    """
    robot.spin_sim(0.5)
    t_request, response = robot.request(True)
    assert response.success, response.message
    robot.wait_mode('wheel', t_request, SWITCH_TIME)
    t0 = robot.now()
    while robot.now() < t0 + 2.0:
        robot.probe.drive(0.5, 0.0, 0.1)
        assert robot.alive(), robot.output()
    robot.spin_sim(4.0)                          # no cmd_vel from here on
    expected = 'command timed out: stopping, balanced on the wheels'
    messages = [robot.summary_message()]
    end = robot.now() + 3.0
    while not messages[-1].startswith(expected) and robot.now() < end:
        robot.spin_sim(0.2)     # a summary naming new cycle overruns (loaded machine) first
        messages.append(robot.summary_message())
    summary = robot.summary()
    last = robot.states[-1][1]
    print(f'cmd_vel stopped in wheel mode: summaries {messages!r}, robot '
          f'{last.phase.value} at {last.speed:+.3f} m/s, fault {last.fault!r}')
    assert summary['command_timed_out'] == 'true'
    assert messages[-1].startswith(expected), messages
    assert last.phase.value == 'balance' and last.fault is None
    assert abs(last.speed) < 0.05
    t_back, response = robot.request(False)
    assert response.success, response.message
    robot.wait_mode('leg_wheel', t_back, SWITCH_TIME)


def test_kickstand_hold_cleared_over_dds(robot: Robot) -> None:
    """
    The sim node's IMU silenced in wheel mode: kickstand, both in the hold; ~/clear_fault.

    Refused while the fault is present in the kickstand is the hand-stepped chain's
    (test_wheel_mode_bridge.py: the kickstand lasts 0.1-0.3 s); here, once both hold the
    fault: cleared on both sides, and wheel mode is reached again.
    """
    client = robot.probe.node.create_client(Trigger, '/gait/clear_fault')
    with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
        inject = robot.probe.node.create_publisher(String, '/sim/inject_fault', 10)
    assert robot.probe.wait_for(lambda: inject.get_subscription_count() > 0, 10.0)
    robot.spin_sim(0.5)
    t_request, response = robot.request(True)
    assert response.success, response.message
    robot.wait_mode('wheel', t_request, SWITCH_TIME)
    robot.spin_sim(0.5)
    inject.publish(String(data='imu silent'))
    held = robot.probe.wait_for(lambda: robot.summary()['locomotion_phase'] == 'hold'
                                and robot.summary()['mode_fault'] != '' or not robot.alive(),
                                30.0)
    assert held and robot.alive(), robot.output()[-4000:]
    assert robot.states[-1][1].phase.value == 'hold' and robot.states[-1][1].fault
    inject.publish(String(data='clear imu'))
    robot.spin_sim(0.3)
    future = client.call_async(Trigger.Request())
    assert robot.probe.wait_for(future.done, 10.0), robot.output()
    answer = future.result()
    print(f'~/clear_fault in the hold: success={answer.success} message={answer.message!r}')
    assert answer.success, answer.message
    assert answer.message.startswith('cleared: IMU stale')
    assert '; robot: cleared: IMU stale' in answer.message
    robot.spin_sim(0.5)
    assert robot.summary()['mode_fault'] == '' and robot.states[-1][1].fault is None
    t_back, response = robot.request(False)     # the gait node leaves its hold
    assert response.success, response.message
    robot.spin_sim(0.5)
    t_request, response = robot.request(True)
    assert response.success, response.message
    t_wheel = robot.wait_mode('wheel', t_request, SWITCH_TIME)
    print(f'wheel mode again {t_wheel - t_request:.2f} s after the request')
    t_back, response = robot.request(False)
    assert response.success, response.message
    robot.wait_mode('leg_wheel', t_back, SWITCH_TIME)
