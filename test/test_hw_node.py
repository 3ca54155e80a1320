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
The hw_bridge node against emulated boards: lifecycle, topics, diagnostics, ~/reset.

The node, the emulated boards (a thread on the same python-can virtual channel) and a probe
run in the pytest process, each test with its own rclpy Context on ROS_DOMAIN_ID 100-109.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import replace
import itertools
import time
from typing import Any

import can
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Quaternion, Transform, Twist, TwistStamped, Vector3
from nav_msgs.msg import Odometry
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from ros_helpers import dds_env, environment, LEGS, shifted_domain, WHEEL_RADIUS
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from chariot_gait.config import load_config
from chariot_hw.config import load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.emulator import BoardEmulator, SimplePlant
from chariot_ros.bridge_node import BridgeNode

DOMAINS = itertools.count(shifted_domain(100))
_CHANNELS = itertools.count()


class Harness:
    """Node + emulator + probe in one context; the executor spins in a thread."""

    def __init__(self, boards: bool = True, start: bool = True, **params: Any) -> None:
        """
        Start everything; ``params`` override the node's parameters.

        ``start``: configure and activate once the probe exists (creating a node holds the
        GIL long enough to starve the control thread past the boards' 20 ms watchdog).
        """
        self.domain = next(DOMAINS)
        self._env = environment(dds_env(self.domain))
        self._env.__enter__()
        self.channel = f'hw-node-{next(_CHANNELS)}'
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        robot = load_config('config/chariot3.yaml').robot
        self.emu_bus = can.Bus(interface='virtual', channel=self.channel)
        self.emu: BoardEmulator | None = None
        if boards:
            # The boards' 20 ms watchdog is tested hand-stepped (test_hw_faults.py); here the
            # emulator shares the GIL with ROS and the loop, so it gets more slack.
            hw = replace(load_hw_config('config/chariot3.yaml', robot), board_timeout=0.2)
            home = Controller(self.emu_bus, time.monotonic, hw, robot).home_pose()
            self.emu = BoardEmulator(self.emu_bus, time.monotonic, hw,
                                     SimplePlant(dict(home)), home)
            self.emu.start()
        # More slack for the bridge's watchdogs: here it shares the GIL with the emulator and
        # ROS.  Feedback: 5 cycles = 25 ms, the most that keeps the 16-bit wrap unambiguous at
        # max_joint_speed; foot targets: 0.4 s; dropped feedback: 60 % (frames starved, not
        # lost).  The defaults (3 cycles, 0.2 s, 20 %) are tested hand-stepped in
        # test_hw_faults.py and test_hw_isolation.py.
        values = {'can_interface': 'virtual', 'can_channel': self.channel,
                  'configure_timeout': 0.3, 'sched_priority': 0, 'autostart': False,
                  'diagnostics_period': 0.1, 'feedback_timeout_cycles': 5, 'target_timeout': 0.4,
                  'drop_limit': 0.6,
                  'loop_process': False,     # the emulator's virtual bus is this process's
                  **params}
        self.node = BridgeNode(context=self.context, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
        self.probe = rclpy.create_node('hw_probe', context=self.context)
        self.msgs: dict[str, list[Any]] = {'joint_states': [], 'odom': [], '/diagnostics': []}
        for topic, kind in (('joint_states', JointState), ('odom', Odometry),
                            ('/diagnostics', DiagnosticArray)):
            self.probe.create_subscription(kind, topic, self._keep(topic), 50)
        self.pub_targets = self.probe.create_publisher(MultiDOFJointTrajectory,
                                                       'foot_targets', 10)
        self.pub_cmd = self.probe.create_publisher(TwistStamped, 'cmd_vel_limited', 10)
        self.reset = self.probe.create_client(Trigger, '/hw_bridge/reset')
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        self.robot = robot
        if start:
            assert self.node.trigger_configure() == TransitionCallbackReturn.SUCCESS
            assert self.node.trigger_activate() == TransitionCallbackReturn.SUCCESS

    def _keep(self, topic: str) -> Callable[[Any], None]:
        return self.msgs[topic].append

    def spin(self, seconds: float, publish: bool = False, v: float = 0.0) -> None:
        """Spin for ``seconds``, publishing standing targets at 33 Hz if ``publish``."""
        end = time.monotonic() + seconds
        next_publish = time.monotonic()
        while time.monotonic() < end:
            if publish and time.monotonic() >= next_publish:
                self.publish_targets(v)
                next_publish += 0.03
            self.executor.spin_once(timeout_sec=0.01)

    def publish_targets(self, v: float = 0.0) -> None:
        """Publish the stance (feet at the workspace centres) and a body velocity."""
        msg = MultiDOFJointTrajectory()
        msg.header.frame_id = 'base_link'
        msg.joint_names = list(self.robot.leg_names)
        point = MultiDOFJointTrajectoryPoint()
        point.transforms = [Transform(translation=Vector3(
            x=leg.workspace.centre[0], y=leg.workspace.centre[1], z=-WHEEL_RADIUS),
            rotation=Quaternion(w=1.0)) for leg in self.robot.legs]
        point.velocities = [Twist() for _ in self.robot.legs]
        msg.points = [point]
        self.pub_targets.publish(msg)
        cmd = TwistStamped()
        cmd.twist.linear.x = v
        self.pub_cmd.publish(cmd)

    def bridge_status(self) -> DiagnosticStatus | None:
        """Return the last 'hw_bridge: bridge' status."""
        for msg in reversed(self.msgs['/diagnostics']):
            for status in msg.status:
                if status.name == 'hw_bridge: bridge':
                    return status
        return None

    def close(self) -> None:
        """Shut everything down (the node first, leaving the boards safe)."""
        self.node.shutdown_bridge()
        self.executor.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()
        if self.emu is not None:
            self.emu.stop()
        self.emu_bus.shutdown()
        rclpy.try_shutdown(context=self.context)
        self._env.__exit__(None, None, None)


@pytest.fixture
def harness() -> Iterator[Harness]:
    """Yield an autostarted bridge on emulated boards."""
    h = Harness()
    try:
        yield h
    finally:
        h.close()


def test_autostart_configures_and_activates() -> None:
    h = Harness(start=False, autostart=True)
    try:
        assert h.node.controller is not None and h.node.loop is not None
        assert h.node.loop.running
        h.spin(0.5, publish=True)
        assert h.msgs['joint_states']
    finally:
        h.close()


def test_publishes_the_sim_topics(harness: Harness) -> None:
    harness.spin(1.0, publish=True, v=0.2)
    js = harness.msgs['joint_states']
    assert js, 'no joint_states'
    names = [f'{leg}_{j}' for leg in LEGS for j in ('yaw', 'hip', 'knee')]
    assert list(js[-1].name) == names + ['wheel_left', 'wheel_right']
    assert len(js[-1].position) == len(js[-1].velocity) == len(js[-1].effort) == 14
    odom = harness.msgs['odom'][-1]
    assert odom.header.frame_id == 'odom' and odom.child_frame_id == 'base_link'
    assert odom.pose.pose.position.x > 0.02         # moving forward (discovery takes a while)
    status = harness.bridge_status()
    assert status is not None and status.level == DiagnosticStatus.OK, status.message
    boards = {s.name for m in harness.msgs['/diagnostics'] for s in m.status}
    assert {f'hw_bridge: board {b}' for b in ('fl', 'fr', 'hl', 'hr', 'wheels')} <= boards


def test_stale_targets_error_then_reset(harness: Harness) -> None:
    harness.spin(0.5, publish=True)
    harness.spin(0.8)                       # the gait node dies (target_timeout 0.4 s)
    status = harness.bridge_status()
    assert status is not None and status.level == DiagnosticStatus.ERROR
    assert 'stale' in status.message
    assert harness.reset.wait_for_service(timeout_sec=2.0)
    future = harness.reset.call_async(Trigger.Request())
    end = time.monotonic() + 3.0
    while not future.done() and time.monotonic() < end:
        harness.executor.spin_once(timeout_sec=0.02)
    assert future.done() and future.result().success, future.result()
    harness.msgs['/diagnostics'].clear()
    harness.spin(0.4, publish=True)
    status = harness.bridge_status()
    assert status is not None and status.level == DiagnosticStatus.OK, status.message


def test_configure_fails_without_boards() -> None:
    h = Harness(boards=False, start=False)
    try:
        assert h.node.trigger_configure() == TransitionCallbackReturn.FAILURE
        h.spin(0.3)
        status = h.bridge_status()
        assert status is not None and 'no heartbeat from fl, fr, hl, hr, wheels' in \
            status.message
    finally:
        h.close()


def test_deactivate_zeroes_and_reactivate(harness: Harness) -> None:
    harness.spin(0.3, publish=True)
    assert harness.node.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
    time.sleep(0.05)
    assert harness.emu is not None
    assert all(t == 0.0 for t in harness.emu.joint_torques().values())
    assert harness.node.trigger_activate() == TransitionCallbackReturn.SUCCESS
    harness.spin(0.3, publish=True)
    status = harness.bridge_status()
    assert status is not None and status.level == DiagnosticStatus.OK, status.message


def test_same_topics_as_the_sim_node(harness: Harness) -> None:
    from chariot_ros.sim_node import SimNode
    sim = SimNode(context=harness.context)
    try:
        harness.executor.add_node(sim)
        harness.spin(0.5)
        graph = harness.probe

        def topics(fn: Callable[[str, str], list[Any]], name: str) -> dict[str, list[str]]:
            return {t: list(k) for t, k in fn(name, '/') if not t.startswith(('/rosout',
                                                                              '/parameter'))}

        sim_pubs = topics(graph.get_publisher_names_and_types_by_node, 'sim')
        hw_pubs = topics(graph.get_publisher_names_and_types_by_node, 'hw_bridge')
        for topic in ('/joint_states', '/odom', '/diagnostics'):
            assert hw_pubs[topic] == sim_pubs[topic], topic
        sim_subs = topics(graph.get_subscriber_names_and_types_by_node, 'sim')
        hw_subs = topics(graph.get_subscriber_names_and_types_by_node, 'hw_bridge')
        # the bridge also takes imu/data (the robot's IMU driver; the sim publishes its own)
        imu = hw_subs.pop('/imu/data')
        assert imu == sim_pubs['/imu/data'] == ['sensor_msgs/msg/Imu']
        # the sim's own fault injection (as chariot-hil's): no robot has it
        assert sim_subs.pop('/sim/inject_fault') == ['std_msgs/msg/String']
        assert sim_subs == hw_subs
        assert harness.node.controller is not None
        assert harness.node.controller.names == sim.sim.joint_names
    finally:
        harness.executor.remove_node(sim)
        sim.destroy_node()


def test_error_reaches_diagnostics_at_once() -> None:
    """A latch is published at once, not at the next diagnostics period (10 s here)."""
    h = Harness(diagnostics_period=10.0)
    try:
        h.spin(0.5, publish=True)
        last = h.node.get_clock().now().nanoseconds * 1e-9
        h.spin(1.0)                          # the gait node dies (target_timeout 0.4 s)
        errors = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                  for m in h.msgs['/diagnostics'] for s in m.status
                  if s.name == 'hw_bridge: bridge' and s.level == DiagnosticStatus.ERROR]
        assert errors, 'no ERROR on /diagnostics'
        delay = errors[0] - last
        print(f'ERROR on /diagnostics {delay:.3f} s after the last target '
              f'(target_timeout 0.4 s, diagnostics_period 10 s)')
        assert delay < 0.4 + 0.1
    finally:
        h.close()


def test_second_gait_source_is_a_fault_named_on_diagnostics(harness: Harness) -> None:
    """Two gait nodes publishing foot_targets: the bridge holds and names the cause."""
    other = rclpy.create_node('gait', context=harness.context)
    try:
        second = other.create_publisher(MultiDOFJointTrajectory, 'foot_targets', 10)
        harness.spin(0.3, publish=True)
        first = harness.pub_targets
        end = time.monotonic() + 1.0
        while time.monotonic() < end:                   # both at 33 Hz, interleaved
            harness.publish_targets()
            harness.pub_targets = second
            harness.publish_targets()
            harness.pub_targets = first
            harness.spin(0.03)
        harness.spin(0.2)
        status = harness.bridge_status()
        assert status is not None and status.level == DiagnosticStatus.ERROR
        assert 'second gait source on foot_targets' in status.message, status.message
        values = {kv.key: kv.value for kv in status.values}
        assert values['safe_state'] == 'hold'
        assert '/gait' in values['foot_targets_publishers']
        assert '/hw_probe' in values['foot_targets_publishers']
        assert int(values['targets_second_source']) > 0
    finally:
        other.destroy_node()


def _reset(harness: Harness) -> Any:
    """Call ~/reset; return its response."""
    assert harness.reset.wait_for_service(timeout_sec=2.0)
    future = harness.reset.call_async(Trigger.Request())
    end = time.monotonic() + 3.0
    while not future.done() and time.monotonic() < end:
        harness.executor.spin_once(timeout_sec=0.02)
    assert future.done()
    return future.result()


def test_isolated_board_named_reset_refused_until_it_is_healthy(harness: Harness) -> None:
    """A silent board is isolated and named; ~/reset takes it back only once it answers."""
    modes: list[str] = []
    harness.probe.create_subscription(String, 'bridge_mode', lambda m: modes.append(m.data),
                                      QoSProfile(depth=10,
                                                 durability=DurabilityPolicy.TRANSIENT_LOCAL))
    harness.spin(0.5, publish=True)
    assert harness.emu is not None
    with harness.emu.lock:
        harness.emu.boards['hr'].silent = True
    harness.spin(0.5, publish=True)
    status = harness.bridge_status()
    assert status is not None and status.level == DiagnosticStatus.ERROR
    assert 'board hr isolated' in status.message, status.message
    values = {kv.key: kv.value for kv in status.values}
    assert values['isolated_boards'] == 'hr' and values['safe_state'] == 'isolate'
    boards = {s.name: {kv.key: kv.value for kv in s.values}
              for s in harness.msgs['/diagnostics'][-1].status}
    assert boards['hw_bridge: board hr']['isolated'] == 'True'
    assert boards['hw_bridge: board fl']['safe_action'] == 'hold'
    assert modes and modes[-1] == 'safe (out: hr)', modes
    refused = _reset(harness)
    assert not refused.success and 'not rejoined: hr' in refused.message, refused.message
    with harness.emu.lock:
        harness.emu.boards['hr'].silent = False
    harness.spin(0.6, publish=True)          # healthy for rejoin_cycles (40 x 5 ms)
    taken = _reset(harness)
    for _ in range(10):                      # the shared interpreter delays frames at times
        if taken.success:
            break
        harness.spin(0.3, publish=True)
        taken = _reset(harness)
    assert taken.success, taken.message
    harness.spin(0.4, publish=True)
    assert modes[-1] == 'active', modes
