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

from pathlib import Path
import time

from ros_helpers import environment, Probe, spawn_node
from rosgraph_msgs.msg import Clock

DOMAIN_ID = 74
SECOND_DOMAIN_ID = 75
FROZEN = 100     # [s] of sim time, never advanced
COMMAND_PERIOD_NS = 20_000_000   # [ns] of sim time between commands (gait period 30 ms)


def test_commands_are_answered_with_the_clock_stopped(tmp_path: Path) -> None:
    """Each command is stepped and published on arrival; the timer stays silent."""
    node = spawn_node(DOMAIN_ID, tmp_path / 'gait.log', '-p', 'use_sim_time:=true')
    probe = Probe(DOMAIN_ID)
    try:
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            clock = probe.node.create_publisher(Clock, '/clock', 10)
        frozen = Clock()
        frozen.clock.sec = FROZEN
        end = time.monotonic() + 20.0      # until the node runs on the frozen clock
        while not probe.msgs['gait_state'] and time.monotonic() < end and node.alive():
            clock.publish(frozen)
            probe.spin(0.05)
        assert probe.msgs['gait_state'], 'the node never stepped:\n' + node.output()
        probe.spin(0.3)
        probe.clear()
        for v in (0.05, -0.05, 0.04, -0.04, 0.03):
            start = time.monotonic()

            def answered(v: float = v, start: float = start) -> bool:
                return any(m.twist.linear.x == v for m in probe.since('cmd_vel_limited', start))
            end = start + 20.0
            while not answered() and time.monotonic() < end and node.alive():
                clock.publish(frozen)
                probe.cmd.publish(probe.twist(v, 0.0))
                probe.spin(0.05)
            assert answered(), f'command {v} not answered:\n' + node.output()
        limited = [r.msg for r in probe.msgs['cmd_vel_limited']]
        assert {m.header.stamp.sec for m in limited} == {FROZEN}
        assert probe.msgs['foot_targets'], 'no foot_targets'
        assert not probe.msgs['gait_state'], 'the timer ran although the clock stood still'
    finally:
        probe.close()
        node.stop()


def test_a_command_step_restarts_the_timer(tmp_path: Path) -> None:
    """Commands every 20 ms of sim time: each is one step, the 30 ms timer never fires."""
    node = spawn_node(SECOND_DOMAIN_ID, tmp_path / 'gait.log', '-p', 'use_sim_time:=true')
    probe = Probe(SECOND_DOMAIN_ID)
    try:
        with environment({'ROS_DOMAIN_ID': str(SECOND_DOMAIN_ID)}):
            clock = probe.node.create_publisher(Clock, '/clock', 10)
        t_ns = FROZEN * 1_000_000_000

        def tick() -> None:
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
            clock.publish(msg)
        end = time.monotonic() + 20.0
        while not probe.msgs['gait_state'] and time.monotonic() < end and node.alive():
            tick()
            probe.spin(0.05)
        assert probe.msgs['gait_state'], 'the node never stepped:\n' + node.output()
        speeds = [0.01 * (k + 1) * (-1) ** k for k in range(20)]
        sent = 0
        for v in speeds:
            t_ns += COMMAND_PERIOD_NS
            tick()
            probe.spin(0.05)                 # the node takes the new time first
            if v == speeds[0]:
                probe.clear()
            start = time.monotonic()

            def answered(v: float = v, start: float = start) -> bool:
                return any(m.twist.linear.x == v for m in probe.since('cmd_vel_limited', start))
            end = start + 20.0
            while not answered() and time.monotonic() < end and node.alive():
                probe.cmd.publish(probe.twist(v, 0.0))
                sent += 1
                probe.spin(0.05)
            assert answered(), f'command {v} not answered:\n' + node.output()
        probe.spin(0.3)
        limited = [r.msg.twist.linear.x for r in probe.msgs['cmd_vel_limited']]
        # one answer per command sent (resends included), none from the timer in between
        assert set(limited) == set(speeds)
        assert len(limited) == sent, (len(limited), sent)
        states = len(probe.msgs['gait_state'])
        assert len(speeds) // 2 - 1 <= states <= len(speeds) // 2 + 1, states
    finally:
        probe.close()
        node.stop()
