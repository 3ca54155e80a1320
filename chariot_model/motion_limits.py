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
Bounded motion, shared by the simulation and the hardware bridge (ROS-free).

Three stages keep a leg within physical bounds whatever a foot-target message says:

1. :func:`check_foot_target`, on arrival: a foot target is **rejected** (never clamped) when
   it is not finite, when its velocity exceeds the foot speed limit, or when it lies further
   than ``reject_distance`` from the nearest point the leg can reach (the workspace sector of
   Sec. 2.2 / Fig. 5 of the paper, then the reach of the IK); within that distance it is
   clamped (velocity dropped), within ``clamp_tolerance`` accepted as it is.  Every verdict
   other than accepted carries its cause, for the diagnostics.
2. :func:`track` (and its in-place multi-joint form :func:`track_joints`), every control
   cycle: the joint references move towards their goals within the joint speed and
   acceleration limits, so a leg never moves faster than configured, even right after a
   reset from a pose far from the targets (:func:`slew`: a plain step-limited reference).
3. :func:`govern_speed`, every control cycle on the torques: the references are bounded, but
   a lightly damped joint loop overshoots them and a load can drive a joint faster than any
   reference; the governor cuts the torque in the direction of motion near the joint speed
   limit and brakes beyond it, on the measured joint speeds.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
import enum
import math
from typing import NamedTuple

from chariot_model.feet import clamp_to_workspace, grounded_at
from chariot_model.geometry import LegGeometry, RobotGeometry
from chariot_model.kinematics import IKResult, LegKinematics

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class MotionLimits:
    """Physical bounds of a leg's motion (per joint kind: yaw, hip, knee)."""

    joint_speed: Vec3            # [rad/s] joint references move no faster
    joint_accel: Vec3            # [rad/s^2] nor change their rate faster
    foot_speed: float            # [m/s] faster foot-target velocities: rejected
    reject_distance: float       # [m] further from the reachable set: rejected
    clamp_tolerance: float       # [m] nearer: accepted unchanged

    @classmethod
    def of(cls, robot: RobotGeometry) -> MotionLimits:
        """Return the robot's bounds (the shared ``robot.*`` parameters)."""
        speed, accel = robot.joint_speed_max, robot.joint_accel_max
        return cls(joint_speed=(speed[0], speed[1], speed[2]),
                   joint_accel=(accel[0], accel[1], accel[2]),
                   foot_speed=robot.foot_speed_max,
                   reject_distance=robot.target_reject_distance,
                   clamp_tolerance=robot.target_clamp_tolerance)

    def __post_init__(self) -> None:
        """Validate: positive finite limits, the tolerance below the reject distance."""
        values = (*self.joint_speed, *self.joint_accel, self.foot_speed, self.reject_distance)
        if len(self.joint_speed) != 3 or len(self.joint_accel) != 3 or \
                not all(math.isfinite(v) and v > 0.0 for v in values):
            raise ValueError(f'motion limits must be finite and > 0, got {self!r}')
        if not 0.0 <= self.clamp_tolerance < self.reject_distance:
            raise ValueError('clamp_tolerance must be in [0, reject_distance), got '
                             f'{self.clamp_tolerance} and {self.reject_distance}')


class TargetStatus(enum.Enum):
    """What :func:`check_foot_target` did with a foot target."""

    ACCEPTED = 'accepted'
    CLAMPED = 'clamped'          # moved onto the reachable set, velocity dropped
    REJECTED = 'rejected'        # not to be used (cause says why)


class FootCheck(NamedTuple):
    """
    Verdict on one foot target: the target to use (if any) and why it changed.

    An immutable named tuple rather than a dataclass (as :class:`IKResult`): one per leg of
    every foot-target message.
    """

    status: TargetStatus
    position: Vec3               # [m] base_link, the caller's z convention
    velocity: Vec3               # [m/s]
    cause: str = ''              # '' when accepted
    ik: IKResult | None = None   # the IK of exactly ``position`` (+ z_offset), when known


def _norm(x: float, y: float, z: float) -> float:
    return math.sqrt(sum((x * x, y * y, z * z)))     # sum(): the same rounding as it had


def check_foot_target(leg: LegGeometry, kin: LegKinematics, position: Sequence[float],
                      velocity: Sequence[float], limits: MotionLimits,
                      z_offset: float = 0.0, ground_z: float | None = None) -> FootCheck:
    """
    Validate one foot target of ``leg`` against the physical bounds in ``limits``.

    ``z_offset`` [m] is added to z for the IK (the foot-sphere radius when ``position`` is the
    contact point); the returned position is in the caller's convention.  With ``ground_z``
    (the contact points' ground height) a foot in the air (not grounded, by the rule of
    :func:`chariot_model.feet.grounded`) is bounded by the reach of the IK alone: the
    workspace sector of Fig. 5 bounds the feet that support or place, and the rectangular
    swing's straight horizontal run between two of its points may cut the sector's inner arc
    (by 3 cm in a joystick soak, more after a halt remedy's new landing point).
    """
    pos = px, py, pz = (float(position[0]), float(position[1]), float(position[2]))
    vel = vx, vy, vz = (float(velocity[0]), float(velocity[1]), float(velocity[2]))
    isfinite = math.isfinite
    if not (isfinite(px) and isfinite(py) and isfinite(pz) and isfinite(vx) and isfinite(vy)
            and isfinite(vz)):
        return FootCheck(TargetStatus.REJECTED, pos, vel, 'not finite')
    speed = _norm(vx, vy, vz)
    if speed > limits.foot_speed:
        return FootCheck(TargetStatus.REJECTED, pos, vel,
                         f'foot speed {speed:.3g} m/s over the {limits.foot_speed} m/s limit')
    if ground_z is not None and not grounded_at(pz, vz, ground_z):
        x, y = px, py                   # in the air: the reach alone
    else:
        x, y, _ = clamp_to_workspace(leg, px, py)
    ik = kin.inverse(x, y, pz + z_offset)
    tx, ty, tz = ik.target
    reached = (tx, ty, tz - z_offset)
    off = _norm(tx - px, ty - py, reached[2] - pz)
    if off > limits.reject_distance:
        where = 'outside the workspace' if (x, y) != (px, py) else 'out of reach'
        far = f'{off:.3g} m' if math.isfinite(off) else 'beyond 1e150 m'   # 1e308: overflow
        return FootCheck(TargetStatus.REJECTED, pos, vel,
                         f'{far} {where} (reject beyond {limits.reject_distance} m)')
    if off > limits.clamp_tolerance:
        where = 'outside the workspace' if (x, y) != (px, py) else 'out of reach'
        return FootCheck(TargetStatus.CLAMPED, reached, (0.0, 0.0, 0.0),
                         f'{off:.3g} m {where}: clamped')
    exact = ik if (x, y) == (px, py) else None     # the IK ran at the target itself
    return FootCheck(TargetStatus.ACCEPTED, pos, vel, ik=exact)


def slew(previous: Sequence[float], goal: Sequence[float],
         max_step: Sequence[float]) -> tuple[tuple[float, ...], bool]:
    """
    Move ``previous`` towards ``goal`` by at most ``max_step`` per element.

    Return the new values and whether any element was limited.  A non-finite goal element
    keeps its previous value (and counts as limited).
    """
    out = []
    limited = False
    for p, g, step in zip(previous, goal, max_step, strict=True):
        if not math.isfinite(g):
            out.append(p)
            limited = True
            continue
        d = g - p
        if abs(d) > step:
            out.append(p + math.copysign(step, d))
            limited = True
        else:
            out.append(g)
    return tuple(out), limited


def track(ref: Sequence[float], rate: Sequence[float], goal: Sequence[float],
          goal_rate: Sequence[float], max_speed: Sequence[float], max_accel: Sequence[float],
          dt: float) -> tuple[tuple[float, ...], tuple[float, ...], bool]:
    """
    Advance references ``ref`` (moving at ``rate``) one step ``dt`` towards ``goal``.

    A speed- and acceleration-limited tracker: the wanted rate is the goal's own rate plus
    the rate that still stops at the goal under ``max_accel`` (``sqrt(2 a |e|)``, at most
    ``|e| / dt``), clamped to ``max_speed``; the rate then changes by at most
    ``max_accel * dt``.  A goal reached within the step is taken as it is, with its own
    rate (the catch-up term ``e / dt`` is never a velocity reference).  Return the new
    references, their rates and whether a limit acted.
    A non-finite goal element holds its reference (rate zero, limited).
    The arithmetic is :func:`track_joints` (one definition), on copies of ``ref`` and ``rate``.
    """
    n = len(ref)
    if not len(rate) == len(goal) == len(goal_rate) == len(max_speed) == len(max_accel) == n:
        raise ValueError('track: ref, rate, goal, goal_rate, max_speed and max_accel must have '
                         'the same length')
    refs, rates = list(ref), list(rate)
    limited = track_joints(refs, rates, goal, goal_rate, max_speed, max_accel, dt, range(n))
    return tuple(refs), tuple(rates), limited


def track_joints(ref: list[float], rate: list[float], goal: Sequence[float],
                 goal_rate: Sequence[float], max_speed: Sequence[float],
                 max_accel: Sequence[float], dt: float, joints: Iterable[int]) -> bool:
    """
    :func:`track`, in place, for the entries ``joints`` of flat per-joint sequences.

    The multi-joint form for a control loop (the bridge's, every leg joint in one call):
    ``ref[j]`` and ``rate[j]`` advance towards ``goal[j]`` (moving at ``goal_rate[j]``) within
    ``max_speed[j]`` / ``max_accel[j]``, for every ``j`` in ``joints``; the other entries are
    not read or written.  Return whether a limit acted on any of them.
    """
    sqrt, copysign = math.sqrt, math.copysign
    limited = False
    for j in joints:
        g, gv = goal[j], goal_rate[j]
        if not (g - g == 0.0 and gv - gv == 0.0):     # isfinite(g) and isfinite(gv), no calls
            rate[j] = 0.0               # hold the reference
            limited = True
            continue
        r, vmax, amax = ref[j], max_speed[j], max_accel[j]
        e = g - r
        ae = abs(e)
        stop = sqrt(2.0 * amax * ae)    # the rate that still stops at the goal
        catch = ae / dt                 # the rate that reaches it within the step
        # min / max spelt out exactly as the builtins pick (max(a, b) = b if b > a else a)
        close = catch if catch < stop else stop
        wanted = gv + copysign(close, e)
        want = -vmax if -vmax > wanted else wanted
        want = vmax if vmax < want else want
        v = rate[j]
        low, high = v - amax * dt, v + amax * dt
        new = low if low > want else want
        new = high if high < new else new
        if -1e-9 <= new - wanted <= 1e-9 and catch <= stop:     # abs(new - wanted) <= 1e-9
            ref[j] = g                  # reached within this step: the goal and its own rate
            own = -vmax if -vmax > gv else gv
            rate[j] = vmax if vmax < own else own
            continue
        limited = True
        ref[j] = r + new * dt
        rate[j] = new
    return limited


def clamp_rates(rates: Sequence[float], limits: Sequence[float]) -> tuple[float, ...]:
    """Clamp every rate to +-its limit (velocity feed-forward within the joint speeds)."""
    out = []
    for r, lim in zip(rates, limits, strict=True):
        if not math.isfinite(r):
            out.append(0.0)
            continue
        r = -lim if -lim > r else r       # min(max(r, -lim), lim), as the builtins pick
        out.append(lim if lim < r else r)
    return tuple(out)


@dataclass(frozen=True)
class SpeedGovernor:
    """
    The joint speed governor's settings (:func:`govern_speed`).

    ``onset`` is the fraction of a joint's speed limit from which it acts, ``gain`` [N m s/rad]
    the slope of the torque ceiling, ``lookahead`` [s] how far ahead the measured speed is
    extrapolated (the age of the feedback plus the cycle the torque is applied for).
    """

    onset: float = 0.4
    gain: float = 5.0
    lookahead: float = 0.0125

    def __post_init__(self) -> None:
        """Validate: onset in (0, 1], finite gain and lookahead >= 0."""
        if not (0.0 < self.onset <= 1.0 and math.isfinite(self.gain) and self.gain >= 0.0
                and math.isfinite(self.lookahead) and self.lookahead >= 0.0):
            raise ValueError(f'bad speed governor settings {self!r}')


def govern_speed(torques: Sequence[float], qd: Sequence[float], qd_before: Sequence[float],
                 max_speed: Sequence[float], governor: SpeedGovernor,
                 dt: float) -> tuple[tuple[float, ...], bool]:
    """
    Bound the torques so that the joints' physical speed stays within ``max_speed``.

    The speed references are bounded by :func:`track`, but a lightly damped joint loop (5 ms,
    feedback one cycle old) overshoots them, and a load (the body dropping on a leg) can
    drive a joint faster than any reference.  Per joint, the measured speed ``qd`` is
    extrapolated ``lookahead`` ahead with its change since the last cycle (``qd_before``,
    ``dt`` ago): ``w = qd + lookahead * (qd - qd_before) / dt`` while it speeds up (the
    speed itself while it slows down: the extrapolation only makes the governor act
    earlier).  From ``|w| > onset * max_speed`` on, the torque in the direction of ``w`` is
    at most ``gain * (max_speed - |w|)``, and at most zero once ``|w|`` reaches the limit: it
    drives less and less, then not at all; beyond the limit in the *measured* speed it brakes
    with ``gain * (max_speed - |qd|)`` (a brake on the extrapolation would be a gain on a
    noisy acceleration: it rang in the HIL).  A torque that already brakes harder is kept.
    Return the torques and whether the governor cut any.
    """
    out = list(torques)
    cut = govern_joints(out, qd, qd_before, max_speed, governor, dt, range(len(out)))
    return tuple(out), cut


def govern_joints(torques: list[float], qd: Sequence[float], qd_before: Sequence[float],
                  max_speed: Sequence[float], governor: SpeedGovernor, dt: float,
                  joints: Iterable[int]) -> bool:
    """
    :func:`govern_speed` in place on the entries ``joints`` of flat per-joint lists.

    The control loops' form (no per-cycle lists); return whether the governor cut any.
    """
    cut = False
    k = governor.lookahead / dt
    onset, gain = governor.onset, governor.gain
    for j in joints:
        v = qd[j]
        vmax = max_speed[j]
        ahead = k * (v - qd_before[j])
        w = v + ahead if ahead * v > 0.0 else v     # never later than on the speed itself
        aw = abs(w)
        if aw <= onset * vmax:
            continue
        ceiling = gain * (vmax - aw)
        if ceiling < 0.0:
            speed = abs(v)
            ceiling = gain * (vmax - speed) if speed > vmax else 0.0
        tau = torques[j]
        if w > 0.0 and tau > ceiling:
            torques[j] = ceiling
            cut = True
        elif w < 0.0 and tau < -ceiling:
            torques[j] = -ceiling
            cut = True
    return cut
