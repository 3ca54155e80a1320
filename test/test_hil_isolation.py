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
One bad board is one bad leg, over DDS: chariot-hil and the gait node, ``silent fl`` mid-walk.

The processes of an operator (``python -m chariot_ros.hil_node`` and the gait node on sim
time, test/ros_helpers.py): walking at 0.2 m/s, ``silent fl`` on ``/sim/inject_fault``; the
body stays within 5 deg, /diagnostics names fl isolated and no other board damps,
``bridge_mode`` says ``safe (out: fl)``; after ``clear fl`` and ``~/reset`` the bridge is active
again and the robot walks.  bench/bench_isolation_dds.py runs the other faults of issue 21.
"""

from __future__ import annotations

import math
from pathlib import Path

from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile
from ros_helpers import environment, robot_chain, shifted_domain, stamp_s
from std_msgs.msg import String
from std_srvs.srv import Trigger

from chariot_model.odometry import quaternion_tilt

DOMAIN_ID = shifted_domain(84)


def tilt_deg(msg: Odometry) -> float:
    """Return the angle [deg] between the body's z axis and the vertical."""
    q = msg.pose.pose.orientation
    return math.degrees(quaternion_tilt(q.x, q.y, q.z, q.w))


def test_silent_board_mid_walk_is_isolated_the_body_stays_up(tmp_path: Path) -> None:
    latched = QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with robot_chain(DOMAIN_ID, tmp_path, 'chariot_ros.hil_node',
                     subscriptions={'bridge_mode': (String, latched)}) as chain:
        odom, probe, modes = chain.got['odom'], chain.probe, chain.got['bridge_mode']
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            inject = probe.node.create_publisher(String, '/sim/inject_fault', 10)
            reset = probe.node.create_client(Trigger, '/hw_bridge/reset')
        chain.drive_for(3.0, 0.2)                            # walking
        inject.publish(String(data='silent nowhere'))        # malformed: logged, ignored
        inject.publish(String(data='silent fl'))
        t_fault = chain.sim_now()
        probe.clear()
        chain.drive_for(5.0, 0.2)
        worst = max(tilt_deg(m) for m in odom if stamp_s(m) >= t_fault)
        boards = [s for r in probe.msgs['/diagnostics'] for s in r.msg.status
                  if s.name.startswith('hw_bridge: board ')]
        values = [(s.name.split()[-1], {kv.key: kv.value for kv in s.values}) for s in boards]
        named = [v for name, v in values if name == 'fl' and v['isolated'] == 'True']
        others = {name: v['safe_action'] for name, v in values if name != 'fl'}
        print(f'silent fl mid-walk over DDS: peak tilt {worst:.2f} deg over 5 s, bridge_mode '
              f'{[m.data for m in modes]}, other boards {set(others.values())}')
        assert worst <= 5.0
        assert named, 'fl never named isolated on /diagnostics'
        assert any('ISOLATED: no feedback' in s.message for s in boards if s.name.endswith(' fl'))
        assert all(action in ('', 'hold') for action in others.values()), others
        assert modes[-1].data == 'safe (out: fl)'
        assert "unknown board 'nowhere'" in chain.robot.output()
        inject.publish(String(data='clear fl'))
        chain.drive_for(1.0, 0.0)
        assert reset.wait_for_service(timeout_sec=10.0)
        future = reset.call_async(Trigger.Request())
        probe.executor.spin_until_future_complete(future, timeout_sec=10.0)
        assert future.done() and future.result().success, future.result()
        chain.drive_for(2.0, 0.0)
        start = odom[-1].pose.pose.position
        chain.drive_for(3.0, 0.2)
        here = odom[-1].pose.pose.position
        assert modes[-1].data == 'active'
        assert math.hypot(here.x - start.x, here.y - start.y) > 0.3
        assert tilt_deg(odom[-1]) < 3.0
