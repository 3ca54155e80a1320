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

"""The shared motion bounds (chariot_model/motion_limits.py), ROS-free."""

from __future__ import annotations

from dataclasses import replace
import math
import random

import pytest
from ros_helpers import CONFIG

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_model.feet import clamp_to_workspace
from chariot_model.kinematics import robot_kinematics
from chariot_model.motion_limits import check_foot_target, MotionLimits, TargetStatus, track

ROBOT = load_config(CONFIG).robot
LEG = ROBOT.legs[0]
KIN = robot_kinematics(ROBOT)[0]
LIMITS = MotionLimits.of(ROBOT)
GROUND = -ROBOT.wheel_radius


def outward(extra: float) -> tuple[float, float, float]:
    """Return the point ``extra`` [m] radially beyond the workspace's outer border."""
    ws = LEG.workspace
    cx, cy = ws.centre
    scale = (ws.r_max + extra) / math.hypot(cx - ws.base_x, cy - ws.base_y)
    return (ws.base_x + (cx - ws.base_x) * scale, ws.base_y + (cy - ws.base_y) * scale, GROUND)


def test_inside_accepted_unchanged() -> None:
    pos = (*LEG.workspace.centre, GROUND)
    check = check_foot_target(LEG, KIN, pos, (0.5, 0.0, 0.0), LIMITS, 0.025)
    assert check.status is TargetStatus.ACCEPTED and check.position == pos
    assert check.velocity == (0.5, 0.0, 0.0) and check.cause == ''


def test_near_clamped_onto_the_workspace_velocity_dropped() -> None:
    check = check_foot_target(LEG, KIN, outward(0.04), (0.5, 0.0, 0.0), LIMITS, 0.025)
    assert check.status is TargetStatus.CLAMPED
    assert LEG.workspace.contains(check.position[0], check.position[1], tol=1e-6)
    assert check.velocity == (0.0, 0.0, 0.0)
    assert check.cause == '0.04 m outside the workspace: clamped'


@pytest.mark.parametrize('pos', [outward(0.06), (1e308, 0.0, GROUND), (0.6, 0.4, -5.0)])
def test_far_rejected_with_the_distance(pos: tuple[float, float, float]) -> None:
    check = check_foot_target(LEG, KIN, pos, (0.0, 0.0, 0.0), LIMITS, 0.025)
    assert check.status is TargetStatus.REJECTED
    assert 'reject beyond 0.05 m' in check.cause


@pytest.mark.parametrize('v', [3.5, 1e6, 1e300])
def test_fast_rejected(v: float) -> None:
    pos = (*LEG.workspace.centre, GROUND)
    check = check_foot_target(LEG, KIN, pos, (0.0, v, 0.0), LIMITS, 0.025)
    assert check.status is TargetStatus.REJECTED and 'foot speed' in check.cause


@pytest.mark.parametrize('bad', [math.nan, math.inf])
def test_nonfinite_rejected(bad: float) -> None:
    check = check_foot_target(LEG, KIN, (bad, 0.0, GROUND), (0.0, 0.0, 0.0), LIMITS)
    assert check.status is TargetStatus.REJECTED and check.cause == 'not finite'


def test_tracker_bounds_speed_and_acceleration_and_stops_at_the_goal() -> None:
    dt, vmax, amax = 0.005, 10.0, 2000.0
    ref, rate = (0.0,), (0.0,)
    rates = []
    for _ in range(200):
        ref, rate, _ = track(ref, rate, (1.0,), (0.0,), (vmax,), (amax,), dt)
        rates.append(rate[0])
    assert ref[0] == pytest.approx(1.0) and rate[0] == 0.0
    assert max(abs(r) for r in rates) <= vmax + 1e-9
    steps = [abs(b - a) for a, b in zip([0.0] + rates, rates, strict=False)]
    assert max(steps) <= amax * dt + 1e-9


def test_tracker_follows_a_moving_goal_exactly() -> None:
    dt = 0.005
    ref, rate = (0.0,), (2.0,)
    for k in range(1, 50):
        goal = 2.0 * k * dt
        ref, rate, limited = track(ref, rate, (goal,), (2.0,), (10.0,), (2000.0,), dt)
        assert ref[0] == pytest.approx(goal) and rate[0] == 2.0 and not limited


def test_limits_validated() -> None:
    with pytest.raises(ValueError):
        replace(LIMITS, foot_speed=math.inf)
    with pytest.raises(ValueError):
        replace(LIMITS, clamp_tolerance=0.1, reject_distance=0.05)
    assert LIMITS.joint_speed == ROBOT.joint_speed_max[:3]     # the robot's, shared


def test_the_gaits_swing_may_cut_the_workspace_but_not_the_reach() -> None:
    """
    A swinging foot outside its workspace sector is in the air: bounded by the reach alone.

    The rectangular swing runs straight between two points of an annular sector, so it can
    pass inside the inner arc; the bridge (and the sim) clamped such targets (beyond 2 cm) and
    rejected them beyond 5 cm, latching a healthy robot into its safe state (a DDS soak met a
    6 cm chord after 30 minutes).  On the ground the sector still bounds a target.
    """
    cfg = load_config(CONFIG)
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait('free'))
    limits = MotionLimits.of(ROBOT)
    kins = robot_kinematics(ROBOT)
    rng = random.Random(29)        # a curvy random command whose swings cut an inner arc
    v = omega = 0.0
    widest = 0.0
    for k in range(1500):
        if k % 100 == 0:
            goal_v, goal_w = rng.uniform(-0.3, 0.4), rng.uniform(-0.4, 0.4)
        v += max(-0.03, min(0.03, goal_v - v))
        omega += max(-0.03, min(0.03, goal_w - omega))
        out = gait.step(v, omega, 0.03)
        for leg, kin, foot in zip(ROBOT.legs, kins, out.legs, strict=True):
            position = (foot.x, foot.y, foot.z + ROBOT.ground_z)
            check = check_foot_target(leg, kin, position, (foot.vx, foot.vy, foot.vz), limits,
                                      ROBOT.foot_radius, ROBOT.ground_z)
            assert check.status is TargetStatus.ACCEPTED, (k, leg.name, check.cause)
            x, y, inside = clamp_to_workspace(leg, foot.x, foot.y)
            if not inside:
                assert foot.z > 0.0, 'a supporting foot outside its workspace'
                widest = max(widest, math.hypot(x - foot.x, y - foot.y))
    assert widest > limits.clamp_tolerance          # the case is there
    leg, kin = ROBOT.legs[0], kins[0]
    ws = leg.workspace
    cx, cy = ws.centre
    scale = (ws.r_min - 0.03) / math.hypot(cx - ws.base_x, cy - ws.base_y)
    inner = (ws.base_x + (cx - ws.base_x) * scale, ws.base_y + (cy - ws.base_y) * scale)
    up = check_foot_target(leg, kin, (*inner, ROBOT.ground_z + cfg.swing.h_lift), (0, 0, 0),
                           limits, ROBOT.foot_radius, ROBOT.ground_z)
    down = check_foot_target(leg, kin, (*inner, ROBOT.ground_z), (0, 0, 0), limits,
                             ROBOT.foot_radius, ROBOT.ground_z)
    assert up.status is TargetStatus.ACCEPTED
    assert down.status is TargetStatus.CLAMPED and 'outside the workspace' in down.cause
