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
The balance law's period arithmetic (ROS-free, floats only): references, LQR, trim, torques.

:class:`chariot_model.balance.BalanceLaw` computes the gains once at start-up (numpy, scipy:
the model, B-1 to B-5 of its docstring) and hands them here as :class:`StepConstants`;
:class:`BalanceStep` is what runs every control period, in the bridge's 5 ms cycle and in the
sim.  It is compiled with the cycle (setup.cfg ``[chariot.compiled]``, mypyc): plain floats and
native classes, no numpy, no call out of the compiled modules.  The law itself, the reference,
the push replan and the trim are described in :mod:`chariot_model.balance`.

Imports the standard library only.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Final

STEADY_ACCEL: Final = 0.05   # [m/s^2] |reference acceleration| at most this: the trim learns
STEADY_YAW: Final = 0.2      # [rad/s] and |reference yaw rate| at most this (not in a turn)
REPLAN_HOLD: Final = 2.0     # [s] a push restarts the reference only after this long tracked
PUSH_RISE: Final = 0.5       # [s] and only when the speed error rose beyond its bound within this
STOP_LEAK: Final = 0.25      # [s] stopping, the position and heading integrals fade with this


@dataclass(frozen=True)
class BalanceInput:
    """One control period's measurements."""

    pitch: float                        # [rad] measured (IMU), about +y (nose down positive)
    pitch_rate: float                   # [rad/s] measured (IMU gyro y)
    wheel_rates: tuple[float, float]    # [rad/s] left, right, relative to the body (encoders)
    com_shift: float = 0.0              # [m] CoM shift the counterweight legs give (encoders)


@dataclass(frozen=True)
class BalanceOutput:
    """The wheel torques of one period and the law's internal references."""

    torques: tuple[float, float]   # [N m] left, right (clipped to the wheel torque limit)
    saturated: bool                # a torque was clipped
    v: float                       # [m/s] measured forward speed of the axle
    omega: float                   # [rad/s] measured yaw rate (from the wheels)
    v_ref: float                   # [m/s]
    omega_ref: float               # [rad/s]
    accel_ref: float               # [m/s^2]
    pitch_ref: float               # [rad] theta_0 + trim + lean feed-forward
    trim: float                    # [rad]
    com_shift_ref: float = 0.0     # [m] CoM shift the counterweight legs should give (B-5)


@dataclass(frozen=True)
class ReferenceBounds:
    """
    The bounds the reference (and so a command) is held to: no gains, no scipy.

    :func:`chariot_model.balance.reference_bounds` computes them from the model alone;
    :class:`BalanceStep` follows them, and the gait node reads them to bound its command
    without solving the LQR.
    """

    accel_limit: float          # [m/s^2] what the reference accelerates at (Eq. B-4, B-5)
    yaw_accel_limit: float      # [rad/s^2]
    speed_max: float            # [m/s] wheel_mode.speed_max
    yaw_rate_max: float         # [rad/s] wheel_mode.yaw_rate_max
    wheel_rate_limit: float     # [rad/s] speed_headroom x the wheel speed limit
    wheel_radius: float         # [m]
    half_tread: float           # [m]

    def speed_bounds(self, v: float, omega: float) -> tuple[float, float]:
        """Clamp a command to the mode's speeds and the wheel speed headroom (one scale)."""
        v = min(max(v, -self.speed_max), self.speed_max)
        omega = min(max(omega, -self.yaw_rate_max), self.yaw_rate_max)
        wheel = (abs(v) + abs(omega) * self.half_tread) / self.wheel_radius
        if wheel > self.wheel_rate_limit:
            scale = self.wheel_rate_limit / wheel
            v, omega = v * scale, omega * scale
        return v, omega


@dataclass(frozen=True)
class StepConstants:
    """What :meth:`BalanceStep.step` reads every period and never changes (Python floats)."""

    dt: float
    time_constant: float
    accel_limit: float
    yaw_accel_limit: float
    jerk_step: float
    stop_jerk: float
    stop_jerk_step: float
    stop_keep: float
    replan_speed_error: float
    wheel_radius: float
    tread_twice_half: float
    position_error_max: float
    pitch_k: tuple[float, float, float, float]
    trim_learns: bool
    trim_gain: float
    trim_max: float
    counterweight_max: float
    shift_gain: float
    balance_pitch: float
    lean_gain: float
    inverse_height: float
    accel_torque: float
    yaw_k: tuple[float, float]
    yaw_accel_per_torque: float
    tau_max: float


class BalanceStep:
    """The law's state and its step, once per control period (:class:`StepConstants`)."""

    v_ref: float                # [m/s] reference speed
    omega_ref: float            # [rad/s] reference yaw rate
    accel_ref: float            # [m/s^2] reference acceleration
    position_error: float       # [m] integral of the speed error (anti-windup bounded)
    heading_error: float        # [rad] integral of the yaw-rate error
    trim: float                 # [rad] balance-pitch trim
    replans: int                # reference restarts from the measured speed (pushes)
    _tracked_for: float         # [s] the speed tracked (within half the bound) so long
    _tracked: float             # [s] the last such stretch
    _off_for: float             # [s] since it ended

    def __init__(self, constants: StepConstants, bounds: ReferenceBounds) -> None:
        """Start from rest with the law's constants and its reference bounds."""
        self.constants = constants
        self.bounds = bounds
        self.reset()

    def copy(self) -> BalanceStep:
        """Return an independent copy: the same constants, bounds and state."""
        other = BalanceStep(self.constants, self.bounds)
        other.v_ref, other.omega_ref, other.accel_ref = self.v_ref, self.omega_ref, \
            self.accel_ref
        other.position_error, other.heading_error = self.position_error, self.heading_error
        other.trim, other.replans = self.trim, self.replans
        other._tracked_for, other._tracked, other._off_for = self._tracked_for, \
            self._tracked, self._off_for
        return other

    def reset(self, v: float = 0.0, omega: float = 0.0) -> None:
        """Start from rest (or ``v``, ``omega``): no position error, no trim, no acceleration."""
        self.v_ref, self.omega_ref, self.accel_ref = v, omega, 0.0
        self.position_error = 0.0
        self.heading_error = 0.0
        self.trim = 0.0
        self.replans = 0
        self._tracked_for = 0.0
        self._tracked = 0.0
        self._off_for = 0.0

    def step(self, measured: BalanceInput, cmd_v: float, cmd_omega: float,
             trim: bool = True, stop: bool = False) -> BalanceOutput:
        """
        One period: references, LQR, feed-forward, trim; the two wheel torques.

        ``trim`` false holds the trim (the feet still carry weight: nothing to learn).
        ``stop`` true brings the reference to rest in finite time whatever the command
        (:meth:`_brake`: ``to_leg_wheel``'s ``slow``); false, the reference follows the
        command (first order) and the step is what it always was, bit for bit.  Run
        once per control cycle: its constants are :attr:`constants` (Python floats), the
        state stays in locals until it is stored, and each ``min(max(x, lo), hi)`` is
        written out as comparisons (the same value, NaN and signed zeros included, without
        two calls).
        """
        c = self.constants
        if not (math.isfinite(cmd_v) and math.isfinite(cmd_omega)):
            cmd_v, cmd_omega = 0.0, 0.0
        cmd_v, cmd_omega = self.bounds.speed_bounds(cmd_v, cmd_omega)
        dt, time_constant, accel_limit, yaw_accel_limit = c.dt, c.time_constant, \
            c.accel_limit, c.yaw_accel_limit
        # measurements: axle speed (wheel rates are relative to the body) and yaw rate
        r = c.wheel_radius
        left, right = measured.wheel_rates
        v = r * (0.5 * (left + right) + measured.pitch_rate)
        omega = r * (right - left) / c.tread_twice_half
        v_ref, accel_ref, omega_ref = self.v_ref, self.accel_ref, self.omega_ref
        # a push: the reference restarts from the measured speed (the position need not
        # return), and slows to the command at the mode's bounded acceleration, where the
        # counterweight brakes with the lean (Eq. B-5) instead of the lean alone; not while
        # stopping (the brake's own start lags the body: no push)
        replan = c.replan_speed_error
        error = abs(v - v_ref)
        steady = abs(accel_ref) <= STEADY_ACCEL
        if steady and error <= 0.5 * replan:     # tracking
            self._tracked_for += dt
            self._tracked, self._off_for = self._tracked_for, 0.0
        else:
            self._tracked_for = 0.0
            self._off_for += dt
        if replan > 0.0 and steady and not stop and math.isfinite(v) and error > replan and \
                self._tracked >= REPLAN_HOLD and self._off_for <= PUSH_RISE:
            v_ref, accel_ref = v, 0.0
            self.replans += 1
            self._tracked = 0.0
        if stop:
            v_ref, accel_ref = self._brake(v_ref, accel_ref)
            yaw_want = -omega_ref / dt          # at rest within one period if the bound allows
        else:
            # reference speed: first order towards the command, bounded acceleration and jerk
            want = (cmd_v - v_ref) / time_constant
            want = -accel_limit if want < -accel_limit else accel_limit if \
                want > accel_limit else want
            jerk = c.jerk_step
            change = want - accel_ref
            accel_ref += -jerk if change < -jerk else jerk if change > jerk else change
            v_ref += accel_ref * dt
            yaw_want = (cmd_omega - omega_ref) / time_constant
        yaw_accel = -yaw_accel_limit if yaw_want < -yaw_accel_limit else yaw_accel_limit if \
            yaw_want > yaw_accel_limit else yaw_want
        omega_ref += yaw_accel * dt
        bound = c.position_error_max
        position_error, heading_error = self.position_error, self.heading_error
        if stop:
            # stopping, the reference's position no longer matters: the integrals leak (a
            # position lagged while turning would otherwise be driven back to at rest)
            keep = c.stop_keep
            position_error, heading_error = position_error * keep, heading_error * keep
        position_error = position_error + (v - v_ref) * dt
        position_error = -bound if position_error < -bound else bound if position_error > bound \
            else position_error
        heading_error = heading_error + (omega - omega_ref) * dt
        heading_error = -bound if heading_error < -bound else bound if heading_error > bound \
            else heading_error
        k0, k1, k2, k3 = c.pitch_k
        # the trim learns at a steady reference only (accelerating, the feed-forward's own
        # error would be learnt as a balance pitch and unlearnt at speed; turning, the turn's
        # own pitch disturbance, and the robot crept on it once straight or stopping)
        steady = abs(accel_ref) <= STEADY_ACCEL and abs(omega_ref) <= STEADY_YAW
        trim_value = self.trim
        if trim and steady and c.trim_learns:
            trim_max = c.trim_max
            # the pitch offset the position and speed terms stand for (module docstring)
            delta = -(k2 * position_error + k3 * (v - v_ref)) / k0
            trim_value = min(max(trim_value + c.trim_gain * delta * dt, -trim_max), trim_max)
        # the lean the counterweight does not give: (x_c(a) - com_shift) / l   (B-5)
        x_max = c.counterweight_max
        shift_ref = c.shift_gain * accel_ref
        shift_ref = -x_max if shift_ref < -x_max else x_max if shift_ref > x_max else shift_ref
        pitch_ref = c.balance_pitch + trim_value + c.lean_gain * accel_ref - (
            c.inverse_height * measured.com_shift)
        pitch_rate = measured.pitch_rate
        u = c.accel_torque * accel_ref - (
            k0 * (measured.pitch - pitch_ref) + k1 * pitch_rate + k2 * position_error
            + k3 * (v - v_ref))
        ky0, ky1 = c.yaw_k
        tau_d = yaw_accel / c.yaw_accel_per_torque - (
            ky0 * heading_error + ky1 * (omega - omega_ref))
        if not (math.isfinite(u) and math.isfinite(tau_d)):
            u, tau_d = 0.0, 0.0
        self.v_ref, self.accel_ref, self.omega_ref = v_ref, accel_ref, omega_ref
        self.position_error, self.heading_error, self.trim = position_error, heading_error, \
            trim_value
        limit = c.tau_max
        raw0, raw1 = 0.5 * (u - tau_d), 0.5 * (u + tau_d)
        torques = (-limit if raw0 < -limit else limit if raw0 > limit else raw0,
                   -limit if raw1 < -limit else limit if raw1 > limit else raw1)
        return BalanceOutput(torques=torques, saturated=torques != (raw0, raw1), v=v,
                             omega=omega, v_ref=v_ref, omega_ref=omega_ref,
                             accel_ref=accel_ref, pitch_ref=pitch_ref, trim=trim_value,
                             com_shift_ref=shift_ref)

    def _brake(self, v_ref: float, accel_ref: float) -> tuple[float, float]:
        """
        Return the reference (speed, acceleration) one period on along its braking path.

        The time-optimal path to rest within ``accel_limit`` and ``stop_jerk`` S (at most
        ``jerk_max``: the bounds the reference always keeps): the acceleration moves by at
        most one jerk step ``j = S dt`` towards the largest braking that still lets a
        release at ``S`` end at zero speed.  Released from ``a`` over whole periods the
        speed changes by ``-a^2 / (2 S) + |a| dt / 2``; so at speed ``v`` the braking may
        reach ``m = sqrt((j/2)^2 + 2 S |v|) - j/2`` (the root of
        ``|v| = m dt + m^2 / (2 S) - m dt / 2``: this period's travel and the release's).
        The last period stops exactly: once ``|v| <= j dt`` and ``-v / dt`` is within one
        jerk step, the acceleration is ``-v / dt`` and the speed 0 (then the acceleration
        returns to 0 by one step).  From ``v`` (at ``a = 0``) at rest after about
        ``v / accel_limit + accel_limit / S`` (``2 sqrt(v / S)`` below
        ``accel_limit^2 / S``), never asymptotically.
        """
        c = self.constants
        dt, jerk = c.dt, c.stop_jerk_step
        if -jerk * dt <= v_ref <= jerk * dt and -jerk <= accel_ref + v_ref / dt <= jerk:
            return 0.0, -v_ref / dt
        half = 0.5 * jerk
        reach = math.sqrt(half * half + 2.0 * c.stop_jerk * abs(v_ref)) - half
        limit = c.accel_limit
        want = -reach if v_ref > 0.0 else reach
        want = -limit if want < -limit else limit if want > limit else want
        change = want - accel_ref
        accel_ref += -jerk if change < -jerk else jerk if change > jerk else change
        return v_ref + accel_ref * dt, accel_ref
