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
hw_bridge with ``loop_process``: the control loop in a process of its own.

Over DDS (each test its own rclpy Context on a ROS_DOMAIN_ID from ``shifted_domain(160)``):
the node in this process, its control process spawned with the emulated boards beside the
loop (:func:`chariot_hw.loop_process.emulated_bus`), a probe publishing foot_targets and
reading joint_states and /diagnostics.  Without ROS: the node's process killed (the control
process exits), and the command pipe closed (the drivers left disabled, zero torque).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
import itertools
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import time
from typing import Any

import can
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3
from hw_rig import CONFIG, ROOT
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from ros_helpers import dds_env, environment, shifted_domain, WHEEL_RADIUS
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from chariot_gait.config import load_config
from chariot_hw.config import HwConfig, load_hw_config
from chariot_hw.loop_process import (emulated_bus, EmulatedBus, ProcessArgs, ProcessController,
                                     run_control)
from chariot_hw.shared_state import Exchange, Shape
from chariot_model.balance import balance_from_params
from chariot_model.feet import stance
from chariot_model.geometry import RobotGeometry
from chariot_model.modes import modes_from_params, Phase
from chariot_model.params_file import node_section, read_parameter_file, SHARED
from chariot_ros.bridge_node import BridgeNode

DOMAINS = itertools.count(shifted_domain(160))
_CHANNELS = itertools.count()


class ProcessHarness:
    """Bridge node (loop_process) + probe in one context; spun by the test."""

    def __init__(self) -> None:
        """Start the node, configure and activate it (its control process starts)."""
        self.domain = next(DOMAINS)
        self._env = environment(dds_env(self.domain))
        self._env.__enter__()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        self.robot = load_config(CONFIG).robot
        values = {'can_interface': 'virtual', 'can_channel': f'bridge-process-{next(_CHANNELS)}',
                  'configure_timeout': 0.5, 'sched_priority': 0, 'autostart': False,
                  'diagnostics_period': 0.1, 'feedback_timeout_cycles': 5, 'target_timeout': 0.4,
                  'drop_limit': 0.6,     # as test_hw_node: the slack of a loaded machine
                  'loop_process': True}
        self.node = BridgeNode(bus_factory=emulated_bus, context=self.context,
                               parameter_overrides=[Parameter(k, value=v)
                                                    for k, v in values.items()])
        self.probe = rclpy.create_node('hw_probe', context=self.context)
        self.joint_states: list[JointState] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.probe.create_subscription(JointState, 'joint_states', self.joint_states.append, 50)
        self.probe.create_subscription(DiagnosticArray, '/diagnostics',
                                       self.diagnostics.append, 50)
        self.pub_targets = self.probe.create_publisher(MultiDOFJointTrajectory,
                                                       'foot_targets', 10)
        self.reset = self.probe.create_client(Trigger, '/hw_bridge/reset')
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        assert self.node.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert self.node.trigger_activate() == TransitionCallbackReturn.SUCCESS

    @property
    def controller(self) -> ProcessController:
        """Return the node's handle on its control process."""
        ctrl = self.node.controller
        assert isinstance(ctrl, ProcessController)
        return ctrl

    def spin(self, seconds: float, publish: bool = False, dx: float = 0.0) -> None:
        """Spin for ``seconds``, publishing targets at 33 Hz if ``publish``."""
        end = time.monotonic() + seconds
        next_publish = time.monotonic()
        while time.monotonic() < end:
            if publish and time.monotonic() >= next_publish:
                self.publish_targets(dx)
                next_publish += 0.03
            self.executor.spin_once(timeout_sec=0.01)

    def publish_targets(self, dx: float = 0.0, x: float | None = None) -> None:
        """Publish the stance (the first foot ``dx`` forward, or at ``x``)."""
        msg = MultiDOFJointTrajectory()
        msg.header.frame_id = 'base_link'
        msg.joint_names = list(self.robot.leg_names)
        point = MultiDOFJointTrajectoryPoint()
        point.transforms = [Transform(translation=Vector3(
            x=leg.workspace.centre[0] + (dx if i == 0 else 0.0), y=leg.workspace.centre[1],
            z=-WHEEL_RADIUS), rotation=Quaternion(w=1.0)) for i, leg in enumerate(self.robot.legs)]
        if x is not None:
            point.transforms[0].translation.x = x
        point.velocities = [Twist() for _ in self.robot.legs]
        msg.points = [point]
        self.pub_targets.publish(msg)

    def status(self, name: str = 'hw_bridge: bridge') -> DiagnosticStatus | None:
        """Return the last status of that name on /diagnostics."""
        for msg in reversed(self.diagnostics):
            for status in msg.status:
                if status.name == name:
                    return status
        return None

    def values(self, name: str = 'hw_bridge: bridge') -> dict[str, str]:
        """Return the key/values of the last status of that name."""
        status = self.status(name)
        return {kv.key: kv.value for kv in status.values} if status is not None else {}

    def wait_for(self, what: Any, seconds: float, publish: bool = False) -> bool:
        """Spin until ``what()`` is true; tell whether it became so in time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if what():
                return True
            self.spin(0.05, publish=publish)
        return bool(what())

    def close(self) -> None:
        """Shut everything down (the node first: the control process stops)."""
        self.node.shutdown_bridge()
        self.executor.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self._env.__exit__(None, None, None)


@pytest.fixture
def harness() -> Iterator[ProcessHarness]:
    """Yield an active bridge whose loop runs in its control process."""
    h = ProcessHarness()
    try:
        yield h
    finally:
        h.close()


def test_targets_in_frames_out_joint_states_out(harness: ProcessHarness) -> None:
    """Targets validated here drive the boards of the control process; joint_states come back."""
    ctrl = harness.controller
    assert ctrl.pid is not None and ctrl.pid != os.getpid() and ctrl.alive
    harness.spin(0.5, publish=True)
    first = harness.joint_states[-1] if harness.joint_states else None
    frames_before = int(harness.values('hw_bridge: board fl').get('feedback_frames', '0'))
    harness.spin(1.5, publish=True, dx=0.03)
    assert first is not None and len(harness.joint_states) > 50
    last = harness.joint_states[-1]
    values = harness.values()
    assert values['loop_process'] == 'True' and values['control_pid'] == str(ctrl.pid)
    assert values['mode'] == 'active', values
    assert int(values['targets_accepted']) >= 10            # counted on the node's side
    assert int(values['loop_cycles']) > 50                   # from the control process
    # every command frame is answered by a feedback frame of the emulated board
    frames_after = int(harness.values('hw_bridge: board fl').get('feedback_frames', '0'))
    assert frames_after - frames_before > 50
    fl = [i for i, name in enumerate(last.name) if name.startswith('fl_')]
    # the leg was driven (torques while it moved; at rest on the gravity-free emulated joints
    # the torque settles to zero)
    assert any(abs(msg.effort[i]) > 0.01 for msg in harness.joint_states for i in fl)
    assert max(abs(last.position[i] - first.position[i]) for i in fl) > 0.005


def test_validation_on_diagnostics(harness: ProcessHarness) -> None:
    """A target at 1e308 is rejected on the node's side and named on /diagnostics."""
    harness.spin(0.3, publish=True)
    harness.publish_targets(x=1e308)
    assert harness.wait_for(
        lambda: harness.values().get('last_target_issue', '').startswith('rejected'), 2.0)
    values = harness.values()
    assert int(values['targets_rejected']) >= 1
    assert 'fl' in values['last_target_issue']


def test_reset_service(harness: ProcessHarness) -> None:
    """Stale targets latch the safe state in the control process; ~/reset leaves it."""
    harness.spin(0.5, publish=True)
    assert harness.wait_for(lambda: harness.values().get('mode') == 'safe', 3.0)
    status = harness.status()
    assert status is not None and status.level == DiagnosticStatus.ERROR
    assert 'foot targets stale' in harness.values()['reason']
    assert harness.reset.wait_for_service(timeout_sec=5.0)
    future = harness.reset.call_async(Trigger.Request())
    end = time.monotonic() + 5.0
    while not future.done() and time.monotonic() < end:
        harness.spin(0.05, publish=True)
    result = future.result()
    assert result is not None and result.success, result
    assert result.message.startswith('reset; was: foot targets stale')
    assert harness.wait_for(lambda: harness.values().get('mode') == 'active', 2.0,
                            publish=True)


def test_killed_control_process_is_an_error(harness: ProcessHarness) -> None:
    """SIGKILL of the control process: ERROR on /diagnostics at once, reset refused."""
    harness.spin(0.5, publish=True)
    pid = harness.controller.pid
    assert pid is not None
    killed = time.monotonic()
    os.kill(pid, signal.SIGKILL)

    def died() -> bool:
        status = harness.status()
        return status is not None and 'CONTROL PROCESS DIED' in status.message
    assert harness.wait_for(died, 2.0, publish=True)
    assert time.monotonic() - killed < 1.0
    status = harness.status()
    assert status is not None and status.level == DiagnosticStatus.ERROR
    assert harness.values()['mode'] == 'safe'
    assert not harness.node.controller.request_reset(0.1)   # type: ignore[union-attr]


PARENT = """
import sys, time
from dataclasses import replace
from chariot_gait.config import load_config
from chariot_hw.config import load_hw_config
from chariot_hw.loop_process import emulated_bus, ProcessController

if __name__ == '__main__':
    robot = load_config(sys.argv[1]).robot
    hw = replace(load_hw_config(sys.argv[1], robot), can_interface='virtual',
                 can_channel='parent-gone', sched_priority=0)
    ctrl = ProcessController(hw, robot, emulated_bus, log=lambda line: None)
    assert ctrl.start() == []
    ctrl.enable()
    print(ctrl.pid, flush=True)
    time.sleep(60)
"""


def _exited(pid: int) -> bool:
    """Tell whether ``pid`` is gone or a zombie."""
    try:
        with open(f'/proc/{pid}/stat') as stat:
            return stat.read().rsplit(')', 1)[1].split()[0] in ('Z', 'X')
    except FileNotFoundError:
        return True


def test_control_process_exits_when_the_node_dies(tmp_path: Any) -> None:
    """The node's process killed: its control process sees the parent gone and exits."""
    script = tmp_path / 'parent.py'
    script.write_text(PARENT)
    parent = subprocess.Popen([sys.executable, str(script), str(CONFIG)], cwd=ROOT,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert parent.stdout is not None
        child = int(parent.stdout.readline())
        assert not _exited(child)
        parent.kill()
        parent.wait(timeout=5.0)
        killed = time.monotonic()
        while not _exited(child) and time.monotonic() - killed < 3.0:
            time.sleep(0.01)
        assert _exited(child), 'the control process outlived its node'
    finally:
        parent.kill()
        parent.wait(timeout=5.0)


class KeptBus:
    """A bus factory that keeps the bus it made (an in-thread run, nothing pickled)."""

    def __init__(self) -> None:
        """Nothing made yet."""
        self.bus: EmulatedBus | None = None

    def __call__(self, config: HwConfig) -> can.BusABC:
        """Make the emulated bus."""
        self.bus = EmulatedBus(config)
        return self.bus


def test_closed_pipe_leaves_the_drivers_disabled() -> None:
    """The node's end of the pipe closed: the loop stops, zero torque, drivers disabled."""
    robot = load_config(CONFIG).robot
    hw = replace(load_hw_config(CONFIG, robot), can_interface='virtual',
                 can_channel='pipe-closed', sched_priority=0)
    exchange = Exchange.create(Shape.of(hw, len(robot.legs)))
    context = multiprocessing.get_context('spawn')
    commands, child_commands = context.Pipe()
    events, child_events = context.Pipe(duplex=False)
    factory = KeptBus()
    args = ProcessArgs(exchange.name, hw, robot, factory, os.getppid())
    runner = threading.Thread(target=run_control, args=(child_commands, child_events, args))
    runner.start()
    try:
        assert commands.poll(10.0)
        assert commands.recv()[3] == []                       # every board answered
        commands.send(('enable', 1))
        assert commands.poll(2.0) and commands.recv() == ('enable', 1, True)
        time.sleep(0.1)
        assert factory.bus is not None
        boards = factory.bus.emulator.boards.values()
        assert all(board.enabled for board in boards)
        commands.close()
        runner.join(timeout=5.0)
        assert not runner.is_alive()
        assert all(board.enabled == 0 and board.torques_raw == [0, 0, 0] for board in boards)
    finally:
        commands.close()
        events.close()
        runner.join(timeout=5.0)
        exchange.close()


def wheel_mode_controller(channel: str) -> tuple[ProcessController, RobotGeometry]:
    """Return a wheel-mode ProcessController on emulated boards (own channel) and its robot."""
    robot = load_config(CONFIG).robot
    hw = replace(load_hw_config(CONFIG, robot), can_interface='virtual',
                 can_channel=channel, sched_priority=0)
    shared = node_section(read_parameter_file(CONFIG), SHARED)
    return ProcessController(hw, robot, emulated_bus, log=lambda line: None,
                             wheel_mode=(balance_from_params(shared),
                                         modes_from_params(shared))), robot


def offer_standing(ctrl: ProcessController, robot: RobotGeometry, seconds: float) -> None:
    """Offer the standing stance and a zero wheel command every 20 ms for ``seconds``."""
    feet = stance(robot)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ctrl.offer_targets(list(robot.leg_names), [f.position for f in feet],
                           [(0.0, 0.0, 0.0)] * len(feet))
        ctrl.offer_wheels(0.0, 0.0)
        time.sleep(0.02)


def test_wheel_mode_request_reaches_the_control_process() -> None:
    """locomotion_mode through the shared inputs; the cycle's machine back in the snapshot."""
    ctrl, robot = wheel_mode_controller('wheel-request')

    def offer(seconds: float) -> None:
        offer_standing(ctrl, robot, seconds)
    try:
        assert ctrl.start() == []
        ctrl.enable()
        offer(0.3)
        report = ctrl.snapshot.locomotion
        assert report is not None and report.phase is Phase.WALK and report.available
        assert not ctrl.offer_locomotion('to_wheel')            # not a mode to ask for
        assert ctrl.offer_locomotion('wheel')
        phases = set()
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            offer(0.02)
            report = ctrl.snapshot.locomotion
            assert report is not None
            phases.add(report.phase)
            if report.fault is not None:
                break
        # no imu/data at all: lifting, the kickstand finds the IMU stale, the legs come down
        print(f'phases seen: {sorted(p.value for p in phases)}; fault {report.fault!r}')
        assert Phase.UNLOAD in phases or Phase.LIFT in phases
        assert report.fault is not None and 'IMU stale' in report.fault
    finally:
        ctrl.close()


def test_clear_fault_reaches_the_control_process_and_answers() -> None:
    """
    The clear of wheel mode's fault through the pipe, the cycle's answer back.

    No imu/data: lifting, the kickstand latches IMU stale and lands the legs (the hold).
    Cleared there: the answer says so and the machine leaves the hold; disabled: refused.
    """
    ctrl, robot = wheel_mode_controller('wheel-clear')

    def offer(seconds: float) -> None:
        offer_standing(ctrl, robot, seconds)

    def phase_within(phase: Phase, seconds: float) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            offer(0.02)
            report = ctrl.snapshot.locomotion
            if report is not None and report.phase is phase:
                return True
        return False

    try:
        assert ctrl.start() == []
        ctrl.enable()
        offer(0.3)
        assert ctrl.request_clear_fault(timeout=2.0)
        assert ctrl.clear_answer.accepted and ctrl.clear_answer.reason == 'no fault latched'
        assert ctrl.offer_locomotion('wheel')
        assert phase_within(Phase.HOLD, 10.0), ctrl.snapshot.locomotion
        report = ctrl.snapshot.locomotion
        assert report is not None and report.fault is not None and 'IMU stale' in report.fault
        assert ctrl.offer_locomotion('leg_wheel')       # the gait node's hold: leg_wheel
        offer(0.3)
        assert ctrl.snapshot.locomotion.phase is Phase.HOLD     # the fault holds it there
        assert ctrl.request_clear_fault(timeout=2.0)
        print(f'clear_fault in the hold: {ctrl.clear_answer}')
        assert ctrl.clear_answer.accepted
        assert ctrl.clear_answer.reason.startswith('cleared: IMU stale')
        assert phase_within(Phase.WALK, 2.0), ctrl.snapshot.locomotion
        assert ctrl.snapshot.locomotion.fault is None
        ctrl.disable()
        assert ctrl.request_clear_fault(timeout=2.0)
        print(f'clear_fault disabled: {ctrl.clear_answer}')
        assert not ctrl.clear_answer.accepted
        assert ctrl.clear_answer.reason == 'hw_bridge disabled'
    finally:
        ctrl.close()
    assert not ctrl.request_clear_fault(timeout=0.5)    # no process: no answer
