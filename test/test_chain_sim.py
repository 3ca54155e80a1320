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
The whole chain over ROS: cmd_vel -> gait node -> foot_targets / cmd_vel_limited -> sim node.

Both nodes run as processes from their modules, on sim time (the sim node publishes /clock at
3x real time).  0.2 m/s for 10 s of sim time must move the simulated robot as far as the
integral of the restricted velocity the gait node published (within 15%).
"""

from __future__ import annotations

import math
from pathlib import Path

from ros_helpers import integral_v, robot_chain, shifted_domain, stamp_s

DOMAIN_ID = shifted_domain(73)
SIM_TIME = 10.0    # [s] of commanded motion
RATE = 3.0         # sim time over wall time


def test_gait_and_sim_nodes_walk_together(tmp_path: Path) -> None:
    """The simulated robot follows cmd_vel through the gait node, over DDS."""
    with robot_chain(DOMAIN_ID, tmp_path, 'chariot_ros.sim_node', '-p',
                     f'real_time_factor:={RATE}', robot_params_file=None) as chain:
        odom, probe = chain.got['odom'], chain.probe
        probe.spin(0.5)
        start = odom[-1]
        probe.clear()
        t0 = stamp_s(start)
        chain.drive_for(SIM_TIME, 0.2)
        end = odom[-1]
        limited = chain.limited_between(t0, stamp_s(end))
        assert len(limited) > 100, 'too few cmd_vel_limited messages'
        travelled = integral_v(limited)
        span = stamp_s(limited[-1]) - stamp_s(limited[0])
        assert 0.7 * 0.2 * SIM_TIME < travelled <= 0.2 * span + 1e-9   # never above the command
        moved = math.hypot(end.pose.pose.position.x - start.pose.pose.position.x,
                           end.pose.pose.position.y - start.pose.pose.position.y)
        print(f'moved {moved:.3f} m, integral of cmd_vel_limited {travelled:.3f} m')
        assert abs(moved - travelled) <= 0.15 * travelled, (moved, travelled)
        assert all(abs(m.twist.linear.x) <= 0.2 + 1e-9 for m in limited)
        assert probe.msgs['gait_state'], 'no gait_state'
