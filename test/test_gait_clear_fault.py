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
The gait node's ``~/clear_fault`` against robots that do not serve or do not answer, over DDS.

The gait node in its own process; the probe plays the robot on ``locomotion_state`` (its
reports walk the gait node's machine into wheel mode, then a latched fault brings it through
the kickstand into the hold), and serves ``locomotion_clear_fault`` or not:

- no robot serves it: refused at once, saying so, nothing cleared;
- a robot serves it but never answers: refused after ``CLEAR_ANSWER_TIMEOUT`` of wall time,
  saying so, nothing cleared, and the gait node stepped on meanwhile (foot_targets kept
  coming: its ~/clear_fault awaits in a callback group of its own);
- a robot that answers: cleared, both answers in the message.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
import pytest
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.task import Future
from ros_helpers import environment, gait_summary, NodeProcess, Probe, shifted_domain, \
    spawn_node
from std_srvs.srv import SetBool, Trigger

from chariot_model.modes import Phase
from chariot_model.wheel_driver import RobotReport
from chariot_ros.gait_node import CLEAR_ANSWER_TIMEOUT
from chariot_ros.locomotion import CLEAR_FAULT_SERVICE, report_status, STATE_TOPIC

DOMAIN_ID = shifted_domain(89)
REPORT_PERIOD = 0.05     # [s] between the fake robot's locomotion_state
FAULT = 'IMU stale (the fake robot)'


class FakeRobot:
    """The probe as the robot: its locomotion_state reports and its service, if any."""

    def __init__(self, probe: Probe, gait: NodeProcess) -> None:
        """Publish reports from ``probe``; call the gait node's services."""
        self.probe, self.gait = probe, gait
        self.report = RobotReport(phase=Phase.WALK)
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            node = probe.node
            self.pub = node.create_publisher(DiagnosticStatus, STATE_TOPIC, 10)
            self.wheel = node.create_client(SetBool, '/gait/wheel_mode')
            self.clear = node.create_client(Trigger, '/gait/clear_fault')
        self.service: Any = None

    def spin(self, seconds: float) -> None:
        """Report every REPORT_PERIOD for ``seconds`` while spinning."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.pub.publish(report_status(self.report))
            self.probe.spin(REPORT_PERIOD)
            assert self.gait.alive(), self.gait.output()

    def summary(self) -> dict[str, str]:
        """Return the key/values of the gait node's newest summary on /diagnostics."""
        return gait_summary(self.probe) or {}

    def until(self, predicate: Any, seconds: float) -> None:
        """Report and spin until ``predicate()``; fail after ``seconds``."""
        end = time.monotonic() + seconds
        while not predicate():
            assert time.monotonic() < end, (self.summary(), self.gait.output()[-3000:])
            self.spin(REPORT_PERIOD)

    def call(self, client: Any, request: Any, seconds: float = 10.0) -> Any:
        """Call a gait node service while reporting; return the response."""
        assert self.probe.wait_for(client.service_is_ready, 10.0)
        future = client.call_async(request)
        self.until(future.done, seconds)
        return future.result()


@pytest.fixture
def robot(tmp_path: Path) -> Iterator[FakeRobot]:
    """Start the gait node (wall time) and the fake robot; yield once the node hears it."""
    gait = spawn_node(DOMAIN_ID, tmp_path / 'gait.log')
    probe = Probe(DOMAIN_ID)
    try:
        fake = FakeRobot(probe, gait)
        fake.until(lambda: fake.summary().get('robot_state_age', 'none') != 'none', 30.0)
        yield fake
    finally:
        probe.close()
        gait.stop()


def test_clear_fault_without_an_answering_robot(robot: FakeRobot) -> None:
    answer = robot.call(robot.clear, Trigger.Request())
    print(f'no service, no fault: {answer.message!r}')
    assert not answer.success
    assert answer.message.startswith(f'no robot serves {CLEAR_FAULT_SERVICE}')
    # wheel mode as the robot reports it, then its fault: the kickstand, the hold
    assert robot.call(robot.wheel, SetBool.Request(data=True)).success
    robot.report = RobotReport(phase=Phase.BALANCE, feet_down=False, legs_tucked=True)
    robot.until(lambda: robot.summary().get('locomotion_phase') == 'balance', 10.0)
    robot.report = RobotReport(phase=Phase.KICKSTAND, fault=FAULT, feet_down=False)
    robot.until(lambda: robot.summary().get('locomotion_phase') == 'kickstand', 10.0)
    answer = robot.call(robot.clear, Trigger.Request())
    print(f'in the kickstand: {answer.message!r}')
    assert not answer.success and answer.message.startswith('not in the hold (kickstand)')
    robot.report = RobotReport(phase=Phase.HOLD, fault=FAULT)
    robot.until(lambda: robot.summary().get('locomotion_phase') == 'hold', 10.0)
    assert robot.summary()['mode_fault'] == FAULT
    # in the hold, nobody serves locomotion_clear_fault: said at once, nothing cleared
    t0 = time.monotonic()
    answer = robot.call(robot.clear, Trigger.Request())
    print(f'in the hold, no service: {answer.message!r} after {time.monotonic() - t0:.2f} s')
    assert not answer.success
    assert answer.message == (f'no robot serves {CLEAR_FAULT_SERVICE} (is the sim node or '
                              'hw_bridge running?): nothing cleared')
    # a robot that serves it and never answers: said after the timeout, the gait steps on
    asked = []

    async def never(request: Trigger.Request, response: Trigger.Response) -> Any:
        asked.append(time.monotonic())
        return await Future()
    with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
        robot.service = robot.probe.node.create_service(
            Trigger, CLEAR_FAULT_SERVICE, never, callback_group=MutuallyExclusiveCallbackGroup())
    deadline = time.monotonic() + 20.0
    while not asked:           # until the gait node has discovered the service
        assert time.monotonic() < deadline, robot.gait.output()[-3000:]
        t0 = time.monotonic()
        answer = robot.call(robot.clear, Trigger.Request(), seconds=3 * CLEAR_ANSWER_TIMEOUT)
        waited = time.monotonic() - t0
        robot.spin(0.2)
    targets = [r.t for r in robot.probe.msgs['foot_targets'] if t0 <= r.t <= t0 + waited]
    print(f'a robot that never answers: {answer.message!r} after {waited:.2f} s; '
          f'{len(targets)} foot_targets meanwhile')
    assert not answer.success
    assert answer.message == (f'the robot did not answer {CLEAR_FAULT_SERVICE} within '
                              f'{CLEAR_ANSWER_TIMEOUT:g} s: nothing cleared')
    assert CLEAR_ANSWER_TIMEOUT <= waited <= CLEAR_ANSWER_TIMEOUT + 2.0
    assert len(targets) >= 10 * CLEAR_ANSWER_TIMEOUT      # 33 Hz: the gait stepped on
    assert robot.summary()['mode_fault'] == FAULT
    # a robot that answers: both cleared
    robot.probe.node.destroy_service(robot.service)

    def clears(request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = True, f'cleared: {FAULT}'
        robot.report = RobotReport(phase=Phase.WALK)
        return response
    with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
        robot.service = robot.probe.node.create_service(Trigger, CLEAR_FAULT_SERVICE, clears)
    deadline = time.monotonic() + 20.0
    while True:
        answer = robot.call(robot.clear, Trigger.Request(), seconds=3 * CLEAR_ANSWER_TIMEOUT)
        if answer.success or time.monotonic() > deadline:
            break
        robot.spin(0.5)          # (the answer of the old service's discovery: retried)
    print(f'a robot that answers: {answer.message!r}')
    assert answer.success, answer.message
    assert answer.message == f'cleared: {FAULT}; robot: cleared: {FAULT}'
    robot.until(lambda: robot.summary().get('mode_fault') == '', 5.0)
