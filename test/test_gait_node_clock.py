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
The gait node answers a new command at once, not at its next timer tick.

Run on sim time with /clock frozen, the node's timer fires once as the clock jumps from 0 to
the frozen time, then never again; every command must still reach ``cmd_vel_limited`` (and
``foot_targets``), stamped at the frozen time.  With the clock advanced by hand faster than
the gait period between commands, a command step restarts the timer: one step per command,
and gait_state still goes out about once per period.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
import time
from typing import Any

from ros_helpers import environment, Probe, shifted_domain, spawn_node
from rosgraph_msgs.msg import Clock

DOMAIN_ID = shifted_domain(74)
SECOND_DOMAIN_ID = shifted_domain(75)
FROZEN = 100     # [s] of sim time at the start (the first test never advances it)
COMMAND_PERIOD_NS = 20_000_000   # [ns] of sim time between commands (gait period 30 ms)
GAIT_PERIOD_NS = 30_000_000      # [ns] the gait period of config/chariot3.yaml


class SimClock:
    """A gait node on sim time, its probe, and /clock set by hand."""

    def __init__(self, node: Any, probe: Probe, domain: int) -> None:
        """Publish /clock on ``domain``; the time starts at :data:`FROZEN`."""
        self.node, self.probe = node, probe
        with environment({'ROS_DOMAIN_ID': str(domain)}):
            self._clock = probe.node.create_publisher(Clock, '/clock', 10)
        self.t_ns = FROZEN * 1_000_000_000
        self.sent = 0

    def tick(self) -> None:
        """Publish the current sim time."""
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(self.t_ns, 1_000_000_000)
        self._clock.publish(msg)

    def wait_running(self) -> None:
        """
        Publish the time until the node has stepped on it and its gait_state arrived.

        The node builds gait_state only while it sees a subscriber: if its one timer step at
        the first /clock came before it discovered the probe, the frozen time would never
        step it again, so each second without an answer moves the time on by one gait
        period (the tests then run with the time frozen where this left it).
        """
        end = time.monotonic() + 20.0
        k = 0
        while not self.probe.msgs['gait_state'] and time.monotonic() < end and \
                self.node.alive():
            k += 1
            if k % 20 == 0:
                self.t_ns += GAIT_PERIOD_NS
            self.tick()
            self.probe.spin(0.05)
        assert self.probe.msgs['gait_state'], 'the node never stepped:\n' + self.node.output()

    def command(self, v: float) -> None:
        """Send ``v`` (again, re-publishing the time, until answered on cmd_vel_limited)."""
        probe, start = self.probe, time.monotonic()

        def answered() -> bool:
            return any(m.twist.linear.x == v for m in probe.since('cmd_vel_limited', start))
        end = start + 20.0
        while not answered() and time.monotonic() < end and self.node.alive():
            self.tick()
            probe.cmd.publish(probe.twist(v, 0.0))
            self.sent += 1
            probe.spin(0.05)
        assert answered(), f'command {v} not answered:\n' + self.node.output()


@contextmanager
def sim_clock(domain: int, tmp_path: Path) -> Iterator[SimClock]:
    """Start a gait node on sim time and yield it running at :data:`FROZEN`."""
    node = spawn_node(domain, tmp_path / 'gait.log', '-p', 'use_sim_time:=true')
    probe = Probe(domain)
    try:
        rig = SimClock(node, probe, domain)
        rig.wait_running()
        yield rig
    finally:
        probe.close()
        node.stop()


def test_commands_are_answered_with_the_clock_stopped(tmp_path: Path) -> None:
    """Each command is stepped and published on arrival; the timer stays silent."""
    with sim_clock(DOMAIN_ID, tmp_path) as rig:
        probe = rig.probe
        probe.spin(0.3)
        probe.clear()
        for v in (0.05, -0.05, 0.04, -0.04, 0.03):
            rig.command(v)
        limited = [r.msg for r in probe.msgs['cmd_vel_limited']]
        assert {m.header.stamp.sec for m in limited} == {FROZEN}
        assert probe.msgs['foot_targets'], 'no foot_targets'
        assert not probe.msgs['gait_state'], 'the timer ran although the clock stood still'


def test_a_command_step_restarts_the_timer(tmp_path: Path) -> None:
    """Commands every 20 ms of sim time: each is one step, the 30 ms timer never fires."""
    with sim_clock(SECOND_DOMAIN_ID, tmp_path) as rig:
        probe = rig.probe
        speeds = [0.01 * (k + 1) * (-1) ** k for k in range(20)]
        for k, v in enumerate(speeds):
            rig.t_ns += COMMAND_PERIOD_NS
            rig.tick()
            probe.spin(0.05)                 # the node takes the new time first
            if k == 0:
                probe.clear()
                rig.sent = 0
            rig.command(v)
        probe.spin(0.3)
        limited = [r.msg.twist.linear.x for r in probe.msgs['cmd_vel_limited']]
        # one answer per command sent (resends included), none from the timer in between
        assert set(limited) == set(speeds)
        assert len(limited) == rig.sent, (len(limited), rig.sent)
        states = len(probe.msgs['gait_state'])
        assert len(speeds) // 2 - 1 <= states <= len(speeds) // 2 + 1, states
