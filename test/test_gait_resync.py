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
The gait restarts from the measured stance when the bridge leaves its safe state.

The gait option (:class:`chariot_gait.gait.FreeGait` with ``clamp_stance``), the node's
helper (:func:`chariot_ros.gait_node.measured_stance`: joint states through the forward
kinematics), and the node over DDS on sim time: joint_states of a displaced pose, then
bridge_mode safe -> active, and the next foot targets start where the feet are.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from ros_helpers import CONFIG, environment, shifted_domain
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from test_gait_node_clock import sim_clock
from test_gait_node_time_faults import TICK_NS

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_model.feet import clamp_to_workspace, home_pose
from chariot_model.kinematics import robot_kinematics
from chariot_ros.gait_node import measured_stance

DOMAIN_ID = shifted_domain(162)


def displaced_pose() -> dict[str, float]:
    """Joint angles of the home pose with every leg turned and bent a little."""
    robot = load_config(CONFIG).robot
    pose = home_pose(robot, robot_kinematics(robot))
    for i, leg in enumerate(robot.leg_names):
        pose[f'{leg}_yaw'] += 0.08 * (1 if i % 2 else -1)
        pose[f'{leg}_hip'] += 0.05
    return pose


def feet_after_resync(domain_id: int, tmp_path: Path,
                      pose: dict[str, float] | None) -> list[tuple[float, float]]:
    """
    Walk the node 0.3 s of sim time, then bridge_mode safe -> active; return the next feet.

    With ``pose``, joint_states of it are published while the bridge is safe.
    """
    with sim_clock(domain_id, tmp_path) as rig:
        probe = rig.probe
        with environment({'ROS_DOMAIN_ID': str(domain_id)}):
            mode = probe.node.create_publisher(String, 'bridge_mode', QoSProfile(
                depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
            states = probe.node.create_publisher(JointState, 'joint_states', 10)
        for _ in range(30):                  # walk 0.3 s of sim time
            rig.t_ns += TICK_NS
            rig.command(0.1)
        mode.publish(String(data='safe'))
        probe.spin(0.3)
        if pose is not None:
            states.publish(JointState(name=list(pose), position=list(pose.values())))
            probe.spin(0.3)
        mode.publish(String(data='active'))
        probe.spin(0.3)
        probe.clear()
        rig.t_ns += TICK_NS
        rig.command(0.0)                     # one step from the restarted stance
        targets = probe.last('foot_targets').points[0].transforms
        return [(t.translation.x, t.translation.y) for t in targets]


def test_a_stance_outside_the_workspace_is_clamped_on_request() -> None:
    cfg = load_config(CONFIG)
    robot = cfg.robot
    outside = []
    for leg in robot.legs:                   # 5 cm beyond the outer radius of each sector
        ws = leg.workspace
        cx, cy = ws.centre
        scale = (ws.r_max + 0.05) / math.hypot(cx - ws.base_x, cy - ws.base_y)
        outside.append((ws.base_x + (cx - ws.base_x) * scale,
                        ws.base_y + (cy - ws.base_y) * scale))
    with pytest.raises(ValueError, match='outside its workspace'):
        FreeGait(robot, cfg.swing, cfg.gait('free'), stance=outside)
    gait = FreeGait(robot, cfg.swing, cfg.gait('free'), stance=outside, clamp_stance=True)
    out = gait.step(0.0, 0.0, 0.03)
    for leg, foot, (x, y) in zip(robot.legs, out.legs, outside, strict=True):
        cx, cy, inside = clamp_to_workspace(leg, x, y)
        assert not inside
        assert leg.workspace.contains(foot.x, foot.y)
        assert math.hypot(foot.x - cx, foot.y - cy) < 1e-9


def test_measured_stance_is_the_forward_kinematics_of_the_joint_states() -> None:
    robot = load_config(CONFIG).robot
    kins = robot_kinematics(robot)
    home = home_pose(robot, kins)
    feet = measured_stance(kins, list(home), list(home.values()))
    assert feet is not None
    for leg, (x, y) in zip(robot.legs, feet, strict=True):      # home: the workspace centre
        assert math.hypot(x - leg.workspace.centre[0], y - leg.workspace.centre[1]) < 1e-6
    pose = displaced_pose()
    feet = measured_stance(kins, list(pose), list(pose.values()))
    assert feet is not None
    for kin, (x, y) in zip(kins, feet, strict=True):
        fx, fy, _ = kin.forward([pose[name] for name in kin.joint_names])
        assert (x, y) == (fx, fy)
    names = [name for name in pose if name != 'hr_hip']
    assert measured_stance(kins, names, [pose[name] for name in names]) is None
    pose['hl_knee'] = math.nan
    assert measured_stance(kins, list(pose), list(pose.values())) is None


def test_gait_restarts_from_the_measured_stance_over_dds(tmp_path: Path) -> None:
    """joint_states of a displaced pose, then safe -> active: the feet start where they are."""
    robot = load_config(CONFIG).robot
    pose = displaced_pose()
    kins = robot_kinematics(robot)
    expected = []
    for leg, kin in zip(robot.legs, kins, strict=True):
        x, y, _ = kin.forward([pose[name] for name in kin.joint_names])
        cx, cy, _ = clamp_to_workspace(leg, x, y)
        expected.append((cx, cy))
    moved = max(math.hypot(e[0] - leg.workspace.centre[0], e[1] - leg.workspace.centre[1])
                for e, leg in zip(expected, robot.legs, strict=True))
    assert moved > 0.02                      # the nominal stance would be far off
    feet = feet_after_resync(DOMAIN_ID, tmp_path, pose)
    worst = max(math.hypot(f[0] - e[0], f[1] - e[1]) for f, e in zip(feet, expected, strict=True))
    print(f'after the re-sync the feet are {worst * 1e3:.2f} mm from the measured stance '
          f'(which is {moved * 1e3:.0f} mm from the nominal one)')
    assert worst < 0.001


def test_gait_restarts_from_the_nominal_stance_without_joint_states(tmp_path: Path) -> None:
    """bridge_mode safe -> active with no joint_states heard: the workspace centres."""
    feet = feet_after_resync(shifted_domain(79), tmp_path, None)
    home = [leg.workspace.centre for leg in load_config(CONFIG).robot.legs]
    worst = max(math.hypot(f[0] - h[0], f[1] - h[1]) for f, h in zip(feet, home, strict=True))
    print(f'after the re-sync the feet are {worst * 1e3:.1f} mm from the stance')
    assert worst < 0.005
