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
The bridge's IMU intake, ROS-free: watchdog, non-finite samples, a second publisher.

The intake (chariot_hw/imu_intake.py) on a fake clock; the controller's accessor; the IMU
block of the shared memory; and a sample offered to a ProcessController reaching the
controller in its control process.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
import math
import time

from hw_rig import active_rig, CONFIG, FakeClock, Rig
import pytest

from chariot_gait.config import load_config
from chariot_hw.config import load_hw_config
from chariot_hw.imu_intake import ImuInput, ImuIntake
from chariot_hw.loop_process import emulated_bus, ProcessController
from chariot_hw.shared_state import Exchange, Shape
from chariot_model.imu import BodyState, ImuModel, ImuParams, ImuSample

TIMEOUT = 0.05          # [s] hw_bridge.imu_timeout's default


def sample(t: float = 0.0) -> ImuSample:
    """Return a sample of the IMU model at rest, stamped ``t``."""
    state = BodyState((0.0, 0.0, 0.3), (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    return replace(ImuModel(ImuParams(latency=0.0)).update(0.0, lambda: state)[0], stamp=t)


@pytest.fixture
def clock() -> FakeClock:
    """Return a fake clock."""
    return FakeClock()


@pytest.fixture
def rig() -> Iterator[Rig]:
    """Yield an active bridge: controller and emulated boards, stepped by hand."""
    yield from active_rig()


def test_missing_fresh_stale(clock: FakeClock) -> None:
    intake = ImuIntake(clock, TIMEOUT)
    assert intake.stale(clock()) and intake.age(clock()) is None
    assert intake.report(clock())['imu'] == 'missing'
    assert intake.offer(sample(), sequence=1)
    assert not intake.stale(clock()) and intake.report(clock())['imu'] == 'fresh'
    clock.t += TIMEOUT
    assert not intake.stale(clock())                # exactly the timeout: still fresh
    clock.t += 0.001
    assert intake.stale(clock())
    report = intake.report(clock())
    assert report['imu'] == 'stale' and report['imu_age_ms'] == '51.0'
    assert intake.offer(sample(1.0), sequence=2)
    assert not intake.stale(clock())
    assert intake.latest == ImuInput(sample(1.0), clock())
    assert intake.report(clock())['imu_gap_max_ms'] == '51.0'    # the gap, once
    assert intake.report(clock())['imu_gap_max_ms'] == '0.0'


@pytest.mark.parametrize('bad', [
    {'angular_velocity': (0.0, math.nan, 0.0)}, {'orientation': (0.0, 0.0, 0.0, math.inf)},
    {'linear_acceleration': (-math.inf, 0.0, 9.81)}, {'stamp': math.nan},
    {'orientation_covariance': (math.nan,) * 9},
])
def test_non_finite_is_rejected_and_never_refreshes(clock: FakeClock, bad: dict) -> None:
    intake = ImuIntake(clock, TIMEOUT)
    assert intake.offer(sample(), sequence=1)
    good = intake.latest
    for k in range(10):                              # 10 bad samples over 0.1 s
        clock.t += 0.01
        assert not intake.offer(replace(sample(), **bad), sequence=2 + k)
    assert intake.latest is good                     # the last good one, not refreshed
    assert intake.stale(clock())
    assert intake.rejected_nonfinite == 10 and intake.accepted == 1
    assert 'not finite' in intake.issue
    assert intake.report(clock())['imu_rejected_nonfinite'] == '10'
    assert intake.source_fault == ''                 # not a second source


def test_second_publisher_is_rejected_and_latched(clock: FakeClock) -> None:
    intake = ImuIntake(clock, TIMEOUT)
    for seq in range(100, 110):                      # the IMU driver, running for a while
        clock.t += 0.0025
        assert intake.offer(sample(clock.t), sequence=seq)
    good = intake.latest
    clock.t += 0.0025
    assert not intake.offer(sample(clock.t), sequence=1)   # a second node starts publishing
    assert intake.latest is good
    assert 'second publisher' in intake.source_fault and intake.rejected_second_source == 1
    assert intake.offer(sample(clock.t), sequence=110)     # the driver goes on
    assert 'second publisher' in intake.source_fault       # latched
    assert not intake.offer(sample(clock.t), sequence=2)   # the intruder, again
    assert intake.rejected_second_source == 2
    intake.restart()                                 # activation / ~/reset
    assert intake.source_fault == ''
    # a driver restarted after the timeout numbers from 1 again: a new source, accepted
    clock.t += 2 * TIMEOUT
    assert intake.offer(sample(clock.t), sequence=1)
    assert intake.source_fault == ''


def test_controller_reads_the_newest_sample(rig: Rig) -> None:
    """The controller's accessor; the IMU changes nothing of the leg-wheel cycle."""
    ctrl = rig.ctrl
    assert ctrl.imu is None and ctrl.imu_stale(rig.clock())
    assert ctrl.offer_imu(sample(1.0), sequence=1)
    assert ctrl.imu == ImuInput(sample(1.0), rig.clock())
    assert not ctrl.offer_imu(replace(sample(2.0), stamp=math.nan), sequence=2)
    assert ctrl.imu is not None and ctrl.imu.sample.stamp == 1.0
    snap = rig.feed(20)                              # stale after 0.1 s: no fault
    assert ctrl.imu_stale(rig.clock())
    assert snap.mode.value == 'active' and snap.reason == 'enabled'


def test_imu_block_round_trip() -> None:
    robot = load_config(CONFIG).robot
    exchange = Exchange.create(Shape.of(load_hw_config(CONFIG, robot), len(robot.legs)))
    try:
        assert exchange.read_imu() is None
        exchange.write_imu(None, '')
        assert exchange.read_imu() == (1, None, '')
        given = ImuInput(sample(3.25), 12.5)
        exchange.write_imu(given, 'imu/data from a second publisher')
        assert exchange.read_imu() == (2, given, 'imu/data from a second publisher')
    finally:
        exchange.close()


def test_sample_reaches_the_control_process() -> None:
    """Offered to the node's side, the newest accepted sample is the control process's."""
    robot = load_config(CONFIG).robot
    hw = replace(load_hw_config(CONFIG, robot), can_interface='virtual',
                 can_channel='imu-intake-process', sched_priority=0)
    ctrl = ProcessController(hw, robot, emulated_bus, log=lambda line: None)
    try:
        assert ctrl.start() == []
        ctrl.enable()
        assert ctrl.offer_imu(sample(5.0), sequence=7)
        assert not ctrl.offer_imu(replace(sample(6.0), angular_velocity=(math.nan,) * 3),
                                  sequence=8)
        assert not ctrl.offer_imu(sample(6.5), sequence=2)     # a second publisher
        held = None
        end = time.monotonic() + 5.0
        while time.monotonic() < end:                  # taken at the next cycle
            held = ctrl.control_imu()
            if held is not None and held[0] is not None and held[1]:
                break
            time.sleep(0.01)
        assert held is not None
        imu, fault = held
        assert imu is not None and imu.sample == sample(5.0)
        assert imu == ctrl.imu                         # the receive time, too
        assert 'second publisher' in fault
    finally:
        ctrl.close()
