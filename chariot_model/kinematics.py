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
Leg kinematics of Chariot 3: forward and inverse kinematics, Jacobian (ROS-free).

One implementation shared by the simulation (:mod:`chariot_sim.physics`) and the future
hardware bridge.  Frames and conventions (REP 103, ``base_link``: x forward, y left, z up,
origin at the wheel-axle midpoint):

- joint 1, ``<leg>_yaw``: about the vertical axis through the leg base
  ``(base_x, base_y, base_z)``.  ``q_yaw = 0`` points the leg laterally outward (+y for left
  legs, -y for right legs); positive is counter-clockwise seen from above.
- then a horizontal link of ``l0`` (0.08 m) to joint 2, ``<leg>_hip``, then ``l1`` (0.30 m)
  to joint 3, ``<leg>_knee``, then ``l2`` (0.38 m) to the foot point.  Both pitch joints turn
  about the horizontal axis perpendicular to the leg plane (``z x outward``): a positive hip
  angle pitches the thigh down from the horizontal, the knee angle is the shank's angle
  relative to the thigh, positive downward.
- knee-bend convention: **knee up** (the spider posture), ``0 < q_knee < pi``: the knee lies
  above the hip-foot line.  IK always returns this branch.

With ``u`` the horizontal reach from the yaw axis and ``w`` the height from the hip:
``u = l0 + l1 cos(q_hip) + l2 cos(q_hip + q_knee)``,
``w = -(l1 sin(q_hip) + l2 sin(q_hip + q_knee))``.

:func:`LegKinematics.inverse` never raises and never returns NaN: a target out of reach (or
not finite) is clamped to the nearest reachable point (a NaN target gives the neutral pose) and
the result says so (``reachable = False``, ``target`` = the clamped point).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import math
from typing import NamedTuple

import numpy as np

from chariot_model.geometry import LegGeometry, RobotGeometry

JOINT_SUFFIXES = ('yaw', 'hip', 'knee')
# Keep the planar 2-link away from its singular (fully stretched / folded) poses.
REACH_MARGIN = 1e-4    # [m]
# Horizontal reach below which the yaw angle is undefined (foot on the yaw axis).
MIN_HORIZONTAL = 1e-3  # [m]
# Knee angles kept strictly inside (0, pi) so the knee-up branch is unique.
KNEE_MIN = 1e-3        # [rad]
# the functions and constants of the control loops' IK and Jacobian, bound once
_isfinite, _hypot, _atan2, _acos = math.isfinite, math.hypot, math.atan2, math.acos
_cos, _sin, _PI, _TWO_PI = math.cos, math.sin, math.pi, 2.0 * math.pi
_new_tuple = tuple.__new__


class IKResult(NamedTuple):
    """
    Joint angles for a foot target, and whether the target itself was reachable.

    An immutable named tuple rather than a dataclass: the control loops build one per leg and
    cycle, and a tuple is several times cheaper to make.
    """

    q: tuple[float, float, float]          # [rad] yaw, hip, knee
    reachable: bool                        # False: ``target`` was clamped (or not finite)
    target: tuple[float, float, float]     # [m] the foot point the angles reach (base_link)


@dataclass(frozen=True)
class LegKinematics:
    """Kinematics of one 3-joint leg (yaw, pitch, pitch) in ``base_link``."""

    name: str
    base: tuple[float, float, float]        # [m] yaw-axis point (hip height)
    links: tuple[float, float, float]       # [m] l0 (yaw link), l1 (thigh), l2 (shank)
    zero_angle: float                       # [rad] body direction of q_yaw = 0 (outward)
    yaw_limits: tuple[float, float]         # [rad] joint range of q_yaw
    hip_limits: tuple[float, float] = (-math.pi / 2.0, math.pi / 2.0)   # [rad]
    knee_limits: tuple[float, float] = (KNEE_MIN, math.pi - KNEE_MIN)   # [rad]
    # constants of :meth:`inverse`, derived from the fields above once (see __post_init__)
    _ik: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Precompute the constants of :meth:`inverse` (same values, computed once)."""
        l0, l1, l2 = self.links
        object.__setattr__(self, '_ik', (
            l0, l1, l2, l1 * l1, l2 * l2, 2.0 * l1 * l2,
            abs(l1 - l2) + REACH_MARGIN, l1 + l2 - REACH_MARGIN,
            self.base[0], self.base[1], self.base[2], self.zero_angle,
            self.yaw_limits[0], self.yaw_limits[1],
            0.5 * (self.yaw_limits[0] + self.yaw_limits[1]),
            self.hip_limits[0], self.hip_limits[1], self.knee_limits[0], self.knee_limits[1]))

    @classmethod
    def from_geometry(cls, leg: LegGeometry, links: tuple[float, float, float],
                      yaw_margin: float = math.radians(15.0)) -> LegKinematics:
        """
        Build the kinematics of ``leg``.

        The yaw range covers the leg's workspace sector with ``yaw_margin`` [rad] to spare.
        """
        ws = leg.workspace
        zero = ws.zero_angle
        ends = (ws.turn * ws.a_min, ws.turn * ws.a_max)
        return cls(name=leg.name, base=(leg.base_x, leg.base_y, leg.base_z),
                   links=(float(links[0]), float(links[1]), float(links[2])),
                   zero_angle=zero,
                   yaw_limits=(min(ends) - yaw_margin, max(ends) + yaw_margin))

    @property
    def joint_names(self) -> tuple[str, str, str]:
        """Joint names ``<leg>_yaw``, ``<leg>_hip``, ``<leg>_knee``."""
        return (f'{self.name}_yaw', f'{self.name}_hip', f'{self.name}_knee')

    @property
    def limits(self) -> tuple[tuple[float, float], ...]:
        """Joint ranges [rad] of yaw, hip and knee."""
        return (self.yaw_limits, self.hip_limits, self.knee_limits)

    def forward(self, q: Sequence[float]) -> tuple[float, float, float]:
        """Foot point [m] in base_link for joint angles ``q`` (yaw, hip, knee) [rad]."""
        l0, l1, l2 = self.links
        phi = self.zero_angle + q[0]
        a12 = q[1] + q[2]
        u = l0 + l1 * math.cos(q[1]) + l2 * math.cos(a12)
        w = -(l1 * math.sin(q[1]) + l2 * math.sin(a12))
        return (self.base[0] + u * math.cos(phi), self.base[1] + u * math.sin(phi),
                self.base[2] + w)

    def jacobian(self, q: Sequence[float]) -> np.ndarray:
        """Return d(foot)/d(q), a 3x3 array (rows x, y, z; columns yaw, hip, knee)."""
        l0, l1, l2 = self.links
        phi = self.zero_angle + q[0]
        c, s = math.cos(phi), math.sin(phi)
        a12 = q[1] + q[2]
        u = l0 + l1 * math.cos(q[1]) + l2 * math.cos(a12)
        du1 = -l1 * math.sin(q[1]) - l2 * math.sin(a12)
        du2 = -l2 * math.sin(a12)
        dw1 = -l1 * math.cos(q[1]) - l2 * math.cos(a12)
        dw2 = -l2 * math.cos(a12)
        return np.array([[-u * s, du1 * c, du2 * c],
                         [u * c, du1 * s, du2 * s],
                         [0.0, dw1, dw2]])

    def neutral(self) -> tuple[float, float, float]:
        """Return a safe pose (mid yaw, thigh horizontal, knee at 90 deg) for NaN targets."""
        return (0.5 * (self.yaw_limits[0] + self.yaw_limits[1]), 0.0, 0.5 * math.pi)

    def inverse(self, x: float, y: float, z: float) -> IKResult:
        """Joint angles (knee up) reaching the foot target (x, y, z) [m], clamped if needed."""
        if not (_isfinite(x) and _isfinite(y) and _isfinite(z)):
            neutral = self.neutral()
            return IKResult(q=neutral, reachable=False, target=self.forward(neutral))
        (l0, l1, l2, l1_sq, l2_sq, two_l1_l2, d_min, d_max, bx, by, bz, zero, lo, hi, mid,
         hip_lo, hip_hi, knee_lo, knee_hi) = self._ik
        pi, two_pi = _PI, _TWO_PI
        hypot, atan2 = _hypot, _atan2
        reachable = True
        dx, dy = x - bx, y - by
        r = hypot(dx, dy)
        heading = atan2(dy, dx)
        if r < MIN_HORIZONTAL:           # on the yaw axis: keep the neutral direction
            reachable = r > 0.0 and reachable
            phi = zero + mid if r == 0.0 else heading
        else:
            phi = heading
        q0 = (phi - zero + pi) % two_pi - pi
        if not lo <= q0 <= hi:
            reachable = False
            q0 = lo if (q0 - mid + pi) % two_pi - pi < 0.0 else hi
        phi = zero + q0
        u = r * _cos(phi - heading) - l0 if r > 0.0 else -l0
        s = bz - z                       # depth below the hip, positive down
        d = hypot(u, s)
        if d < d_min or d > d_max:
            reachable = False
            if d < 1e-12:
                u, s, d = d_min, 0.0, d_min
            scale = min(max(d, d_min), d_max) / d
            u, s = u * scale, s * scale
            d = hypot(u, s)
        cos_knee = (d * d - l1_sq - l2_sq) / two_l1_l2
        if not -1.0 <= cos_knee <= 1.0:  # min(1.0, max(-1.0, c)) as the builtins pick (NaN: -1)
            cos_knee = 1.0 if cos_knee > 1.0 else -1.0
        q2 = _acos(cos_knee)
        q1 = atan2(s, u) - atan2(l2 * _sin(q2), l1 + l2 * _cos(q2))
        q1 = (q1 + pi) % two_pi - pi
        if not hip_lo <= q1 <= hip_hi:
            reachable = False
            q1 = min(max(q1, hip_lo), hip_hi)
        if not knee_lo <= q2 <= knee_hi:
            reachable = False
            q2 = min(max(q2, knee_lo), knee_hi)
        result = (q0, q1, q2)
        # IKResult(result, reachable, target), as its __new__ makes it (without the call)
        return _new_tuple(IKResult, (result, reachable,
                                     (x, y, z) if reachable else self.forward(result)))

    def joint_velocities(self, q: Sequence[float],
                         foot_velocity: tuple[float, float, float],
                         damping: float = 1e-4) -> tuple[float, float, float]:
        """
        Joint rates [rad/s] for a foot velocity [m/s] at pose ``q``: the Jacobian's inverse.

        Closed form (the yaw rate from the tangential velocity, the pitch rates from the planar
        2x2 block); damped near the singular poses and never NaN.
        """
        vx, vy, vz = foot_velocity
        if not (_isfinite(vx) and _isfinite(vy) and _isfinite(vz)):
            return (0.0, 0.0, 0.0)
        l0, l1, l2 = self.links
        q0, q1, q2 = q[0], q[1], q[2]
        cos, sin = _cos, _sin
        phi = self.zero_angle + q0
        c, s = cos(phi), sin(phi)
        a12 = q1 + q2
        s1, c1, s12, c12 = sin(q1), cos(q1), sin(a12), cos(a12)
        u = l0 + l1 * c1 + l2 * c12
        v_radial = vx * c + vy * s
        v_tangent = -vx * s + vy * c
        q0d = u * v_tangent / (u * u + damping * damping)
        # [du/dq1 du/dq2; dw/dq1 dw/dq2] (q1d, q2d) = (v_radial, vz)
        a, b = -l1 * s1 - l2 * s12, -l2 * s12
        cc, d = -l1 * c1 - l2 * c12, -l2 * c12
        det = a * d - b * cc
        inv = det / (det * det + damping * damping)
        q1d = (d * v_radial - b * vz) * inv
        q2d = (-cc * v_radial + a * vz) * inv
        return (q0d, q1d, q2d)


def robot_kinematics(robot: RobotGeometry) -> tuple[LegKinematics, ...]:
    """Kinematics of every leg of ``robot``, in configuration order."""
    links = robot.link_lengths
    return tuple(LegKinematics.from_geometry(leg, links) for leg in robot.legs)
