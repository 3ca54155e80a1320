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
from dataclasses import fields, replace
import math
import threading

import can
from hypothesis import given, settings
from hypothesis import strategies as st
from ros_helpers import CONFIG

from chariot_gait.config import load_config
from chariot_hw import codec
from chariot_hw.config import load_hw_config
from chariot_hw.control_law import ControlLaw
from chariot_hw.controller import Controller
from chariot_hw.counters import Counters
from chariot_hw.intake import TargetSet, WheelCommand
from chariot_hw.joints import Joint
from chariot_hw.snapshot import Snapshot
from chariot_model.feet import extrapolate, FootTarget, ik_point, ik_point_at
from chariot_model.geometry import RobotGeometry
from chariot_model.joint_control import (JointCommand, JointGains, leg_reference, pd_joints,
                                         pd_torque)
from chariot_model.kinematics import (IKResult, LegKinematics, MIN_HORIZONTAL, REACH_MARGIN,
                                      robot_kinematics)
from chariot_model.motion_limits import (_norm, clamp_rates, govern_joints, track,
                                         track_joints)
from chariot_model.odometry import arc_delta, Pose2D
from chariot_model.wheels import wheel_rates, WheelOdometry, WheelOdometryState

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


# -- the control law, the joints and the odometry (issue 13, the moving-target step) -------

class ReferenceLaw(ControlLaw):
    """:class:`ControlLaw` with ``active`` and ``governed`` as they were before (reference)."""

    def active(self, joints: Sequence[Joint], targets: TargetSet | None,
               wheels: WheelCommand | None, now: float) -> list[float]:
        n = len(joints)
        out = [0.0] * n
        self._govern = True
        q = [joint.q for joint in joints]
        qd = [joint.qd for joint in joints]
        if self.ref is None:
            self.ref = list(q)
            self.ref_rate = [0.0] * n
        ref, ref_rate = self.ref, self.ref_rate
        goal, goal_rate = self._goal, self._goal_rate
        recovering = self._recovering
        speeds = self._recovery_speeds if recovering else self.limits.joint_speed
        sa, sb, sc = speeds
        gains, robot = self.gains, self.robot
        for i, (kin, a, b, c) in enumerate(self._legs):
            if targets is None:
                goal[a], goal[b], goal[c] = ref[a], ref[b], ref[c]
                goal_rate[a] = goal_rate[b] = goal_rate[c] = 0.0
                continue
            leg = targets.legs[i]
            velocity, own = (leg.vx, leg.vy, leg.vz), targets.points[i]
            if velocity == (0.0, 0.0, 0.0):
                point, ik = own, targets.ik[i]
            else:
                point = ik_point_at(leg, now - targets.t, robot)
                ik = targets.ik[i] if point == own else self._reference_ik_at(i, kin, point)
            ik, rates = leg_reference(kin, gains, (q[a], q[b], q[c]), point, velocity, ik)
            ra, rb, rc = rates
            if not (-sa <= ra <= sa and -sb <= rb <= sb and -sc <= rc <= sc):
                ra, rb, rc = clamp_rates(rates, speeds)
            goal[a], goal[b], goal[c] = ik.q
            goal_rate[a], goal_rate[b], goal_rate[c] = ra, rb, rc
        if track_joints(ref, ref_rate, goal, goal_rate,
                        self._recovery_speed if recovering else self._speed, self._accel,
                        self.config.control_period, self._leg_order):
            self.counters.joint_slew_limited += 1
        elif targets is not None:
            self._recovering = False
        for _, a, b, c in self._legs:
            command = JointCommand((ref[a], ref[b], ref[c]),
                                   (ref_rate[a], ref_rate[b], ref_rate[c]))
            out[a], out[b], out[c] = pd_torque(gains, command, (q[a], q[b], q[c]),
                                               (qd[a], qd[b], qd[c]))
        v, omega = (wheels.v, wheels.omega) if wheels is not None else (0.0, 0.0)
        kp = self.config.wheel_kp
        for j, rate in zip(self.wheel_joints, wheel_rates(robot, v, omega), strict=True):
            out[j] = kp * (rate - qd[j])
        return out

    def _reference_ik_at(self, leg: int, kin: LegKinematics,
                         point: tuple[float, float, float]) -> IKResult:
        last = self._last_ik[leg]
        if last is not None and last[0] == point:
            return last[1]
        ik = kin.inverse(*point)
        self._last_ik[leg] = (point, ik)
        return ik

    def governed(self, torques: list[float], joints: Sequence[Joint]) -> None:
        legs = self._leg_order
        qd = [joint.qd for joint in joints]
        if self._govern:
            if not self._governed_speeds:
                f = self.config.recovery_governor_speed
                speeds = self.limits.joint_speed
                self._governed_speeds = [speeds[joint.kind] if joint.kind < 3 else 0.0
                                         for joint in joints]
                self._recovery_governed = [f * v for v in self._governed_speeds]
            limits = self._recovery_governed if self._recovering else self._governed_speeds
            if govern_joints(torques, qd, self._qd_before, limits, self.governor,
                             self.config.control_period, legs):
                self.counters.joint_speed_governed += 1
                tau_max = self.config.tau_max
                for j in legs:
                    tau, limit = torques[j], tau_max[joints[j].kind]
                    torques[j] = -limit if tau < -limit else (limit if tau > limit else tau)
        before = self._qd_before
        for j in legs:
            before[j] = qd[j]
        self._govern = False


HW = load_hw_config(CONFIG, ROBOT)
RIG = Controller(None, lambda: 0.0, HW, ROBOT)   # type: ignore[arg-type]  # its joints only
speeds = st.one_of(st.floats(-3.0, 3.0), st.floats(-30.0, 30.0), st.sampled_from([0.0, -0.0]))
foot_speed = st.one_of(st.floats(-0.4, 0.4), st.floats(-3.0, 3.0))   # fast: rates clamped
velocity = st.one_of(st.just((0.0, 0.0, 0.0)), st.tuples(foot_speed, foot_speed, foot_speed))


@st.composite
def target_sets(draw: st.DrawFn, t: float) -> TargetSet | None:
    """Foot targets around each workspace centre (some out of reach), some moving."""
    if draw(st.integers(0, 5)) == 0:
        return None
    legs, iks, points = [], [], []
    for leg, kin in zip(ROBOT.legs, KINS, strict=True):
        x, y = leg.workspace.centre
        spread = draw(st.sampled_from([0.1, 0.6]))
        target = FootTarget(x + draw(st.floats(-spread, spread)),
                            y + draw(st.floats(-spread, spread)),
                            ROBOT.ground_z + draw(st.floats(-0.1, spread)), *draw(velocity))
        point = ik_point(target, ROBOT)
        legs.append(target)
        points.append(point)
        iks.append(kin.inverse(*point))
    return TargetSet(t, tuple(legs), tuple(iks), tuple(points))


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_control_law_equals_the_reference(data: st.DataObject) -> None:
    """Active cycles (targets moving, standing, none; the governor, the fade) as before."""
    laws = [cls(ROBOT, KINS, HW, Counters(), RIG.law.leg_joints, RIG.law.wheel_joints)
            for cls in (ControlLaw, ReferenceLaw)]
    joints = [[replace(j) for j in RIG._joints] for _ in laws]
    now = 10.0
    for law in laws:
        law.restart(now)
    targets = data.draw(target_sets(now))
    wheels = data.draw(st.one_of(st.none(), st.builds(WheelCommand, st.just(now),
                                                      st.floats(-1.0, 1.0),
                                                      st.floats(-2.0, 2.0))))
    for cycle in range(data.draw(st.integers(1, 8))):
        if cycle and data.draw(st.integers(0, 3)) == 0:
            targets = data.draw(target_sets(now))
        states = [(data.draw(st.floats(-0.3, 0.3)), data.draw(speeds)) for _ in joints[0]]
        outputs = []
        for law, own in zip(laws, joints, strict=True):
            for joint, (dq, qd) in zip(own, states, strict=True):
                joint.q, joint.qd = joint.home + dq, qd
            outputs.append(repr((law.finish(law.active(own, targets, wheels, now), own, now),
                                 law.ref, law.ref_rate, law._recovering,
                                 law.counters.values())))
        assert outputs[0] == outputs[1]
        now += data.draw(st.sampled_from([0.005, 0.004, 0.03, 0.2]))


limits = st.one_of(st.floats(0.5, 200.0), st.sampled_from([1e-3, 1e6]))
odd = st.one_of(st.floats(-10.0, 10.0), st.sampled_from([INF, -INF, NAN, 0.0, -0.0]))


@settings(max_examples=500, deadline=None)
@given(st.lists(st.tuples(limits, limits, st.floats(0.1, 300.0), odd, odd, odd, odd),
                min_size=3, max_size=12).filter(lambda rows: len(rows) % 3 == 0))
def test_pd_joints_equals_pd_torque(rows: list[tuple[float, ...]]) -> None:
    """The flat PD pass equals pd_torque of each leg (zero feed-forward), NaN and -0.0 too."""
    kp, kd, tau_max, q_ref, qd_ref, q, qd = (list(column) for column in zip(*rows, strict=True))
    out = [7.0] * (len(rows) + 1)
    pd_joints(out, kp, kd, tau_max, q_ref, qd_ref, q, qd, range(len(rows)))
    want = []
    for a in range(0, len(rows), 3):
        leg = slice(a, a + 3)
        gains = JointGains(kp=tuple(kp[leg]), kd=tuple(kd[leg]), tau_max=tuple(tau_max[leg]))
        want += pd_torque(gains, JointCommand(tuple(q_ref[leg]), tuple(qd_ref[leg])), q[leg],
                          qd[leg])
    assert repr(out) == repr(want + [7.0])


@given(st.lists(st.integers(0, codec.ENCODER_MODULUS - 1), min_size=2, max_size=20),
       st.sampled_from([1e9, 2.0]))
def test_joint_read_unwraps_by_counts_delta(counts: list[int], max_speed: float) -> None:
    """Joint.read's spelt-out delta is codec.counts_delta (every wrap, every jump)."""
    joint = replace(RIG._joints[0])
    joint.read(counts[0], 0.0, 0.005, max_speed)
    for k, (old, new) in enumerate(zip(counts, counts[1:], strict=False), 1):
        before = joint.unwrapped
        jump = joint.read(new, 0.005 * k, 0.005, max_speed)
        assert joint.unwrapped - before == codec.counts_delta(new, old)
        assert jump is None or jump == codec.counts_delta(new, old)


def reference_odometry(robot: RobotGeometry, readings: list[tuple[float, ...]]) -> list:
    """WheelOdometry.update as it was (Pose2D.integrate's arithmetic on a Pose2D)."""
    pose, prev, states = Pose2D(), None, []
    radius, tread = robot.wheel_radius, robot.tread
    for left, right, left_rate, right_rate in readings:
        if prev is not None:
            d_left, d_right = (left - prev[0]) * radius, (right - prev[1]) * radius
            dx, dy, dyaw = arc_delta(0.5 * (d_left + d_right), (d_right - d_left) / tread, 1.0)
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            pose = Pose2D(pose.x + c * dx - s * dy, pose.y + s * dx + c * dy, pose.yaw + dyaw)
        prev = (left, right)
        yaw = math.atan2(math.sin(pose.yaw), math.cos(pose.yaw))
        states.append(WheelOdometryState(x=pose.x, y=pose.y, yaw=yaw,
                                         v=0.5 * (left_rate + right_rate) * radius,
                                         omega=(right_rate - left_rate) * radius / tread))
    return states


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), odd, odd), min_size=1,
                max_size=30))
def test_wheel_odometry_equals_the_reference(readings: list[tuple[float, ...]]) -> None:
    """The odometry keeps its pose in floats (integrate_pose): the same states as before."""
    odometry = WheelOdometry(ROBOT)
    got = [odometry.update(*reading) for reading in readings]
    assert repr(got) == repr(reference_odometry(ROBOT, readings))


class Frames:
    """A bus that keeps what is sent."""

    def __init__(self) -> None:
        """Start empty."""
        self.sent: list[can.Message] = []

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Keep ``msg``."""
        self.sent.append(msg)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        """Return nothing (no board answers)."""
        return None


torque = st.one_of(st.floats(-50.0, 50.0), st.floats(-1e6, 1e6),
                   st.sampled_from([INF, -INF, NAN, 0.0, -0.0, 1e308]))


@settings(max_examples=300, deadline=None)
@given(st.lists(torque, min_size=len(RIG._joints), max_size=len(RIG._joints)), st.booleans())
def test_sent_raw_torques_are_torque_to_raw(torques: list[float], lost: bool) -> None:
    """The send loop's spelt-out torque_to_raw: the raw values and efforts it always gave."""
    bus = Frames()
    ctrl = Controller(bus, lambda: 0.0, HW, ROBOT,    # type: ignore[arg-type]
                      protocol=RIG.protocol)          # stateless: the DBC parsed once
    ctrl._boards[0].lost = lost                       # a lost board: zero, disabled
    ctrl._send_all(torques, False, False)
    assert len(bus.sent) == len(ctrl._boards)
    for board, msg in zip(ctrl._boards, bus.sent, strict=True):
        command = ctrl.protocol.decode_command(msg)
        assert command is not None
        for c, j in enumerate(board.joints):
            joint = ctrl._joints[j]
            tau = 0.0 if board.lost else torques[j]
            raw = codec.torque_to_raw(tau / joint.gear, HW.torque_lsb, joint.raw_limit)
            assert command.torques[c] == raw
            assert repr(joint.effort) == repr(raw * HW.torque_lsb * joint.gear)


def test_cycle_snapshot_is_the_generated_constructors() -> None:
    """Snapshot.of (the cycle's) sets every field: equal to Snapshot(...), repr and hash too."""
    ctrl = Controller(Frames(), lambda: 5.0, HW, ROBOT)    # type: ignore[arg-type]
    ctrl.enable()
    for _ in range(3):
        ctrl.step()
        snap = ctrl.snapshot
        names = [f.name for f in fields(Snapshot)]
        assert set(vars(snap)) - set(names) <= {'level', 'boards', 'counters'}   # cached
        made = Snapshot(**{name: getattr(snap, name) for name in names})
        assert snap == made
        assert repr(snap) == repr(made)
        assert hash(snap) == hash(made)
        assert (snap.level, snap.boards, snap.counters) == (made.level, made.boards,
                                                            made.counters)


def test_cycle_never_waits_for_a_snapshot_property_lock() -> None:
    """
    The cycle's snapshot holds its level from the start: no cached_property lock in the cycle.

    On Python 3.11 a cached_property's first read takes a lock shared by every instance, so a
    ROS thread computing ``level`` of another snapshot could hold up the SCHED_FIFO cycle.
    The test holds that lock (where the Python version has one) in another thread while the
    cycle runs and reads its level.
    """
    ctrl = Controller(Frames(), lambda: 5.0, HW, ROBOT)    # type: ignore[arg-type]
    ctrl.enable()
    lock = getattr(vars(Snapshot)['level'], 'lock', None)
    held, release = threading.Event(), threading.Event()

    def hold() -> None:
        assert lock is not None
        with lock:
            held.set()
            release.wait(10.0)

    holder = threading.Thread(target=hold, daemon=True)
    if lock is not None:
        holder.start()
        assert held.wait(5.0)
    levels: list[int] = []
    cycle = threading.Thread(target=lambda: levels.extend(ctrl.step().level for _ in range(3)),
                             daemon=True)
    cycle.start()
    cycle.join(5.0)
    release.set()
    assert not cycle.is_alive() and len(levels) == 3
    assert 'level' in vars(ctrl.snapshot)
    made = Snapshot(**{f.name: getattr(ctrl.snapshot, f.name) for f in fields(Snapshot)})
    assert made.level == ctrl.snapshot.level == levels[-1]
