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
Wheel mode balanced by hw_bridge over DDS: gait node + chariot-hil (issue 19, bridge side).

chariot-hil runs the PyBullet robot (``wheel_mode_physics``: round wheels) behind emulated CAN
boards, its IMU model published on ``imu/data``; ``hw_bridge`` balances it from those samples
in its 5 ms control cycle (:mod:`chariot_hw.wheel_cycle`) and follows the gait node's
``locomotion_mode``.  One run, every time sim time (the ground-truth ``odom``'s stamps):

- ``~/wheel_mode`` true from standstill: accepted, ``wheel`` within 2 s of the request, body
  pitch within 5 deg, the leg joints within ``robot.joint_speed_max`` (the bridge's
  ``joint_states``: its encoder rates, every 10 ms), as on the way back, asked at 1.5 m/s
  (the counterweight legs under the braking body);
- cmd_vel 1.5 m/s: the measured speed (ground-truth odom, the last second) within 10 %;
- ``~/wheel_mode`` false: it slows, the legs come down, ``leg_wheel`` again, no fault, and the
  gait walks on (odom moves forward under cmd_vel);
- wheel mode again, asked standing after that walk (the lift from a walked stance:
  docs/wheel-mode.md), within 2 s; the IMU silenced (``/sim/inject_fault`` ``imu silent``):
  the bridge's kickstand, both machines in the hold with the fault latched; the IMU back,
  the gait node's ``~/clear_fault`` asks the bridge's ``locomotion_clear_fault`` first:
  accepted, both cleared; ``~/wheel_mode`` false leaves the hold and wheel mode is accepted
  and reached again;
- a leg board silenced (``/sim/inject_fault``): the bridge's safe state, and ``~/wheel_mode``
  true is refused with the bridge's reason, and so is ``~/clear_fault`` (the bridge's answer:
  its safe state latched, ``~/reset`` first).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
import pytest
from ros_helpers import CONFIG, environment, gait_hears_robot, gait_summary, robot_chain, \
    shifted_domain, stamp_s, status_values
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger

from chariot_model.geometry import load_robot
from chariot_model.imu import pitch_of
from chariot_model.kinematics import robot_kinematics
from chariot_ros.locomotion import LOCOMOTION_QOS, report_of

DOMAIN_ID = shifted_domain(69)
SWITCH_TIME = 2.0        # [s] of sim time from a request at standstill to the mode
TILT_MAX = 5.0           # [deg] body pitch through a transition from standstill
SPEED = 1.5              # [m/s] commanded in wheel mode
DRIVE_TIME = 4.0         # [s] of sim time at SPEED (the law accelerates at 1 m/s^2)


def chain_figures(probe: Any) -> str:
    """
    Return the bridge's IMU and the HIL's pacing figures from /diagnostics.

    The longest gap between two imu/data samples at the bridge; the HIL's lockstep timeouts
    (the physics ran on without the control loop: this machine starved the loop for
    LOCKSTEP_TIMEOUT of wall time) and lag resets.
    """
    gaps, hil = [], {'lockstep_timeouts': '', 'lag_resets': ''}
    for received in probe.msgs['/diagnostics']:
        for status in received.msg.status:
            if status.name == 'hw_bridge: imu':
                gaps.append(float(status_values(status)['imu_gap_max_ms'] or 'nan'))
            elif status.name == 'sim: physics':
                values = status_values(status)
                hil = {key: values.get(key, '') for key in hil}
    stamps = [stamp_s(r.msg) for r in probe.msgs['cmd_vel_limited']]
    command_gap = max((b - a for a, b in zip(stamps, stamps[1:], strict=False)), default=math.nan)
    return (f'imu/data: longest gap between samples {max(gaps, default=math.nan):.1f} ms; '
            f'cmd_vel_limited: longest gap {1e3 * command_gap:.0f} ms of sim time; HIL: '
            f'lockstep timeouts {hil["lockstep_timeouts"]}, lag resets {hil["lag_resets"]}')


def test_hw_bridge_balances_chariot_hil(tmp_path: Path) -> None:
    """To wheel, 1.5 m/s within 10 %, back to leg_wheel and walking: the bridge's balance."""
    subscriptions = {'locomotion_mode': (String, LOCOMOTION_QOS),
                     'locomotion_state': (DiagnosticStatus, 10),
                     'joint_states': (JointState, 100)}
    robot = load_robot(CONFIG)
    limits = {name: robot.joint_speed_max[k] for kin in robot_kinematics(robot)
              for k, name in enumerate(kin.joint_names)}
    with robot_chain(DOMAIN_ID, tmp_path, 'chariot_ros.hil_node',
                     '-p', 'sim:wheel_mode_physics:=true',
                     subscriptions=subscriptions,
                     timeout=60.0) as chain:
        probe, got = chain.probe, chain.got
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            client = probe.node.create_client(SetBool, '/gait/wheel_mode')
            clear = probe.node.create_client(Trigger, '/gait/clear_fault')
            inject = probe.node.create_publisher(String, '/sim/inject_fault', 10)
        assert probe.wait_for(client.service_is_ready, 20.0), chain.output()
        # the bridge's locomotion_state reaches the gait node (its own discovery, not the probe's)
        assert probe.wait_for(lambda: gait_hears_robot(probe)
                              or not chain.alive(), 60.0), chain.output()
        chain.drive_for(1.0, 0.0)

        def request(wheel: bool) -> float:
            t = chain.sim_now()
            future = client.call_async(SetBool.Request(data=wheel))
            assert probe.wait_for(future.done, 10.0), chain.output()
            print(f'~/wheel_mode {wheel}: {future.result().message!r}')
            assert future.result().success, future.result().message
            return t

        def mode_since(mode: str, t0: float, within: float) -> float:
            def seen() -> bool:
                return any(m.data == mode for m in got['locomotion_mode'][marks[mode]:])
            probe.wait_for(lambda: seen() or chain.sim_now() > t0 + within + 1.0
                           or not chain.alive(), 60.0)
            phases = [r.phase.value for r in map(report_of, got['locomotion_state'][-300:])
                      if r is not None]
            runs = [p for k, p in enumerate(phases) if k == 0 or phases[k - 1] != p]
            assert seen(), (f"{mode} not within {within} s; the robot's phases in its last "
                            f'{len(phases)} reports: {runs}, the last '
                            f'{report_of(got["locomotion_state"][-1])}; joint_states '
                            f'{joints_now()}\n{chain.output()[-6000:]}')
            return chain.sim_now()

        def joints_now() -> str:
            """Each joint's range over the last 50 joint_states (0.5 s)."""
            recent = got['joint_states'][-50:]
            if not recent:
                return 'none'
            return ', '.join(f'{n} {min(m.position[k] for m in recent):+.3f}..'
                             f'{max(m.position[k] for m in recent):+.3f}'
                             for k, n in enumerate(recent[-1].name))

        def pitches(t0: float, t1: float) -> list[float]:
            out = []
            for msg in got['odom']:
                if t0 <= stamp_s(msg) <= t1:
                    q = msg.pose.pose.orientation
                    out.append(abs(math.degrees(pitch_of((q.x, q.y, q.z, q.w)))))
            return out

        def leg_speed(t0: float, t1: float) -> float:
            """Return (and print) the fastest leg joint over its limit (joint_states)."""
            ratio, where = max(((abs(v) / limits[name], f'{name} at +{stamp_s(msg) - t0:.3f} s')
                                for msg in got['joint_states'] if t0 <= stamp_s(msg) <= t1
                                for name, v in zip(msg.name, msg.velocity, strict=False)
                                if name in limits), default=(math.nan, 'no joint_states'))
            print(f'fastest leg joint from +0 to +{t1 - t0:.2f} s: {100 * ratio:.0f} % of its '
                  f'limit, {where}')
            return ratio

        marks = {'wheel': len(got['locomotion_mode'])}
        t_ask = request(True)
        t_wheel = mode_since('wheel', t_ask, SWITCH_TIME)
        tilt = max(pitches(t_ask, t_wheel))
        up_speed = leg_speed(t_ask, t_wheel)
        print(f'leg_wheel -> wheel: {t_wheel - t_ask:.2f} s of sim time, max |pitch| '
              f'{tilt:.2f} deg, leg joints at most {100 * up_speed:.0f} % of their speed limit')
        assert t_wheel - t_ask <= SWITCH_TIME + 0.1     # (odom's stamps every 10 ms)
        assert tilt <= TILT_MAX
        assert up_speed <= 1.0        # (encoder rates every 10 ms: not every peak)
        t_drive = chain.sim_now()
        chain.drive_for(DRIVE_TIME, SPEED)
        t_end = chain.sim_now()
        speeds = [m.twist.twist.linear.x for m in got['odom'] if stamp_s(m) >= t_end - 1.0]
        speed = sum(speeds) / len(speeds)
        drive_tilt = max(pitches(t_drive, t_end))
        print(f'wheel mode at {SPEED} m/s commanded: {speed:.3f} m/s measured (ground truth, '
              f'the last 1 s of {DRIVE_TIME:g} s), max |pitch| {drive_tilt:.2f} deg')
        print(chain_figures(probe))
        assert speed == pytest.approx(SPEED, rel=0.1), chain_figures(probe)
        marks['leg_wheel'] = len(got['locomotion_mode'])
        t_back = request(False)
        t_leg = mode_since('leg_wheel', t_back, DRIVE_TIME + SWITCH_TIME)
        down_speed = leg_speed(t_back, t_leg)
        print(f'wheel -> leg_wheel asked at {SPEED} m/s: {t_leg - t_back:.2f} s of sim time '
              f'(slowing first), max |pitch| {max(pitches(t_back, t_leg)):.2f} deg, leg '
              f'joints at most {100 * down_speed:.0f} % of their speed limit')
        # the counterweight legs under the braking body: a knee 0.25 s into slow reached
        # 0.71-1.11 of its limit with the knee's tuck_kp 100 (its 13 Hz mode unstable)
        assert down_speed <= 1.0
        reports = [report_of(m) for m in got['locomotion_state'][-5:]]
        assert all(r is not None and r.fault is None and r.available for r in reports), (
            reports, chain_figures(probe))
        # the gait walks on, and a to_wheel asked standing after walking reaches wheel (the
        # clear-fault part below)
        x0 = got['odom'][-1].pose.pose.position.x
        chain.drive_for(3.0, 0.3)
        walked = got['odom'][-1].pose.pose.position.x - x0
        print(f'walking again: {walked:.3f} m in 3 s of sim time at 0.3 m/s commanded')
        assert walked > 0.1

        def clear_fault() -> Trigger.Response:
            future = clear.call_async(Trigger.Request())
            assert probe.wait_for(future.done, 10.0), chain.output()
            print(f'~/clear_fault: success={future.result().success} '
                  f'message={future.result().message!r}')
            return future.result()

        # the IMU silent in wheel mode: the kickstand, both machines hold the fault
        assert probe.wait_for(lambda: inject.get_subscription_count() > 0, 5.0)
        chain.drive_for(1.5, 0.0)       # standing (the transition's time is from standstill)
        marks['wheel'] = len(got['locomotion_mode'])
        t_ask = request(True)
        t_walked = mode_since('wheel', t_ask, SWITCH_TIME)
        print(f'leg_wheel -> wheel after walking: {t_walked - t_ask:.2f} s of sim time')
        assert t_walked - t_ask <= SWITCH_TIME + 0.1    # (the lift from the walked stance)
        chain.drive_for(1.0, 0.0)
        inject.publish(String(data='imu silent'))
        held = probe.wait_for(lambda: (gait_summary(probe) or {}).get('locomotion_phase') == 'hold'
                              and (gait_summary(probe) or {}).get('mode_fault', '') != ''
                              or not chain.alive(), 30.0)
        assert held, (gait_summary(probe), chain.output()[-6000:])
        robot = report_of(got['locomotion_state'][-1])
        assert robot is not None and robot.phase.value == 'hold'
        assert robot.fault is not None and 'IMU stale' in robot.fault
        inject.publish(String(data='clear imu'))
        chain.drive_for(0.5, 0.0)
        answer = clear_fault()
        assert answer.success, answer.message
        assert answer.message.startswith('cleared: IMU stale')
        assert '; robot: cleared: IMU stale' in answer.message
        assert probe.wait_for(lambda: (gait_summary(probe) or {}).get('mode_fault') == '', 5.0)
        robot_cleared = probe.wait_for(lambda: any(
            r is not None and r.fault is None and r.phase.value == 'walk'
            for r in map(report_of, got['locomotion_state'][-3:])), 10.0)
        assert robot_cleared, got['locomotion_state'][-3:]
        request(False)                  # the gait node leaves its hold
        chain.drive_for(0.5, 0.0)
        marks['wheel'] = len(got['locomotion_mode'])
        t_ask = request(True)
        t_again = mode_since('wheel', t_ask, SWITCH_TIME)
        print(f'wheel mode again after the clear: {t_again - t_ask:.2f} s of sim time')
        assert t_again - t_ask <= SWITCH_TIME + 0.1
        marks['leg_wheel'] = len(got['locomotion_mode'])
        t_back = request(False)
        mode_since('leg_wheel', t_back, SWITCH_TIME)
        chain.drive_for(0.5, 0.0)
        # a board lost: the bridge's safe state, and wheel mode refused with the bridge's note
        inject.publish(String(data='silent fl'))
        probe.wait_for(lambda: any(not r.available for r in map(
            report_of, got['locomotion_state'][-3:]) if r is not None), 10.0)
        chain.drive_for(0.3, 0.0)
        future = client.call_async(SetBool.Request(data=True))
        assert probe.wait_for(future.done, 10.0), chain.output()
        print(f'fl silent, bridge safe: ~/wheel_mode true: {future.result().message!r}')
        assert not future.result().success
        assert 'hw_bridge safe' in future.result().message
        answer = clear_fault()           # the bridge refuses: its safe state is latched
        assert not answer.success
        assert answer.message.startswith('the robot refused: hw_bridge safe (latched: ')
        assert answer.message.endswith('~/reset clears it; nothing cleared')
        assert chain.alive(), chain.output()
