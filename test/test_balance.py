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
The balance law (chariot_model/balance.py): model, gains, bounds, trim.

The model comes from the URDF at the tucked pose; the gains from scipy's discrete Riccati
solver.  The closed loop must be stable with the centre of mass above and below the axle, the
gains must be the LQR of the discretised model (recomputed here by iterating the Riccati
difference equation, independently of scipy), the command is bounded before the wheels
saturate, and the trim finds the balance pitch of a plant whose centre of mass is not where
the model puts it (the plant here: the exact discrete model with a shifted centre of mass).
"""

from __future__ import annotations

from dataclasses import replace
import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from chariot_gait.config import load_config
from chariot_model.balance import (BalanceInput, BalanceLaw, BalanceParams, counterweight,
                                   discretise, LIMIT_MARGIN, pendulum_model, PendulumModel,
                                   reference_bounds, tucked_positions)
from chariot_model.balance_step import BalanceStep, REPLAN_HOLD
from chariot_model.kinematics import robot_kinematics
from chariot_model.mass_properties import composite, link_masses
from chariot_model.urdf import build_urdf, MassModel

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'


@pytest.fixture(scope='module')
def config():  # noqa: ANN201
    return load_config(CONFIG)


def model_at(config, hip: float, knee: float, masses: MassModel | None = None  # noqa: ANN001
             ) -> PendulumModel:
    robot = config.robot
    return pendulum_model(robot, build_urdf(robot, masses),
                          tucked_positions(robot, hip, knee))


def test_the_urdf_masses_add_up(config) -> None:  # noqa: ANN001
    """Every link's mass is read; the whole robot weighs robot.mass."""
    links = link_masses(build_urdf(config.robot))
    assert composite(links.values()).mass == pytest.approx(config.robot.mass)
    assert {'base_link', 'wheel_left_link', 'wheel_right_link'} <= set(links)


def test_the_default_tuck_puts_the_centre_of_mass_above_the_axle(config) -> None:  # noqa: ANN001
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    assert m.mass == pytest.approx(config.robot.mass - 2 * m.wheel_mass)
    assert 0.03 < m.com_height < 0.2
    assert abs(m.balance_pitch) < 1e-4      # symmetric legs: the CoM over the axle
    assert m.pitch_inertia > m.mass * m.com_height ** 2    # about the axle: plus its own


@pytest.mark.parametrize('hip, knee, above', [(-1.4, 0.3, True), (0.9, 1.2, False)])
def test_closed_loop_is_stable_above_and_below(config, hip: float, knee: float,  # noqa: ANN001
                                               above: bool) -> None:
    """Eigenvalues of A_d - B_d K inside the unit circle, the CoM above or below the axle."""
    m = model_at(config, hip, knee)
    assert bool(m.com_height > 0.0) == above
    a, _ = m.pitch_system()
    assert bool(a[1, 0] > 0.0) == above        # inverted: unstable open loop; hanging: stable
    law = BalanceLaw(config.robot, m, config.balance)
    pitch_poles, yaw_poles = law.gains.closed_loop_poles()
    assert np.all(np.abs(pitch_poles) < 1.0)
    assert np.all(np.abs(yaw_poles) < 1.0)
    if above:
        open_loop = np.linalg.eigvals(law.gains.pitch_a)
        assert np.max(np.abs(open_loop)) > 1.0


def test_gains_are_the_lqr_of_the_discretised_model(config) -> None:  # noqa: ANN001
    """K equals the fixed point of the Riccati difference equation, iterated by hand."""
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    params = config.balance
    law = BalanceLaw(config.robot, m, params)
    a, b = discretise(*m.pitch_system(), params.control_period)
    # the ZOH discretisation against a fine Euler integration of the same system
    ca, cb = m.pitch_system()
    phi, gamma, n = np.eye(4), np.zeros((4, 1)), 2000
    h = params.control_period / n
    for _ in range(n):
        gamma = gamma + h * phi @ cb
        phi = phi + h * ca @ phi
    assert np.allclose(a, phi, atol=1e-5) and np.allclose(b, gamma, atol=1e-7)
    q, r = np.diag(params.q_balance), np.array([[params.r_balance]])
    p = q.copy()
    for _ in range(200000):
        k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
        nxt = q + a.T @ p @ (a - b @ k)
        if np.max(np.abs(nxt - p)) < 1e-9 * np.max(np.abs(p)):
            break
        p = nxt
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)[0]
    assert np.allclose(law.gains.pitch_k, k, rtol=1e-4)


def test_gains_follow_the_weights(config) -> None:  # noqa: ANN001
    """A cheaper torque (smaller R) gives larger gains."""
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    soft = BalanceLaw(config.robot, m, config.balance)
    stiff = BalanceLaw(config.robot, m, replace(config.balance, r_balance=0.002))
    assert abs(stiff.gains.pitch_k[0]) > abs(soft.gains.pitch_k[0])


def test_the_acceleration_is_bounded_by_the_lean_and_the_torque(config) -> None:  # noqa: ANN001
    """The reference accelerates no faster than the lean bound (Eq. B-4) and accel_max."""
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    law = BalanceLaw(config.robot, m, config.balance)
    lean = math.radians(config.balance.lean_max_deg) / abs(m.lean_per_accel())
    alone = BalanceLaw(config.robot, m, replace(config.balance, counterweight_max=0.0))
    assert alone.accel_limit == pytest.approx(min(lean, config.balance.accel_max))
    # with the legs' counterweight (Eq. B-5): |l| lean_max + x_max >= |x_c / a| a
    reach = (math.radians(config.balance.lean_max_deg) * m.com_height
             + config.balance.counterweight_max) / m.shift_per_accel()
    assert law.accel_limit == pytest.approx(min(reach, config.balance.accel_max))
    assert law.accel_limit >= 1.0
    fast = BalanceLaw(config.robot, m, replace(config.balance, lean_max_deg=30.0,
                                               torque_headroom=0.03))
    torque = 0.03 * 2 * config.robot.joint_torque_max[3] / m.acceleration_torque(1.0)
    assert fast.accel_limit == pytest.approx(min(torque, config.balance.accel_max))
    refs = []
    for _ in range(400):
        out = law.step(BalanceInput(0.0, 0.0, (0.0, 0.0)), 2.0, 0.0)
        refs.append(out.v_ref)
    steps = np.diff(refs) / config.balance.control_period
    assert np.max(steps) <= law.accel_limit * (1 + 1e-9)


def test_the_command_is_limited_before_the_wheels_saturate(config) -> None:  # noqa: ANN001
    """Speeds beyond the headroom are scaled down; a torque beyond the limit is clipped."""
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    params = replace(config.balance, speed_max=20.0, yaw_rate_max=50.0)
    law = BalanceLaw(config.robot, m, params)
    v, omega = law.speed_bounds(10.0, 5.0)
    wheel = (abs(v) + abs(omega) * 0.5 * config.robot.tread) / config.robot.wheel_radius
    assert wheel == pytest.approx(params.speed_headroom * config.robot.joint_speed_max[3])
    assert v / omega == pytest.approx(2.0)            # the direction is kept
    out = law.step(BalanceInput(2.0, 0.0, (0.0, 0.0)), 0.0, 0.0)    # far off balance
    assert out.saturated
    assert max(abs(t) for t in out.torques) == config.robot.joint_torque_max[3]
    calm = BalanceLaw(config.robot, m, params).step(BalanceInput(0.001, 0.0, (0.0, 0.0)),
                                                    0.0, 0.0)
    assert not calm.saturated
    nan = law.step(BalanceInput(0.0, 0.0, (0.0, 0.0)), math.nan, 0.0)
    assert all(math.isfinite(t) for t in nan.torques)


def plant(m: PendulumModel, dt: float):  # noqa: ANN201
    """Return the exact discrete model (ZOH) of ``m``: state (theta, theta', x, v) -> next."""
    a, b = discretise(*m.pitch_system(), dt)
    return lambda x, u: a @ x + b[:, 0] * u


@pytest.mark.parametrize('trim_gain', [0.3])
def test_the_trim_finds_the_balance_pitch(config, trim_gain: float) -> None:  # noqa: ANN001
    """
    A plant with its body's CoM 1 cm forward: the trim moves the reference onto its balance pitch.

    The plant is the linearised model of the offset robot about ITS balance pitch; the law
    keeps the nominal model (balance pitch 0).  Without the trim the robot stands off with a
    position error; with it, the reference converges to the plant's balance pitch and the
    position error vanishes.
    """
    robot = config.robot
    nominal = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    offset = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee,
                      MassModel(body_com_offset=(0.01, 0.0, 0.0)))
    step = plant(offset, config.balance.control_period)
    theta0 = offset.balance_pitch
    assert theta0 < -0.01                  # the CoM forward: balance leaning back
    params = replace(config.balance, trim_gain=trim_gain)
    law = BalanceLaw(robot, nominal, params)
    dt = params.control_period
    x = np.array([theta0, 0.0, 0.0, 0.0])   # absolute pitch, rate, position, speed
    for _ in range(int(120.0 / dt)):
        rate = x[1]
        rel = x[3] / robot.wheel_radius - rate      # what the encoders see
        out = law.step(BalanceInput(float(x[0]), float(rate), (rel, rel)), 0.0, 0.0)
        u = out.torques[0] + out.torques[1]
        dev = np.array([x[0] - theta0, x[1], x[2], x[3]])
        dev = step(dev, u)
        x = np.array([dev[0] + theta0, dev[1], dev[2], dev[3]])
    assert law.stepper.trim == pytest.approx(theta0, abs=math.radians(0.2))
    assert abs(law.stepper.position_error) < 0.05
    assert abs(x[0] - theta0) < math.radians(0.2)
    off = BalanceLaw(robot, nominal, replace(params, trim_gain=0.0))
    x = np.array([theta0, 0.0, 0.0, 0.0])
    for _ in range(int(30.0 / dt)):
        rel = x[3] / robot.wheel_radius - x[1]
        out = off.step(BalanceInput(float(x[0]), float(x[1]), (rel, rel)), 0.0, 0.0)
        dev = step(np.array([x[0] - theta0, x[1], x[2], x[3]]),
                   out.torques[0] + out.torques[1])
        x = np.array([dev[0] + theta0, dev[1], dev[2], dev[3]])
    assert abs(off.stepper.position_error) > 0.2   # without the trim: a standing position error


def test_parameters_are_checked() -> None:
    with pytest.raises(Exception, match='q_balance'):
        BalanceParams(q_balance=(1.0, 2.0))
    with pytest.raises(Exception, match='control_period'):
        BalanceParams(control_period=0.0)
    with pytest.raises(Exception, match='stop_jerk'):
        BalanceParams(jerk_max=2.0, stop_jerk=2.5)       # the stop keeps the law's bounds


def test_the_counterweight_shift_replaces_the_lean(config) -> None:  # noqa: ANN001
    """Accelerating, the law asks the legs for x_c = a (M l + r M_tot) / (M g) (Eq. B-5)."""
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    assert m.shift_per_accel() == pytest.approx(m.lean_per_accel() * m.com_height)
    law = BalanceLaw(config.robot, m, config.balance)
    outs = [law.step(BalanceInput(0.0, 0.0, (0.0, 0.0)), 2.0, 0.0) for _ in range(200)]
    out = outs[-1]
    assert out.accel_ref == pytest.approx(law.accel_limit)
    assert out.com_shift_ref == pytest.approx(
        min(m.shift_per_accel() * out.accel_ref, config.balance.counterweight_max))
    lean_alone = out.pitch_ref - m.balance_pitch - out.trim
    # the shift the legs give comes off the lean: (x_c(a) - com_shift) / l
    law.reset()
    law.stepper.accel_ref, law.stepper.v_ref = out.accel_ref, 0.0
    given = law.step(BalanceInput(0.0, 0.0, (0.0, 0.0), com_shift=out.com_shift_ref), 2.0, 0.0)
    lean = given.pitch_ref - m.balance_pitch - given.trim
    assert lean == pytest.approx(lean_alone - out.com_shift_ref / m.com_height, abs=1e-3)
    assert abs(lean) <= math.radians(config.balance.lean_max_deg)


def _pushed(config, params: BalanceParams, seconds: float = 6.0  # noqa: ANN001
            ) -> tuple[BalanceLaw, list[float]]:
    """
    Return the law and the pitch [rad] of the linear plant after a 0.25 m/s push at rest.

    The plant's legs give the shift the law asked for one period before (ideal legs): the
    shift ``x_c`` acts as ``M g x_c``, the gravity moment of a pitch ``x_c / l`` (B-5).
    """
    robot = config.robot
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    law = BalanceLaw(robot, m, params)
    dt = params.control_period
    ca, cb = m.pitch_system()
    a, b = discretise(ca, cb, dt)
    _, b_shift = discretise(ca, ca[:, [0]], dt)     # the shift as a pitch x_c / l
    x = np.zeros(4)                            # pitch, rate, position, speed: at rest
    pitch, shift = [], 0.0
    for k in range(int((REPLAN_HOLD + 0.5 + seconds) / dt)):
        if k == int((REPLAN_HOLD + 0.5) / dt):
            x[3] += 0.25                       # pushed, after standing steadily
            pitch.clear()
        rel = x[3] / robot.wheel_radius - x[1]
        out = law.step(BalanceInput(float(x[0]), float(x[1]), (rel, rel), shift), 0.0, 0.0)
        x = a @ x + b[:, 0] * (out.torques[0] + out.torques[1]) + \
            b_shift[:, 0] * shift / m.com_height
        shift = out.com_shift_ref
        pitch.append(float(x[0]))
    return law, pitch


def _balanced_after(pitch: list[float], dt: float) -> float:
    """Return the time [s] from which on |pitch| stays within 1 deg."""
    late = [i for i, p in enumerate(pitch) if abs(p) > math.radians(1.0)]
    return (late[-1] + 1) * dt if late else 0.0


def test_a_push_restarts_the_reference_from_the_measured_speed(config) -> None:  # noqa: ANN001
    """The reference restarts once from the measured speed and slows with the legs' shift."""
    params = config.balance
    assert params.replan_speed_error > 0.0
    law, pitch = _pushed(config, params)
    assert law.stepper.replans == 1
    assert abs(law.stepper.v_ref) < 1e-3                 # and has slowed to the command again
    plain, plain_pitch = _pushed(config, replace(params, replan_speed_error=0.0))
    assert plain.stepper.replans == 0
    dt = params.control_period
    fast, slow = _balanced_after(pitch, dt), _balanced_after(plain_pitch, dt)
    assert fast < 2.0 < slow           # leaning alone: no balance within 2 s (issue 19)
    assert max(abs(p) for p in pitch) < math.radians(10.0)


def test_no_restart_while_accelerating_or_before_steady_tracking(config) -> None:  # noqa: ANN001
    """No push: a speed error while the reference ramps, before steady tracking, or slow."""
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    law = BalanceLaw(config.robot, m, config.balance)
    dt = config.balance.control_period
    for _ in range(int(REPLAN_HOLD / dt) + 100):   # the reference ramps, the wheels stand
        law.step(BalanceInput(0.0, 0.0, (0.0, 0.0)), 2.0, 0.0)
    assert law.stepper.replans == 0 and law.stepper.v_ref > 0.2
    law.reset()
    rel = 1.0 / config.robot.wheel_radius          # 1 m/s measured: not after steady tracking
    for _ in range(10):
        law.step(BalanceInput(0.0, 0.0, (rel, rel)), 0.0, 0.0)
    assert law.stepper.replans == 0                # (a centre of mass off: the trim's error)
    law.reset()
    for _ in range(int(REPLAN_HOLD / dt) + 1):     # at rest, tracked
        law.step(BalanceInput(0.0, 0.0, (0.0, 0.0)), 0.0, 0.0)
    for k in range(int(4.0 / dt)):                 # a slow drift to 0.3 m/s: no push
        drift = 0.3 * k * dt / 4.0 / config.robot.wheel_radius
        law.step(BalanceInput(0.0, 0.0, (drift, drift)), 0.0, 0.0)
    assert law.stepper.replans == 0
    law.reset()
    for _ in range(int(REPLAN_HOLD / dt) + 1):     # at rest, tracked
        law.step(BalanceInput(0.0, 0.0, (0.0, 0.0)), 0.0, 0.0)
    law.step(BalanceInput(0.0, 0.0, (rel, rel)), 0.0, 0.0)
    assert law.stepper.replans == 1 and law.stepper.v_ref == pytest.approx(1.0, abs=0.01)
    for _ in range(10):                  # 2 m/s right after: no second restart
        law.step(BalanceInput(0.0, 0.0, (2 * rel, 2 * rel)), 0.0, 0.0)
    assert law.stepper.replans == 1
    inf = law.step(BalanceInput(0.0, 0.0, (math.inf, math.inf)), 0.0, 0.0)
    assert math.isfinite(law.stepper.v_ref) and inf.v_ref == law.stepper.v_ref


def test_the_bounds_need_no_gains_and_no_scipy(config) -> None:  # noqa: ANN001
    """reference_bounds is what the law follows, and computing it imports no scipy."""
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    law = BalanceLaw(config.robot, m, config.balance)
    bounds = reference_bounds(config.robot, m, config.balance)
    assert bounds == law.bounds
    assert bounds.accel_limit == law.accel_limit
    assert bounds.yaw_accel_limit == law.yaw_accel_limit
    for v, omega in ((3.0, 0.0), (-1.0, 2.4), (0.5, -9.0)):
        assert bounds.speed_bounds(v, omega) == law.speed_bounds(v, omega)
    script = (
        'import sys\n'
        'from chariot_gait.config import load_config\n'
        'from chariot_model.balance import pendulum_model, reference_bounds, tucked_positions\n'
        'from chariot_model.urdf import build_urdf\n'
        f'c = load_config({str(CONFIG)!r})\n'
        'm = pendulum_model(c.robot, build_urdf(c.robot), tucked_positions(\n'
        '    c.robot, c.modes.tuck_hip, c.modes.tuck_knee))\n'
        'b = reference_bounds(c.robot, m, c.balance)\n'
        'print(b.accel_limit, sorted(n for n in sys.modules if n.split(".")[0] == "scipy"))\n')
    out = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parent.parent)
    limit, modules = out.stdout.split(' ', 1)
    assert float(limit) == pytest.approx(law.accel_limit)
    assert modules.strip() == '[]'


def test_the_counterweight_keeps_off_the_joint_stops(config) -> None:  # noqa: ANN001
    """
    Every goal of the counterweight's path is LIMIT_MARGIN inside its joint's range.

    Clipped at the ranges themselves the braking front hips (the accelerating rear ones) sat
    on their stop at -pi/2; inside them the path still gives ``counterweight_max``.
    """
    robot = config.robot
    positions = tucked_positions(robot, config.modes.tuck_hip, config.modes.tuck_knee)
    weight = counterweight(robot, build_urdf(robot), positions)
    assert weight.shift_max >= config.balance.counterweight_max
    kins = robot_kinematics(robot)
    stopped = 0
    for shift in np.linspace(-weight.shift_max, weight.shift_max, 41):
        for kin, goal in zip(kins, weight.goals(float(shift)), strict=True):
            for q, (lo, hi) in zip(goal, kin.limits, strict=True):
                assert lo + LIMIT_MARGIN - 1e-12 <= q <= hi - LIMIT_MARGIN + 1e-12
                stopped += abs(q - (lo + LIMIT_MARGIN)) < 1e-9 or \
                    abs(q - (hi - LIMIT_MARGIN)) < 1e-9
    assert stopped > 0            # the hips do reach the margin: it is what clips them
    assert weight.shift_of(weight.goals(0.03)) == pytest.approx(0.03, abs=1e-3)


def _ideal_stop(law: BalanceLaw, seconds: float) -> list:
    """Step ``law`` with ``stop`` on a body that follows its reference exactly: the outputs."""
    r = law.model.wheel_radius
    half = 0.5 * law.model.tread
    outs = []
    for _ in range(round(seconds / law.params.control_period)):
        s = law.stepper
        left, right = (s.v_ref - half * s.omega_ref) / r, (s.v_ref + half * s.omega_ref) / r
        outs.append(law.step(BalanceInput(0.0, 0.0, (left, right)), 0.0, 0.0, False, True))
    return outs


@pytest.mark.parametrize('v0, a0, omega0', [(0.1, 0.0, 0.0), (0.45, -0.3, 1.3), (1.5, 0.0, 0.0),
                                            (2.0, 0.8, -2.0), (-0.7, 0.0, 0.5), (0.02, 0.9, 0.0)])
def test_a_stop_comes_to_rest_in_finite_time_within_the_bounds(config, v0: float,  # noqa: ANN001
                                                               a0: float, omega0: float) -> None:
    """
    ``stop``: the reference at rest (exactly 0) in about the time-optimal time, never beyond.

    The time-optimal stop within ``accel_limit`` A and ``stop_jerk`` J from (v, a = 0) takes
    ``|v| / A + A / J`` (``2 sqrt(|v| / J)`` below ``A^2 / J``); the brake takes at most
    two periods more, with its acceleration and jerk within the law's bounds, the speed
    crossing zero by no more than rounding, and the yaw rate at rest within its own bound.
    """
    law = BalanceLaw(config.robot, model_at(config, config.modes.tuck_hip,
                                            config.modes.tuck_knee), config.balance)
    law.reset(v0, omega0)
    law.stepper.accel_ref = a0
    big_a, jerk, dt = law.accel_limit, config.balance.stop_jerk, config.balance.control_period
    assert jerk <= config.balance.jerk_max
    outs = _ideal_stop(law, 6.0)
    rest = next(k for k, o in enumerate(outs) if o.v_ref == 0.0 and o.accel_ref == 0.0)
    assert all(o.v_ref == 0.0 and o.accel_ref == 0.0 for o in outs[rest:])   # and stays
    # the release of a0 first (its own speed change), then the stop from that speed
    v = v0 + a0 * abs(a0) / (2.0 * jerk)
    optimal = abs(a0) / jerk + (abs(v) / big_a + big_a / jerk if abs(v) > big_a ** 2 / jerk
                                else 2.0 * math.sqrt(abs(v) / jerk))
    assert (rest + 1) * dt <= optimal + 2.5 * dt + abs(a0) / jerk
    accels = [a0] + [o.accel_ref for o in outs]
    assert max(abs(a) for a in accels) <= max(big_a, abs(a0)) + 1e-12
    jerks = [abs(b - a) for a, b in zip(accels, accels[1:], strict=False)]
    assert max(jerks) <= jerk * dt * (1 + 1e-9)
    side = math.copysign(1.0, v)
    assert min(side * o.v_ref for o in outs) > -1e-4      # no reversal
    turned = next(k for k, o in enumerate(outs) if o.omega_ref == 0.0)
    assert (turned + 1) * dt <= abs(omega0) / law.yaw_accel_limit + dt + 1e-9
    assert all(o.omega_ref == 0.0 for o in outs[turned:])


def test_without_stop_the_reference_has_a_first_order_tail(config) -> None:  # noqa: ANN001
    """The zero command's path (what slow gave before): from 0.1 m/s not still within 2 s."""
    law = BalanceLaw(config.robot, model_at(config, config.modes.tuck_hip,
                                            config.modes.tuck_knee), config.balance)
    law.reset(0.1)
    r = law.model.wheel_radius
    for _ in range(round(2.0 / config.balance.control_period)):
        rate = law.stepper.v_ref / r
        law.step(BalanceInput(0.0, 0.0, (rate, rate)), 0.0, 0.0, False)
    assert law.stepper.v_ref > 1e-3          # exp(-t / 0.5 s): still after 3.1 s only
    law.reset(0.1)
    outs = _ideal_stop(law, 2.0)
    assert outs[-1].v_ref == 0.0


@pytest.mark.parametrize('keep', [None, 1.0])
def test_a_stop_does_not_creep_back_to_a_lagged_position(config, keep: float | None  # noqa: ANN001
                                                         ) -> None:
    """
    Run 114's creep: stopping with the position error at its bound, the body comes to rest.

    Asked to stop with the robot 0.5 m behind its reference (a position lagged while turning,
    the integral at ``position_error_max``), the LQR's position mode drives it back at
    ``|p| k_p / k_v`` (0.08 m/s, over ``stop_speed``) with a time constant ``k_v / k_p`` of
    about 6 s.  Stopping, the integrals leak (``balance_step.STOP_LEAK``): 1 s after the
    reference is at rest the body is below ``stop_speed`` for good and has gone < 0.2 m.
    ``keep`` 1.0 is the law without the leak: it creeps (the test's own check that the case
    shows it).
    Exact discrete plant, the legs not moved (``counterweight_max`` 0: the lean alone).
    """
    m = model_at(config, config.modes.tuck_hip, config.modes.tuck_knee)
    params = replace(config.balance, counterweight_max=0.0)
    law = BalanceLaw(config.robot, m, params)
    if keep is not None:     # the same law without the leak
        law.stepper = BalanceStep(replace(law.stepper.constants, stop_keep=keep), law.bounds)
    dt = params.control_period
    step = plant(m, dt)
    law.reset(0.1)
    law.stepper.position_error = -params.position_error_max
    x = np.array([0.0, 0.0, 0.0, 0.1])
    speeds, rest = [], None
    for k in range(int(8.0 / dt)):
        rel = x[3] / m.wheel_radius - x[1]
        out = law.step(BalanceInput(float(x[0]), float(x[1]), (rel, rel)), 0.0, 0.0, True, True)
        x = step(x, out.torques[0] + out.torques[1])
        speeds.append(out.v)
        if rest is None and out.v_ref == 0.0 and out.accel_ref == 0.0:
            rest = k
    assert rest is not None and rest * dt < 1.0
    after = max(abs(v) for v in speeds[rest + round(1.0 / dt):])
    creeps = bool(after >= config.modes.stop_speed or x[2] >= 0.2)
    assert creeps is (keep is not None), (after, x[2])
