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

"""The blended swing path: its timing (B-1), the actuator limit and the lift height."""

from __future__ import annotations

import math

import pytest

from chariot_gait.blended_swing import BlendedPath

PATH = BlendedPath(h_lift=0.15, h_clear=0.03, run=0.25, v_up=0.5, v_down=0.5, speed=0.5)


def fly(path: BlendedPath, distance: float, dt: float = 0.001
        ) -> tuple[float, list[tuple[float, float, float]]]:
    """Follow a whole swing to (distance, 0); return its duration and the points."""
    phase, x, y, z, peak = 'lift', 0.0, 0.0, 0.0, -1.0
    t, points = 0.0, [(0.0, 0.0, 0.0)]
    for _ in range(100000):
        phase, x, y, z, peak, left = path.advance(phase, x, y, z, peak, (distance, 0.0), dt)
        t += dt - left
        points.append((x, y, z))
        if phase == 'support':
            return t, points
    raise AssertionError('the swing never landed')


@pytest.mark.parametrize('distance', [0.0, 0.01, 0.1, 0.3, 0.45, 0.6, 0.8, 1.2])
def test_duration_matches_the_path(distance: float) -> None:
    """T_b(D) of (B-1) is the time the path takes; it beats the rectangular swing."""
    t, points = fly(PATH, distance)
    assert t == pytest.approx(PATH.full_time(distance), abs=1e-6)
    assert points[-1] == pytest.approx((distance, 0.0, 0.0))
    assert t <= 0.3 + distance / 0.5 + 0.3 + 1e-9


def test_long_return_formula() -> None:
    """For D >= 3a: T_b = h_c / v_up + (2 l + D - 2a) / V + h_c / v_down."""
    ramp = math.hypot(0.25, 0.12)
    assert PATH.full_time(0.9) == pytest.approx(0.06 + (2 * ramp + 0.9 - 0.5) / 0.5 + 0.06)


@pytest.mark.parametrize('distance', [0.05, 0.3, 0.6, 1.0])
def test_never_faster_than_the_actuators(distance: float) -> None:
    """Relative to the body the foot never moves faster than max(v_up, v_r, v_down)."""
    dt = 0.001
    _, points = fly(PATH, distance, dt)
    for a, b in zip(points, points[1:], strict=False):
        assert math.dist(a, b) <= 0.5 * dt + 1e-9


@pytest.mark.parametrize('distance', [0.05, 0.3, 0.6, 1.0])
def test_lift_height_over_the_middle(distance: float) -> None:
    """At h_lift over the middle: from the peak, half the distance left there; z >= 0."""
    _, points = fly(PATH, distance)
    assert max(p[2] for p in points) == pytest.approx(0.15)
    peak = next(i for i, p in enumerate(points) if p[2] >= 0.15 - 1e-9)
    left_at_peak = distance - points[peak][0]
    held = [p for p in points[peak:] if distance - p[0] >= 0.5 * left_at_peak - 1e-9]
    assert min(p[2] for p in held) >= 0.15 - 1e-9
    assert min(p[2] for p in points) >= 0.0


def test_moves_only_after_clearing() -> None:
    """No horizontal motion below h_c on the way up, nor on the way down."""
    _, points = fly(PATH, 0.6)
    for x, _, z in points:
        if z < 0.03 - 1e-9:
            assert x == pytest.approx(0.0) or x == pytest.approx(0.6)


def test_velocity_agrees_with_advance() -> None:
    """velocity() is the direction and speed that advance() moves along."""
    state = ('lift', 0.0, 0.0, 0.0, -1.0)
    dt = 1e-4
    for _ in range(12000):
        phase, x, y, z, peak = state
        vel = PATH.velocity(phase, x, y, z, peak, (0.6, 0.0))
        assert math.hypot(*vel) <= 0.5 + 1e-9
        new = PATH.advance(phase, x, y, z, peak, (0.6, 0.0), dt)
        if new[0] == 'support':
            break
        after = PATH.velocity(*new[:5], (0.6, 0.0))
        if new[0] == phase and after == pytest.approx(vel, abs=1e-9):   # no event in the step
            moved = ((new[1] - x) / dt, (new[2] - y) / dt, (new[3] - z) / dt)
            assert moved == pytest.approx(vel, abs=1e-3)
        state = new[:5]


def test_remaining_time_counts_down() -> None:
    """remaining_time falls by dt per step of dt along the path (Eq. 8 with B-1)."""
    phase, x, y, z, peak = 'lift', 0.0, 0.0, 0.0, -1.0
    before = PATH.remaining_time(phase, z, 0.6, peak)
    assert before == pytest.approx(PATH.full_time(0.6))
    for _ in range(20):
        phase, x, y, z, peak, _left = PATH.advance(phase, x, y, z, peak, (0.6, 0.0), 0.03)
        now = PATH.remaining_time(phase, z, 0.6 - x, peak)
        assert now == pytest.approx(before - 0.03, abs=1e-6)
        before = now


def test_rejects_bad_shape() -> None:
    """h_c must lie between 0 and h_lift, the run must be positive."""
    for h_clear, run in ((0.0, 0.2), (0.15, 0.2), (0.03, 0.0)):
        with pytest.raises(ValueError):
            BlendedPath(h_lift=0.15, h_clear=h_clear, run=run, v_up=0.5, v_down=0.5,
                        speed=0.5)
