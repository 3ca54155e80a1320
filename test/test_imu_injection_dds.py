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
IMU fault injection over DDS (issue 19): ``/sim/inject_fault`` in the sim node and chariot-hil.

Each robot in its own process on sim time, a probe in this one:

- sim node: ``imu loud`` (malformed) and ``silent fl`` (a board command: the sim node has
  none) are logged and ignored, imu/data flowing on; ``imu silent``: no imu/data measured
  after it; ``imu nan``: every sample NaN; ``clear imu``: finite samples again; /diagnostics
  says the fault; ``/sim/ground_truth`` reports no body contact and the standing tilt;
- chariot-hil: ``imu silent`` makes the bridge's IMU stale (hw_bridge's ``imu`` status, fed
  over DDS), ``imu nan`` makes it reject non-finite samples, ``clear all`` makes it fresh.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
import pytest
from ros_helpers import environment, NodeProcess, Probe, shifted_domain, spawn_node, stamp_s, \
    status_values
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import String

DOMAIN_ID = shifted_domain(62)
DRAIN = 2.0         # [s] of wall time: the most Watch.measured waits for samples on their way


class Watch:
    """The probe's subscriptions: imu/data, /clock, /sim/ground_truth; the inject publisher."""

    def __init__(self, probe: Probe) -> None:
        """Subscribe on ``probe``."""
        self.probe = probe
        self.imu: list[Imu] = []
        self.truth: list[DiagnosticStatus] = []
        self.clock = [0.0]
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            node = probe.node
            node.create_subscription(Imu, 'imu/data', self.imu.append, 2000)
            node.create_subscription(DiagnosticStatus, '/sim/ground_truth', self.truth.append,
                                     100)
            node.create_subscription(Clock, '/clock', lambda m: self.clock.__setitem__(
                0, m.clock.sec + 1e-9 * m.clock.nanosec), 10)
            self.inject = node.create_publisher(String, '/sim/inject_fault', 10)

    def now(self) -> float:
        """Return the newest sim time [s]."""
        return self.clock[0]

    def ready(self, node: NodeProcess) -> bool:
        """Wait until the probe heard 1 s of /clock and imu/data and ``inject`` matched."""
        up = self.probe.wait_for(lambda: (self.now() > 1.0 and bool(self.imu)
                                          and self.inject.get_subscription_count() > 0)
                                 or not node.alive(), 60.0)
        return up and node.alive()

    def send(self, text: str, node: NodeProcess, seconds: float = 0.5) -> float:
        """Publish a command; spin ``seconds`` of sim time; return the sim time it was sent."""
        t = self.now()
        self.inject.publish(String(data=text))
        assert self.probe.wait_for(lambda: self.now() >= t + seconds or not node.alive(), 60.0)
        assert node.alive(), node.output()
        return t

    def measured(self, t0: float, t1: float) -> list[Imu]:
        """
        Return the imu/data messages stamped from ``t0`` to ``t1`` [s].

        The probe first takes what is still on its way: until a message stamped after ``t1``
        came, for at most ``DRAIN`` s of wall time (all of it while the IMU is silent).  Its
        executor takes /clock and imu/data in no set order, so /clock may reach ``t1`` while
        samples stamped before it wait (a clean-clone suite measured 0 samples in the 0.4 s
        after 'clear imu' that the sim node had applied).
        """
        self.probe.wait_for(lambda: bool(self.imu) and stamp_s(self.imu[-1]) > t1, DRAIN)
        return [m for m in self.imu if t0 <= stamp_s(m) <= t1]


def finite(msg: Imu) -> bool:
    """Tell whether an Imu message's orientation, rates and accelerations are finite."""
    o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    return all(math.isfinite(v) for v in (o.x, o.y, o.z, o.w, w.x, w.y, w.z, a.x, a.y, a.z))


def last_status(probe: Probe, name: str) -> dict[str, str] | None:
    """Return the key/values of the newest /diagnostics status called ``name``."""
    for received in reversed(probe.msgs['/diagnostics']):
        for status in received.msg.status:
            if status.name == name:
                return status_values(status)
    return None


def test_sim_node_imu_commands(tmp_path: Path) -> None:
    node = spawn_node(DOMAIN_ID, tmp_path / 'sim.log', '-p', 'use_sim_time:=true',
                      '-p', 'sim:real_time_factor:=2.0', module='chariot_ros.sim_node')
    probe = Probe(DOMAIN_ID)
    watch = Watch(probe)
    try:
        assert watch.ready(node), node.output()
        t = watch.send('imu loud', node)
        watch.send('silent fl', node)
        flowing = watch.measured(t, watch.now() - 0.05)
        assert len(flowing) >= 300 and all(finite(m) for m in flowing)
        assert "unknown IMU fault 'loud'" in node.output()
        assert 'the sim node has no boards' in node.output()
        t_silent = watch.send('imu silent', node, 1.0)
        t_end = watch.now()
        quiet = watch.measured(t_silent + 0.05, t_end)
        print(f'sim node, imu silent at {t_silent:.3f} s: {len(quiet)} imu/data measured in '
              f'the {t_end - t_silent - 0.05:.2f} s after')
        assert quiet == []
        t_nan = watch.send('imu nan', node)
        corrupt = watch.measured(t_nan + 0.05, watch.now() - 0.05)
        assert len(corrupt) >= 100 and not any(finite(m) for m in corrupt)

        def reported() -> bool:
            values = last_status(probe, 'sim: physics')
            return (values is not None and values['imu_fault'] == 'nan') or not node.alive()
        assert probe.wait_for(reported, 30.0), last_status(probe, 'sim: physics')
        t_clear = watch.send('clear imu', node)
        again = watch.measured(t_clear + 0.05, watch.now() - 0.05)
        assert len(again) >= 100 and all(finite(m) for m in again)
        # the ground truth: standing on the legs, never touching the ground with the body
        truth = [status_values(s) for s in watch.truth]
        print(f'sim node ground truth: {len(truth)} messages, last {truth[-1]}')
        assert len(truth) > 100
        assert truth[-1]['body_contacts'] == '0'
        assert float(truth[-1]['tilt_deg']) < 3.0
        assert float(truth[-1]['sim_time']) == pytest.approx(watch.now(), abs=0.1)
    finally:
        probe.close()
        node.stop()


def bridge_imu(probe: Probe, since: float) -> dict[str, str] | None:
    """Return the key/values of the newest ``hw_bridge: imu`` status stamped after ``since``."""
    for received in reversed(probe.msgs['/diagnostics']):
        if stamp_s(received.msg) < since:
            break
        for status in received.msg.status:
            if status.name == 'hw_bridge: imu':
                return status_values(status)
    return None


def test_chariot_hil_imu_commands_reach_the_bridge_over_dds(tmp_path: Path) -> None:
    node = spawn_node(DOMAIN_ID, tmp_path / 'hil.log', '-p', 'use_sim_time:=true',
                      module='chariot_ros.hil_node')
    probe = Probe(DOMAIN_ID)
    watch = Watch(probe)

    def bridge(since: float, key: str, check: Any) -> dict[str, str]:
        got: list[dict[str, str]] = []

        def seen() -> bool:
            values = bridge_imu(probe, since)
            if values is not None and check(values[key]):
                got.append(values)
            return bool(got) or not node.alive()
        assert probe.wait_for(seen, 30.0) and node.alive(), (bridge_imu(probe, since),
                                                             node.output()[-3000:])
        return got[0]

    try:
        fresh = bridge(0.0, 'imu', lambda v: v == 'fresh')
        assert fresh['imu_rejected_nonfinite'] == '0'
        # the probe's own /clock, imu/data and inject publisher matched first: a clean-clone
        # suite sent 'imu silent' before the probe heard /clock (sent at 0.000 s by its clock,
        # so every sample before it counted as after it)
        assert watch.ready(node), node.output()[-3000:]
        t_silent = watch.send('imu silent', node, 1.5)
        stale = bridge(t_silent + 0.2, 'imu', lambda v: v == 'stale')
        print(f'chariot-hil, imu silent at {t_silent:.3f} s: bridge {stale}')
        assert watch.measured(t_silent + 0.05, watch.now()) == []
        t_nan = watch.send('imu nan', node, 1.5)
        rejected = bridge(t_nan + 0.2, 'imu_rejected_nonfinite', lambda v: int(v) >= 100)
        print(f'chariot-hil, imu nan at {t_nan:.3f} s: bridge {rejected}')
        assert rejected['imu'] == 'stale'       # NaN samples never refresh the watchdog
        t_clear = watch.send('clear all', node, 1.5)
        again = bridge(t_clear + 0.2, 'imu', lambda v: v == 'fresh')
        print(f'chariot-hil, clear all at {t_clear:.3f} s: bridge {again}')
        assert all(finite(m) for m in watch.measured(t_clear + 0.05, watch.now() - 0.05))
        truth = status_values(watch.truth[-1])
        assert truth['body_contacts'] == '0'
    finally:
        probe.close()
        node.stop()
