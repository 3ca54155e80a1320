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
chariot-hil: the PyBullet robot behind emulated boards and hw_bridge on a virtual CAN bus.

ROS-free first: the torque-stepping API of the physics, the power-up pose, and the bridge's
controller driving the PyBullet robot through the boards, both stepped by hand on the HIL
clock.  Then the whole chain over ROS, as test_chain_sim.py does with the sim node: gait node
process + chariot-hil process (committed settings), the topics of the sim node, and 0.2 m/s
for 10 s of sim time (real time: the bridge's loop runs on the wall clock); the ground-truth
odometry must follow the integral of cmd_vel_limited within 15%.

The committed bridge gains are designed for its 5 ms cycle, whose feedback is one cycle old
(docs/hardware.md, "Gains"); the sim's 1 kHz gains whip the legs at that period, which the
bridge must catch (encoder jumps -> safe state) and its safe-state damping must calm.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
import itertools
import math
from pathlib import Path
import time
from typing import Any

import can
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from ros_helpers import CONFIG, integral_v, robot_chain, shifted_domain, stamp_s
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_hil.lockstep import Hil
from chariot_hw.config import HwConfig, load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.loop import ControlLoop
from chariot_hw.snapshot import Mode, Snapshot
from chariot_model.geometry import RobotGeometry
from chariot_sim.params import SimParams
from chariot_sim.physics import ChariotSim

DOMAIN_ID = shifted_domain(121)
SIM_TIME = 10.0     # [s] of commanded motion
GAIT_PERIOD = 0.03  # [s]
_CHANNELS = itertools.count()
SIM_TOPICS = {       # what sim_node publishes
    '/joint_states': ['sensor_msgs/msg/JointState'],
    '/odom': ['nav_msgs/msg/Odometry'],
    '/robot_description': ['std_msgs/msg/String'],
    '/diagnostics': ['diagnostic_msgs/msg/DiagnosticArray'],
    '/clock': ['rosgraph_msgs/msg/Clock'],
}


@dataclass
class Bench:
    """The bridge's controller and the HIL (physics + boards) on one virtual channel."""

    robot: RobotGeometry
    hw: HwConfig
    sim: ChariotSim
    hil: Hil
    ctrl: Controller
    buses: tuple[can.BusABC, can.BusABC]

    def run(self, seconds: float, v: float = 0.0) -> Snapshot:
        """Run control cycles for ``seconds`` on standing targets, the boards in between."""
        return self.cycle(round(seconds / self.hw.control_period), v)

    def cycle(self, n: int, v: float = 0.0) -> Snapshot:
        """Run ``n`` control cycles on standing targets, the boards stepping in between."""
        names = list(self.robot.leg_names)
        stance = [(*leg.workspace.centre, -self.robot.wheel_radius) for leg in self.robot.legs]
        steps = round(self.hw.control_period / self.sim.params.physics_dt)
        snap = self.ctrl.snapshot
        for _ in range(n):
            self.ctrl.offer_targets(names, stance, [(0.0, 0.0, 0.0)] * len(names))
            self.ctrl.offer_wheels(v, 0.0)
            snap = self.ctrl.step()
            for _ in range(steps):
                self.hil.step()
        return snap

    def walk(self, seconds: float, v: float, omega: float = 0.0,
             gait: FreeGait | None = None) -> tuple[Snapshot, float, float]:
        """
        Drive the free gait's targets for ``seconds``, the bridge and the boards in between.

        Return the last snapshot and the integrals of the restricted v [m] and omega [rad].
        """
        cfg = load_config(CONFIG)
        gait = gait or FreeGait(cfg.robot, cfg.swing, cfg.gait('free'))
        names = list(self.robot.leg_names)
        radius = self.robot.wheel_radius
        per_cycle = round(GAIT_PERIOD / self.hw.control_period)
        steps = round(self.hw.control_period / self.sim.params.physics_dt)
        snap, distance, turned = self.ctrl.snapshot, 0.0, 0.0
        for _ in range(round(seconds / GAIT_PERIOD)):
            out = gait.step(v, omega, GAIT_PERIOD)
            distance += out.v * GAIT_PERIOD
            turned += out.omega * GAIT_PERIOD
            self.ctrl.offer_targets(names, [(leg.x, leg.y, leg.z - radius) for leg in out.legs],
                                    [(leg.vx, leg.vy, leg.vz) for leg in out.legs])
            self.ctrl.offer_wheels(out.v, out.omega)
            for _ in range(per_cycle):
                snap = self.ctrl.step()
                for _ in range(steps):
                    self.hil.step()
        return snap, distance, turned

    def leg_speed(self) -> float:
        """Return the fastest leg joint's speed [rad/s] in the physics."""
        joints = self.sim.joints()
        return max(abs(qd) for name, qd in zip(joints.names, joints.velocity, strict=True)
                   if not name.startswith('wheel'))

    def close(self) -> None:
        """Shut the buses and the physics down."""
        for bus in self.buses:
            bus.shutdown()
        self.sim.close()


def make_bench(params: SimParams | None = None, **overrides: Any) -> Bench:
    """Build a bench on the committed settings; ``overrides`` replace HwConfig fields."""
    robot = load_config(CONFIG).robot
    hw = replace(load_hw_config(CONFIG, robot), **overrides)
    channel = f'hil-test-{next(_CHANNELS)}'
    host, boards = (can.Bus(interface='virtual', channel=channel) for _ in range(2))
    sim = ChariotSim(robot, params or SimParams())
    hil = Hil(sim, hw, boards)
    ctrl = Controller(host, hil.clock, hw, robot)   # the HIL clock: stepped by hand
    return Bench(robot, hw, sim, hil, ctrl, (host, boards))


@pytest.fixture
def bench(request: pytest.FixtureRequest) -> Iterator[Bench]:
    """
    Yield a bench with the boards answering and the drivers enabled.

    An indirect parameter gives the keyword arguments of :func:`make_bench`.
    """
    b = make_bench(**getattr(request, 'param', {}))
    try:
        b.hil.step()
        assert b.ctrl.wait_for_boards(0.0) == []
        b.ctrl.enable()
        yield b
    finally:
        b.close()


def test_step_torques_drives_every_joint_from_outside() -> None:
    robot = load_config(CONFIG).robot
    sim = ChariotSim(robot, SimParams())
    try:
        start = dict(zip(sim.joint_names, sim.joints().position, strict=True))
        for _ in range(200):
            sim.step_torques({'wheel_left': 20.0, 'wheel_right': -20.0})
        joints = sim.joints()
        now = dict(zip(joints.names, joints.position, strict=True))
        assert sim.t == pytest.approx(0.2)
        assert now['wheel_left'] > 0.05 and now['wheel_right'] < -0.05   # the torques turn
        assert abs(now['fl_knee'] - start['fl_knee']) > 0.01   # no PD: the legs give way
        assert dict(zip(joints.names, joints.effort, strict=True))['wheel_left'] == 20.0
        sim.step_torques({'fl_hip': math.nan})                  # non-finite: zero torque
        sim.set_wheels(0.0, 0.0)
        sim.step()                                               # the sim's control again
        assert all(math.isfinite(q) for q in sim.joints().position)
    finally:
        sim.close()


def test_power_up_pose_is_the_bridge_home_pose(bench: Bench) -> None:
    home = bench.ctrl.home_pose()
    assert set(home) == set(bench.hil.home)
    assert max(abs(bench.hil.home[name] - q) for name, q in home.items()) < 1e-9


def test_physics_held_until_the_drivers_are_enabled() -> None:
    b = make_bench()
    try:
        for _ in range(50):
            b.hil.step()
        assert not b.hil.plant.released and b.sim.t == 0.0 and b.hil.clock.t > 0.0
        b.ctrl.enable()
        b.cycle(2)
        assert b.hil.plant.released and b.sim.t > 0.0
    finally:
        b.close()


def test_bridge_holds_the_robot_up_through_the_boards(bench: Bench) -> None:
    z0 = bench.sim.base().position[2]
    snap = bench.run(1.0)
    assert snap.mode is Mode.ACTIVE, snap.reason
    base = bench.sim.base()
    assert abs(base.position[2] - z0) < 0.01
    assert math.degrees(base.tilt) < 1.0
    # the bridge's joint angles are the simulated ones, through 16-bit counts on the bus
    truth = bench.hil.plant.positions()
    worst = max(abs(q - truth[name]) for name, q in zip(snap.names, snap.position, strict=True))
    assert worst < 0.01
    assert all(b.watchdog_tripped is False for b in bench.hil.emulator.boards.values())


@pytest.mark.parametrize('bench', [{'board_watchdog_mode': 'zero_torque'}], indirect=True)
def test_boards_zero_torques_when_the_bridge_stops(bench: Bench) -> None:
    bench.run(0.1)
    for _ in range(round(bench.hw.board_timeout / bench.sim.params.physics_dt) + 2):
        bench.hil.step()
    assert all(b.watchdog_tripped for b in bench.hil.emulator.boards.values())
    assert all(t == 0.0 for t in bench.hil.emulator.joint_torques().values())


@pytest.mark.parametrize('bench', [{'board_watchdog_mode': 'hold'},
                                   {'board_watchdog_mode': 'zero_torque'}], indirect=True)
def test_boards_hold_the_robot_up_when_the_bridge_stops_mid_walk(bench: Bench) -> None:
    """
    ``board_watchdog_mode`` hold (the default): every board holds its angles on its own.

    The bridge stops mid-stride (no command frame any more): held, the body stays within 3 deg
    over 3 s; with zero torque it tips (17 deg in bench_fault_campaign --watchdog).
    """
    bench.walk(1.65, 0.2)
    tilt = 0.0
    for _ in range(round(3.0 / bench.sim.params.physics_dt)):      # 3 s without commands
        bench.hil.step()
        tilt = max(tilt, math.degrees(bench.sim.base().tilt))
    assert all(b.watchdog_tripped for b in bench.hil.emulator.boards.values())
    print(f'bridge stopped mid-walk, boards on their watchdog ({bench.hw.board_watchdog_mode}):'
          f' peak tilt {tilt:.2f} deg over 3 s')
    if bench.hw.board_watchdog_mode == 'hold':
        assert tilt < 3.0 and not bench.sim.body_ground_contact()
    else:
        assert tilt > 5.0


def test_gait_drives_the_robot_through_bridge_and_boards(bench: Bench) -> None:
    assert bench.hw.control_period == pytest.approx(0.005)    # the committed 5 ms cycle
    x0 = bench.sim.base().position[0]
    snap, integral, _ = bench.walk(4.0, 0.2)
    moved = bench.sim.base().position[0] - x0
    print(f'hand-stepped HIL, 5 ms cycle: moved {moved:.3f} m, integral {integral:.3f} m, '
          f'wheel odometry {snap.odom.x:.3f} m')
    assert snap.mode is Mode.ACTIVE, snap.reason
    assert integral > 0.6
    assert moved == pytest.approx(integral, rel=0.15)
    assert math.degrees(bench.sim.base().tilt) < 3.0
    assert bench.ctrl.counters.torques_clamped == 0


def test_gait_turns_the_robot_through_bridge_and_boards(bench: Bench) -> None:
    yaw0 = bench.sim.base().yaw
    snap, _, turned = bench.walk(4.0, 0.1, 0.3)
    heading = math.remainder(bench.sim.base().yaw - yaw0, math.tau)
    print(f'hand-stepped HIL turn: {math.degrees(heading):.1f} deg, integral '
          f'{math.degrees(turned):.1f} deg')
    assert snap.mode is Mode.ACTIVE, snap.reason
    assert turned > 0.5
    assert heading == pytest.approx(turned, rel=0.15)
    assert math.degrees(bench.sim.base().tilt) < 3.0


@pytest.mark.parametrize('bench', [{'params': SimParams(terrain='rough', terrain_seed=1)}],
                         indirect=True)
def test_gait_walks_rough_terrain_through_bridge_and_boards(bench: Bench) -> None:
    bench.run(0.5)
    x0 = bench.sim.base().position[0]
    snap, integral, _ = bench.walk(4.0, 0.2)
    moved = bench.sim.base().position[0] - x0
    print(f'hand-stepped HIL, rough terrain: moved {moved:.3f} m, integral {integral:.3f} m')
    assert snap.mode is Mode.ACTIVE, snap.reason
    assert moved == pytest.approx(integral, rel=0.15)
    assert math.degrees(bench.sim.base().tilt) < 5.0


@pytest.mark.parametrize('bench', [{'kp': SimParams().kp, 'kd': SimParams().kd}],
                         indirect=True)
def test_sim_gains_at_5_ms_are_caught_and_calmed(bench: Bench) -> None:
    """
    The sim's 1 kHz gains are unstable at 5 ms: the bridge latches SAFE and damps the whip.

    This is the HIL finding that set the committed gains; it also checks that a bad tuning
    ends in the documented safe state rather than in a leg thrashing at the torque limit.
    """
    snap = bench.run(0.3 + bench.hw.torque_ramp_time)     # the torques fade in at enable
    assert snap.mode is Mode.SAFE and 'encoder jump' in snap.reason, snap.reason
    bench.run(1.0)
    speed = bench.leg_speed()
    print(f'sim gains at 5 ms: {snap.reason}; fastest leg joint 1 s later {speed:.3f} rad/s')
    assert speed < 0.5


def test_lockstep_runs_one_control_cycle_per_period(bench: Bench) -> None:
    """chariot-hil's lockstep: the loop on the HIL clock, the physics thread waiting for it."""
    period = bench.hw.control_period
    loop = ControlLoop(bench.ctrl.step, period, clock=bench.hil.clock,
                       sleep=bench.hil.loop_sleep, log=lambda line: None)
    bench.hil.real_time_factor = 1.0
    bench.hil.start()
    t0 = bench.hil.clock.t
    try:
        stats = loop.run(cycles=400)               # 2 s of HIL time, in this thread
    finally:
        t1 = bench.hil.clock.t
        bench.hil.stop()
    snap = bench.ctrl.snapshot
    print(f'lockstep: {stats.cycles} cycles in {t1 - t0:.3f} s of HIL time, '
          f'{bench.hil.lockstep_timeouts} lockstep timeouts')
    assert snap.mode is Mode.ACTIVE, snap.reason
    assert stats.overruns == 0 and stats.late_max < 1e-9     # never late on the HIL clock
    assert t1 - t0 == pytest.approx(400 * period, abs=2 * period)
    assert bench.hil.lockstep_timeouts == 0
    assert all(not r.lost and r.jumps == 0 for r in bench.ctrl.board_reports(t1))


def test_lockstep_physics_runs_on_when_the_loop_stops(bench: Bench) -> None:
    loop = ControlLoop(bench.ctrl.step, bench.hw.control_period, clock=bench.hil.clock,
                       sleep=bench.hil.loop_sleep, log=lambda line: None)
    bench.hil.start()
    try:
        loop.run(cycles=20)
        t_stop = bench.hil.clock.t
        deadline = time.monotonic() + 10.0
        while bench.hil.clock.t < t_stop + 0.2 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        bench.hil.stop()
    assert bench.hil.lockstep_timeouts == 1          # waited once, then ran free
    assert bench.hil.clock.t >= t_stop + 0.2


def test_gait_and_chariot_hil_walk_together(tmp_path: Path) -> None:
    """The chain gait -> bridge -> CAN -> boards -> physics follows cmd_vel, over DDS."""
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with robot_chain(DOMAIN_ID, tmp_path, 'chariot_ros.hil_node', subscriptions={
            'wheel_odom': (Odometry, 100), 'joint_states': (JointState, 100),
            '/clock': (Clock, 100), 'robot_description': (String, latched)}) as chain:
        got, probe = chain.got, chain.probe
        probe.spin(0.5)
        # the topics of sim_node, each from one publisher; wheel odometry beside them
        pubs: dict[str, list[str]] = {}
        for name in ('sim', 'hw_bridge'):
            for topic, types in probe.node.get_publisher_names_and_types_by_node(name, '/'):
                pubs[topic] = list(types)
        for topic, types in SIM_TOPICS.items():
            assert pubs.get(topic) == types, (topic, pubs)
            if topic != '/diagnostics':
                assert probe.node.count_publishers(topic) == 1, topic
        assert '/wheel_odom' in pubs
        assert got['robot_description'] and '<robot' in got['robot_description'][0].data
        assert len(got['joint_states'][-1].name) == 14
        start, wheel_start = got['odom'][-1], got['wheel_odom'][-1]
        probe.clear()
        t0 = stamp_s(start)
        chain.drive_for(SIM_TIME, 0.2)
        end, wheel_end = got['odom'][-1], got['wheel_odom'][-1]
        limited = chain.limited_between(t0, stamp_s(end))
        assert len(limited) > 100, 'too few cmd_vel_limited messages'
        travelled = integral_v(limited)
        assert 0.7 * 0.2 * SIM_TIME < travelled <= 0.2 * SIM_TIME + 0.05
        moved = math.hypot(end.pose.pose.position.x - start.pose.pose.position.x,
                           end.pose.pose.position.y - start.pose.pose.position.y)
        wheels = math.hypot(wheel_end.pose.pose.position.x - wheel_start.pose.pose.position.x,
                            wheel_end.pose.pose.position.y - wheel_start.pose.pose.position.y)
        print(f'chariot-hil: moved {moved:.3f} m (ground truth), wheel odometry {wheels:.3f} m, '
              f'integral of cmd_vel_limited {travelled:.3f} m')
        statuses = {s.name: s for r in probe.msgs['/diagnostics'] for s in r.msg.status}
        bridge = statuses['hw_bridge: bridge']
        physics = statuses['sim: physics']
        values = {kv.key: kv.value for kv in physics.values}
        print('chariot-hil diagnostics: ' + ', '.join(
            f'{k} {values[k]}' for k in ('measured_real_time_factor', 'lag_resets',
                                         'lockstep_timeouts', 'tilt_deg', 'board_commands'))
              + ', bridge loop '
              + ', '.join(f'{kv.key} {kv.value}' for kv in bridge.values
                          if kv.key.startswith('loop_')))
        assert moved == pytest.approx(travelled, rel=0.15), bridge.message
        assert bridge.level == DiagnosticStatus.OK, bridge.message   # never left ACTIVE
        assert physics.level == DiagnosticStatus.OK, physics.message
