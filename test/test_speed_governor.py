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

"""The joint speed governor (chariot_model/motion_limits.py, govern_speed), ROS-free."""

from __future__ import annotations

import random

import pytest

from chariot_model.motion_limits import govern_joints, govern_speed, SpeedGovernor

DT = 0.005
GOV = SpeedGovernor(onset=0.5, gain=5.0, lookahead=0.01)     # extrapolates 2 cycles


def one(tau: float, qd: float, before: float, limit: float = 10.0) -> tuple[float, bool]:
    """Govern one joint; return its torque and whether it was cut."""
    taus, cut = govern_speed([tau], [qd], [before], [limit], GOV, DT)
    return taus[0], cut


def test_below_the_onset_nothing_changes() -> None:
    assert one(120.0, 4.0, 4.0) == (120.0, False)
    assert one(-120.0, -4.9, -4.9) == (-120.0, False)


def test_the_drive_in_the_direction_of_motion_shrinks_towards_the_limit() -> None:
    tau, cut = one(100.0, 6.0, 6.0)              # steady 6 rad/s: at most 5 x (10 - 6)
    assert cut and tau == pytest.approx(20.0)
    tau, cut = one(-100.0, -8.0, -8.0)
    assert cut and tau == pytest.approx(-10.0)


def test_an_accelerating_joint_is_cut_before_it_reaches_the_limit() -> None:
    tau, cut = one(50.0, 8.0, 6.0)               # 8 + 2 x 2 = 12 ahead: no drive at all
    assert cut and tau == 0.0
    tau, cut = one(50.0, 8.0, 8.0)               # steady: 5 x (10 - 8)
    assert tau == pytest.approx(10.0)


def test_beyond_the_limit_it_brakes_on_the_measured_excess() -> None:
    tau, cut = one(30.0, 14.0, 14.0)
    assert cut and tau == pytest.approx(-20.0)
    tau, cut = one(-30.0, -14.0, -20.0)          # slowing down, still over: brakes
    assert cut and tau == pytest.approx(20.0)


def test_a_torque_that_brakes_harder_is_kept() -> None:
    assert one(-80.0, 14.0, 14.0) == (-80.0, False)
    assert one(60.0, -9.0, -9.0) == (60.0, False)


def test_a_slowing_joint_is_governed_on_its_speed_itself() -> None:
    assert one(40.0, 3.0, 9.0) == (40.0, False)    # slowing down: 3 rad/s, not 3 - 12


def test_per_joint_limits_and_validation() -> None:
    taus, cut = govern_speed([50.0, 50.0], [9.0, 9.0], [9.0, 9.0], [10.0, 20.0], GOV, DT)
    assert cut and taus[0] == pytest.approx(5.0) and taus[1] == 50.0
    with pytest.raises(ValueError):
        SpeedGovernor(onset=0.0)
    with pytest.raises(ValueError):
        SpeedGovernor(gain=float('nan'))


def test_the_in_place_form_governs_only_its_joints_as_govern_speed_does() -> None:
    """govern_joints (the control loop's form) on some entries of flat lists."""
    rng = random.Random(3)
    for _ in range(2000):
        n = 8
        taus = [rng.uniform(-80.0, 80.0) for _ in range(n)]
        qd = [rng.uniform(-14.0, 14.0) for _ in range(n)]
        before = [v + rng.uniform(-2.0, 2.0) for v in qd]
        limits = [rng.choice([10.0, 7.0, 20.0]) for _ in range(n)]
        chosen = sorted(rng.sample(range(n), 5))
        flat = list(taus)
        cut = govern_joints(flat, qd, before, limits, GOV, DT, chosen)
        expected, expected_cut = govern_speed([taus[j] for j in chosen], [qd[j] for j in chosen],
                                              [before[j] for j in chosen],
                                              [limits[j] for j in chosen], GOV, DT)
        assert cut == expected_cut
        assert [flat[j] for j in chosen] == list(expected)
        assert all(flat[j] == taus[j] for j in range(n) if j not in chosen)
