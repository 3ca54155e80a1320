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
Momentary leg trajectory, its workspace piece and the target landing point (Sec. 2.2).

Under a command (v, omega) a ground-fixed foot moves in the body frame along a circle about
the turning centre O = (0, v / omega) on the wheel-axle line, or along a line (omega = 0).
The piece of that path inside the leg's annular-sector workspace that holds the foot runs from
the entry point Q (upstream) to the exit point R (the movable limit); ``l`` is the path length
Q -> P (the foot) and ``l_max`` the length Q -> R (Fig. 5).

Implements:

- Eq. 1: the foot's path speed ``l_dot`` = |v| (straight) or rho * |omega| (turning).
- Eq. 2: the time to the movable limit ``t_m = (l_max - l) / l_dot`` (infinite at rest).
- x(l): the point of the momentary trajectory at path length ``l`` from Q (used by Eq. 3).
- The landing-point rule: the target landing point x_d lies on the workspace border, at the
  entry point of the trajectory that passes the workspace centre (mid radius, mid angle).

Only the command's direction shapes the path (scaling (v, omega) keeps O), so trajectories are
computed once per direction and reused while the restriction of Sec. 2.3 changes the speed.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from dataclasses import dataclass
from functools import lru_cache
import math
from typing import NamedTuple

from chariot_model.geometry import Workspace

TWO_PI = 2.0 * math.pi
_LINE_SPAN = 20.0     # [m] half-length of the straight path searched for workspace borders
_EPS_PARAM = 1e-9     # crossings closer than this to the foot count as the foot itself
MAX_TURN_RADIUS = 1e4  # [m] a turning centre farther than this is taken as a straight line


@dataclass(frozen=True)
class Direction:
    """
    Direction of the momentary motion: a nonzero command (v, omega) up to a positive scale.

    ``ldot(x, y)`` of Eq. 1 is evaluated for the full command; a restricted command k * (v,
    omega) moves every foot at k times that speed along the same path.
    """

    v: float       # [m/s]
    omega: float   # [rad/s]

    def __post_init__(self) -> None:
        """Reject the zero command, which has no direction."""
        if not (math.isfinite(self.v) and math.isfinite(self.omega)):
            raise ValueError(f'direction needs a finite command, got ({self.v}, {self.omega})')
        if self.v == 0.0 and self.omega == 0.0:
            raise ValueError('the zero command has no direction')

    @classmethod
    def of(cls, v: float, omega: float) -> Direction:
        """Normalised direction of the nonzero command (v, omega); a huge radius is a line."""
        return cls(*direction_components(v, omega))

    @property
    def turning(self) -> bool:
        """Whether the path is a circle (omega != 0) rather than a line."""
        return self.omega != 0.0

    @property
    def centre_y(self) -> float:
        """Return y [m] of the turning centre O = (0, v / omega) (Fig. 5); turning only."""
        return self.v / self.omega


def direction_components(v: float, omega: float) -> tuple[float, float]:
    """(v, omega) of :meth:`Direction.of` without building it (the gait compares these)."""
    if abs(omega) * MAX_TURN_RADIUS < abs(v):
        omega = 0.0
    norm = math.hypot(v, omega)
    return v / norm, omega / norm


class Trajectory(NamedTuple):
    """
    The momentary leg trajectory through one foot point and its workspace piece.

    Path parameter ``u``: arc angle [rad] (circle) or distance [m] (line) downstream of the
    foot point P, so P is at u = 0, Q at ``u_q`` <= 0 and R at ``u_r`` >= 0.  Build it with
    :func:`make_trajectory`, which derives the path lengths of Fig. 5.
    """

    px: float            # [m] the point the trajectory was computed for
    py: float            # [m]
    turning: bool
    ox: float            # [m] turning centre (circle)
    oy: float            # [m]
    rho: float           # [m] distance O -> P (Eq. 1); 0 for a line
    alpha0: float        # [rad] angle of P about O (circle)
    sense: float         # +1 / -1: sense of rotation about O, or of travel along x (line)
    speed: float         # [m/s] l_dot of Eq. 1 at the full command
    u_q: float
    u_r: float
    scale: float         # [m] path length per unit of u
    l: float             # [m] path length Q -> P (Fig. 5)  # noqa: E741
    l_max: float         # [m] path length Q -> R, the momentary full stroke

    @property
    def inside(self) -> bool:
        """Whether P lies on a nonempty workspace piece."""
        return self.l_max > 0.0

    def point_at(self, length: float) -> tuple[float, float]:
        """x(l): the point at path length ``length`` [m] from Q, extended past R if needed."""
        u = self.u_q + length / self.scale if self.scale > 0.0 else 0.0
        if self.turning:
            a = self.alpha0 + self.sense * u
            return (self.ox + self.rho * math.cos(a), self.oy + self.rho * math.sin(a))
        return (self.px + self.sense * u, self.py)

    def time_to_limit(self, travelled: float, speed_scale: float) -> float:
        """Eq. 2: t_m = (l_max - l) / l_dot after ``travelled`` [m] at ``speed_scale`` * speed."""
        remaining = self.l_max - self.l - travelled
        if remaining <= 0.0:
            return 0.0           # at (or past) the limit: no time left at any speed
        ldot = self.speed * speed_scale
        if ldot <= 0.0:
            return math.inf
        return remaining / ldot


def make_trajectory(px: float, py: float, turning: bool, ox: float, oy: float, rho: float,
                    alpha0: float, sense: float, speed: float, u_q: float,
                    u_r: float) -> Trajectory:
    """Build a :class:`Trajectory`, deriving l and l_max (Fig. 5) from the parameters."""
    scale = rho if turning else 1.0
    return Trajectory(px, py, turning, ox, oy, rho, alpha0, sense, speed, u_q, u_r, scale,
                      -u_q * scale, (u_r - u_q) * scale)


def path_speed(direction: Direction, x: float, y: float) -> float:
    """Eq. 1: l_dot [m/s] of a ground-fixed foot at (x, y) under the full command."""
    if direction.turning:
        return math.hypot(x, y - direction.centre_y) * abs(direction.omega)
    return abs(direction.v)


class Border(NamedTuple):
    """Constants of one workspace's border, computed once (the values its methods compute)."""

    base_x: float        # the first nine fields: the constants of Workspace.contains
    base_y: float
    r_lo: float          # r_min - tol of Workspace.contains
    r_hi: float          # r_max + tol
    zero_angle: float
    turn: float
    mid: float           # sector middle of Workspace.angle_of
    a_min: float
    a_max: float
    r_min: float
    r_max: float
    lines: tuple[tuple[float, float], ...]   # unit vectors of the a_min and a_max border lines
    centre: tuple[float, float]               # Workspace.centre
    radii: tuple[tuple[float, float], ...]    # (r, r * r) of the r_min and r_max border arcs
    # (x, y) coefficients of r sin(a - a_min) and r sin(a_max - a) for a point (dx, dy) from
    # the base at workspace angle a (see _SURE_IN): a quick angle test before the exact one
    past_min: tuple[float, float]
    before_max: tuple[float, float]


# The quick angle test.  For a point at radius r >= 1e-9 from the base, Workspace.contains
# accepts workspace angles a in [a_min - slack, a_max + slack], slack = tol / r, and
# r |sin(a - a_min)| <= r slack = tol there if a < a_min (likewise past a_max); the sector is
# narrower than 180 deg.  So s1 = r sin(a - a_min) and s2 = r sin(a_max - a) both above
# _SURE_IN mean inside, either below -_SURE_OUT means outside, with margins far above the
# rounding of s1, s2 (~1e-16 m); only points within _SURE_OUT of a border line take the exact
# atan2 test.  The answer is exactly that of Workspace.contains (test_gait_golden).
_SURE_IN = 1e-9       # [m]
_SURE_OUT = 1e-5      # [m], ten times tol
_MINUS_TWO_PI = -TWO_PI
_new_trajectory = tuple.__new__   # builds a Trajectory from its 14 fields, without a frame
_U_HIGH = TWO_PI - _EPS_PARAM
_CONTAINS_TOL = 1e-6   # [m] the default ``tol`` of Workspace.contains
_PI = math.pi
_acos, _atan2, _cos, _hypot = math.acos, math.atan2, math.cos, math.hypot
_sin, _sqrt = math.sin, math.sqrt


@lru_cache(maxsize=256)
def workspace_border(ws: Workspace) -> Border:
    """Return the border constants of ``ws`` (cached: hold them to skip the cache's hash)."""
    lines = []
    for a in (ws.a_min, ws.a_max):
        phi = ws.zero_angle + ws.turn * a
        lines.append((math.cos(phi), math.sin(phi)))
    return Border(ws.base_x, ws.base_y, ws.r_min - _CONTAINS_TOL, ws.r_max + _CONTAINS_TOL,
                  ws.zero_angle, ws.turn, 0.5 * (ws.a_min + ws.a_max), ws.a_min, ws.a_max,
                  ws.r_min, ws.r_max, tuple(lines), ws.centre,
                  tuple((r, r * r) for r in (ws.r_min, ws.r_max)),
                  (-ws.turn * lines[0][1], ws.turn * lines[0][0]),
                  (ws.turn * lines[1][1], -ws.turn * lines[1][0]))


def _inside(b: Border, x: float, y: float) -> bool:
    """Return Workspace.contains(x, y) with its default tolerance, from the border constants."""
    dx, dy = x - b.base_x, y - b.base_y
    r = math.hypot(dx, dy)
    if r < b.r_lo or r > b.r_hi:
        return False
    (px, py), (qx, qy) = b.past_min, b.before_max
    s1, s2 = px * dx + py * dy, qx * dx + qy * dy
    if s1 > _SURE_IN and s2 > _SURE_IN:
        return True
    if s1 < -_SURE_OUT or s2 < -_SURE_OUT:
        return False
    mid = b.mid
    rel = (math.atan2(dy, dx) - b.zero_angle) * b.turn - mid
    a = ((rel + _PI) % TWO_PI - _PI) + mid
    slack = _CONTAINS_TOL / max(r, 1e-9)
    return b.a_min - slack <= a <= b.a_max + slack


def _line_crossings(b: Border, px: float, py: float, dx: float) -> list[float]:
    """Distances along x = px + dx * s, y = py where the line meets the border lines."""
    params: list[float] = []
    wx, wy = px - b.base_x, py - b.base_y
    half_b = wx * dx
    for r in (b.r_min, b.r_max):
        disc = half_b * half_b - (wx * wx + wy * wy - r * r)
        if disc > 0.0:
            root = math.sqrt(disc)
            params.append(-half_b + root)
            params.append(-half_b - root)
    for ux, uy in b.lines:
        denom = dx * uy        # cross(d, u) with d = (dx, 0)
        if denom != 0.0:
            params.append((-wx * uy + wy * ux) / denom)   # cross(B - P, u) / cross(d, u)
    return params


def _line_end(b: Border, x: float, y: float, sense: float, breaks: list[float]) -> float:
    """Follow the line from s = 0 across ``breaks`` while it stays inside; return the end."""
    prev = 0.0
    for s in breaks:
        if not _inside(b, x + sense * (0.5 * (prev + s)), y):
            break
        prev = s
    return prev


def _circle_piece(b: Border, oy: float, sense: float, x: float,
                  y: float) -> tuple[float, float, float, float] | None:
    """
    Return rho, alpha0, u_q, u_r of the circle about O = (0, oy) through (x, y) (None: at O).

    The crossings of the circle (O, rho) with the workspace's border lines, downstream of
    alpha0, are u = (sense * (angle about O - alpha0)) mod 2 pi, sorted, inside (EPS, 2 pi -
    EPS) and each walked once; the piece is followed from u = 0 across them, forward and then
    (unless the whole circle is inside) backward, while the middle of each arc stays inside.  One
    function with the loops over the two radii and the two lines unrolled and both walks
    inline (the same test in each): it runs several times per gait cycle.  Each walk tests
    the line sides before the radius; either failing ends it, so the order does not change
    the answer (``test_gait_golden`` pins it against ``test/reference_trajectory.py``).
    """
    rho = _hypot(x, y - oy)              # O = (0, oy): x - 0.0 is x
    if rho <= 1e-12:
        return None
    atan2 = _atan2
    alpha0 = atan2(y - oy, x)
    (base_x, base_y, r_lo, r_hi, zero, turn, mid, a_min, a_max, _, _, ((ux0, uy0), (ux1, uy1)),
     _, ((r0, r0_sq), (r1, r1_sq)), (px, py), (qx, qy)) = b
    turns: list[float] = []
    push = turns.append
    bx, by = base_x, base_y - oy         # B - O
    d = _hypot(bx, by)
    if d > 0.0:
        beta = atan2(by, bx)
        rho2, d2, two_d_rho = rho * rho, d * d, 2 * d * rho
        if abs(rho - r0) < d < rho + r0:     # the r_min arc
            c = (rho2 - r0_sq + d2) / two_d_rho
            c = c if c < 1.0 else 1.0                # max(-1, min(1, c)), nan -> 1
            gamma = _acos(c if c > -1.0 else -1.0)
            push((sense * ((beta + gamma) - alpha0)) % TWO_PI)
            push((sense * ((beta - gamma) - alpha0)) % TWO_PI)
        if abs(rho - r1) < d < rho + r1:     # the r_max arc
            c = (rho2 - r1_sq + d2) / two_d_rho
            c = c if c < 1.0 else 1.0
            gamma = _acos(c if c > -1.0 else -1.0)
            push((sense * ((beta + gamma) - alpha0)) % TWO_PI)
            push((sense * ((beta - gamma) - alpha0)) % TWO_PI)
    far = bx * bx + by * by - rho * rho
    half_b = bx * ux0 + by * uy0             # the a_min line
    disc = half_b * half_b - far
    if disc > 0.0:
        root = _sqrt(disc)
        t = -half_b + root
        push((sense * (atan2(by + t * uy0, bx + t * ux0) - alpha0)) % TWO_PI)
        t = -half_b - root
        push((sense * (atan2(by + t * uy0, bx + t * ux0) - alpha0)) % TWO_PI)
    half_b = bx * ux1 + by * uy1             # the a_max line
    disc = half_b * half_b - far
    if disc > 0.0:
        root = _sqrt(disc)
        t = -half_b + root
        push((sense * (atan2(by + t * uy1, bx + t * ux1) - alpha0)) % TWO_PI)
        t = -half_b - root
        push((sense * (atan2(by + t * uy1, bx + t * ux1) - alpha0)) % TWO_PI)
    # sorted, inside (EPS, 2 pi - EPS): the sort leaves those outside at the ends.  Unique
    # as well (the reference walks a set): each walk skips a crossing equal to the one before
    # it, which costs less than building the set
    turns.sort()
    cross = turns[bisect_right(turns, _EPS_PARAM):bisect_left(turns, _U_HIGH)]
    cos, sin, hypot = _cos, _sin, _hypot
    sure_in, sure_out = _SURE_IN, -_SURE_OUT
    cross.append(TWO_PI)                 # forward: the crossings, then 2 pi
    prev = 0.0
    for u in cross:
        if u == prev:                    # a repeated crossing (prev is the one before it)
            continue
        a = alpha0 + sense * (0.5 * (prev + u))
        dx = rho * cos(a) - base_x           # Workspace.contains at the arc's middle, inline
        dy = oy + rho * sin(a) - base_y
        s1 = px * dx + py * dy               # the quick angle test
        s2 = qx * dx + qy * dy
        if s1 < sure_out or s2 < sure_out:
            break
        r = hypot(dx, dy)
        if r < r_lo or r > r_hi:
            break
        if s1 <= sure_in or s2 <= sure_in:
            w = (((atan2(dy, dx) - zero) * turn - mid + _PI) % TWO_PI - _PI) + mid
            slack = _CONTAINS_TOL / (1e-9 if r < 1e-9 else r)     # max(r, 1e-9)
            if not a_min - slack <= w <= a_max + slack:
                break
        prev = u
    u_r = prev
    if u_r >= TWO_PI:                    # the whole circle is inside
        return rho, alpha0, 0.0, u_r
    cross[-1] = 0.0                      # backward: -2 pi + u of the crossings, then -2 pi
    cross.reverse()
    cross.append(cross.pop(0))
    prev, last = 0.0, TWO_PI             # last: the crossing before (2 pi: none is)
    for c in cross:
        if c == last:                    # repeated: compared before the shift, as the set
            continue
        last = c
        u = _MINUS_TWO_PI + c
        a = alpha0 + sense * (0.5 * (prev + u))
        dx = rho * cos(a) - base_x
        dy = oy + rho * sin(a) - base_y
        s1 = px * dx + py * dy
        s2 = qx * dx + qy * dy
        if s1 < sure_out or s2 < sure_out:
            break
        r = hypot(dx, dy)
        if r < r_lo or r > r_hi:
            break
        if s1 <= sure_in or s2 <= sure_in:
            w = (((atan2(dy, dx) - zero) * turn - mid + _PI) % TWO_PI - _PI) + mid
            slack = _CONTAINS_TOL / (1e-9 if r < 1e-9 else r)
            if not a_min - slack <= w <= a_max + slack:
                break
        prev = u
    return rho, alpha0, prev, u_r


def momentary_trajectory(ws: Workspace, direction: Direction,
                         x: float, y: float) -> Trajectory:
    """
    Compute the momentary leg trajectory through (x, y) and its piece Q..R (Fig. 5).

    A point outside the workspace gets an empty piece (l = l_max = 0, so t_m = 0).
    """
    return border_trajectory(workspace_border(ws), direction.v, direction.omega, x, y)


def border_trajectory(b: Border, v: float, omega: float, x: float, y: float) -> Trajectory:
    """:func:`momentary_trajectory` from the border of :func:`workspace_border` and (v, omega)."""
    if omega != 0.0:
        oy = v / omega
        sense = -1.0 if omega > 0.0 else 1.0             # ground turns against the body
        piece = _circle_piece(b, oy, sense, x, y)
        if piece is None:
            return make_trajectory(x, y, True, 0.0, oy, 0.0, 0.0, sense, 0.0, 0.0, 0.0)
        rho, alpha0, u_q, u_r = piece
        return _new_trajectory(Trajectory, (x, y, True, 0.0, oy, rho, alpha0, sense,
                                            rho * abs(omega), u_q, u_r, rho, -u_q * rho,
                                            (u_r - u_q) * rho))         # speed: Eq. 1
    speed = abs(v)
    sense = -1.0 if v > 0.0 else 1.0                      # ground runs against the body
    params = sorted(_line_crossings(b, x, y, sense))
    forward = [s for s in params if _EPS_PARAM < s < _LINE_SPAN]
    forward.append(_LINE_SPAN)
    backward = [s for s in reversed(params) if -_LINE_SPAN < s < -_EPS_PARAM]
    backward.append(-_LINE_SPAN)
    u_r = _line_end(b, x, y, sense, forward)
    u_q = _line_end(b, x, y, sense, backward)
    return _new_trajectory(Trajectory, (x, y, False, 0.0, 0.0, 0.0, 0.0, sense, speed, u_q, u_r,
                                        1.0, -u_q * 1.0, (u_r - u_q) * 1.0))


def landing_point(ws: Workspace, direction: Direction) -> tuple[float, float]:
    """
    Target landing point x_d: the border point whose trajectory passes the workspace centre.

    Implements the landing-point rule of Sec. 2.2: a foot landing at x_d and then supporting
    under the same command passes the centre (mid radius, mid angle) of its workspace.
    """
    return border_landing(workspace_border(ws), direction.v, direction.omega)


def border_landing(b: Border, v: float, omega: float) -> tuple[float, float]:
    """:func:`landing_point` from the border of :func:`workspace_border` and (v, omega)."""
    cx, cy = b.centre
    if omega != 0.0:           # Trajectory.point_at(0.0) of the circle, without building it
        oy = v / omega
        sense = -1.0 if omega > 0.0 else 1.0
        piece = _circle_piece(b, oy, sense, cx, cy)
        if piece is not None:
            rho, alpha0, u_q, _ = piece
            a = alpha0 + sense * (u_q + 0.0 / rho)
            return (0.0 + rho * math.cos(a), oy + rho * math.sin(a))
    return border_trajectory(b, v, omega, cx, cy).point_at(0.0)
