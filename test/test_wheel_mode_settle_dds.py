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
Settle over DDS: the gait places its swinging feet at once, the robot waits for them.

The sim node (``wheel_mode_physics``) and the gait node, sim time, config/chariot3.yaml;
wheel mode asked while walking at 0.3 m/s, just as a leg lifts off (its whole swing ahead:
about 1.7 s at the zero command of settle, were it finished to its landing point).

- The gait node places a swinging foot straight down where it is
  (:meth:`FreeGait.land_swings`, as chariot-scenario's engine does): the gait's last swing
  ends within ``h_lift / v_down`` of the request (and the gait node's reaction), and the
  robot balances within the transition's budget, 2.0 s plus that placing.
- The robot's machine (the sim node's) mirrors ``locomotion_mode`` but not the gait node's
  machine: it judges the gait's swings from the foot targets it follows
  (:func:`chariot_model.feet.gait_swinging`).  Before, it stepped ``settle`` as if no leg
  swung, so ``settle_grace`` (1 s: a foot out of its leg's reach, unload anyway) counted from
  the request and the robot unloaded with the gait still landing its swing.  The robot's
  first report past ``settle`` must come after the gait's last swing (its ``gait_state``
  ``swing_count``); the body's pitch stays within 5 deg.
"""

from __future__ import annotations

import math
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from ros_helpers import CONFIG, environment, gait_hears_robot, Probe, shifted_domain, spawn_node, \
    stamp_s, status_values
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool

from chariot_gait.config import load_config
from chariot_model.imu import pitch_of
from chariot_model.modes import GAIT_PHASES, TRANSITION_TIME
from chariot_ros.locomotion import report_of, RobotReport

DOMAIN_ID = shifted_domain(87)
WALK = 0.3               # [m/s] walking when wheel mode is asked
WITHIN = 5.0             # [s] of sim time from the request to wheel mode, walking
TILT_MAX = 5.0           # [deg]
# [s] of sim time from the request until the gait node places its swings (the service call,
# the gait node's next step; gait_state's stamps are 10 ms apart)
REACTION = 0.3


def swings(probe: Probe) -> list[tuple[float, int]]:
    """Return (stamp, swing_count) of every gait_state heard."""
    out = []
    for received in probe.msgs['gait_state']:
        body = [s for s in received.msg.status if s.name == 'body']
        if body:
            out.append((stamp_s(received.msg), int(status_values(body[0])['swing_count'])))
    return out


def test_robot_unloads_only_after_the_gait_swings_landed(tmp_path: Path) -> None:
    # half real time, so that the gait node keeps up with sim time on a loaded machine: in one
    # run of the full suite the robot stayed in settle for the whole 5 s (not reproduced alone;
    # the suspect: a starved gait node, whose step is capped at 4 periods, swinging slower
    # than sim time)
    sim = spawn_node(DOMAIN_ID, tmp_path / 'sim.log', '-p', 'use_sim_time:=true',
                     '-p', 'sim:real_time_factor:=0.5',
                     '-p', 'sim:wheel_mode_physics:=true', module='chariot_ros.sim_node')
    gait = spawn_node(DOMAIN_ID, tmp_path / 'gait.log', '-p', 'use_sim_time:=true')
    probe = Probe(DOMAIN_ID)
    clock = [0.0]
    reports: list[tuple[float, str]] = []       # (sim time heard, the robot's phase)
    heard: list[tuple[float, RobotReport]] = []     # every report, for a failure's message
    odom: list[Odometry] = []

    def alive() -> bool:
        return sim.alive() and gait.alive()

    def output() -> str:
        return (sim.output() + gait.output())[-6000:]

    def on_state(msg: DiagnosticStatus) -> None:
        report = report_of(msg)
        if report is not None:
            reports.append((clock[0], report.phase.value))
            heard.append((clock[0], report))

    def changes(since: float) -> str:
        """Return the robot's reports from ``since`` on where what they say changed."""
        lines, last = [], None
        for t, r in heard:
            said = (r.phase.value, r.feet_down, r.legs_tucked, r.still, r.fault)
            if t >= since and said != last:
                lines.append(f'{t:.2f} s: phase {said[0]} feet_down {said[1]} legs_tucked '
                             f'{said[2]} still {said[3]} fault {said[4]}')
                last = said
        return '\n'.join(lines[:40])
    try:
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            node = probe.node
            node.create_subscription(Clock, '/clock', lambda m: clock.__setitem__(
                0, m.clock.sec + 1e-9 * m.clock.nanosec), 10)
            node.create_subscription(DiagnosticStatus, 'locomotion_state', on_state, 10)
            node.create_subscription(Odometry, 'odom', odom.append, 100)
            client = node.create_client(SetBool, '/gait/wheel_mode')
        up = probe.wait_for(lambda: (clock[0] > 1.5 and client.service_is_ready()
                                     and gait_hears_robot(probe)) or not alive(), 90.0)
        assert up and alive(), output()

        def lifting_off() -> bool:      # a swing just began (its whole length ahead)
            seen = swings(probe)
            return len(seen) >= 2 and seen[-2][1] == 0 and seen[-1][1] > 0
        t0 = clock[0]
        while clock[0] < t0 + 3.0 or not lifting_off():
            probe.drive(WALK, 0.0, 0.01)
            assert alive() and clock[0] < t0 + 20.0, output()
        t_ask = clock[0]
        future = client.call_async(SetBool.Request(data=True))
        while not any(p == 'balance' for t, p in reports if t >= t_ask):
            probe.drive(WALK, 0.0, 0.05)        # the operator still pushing the stick
            assert alive() and clock[0] < t_ask + WITHIN, (
                f'asked at {t_ask:.2f} s; the robot said:\n{changes(t_ask - 0.5)}\n'
                f'publishers on locomotion_state: '
                f'{probe.node.count_publishers("locomotion_state")}\n{output()}')
        assert future.done() and future.result().success, future.result()
        t_unload = next(t for t, p in reports
                        if t >= t_ask and p not in [ph.value for ph in GAIT_PHASES])
        t_wheel = next(t for t, p in reports if t >= t_ask and p == 'balance')
        # (gait_state's stamps: the gait node's clock, a little behind the probe's)
        after = [(t, n) for t, n in swings(probe) if t >= t_ask - 0.1]
        swinging = [t for t, n in after if n > 0]
        assert swinging, ('no leg swung at the request', after[:20])
        t_landed = max(t for t, n in after if n > 0 and t <= t_wheel)     # the last swing
        changes = [(t, n) for (t, n), (_, before) in zip(after, [(0.0, -1)] + after[:-1],
                                                         strict=True) if n != before]
        print("the gait's swing_count from the request on (sim time): " + ', '.join(
            f'{t - t_ask:+.2f} s {n}' for t, n in changes if t <= t_wheel))
        pitches = [abs(math.degrees(pitch_of((m.pose.pose.orientation.x,
                                              m.pose.pose.orientation.y,
                                              m.pose.pose.orientation.z,
                                              m.pose.pose.orientation.w))))
                   for m in odom if stamp_s(m) >= t_ask]
        print(f"wheel asked at {WALK} m/s: the gait's last swing +{t_landed - t_ask:.2f} s, "
              f'the robot left settle +{t_unload - t_ask:.2f} s, balancing '
              f'+{t_wheel - t_ask:.2f} s (sim time); max |pitch| {max(pitches):.2f} deg')
        swing = load_config(CONFIG).swing
        place = swing.h_lift / swing.v_down
        assert t_landed - t_ask <= place + REACTION, (after, reports)
        assert t_unload >= t_landed, (after, reports)
        assert t_wheel - t_ask <= TRANSITION_TIME + place, (after, reports)
        assert max(pitches) <= TILT_MAX
    finally:
        probe.close()
        gait.stop()
        sim.stop()
