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
The gait node over real rclpy + Fast DDS: contract, restriction, bad input, timeout.

One node process (``python -m chariot_ros.gait_node`` with config/chariot3.yaml) serves the
whole module; the probe in the pytest process publishes ``cmd_vel`` (Twist) and records.
"""

from __future__ import annotations

from collections.abc import Iterator
import math
from pathlib import Path
import time

import pytest
from ros_helpers import (leg_phases, LEGS, NodeProcess, Probe, shifted_domain, spawn_node,
                         status_values, targets_finite, wait_until_up, WHEEL_RADIUS)

DOMAIN_ID = shifted_domain(71)
TIMEOUT = 0.5      # cmd_vel_timeout of config/chariot3.yaml
RAMP = 0.5         # timeout_ramp_time


@pytest.fixture(scope='module')
def node(tmp_path_factory: pytest.TempPathFactory) -> Iterator[NodeProcess]:
    """Run the gait node under test (default parameters of config/chariot3.yaml)."""
    proc = spawn_node(DOMAIN_ID, tmp_path_factory.mktemp('gait') / 'gait.log')
    yield proc
    code = proc.stop()
    assert code == 0, f'gait node exited with {code} on SIGINT:\n' + proc.output()


@pytest.fixture(scope='module')
def probe(node: NodeProcess) -> Iterator[Probe]:
    """Start the test-side node, connected to the running gait node."""
    p = Probe(DOMAIN_ID)
    wait_until_up(p, node)
    yield p
    p.close()


def rest(probe: Probe, timeout: float = 6.0) -> bool:
    """Wait (without commands) until the robot stands: zero velocity, every foot down."""
    def standing() -> bool:
        limited, state = probe.last('cmd_vel_limited'), probe.last('gait_state')
        return (limited is not None and state is not None
                and limited.twist.linear.x == 0.0 and limited.twist.angular.z == 0.0
                and set(leg_phases(state).values()) == {'support'})
    probe.clear()
    return probe.wait_for(standing, timeout)


def test_contract_names_types_and_frames(node: NodeProcess, probe: Probe) -> None:
    """Node /gait with the contract's topics, types, frame and leg names."""
    assert probe.wait_for(
        lambda: ('gait', '/') in probe.node.get_node_names_and_namespaces(), 5.0)
    expected = {'/cmd_vel': 'geometry_msgs/msg/Twist',
                '/foot_targets': 'trajectory_msgs/msg/MultiDOFJointTrajectory',
                '/cmd_vel_limited': 'geometry_msgs/msg/TwistStamped',
                '/gait_state': 'diagnostic_msgs/msg/DiagnosticArray',
                '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
                '/foot_markers': 'visualization_msgs/msg/MarkerArray'}

    def all_there() -> bool:
        topics = dict(probe.node.get_topic_names_and_types())
        return all(kind in topics.get(name, []) for name, kind in expected.items())
    assert probe.wait_for(all_there, 5.0), probe.node.get_topic_names_and_types()
    probe.drive(0.2, 0.0, 0.5)
    msg = probe.last('foot_targets')
    assert msg.header.frame_id == 'base_link'
    assert list(msg.joint_names) == LEGS
    assert len(msg.points) == 1
    point = msg.points[0]
    assert len(point.transforms) == len(point.velocities) == 4
    assert targets_finite(msg)
    phases = leg_phases(probe.last('gait_state'))
    for leg, transform in zip(LEGS, point.transforms, strict=True):
        if phases[leg] == 'support':      # support feet are on the ground, z = -r
            assert transform.translation.z == pytest.approx(-WHEEL_RADIUS, abs=1e-9)
    assert probe.last('cmd_vel_limited').header.frame_id == 'base_link'


def test_gait_rate(probe: Probe) -> None:
    """Without commands foot_targets and gait_state come at the gait rate (33 Hz)."""
    assert rest(probe)
    probe.clear()
    probe.spin(1.5)
    for topic in ('foot_targets', 'gait_state', 'cmd_vel_limited'):
        times = [r.t for r in probe.msgs[topic]]
        assert len(times) >= 2, topic
        rate = (len(times) - 1) / (times[-1] - times[0])
        assert 25.0 <= rate <= 40.0, (topic, rate)
    markers = len(probe.msgs['foot_markers'])     # markers_period 0.2 s: about 7 in 1.5 s
    assert 4 <= markers <= 11, markers


def test_restricted_velocity_never_exceeds_command(probe: Probe) -> None:
    """|v| <= |command|, same sign, for a turning walk long enough to swing legs."""
    assert rest(probe)
    start = time.monotonic()
    probe.drive(0.25, 0.1, 4.0)
    limited = [m.twist for m in probe.since('cmd_vel_limited', start)]
    assert len(limited) > 100
    for tw in limited:
        assert 0.0 <= tw.linear.x <= 0.25 + 1e-12
        assert 0.0 <= tw.angular.z <= 0.1 + 1e-12
    assert max(tw.linear.x for tw in limited) > 0.1
    states = probe.since('gait_state', start)
    assert any(set(leg_phases(s).values()) != {'support'} for s in states), 'no leg swung'
    groups = [s for s in states[-1].status if s.name.startswith('group ')]
    assert [g.name for g in groups] == ['group fl fr', 'group hl hr']
    assert all(status_values(g)['restricting'] in ('true', 'false') for g in groups)
    legs = [s for s in states[-1].status if s.name.startswith('leg ')]
    assert [s.name for s in legs] == ['leg ' + n for n in LEGS]
    for s in legs:
        assert {'phase', 'l_norm', 't_m', 't_r'} <= set(status_values(s))


def test_clamped_to_the_maxima(probe: Probe) -> None:
    """A command beyond max_linear_speed (1 m/s) is clamped, never passed on."""
    start = time.monotonic()
    probe.drive(5.0, 0.0, 0.3)
    limited = [m.twist.linear.x for m in probe.since('cmd_vel_limited', start)]
    assert limited and max(limited) <= 1.0 + 1e-12


def test_timeout_brings_the_robot_to_rest(node: NodeProcess, probe: Probe) -> None:
    """After the command stops the target ramps to zero and every foot lands."""
    probe.drive(0.25, 0.0, 2.0)
    stop = time.monotonic()
    assert rest(probe, timeout=TIMEOUT + RAMP + 4.0)
    assert time.monotonic() - stop >= TIMEOUT * 0.8      # not before the timeout
    targets = probe.last('foot_targets').points[0].transforms
    assert all(t.translation.z == pytest.approx(-WHEEL_RADIUS, abs=1e-9) for t in targets)
    assert node.alive()


def test_nan_and_inf_are_rejected(node: NodeProcess, probe: Probe) -> None:
    """NaN/Inf commands: node keeps running, outputs stay finite, the robot stops."""
    probe.drive(0.2, 0.0, 1.0)
    start = time.monotonic()
    bad = [(math.nan, 0.0), (0.0, math.inf), (-math.inf, 0.1), (0.1, math.nan)]
    end = start + TIMEOUT + RAMP + 3.0
    k = 0
    while time.monotonic() < end:           # only bad commands, faster than the timeout
        v, omega = bad[k % len(bad)]
        probe.cmd.publish(probe.twist(v, omega))
        k += 1
        probe.spin(0.03)
    assert node.alive(), node.output()
    for msg in probe.since('foot_targets', start):
        assert targets_finite(msg)
    limited = [m.twist for m in probe.since('cmd_vel_limited', start)]
    assert all(math.isfinite(t.linear.x) and math.isfinite(t.angular.z) for t in limited)
    last = probe.last('cmd_vel_limited').twist
    assert last.linear.x == 0.0 and last.angular.z == 0.0, 'bad commands kept it moving'
    assert probe.wait_for(lambda: any(
        int(status_values(s).get('inputs_rejected', '0')) > 0
        for m in probe.since('/diagnostics', start) for s in m.status), 3.0)
    assert 'NaN/Inf rejected' in node.output()


def test_diagnostics_summary(probe: Probe) -> None:
    """/diagnostics at about 1 Hz with the summary keys."""
    start = time.monotonic()
    assert probe.wait_for(lambda: len(probe.since('/diagnostics', start)) >= 2, 3.5)
    status = probe.since('/diagnostics', start)[-1].status[0]
    assert status.name == 'gait: gait'
    assert status.level in (b'\x00', b'\x01', b'\x02')
    assert {'command_age', 'inputs_rejected', 'restriction_active',
            'cycle_overruns'} <= set(status_values(status))


def test_markers(probe: Probe) -> None:
    """foot_markers: four feet, four workspace sectors, the support polygon, the mode."""
    probe.spin(0.2)
    markers = probe.last('foot_markers').markers
    by_ns: dict[str, int] = {}
    for m in markers:
        by_ns[m.ns] = by_ns.get(m.ns, 0) + 1
        assert m.header.frame_id == 'base_link'
    assert by_ns == {'feet': 4, 'workspace': 4, 'support_polygon': 1, 'mode': 1}
    assert [m.text for m in markers if m.ns == 'mode'] == ['leg_wheel']


def test_log_has_no_traceback(node: NodeProcess, tmp_path: Path) -> None:
    """Nothing so far made the node print a traceback."""
    assert 'Traceback' not in node.output()
