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
chariot_ros.locomotion without ROS processes: the report, the mirrored inputs, the button.

- ``locomotion_state`` round trip, malformed messages rejected;
- the gait node's machine, stepped on a robot's reports the way the gait node steps it, goes
  through the same modes as the robot's machine (the robot a step ahead); a robot that did
  not follow measures nothing, so the gait node's transition times out;
- the tucked foot targets are the driver's tucked joint pose (inverse kinematics back);
- the joystick toggle fires on the press edge only.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
import pytest
from std_srvs.srv import Trigger

from chariot_gait.config import ChariotConfig
from chariot_model.balance import tucked_positions
from chariot_model.feet import ik_point
from chariot_model.kinematics import robot_kinematics
from chariot_model.modes import Mode, ModeMachine, ModeParams, Phase
from chariot_ros.locomotion import (answer_trigger, clear_refusal, cleared, JoyToggle,
                                    mirror_inputs, report_of, report_status, requested_mode,
                                    robot_past, RobotReport, wheel_mode_feet)

DT = 0.03    # [s] the gait node's period


def test_report_round_trip_and_malformed() -> None:
    report = RobotReport(phase=Phase.LIFT, fault=None, speed=0.25, feet_down=False,
                         legs_tucked=True, still=False, pitch=math.radians(1.5))
    back = report_of(report_status(report))
    assert back is not None
    assert back.phase is Phase.LIFT and back.mode is Mode.TO_WHEEL
    assert back.speed == pytest.approx(0.25) and back.pitch == pytest.approx(report.pitch)
    assert (back.feet_down, back.legs_tucked, back.still) == (False, True, False)
    assert back.fault is None
    faulty = report_of(report_status(RobotReport(phase=Phase.KICKSTAND, fault='IMU stale')))
    assert faulty is not None and faulty.fault == 'IMU stale'
    assert report_of(DiagnosticStatus(name='locomotion')) is None
    bad = report_status(report)
    bad.values = [KeyValue(key=kv.key, value='nan' if kv.key == 'speed' else kv.value)
                  for kv in bad.values]
    assert report_of(bad) is None
    bad.values = [KeyValue(key=kv.key, value='flying' if kv.key == 'phase' else kv.value)
                  for kv in bad.values]
    assert report_of(bad) is None


def test_requested_mode() -> None:
    assert requested_mode('to_wheel') == requested_mode('wheel') == 'wheel'
    assert requested_mode('to_leg_wheel') == requested_mode('leg_wheel') == 'leg_wheel'
    assert requested_mode('hover') is None


def _robot_script() -> list[tuple[Phase, bool, bool, float]]:
    """Return a robot's reports, one per gait period: phase, feet down, legs tucked, speed."""
    script = [(Phase.WALK, True, False, 0.0)] * 3
    script += [(Phase.SETTLE, True, False, 0.0)] * 4
    script += [(Phase.UNLOAD, False, False, 0.0)] * 10        # feet leave at once
    script += [(Phase.LIFT, False, False, 0.0)] * 10
    script += [(Phase.BALANCE, False, True, 0.0)] * 20
    script += [(Phase.SLOW, False, True, 0.3)] * 5
    script += [(Phase.SLOW, False, True, 0.01)] * 2
    script += [(Phase.LOWER, False, False, 0.0)] * 10
    script += [(Phase.SHARE, True, False, 0.0)] * 8
    script += [(Phase.WALK, True, False, 0.0)] * 20
    return script


def test_gait_node_machine_follows_the_robot() -> None:
    machine = ModeMachine(ModeParams())
    modes = [machine.mode]
    request_at = {3: 'wheel', 47: 'leg_wheel'}
    for k, (phase, down, tucked, speed) in enumerate(_robot_script()):
        if k in request_at:
            decision = machine.request(request_at[k], mirror_inputs(
                RobotReport(phase=phase), machine.phase, False, True, 0.0, None))
            assert decision.accepted, decision.reason
        report = RobotReport(phase=phase, feet_down=down, legs_tucked=tucked, speed=speed)
        machine.step(mirror_inputs(report, machine.phase, False, True, 0.0, None), DT)
        if machine.mode is not modes[-1]:
            modes.append(machine.mode)
    assert modes == [Mode.LEG_WHEEL, Mode.TO_WHEEL, Mode.WHEEL, Mode.TO_LEG_WHEEL,
                     Mode.LEG_WHEEL]
    assert machine.fault is None and machine.phase is Phase.WALK
    # every change came from a condition, none from a timeout
    assert all('timed out' not in r.cause for r in machine.history), machine.history


def test_the_gait_node_leaves_settle_only_after_the_robot() -> None:
    # the robot settling, its feet reported down (then flickering as they land): the gait
    # node's machine stays in settle (its targets would draw the settling robot's legs to the
    # tuck); once the robot unloads it follows
    params = ModeParams()
    machine = ModeMachine(params)
    assert machine.request('wheel', mirror_inputs(RobotReport(phase=Phase.WALK), machine.phase,
                                                  False, True, 0.0, None)).accepted
    machine.step(mirror_inputs(RobotReport(phase=Phase.WALK, feet_down=True), machine.phase,
                               False, True, 0.0, None), DT)
    assert machine.phase is Phase.SETTLE
    for k in range(int((params.settle_time + params.settle_grace + 0.5) / DT)):
        settling = RobotReport(phase=Phase.SETTLE, feet_down=k % 5 != 4)
        machine.step(mirror_inputs(settling, machine.phase, False, True, 0.0, None), DT)
        assert machine.phase is Phase.SETTLE, (k, machine.history)
    unloading = RobotReport(phase=Phase.UNLOAD, feet_down=False)
    for _ in range(int(params.settle_time / DT) + 2):
        machine.step(mirror_inputs(unloading, machine.phase, False, True, 0.0, None), DT)
    assert machine.phase in (Phase.UNLOAD, Phase.LIFT)


def test_a_robot_that_does_not_follow_measures_nothing() -> None:
    params = ModeParams()
    machine = ModeMachine(params)
    walking = RobotReport(phase=Phase.WALK, feet_down=True)    # never takes the request
    assert machine.request('wheel', mirror_inputs(walking, machine.phase, False, True, 0.0,
                                                  None)).accepted
    steps = int((params.transition_timeout + 1.0) / DT)
    seen = set()
    for _ in range(steps):
        machine.step(mirror_inputs(walking, machine.phase, False, True, 0.0, None), DT)
        seen.add(machine.phase)
    assert Phase.UNLOAD not in seen          # never unloaded on a robot that is walking
    assert machine.phase is Phase.WALK and machine.history[-1].cause == 'settle timed out'
    assert machine.fault is None


def test_no_report_refuses_and_is_a_fault_only_while_balancing() -> None:
    silent = 'no locomotion_state'
    inputs = mirror_inputs(None, Phase.WALK, False, True, 0.0, silent)
    assert not inputs.active and inputs.fault is None
    decision = ModeMachine(ModeParams()).request('wheel', inputs)
    assert not decision.accepted and decision.reason == 'bridge not active'
    assert mirror_inputs(None, Phase.BALANCE, False, True, 0.0, silent).fault == silent
    assert mirror_inputs(None, Phase.SETTLE, False, True, 0.0, silent).fault is None
    assert robot_past(Phase.LIFT, Phase.SETTLE) and not robot_past(Phase.SETTLE, Phase.LIFT)
    assert not robot_past(Phase.WALK, Phase.SETTLE)     # different paths
    assert robot_past(Phase.WALK, Phase.SLOW) and robot_past(Phase.HOLD, Phase.KICKSTAND)


def test_robot_fault_reaches_the_gait_node() -> None:
    machine = ModeMachine(ModeParams())
    machine.phase = Phase.BALANCE           # as after a switch (the robot reports balance)
    report = RobotReport(phase=Phase.KICKSTAND, fault='pitch +13.0 deg beyond 12 deg')
    machine.step(mirror_inputs(report, machine.phase, False, True, 0.0, None), DT)
    assert machine.phase is Phase.KICKSTAND and machine.fault == report.fault
    held = RobotReport(phase=Phase.HOLD, fault=report.fault, feet_down=True)
    machine.step(mirror_inputs(held, machine.phase, False, True, 0.0, None), DT)
    assert machine.phase is Phase.HOLD
    refused = machine.request('wheel', mirror_inputs(held, machine.phase, False, True, 0.0,
                                                     None))
    assert not refused.accepted and refused.reason.startswith('fault latched')


def test_tucked_feet_are_the_drivers_joint_pose(cfg: ChariotConfig) -> None:
    robot, params = cfg.robot, cfg.modes
    tucked, stance = wheel_mode_feet(robot, params)
    positions = tucked_positions(robot, params.tuck_hip, params.tuck_knee)
    for kin, target in zip(robot_kinematics(robot), tucked, strict=True):
        q = kin.inverse(*ik_point(target, robot)).q
        goal = [positions[name] for name in kin.joint_names]
        assert q == pytest.approx(goal, abs=1e-6)
        assert target.z > robot.ground_z + 0.1            # well off the ground
    assert all(f.z == pytest.approx(robot.ground_z) for f in stance)


def test_joy_toggle_press_edge_only() -> None:
    toggle = JoyToggle(2)
    held = [0, 0, 1, 0]
    assert [toggle.pressed(b) for b in ([0, 0, 0, 0], held, held, held)] == \
        [False, True, False, False]
    assert not toggle.pressed([0, 0, 0, 0])
    assert toggle.pressed(held)
    assert not toggle.pressed([1])                   # too short a message: not this button
    assert not JoyToggle(-1).pressed([1, 1, 1])      # off


def test_clear_fault_the_robot_first_and_only_in_the_hold() -> None:
    """The gait node clears its fault only in the hold and only after the robot cleared its."""
    m = ModeMachine(ModeParams())
    assert clear_refusal(m) is None                         # nothing latched: ask the robot
    m.phase, m.fault = Phase.KICKSTAND, 'wheel board lost'
    refused = clear_refusal(m)
    assert refused is not None and not refused.accepted
    assert 'not in the hold (kickstand)' in refused.reason
    m.phase = Phase.HOLD
    assert clear_refusal(m) is None
    robot_no = cleared(m, False, 'not in the hold (kickstand): ...')
    assert not robot_no.accepted and 'the robot refused' in robot_no.reason
    assert m.fault == 'wheel board lost'                    # the two never disagree
    ok = cleared(m, True, 'cleared: wheel board lost')
    assert ok.accepted and m.fault is None and m.phase is Phase.HOLD
    assert ok.reason == 'cleared: wheel board lost; robot: cleared: wheel board lost'
    response = answer_trigger(ok, Trigger.Response())
    assert response.success and response.message == ok.reason
