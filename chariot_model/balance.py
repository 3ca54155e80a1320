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
Wheel mode's balance law (ROS-free, shared by the sim and the bridge): a discrete LQR.

With the legs tucked the robot stands on its two coaxial wheels (the paper's "wheel mode",
Sec. 1; READING.md): a wheeled pendulum.  The model (docs/wheel-mode.md) takes the body and
the four tucked legs as ONE rigid body about the wheel axle, its mass ``M``, signed centre-of-
mass distance ``l`` from the axle (> 0 above: inverted, < 0 below: hanging; both work) and
pitch inertia about the axle ``J``, and the two wheels (mass ``m_w``, axial inertia ``I_w``,
radius ``r``), all from the URDF's own ``<inertial>`` entries at the tucked pose
(:mod:`chariot_model.mass_properties`).  Linearised at the balance pitch ``theta_0`` (the
centre of mass straight over / under the axle), with ``x`` the axle's forward travel and ``u``
the summed wheel torque (the body gets ``-u``)::

    (M + 2 m_w + 2 I_w / r^2) x'' + M l theta''          = u / r          (B-1)
    M l x''                  + J theta'' - M g l theta    = -u             (B-2)

State ``s = (theta - theta_ref, theta', p, v - v_ref)``: pitch error, pitch rate, forward
position error ``p`` (the integral of the speed error) and speed error against the reference
speed; ``s' = A s + B u`` from (B-1, B-2).  Yaw, decoupled (``tau_d = tau_right - tau_left``,
``I_z`` the whole robot's yaw inertia, ``b`` the tread)::

    (I_z + I_w b^2 / (2 r^2)) psi'' = b tau_d / (2 r)                  (B-3)

with state ``(integral of the yaw-rate error, yaw-rate error)``.  Both are discretised with
a zero-order hold at the control period (``wheel_mode.control_period``, the bridge's 5 ms
cycle) and their gains come from ``scipy.linalg.solve_discrete_are`` once at start-up (weights
``wheel_mode.q_balance``, ``r_balance``, ``q_yaw``, ``r_yaw``):
``K = (R + B_d^T P B_d)^-1 B_d^T P A_d``, ``u = u_ff - K s``.

The reference: the commanded ``(v, omega)`` is clamped to the mode's speeds and to the wheel
speed headroom (``speed_headroom`` x the wheel speed limit, the yaw share included), then
followed at a bounded acceleration; asked for a stop (``to_leg_wheel``'s ``slow``) the
reference instead brakes to rest in finite time on the time-optimal path within the
acceleration limit and ``stop_jerk`` (:meth:`chariot_model.balance_step.BalanceStep.step`).
Holding an acceleration ``a`` needs a steady lean and
torque (B-1, B-2 with ``theta'' = 0``)::

    u_a = r (M + 2 m_w + 2 I_w / r^2) a,   theta_a = (M l + u_a / a) a / (M g l)   (B-4)

fed forward (``theta_ref = theta_0 + trim + theta_a``, ``u_ff = u_a``).  With the tucked
centre of mass 7 cm over the axle that lean is 34 deg per m/s^2, so the tucked legs are moved
as a counterweight (:class:`Counterweight`): with the centre of mass shifted ``x_c`` forward
in the body frame, steady acceleration needs::

    l theta + x_c = a (M l + r (M + 2 m_w + 2 I_w / r^2)) / (M g)                  (B-5)

The law asks the legs for ``x_ref = (x_c / a) a_ref`` (bounded by ``counterweight_max``,
:attr:`BalanceOutput.com_shift_ref`) and leans for what they do not give from the shift they
give now (:attr:`BalanceInput.com_shift`): ``theta_a = ((x_c / a) a_ref - x_measured) / l``.
So the acceleration is bounded by ``accel_max``, by the lean and the legs together
(``|l| lean_max_deg + counterweight_max >= |x_c / a| a``) and by the torque headroom
(``|u_a| <= torque_headroom`` x twice the wheel torque limit): the command is limited before
the wheels saturate.  The final torques are clipped to the wheel limit (then
:attr:`BalanceOutput.saturated`).

The integral trim (the real centre of mass is not where the model puts it): a pitch
reference ``delta`` off the true balance pitch is held by the position and speed terms
(at rest ``K_theta delta + K_p p + K_v e_v = 0``); ``trim' = trim_gain x (-(K_p p + K_v e_v)
/ K_theta)`` moves the reference onto the balance pitch (bounded by ``trim_max_deg``; the
speed term keeps it moving when the position error is at its anti-windup bound); it learns
only at a steady reference (``|a_ref| <= STEADY_ACCEL``) and out of turns (``|omega_ref| <=
STEADY_YAW``: turning at 1.8 m/s and 1.4 rad/s the law holds a pitch 3 deg off, which a trim
learnt there turned into a creep at 0.1 m/s once stopping, sweep run 143).

A push (the measured speed more than ``replan_speed_error`` off a steady reference it had
tracked within half that for ``REPLAN_HOLD``, the error risen within ``PUSH_RISE``): the
reference speed restarts from the measured one and slows to the command as any command
change, at the bounded acceleration with the counterweight's shift fed forward (B-5).
Without it the speed and position terms brake the push by leaning alone, 34 deg per m/s^2
(B-4): within 1 deg of its balance pitch the body brakes at 0.03 m/s^2 only, and the 15 N s
push of issue 19 took 3.6-4.1 s to balance again (2 s wanted); with it 0.7 s
(docs/wheel-mode.md, "Figures"). The position error is kept: the robot does not roll back
the distance it was pushed, nor forget an earlier one. Only from steady tracking: a centre
of mass off the model makes the robot roll off while the trim finds the balance pitch, a
speed error the trim needs (restarting on it every 2 s slowed the trim: 5.9 m rolled instead
of 1.8 m, bench_wheel_mode's model error).

The period's arithmetic (:class:`chariot_model.balance_step.BalanceStep`, with its constants
``STEADY_ACCEL``, ``REPLAN_HOLD``, ``PUSH_RISE``) is compiled with the control cycle; this
module builds it.  Imports numpy, scipy (``scipy.linalg``, when the gains are computed) and
:mod:`chariot_model`.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
import math
from typing import Any

import numpy as np

from chariot_model.balance_step import BalanceInput, BalanceOutput, BalanceStep, \
    ReferenceBounds, StepConstants, STOP_LEAK
from chariot_model.feet import ik_point, stance
from chariot_model.geometry import RobotGeometry
from chariot_model.kinematics import robot_kinematics
from chariot_model.mass_properties import composite, link_masses
from chariot_model.schema import check_values, default_of, flatten, ParamSpec
from chariot_model.validation import require
from chariot_model.wheels import WHEEL_NAMES

GRAVITY = 9.81   # [m/s^2] as the physics (chariot_sim.physics)
NEUTRAL_MGL = 1e-9   # [N m] |M g l| below this: the centre of mass is on the axle
# [rad] the counterweight's path stops this far inside each joint's range: clipped at the
# range itself it held the braking front hips (the accelerating rear ones) on their stop,
# where a ringing hip struck it (and its knee whipped, the bridge's 5 ms loop); the path's
# shift at s_max grows with it (0.0427 -> 0.0436 m: beyond the stop the hip's own share shrank)
LIMIT_MARGIN = 0.1

# Wheel mode's parameters: the shared ``/**`` section's ``wheel_mode:`` block (the sim and
# the bridge run the same law, the gait node the same mode machine).
WHEEL_MODE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('wheel_mode.control_period', 0.005, '[s] period of the balance law (the '
              "bridge's 5 ms cycle); the gains are discretised at it", 0.0005, 0.05, True),
    ParamSpec('wheel_mode.q_balance', [2000.0, 10.0, 5.0, 40.0],
              'LQR state weights: pitch [1/rad^2], pitch rate [s^2/rad^2], position error '
              '[1/m^2], speed error [s^2/m^2]', 0.0, 1e8, True),
    ParamSpec('wheel_mode.r_balance', 0.02, '[1/(N m)^2] LQR weight of the summed wheel torque',
              1e-8, 1e6, True),
    ParamSpec('wheel_mode.q_yaw', [5.0, 20.0],
              'LQR yaw weights: heading error [1/rad^2], yaw-rate error [s^2/rad^2]',
              0.0, 1e8, True),
    ParamSpec('wheel_mode.r_yaw', 0.01, '[1/(N m)^2] LQR weight of the differential torque',
              1e-8, 1e6, True),
    ParamSpec('wheel_mode.accel_max', 1.0, '[m/s^2] bound on the reference acceleration '
              '(the lean and torque headroom may bound it lower)', 0.01, 20.0, True),
    ParamSpec('wheel_mode.yaw_accel_max', 4.0, '[rad/s^2] bound on the reference yaw '
              'acceleration', 0.01, 100.0, True),
    ParamSpec('wheel_mode.jerk_max', 2.0, '[m/s^3] the reference acceleration changes no '
              'faster (the lean feed-forward follows it)', 0.01, 1000.0, True),
    ParamSpec('wheel_mode.stop_jerk', 1.5, '[m/s^3] jerk bound of the stop to rest (the '
              "time-optimal brake of to_leg_wheel's slow, within accel_max and this; at most "
              'jerk_max)', 0.01, 1000.0, True),
    ParamSpec('wheel_mode.speed_time_constant', 0.5, '[s] the reference speed approaches the '
              'command with this time constant (within the acceleration bound)',
              0.01, 10.0, True),
    ParamSpec('wheel_mode.lean_max_deg', 4.0, '[deg] largest steady lean the acceleration '
              'feed-forward may ask for (bounds the acceleration, Eq. B-4)', 0.1, 30.0, True),
    ParamSpec('wheel_mode.speed_max', 2.5, '[m/s] largest reference speed in wheel mode',
              0.0, 20.0, True),
    ParamSpec('wheel_mode.yaw_rate_max', 2.5, '[rad/s] largest reference yaw rate in wheel '
              'mode', 0.0, 50.0, True),
    ParamSpec('wheel_mode.torque_headroom', 0.6, '[-] fraction of the wheel torque limit the '
              'acceleration feed-forward may use (the rest balances)', 0.05, 1.0, True),
    ParamSpec('wheel_mode.speed_headroom', 0.8, '[-] fraction of the wheel speed limit the '
              'reference may use (the rest balances)', 0.05, 1.0, True),
    ParamSpec('wheel_mode.trim_gain', 0.3, '[1/s] rate of the balance-pitch trim (0: off)',
              0.0, 10.0, True),
    ParamSpec('wheel_mode.trim_max_deg', 20.0, '[deg] bound on the balance-pitch trim',
              0.0, 45.0, True),
    ParamSpec('wheel_mode.position_error_max', 0.5, '[m] bound on the position error state '
              '(anti-windup)', 0.01, 100.0, True),
    ParamSpec('wheel_mode.counterweight_max', 0.042, '[m] largest forward / backward shift of '
              'the centre of mass the tucked legs may give while accelerating (Eq. B-5; 0: '
              'off, the body leans alone)', 0.0, 0.2, True),
    ParamSpec('wheel_mode.counterweight_speed', 3.0, '[rad/s] hip rate of the counterweight '
              'legs', 0.01, 10.0, True),
    ParamSpec('wheel_mode.replan_speed_error', 0.15, '[m/s] measured speed this far from the '
              'steady reference (a push): the reference restarts from the measured speed '
              '(0: off)', 0.0, 10.0, True),
)


def _default(name: str) -> Any:
    return default_of(WHEEL_MODE_PARAMETERS, name)


@dataclass(frozen=True)
class BalanceParams:
    """The balance law's settings (``wheel_mode.*`` of :data:`WHEEL_MODE_PARAMETERS`)."""

    control_period: float = _default('wheel_mode.control_period')          # [s]
    q_balance: tuple[float, ...] = _default('wheel_mode.q_balance')
    r_balance: float = _default('wheel_mode.r_balance')
    q_yaw: tuple[float, ...] = _default('wheel_mode.q_yaw')
    r_yaw: float = _default('wheel_mode.r_yaw')
    accel_max: float = _default('wheel_mode.accel_max')                    # [m/s^2]
    yaw_accel_max: float = _default('wheel_mode.yaw_accel_max')            # [rad/s^2]
    jerk_max: float = _default('wheel_mode.jerk_max')                      # [m/s^3]
    stop_jerk: float = _default('wheel_mode.stop_jerk')                    # [m/s^3]
    speed_time_constant: float = _default('wheel_mode.speed_time_constant')   # [s]
    lean_max_deg: float = _default('wheel_mode.lean_max_deg')              # [deg]
    speed_max: float = _default('wheel_mode.speed_max')                    # [m/s]
    yaw_rate_max: float = _default('wheel_mode.yaw_rate_max')              # [rad/s]
    torque_headroom: float = _default('wheel_mode.torque_headroom')        # [-]
    speed_headroom: float = _default('wheel_mode.speed_headroom')          # [-]
    trim_gain: float = _default('wheel_mode.trim_gain')                    # [1/s]
    trim_max_deg: float = _default('wheel_mode.trim_max_deg')              # [deg]
    position_error_max: float = _default('wheel_mode.position_error_max')  # [m]
    counterweight_max: float = _default('wheel_mode.counterweight_max')    # [m]
    counterweight_speed: float = _default('wheel_mode.counterweight_speed')   # [rad/s]
    replan_speed_error: float = _default('wheel_mode.replan_speed_error')  # [m/s]

    def __post_init__(self) -> None:
        """Validate: four pitch and two yaw weights >= 0, positive periods and bounds."""
        require(len(self.q_balance) == 4 and all(math.isfinite(q) and q >= 0.0
                                                 for q in self.q_balance),
                f'wheel_mode.q_balance must be four weights >= 0, got {self.q_balance!r}')
        require(len(self.q_yaw) == 2 and all(math.isfinite(q) and q >= 0.0 for q in self.q_yaw),
                f'wheel_mode.q_yaw must be two weights >= 0, got {self.q_yaw!r}')
        for key in ('control_period', 'r_balance', 'r_yaw', 'accel_max', 'yaw_accel_max',
                    'jerk_max', 'stop_jerk', 'speed_time_constant', 'lean_max_deg',
                    'torque_headroom', 'speed_headroom', 'position_error_max',
                    'counterweight_speed'):
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0.0,
                    f'wheel_mode.{key} must be > 0, got {value!r}')
        require(self.stop_jerk <= self.jerk_max,
                f'wheel_mode.stop_jerk {self.stop_jerk!r} must be at most jerk_max '
                f'{self.jerk_max!r} (the bounds the reference keeps)')
        for key in ('counterweight_max', 'replan_speed_error'):
            value = getattr(self, key)
            require(math.isfinite(value) and value >= 0.0,
                    f'wheel_mode.{key} must be >= 0, got {value!r}')


def balance_from_params(params: Mapping[str, Any]) -> BalanceParams:
    """Build :class:`BalanceParams` from a nested ``/**`` section (its ``wheel_mode`` block)."""
    block = params.get('wheel_mode', {})
    require(isinstance(block, Mapping), f'wheel_mode must be a mapping, got {block!r}')
    names = {spec.name for spec in WHEEL_MODE_PARAMETERS}
    mine = {k: v for k, v in flatten(block, 'wheel_mode.').items() if k in names}
    checked = check_values(WHEEL_MODE_PARAMETERS, mine, 'wheel_mode')
    return BalanceParams(**{f.name: _tuple(checked[f'wheel_mode.{f.name}'])
                            for f in fields(BalanceParams)})


def _tuple(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


@dataclass(frozen=True)
class PendulumModel:
    """The wheeled pendulum of (B-1)-(B-3): the tucked robot as body + two wheels."""

    mass: float               # [kg] M: body and legs (everything but the wheels)
    com: tuple[float, float]  # [m] (x, z) of their centre of mass in base_link
    pitch_inertia: float      # [kg m^2] J: about the wheel axle
    wheel_mass: float         # [kg] m_w, each wheel
    wheel_inertia: float      # [kg m^2] I_w, each wheel about its axle
    wheel_radius: float       # [m] r
    tread: float              # [m] b
    yaw_inertia: float        # [kg m^2] I_z: the whole robot about the vertical through the axle

    @property
    def balance_pitch(self) -> float:
        """Balance pitch theta_0 [rad]: the centre of mass straight over (or under) the axle."""
        cx, cz = self.com
        if cz == 0.0:
            require(cx == 0.0, f'centre of mass at axle height {cx:+.3f} m off the axle: no '
                    'balance pitch near level')
            return 0.0
        return math.atan(-cx / cz)

    @property
    def com_height(self) -> float:
        """Signed distance l [m] of the centre of mass from the axle (> 0: above)."""
        cx, cz = self.com
        return math.copysign(math.hypot(cx, cz), cz) if cz != 0.0 else 0.0

    @property
    def forward_mass(self) -> float:
        """Forward inertia M + 2 m_w + 2 I_w / r^2 [kg] of (B-1)."""
        r = self.wheel_radius
        return self.mass + 2.0 * self.wheel_mass + 2.0 * self.wheel_inertia / (r * r)

    def pitch_system(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous ``A`` (4x4), ``B`` (4x1) of (B-1, B-2); state (theta, theta', p, v)."""
        r, m, l_ = self.wheel_radius, self.mass, self.com_height
        mass_matrix = np.array([[self.forward_mass, m * l_], [m * l_, self.pitch_inertia]])
        inv = np.linalg.inv(mass_matrix)      # rows: x'', theta''
        mgl = m * GRAVITY * l_
        torque = inv @ np.array([1.0 / r, -1.0])
        a = np.zeros((4, 4))
        a[0, 1] = 1.0
        a[1, 0] = inv[1, 1] * mgl
        a[2, 3] = 1.0
        a[3, 0] = inv[0, 1] * mgl
        b = np.array([[0.0], [torque[1]], [0.0], [torque[0]]])
        return a, b

    def yaw_system(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous ``A`` (2x2), ``B`` (2x1) of (B-3); state (yaw error, yaw-rate error)."""
        r, b = self.wheel_radius, self.tread
        inertia = self.yaw_inertia + self.wheel_inertia * b * b / (2.0 * r * r)
        return np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [b / (2.0 * r * inertia)]])

    def yaw_torque(self, alpha: float) -> float:
        """Differential torque [N m] of a yaw acceleration ``alpha`` [rad/s^2] (B-3)."""
        _, b = self.yaw_system()
        return alpha / float(b[1, 0])

    def acceleration_torque(self, accel: float) -> float:
        """Return u_a [N m], the summed torque of a steady forward acceleration (B-4)."""
        return self.wheel_radius * self.forward_mass * accel

    def shift_per_accel(self) -> float:
        """Return x_c / a [m s^2/m] of (B-5): the CoM shift that holds ``a`` with no lean."""
        return (self.mass * self.com_height + self.wheel_radius * self.forward_mass) / (
            self.mass * GRAVITY)

    def lean_per_accel(self) -> float:
        """Return theta_a / a [rad s^2/m] of (B-4); inf with the centre of mass on the axle."""
        mgl = self.mass * GRAVITY * self.com_height
        if abs(mgl) < NEUTRAL_MGL:
            return math.inf
        return (self.mass * self.com_height + self.wheel_radius * self.forward_mass) / mgl


@dataclass(frozen=True)
class Counterweight:
    """
    The tucked legs as a counterweight (Eq. B-5): every leg joint moved along one path.

    The path is ``q(s) = clip(tuck + s d)``, ``d`` the gradient of the body-and-legs centre of
    mass's forward position over the twelve leg joints at the tuck (from the URDF), scaled so
    its largest entry is 1 (front and rear legs, left and right, move opposite ways; the
    sideways and vertical shifts cancel by symmetry), clipped to the joint ranges.  ``table``
    holds the exact forward shift ``x(s)`` [m] along the clipped path (:func:`pendulum_model`
    at each ``s``), monotonic; the goal of a shift is its inverse, the measured shift reads
    ``s`` from each leg's leading joint (its largest ``|d|``).  The ranges it is clipped to are
    the joints' own less :data:`LIMIT_MARGIN` at either end.
    """

    tuck: tuple[tuple[float, float, float], ...]        # [rad] per leg (yaw, hip, knee)
    direction: tuple[tuple[float, float, float], ...]   # d, per leg
    limits: tuple[tuple[tuple[float, float], ...], ...]   # [rad] per leg, per joint (inside)
    table_s: tuple[float, ...]      # [rad] path parameter, increasing
    table_x: tuple[float, ...]      # [m] forward CoM shift at table_s, increasing

    @property
    def shift_max(self) -> float:
        """Return the largest forward shift [m] of the table (its backward one is -that)."""
        return min(self.table_x[-1], -self.table_x[0])

    def goals(self, shift: float) -> list[tuple[float, float, float]]:
        """Return the leg joint goals [rad] that shift the centre of mass by ``shift`` [m]."""
        return _path(self.tuck, self.direction, self.limits,
                     _interpolate(shift, self.table_x, self.table_s))

    def shift_of(self, angles: Sequence[Sequence[float]]) -> float:
        """Return the forward shift [m] of the measured leg ``angles`` (config order)."""
        total = 0.0
        for q, tuck, d in zip(angles, self.tuck, self.direction, strict=True):
            i = max(range(3), key=lambda j: abs(d[j]))
            total += (q[i] - tuck[i]) / d[i]
        return _interpolate(total / len(self.tuck), self.table_s, self.table_x)


def _interpolate(value: float, xs: Sequence[float], ys: Sequence[float]) -> float:
    """Piecewise-linear ``y(value)`` over increasing ``xs``, held at the ends."""
    if value <= xs[0]:
        return ys[0]
    if value >= xs[-1]:
        return ys[-1]
    i = bisect.bisect_right(xs, value) - 1
    f = (value - xs[i]) / (xs[i + 1] - xs[i])
    return ys[i] + f * (ys[i + 1] - ys[i])


def counterweight(robot: RobotGeometry, urdf: str, positions: Mapping[str, float],
                  s_max: float = 0.9, points: int = 19, probe: float = 0.05,
                  margin: float = LIMIT_MARGIN) -> Counterweight:
    """
    Build the :class:`Counterweight` of the tucked pose ``positions`` (every leg joint named).

    ``s_max`` [rad]: the path's extent (its leading joints move at most this far);
    ``points``: the table's size; ``probe`` [rad]: the central difference of the gradient;
    ``margin`` [rad]: the path stays this far inside each joint's range.
    """
    kins = robot_kinematics(robot)

    def com_x(moved: Mapping[str, float]) -> float:
        return pendulum_model(robot, urdf, moved).com[0]

    grad: dict[str, float] = {}
    for kin in kins:
        for name in kin.joint_names:
            plus, minus = dict(positions), dict(positions)
            plus[name] += probe
            minus[name] -= probe
            grad[name] = (com_x(plus) - com_x(minus)) / (2.0 * probe)
    top = max(abs(g) for g in grad.values())
    require(top > 0.0, 'the tucked legs do not move the centre of mass')
    tuck = tuple(_triple(positions[n] for n in k.joint_names) for k in kins)
    direction = tuple(_triple(grad[n] / top for n in k.joint_names) for k in kins)
    limits = tuple(tuple((lo + margin, hi - margin) for lo, hi in k.limits) for k in kins)
    table_s = tuple(s_max * (2.0 * i / (points - 1) - 1.0) for i in range(points))
    table_x = []
    for s in table_s:
        moved = dict(positions)
        for kin, q in zip(kins, _path(tuck, direction, limits, s), strict=True):
            moved.update(zip(kin.joint_names, q, strict=True))
        table_x.append(com_x(moved) - com_x(positions))
    require(all(b > a for a, b in zip(table_x[:-1], table_x[1:], strict=True)),
            'the counterweight path does not move the centre of mass monotonically')
    return Counterweight(tuck=tuck, direction=direction, limits=limits, table_s=table_s,
                         table_x=tuple(table_x))


def _path(tucks: Sequence[Sequence[float]], directions: Sequence[Sequence[float]],
          limits: Sequence[Sequence[tuple[float, float]]], s: float
          ) -> list[tuple[float, float, float]]:
    """Return the clipped path's joint angles [rad] at ``s`` [rad], per leg."""
    out = []
    for tuck, d, lim in zip(tucks, directions, limits, strict=True):
        q = [min(max(t + s * di, lo), hi) for t, di, (lo, hi) in zip(tuck, d, lim, strict=True)]
        out.append((q[0], q[1], q[2]))
    return out


def _triple(values: Iterable[float]) -> tuple[float, float, float]:
    a, b, c = values
    return (float(a), float(b), float(c))


def tucked_positions(robot: RobotGeometry, hip: float, knee: float) -> dict[str, float]:
    """Joint angles of the tucked pose: each leg at its stance yaw, ``hip`` and ``knee``."""
    positions = {}
    for kin, target in zip(robot_kinematics(robot), stance(robot), strict=True):
        yaw = kin.inverse(*ik_point(target, robot)).q[0]
        for name, q in zip(kin.joint_names, (yaw, hip, knee), strict=True):
            positions[name] = q
    return positions


def pendulum_model(robot: RobotGeometry, urdf: str,
                   positions: Mapping[str, float]) -> PendulumModel:
    """
    Build the :class:`PendulumModel` of the URDF ``urdf`` at the joint angles ``positions``.

    Every link but the wheels' is one rigid body (the body and the tucked legs) about the
    axle (base_link's origin); the wheel links give ``m_w`` and ``I_w``.
    """
    links = link_masses(urdf, positions)
    wheel_links = [f'{name}_link' for name in WHEEL_NAMES]
    rigid = [b for name, b in links.items() if name not in wheel_links]
    body = composite(rigid)
    wheel = links[wheel_links[0]]
    everything = composite(rigid + [links[name] for name in wheel_links])
    origin = (0.0, 0.0, 0.0)      # base_link's origin: the wheel-axle midpoint
    return PendulumModel(
        mass=body.mass, com=(float(body.com[0]), float(body.com[2])),
        pitch_inertia=float(body.inertia_about(origin)[1, 1]),
        wheel_mass=wheel.mass, wheel_inertia=float(wheel.inertia[1, 1]),
        wheel_radius=robot.wheel_radius, tread=robot.tread,
        yaw_inertia=float(everything.inertia_about(origin)[2, 2]))


def discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation of ``s' = A s + B u`` at period ``dt``."""
    import scipy.linalg     # here: the parameters above are read without scipy
    n, m = a.shape[0], b.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    exp = scipy.linalg.expm(block * dt)
    return exp[:n, :n], exp[:n, n:]


def dlqr(ad: np.ndarray, bd: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Discrete LQR gain ``K`` (u = -K s) from ``scipy.linalg.solve_discrete_are``."""
    import scipy.linalg
    p = scipy.linalg.solve_discrete_are(ad, bd, q, r)
    return np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad)


@dataclass(frozen=True)
class BalanceGains:
    """The discrete systems and LQR gains, computed once (:func:`balance_gains`)."""

    dt: float
    pitch_a: np.ndarray     # discrete (4x4), (4x1)
    pitch_b: np.ndarray
    pitch_k: np.ndarray     # (4,) u = u_ff - K s
    yaw_a: np.ndarray       # discrete (2x2), (2x1)
    yaw_b: np.ndarray
    yaw_k: np.ndarray       # (2,)

    def closed_loop_poles(self) -> tuple[np.ndarray, np.ndarray]:
        """Eigenvalues of ``A_d - B_d K`` (pitch, yaw); all inside the unit circle."""
        return (np.linalg.eigvals(self.pitch_a - self.pitch_b @ self.pitch_k[None, :]),
                np.linalg.eigvals(self.yaw_a - self.yaw_b @ self.yaw_k[None, :]))


def balance_gains(model: PendulumModel, params: BalanceParams) -> BalanceGains:
    """Discretise (B-1)-(B-3) at the control period and solve both discrete LQRs."""
    dt = params.control_period
    pa, pb = discretise(*model.pitch_system(), dt)
    ya, yb = discretise(*model.yaw_system(), dt)
    pk = dlqr(pa, pb, np.diag(params.q_balance), np.array([[params.r_balance]]))
    yk = dlqr(ya, yb, np.diag(params.q_yaw), np.array([[params.r_yaw]]))
    return BalanceGains(dt=dt, pitch_a=pa, pitch_b=pb, pitch_k=pk[0], yaw_a=ya, yaw_b=yb,
                        yaw_k=yk[0])


def reference_bounds(robot: RobotGeometry, model: PendulumModel,
                     params: BalanceParams) -> ReferenceBounds:
    """
    Return the reference's bounds of ``model``: acceleration, speeds, wheel speed headroom.

    The acceleration is the smallest of ``accel_max``, the torque headroom's
    (``|u_a| <= torque_headroom`` x twice the wheel torque limit) and the lean and legs'
    together (``|l| lean_max_deg + counterweight_max >= |x_c / a| a``, B-5).
    """
    headroom = params.torque_headroom * 2.0 * robot.joint_torque_max[3]
    bounds = [params.accel_max, headroom / abs(model.acceleration_torque(1.0))]
    shift_gain = model.shift_per_accel()       # [m s^2/m]
    reach = params.counterweight_max + (
        0.0 if not math.isfinite(model.lean_per_accel()) else
        math.radians(params.lean_max_deg) * abs(model.com_height))
    bounds.append(reach / abs(shift_gain) if shift_gain != 0.0 else math.inf)
    return ReferenceBounds(
        accel_limit=min(bounds),
        yaw_accel_limit=min(params.yaw_accel_max, headroom / abs(model.yaw_torque(1.0))),
        speed_max=params.speed_max, yaw_rate_max=params.yaw_rate_max,
        wheel_rate_limit=params.speed_headroom * robot.joint_speed_max[3],
        wheel_radius=model.wheel_radius, half_tread=0.5 * model.tread)


class BalanceLaw:
    """The law of the module docstring, stepped once per ``control_period``."""

    def __init__(self, robot: RobotGeometry, model: PendulumModel,
                 params: BalanceParams) -> None:
        """Compute the gains (once) and the reference bounds of ``model``."""
        self.robot = robot
        self.model = model
        self.params = params
        self.gains = balance_gains(model, params)
        self.tau_max = robot.joint_torque_max[3]
        self.bounds = reference_bounds(robot, model, params)
        self.accel_limit = self.bounds.accel_limit         # [m/s^2]
        self.yaw_accel_limit = self.bounds.yaw_accel_limit   # [rad/s^2]
        self.shift_gain = model.shift_per_accel()       # [m s^2/m]
        lean = model.lean_per_accel()
        neutral = not math.isfinite(lean)
        self.lean_gain = 0.0 if neutral else lean
        self.inverse_height = 0.0 if neutral else 1.0 / model.com_height   # [1/m]
        self.stepper = BalanceStep(self._step_constants(), self.bounds)   # its state

    def reset(self, v: float = 0.0, omega: float = 0.0) -> None:
        """Start from rest (or ``v``, ``omega``): no position error, no trim, no acceleration."""
        self.stepper.reset(v, omega)

    def speed_bounds(self, v: float, omega: float) -> tuple[float, float]:
        """Clamp a command to the mode's speeds and the wheel speed headroom (one scale)."""
        return self.bounds.speed_bounds(v, omega)

    def step(self, measured: BalanceInput, cmd_v: float, cmd_omega: float,
             trim: bool = True, stop: bool = False) -> BalanceOutput:
        """One period (:meth:`chariot_model.balance_step.BalanceStep.step`): the wheel torques."""
        return self.stepper.step(measured, cmd_v, cmd_omega, trim, stop)

    def _step_constants(self) -> StepConstants:
        """
        Return the step's constants: the same float64 values it used to compute.

        The gains as Python floats (numpy's scalar arithmetic is the same IEEE arithmetic at
        many times the cost); ``model.acceleration_torque(a)`` is ``(r M') a`` and
        ``model.yaw_torque(a)`` is ``a / b`` with ``b`` of ``model.yaw_system()`` (B-3), whose
        arrays are no longer built every period.
        """
        p, g, model = self.params, self.gains, self.model
        k = g.pitch_k.tolist()
        return StepConstants(
            dt=g.dt, time_constant=max(p.speed_time_constant, g.dt),
            accel_limit=self.accel_limit, yaw_accel_limit=self.yaw_accel_limit,
            jerk_step=p.jerk_max * g.dt, stop_jerk=p.stop_jerk,
            stop_jerk_step=p.stop_jerk * g.dt,
            stop_keep=max(0.0, 1.0 - g.dt / STOP_LEAK), wheel_radius=model.wheel_radius,
            tread_twice_half=2.0 * (0.5 * model.tread), position_error_max=p.position_error_max,
            pitch_k=(k[0], k[1], k[2], k[3]), trim_learns=p.trim_gain > 0.0 and k[0] != 0.0,
            trim_gain=p.trim_gain, trim_max=math.radians(p.trim_max_deg),
            counterweight_max=p.counterweight_max, shift_gain=self.shift_gain,
            replan_speed_error=p.replan_speed_error,
            balance_pitch=model.balance_pitch, lean_gain=self.lean_gain,
            inverse_height=self.inverse_height,
            accel_torque=model.wheel_radius * model.forward_mass,
            yaw_k=(float(g.yaw_k[0]), float(g.yaw_k[1])),
            yaw_accel_per_torque=float(model.yaw_system()[1][1, 0]), tau_max=self.tau_max)
