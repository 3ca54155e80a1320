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
The control step's rewritten hot paths equal their forms before the speed-up (issue 13).

:func:`chariot_model.motion_limits.track` became a wrapper over the in-place multi-joint
:func:`track_joints`, :meth:`LegKinematics.inverse` lost its ``min`` / ``max`` builtins, the
extrapolated IK point is made without building a target (:func:`ik_point_at`) and the foot
check's norms take no generator.  The forms they replaced are kept here, and only here, as
references: every result must be the same float, bit for bit (compared by ``repr``, so NaN and
the sign of zero count too), over random inputs and their edges (non-finite goals, limits
hit, goals reached within the step, targets out of reach, on the yaw axis, overflowing).
test/test_hw_frames.py pins the same over the whole bridge.
"""

from __future__ import annotations

from collections.abc import Sequence
import math

from hypothesis import given, settings
from hypothesis import strategies as st
from ros_helpers import CONFIG

from chariot_gait.config import load_config
from chariot_model.feet import extrapolate, FootTarget, ik_point, ik_point_at
from chariot_model.kinematics import LegKinematics, MIN_HORIZONTAL, REACH_MARGIN, robot_kinematics
from chariot_model.motion_limits import _norm, track, track_joints

ROBOT = load_config(CONFIG).robot
KINS = robot_kinematics(ROBOT)
INF, NAN = math.inf, math.nan


def reference_track(ref: Sequence[float], rate: Sequence[float], goal: Sequence[float],
                    goal_rate: Sequence[float], max_speed: Sequence[float],
                    max_accel: Sequence[float],
                    dt: float) -> tuple[tuple[float, ...], tuple[float, ...], bool]:
    """Return :func:`track` as it was before issue 13 (the reference)."""
    refs, rates = [], []
    limited = False
    for r, v, g, gv, vmax, amax in zip(ref, rate, goal, goal_rate, max_speed, max_accel,
                                       strict=True):
        if not (math.isfinite(g) and math.isfinite(gv)):
            refs.append(r)
            rates.append(0.0)
            limited = True
            continue
        e = g - r
        ae = abs(e)
        stop = math.sqrt(2.0 * amax * ae)
        catch = ae / dt
        close = catch if catch < stop else stop
        wanted = gv + math.copysign(close, e)
        want = -vmax if -vmax > wanted else wanted
        want = vmax if vmax < want else want
        low, high = v - amax * dt, v + amax * dt
        new = low if low > want else want
        new = high if high < new else new
        if abs(new - wanted) <= 1e-9 and catch <= stop:
            refs.append(g)
            own = -vmax if -vmax > gv else gv
            rates.append(vmax if vmax < own else own)
            continue
        limited = True
        refs.append(r + new * dt)
        rates.append(new)
    return tuple(refs), tuple(rates), limited


def reference_inverse(kin: LegKinematics, x: float, y: float, z: float) -> tuple:
    """Return :meth:`LegKinematics.inverse` as it was before issue 13 (the reference)."""
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        neutral = kin.neutral()
        return (neutral, False, kin.forward(neutral))
    l0, l1, l2 = kin.links
    d_min, d_max = abs(l1 - l2) + REACH_MARGIN, l1 + l2 - REACH_MARGIN
    bx, by, bz = kin.base
    zero, (lo, hi) = kin.zero_angle, kin.yaw_limits
    mid = 0.5 * (lo + hi)
    pi, two_pi = math.pi, 2.0 * math.pi
    reachable = True
    dx, dy = x - bx, y - by
    r = math.hypot(dx, dy)
    heading = math.atan2(dy, dx)
    if r < MIN_HORIZONTAL:
        reachable = r > 0.0 and reachable
        phi = zero + mid if r == 0.0 else heading
    else:
        phi = heading
    q0 = (phi - zero + pi) % two_pi - pi
    if not lo <= q0 <= hi:
        reachable = False
        q0 = lo if (q0 - mid + pi) % two_pi - pi < 0.0 else hi
    phi = zero + q0
    u = r * math.cos(phi - heading) - l0 if r > 0.0 else -l0
    s = bz - z
    d = math.hypot(u, s)
    if d < d_min or d > d_max:
        reachable = False
        if d < 1e-12:
            u, s, d = d_min, 0.0, d_min
        scale = min(max(d, d_min), d_max) / d
        u, s = u * scale, s * scale
        d = math.hypot(u, s)
    cos_knee = (d * d - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    q2 = math.acos(min(1.0, max(-1.0, cos_knee)))
    q1 = math.atan2(s, u) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    q1 = (q1 + pi) % two_pi - pi
    (hip_lo, hip_hi), (knee_lo, knee_hi) = kin.hip_limits, kin.knee_limits
    if not hip_lo <= q1 <= hip_hi:
        reachable = False
        q1 = min(max(q1, hip_lo), hip_hi)
    if not knee_lo <= q2 <= knee_hi:
        reachable = False
        q2 = min(max(q2, knee_lo), knee_hi)
    result = (q0, q1, q2)
    return (result, reachable, (x, y, z) if reachable else kin.forward(result))


finite = st.floats(-5.0, 5.0)
# 1.7e308: the IK's reach overflows to inf, its knee cosine to NaN
any_float = st.one_of(finite, st.sampled_from([INF, -INF, NAN, 0.0, -0.0, 1e308, -1.7e308,
                                               1.7e308]))
positive = st.floats(0.05, 50.0)


@st.composite
def tracker_inputs(draw: st.DrawFn) -> tuple:
    """Return joints' references, rates, goals (near: reached in the step; far; non-finite)."""
    n = draw(st.integers(1, 6))
    dt = draw(st.sampled_from([0.001, 0.005, 0.02]))
    ref = [draw(finite) for _ in range(n)]
    rate = [draw(st.one_of(st.floats(-20.0, 20.0), st.sampled_from([0.0, -0.0])))
            for _ in range(n)]
    goal, goal_rate = [], []
    for k in range(n):
        kind = draw(st.sampled_from(['near', 'far', 'same', 'odd']))
        if kind == 'near':
            goal.append(ref[k] + draw(st.floats(-1e-3, 1e-3)))
        elif kind == 'same':
            goal.append(ref[k])
        else:
            goal.append(draw(any_float if kind == 'odd' else finite))
        goal_rate.append(draw(st.one_of(st.floats(-30.0, 30.0), st.sampled_from([0.0, -0.0]),
                                        any_float)))
    speed = [draw(positive) for _ in range(n)]
    accel = [draw(st.floats(1.0, 500.0)) for _ in range(n)]
    return ref, rate, goal, goal_rate, speed, accel, dt


@settings(max_examples=600, deadline=None)
@given(tracker_inputs())
def test_track_equals_the_reference(inputs: tuple) -> None:
    assert repr(track(*inputs)) == repr(reference_track(*inputs))


@settings(max_examples=300, deadline=None)
@given(tracker_inputs(), st.data())
def test_track_joints_updates_only_its_joints(inputs: tuple, data: st.DataObject) -> None:
    ref, rate, goal, goal_rate, speed, accel, dt = inputs
    joints = data.draw(st.lists(st.integers(0, len(ref) - 1), unique=True))
    refs, rates = list(ref), list(rate)
    limited = track_joints(refs, rates, goal, goal_rate, speed, accel, dt, joints)
    picked = [[seq[j] for j in joints] for seq in inputs[:6]]
    want_refs, want_rates, want_limited = reference_track(*picked, dt)
    assert repr(([refs[j] for j in joints], [rates[j] for j in joints], limited)) == \
        repr((list(want_refs), list(want_rates), want_limited))
    others = [j for j in range(len(ref)) if j not in joints]
    assert repr([(refs[j], rates[j]) for j in others]) == \
        repr([(ref[j], rate[j]) for j in others])


def test_track_still_rejects_sequences_of_different_lengths() -> None:
    try:
        track([0.0, 0.0], [0.0], [1.0, 1.0], [0.0, 0.0], [1.0, 1.0], [1.0, 1.0], 0.005)
    except ValueError:
        return
    raise AssertionError('track accepted sequences of different lengths')


@st.composite
def foot_points(draw: st.DrawFn) -> tuple[int, float, float, float]:
    """Return a leg and a foot point: reachable, beyond reach, on the yaw axis, non-finite."""
    leg = draw(st.integers(0, len(KINS) - 1))
    kin = KINS[leg]
    kind = draw(st.sampled_from(['reached', 'box', 'axis', 'odd']))
    if kind == 'reached':
        lo, hi = kin.yaw_limits
        q = (draw(st.floats(lo - 0.3, hi + 0.3)), draw(st.floats(-1.8, 1.8)),
             draw(st.floats(-0.1, math.pi + 0.1)))
        x, y, z = kin.forward(q)
    elif kind == 'axis':
        x = kin.base[0] + draw(st.floats(-2e-3, 2e-3))
        y = kin.base[1] + draw(st.sampled_from([0.0, 1e-4, -5e-4]))
        z = draw(st.floats(-1.5, 1.0))
    else:
        coordinate = any_float if kind == 'odd' else st.floats(-3.0, 3.0)
        x, y, z = draw(coordinate), draw(coordinate), draw(coordinate)
    return leg, x, y, z


@settings(max_examples=1500, deadline=None)
@given(foot_points())
def test_inverse_equals_the_reference(point: tuple[int, float, float, float]) -> None:
    leg, x, y, z = point
    got = KINS[leg].inverse(x, y, z)
    assert repr((got.q, got.reachable, got.target)) == \
        repr(reference_inverse(KINS[leg], x, y, z))


@settings(max_examples=500, deadline=None)
@given(st.tuples(*[finite] * 6), st.one_of(st.floats(-1.0, 1.0), any_float),
       st.sampled_from([0.1, 0.05, INF]))
def test_ik_point_at_equals_the_extrapolated_ik_point(values: tuple, age: float,
                                                      limit: float) -> None:
    target = FootTarget(*values)
    assert repr(ik_point_at(target, age, ROBOT, limit)) == \
        repr(ik_point(extrapolate(target, age, limit), ROBOT))


@given(any_float, any_float, any_float)
def test_norm_sums_as_before(x: float, y: float, z: float) -> None:
    assert repr(_norm(x, y, z)) == repr(math.sqrt(sum(c * c for c in (x, y, z))))
