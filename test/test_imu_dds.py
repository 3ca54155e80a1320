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
imu/data over DDS: the sim node's and chariot-hil's, and the bridge's intake of it.

- sim node (use_sim_time, 2x real time): ``imu/data`` at ``imu.rate_hz`` counted per second
  of sim time (the stamps), in ``imu_link``, with the model's covariances, reading gravity
  (+9.81 plus the model's own accelerometer bias) on z while the robot stands; ``odom`` with
  the covariances of its parameters.
- chariot-hil: its IMU reaches the bridge over DDS, as on the robot: the bridge's
  ``hw_bridge: imu`` status says fresh, its count follows the published one; a second node
  publishing NaN samples on imu/data is rejected without refreshing anything and shows on
  /diagnostics (two publishers, the rejections), the IMU staying fresh on the first.
"""

from __future__ import annotations

from collections import Counter
import math
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
import pytest
from ros_helpers import environment, Probe, shifted_domain, spawn_node, stamp_s, status_values
from sensor_msgs.msg import Imu

from chariot_model.frames import ODOM_COVARIANCE_PARAMETERS
from chariot_model.geometry import load_robot
from chariot_model.imu import GRAVITY, imu_from_params, ImuModel, ImuParams
from chariot_model.params_file import node_section, read_parameter_file
from chariot_model.schema import flatten

DOMAIN_ID = shifted_domain(65)
ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'


def configured_imu() -> ImuParams:
    """Return the IMU of config/chariot3.yaml's sim section."""
    return imu_from_params(flatten(node_section(read_parameter_file(CONFIG), 'sim')))


def subscribe(probe: Probe, topic: str, kind: Any, depth: int = 2000) -> list[Any]:
    """Record every message of ``topic`` on the probe."""
    got: list[Any] = []
    with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
        probe.node.create_subscription(kind, topic, got.append, depth)
    return got


def per_sim_second(msgs: list[Imu]) -> dict[int, int]:
    """Count messages per whole second of their stamps (sim time)."""
    return dict(Counter(int(math.floor(stamp_s(m))) for m in msgs))


def whole_seconds(msgs: list[Imu]) -> list[int]:
    """Return the sim seconds heard whole (the seconds before and after heard too)."""
    counts = per_sim_second(msgs)
    return [s for s in sorted(counts) if s + 1 in counts and s - 1 in counts]


def check_imu_messages(msgs: list[Imu], params: ImuParams, frame: str) -> None:
    """Frame, covariances of the model, quaternion normalised."""
    last = msgs[-1]
    assert last.header.frame_id == frame
    model = ImuModel(params)
    o, g, a = model.covariances
    assert tuple(last.orientation_covariance) == pytest.approx(o)
    assert tuple(last.angular_velocity_covariance) == pytest.approx(g)
    assert tuple(last.linear_acceleration_covariance) == pytest.approx(a)
    assert all(v > 0.0 for v in (o[0], g[4], a[8]))        # known, not "unknown" (zeros)
    q = last.orientation
    assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-9)


def check_odom_covariances(odom: Odometry) -> None:
    pose, twist = (spec.default for spec in ODOM_COVARIANCE_PARAMETERS)
    assert [odom.pose.covariance[7 * i] for i in range(6)] == pose
    assert [odom.twist.covariance[7 * i] for i in range(6)] == twist
    assert sum(abs(v) for v in odom.pose.covariance) == pytest.approx(sum(pose))


def test_sim_node_publishes_imu_data_on_sim_time(tmp_path: Path) -> None:
    params = configured_imu()
    node = spawn_node(DOMAIN_ID, tmp_path / 'sim.log', '-p', 'use_sim_time:=true',
                      '-p', 'real_time_factor:=2.0', module='chariot_ros.sim_node')
    probe = Probe(DOMAIN_ID)
    imu = subscribe(probe, 'imu/data', Imu)
    odom = subscribe(probe, 'odom', Odometry, 10)
    try:
        up = probe.wait_for(lambda: (bool(imu) and stamp_s(imu[-1]) >= 8.0
                                     and len(whole_seconds(imu)) >= 3) or not node.alive(), 60.0)
        assert up and node.alive(), node.output()
        counts = per_sim_second(imu)
        whole = whole_seconds(imu)
        print(f'sim node imu/data per sim second: {[counts[s] for s in sorted(counts)]}')
        assert len(whole) >= 3
        for second in whole:                 # the model's rate, every whole sim second
            assert counts[second] == round(params.rate_hz) >= 200, counts
        check_imu_messages(imu, params, 'imu_link')
        # standing (legs hold after the target timeout): the reaction to gravity on z, plus
        # the accelerometer bias the model drew from its seed
        robot = load_robot(CONFIG)
        bias = ImuModel(params, robot.imu_offset).accel_bias
        resting = [m for m in imu if stamp_s(m) >= 2.0]
        mean = [sum(getattr(m.linear_acceleration, k) for m in resting) / len(resting)
                for k in 'xyz']
        print(f'sim node at rest: mean acceleration {mean} (bias {bias}), '
              f'{len(resting)} samples')
        assert mean[2] == pytest.approx(GRAVITY + bias[2], abs=0.02)
        assert abs(mean[0] - bias[0]) < 0.2 and abs(mean[1] - bias[1]) < 0.2  # level
        assert odom, 'no odom'
        check_odom_covariances(odom[-1])
    finally:
        probe.close()
        node.stop()


def bridge_imu(probe: Probe) -> DiagnosticStatus | None:
    """Return the last ``hw_bridge: imu`` status seen."""
    for received in reversed(probe.msgs['/diagnostics']):
        for status in received.msg.status:
            if status.name == 'hw_bridge: imu':
                return status
    return None


def test_chariot_hil_imu_reaches_the_bridge_over_dds(tmp_path: Path) -> None:
    params = configured_imu()
    node = spawn_node(DOMAIN_ID, tmp_path / 'hil.log', '-p', 'use_sim_time:=true',
                      module='chariot_ros.hil_node')
    probe = Probe(DOMAIN_ID)
    imu = subscribe(probe, 'imu/data', Imu)
    wheel_odom = subscribe(probe, 'wheel_odom', Odometry, 10)
    odom = subscribe(probe, 'odom', Odometry, 10)
    try:
        def fresh_for_a_while() -> bool:
            # the bridge's intake and the probe's own subscription (its discovery of the
            # node is its own: on a loaded machine it heard only the last 2 s of 3.5 once)
            status = bridge_imu(probe)
            return (status is not None and int(status_values(status)['imu_accepted']) > 1200
                    and len(whole_seconds(imu)) >= 2) or not node.alive()
        assert probe.wait_for(fresh_for_a_while, 90.0) and node.alive(), node.output()
        status = bridge_imu(probe)
        assert status is not None
        values = status_values(status)
        print(f'chariot-hil bridge imu status: {status.message}; {values}')
        assert status.level == DiagnosticStatus.OK, status.message
        assert values['imu'] == 'fresh' and values['imu_publishers'] == '/sim'
        assert values['imu_rejected_nonfinite'] == '0' == values['imu_rejected_second_source']
        counts = per_sim_second(imu)
        whole = whole_seconds(imu)
        print(f'chariot-hil imu/data per sim second: {[counts[s] for s in sorted(counts)]}')
        assert whole and all(counts[s] == round(params.rate_hz) for s in whole), counts
        check_imu_messages(imu, params, 'imu_link')
        check_odom_covariances(odom[-1])
        check_odom_covariances(wheel_odom[-1])           # the bridge's, from the encoders
        # what the bridge took follows what the physics published (same sim-time stamps)
        counts_at: dict[str, dict[float, int]] = {'sim: physics': {}, 'hw_bridge: imu': {}}
        keys = {'sim: physics': 'imu_published', 'hw_bridge: imu': 'imu_accepted'}
        for received in probe.msgs['/diagnostics']:
            for s in received.msg.status:
                if s.name in counts_at:
                    counts_at[s.name][round(stamp_s(received.msg), 3)] = int(
                        status_values(s)[keys[s.name]])
        # (from the first report with samples taken on: before its configure the bridge drops
        # them, and discovery takes a while)
        physics, bridge = counts_at['sim: physics'], counts_at['hw_bridge: imu']
        common = sorted(t for t in set(physics) & set(bridge) if bridge[t] > 0)
        assert len(common) >= 2, counts_at
        t0, t1 = common[0], common[-1]
        published, accepted = physics[t1] - physics[t0], bridge[t1] - bridge[t0]
        print(f'chariot-hil from sim time {t0} to {t1} s: {published} imu/data published, '
              f'{accepted} accepted by the bridge')
        assert published >= 0.9 * 400 * (t1 - t0)
        # (the bridge reports on its ROS clock, /clock, a little behind the HIL's)
        assert 0.9 * published <= accepted <= 1.1 * published
        gaps = [float(status_values(s)['imu_gap_max_ms']) for r in probe.msgs['/diagnostics']
                for s in r.msg.status if s.name == 'hw_bridge: imu']
        print(f'chariot-hil: longest gap between two samples the bridge took, per report: '
              f'{gaps} ms')
        # a second node publishes NaN samples on imu/data
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            intruder = probe.node.create_publisher(Imu, 'imu/data', 10)
        bad = Imu()
        bad.header.frame_id = 'imu_link'
        bad.angular_velocity.y = math.nan
        bad.orientation.w = 1.0
        taken_before = int(values['imu_accepted'])

        def reported() -> bool:
            intruder.publish(bad)
            status = bridge_imu(probe)
            if status is None:
                return False
            v = status_values(status)
            return int(v['imu_rejected_nonfinite']) + int(v['imu_rejected_second_source']) \
                >= 5 and ',' in v['imu_publishers'] and int(v['imu_accepted']) > taken_before
        assert probe.wait_for(reported, 30.0), node.output()
        status = bridge_imu(probe)
        assert status is not None
        values = status_values(status)
        print(f'chariot-hil bridge imu status with a second publisher: {status.message}; '
              f'{values}')
        assert status.level == DiagnosticStatus.WARN
        assert 'imu/data has 2 publishers' in status.message
        # the physics' IMU goes on being taken (the count grows), the intruder's never is
        assert int(values['imu_accepted']) > taken_before
        assert node.alive(), node.output()
    finally:
        probe.close()
        node.stop()
