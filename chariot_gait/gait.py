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
The predictive event-driven free gait of Sec. 2 and its creep baseline, ROS-free.

One controller serves every gait: a gait is its leg groups (a group is a set of legs of
which at most one swings) plus its restriction policy.  The two-leg-returning free gait is
{fl, fr} + {hl, hr} restricting only groups with a swinging leg; the creep of ref. [4] is one
group of four restricting always.  Each call of :meth:`FreeGait.step` is one gait cycle:

1. momentary trajectories of the support legs and target landing points x_d under the
   command's direction (Eqs. 1, 2 and the landing-point rule, :mod:`chariot_gait.trajectory`);
2. the velocity restriction before any new lift (Eqs. 8-11, :mod:`chariot_gait.restriction`);
3. the lift rule per group at the evaluation speed (Eqs. 3-7, :mod:`chariot_gait.timing`):
   support legs numbered by t_m, leg 1 lifts when t_m(g,i) <= t_r(g,i-1) for some i, at
   once if the group has no swinging leg, else as soon as the swinging leg lands;
4. the restriction again with the new lifts, plus the optional workspace guard;
5. the rectangular swing (lift, horizontal move at v_r, place) and ground-fixed support feet
   are advanced over ``dt`` under the restricted command.

Time enters only as the ``dt`` argument: the controller never reads a clock.

Speed (issue 12, the step runs every 30 ms on a joystick's ever-new direction): the loops of
:meth:`FreeGait._limit`, :meth:`FreeGait._lift_rule` and the step inline Eqs. 2, 3, 5, 8, 9
and the guard (``Trajectory.time_to_limit``, ``point_at``, :mod:`chariot_gait.timing`,
:mod:`chariot_gait.restriction`, which stay the reference definitions) with the same
operations in the same order, each support leg's l_max - l and unit-speed t_m are computed
once per step (``LegState.ahead``, ``t_unit``), and outputs are built without NamedTuple
frames; ``test/test_gait_golden.py`` pins every output bit for bit.  (VA-6) holds its margin
floors per (leg, direction bin) and asks :func:`chariot_gait.velocity_aware.path_keeps_floor`
(ends first, stopping at the first sample below the floor) instead of ``keeps_margin``, and
decides on k_2 once k_1 has passed; ``test/test_gait_fast_forms.py`` checks each fast form
against its reference definition.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import enum
import math
from typing import NamedTuple

from chariot_gait import velocity_aware
from chariot_gait.blended_swing import BlendedPath
from chariot_gait.config import GaitParams, SwingParams
from chariot_gait.restriction import guard_scale_limit, speed_scale_limit
from chariot_gait.stability import stability_margin
from chariot_gait.timing import t_r_complete
from chariot_gait.trajectory import (Border, border_landing, border_trajectory, Direction,
                                     direction_components, Trajectory, workspace_border)
from chariot_model.feet import clamp_to_workspace
from chariot_model.geometry import LegGeometry, RobotGeometry
from chariot_model.odometry import arc_delta


MIN_COMMAND = 1e-9   # [m/s], [rad/s] command components below this count as zero


class Phase(str, enum.Enum):
    """Phase of one leg: on the ground, or one of the three parts of the rectangular swing."""

    SUPPORT = 'support'
    LIFT = 'lift'
    SWING = 'swing'
    PLACE = 'place'


@dataclass(slots=True)
class LegState:
    """Mutable state of one leg; foot in base_link, ``z`` = height above the ground [m]."""

    geometry: LegGeometry
    phase: Phase
    x: float
    y: float
    z: float = 0.0
    trajectory: Trajectory | None = None   # support legs: path under the current direction
    travelled: float = 0.0                 # [m] path length since ``trajectory`` was computed
    t_m: float = math.inf                  # [s] last Eq. 2 value (support legs)
    t_r: float = math.inf                  # [s] last Eq. 3 / Eq. 5 value
    # cache of the trajectory through a lifted foot's point: ((v, omega, x, y) of the
    # direction and the point, trajectory)
    probe: tuple[tuple[float, float, float, float], Trajectory] | None = None
    peak: float = -1.0                     # [m] blended swing: rem at h_lift (-1: not yet)
    # per-cycle scratch of a support leg, set at the start of each step (before any move):
    ahead: float = 0.0                     # [m] l_max - l - travelled, unclamped
    t_unit: float = math.inf               # [s] Eq. 2 at the full command (orders the legs)
    border: Border = field(init=False)     # constants of the workspace (trajectory.py)

    def __post_init__(self) -> None:
        """Hold the workspace's border constants (computed once per workspace)."""
        self.border = workspace_border(self.geometry.workspace)

    def remaining(self) -> float:
        """l_max - l [m]: path length left to the movable limit (0 if unknown)."""
        if self.trajectory is None:
            return 0.0
        return max(self.trajectory.l_max - self.trajectory.l - self.travelled, 0.0)

    def l_norm(self) -> float:
        """Normalised foot position l / l_max of Fig. 8 (nan without a trajectory)."""
        traj = self.trajectory
        if traj is None or traj.l_max <= 0.0:
            return math.nan if traj is None else 1.0
        return min((traj.l + self.travelled) / traj.l_max, 1.0)


class LegOutput(NamedTuple):
    """One leg after a gait cycle; positions [m] and velocities [m/s] in base_link."""

    name: str
    phase: Phase
    x: float
    y: float
    z: float            # height above the ground, 0 when supporting
    vx: float
    vy: float
    vz: float
    l_norm: float       # l / l_max (Fig. 8); for a swinging leg, that of its last support
    t_m: float          # [s] Eq. 2 (inf for swinging legs or at rest)
    t_r: float          # [s] Eq. 3 (support legs) or Eq. 5 (the swinging leg)


class GroupOutput(NamedTuple):
    """One leg group after a gait cycle."""

    name: str
    legs: tuple[str, ...]
    restricting: bool           # its Eq. 9 bound (or guard) holds the speed below the command
    swing_leg: str | None       # the leg off the ground after the cycle
    speed_limit: float          # [-] its bound on the command scale k this cycle (inf: none)
    restricted_by: str | None   # the swinging leg whose return set that bound (Eq. 8)


class GaitOutput(NamedTuple):
    """Result of one gait cycle: the restricted body velocity and every leg."""

    cmd_v: float                # [m/s] the command given
    cmd_omega: float            # [rad/s]
    v: float                    # [m/s] restricted straight speed applied over the cycle
    omega: float                # [rad/s] restricted yaw rate
    scale: float                # [-] v / cmd_v = omega / cmd_omega (1 when unrestricted)
    legs: tuple[LegOutput, ...]
    groups: tuple[GroupOutput, ...]
    stability_margin: float     # [m] after the cycle
    swing_count: int
    guard_active: bool          # the workspace guard lowered the speed this cycle


@dataclass(slots=True)
class _GroupState:
    name: str
    members: tuple[int, ...]
    leg_names: tuple[str, ...]
    pending_lift: bool = False
    limit: float = math.inf
    restricting: bool = False
    restricted_by: int | None = None


def blended_path(swing: SwingParams, params: GaitParams) -> BlendedPath | None:
    """Build the blended swing of ``swing_path`` (None: the rectangular swing of Eq. 3)."""
    if params.swing_path != 'blended':
        return None
    return BlendedPath(h_lift=swing.h_lift, h_clear=params.blend_clearance,
                       run=params.blend_run, v_up=swing.v_up, v_down=swing.v_down,
                       speed=max(swing.v_up, swing.v_r, swing.v_down))


def _body_delta(v: float, omega: float, dt: float) -> tuple[float, float, float, float]:
    """Body displacement over dt in the old body frame: dx, dy, cos(dyaw), sin(dyaw)."""
    dx, dy, dyaw = arc_delta(v, omega, dt)
    return dx, dy, math.cos(dyaw), math.sin(dyaw)


@dataclass(slots=True)
class _Cycle:
    """Per-cycle scratch values shared by the steps of one :meth:`FreeGait.step` (reused)."""

    dv: float = 0.0        # the command's direction (Direction.v, Direction.omega)
    domega: float = 0.0
    landing: Sequence[tuple[float, float]] = ()
    moving: bool = False
    dt: float = 0.0
    magnitude: float = 0.0  # the command is magnitude * direction
    guard_active: bool = False


_SUPPORT, _LIFT, _SWING, _PLACE = Phase.SUPPORT, Phase.LIFT, Phase.SWING, Phase.PLACE
_PHASE_OF = {phase.value: phase for phase in Phase}   # Phase(name) without the enum call
# (a phase's name is read as ``phase._value_``: ``.value`` is a Python-level property)
_INF = math.inf
_new_tuple = tuple.__new__    # builds a NamedTuple output from its fields, without a frame


def _support_order(legs: list[LegState], members: tuple[int, ...]) -> list[int]:
    """Support legs of a group numbered 1, 2, ... by increasing t_m (Sec. 2.2)."""
    if len(members) == 2:     # a pair (the free gait's groups), without a list comprehension
        a, b = members
        if legs[a].phase is not _SUPPORT:
            return [] if legs[b].phase is not _SUPPORT else [b]
        if legs[b].phase is not _SUPPORT:
            return [a]
        return [b, a] if legs[b].t_unit < legs[a].t_unit else [a, b]   # the stable sort's
    order = [i for i in members if legs[i].phase is _SUPPORT]
    if len(order) == 2:       # what the stable sort does with two legs, without it
        a, b = order
        return [b, a] if legs[b].t_unit < legs[a].t_unit else order
    if len(order) > 2:
        order.sort(key=lambda i: legs[i].t_unit)
    return order


class FreeGait:
    """Predictive event-driven gait controller for any grouping of legs (Sec. 2)."""

    def __init__(self, robot: RobotGeometry, swing: SwingParams, params: GaitParams,
                 stance: Sequence[tuple[float, float]] | None = None,
                 clamp_stance: bool = False) -> None:
        """
        Stand the robot with every foot at ``stance`` (default: its workspace centre).

        A ``stance`` foot outside its leg's workspace is an error, unless ``clamp_stance``:
        then it is moved to the nearest point of the workspace sector (a restart from the
        measured feet, which may lie anywhere after a fault).
        """
        params.check_legs(robot)
        self.robot = robot
        self.swing = swing
        self.params = params
        if stance is None:
            stance = [leg.workspace.centre for leg in robot.legs]
        if len(stance) != len(robot.legs):
            raise ValueError(f'stance needs {len(robot.legs)} feet, got {len(stance)}')
        if clamp_stance:
            stance = [clamp_to_workspace(leg, float(x), float(y))[:2]
                      for leg, (x, y) in zip(robot.legs, stance, strict=True)]
        self.legs = [LegState(geometry=leg, phase=Phase.SUPPORT, x=float(x), y=float(y))
                     for leg, (x, y) in zip(robot.legs, stance, strict=True)]
        for leg in self.legs:
            if not leg.geometry.workspace.contains(leg.x, leg.y):
                raise ValueError(f'stance foot of leg {leg.geometry.name} is outside its '
                                 'workspace')
        index = {name: i for i, name in enumerate(robot.leg_names)}
        self._groups = [_GroupState(name=' '.join(g), members=tuple(index[n] for n in g),
                                    leg_names=tuple(g))
                        for g in params.groups]
        self._direction_key: tuple[float, float] | None = None   # (v, omega) of the direction
        self._direction: Direction | None = None     # built from it when asked for
        self._last_command = (0.0, 0.0)
        self._landing: list[tuple[float, float]] = []
        self._landing_cache: dict[tuple[float, float], list[tuple[float, float]]] = {}
        # velocity_aware: (direction bin, steady) -> x_d of every leg (at most 2 x 361 bins)
        self._va_cache: dict[tuple[int, bool], list[tuple[float, float]]] = {}
        self._steadiness = (velocity_aware.Steadiness(math.radians(params.steady_tolerance_deg),
                                                      params.steady_time)
                            if params.lift_rule == 'velocity_aware' else None)
        self._va_active = False     # velocity_aware: the command is steady, land by (VA-2)
        self._va_support = velocity_aware.support_of(robot)      # (VA-5)
        self._va_terms = velocity_aware.wheel_terms(self._va_support)
        # (VA-5) margin_floor per (leg, direction bin), at most 4 x 361 (its lru_cache hashes
        # the Workspace and Support dataclasses on every call)
        self._va_floors: dict[tuple[int, int], float] = {}
        self._blended = blended_path(swing, params)
        self._scale_prev = 0.0
        self._wheels = ((0.0, 0.5 * robot.tread), (0.0, -0.5 * robot.tread))
        self._cog = (robot.cog_x, robot.cog_y)
        self._cycle = _Cycle()
        self._last_output: GaitOutput | None = None

    # -- queries -------------------------------------------------------------------------

    @property
    def direction(self) -> Direction | None:
        """Return the unit vector of the last nonzero command, or None before any."""
        if self._direction is None and self._direction_key is not None:
            self._direction = Direction(*self._direction_key)
        return self._direction

    def landing_points(self, direction: Direction) -> list[tuple[float, float]]:
        """Target landing point x_d of every leg under ``direction`` (cached per direction)."""
        if self._steadiness is not None:
            return self._va_landing_points(direction)
        return self._centre_landing_points((direction.v, direction.omega))

    def _centre_landing_points(self, key: tuple[float, float]) -> list[tuple[float, float]]:
        """Return the paper's x_d of every leg under the direction (v, omega) = ``key``."""
        cached = self._landing_cache.get(key)     # equal keys <=> equal directions
        if cached is None:
            if len(self._landing_cache) > 64:
                self._landing_cache.clear()
            cached = [border_landing(leg.border, key[0], key[1]) for leg in self.legs]
            self._landing_cache[key] = cached
        return cached

    def _va_landing_points(self, direction: Direction) -> list[tuple[float, float]]:
        """x_d of ``lift_rule: velocity_aware``: per direction bin, (VA-2) or the centre's."""
        key = (velocity_aware.direction_bin(direction, self.params.direction_bin_deg),
               self._va_active)
        cached = self._va_cache.get(key)
        if cached is None:
            cached = [velocity_aware.landing_point(leg.workspace, key[0], self.swing,
                                                   self._blended, self.params, key[1],
                                                   self._va_support)
                      for leg in self.robot.legs]
            self._va_cache[key] = cached
        return cached

    def support_margin(self) -> float:
        """Return the static stability margin [m] of the current support polygon (Fig. 2)."""
        points = list(self._wheels)
        points += [(leg.x, leg.y) for leg in self.legs if leg.phase is Phase.SUPPORT]
        return stability_margin(points, self._cog)

    # -- the cycle -----------------------------------------------------------------------

    def land_swings(self) -> int:
        """
        Place every swinging foot straight down from where it is (a stop, not a gait cycle).

        The mode switch's ``settle`` (docs/wheel-mode.md): the robot is to stand on every foot
        as soon as it can, so a swing is not finished to its landing point x_d (up to the
        whole return, 1.5 s of a long blended swing) but placed at once, at v_down from its
        height (<= h_lift / v_down), where its foot is, if that is inside its workspace (a
        swing's path may leave a sector's inner arc; such a foot swings on to x_d).  With a
        zero command no new leg lifts (:meth:`step`), so the next cycles only place.  Walking
        never calls it.  Returns how many legs were sent down.
        """
        placed = 0
        for leg in self.legs:
            if leg.phase in (_LIFT, _SWING) and leg.geometry.workspace.contains(leg.x, leg.y):
                leg.phase = _PLACE
                placed += 1
        return placed

    def step(self, v: float, omega: float, dt: float) -> GaitOutput:
        """Run one gait cycle of length ``dt`` [s] under the command (v [m/s], omega [rad/s])."""
        if not (math.isfinite(v) and math.isfinite(omega)):
            raise ValueError(f'command must be finite, got v={v}, omega={omega}')
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'dt must be a positive number of seconds, got {dt}')
        if abs(v) < MIN_COMMAND:
            v = 0.0
        if abs(omega) < MIN_COMMAND:
            omega = 0.0
        moving = v != 0.0 or omega != 0.0
        magnitude = math.hypot(v, omega)
        legs = self.legs
        if moving and (v, omega) != self._last_command:
            self._last_command = (v, omega)
            # only the direction shapes the paths: same turning centre, same trajectories
            key = direction_components(float(v), float(omega))     # Direction.of's
            if key != self._direction_key:
                self._direction_key, self._direction = key, None
                if self._steadiness is None:
                    self._landing = self._centre_landing_points(key)
                else:
                    self._direction = Direction(*key)
                    self._landing = self._va_landing_points(self._direction)
                for leg in legs:
                    leg.trajectory = None
        if self._steadiness is not None and moving and self._direction_key is not None:
            direction = self.direction
            assert direction is not None
            active = self._steadiness.update(direction, dt)     # (VA-4)
            if active != self._va_active:
                self._va_active = active
                self._landing = self.landing_points(direction)
        if self._direction_key is None:      # never commanded: stand still
            return self._stand(v, omega, dt)
        cycle = self._cycle
        cycle.dv, cycle.domega = dv, domega = self._direction_key
        cycle.landing, cycle.moving, cycle.dt = self._landing, moving, dt
        cycle.magnitude, cycle.guard_active = magnitude, False
        for leg in legs:
            if leg.phase is _SUPPORT:
                traj = leg.trajectory
                if traj is None:
                    traj = leg.trajectory = border_trajectory(leg.border, dv, domega,
                                                              leg.x, leg.y)
                    leg.travelled = 0.0
                # Trajectory.time_to_limit(travelled, 1.0) and remaining(), unclamped
                ahead = leg.ahead = traj.l_max - traj.l - leg.travelled
                if ahead <= 0.0:
                    leg.t_unit = 0.0
                else:
                    ldot = traj.speed * 1.0
                    leg.t_unit = _INF if ldot <= 0.0 else ahead / ldot
        if moving:
            scale_before = self._limit(cycle)
            if self._lift_rule(cycle, self._evaluation_scale(scale_before)):
                scale_before = self._limit(cycle)     # the new swing legs restrict too
            scale = min(scale_before, 1.0)
            scale = self._halt_remedy(cycle, scale)
            if self._steadiness is not None and not self._va_active:
                scale = self._land_early_va(cycle, scale)     # (VA-6), after a change
        else:
            for group in self._groups:
                group.pending_lift = False
                group.limit, group.restricting, group.restricted_by = math.inf, False, None
            scale = 0.0
        self._advance(cycle, scale * v, scale * omega, scale)
        self._scale_prev = scale if moving else 0.0
        return self._output(v, omega, scale, cycle)

    def _evaluation_scale(self, scale_before: float) -> float:
        """Speed scale at which the lift rule is evaluated (setting ``lift_rule_speed``)."""
        policy = self.params.lift_rule_speed
        allowed = min(scale_before, 1.0)
        if policy == 'command':
            return 1.0
        if policy == 'restricted':
            return allowed
        return max(self._scale_prev, allowed)

    def _swing_leg(self, group: _GroupState) -> int | None:
        for i in group.members:
            if self.legs[i].phase is not _SUPPORT:
                return i
        return None

    def _limit(self, cycle: _Cycle) -> float:
        """Eqs. 8-11 (and the workspace guard): the largest admissible command scale."""
        legs, params, swing, blended = self.legs, self.params, self.swing, self._blended
        t_cr, magnitude = params.t_cr, cycle.magnitude
        scale = _INF
        for group in self._groups:
            group.limit, group.restricting = _INF, False
            swing_i = None
            for i in group.members:          # _swing_leg, inline
                if legs[i].phase is not _SUPPORT:
                    swing_i = i
                    break
            group.restricted_by = swing_i
            if swing_i is None and not params.restrict_always:
                continue
            support = _support_order(legs, group.members)
            if not support:
                continue
            first = legs[support[0]]
            if swing_i is None:
                t_rp = t_cr                  # Eq. 8, no returning leg
            else:
                sw = legs[swing_i]
                xd = cycle.landing[swing_i]
                dist = math.hypot(xd[0] - sw.x, xd[1] - sw.y)
                if blended is None:          # t_r_complete (Eq. 8), inline
                    phase, z = sw.phase, sw.z
                    if phase is _PLACE:          # t_down(z) + T_cr
                        t_rp = (0.0 if z < 0.0 else z) / swing.v_down + t_cr
                    else:                        # t_up_remaining(z) while lifting
                        rise = swing.h_lift - z
                        t_up = ((0.0 if rise < 0.0 else rise) / swing.v_up if phase is _LIFT
                                else 0.0)
                        t_rp = t_up + dist / swing.v_r + swing.t_down + t_cr
                else:                        # Eq. 8 with (B-1)
                    t_rp = blended.remaining_time(sw.phase._value_, sw.z, dist, sw.peak) + t_cr
            traj = first.trajectory
            assert traj is not None
            denom = traj.speed * magnitude * t_rp     # speed_scale_limit, inline
            ahead = first.ahead             # max(ahead, 0.0) as a conditional, the same
            limit = _INF if denom <= 0.0 else (0.0 if ahead < 0.0 else ahead) / denom
            group.limit = limit
            group.restricting = limit < 1.0
            scale = limit if limit < scale else scale      # min(scale, limit)
        guard_active = False
        if params.workspace_guard:
            dt = cycle.dt
            for leg in legs:
                traj = leg.trajectory
                if leg.phase is _SUPPORT and traj is not None:   # guard_scale_limit, inline
                    denom = traj.speed * magnitude * dt
                    ahead = leg.ahead
                    bound = _INF if denom <= 0.0 else (0.0 if ahead < 0.0 else ahead) / denom
                elif leg.phase is _PLACE:
                    bound = self._guard_bound(leg, cycle)
                else:
                    continue                 # lifting or swinging: no bound
                if bound < scale and bound < 1.0:
                    scale = bound
                    guard_active = True
        cycle.guard_active = guard_active
        return 0.0 if scale < 0.0 else scale              # max(scale, 0.0)

    def _guard_bound(self, leg: LegState, cycle: _Cycle) -> float:
        """Workspace guard for one leg: support feet, and placing feet landing this cycle."""
        if leg.phase is _SUPPORT:
            assert leg.trajectory is not None
            return guard_scale_limit(leg.remaining(), leg.trajectory.speed * cycle.magnitude,
                                     cycle.dt)
        if leg.phase is not _PLACE:
            return math.inf
        landing_in = leg.z / self.swing.v_down
        if landing_in >= cycle.dt:
            return math.inf
        traj = self._trajectory_here(leg, cycle)
        return guard_scale_limit(traj.l_max - traj.l, traj.speed * cycle.magnitude,
                                 cycle.dt - landing_in)

    def _lift_rule(self, cycle: _Cycle, scale: float) -> bool:
        """Eqs. 3-7 per group: decide whether leg number 1 starts to swing; True if any did."""
        lifted = False
        magnitude, landing, blended = cycle.magnitude, cycle.landing, self._blended
        legs, swing, t_cr = self.legs, self.swing, self.params.t_cr
        v_down, t_up, v_r, t_down = swing.v_down, swing.t_up, swing.v_r, swing.t_down
        cos, sin, hypot, isinf = math.cos, math.sin, math.hypot, math.isinf
        speed_scale = scale * magnitude
        for group in self._groups:
            swing_i = None
            for i in group.members:          # _swing_leg, inline
                if legs[i].phase is not _SUPPORT:
                    swing_i = i
                    break
            support = _support_order(legs, group.members)
            if swing_i is None:              # Eq. 5 (t_r_swing_leg, inline)
                t_r_prev = t_cr
            else:
                z = legs[swing_i].z
                t_r_prev = (0.0 if z < 0.0 else z) / v_down + t_cr     # max(z, 0.0)
                legs[swing_i].t_r = t_r_prev
                legs[swing_i].t_m = _INF
            trigger = False
            for i in support:
                leg = legs[i]
                traj = leg.trajectory
                assert traj is not None
                if leg.ahead <= 0.0:         # Eq. 2: Trajectory.time_to_limit, inline
                    t_m = 0.0
                else:
                    ldot = traj.speed * speed_scale
                    t_m = _INF if ldot <= 0.0 else leg.ahead / ldot
                leg.t_m = t_m
                if t_m <= t_r_prev:                                  # Eq. 7
                    trigger = True
                ahead = traj.l + leg.travelled + traj.speed * scale * magnitude * t_r_prev
                # x(l) = Trajectory.point_at(ahead), inline
                u = traj.u_q + ahead / traj.scale if traj.scale > 0.0 else 0.0
                if traj.turning:
                    a = traj.alpha0 + traj.sense * u
                    fx, fy = traj.ox + traj.rho * cos(a), traj.oy + traj.rho * sin(a)
                else:
                    fx, fy = traj.px + traj.sense * u, traj.py
                xd = landing[i]
                dist = hypot(xd[0] - fx, xd[1] - fy)
                if blended is not None:                                       # Eq. 3, (B-1)
                    t_r_prev = t_r_prev + blended.full_time(dist)
                elif isinf(t_r_prev):                  # Eq. 3 (t_r_support_leg, inline)
                    t_r_prev = _INF
                else:
                    t_r_prev = t_r_prev + t_up + dist / v_r + t_down
                leg.t_r = t_r_prev
            if swing_i is not None:
                group.pending_lift = group.pending_lift or trigger
            elif support and (trigger or group.pending_lift):
                self._lift(support[0])
                group.pending_lift = False
                lifted = True
        return lifted

    @staticmethod
    def _trajectory_here(leg: LegState, cycle: _Cycle) -> Trajectory:
        """Momentary trajectory through a lifted foot's point, cached while it stays put."""
        key = (cycle.dv, cycle.domega, leg.x, leg.y)
        if leg.probe is None or leg.probe[0] != key:
            traj = border_trajectory(leg.border, cycle.dv, cycle.domega, leg.x, leg.y)
            leg.probe = (key, traj)
        return leg.probe[1]

    def _lift(self, i: int) -> None:
        leg = self.legs[i]
        leg.phase = Phase.LIFT
        leg.t_m = math.inf

    def _halt_remedy(self, cycle: _Cycle, scale: float) -> float:
        """
        Apply setting ``halt_remedy``: land a swinging leg early when its group stops the robot.

        After a command change both legs of a group can sit near the far end of their new
        paths; the support leg then holds the speed at zero for the other leg's whole swing
        (up to about 1.6 s with Table 1's values).  With ``land_early`` such a swinging leg,
        once moving horizontally, places at once where it is if that point still has
        ``land_early_stroke`` of path ahead, so its partner can lift; and a placing leg whose
        landing point has less than that ahead under the current command rises again and
        returns to the new landing point instead of touching down only to lift at once.
        """
        params = self.params
        if params.halt_remedy != 'land_early':
            return scale
        changed = False
        for leg in self.legs:     # a placing foot about to land at the end of its new path
            if leg.phase is _PLACE:
                traj = self._trajectory_here(leg, cycle)
                if traj.l_max - traj.l < params.land_early_stroke:
                    leg.phase = Phase.LIFT      # rise again and return to the new x_d
                    changed = True
        if scale >= params.halt_speed_ratio:
            return min(self._limit(cycle), 1.0) if changed else scale
        for group in self._groups:
            swing_i = self._swing_leg(group)
            if swing_i is None or self.legs[swing_i].phase is not _SWING:
                continue
            bound = min([group.limit] + [self._guard_bound(self.legs[i], cycle)
                                         for i in group.members if i != swing_i])
            if bound >= params.halt_speed_ratio:
                continue
            leg = self.legs[swing_i]
            traj = self._trajectory_here(leg, cycle)
            if traj.inside and traj.l_max - traj.l >= params.land_early_stroke:
                leg.phase = Phase.PLACE
                changed = True
        return min(self._limit(cycle), 1.0) if changed else scale

    def _land_early_va(self, cycle: _Cycle, scale: float) -> float:
        """(VA-6): a swinging leg places where it is when that raises its group's bound."""
        changed = False
        params, swing = self.params, self.swing
        for group in self._groups:
            swing_i = self._swing_leg(group)
            if swing_i is None or group.limit >= 1.0 or \
                    self.legs[swing_i].phase is not Phase.SWING:
                continue
            support = _support_order(self.legs, group.members)
            if not support or not self._pairing_allows(group, support[0]):    # (VA-7)
                continue
            leg, partner = self.legs[swing_i], self.legs[support[0]]
            assert partner.trajectory is not None
            needed = group.limit * (1.0 + params.land_early_gain)
            partner_speed = partner.trajectory.speed * cycle.magnitude
            place = leg.z / swing.v_down
            if speed_scale_limit(partner.remaining(), partner_speed,
                                 place + params.t_cr) <= needed:
                continue                      # k_1 of (VA-6) alone fails: no trajectory needed
            here = self._trajectory_here(leg, cycle)
            if not here.inside or here.l_max - here.l < params.land_early_stroke:
                continue
            xd = cycle.landing[support[0]]
            dist = math.hypot(xd[0] - partner.x, xd[1] - partner.y)
            partner_swing = (t_r_complete('lift', 0.0, dist, swing, params.t_cr)
                             if self._blended is None else
                             self._blended.full_time(dist) + params.t_cr)
            # velocity_aware.early_landing_bound is min(k_1, k_2) > needed, and k_1 > needed
            # (the same expression, above): k_2 alone decides
            if speed_scale_limit(here.l_max - here.l, here.speed * cycle.magnitude,
                                 partner_swing) > needed and self._keeps_margin(swing_i, here):
                leg.phase = Phase.PLACE
                changed = True
        return min(self._limit(cycle), 1.0) if changed else scale

    def _pairing_allows(self, group: _GroupState, lifting: int) -> bool:
        """(VA-7): leg ``lifting`` of ``group`` may start to swing beside the others' swings."""
        if self.params.land_early_pairing == 'any':
            return True
        swinging = [self.legs[i].geometry for other in self._groups if other is not group
                    for i in other.members if self.legs[i].phase is not _SUPPORT]
        return velocity_aware.same_side_pairing(self.legs[lifting].geometry, swinging)

    def _keeps_margin(self, i: int, here: Trajectory) -> bool:
        """(VA-5) ``velocity_aware.keeps_margin`` for leg ``i``, its floor cached per bin."""
        direction = self.direction
        assert direction is not None               # a command moves: it has a direction
        params = self.params
        index = velocity_aware.direction_bin(direction, params.direction_bin_deg)
        floor = self._va_floors.get((i, index))
        if floor is None:
            floor = self._va_floors[(i, index)] = velocity_aware.margin_floor(
                self.legs[i].geometry.workspace, index, params.direction_bin_deg,
                self._va_support, params.margin_slack)
        return velocity_aware.path_keeps_floor(here, floor, self._va_terms)

    def _advance(self, cycle: _Cycle, v: float, omega: float, scale: float) -> None:
        """Move support feet with the ground and swing feet along the rectangular swing."""
        dx, dy, c, s = _body_delta(v, omega, cycle.dt)
        scaled_time = scale * cycle.magnitude * cycle.dt
        blended = self._blended
        for i, leg in enumerate(self.legs):
            if leg.phase is _SUPPORT:        # _carry, inline
                rx, ry = leg.x - dx, leg.y - dy
                leg.x, leg.y = c * rx + s * ry, -s * rx + c * ry
                if leg.trajectory is not None:
                    leg.travelled += leg.trajectory.speed * scaled_time
                continue
            if blended is None:
                left = self._advance_swing(leg, cycle.landing[i], cycle.dt)
            else:
                left = self._advance_blended(leg, blended, cycle.landing[i], cycle.dt)
            if left > 0.0:     # landed within the cycle: ride the ground for the rest of it
                ldx, ldy, lc, ls = _body_delta(v, omega, left)
                self._carry(leg, ldx, ldy, lc, ls, 0.0)

    @staticmethod
    def _carry(leg: LegState, dx: float, dy: float, c: float, s: float,
               scaled_time: float) -> None:
        """Ground-fixed foot: express its point in the moved body frame."""
        rx, ry = leg.x - dx, leg.y - dy
        leg.x, leg.y = c * rx + s * ry, -s * rx + c * ry
        if leg.trajectory is not None:
            leg.travelled += leg.trajectory.speed * scaled_time

    def _advance_swing(self, leg: LegState, target: tuple[float, float], dt: float) -> float:
        """Advance the rectangular swing by ``dt``; return the time left after landing."""
        sw = self.swing
        left = dt
        while left > 0.0 and leg.phase is not Phase.SUPPORT:
            if leg.phase is Phase.LIFT:
                need = (sw.h_lift - leg.z) / sw.v_up
                if need <= left:
                    leg.z, left, leg.phase = sw.h_lift, left - need, Phase.SWING
                else:
                    leg.z, left = leg.z + sw.v_up * left, 0.0
            elif leg.phase is Phase.SWING:
                ex, ey = target[0] - leg.x, target[1] - leg.y
                dist = math.hypot(ex, ey)
                need = dist / sw.v_r
                if need <= left:
                    leg.x, leg.y, left, leg.phase = target[0], target[1], left - need, Phase.PLACE
                else:
                    step = sw.v_r * left / dist
                    leg.x, leg.y, left = leg.x + ex * step, leg.y + ey * step, 0.0
            else:  # PLACE
                need = leg.z / sw.v_down
                if need <= left:
                    leg.z, left, leg.phase = 0.0, left - need, Phase.SUPPORT
                    leg.trajectory, leg.travelled = None, 0.0
                else:
                    leg.z, left = leg.z - sw.v_down * left, 0.0
        return left if leg.phase is Phase.SUPPORT else 0.0

    @staticmethod
    def _advance_blended(leg: LegState, path: BlendedPath, target: tuple[float, float],
                         dt: float) -> float:
        """Advance the blended swing by ``dt``; return the time left after landing."""
        phase, leg.x, leg.y, leg.z, leg.peak, left = path.advance(
            leg.phase._value_, leg.x, leg.y, leg.z, leg.peak, target, dt)
        leg.phase = _PHASE_OF[phase]
        if leg.phase is Phase.SUPPORT:
            leg.trajectory, leg.travelled = None, 0.0
        return left

    # -- outputs -------------------------------------------------------------------------

    def _stand(self, v: float, omega: float, dt: float) -> GaitOutput:
        cycle_groups = tuple(GroupOutput(name=g.name,
                                         legs=g.leg_names,
                                         restricting=False, swing_leg=None,
                                         speed_limit=math.inf, restricted_by=None)
                             for g in self._groups)
        legs = tuple(LegOutput(name=leg.geometry.name, phase=leg.phase, x=leg.x, y=leg.y,
                               z=leg.z, vx=0.0, vy=0.0, vz=0.0, l_norm=math.nan,
                               t_m=math.inf, t_r=math.inf) for leg in self.legs)
        return GaitOutput(cmd_v=v, cmd_omega=omega, v=0.0, omega=0.0, scale=0.0, legs=legs,
                          groups=cycle_groups, stability_margin=self.support_margin(),
                          swing_count=0, guard_active=False)

    def _output(self, v: float, omega: float, scale: float, cycle: _Cycle) -> GaitOutput:
        rv, romega = scale * v, scale * omega
        legs = []
        feet = list(self._wheels)       # the support polygon of support_margin()
        swinging = 0
        landing, blended, swing = cycle.landing, self._blended, self.swing
        for i, leg in enumerate(self.legs):
            x, y, phase = leg.x, leg.y, leg.phase
            if phase is _SUPPORT:
                feet.append((x, y))
                traj = leg.trajectory
                if traj is None:    # landed this cycle: its path is found next cycle
                    traj = leg.trajectory = border_trajectory(leg.border, cycle.dv,
                                                              cycle.domega, x, y)
                    leg.travelled = 0.0
                    leg.t_m = traj.time_to_limit(0.0, scale * cycle.magnitude)
                    leg.t_r = math.inf
                if traj.l_max <= 0.0:                                     # l_norm()
                    l_norm = 1.0
                else:
                    l_norm = (traj.l + leg.travelled) / traj.l_max
                    if 1.0 < l_norm:                                      # min(l_norm, 1.0)
                        l_norm = 1.0
                legs.append(_new_tuple(LegOutput, (leg.geometry.name, phase, x, y, leg.z,
                                                   -rv + romega * y, -romega * x, 0.0, l_norm,
                                                   leg.t_m, leg.t_r)))
                continue
            swinging += 1
            if blended is not None:
                vx, vy, vz = blended.velocity(phase._value_, x, y, leg.z, leg.peak, landing[i])
            elif phase is _LIFT:
                vx, vy, vz = 0.0, 0.0, swing.v_up
            elif phase is _PLACE:
                vx, vy, vz = 0.0, 0.0, -swing.v_down
            else:
                xd = landing[i]
                ex, ey = xd[0] - x, xd[1] - y
                dist = math.hypot(ex, ey)
                k = swing.v_r / dist if dist > 0.0 else 0.0
                vx, vy, vz = ex * k, ey * k, 0.0
            legs.append(_new_tuple(LegOutput, (leg.geometry.name, phase, x, y, leg.z, vx, vy, vz,
                                               math.nan, _INF, leg.t_r)))
        legs_now = self.legs
        groups = []
        for g in self._groups:
            swing_name = None
            for i in g.members:              # _swing_leg, inline
                if legs_now[i].phase is not _SUPPORT:
                    swing_name = legs_now[i].geometry.name
                    break
            groups.append(_new_tuple(GroupOutput, (
                g.name, g.leg_names, g.restricting, swing_name, g.limit,
                None if g.restricted_by is None else legs_now[g.restricted_by].geometry.name)))
        return _new_tuple(GaitOutput, (v, omega, rv, romega, scale, tuple(legs), tuple(groups),
                                       stability_margin(feet, self._cog), swinging,
                                       cycle.guard_active))
