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


"""Leg kinematics and joint control of chariot_hw (ROS-free), and the generated URDF."""

import math
import random

from conftest import ROOT
import numpy as np
import pytest

from chariot_gait.config import ChariotConfig
from chariot_model.feet import clamp_to_workspace
from chariot_model.joint_control import gravity_feedforward, JointCommand, JointGains, pd_torque
from chariot_model.kinematics import robot_kinematics
from chariot_model.urdf import build_urdf

SAMPLES = 10_000


def random_targets(cfg: ChariotConfig, rng: random.Random, count: int):  # noqa: ANN201
    """Yield (leg kinematics, target) pairs in every leg's workspace, ground to lifted."""
    kins = robot_kinematics(cfg.robot)
    ground = -cfg.robot.wheel_radius
    for _ in range(count):
        k = rng.randrange(len(kins))
        ws = cfg.robot.legs[k].workspace
        r = rng.uniform(ws.r_min, ws.r_max)
        a = rng.uniform(ws.a_min, ws.a_max)
        phi = ws.zero_angle + ws.turn * a
        z = rng.uniform(ground - 0.05, ground + 0.20)
        yield kins[k], (ws.base_x + r * math.cos(phi), ws.base_y + r * math.sin(phi), z)


def test_fk_ik_round_trip(cfg: ChariotConfig) -> None:
    rng = random.Random(4)
    worst = 0.0
    for kin, target in random_targets(cfg, rng, SAMPLES):
        ik = kin.inverse(*target)
        assert ik.reachable, (kin.name, target)
        assert 0.0 < ik.q[2] < math.pi            # knee up
        foot = kin.forward(ik.q)
        worst = max(worst, max(abs(a - b) for a, b in zip(foot, target, strict=True)))
    assert worst < 1e-6


def test_joint_space_round_trip(cfg: ChariotConfig) -> None:
    rng = random.Random(5)
    for kin in robot_kinematics(cfg.robot):
        for _ in range(500):
            q = (rng.uniform(*kin.yaw_limits), rng.uniform(-1.2, 1.2), rng.uniform(0.2, 2.8))
            foot = kin.forward(q)
            ik = kin.inverse(*foot)
            if ik.reachable:
                assert max(abs(a - b) for a, b in zip(kin.forward(ik.q), foot,
                                                      strict=True)) < 1e-6


@pytest.mark.parametrize('target', [
    (5.0, 5.0, 5.0), (0.46, 0.2, -0.3), (0.46, 0.2, 0.0), (-3.0, 0.0, -0.3), (0.5, 0.9, -2.0),
    (math.nan, 0.0, -0.3), (0.6, math.inf, -0.3), (0.6, 0.6, -math.inf)])
def test_unreachable_is_clamped_never_nan(cfg: ChariotConfig, target: tuple) -> None:
    for kin in robot_kinematics(cfg.robot):
        ik = kin.inverse(*target)
        assert not ik.reachable
        assert all(math.isfinite(v) for v in ik.q + ik.target)
        for value, (low, high) in zip(ik.q, kin.limits, strict=True):
            assert low - 1e-12 <= value <= high + 1e-12
        assert max(abs(a - b) for a, b in zip(kin.forward(ik.q), ik.target,
                                              strict=True)) < 1e-9


def test_jacobian_and_rates(cfg: ChariotConfig) -> None:
    kin = robot_kinematics(cfg.robot)[0]
    q = (-0.2, -0.1, 1.5)
    jac = kin.jacobian(q)
    eps = 1e-7
    for j in range(3):
        dq = list(q)
        dq[j] += eps
        numeric = (np.array(kin.forward(dq)) - np.array(kin.forward(q))) / eps
        assert np.allclose(jac[:, j], numeric, atol=1e-5)
    vel = (0.1, -0.2, 0.3)
    assert np.allclose(jac @ np.array(kin.joint_velocities(q, vel)), vel, atol=1e-4)
    assert kin.joint_velocities(q, (math.nan, 0.0, 0.0)) == (0.0, 0.0, 0.0)


def test_pd_torque_limits() -> None:
    gains = JointGains(kp=(800.0, 2500.0, 2500.0), kd=(20.0, 40.0, 30.0),
                       tau_max=(150.0, 300.0, 300.0))
    cmd = JointCommand(q_ref=(1.0, -1.0, 0.001), qd_ref=(0.0, 0.0, 0.0))
    tau = pd_torque(gains, cmd, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert tau[0] == gains.tau_max[0] and tau[1] == -gains.tau_max[1]
    assert abs(tau[2] - gains.kp[2] * 0.001) < 1e-9
    assert pd_torque(gains, cmd, (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0))[0] == 0.0
    with pytest.raises(ValueError):
        JointGains(kp=(1.0, -1.0, 1.0), kd=gains.kd, tau_max=gains.tau_max)


def test_gravity_feedforward_is_jacobian_transpose(cfg: ChariotConfig) -> None:
    kin = robot_kinematics(cfg.robot)[1]
    q = (0.1, 0.0, 1.4)
    force = (0.0, 0.0, -100.0)
    assert np.allclose(gravity_feedforward(kin, q, force), kin.jacobian(q).T @ np.array(force))


def test_clamp_to_workspace(cfg: ChariotConfig) -> None:
    leg = cfg.robot.legs[0]
    x, y, inside = clamp_to_workspace(leg, 3.0, 3.0)
    assert not inside and leg.workspace.contains(x, y)
    cx, cy = leg.workspace.centre
    assert clamp_to_workspace(leg, cx, cy) == (cx, cy, True)


def test_committed_urdf_is_generated(cfg: ChariotConfig) -> None:
    text = build_urdf(cfg.robot)
    assert (ROOT / 'urdf' / 'chariot3.urdf').read_text(encoding='utf-8') == text, \
        'urdf/chariot3.urdf is stale: run python -m chariot_model.urdf'
    for leg in cfg.robot.leg_names:
        for joint in ('yaw', 'hip', 'knee'):
            assert f'<joint name="{leg}_{joint}" type="revolute">' in text
    for wheel in ('wheel_left', 'wheel_right'):
        assert f'<joint name="{wheel}" type="continuous">' in text
