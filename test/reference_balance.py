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
BalanceLaw.step exactly as chariot_model/balance.py computed it before its cost was cut.

Kept as the oracle of test_balance_step.py: the cheaper step (issue 19, bench_hw's balance-law
cost) must return the very same BalanceOutput (every float bit) and leave the same state for
any input, not only on recorded runs.  The body is the old method's, ``self`` read as ``law``,
with the push's reference restart (``replan_speed_error``) as it was written before the cut,
and the state read from where it lives now (``law.stepper``).  The stop (``stop`` true:
to_leg_wheel's ``slow``, issue 19's reference at rest in finite time) is written here as plainly,
from docs/wheel-mode.md ("Each transition's time"), as the oracle of the compiled step's.
"""

from __future__ import annotations

import math

from chariot_model.balance import BalanceInput, BalanceLaw, BalanceOutput
from chariot_model.balance_step import PUSH_RISE, REPLAN_HOLD, STEADY_ACCEL, STEADY_YAW, \
    STOP_LEAK


def reference_step(law: BalanceLaw, measured: BalanceInput, cmd_v: float, cmd_omega: float,
                   trim: bool = True, stop: bool = False) -> BalanceOutput:
    """One period of ``law`` as the old ``BalanceLaw.step`` (its state ``law.stepper`` updated)."""
    p, g, model = law.params, law.gains, law.model
    state = law.stepper
    dt = g.dt
    if not (math.isfinite(cmd_v) and math.isfinite(cmd_omega)):
        cmd_v, cmd_omega = 0.0, 0.0
    cmd_v, cmd_omega = law.speed_bounds(cmd_v, cmd_omega)
    # measurements: axle speed (wheel rates are relative to the body) and yaw rate
    r, half = model.wheel_radius, 0.5 * model.tread
    left, right = measured.wheel_rates
    v = r * (0.5 * (left + right) + measured.pitch_rate)
    omega = r * (right - left) / (2.0 * half)
    # a push: the reference restarts from the measured speed
    error = abs(v - state.v_ref)
    steady = abs(state.accel_ref) <= STEADY_ACCEL
    if steady and error <= 0.5 * p.replan_speed_error:     # tracking
        state._tracked_for += dt
        state._tracked, state._off_for = state._tracked_for, 0.0
    else:
        state._tracked_for = 0.0
        state._off_for += dt
    if p.replan_speed_error > 0.0 and steady and not stop and math.isfinite(v) and \
            error > p.replan_speed_error and state._tracked >= REPLAN_HOLD and \
            state._off_for <= PUSH_RISE:
        state.v_ref, state.accel_ref = v, 0.0
        state.replans += 1
        state._tracked = 0.0
    step = p.jerk_max * dt
    if stop:
        # the time-optimal brake: at most one jerk step (stop_jerk) towards the largest
        # braking whose release at stop_jerk still ends at zero speed; the last period stops
        # exactly
        brake = p.stop_jerk * dt
        if abs(state.v_ref) <= brake * dt and abs(state.accel_ref + state.v_ref / dt) <= brake:
            state.v_ref, state.accel_ref = 0.0, -state.v_ref / dt
        else:
            half = 0.5 * brake
            reach = math.sqrt(half * half + 2.0 * p.stop_jerk * abs(state.v_ref)) - half
            want = min(max(-reach if state.v_ref > 0.0 else reach, -law.accel_limit),
                       law.accel_limit)
            state.accel_ref += min(max(want - state.accel_ref, -brake), brake)
            state.v_ref += state.accel_ref * dt
        yaw_want = -state.omega_ref / dt
    else:
        # reference speed: first order towards the command, bounded acceleration and jerk
        want = (cmd_v - state.v_ref) / max(p.speed_time_constant, dt)
        want = min(max(want, -law.accel_limit), law.accel_limit)
        state.accel_ref += min(max(want - state.accel_ref, -step), step)
        state.v_ref += state.accel_ref * dt
        yaw_want = (cmd_omega - state.omega_ref) / max(p.speed_time_constant, dt)
    yaw_accel = min(max(yaw_want, -law.yaw_accel_limit), law.yaw_accel_limit)
    state.omega_ref += yaw_accel * dt
    if stop:      # the integrals leak: the reference's position no longer matters
        keep = max(0.0, 1.0 - dt / STOP_LEAK)
        state.position_error *= keep
        state.heading_error *= keep
    bound = p.position_error_max
    state.position_error = min(max(state.position_error + (v - state.v_ref) * dt, -bound), bound)
    state.heading_error = min(max(state.heading_error + (omega - state.omega_ref) * dt,
                                  -bound), bound)
    k = g.pitch_k
    # the trim learns at a steady reference only (accelerating, the feed-forward's own
    # error would be learnt as a balance pitch and unlearnt at speed)
    steady = abs(state.accel_ref) <= STEADY_ACCEL and abs(state.omega_ref) <= STEADY_YAW
    if trim and steady and p.trim_gain > 0.0 and k[0] != 0.0:
        trim_max = math.radians(p.trim_max_deg)
        # the pitch offset the position and speed terms stand for (module docstring)
        delta = -(k[2] * state.position_error + k[3] * (v - state.v_ref)) / k[0]
        state.trim = min(max(state.trim + p.trim_gain * delta * dt, -trim_max), trim_max)
    # the lean the counterweight does not give: (x_c(a) - com_shift) / l   (B-5)
    x_max = p.counterweight_max
    shift_ref = min(max(law.shift_gain * state.accel_ref, -x_max), x_max)
    pitch_ref = model.balance_pitch + state.trim + law.lean_gain * state.accel_ref - (
        law.inverse_height * measured.com_shift)
    s = (measured.pitch - pitch_ref, measured.pitch_rate, state.position_error,
         v - state.v_ref)
    u = model.acceleration_torque(state.accel_ref) - (
        k[0] * s[0] + k[1] * s[1] + k[2] * s[2] + k[3] * s[3])
    ky = g.yaw_k
    tau_d = model.yaw_torque(yaw_accel) - (
        ky[0] * state.heading_error + ky[1] * (omega - state.omega_ref))
    if not (math.isfinite(u) and math.isfinite(tau_d)):
        u, tau_d = 0.0, 0.0
    limit = law.tau_max
    raw = (0.5 * (u - tau_d), 0.5 * (u + tau_d))
    torques = (min(max(raw[0], -limit), limit), min(max(raw[1], -limit), limit))
    return BalanceOutput(torques=torques, saturated=torques != raw, v=v, omega=omega,
                         v_ref=state.v_ref, omega_ref=state.omega_ref,
                         accel_ref=state.accel_ref, pitch_ref=pitch_ref, trim=state.trim,
                         com_shift_ref=shift_ref)
