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
The gait node SIGKILLed mid-walk, over DDS on sim time: chariot-hil keeps the robot standing.

The processes as an operator runs them (chariot-hil and the gait node, use_sim_time); the
gait node is killed while walking at 0.2 m/s; the bridge latches its posture hold (ERROR on
/diagnostics, naming the stale targets and the hold), and the ground-truth body tilt on /odom
stays within 5 deg for 15 s of sim time (about 3 deg seen, as much as while walking; pure
damping reached 10.5 deg at 15 s and 25 deg at 20 s).
"""

from __future__ import annotations

import math
from pathlib import Path
import signal

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from ros_helpers import robot_chain, shifted_domain, stamp_s

from chariot_model.odometry import quaternion_tilt

DOMAIN_ID = shifted_domain(81)


def tilt_deg(msg: Odometry) -> float:
    """Return the angle [deg] between the body's z axis and the vertical."""
    q = msg.pose.pose.orientation
    return math.degrees(quaternion_tilt(q.x, q.y, q.z, q.w))


def test_gait_node_killed_mid_walk_body_stays_level(tmp_path: Path) -> None:
    with robot_chain(DOMAIN_ID, tmp_path, 'chariot_ros.hil_node') as chain:
        odom, probe, gait = chain.got['odom'], chain.probe, chain.gait
        probe.clear()
        deadline = chain.sim_now() + 20.0
        while not any(r.msg.twist.linear.x > 0.0 for r in probe.msgs['cmd_vel_limited']) \
                and chain.sim_now() < deadline:     # the gait node hears cmd_vel
            probe.drive(0.2, 0.0, 0.1)
        t0 = chain.sim_now()
        chain.drive_for(3.0, 0.2)                     # walk 3 s of sim time
        start = next(m for m in odom if stamp_s(m) >= t0).pose.pose.position
        here = odom[-1].pose.pose.position
        moved = math.hypot(here.x - start.x, here.y - start.y)
        gait.popen.send_signal(signal.SIGKILL)        # mid-stride, no goodbye
        gait.popen.wait(timeout=10.0)
        t_kill = chain.sim_now()
        probe.clear()
        while chain.sim_now() - t_kill < 15.0 and chain.robot.alive():
            probe.spin(0.1)
        after = [m for m in odom if stamp_s(m) >= t_kill]
        worst = max(tilt_deg(m) for m in after)
        walking = max(tilt_deg(m) for m in odom if t0 <= stamp_s(m) < t_kill)
        statuses = [s for r in probe.msgs['/diagnostics'] for s in r.msg.status
                    if s.name == 'hw_bridge: bridge']
        errors = [s for s in statuses if s.level == DiagnosticStatus.ERROR]
        print(f'gait node SIGKILLed mid-walk: peak tilt {worst:.2f} deg over 15 s of sim time, '
              f'final {tilt_deg(after[-1]):.2f} deg (walking {moved:.2f} m: {walking:.2f} deg); '
              'bridge: '
              f'{errors[-1].message if errors else statuses[-1].message}')
        assert chain.robot.alive(), chain.robot.output()
        assert moved > 0.3, 'the robot did not walk before the kill'
        assert errors and 'stale' in errors[-1].message and 'hold' in errors[-1].message
        assert worst < 5.0
