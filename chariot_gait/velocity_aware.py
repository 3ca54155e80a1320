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
The velocity-aware lift and landing rule (setting ``lift_rule: velocity_aware``, ``free_va``).

The paper's landing point x_d (Sec. 2.2) is the entry point of the trajectory through the
workspace centre, whatever the motion.  Sec. 5 names the limit: the speed a group sustains is
set by how long its support leg can carry the body while its partner returns.  Under a
command direction (v, omega) each candidate trajectory c through the workspace has a stroke
l_max(c) (Q -> R), a path speed l_dot(c) of Eq. 1 at the full command and a return chord
|Q(c) R(c)| that the swing must cover.  A leg that lands at Q(c) supports for
l_max(c) / (k l_dot(c)) at command scale k, and its partner's steady swing takes
T_sw(c) = T_up + |Q(c) R(c)| / v_r + T_down + T_cr (Eqs. 3, 8; (B-1) for the blended swing).
Eq. 9 in steady state (each leg supports for the whole of its partner's swing) allows

    k(c) = l_max(c) / (l_dot(c) * T_sw(c))                                    (VA-1)

and the rule lands near the entry point of c* = argmax k(c)                    (VA-2)

instead of the centre's.  Candidates are the trajectories through a grid of
``landing_candidates`` radii x ``landing_candidates`` angles kept ``landing_inset`` inside
the workspace; the foot lands ``landing_shift`` past Q(c*).  (VA-3): a candidate counts with
the least k over the directions of its bin's edges (and +-``landing_spread_deg``), the stroke
measured from the landing point on, and not at all if that stroke is shorter than
``land_early_stroke`` for one of them (the halt remedy would lift the foot again).  Only the
direction enters (scaling keeps O), so the choice is a pure function of the direction,
tabulated per ``direction_bin_deg`` bin of atan2(omega, v), one table per process.

(VA-4), :class:`Steadiness`: (VA-2) pays while the command holds and costs after a change, so
the rule uses it only once the commanded direction has stayed within ``steady_tolerance_deg``
for ``steady_time``; while the command changes it lands at the paper's x_d (of the bin's
direction).  The lift decision itself is Eqs. 3-7 with (VA-2)'s landing points in Eq. 3.

(VA-5), :func:`foot_margin`, :func:`path_margin`, :func:`margin_floor`: with one foot per
group on the ground the polygon's edge through a foot p is the line to the far wheel, so its
margin is d(p) = min_W |(p - W) x (G - W)| / |p - W|; a (VA-2) candidate c is admitted only if
min over Q(c)..R(c) of d >= that of the paper's centre path of the bin - ``margin_slack``;
:func:`path_keeps_floor` answers :func:`keeps_margin`'s comparison sooner, for the gait's
(VA-6) step (issue 12).

(VA-6), :func:`early_landing_bound`: while the command is not steady, a swinging leg whose
group restricts places at once where it is if the group's bound then, min(k_1, k_2), beats
the current one by ``land_early_gain`` (docs/free-gait.md).

(VA-7), :func:`diagonal_pair`, :func:`same_side_pairing`: it does so only if the partner that
then lifts does not swing in a diagonal pair (fl + hr, fr + hl) with another group's swinging
leg; an early landing shifts its group's phase against the other's, and a diagonal phase, once
set, holds for the rest of a steady run (``land_early_pairing``, docs/free-gait.md).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache
import math

from chariot_gait.blended_swing import BlendedPath
from chariot_gait.config import GaitParams, SwingParams
from chariot_gait.restriction import speed_scale_limit
from chariot_gait.trajectory import Direction, momentary_trajectory, Trajectory
from chariot_model.geometry import LegGeometry, RobotGeometry, Workspace

LANDING_CACHE_SIZE = 16384   # (workspace, direction bin) tables kept per process
MARGIN_SAMPLES = 16          # (VA-5) points per candidate path at which the margin is checked

Point = tuple[float, float]


@dataclass(frozen=True)
class Support:
    """The fixed part of the support polygon (wheel contacts) and the CoG, for (VA-5)."""

    wheels: tuple[Point, ...]    # [m] base_link
    cog: Point                   # [m]


def support_of(robot: RobotGeometry) -> Support:
    """Return the wheel contacts and CoG of ``robot`` (those of ``FreeGait.support_margin``)."""
    return Support(wheels=((0.0, 0.5 * robot.tread), (0.0, -0.5 * robot.tread)),
                   cog=(robot.cog_x, robot.cog_y))


def foot_margin(x: float, y: float, support: Support) -> float:
    """
    (VA-5): d(p), the least distance [m] from the CoG to a line from a wheel to foot p.

    With one foot per group on the ground the support polygon is the hull of the two wheel
    contacts and two feet, and its edge through a foot is the line to the wheel on the far
    side (the nearer wheel's line passes farther from the CoG), so d(p) is the margin that
    polygon has where p is the foot that binds.  0 for a foot on a wheel.
    """
    cx, cy = support.cog
    least = math.inf
    for wx, wy in support.wheels:
        dx, dy = x - wx, y - wy
        norm = math.hypot(dx, dy)
        if norm == 0.0:
            return 0.0
        least = min(least, abs(dx * (cy - wy) - dy * (cx - wx)) / norm)
    return least


def path_margin(traj: Trajectory, support: Support) -> float:
    """(VA-5): the least d(p) over the trajectory's piece Q..R (``MARGIN_SAMPLES`` points)."""
    if not traj.inside:
        return -math.inf
    return min(foot_margin(*traj.point_at(traj.l_max * k / MARGIN_SAMPLES), support)
               for k in range(MARGIN_SAMPLES + 1))


WheelTerms = tuple[tuple[float, float, float, float], tuple[float, float, float, float]]
# (VA-5) sample order of path_keeps_floor: both ends first (on the sweep's joystick family the
# least d(p) of a path lies at Q or R), then the points between them
_MARGIN_ORDER = (0, MARGIN_SAMPLES, *range(1, MARGIN_SAMPLES))


def wheel_terms(support: Support) -> WheelTerms:
    """Return the constants of :func:`foot_margin` per wheel: (wx, wy, cy - wy, cx - wx)."""
    if len(support.wheels) != 2:
        raise ValueError(f'(VA-5) needs the two wheel contacts, got {len(support.wheels)}')
    cx, cy = support.cog
    (w0x, w0y), (w1x, w1y) = support.wheels
    return (w0x, w0y, cy - w0y, cx - w0x), (w1x, w1y, cy - w1y, cx - w1x)


def path_keeps_floor(traj: Trajectory, floor: float, terms: WheelTerms) -> bool:
    """
    Return ``path_margin(traj, support) >= floor`` (``terms`` = ``wheel_terms(support)``), sooner.

    The least of the finite samples d(x(l_max k / MARGIN_SAMPLES)) is at least ``floor`` iff
    none is below it, so the samples are taken in ``_MARGIN_ORDER`` (ends first) and the
    answer is False at the first below ``floor``; each sample is ``Trajectory.point_at`` and
    :func:`foot_margin` inline (its loop over the two wheels written out), the same
    operations in the same order (``test_path_keeps_floor_is_path_margin``).
    """
    (px, py, turning, ox, oy, rho, alpha0, sense, _, u_q, _, scale, _, l_max) = traj
    if not l_max > 0.0:                  # not traj.inside: path_margin is -inf
        return -math.inf >= floor
    cos, sin, hypot = math.cos, math.sin, math.hypot
    (w0x, w0y, g0y, g0x), (w1x, w1y, g1y, g1x) = terms
    for k in _MARGIN_ORDER:
        length = l_max * k / MARGIN_SAMPLES
        u = u_q + length / scale if scale > 0.0 else 0.0
        if turning:
            a = alpha0 + sense * u
            x, y = ox + rho * cos(a), oy + rho * sin(a)
        else:
            x, y = px + sense * u, py
        dx, dy = x - w0x, y - w0y
        norm = hypot(dx, dy)
        if norm == 0.0:                  # a foot on a wheel: d = 0
            least = 0.0
        else:
            least = abs(dx * g0y - dy * g0x) / norm       # min(inf, d) is d
            dx, dy = x - w1x, y - w1y
            norm = hypot(dx, dy)
            if norm == 0.0:
                least = 0.0
            else:
                d = abs(dx * g1y - dy * g1x) / norm
                if d < least:            # min(least, d)
                    least = d
        if least < floor:
            return False
    return True


def swing_time(traj: Trajectory, swing: SwingParams, path: BlendedPath | None,
               t_cr: float) -> float:
    """T_sw(c) of (VA-1): the swing over the chord Q(c) R(c) plus T_cr [s] (Eq. 3, B-1)."""
    qx, qy = traj.point_at(0.0)
    rx, ry = traj.point_at(traj.l_max)
    chord = math.hypot(rx - qx, ry - qy)
    if path is not None:
        return path.full_time(chord) + t_cr
    return swing.t_up + chord / swing.v_r + swing.t_down + t_cr


def sustained_scale(traj: Trajectory, swing: SwingParams, path: BlendedPath | None,
                    t_cr: float) -> float:
    """(VA-1): the command scale k(c) a landing on ``traj`` sustains in steady state."""
    if not traj.inside or traj.speed <= 0.0:
        return 0.0
    return traj.l_max / (traj.speed * swing_time(traj, swing, path, t_cr))


def candidate_points(ws: Workspace, count: int, inset: float) -> list[tuple[float, float]]:
    """Return a ``count`` x ``count`` grid of radii and angles, ``inset`` [m] inside."""
    r_lo, r_hi = ws.r_min + inset, ws.r_max - inset
    points = []
    for i in range(count):
        r = r_lo + (r_hi - r_lo) * i / (count - 1)
        slack = inset / r
        a_lo, a_hi = ws.a_min + slack, ws.a_max - slack
        for j in range(count):
            phi = ws.zero_angle + ws.turn * (a_lo + (a_hi - a_lo) * j / (count - 1))
            points.append((ws.base_x + r * math.cos(phi), ws.base_y + r * math.sin(phi)))
    return points


@lru_cache(maxsize=LANDING_CACHE_SIZE)
def margin_floor(ws: Workspace, index: int, bin_deg: float, support: Support,
                 slack: float) -> float:
    """(VA-5): the least d(p) a path may have under bin ``index``: the centre path's - slack."""
    centre = momentary_trajectory(ws, bin_direction(index, bin_deg), *ws.centre)
    return path_margin(centre, support) - slack


def keeps_margin(traj: Trajectory, ws: Workspace, direction: Direction, support: Support,
                 params: GaitParams) -> bool:
    """(VA-5) for a path through any point: d(p) over Q..R at least the centre path's - slack."""
    index = direction_bin(direction, params.direction_bin_deg)
    return path_margin(traj, support) >= margin_floor(ws, index, params.direction_bin_deg,
                                                      support, params.margin_slack)


def direction_bin(direction: Direction, bin_deg: float) -> int:
    """Index of the ``bin_deg`` [deg] bin of the direction angle atan2(omega, v)."""
    return round(math.degrees(math.atan2(direction.omega, direction.v)) / bin_deg)


def bin_direction(index: int, bin_deg: float) -> Direction:
    """Return the direction at the middle of bin ``index`` (its landing table's)."""
    angle = math.radians(index * bin_deg)
    return Direction.of(math.cos(angle), math.sin(angle))


def _turned(direction: Direction, degrees: float) -> Direction:
    angle = math.atan2(direction.omega, direction.v) + math.radians(degrees)
    return Direction.of(math.cos(angle), math.sin(angle))


@lru_cache(maxsize=LANDING_CACHE_SIZE)
def centre_landing(ws: Workspace, index: int, bin_deg: float,
                   shift: float) -> tuple[float, float]:
    """Return the paper's x_d for bin ``index``'s direction, ``shift`` [m] past Q (VA-4)."""
    traj = momentary_trajectory(ws, bin_direction(index, bin_deg), *ws.centre)
    return traj.point_at(min(shift, 0.5 * traj.l_max))


def ahead_scale(traj: Trajectory, swing: SwingParams, path: BlendedPath | None,
                t_cr: float) -> float:
    """(VA-3): k of (VA-1) with the stroke still ahead of the foot, l_max - l, for l_max."""
    if not traj.inside or traj.speed <= 0.0:
        return 0.0
    return (traj.l_max - traj.l) / (traj.speed * swing_time(traj, swing, path, t_cr))


@lru_cache(maxsize=LANDING_CACHE_SIZE)
def _best_landing(ws: Workspace, index: int, bin_deg: float, swing: SwingParams,
                  path: BlendedPath | None, t_cr: float, count: int, inset: float,
                  shift: float, spread_deg: float, min_stroke: float,
                  min_gain: float, support: Support | None,
                  margin_slack: float) -> tuple[float, float]:
    direction = bin_direction(index, bin_deg)
    spreads = {0.0, 0.5 * bin_deg, -0.5 * bin_deg, spread_deg, -spread_deg}
    directions = [_turned(direction, spread) for spread in sorted(spreads)]

    def robust(here: tuple[float, float]) -> float:
        k = math.inf
        for other in directions:   # (VA-3): the stroke must hold over the bin and the spread
            ahead = momentary_trajectory(ws, other, *here)
            if ahead.l_max - ahead.l < min_stroke:
                return 0.0
            k = min(k, ahead_scale(ahead, swing, path, t_cr))
        return k

    centre = centre_landing(ws, index, bin_deg, shift)
    k_centre = robust(centre)
    best_k, best = k_centre * (1.0 + min_gain), centre
    floor = -math.inf      # (VA-5): no path nearer the polygon's edge than the paper's
    if support is not None:
        floor = margin_floor(ws, index, bin_deg, support, margin_slack)
    for x, y in candidate_points(ws, count, inset):
        traj = momentary_trajectory(ws, direction, x, y)
        if sustained_scale(traj, swing, path, t_cr) <= best_k:
            continue
        if support is not None and path_margin(traj, support) < floor:
            continue
        here = traj.point_at(min(shift, 0.5 * traj.l_max))   # ``shift`` past Q(c)
        k = robust(here)
        if k > best_k:
            best_k, best = k, here
    return best


def landing_point(ws: Workspace, index: int, swing: SwingParams, path: BlendedPath | None,
                  params: GaitParams, steady: bool,
                  support: Support | None = None) -> tuple[float, float]:
    """
    x_d of the velocity-aware rule: (VA-2) once the command is steady, else the centre's.

    ``index`` is the :func:`direction_bin` of the command (bins of ``direction_bin_deg``);
    both landings lie ``landing_shift`` past Q of the bin's direction.  With ``support`` the
    (VA-2) candidates are held to (VA-5) (``margin_slack``); without, (VA-2)-(VA-3) alone.
    """
    if not steady:
        return centre_landing(ws, index, params.direction_bin_deg, params.landing_shift)
    return _best_landing(ws, index, params.direction_bin_deg, swing, path, params.t_cr,
                         params.landing_candidates, params.landing_inset, params.landing_shift,
                         params.landing_spread_deg, params.land_early_stroke,
                         params.landing_min_gain, support, params.margin_slack)


def early_landing_bound(partner_left: float, partner_speed: float, place_time: float,
                        stroke_here: float, speed_here: float, partner_swing: float,
                        t_cr: float) -> float:
    """
    (VA-6): the group's bound on the command scale k if its swinging leg places now.

    While the leg places (``place_time`` = z / v_down [s]) its partner, ``partner_left`` [m]
    from its limit at ``partner_speed`` = l_dot [m/s] of Eq. 1 at the full command, still
    carries the body: k1 = partner_left / (partner_speed (place_time + T_cr)) (Eqs. 8-10 for a
    placing leg).  The partner then lifts and returns (``partner_swing`` = Eq. 3 or (B-1) plus
    T_cr [s]) while the landed foot carries the body over the ``stroke_here`` [m] ahead of it
    at ``speed_here``: k2 = stroke_here / (speed_here partner_swing) (Eq. 9 in steady state,
    VA-1).  Returns min(k1, k2); infinite when nothing moves.
    """
    return min(speed_scale_limit(partner_left, partner_speed, place_time + t_cr),
               speed_scale_limit(stroke_here, speed_here, partner_swing))


def diagonal_pair(a: LegGeometry, b: LegGeometry) -> bool:
    """
    (VA-7): whether legs ``a`` and ``b`` sit at opposite ends and on opposite sides.

    With the yaw axes at (x_a, y_a) and (x_b, y_b) in base_link the pair is diagonal when
    x_a x_b < 0 and y_a y_b < 0 (fl + hr, fr + hl of Table 1's layout).
    """
    return a.base_x * b.base_x < 0.0 and a.base_y * b.base_y < 0.0


def same_side_pairing(lifting: LegGeometry, swinging: Iterable[LegGeometry]) -> bool:
    """
    (VA-7): True unless ``lifting`` would swing in a diagonal pair with a ``swinging`` leg.

    ``lifting`` is the support leg that lifts once (VA-6) has placed its group's swinging leg;
    ``swinging`` are the legs of the other groups off the ground now.
    """
    return not any(diagonal_pair(lifting, other) for other in swinging)


def prepare(workspaces: Sequence[Workspace], swing: SwingParams, path: BlendedPath | None,
            params: GaitParams, support: Support | None = None) -> int:
    """
    Tabulate every bin of both landings now (start-up cost, instead of ~10 ms per new bin).

    Returns the number of bins tabulated per workspace.
    """
    bins = int(math.ceil(180.0 / params.direction_bin_deg))
    for index in range(-bins, bins + 1):
        for ws in workspaces:
            for steady in (False, True):
                landing_point(ws, index, swing, path, params, steady, support)
    return 2 * bins + 1


@dataclass
class Steadiness:
    """
    (VA-4): how long the command direction has stayed within ``tolerance`` of a reference.

    The landing of (VA-2) is chosen for the current direction only; it pays while the command
    holds and costs after a turn of the stick (a foot placed for the longest straight stroke
    has a short one when turning).  The rule therefore lands at (VA-2) only once the direction
    angle atan2(omega, v) has stayed within ``tolerance`` [rad] for ``hold`` [s], and at the
    paper's centre landing while the command is changing.
    """

    tolerance: float           # [rad]
    hold: float                # [s]
    reference: float | None = None
    time: float = 0.0          # [s] since the direction left the tolerance band last

    def update(self, direction: Direction, dt: float) -> bool:
        """Account one cycle of ``dt`` [s] under ``direction``; True once steady."""
        angle = math.atan2(direction.omega, direction.v)
        if self.reference is None or abs(math.remainder(angle - self.reference,
                                                        2.0 * math.pi)) > self.tolerance:
            self.reference, self.time = angle, 0.0
        else:
            self.time += dt
        return self.time >= self.hold
