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
Time faults of the gait node on sim time, over DDS: sim restarts and a stopped /clock.

A sim restart sends the clock back: the last command must not come back when the new clock
reaches its old stamp (the ghost command), and the gait restarts.  A /clock that stops while
commands arrive is reported on /diagnostics by a wall-clock watchdog.  A second publisher on
foot_targets is named on /diagnostics.  (The re-sync with the bridge's
safe state is test_gait_resync.py's.)
"""

from __future__ import annotations

import math
from pathlib import Path
import time

from diagnostic_msgs.msg import DiagnosticStatus
from ros_helpers import environment, gait_summary_status, shifted_domain
from test_gait_node_clock import FROZEN, sim_clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

DOMAIN_ID = shifted_domain(76)
SECOND_DOMAIN_ID = shifted_domain(77)
THIRD_DOMAIN_ID = shifted_domain(78)
TICK_NS = 10_000_000     # [ns] of sim time per /clock message


def test_no_ghost_command_after_a_sim_restart(tmp_path: Path) -> None:
    """The sim restarts 0.5 s earlier and runs on: no motion without a new cmd_vel."""
    with sim_clock(DOMAIN_ID, tmp_path) as rig:
        probe = rig.probe
        for _ in range(20):                  # walking at 0.2 m/s on a running clock
            rig.t_ns += TICK_NS
            rig.command(0.2)
        rig.t_ns = FROZEN * 1_000_000_000 - 500_000_000   # the new sim, before the old stamp
        probe.clear()
        for _ in range(150):                 # 1.5 s of its time, no cmd_vel
            rig.t_ns += TICK_NS
            rig.tick()
            probe.spin(0.01)
        probe.spin(0.3)
        limited = [r.msg.twist.linear.x for r in probe.msgs['cmd_vel_limited']]
        print(f'after the restart: {len(limited)} cmd_vel_limited, max {max(limited):.3f} m/s')
        assert len(limited) > 20, 'the gait did not run on the new clock'
        assert max(abs(v) for v in limited) == 0.0
        status = gait_summary_status(probe)
        assert status is not None
        values = {kv.key: kv.value for kv in status.values}
        assert int(values['time_jumps']) >= 1 and values['command_age'] == 'none'


def test_stopped_clock_reported_while_commands_arrive(tmp_path: Path) -> None:
    with sim_clock(SECOND_DOMAIN_ID, tmp_path) as rig:
        probe = rig.probe
        probe.clear()
        end = time.monotonic() + 3.0
        while time.monotonic() < end:        # commands at 20 Hz, the clock stopped
            probe.cmd.publish(probe.twist(0.1, 0.0))
            probe.spin(0.05)
        status = gait_summary_status(probe)
        assert status is not None, 'no /diagnostics with the clock stopped'
        assert status.level == DiagnosticStatus.WARN and 'clock stopped' in status.message, \
            status.message


def test_a_second_gait_source_is_named(tmp_path: Path) -> None:
    with sim_clock(THIRD_DOMAIN_ID, tmp_path) as rig:
        probe = rig.probe
        with environment({'ROS_DOMAIN_ID': str(THIRD_DOMAIN_ID)}):
            probe.node.create_publisher(MultiDOFJointTrajectory, 'foot_targets', 10)
        probe.clear()
        for _ in range(150):                 # 1.5 s of sim time: one diagnostics period
            rig.t_ns += TICK_NS
            rig.tick()
            probe.spin(0.01)
        status = gait_summary_status(probe)
        assert status is not None
        assert status.level == DiagnosticStatus.ERROR
        assert '2 publishers on foot_targets' in status.message, status.message


def test_one_step_per_command_on_sim_time(tmp_path: Path) -> None:
    """/clock at 100 Hz, commands at 33 Hz (every third tick): foot_targets at 33 Hz."""
    with sim_clock(shifted_domain(80), tmp_path) as rig:
        probe = rig.probe
        for _ in range(30):                  # settle on a running clock
            rig.t_ns += TICK_NS
            rig.tick()
            probe.spin(0.01)
        probe.clear()
        commands = 0
        for k in range(300):                 # 3 s of sim time
            rig.t_ns += TICK_NS
            rig.tick()
            probe.spin(0.004)
            if k % 3 == 0:
                probe.cmd.publish(probe.twist(0.1, 0.0))
                commands += 1
            probe.spin(0.006)
        probe.spin(0.2)
        targets = len(probe.msgs['foot_targets'])
        print(f'sim time: {commands} commands, {targets} foot_targets in 3 s')
        assert abs(targets - commands) <= 3, (targets, commands)


def test_a_level_change_is_published_at_once(tmp_path: Path) -> None:
    """A NaN command turns the summary to WARN within a gait period, not at the 1 s tick."""
    with sim_clock(shifted_domain(83), tmp_path) as rig:
        probe = rig.probe
        for _ in range(150):                 # past a periodic summary (1 s of sim time)
            rig.t_ns += TICK_NS
            rig.tick()
            probe.spin(0.01)
        probe.clear()
        sent = rig.t_ns * 1e-9
        probe.cmd.publish(probe.twist(math.nan, 0.0))
        for _ in range(5):                   # 50 ms of sim time
            rig.t_ns += TICK_NS
            rig.tick()
            probe.spin(0.02)
        warns = [rec.msg.header.stamp.sec + 1e-9 * rec.msg.header.stamp.nanosec
                 for rec in probe.msgs['/diagnostics'] for s in rec.msg.status
                 if s.name == 'gait: gait' and s.level == DiagnosticStatus.WARN]
        assert warns, 'no WARN on /diagnostics within 50 ms of sim time'
        print(f'WARN on /diagnostics {warns[0] - sent:.3f} s of sim time after the NaN command')
        assert warns[0] - sent < 0.05
