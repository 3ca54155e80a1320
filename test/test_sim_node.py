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


"""The sim node as a process: inputs as the gait node publishes them, outputs by contract."""

from __future__ import annotations

from pathlib import Path
import time

from geometry_msgs.msg import Transform, Twist, TwistStamped, Vector3
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile
from ros_helpers import environment, NodeProcess, Probe, ROOT, shifted_domain, spawn_node
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from chariot_gait.config import load_config

DOMAIN_ID = shifted_domain(94)
LEGS = ['fl', 'fr', 'hl', 'hr']
JOINTS = [f'{leg}_{j}' for leg in LEGS for j in ('yaw', 'hip', 'knee')] + \
    ['wheel_left', 'wheel_right']


def spawn_sim(log: Path) -> NodeProcess:
    """Start the sim node (python -m, sim time, 2x real time) on our domain."""
    return spawn_node(DOMAIN_ID, log, '-p', 'use_sim_time:=true', '-p', 'real_time_factor:=2.0',
                      params_file=None, module='chariot_ros.sim_node')


def targets_msg(stance: list[tuple[float, float]], ground: float) -> MultiDOFJointTrajectory:
    """
    Foot targets as the gait node publishes them: every foot supporting at its stance.

    (Fixed targets with wheels driving: the feet hold the robot, so it barely moves.)
    """
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = 'base_link'
    msg.joint_names = LEGS
    point = MultiDOFJointTrajectoryPoint()
    point.transforms = [Transform(translation=Vector3(x=x, y=y, z=ground)) for x, y in stance]
    point.velocities = [Twist(linear=Vector3(x=-0.1, y=0.0, z=0.0)) for _ in stance]
    msg.points = [point]
    return msg


def test_sim_node_contract(tmp_path: Path) -> None:
    cfg = load_config(ROOT / 'config' / 'chariot3.yaml')
    stance = [leg.workspace.centre for leg in cfg.robot.legs]
    node = spawn_sim(tmp_path / 'sim.log')
    probe = Probe(DOMAIN_ID)
    got: dict[str, list] = {'joint_states': [], 'odom': [], 'robot_description': []}
    try:
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            n = probe.node
            n.create_subscription(JointState, 'joint_states', got['joint_states'].append, 50)
            n.create_subscription(Odometry, 'odom', got['odom'].append, 50)
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
            n.create_subscription(String, 'robot_description', got['robot_description'].append,
                                  latched)
            pub_targets = n.create_publisher(MultiDOFJointTrajectory, 'foot_targets', 10)
            pub_cmd = n.create_publisher(TwistStamped, 'cmd_vel_limited', 10)
        up = probe.wait_for(lambda: bool(got['odom']) or not node.alive(), 30.0)
        assert up and node.alive(), 'sim node did not come up:\n' + node.output()
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            pub_targets.publish(targets_msg(stance, -cfg.robot.wheel_radius))
            cmd = TwistStamped()
            cmd.header.frame_id = 'base_link'
            cmd.twist.linear.x = 0.1
            pub_cmd.publish(cmd)
            probe.spin(0.03)
        js = got['joint_states'][-1]
        assert list(js.name) == JOINTS
        assert len(js.position) == len(js.velocity) == len(js.effort) == len(JOINTS)
        odom = got['odom'][-1]
        assert odom.header.frame_id == 'odom' and odom.child_frame_id == 'base_link'
        assert odom.header.stamp.sec >= 1          # sim time runs (use_sim_time)
        assert abs(odom.pose.pose.position.z - cfg.robot.wheel_radius) < 0.02   # standing
        assert got['robot_description'] and '<robot name="chariot3">' in \
            got['robot_description'][0].data
        diag = probe.msgs.get('/diagnostics')
        assert diag, 'no /diagnostics'
        status = [s for d in diag for s in d.msg.status if s.name == 'sim: physics'][-1]
        assert {kv.key: kv.value for kv in status.values}['legs_holding'] == 'False'
        assert node.alive(), node.output()
    finally:
        probe.close()
        node.stop()
