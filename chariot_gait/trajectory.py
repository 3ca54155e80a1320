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

from dataclasses import dataclass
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
        if abs(omega) * MAX_TURN_RADIUS < abs(v):
            omega = 0.0
        norm = math.hypot(v, omega)
        return cls(v / norm, omega / norm)

    @property
    def turning(self) -> bool:
        """Whether the path is a circle (omega != 0) rather than a line."""
        return self.omega != 0.0

    @property
    def centre_y(self) -> float:
        """Return y [m] of the turning centre O = (0, v / omega) (Fig. 5); turning only."""
        return self.v / self.omega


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


def _circle_crossings(ws: Workspace, ox: float, oy: float, rho: float) -> list[float]:
    """Angles about O where the circle (O, rho) meets the workspace's border lines."""
    angles: list[float] = []
    bx, by = ws.base_x - ox, ws.base_y - oy
    d = math.hypot(bx, by)
    beta = math.atan2(by, bx)
    for r in (ws.r_min, ws.r_max):
        if d > 0.0 and abs(rho - r) < d < rho + r:
            gamma = math.acos(max(-1.0, min(1.0, (rho * rho - r * r + d * d) / (2 * d * rho))))
            angles.extend((beta + gamma, beta - gamma))
    for a in (ws.a_min, ws.a_max):
        phi = ws.zero_angle + ws.turn * a
        ux, uy = math.cos(phi), math.sin(phi)
        half_b = bx * ux + by * uy
        disc = half_b * half_b - (bx * bx + by * by - rho * rho)
        if disc > 0.0:
            root = math.sqrt(disc)
            for t in (-half_b + root, -half_b - root):
                angles.append(math.atan2(by + t * uy, bx + t * ux))
    return angles


def _line_crossings(ws: Workspace, px: float, py: float, dx: float) -> list[float]:
    """Distances along x = px + dx * s, y = py where the line meets the border lines."""
    params: list[float] = []
    wx, wy = px - ws.base_x, py - ws.base_y
    for r in (ws.r_min, ws.r_max):
        half_b = wx * dx
        disc = half_b * half_b - (wx * wx + wy * wy - r * r)
        if disc > 0.0:
            root = math.sqrt(disc)
            params.extend((-half_b + root, -half_b - root))
    for a in (ws.a_min, ws.a_max):
        phi = ws.zero_angle + ws.turn * a
        ux, uy = math.cos(phi), math.sin(phi)
        denom = dx * uy        # cross(d, u) with d = (dx, 0)
        if denom != 0.0:
            params.append((-wx * uy + wy * ux) / denom)   # cross(B - P, u) / cross(d, u)
    return params


def _walk(breaks: list[float], inside_at) -> float:  # type: ignore[no-untyped-def]
    """Follow the path from u = 0 across ``breaks`` while it stays inside; return the end."""
    prev = 0.0
    for u in breaks:
        if not inside_at(0.5 * (prev + u)):
            break
        prev = u
    return prev


def momentary_trajectory(ws: Workspace, direction: Direction,
                         x: float, y: float) -> Trajectory:
    """
    Compute the momentary leg trajectory through (x, y) and its piece Q..R (Fig. 5).

    A point outside the workspace gets an empty piece (l = l_max = 0, so t_m = 0).
    """
    speed = path_speed(direction, x, y)
    if direction.turning:
        ox, oy = 0.0, direction.centre_y
        rho = math.hypot(x - ox, y - oy)
        sense = -1.0 if direction.omega > 0.0 else 1.0   # ground turns against the body
        if rho <= 1e-12:
            return make_trajectory(x, y, True, ox, oy, 0.0, 0.0, sense, 0.0, 0.0, 0.0)
        alpha0 = math.atan2(y - oy, x - ox)
        cross = sorted({(sense * (a - alpha0)) % TWO_PI
                        for a in _circle_crossings(ws, ox, oy, rho)})
        cross = [u for u in cross if _EPS_PARAM < u < TWO_PI - _EPS_PARAM]

        def inside_at(u: float) -> bool:
            a = alpha0 + sense * u
            return ws.contains(ox + rho * math.cos(a), oy + rho * math.sin(a))

        forward = cross + [TWO_PI]
        backward = [u - TWO_PI for u in reversed(cross)] + [-TWO_PI]
        u_r = _walk(forward, inside_at)
        u_q = 0.0 if u_r >= TWO_PI else _walk(backward, inside_at)
        return make_trajectory(x, y, True, ox, oy, rho, alpha0, sense, speed, u_q, u_r)
    sense = -1.0 if direction.v > 0.0 else 1.0            # ground runs against the body
    params = sorted(_line_crossings(ws, x, y, sense))

    def inside_line(s: float) -> bool:
        return ws.contains(x + sense * s, y)

    forward = [s for s in params if _EPS_PARAM < s < _LINE_SPAN] + [_LINE_SPAN]
    backward = [s for s in reversed(params) if -_LINE_SPAN < s < -_EPS_PARAM] + [-_LINE_SPAN]
    u_r = _walk(forward, inside_line)
    u_q = _walk(backward, inside_line)
    return make_trajectory(x, y, False, 0.0, 0.0, 0.0, 0.0, sense, speed, u_q, u_r)


def landing_point(ws: Workspace, direction: Direction) -> tuple[float, float]:
    """
    Target landing point x_d: the border point whose trajectory passes the workspace centre.

    Implements the landing-point rule of Sec. 2.2: a foot landing at x_d and then supporting
    under the same command passes the centre (mid radius, mid angle) of its workspace.
    """
    cx, cy = ws.centre
    return momentary_trajectory(ws, direction, cx, cy).point_at(0.0)
