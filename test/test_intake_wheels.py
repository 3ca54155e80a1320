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


"""The bridge's wheel command intake (chariot_hw/intake.py): finite, and no wheel too fast."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from chariot_gait.config import load_config
from chariot_hw.counters import Counters
from chariot_hw.intake import Intake
from chariot_model.kinematics import robot_kinematics

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'


@pytest.fixture()
def intake() -> Intake:
    robot = load_config(CONFIG).robot
    return Intake(robot, robot_kinematics(robot), lambda: 1.0, Counters(), 0.3, 0.5)


def wheel_rates(intake: Intake) -> tuple[float, float]:
    """Return the left and right wheel rates [rad/s] of the kept command."""
    robot, cmd = intake.robot, intake.wheels
    assert cmd is not None
    half = 0.5 * robot.tread
    return ((cmd.v - cmd.omega * half) / robot.wheel_radius,
            (cmd.v + cmd.omega * half) / robot.wheel_radius)


def test_a_command_within_the_wheel_speed_limit_is_kept_as_it_is(intake: Intake) -> None:
    limit = intake.robot.joint_speed_max[3]
    v = 0.99 * limit * intake.robot.wheel_radius       # just under the limit, straight
    assert intake.offer_wheels(v, 0.0)
    assert intake.wheels is not None and intake.wheels.v == v and intake.wheels.omega == 0.0
    assert intake.counters.wheel_clamped == 0 and intake.wheel_issue == ''


@pytest.mark.parametrize('v, omega', [(50.0, 0.0), (-1e18, 0.0), (0.0, 400.0),
                                      (4.0, -30.0), (1e300, 1e300)])
def test_a_command_turning_a_wheel_too_fast_is_scaled_to_the_limit(
        intake: Intake, v: float, omega: float) -> None:
    """Scaled (direction kept) so that the faster wheel turns at its limit; counted, said."""
    limit = intake.robot.joint_speed_max[3]
    assert intake.offer_wheels(v, omega)               # kept (clamped), not rejected
    left, right = wheel_rates(intake)
    assert max(abs(left), abs(right)) == pytest.approx(limit, rel=1e-9)
    assert max(abs(left), abs(right)) <= limit * (1.0 + 1e-12)
    cmd = intake.wheels
    assert cmd is not None
    if v != 0.0 and omega != 0.0:                      # the direction kept
        assert cmd.omega / cmd.v == pytest.approx(omega / v)
    assert math.copysign(1.0, cmd.v) == math.copysign(1.0, v) or cmd.v == 0.0
    assert intake.counters.wheel_clamped == 1 and intake.counters.wheel_rejected == 0
    assert intake.wheel_issue.startswith('clamped: ') and 'robot.joint_speed_max' in \
        intake.wheel_issue


@pytest.mark.parametrize('v, omega', [(math.nan, 0.0), (0.0, math.inf), (-math.inf, 1.0)])
def test_a_non_finite_command_is_rejected_and_the_last_kept(
        intake: Intake, v: float, omega: float) -> None:
    assert intake.offer_wheels(1.0, 0.2)
    kept = intake.wheels
    assert not intake.offer_wheels(v, omega)
    assert intake.wheels is kept
    assert intake.counters.wheel_rejected == 1
    assert intake.wheel_issue == 'rejected: wheel command not finite (NaN or Inf)'
