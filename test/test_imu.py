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
The IMU model (chariot_model/imu.py): noise statistics, latency, gravity, angles.

Fixed seeds, many samples: the noise's standard deviation within a few percent of the
parameter's, the sample released ``latency`` after it is measured holding that time's state,
+9.81 on z at rest, and the angles of a quaternion round-tripped.
"""

from __future__ import annotations

from dataclasses import replace
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from chariot_model.frames import ODOM_COVARIANCE_PARAMETERS
from chariot_model.geometry import load_robot
from chariot_model.imu import (BodyState, check_rate, GRAVITY, imu_from_params,
                               IMU_PARAMETERS, ImuModel, ImuParams, ImuSample, pitch_of,
                               pitch_rate, quaternion_from_rpy, quaternion_multiply, roll_of,
                               roll_pitch_yaw, rotation_matrix)
from chariot_model.validation import ConfigError
from chariot_sim.params import SimParams
from chariot_sim.physics import ChariotSim

ROOT = Path(__file__).resolve().parent.parent
DT = 0.001                           # [s] the physics step
LEVEL = (0.0, 0.0, 0.0, 1.0)
NO_BIAS = dict(gyro_bias_stddev=0.0, gyro_bias_walk=0.0, accel_bias_stddev=0.0,
               accel_bias_walk=0.0)


def at_rest(q: tuple[float, float, float, float] = LEVEL) -> BodyState:
    return BodyState((1.0, 2.0, 0.3), q, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def feed(model: ImuModel, t: float, state: BodyState) -> list[ImuSample]:
    """Run the model one physics step at ``t`` on ``state``."""
    return model.update(t, lambda: state)


def run(model: ImuModel, seconds: float, state: BodyState | None = None) -> list[ImuSample]:
    samples = []
    for k in range(round(seconds / DT) + 1):
        samples += feed(model, k * DT, state or at_rest())
    return samples


def test_defaults_are_the_schema_and_valid() -> None:
    params = ImuParams()
    assert imu_from_params({}) == params
    assert params.rate_hz >= 200.0
    assert {spec.name for spec in IMU_PARAMETERS} == {
        f'imu.{name}' for name in ('rate_hz', 'latency', 'gyro_noise_density',
                                   'accel_noise_density', 'gyro_bias_stddev',
                                   'gyro_bias_walk', 'accel_bias_stddev', 'accel_bias_walk',
                                   'orientation_noise', 'seed')}
    with pytest.raises(ConfigError, match='imu.rate_hz must be in'):
        imu_from_params({'imu.rate_hz': 100.0})
    with pytest.raises(ConfigError, match='imu.latency must be finite'):
        ImuParams(latency=math.nan)
    with pytest.raises(ConfigError, match='physics step of at most'):
        check_rate(ImuParams(rate_hz=2000.0), 0.001)
    check_rate(params, 0.001)


def test_defaults_survive_rclpy_parameter_files() -> None:
    """
    Every float default reads back from a parameter file as that float, through rclpy.

    rclpy's parameter_dict_from_yaml_file re-reads str(value) as YAML: '2e-05' is a string.
    """
    for spec in IMU_PARAMETERS + ODOM_COVARIANCE_PARAMETERS:
        for value in spec.default if spec.is_list else [spec.default]:
            assert yaml.safe_load(str(value)) == value, spec.name


def test_rate_is_exact_per_sim_second() -> None:
    model = ImuModel(ImuParams(latency=0.0))
    samples = run(model, 10.0)
    stamps = np.array([s.stamp for s in samples])
    per_second = [int(np.sum((stamps >= t) & (stamps < t + 1.0))) for t in range(10)]
    assert per_second == [400] * 10
    gaps = np.diff(stamps)
    assert gaps.min() >= 0.002 - 1e-9 and gaps.max() <= 0.003 + 1e-9   # 1 ms physics grid


def test_white_noise_matches_the_densities() -> None:
    params = ImuParams(**NO_BIAS, seed=7)
    samples = run(ImuModel(params), 50.0)            # 20,000 samples released
    gyro = np.array([s.angular_velocity for s in samples])
    accel = np.array([s.linear_acceleration for s in samples]) - (0.0, 0.0, GRAVITY)
    assert len(samples) == 20000                    # the last one still on its way
    expected_g = params.gyro_noise_density * math.sqrt(params.rate_hz)
    expected_a = params.accel_noise_density * math.sqrt(params.rate_hz)
    assert gyro.std(axis=0) == pytest.approx([expected_g] * 3, rel=0.03)
    assert accel[1:].std(axis=0) == pytest.approx([expected_a] * 3, rel=0.03)
    assert np.abs(gyro.mean(axis=0)).max() < 4.0 * expected_g / math.sqrt(len(samples))
    tilt = np.array([roll_pitch_yaw(s.orientation) for s in samples])
    assert tilt.std(axis=0) == pytest.approx([params.orientation_noise] * 3, rel=0.03)
    # the published covariance is the noise' variance (no bias spread here)
    assert samples[0].angular_velocity_covariance[0] == pytest.approx(expected_g ** 2)
    assert samples[0].angular_velocity_covariance[4] == pytest.approx(expected_g ** 2)
    assert samples[0].linear_acceleration_covariance[8] == pytest.approx(expected_a ** 2)
    assert samples[0].orientation_covariance[1] == 0.0


def test_constant_biases_spread_as_the_parameter_and_are_seeded() -> None:
    params = ImuParams()
    gyro = np.array([ImuModel(replace(params, seed=s)).gyro_bias for s in range(2000)])
    accel = np.array([ImuModel(replace(params, seed=s)).accel_bias for s in range(2000)])
    assert gyro.std() == pytest.approx(params.gyro_bias_stddev, rel=0.05)
    assert accel.std() == pytest.approx(params.accel_bias_stddev, rel=0.05)
    assert ImuModel(params).gyro_bias == ImuModel(params).gyro_bias
    a = run(ImuModel(params), 0.1)
    b = run(ImuModel(params), 0.1)
    assert a == b                                    # same seed, same samples
    assert a != run(ImuModel(replace(params, seed=1)), 0.1)
    # the covariance holds the bias spread too
    g2 = params.gyro_noise_std ** 2 + params.gyro_bias_stddev ** 2
    assert a[0].angular_velocity_covariance[0] == pytest.approx(g2)


def test_bias_random_walk_grows_as_its_density() -> None:
    params = ImuParams(gyro_noise_density=0.0, accel_noise_density=0.0, gyro_bias_stddev=0.0,
                       accel_bias_stddev=0.0, orientation_noise=0.0, gyro_bias_walk=1e-3,
                       accel_bias_walk=1e-2)
    ends_g, ends_a = [], []
    for seed in range(300):
        model = ImuModel(replace(params, seed=seed))
        samples = run(model, 1.0)
        ends_g.append(samples[-1].angular_velocity)
        ends_a.append(np.array(samples[-1].linear_acceleration) - (0.0, 0.0, GRAVITY))
    # after 1 s the walk has spread by density * sqrt(1 s)
    assert np.std(ends_g) == pytest.approx(1e-3, rel=0.1)
    assert np.std(ends_a) == pytest.approx(1e-2, rel=0.1)


def test_latency_delays_each_sample_by_the_set_time() -> None:
    params = ImuParams(latency=0.004, **NO_BIAS, gyro_noise_density=0.0,
                       accel_noise_density=0.0, orientation_noise=0.0)
    model = ImuModel(params)
    released: list[tuple[float, object]] = []
    for k in range(200):
        t = k * DT
        state = BodyState((0.0, 0.0, 0.0), LEVEL, (0.0, 0.0, 0.0), (0.0, 0.0, t))
        for sample in feed(model, t, state):
            released.append((t, sample))
    assert released
    for t, sample in released:
        assert t - sample.stamp == pytest.approx(0.004, abs=1e-9)
        # the sample holds the state of its stamp (yaw rate = the time of that state)
        assert sample.angular_velocity[2] == pytest.approx(sample.stamp, abs=1e-12)
    assert released[0][0] == pytest.approx(0.004)
    assert ImuModel(replace(params, latency=0.0)).update(0.0, at_rest)[0].stamp == 0.0


def test_gravity_reads_plus_g_on_z_at_rest_and_follows_the_tilt() -> None:
    params = ImuParams(**NO_BIAS, seed=3)
    samples = run(ImuModel(params), 5.0)
    accel = np.array([s.linear_acceleration for s in samples])
    assert accel.mean(axis=0) == pytest.approx([0.0, 0.0, 9.81], abs=0.005)
    gyro = np.array([s.angular_velocity for s in samples])
    assert np.abs(gyro.mean(axis=0)).max() < 1e-3
    # pitched 10 deg nose down: the reaction to gravity leans toward +x in imu_link
    pitch = math.radians(10.0)
    tilted = np.array([s.linear_acceleration for s in
                       run(ImuModel(params), 5.0, at_rest(quaternion_from_rpy(0.0, pitch, 0.0)))])
    assert tilted.mean(axis=0) == pytest.approx(
        [-GRAVITY * math.sin(pitch), 0.0, GRAVITY * math.cos(pitch)], abs=0.005)


def test_acceleration_and_the_lever_arm() -> None:
    params = ImuParams(**NO_BIAS, gyro_noise_density=0.0, accel_noise_density=0.0,
                       orientation_noise=0.0, latency=0.0)
    model = ImuModel(params)
    samples = []
    for k in range(100):        # 2 m/s^2 forward
        t = k * DT
        samples += feed(model, t, BodyState((t * t, 0.0, 0.0), LEVEL, (2.0 * t, 0.0, 0.0),
                                            (0.0, 0.0, 0.0)))
    assert samples[0].linear_acceleration == pytest.approx((0.0, 0.0, GRAVITY))
    for s in samples[1:]:
        assert s.linear_acceleration == pytest.approx((2.0, 0.0, GRAVITY))
    # spinning at 3 rad/s about z, the IMU 0.2 m ahead of the origin: centripetal -w^2 r
    spin = ImuModel(params, offset=(0.2, 0.0, 0.0))
    spun = []
    for k in range(100):
        t = k * DT
        yaw = 3.0 * t
        spun += feed(spin, t, BodyState((0.0, 0.0, 0.0), quaternion_from_rpy(0, 0, yaw),
                                        (0.0, 0.0, 0.0), (0.0, 0.0, 3.0)))
    for s in spun[1:]:
        assert s.linear_acceleration == pytest.approx((-9.0 * 0.2, 0.0, GRAVITY), abs=0.01)
        assert s.angular_velocity == pytest.approx((0.0, 0.0, 3.0))


def test_orientation_round_trip_and_angle_conventions() -> None:
    rng = np.random.default_rng(0)
    for roll, pitch, yaw in rng.uniform([-3.0, -1.5, -3.1], [3.0, 1.5, 3.1], (200, 3)):
        q = quaternion_from_rpy(roll, pitch, yaw)
        assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-12)
        assert roll_pitch_yaw(q) == pytest.approx((roll, pitch, yaw), abs=1e-9)
        assert roll_of(q) == pytest.approx(roll, abs=1e-9)
        assert pitch_of(q) == pytest.approx(pitch, abs=1e-9)
    # REP 103: a positive pitch turns x (forward) toward -z: nose down
    rows = rotation_matrix(quaternion_from_rpy(0.0, 0.3, 0.0))
    assert rows[2][0] == pytest.approx(-math.sin(0.3))
    # Rz(yaw) Ry(pitch) Rx(roll): the composition of the three elementary rotations
    composed = quaternion_multiply(quaternion_multiply(
        quaternion_from_rpy(0, 0, 0.5), quaternion_from_rpy(0, 0.2, 0)),
        quaternion_from_rpy(-0.4, 0, 0))
    assert composed == pytest.approx(quaternion_from_rpy(-0.4, 0.2, 0.5))
    # the pitch rate: the body y rate when level, the Euler kinematics when rolled
    assert pitch_rate(LEVEL, (0.1, 0.7, 0.3)) == pytest.approx(0.7)
    q = quaternion_from_rpy(0.3, 0.1, 0.0)
    assert pitch_rate(q, (0.0, 0.7, 0.2)) == pytest.approx(
        0.7 * math.cos(0.3) - 0.2 * math.sin(0.3))


def test_pitch_rate_integrates_to_the_pitch() -> None:
    """The sample's pitch rate is the derivative of its pitch (rolled and yawed)."""
    params = ImuParams(**NO_BIAS, gyro_noise_density=0.0, accel_noise_density=0.0,
                       orientation_noise=0.0, latency=0.0)
    model = ImuModel(params)
    h = 1e-6
    for t in np.linspace(0.0, 1.0, 11):
        def angles(time: float) -> tuple[float, float, float]:
            return (0.3 * math.sin(time), 0.2 * time, 0.5 + time)
        q0, q1 = quaternion_from_rpy(*angles(t)), quaternion_from_rpy(*angles(t + h))
        # body rate from the quaternion derivative: w_body = 2 q^-1 dq/dt
        dq = [(b - a) / h for a, b in zip(q0, q1, strict=True)]
        conj = (-q0[0], -q0[1], -q0[2], q0[3])
        w = quaternion_multiply(conj, dq)
        body = (2.0 * w[0], 2.0 * w[1], 2.0 * w[2])
        world = _rotate(q0, body)
        sample = model.measure(float(t), BodyState((0.0, 0.0, 0.0), q0, (0.0, 0.0, 0.0), world))
        assert sample.pitch == pytest.approx(0.2 * t, abs=1e-9)
        assert sample.pitch_rate == pytest.approx(0.2, abs=1e-4)
        assert sample.angular_velocity == pytest.approx(body, abs=1e-9)


def _rotate(q: tuple[float, ...], v: tuple[float, float, float]) -> tuple[float, ...]:
    rows = rotation_matrix(q)
    return tuple(sum(rows[i][j] * v[j] for j in range(3)) for i in range(3))


def test_non_finite_samples_are_told() -> None:
    sample = ImuModel(ImuParams(latency=0.0)).update(0.0, at_rest)[0]
    assert sample.is_finite()
    assert not replace(sample, angular_velocity=(0.0, math.nan, 0.0)).is_finite()
    assert not replace(sample, orientation=(0.0, 0.0, math.inf, 1.0)).is_finite()


def test_physics_body_state_is_base_link_and_the_imu_reads_it() -> None:
    """ChariotSim.body_state: base_link's origin (PyBullet's base pose is the COM's)."""
    robot = load_robot(ROOT / 'config' / 'chariot3.yaml')
    for cog_x in (0.0, 0.05):
        sim = ChariotSim(replace(robot, cog_x=cog_x), SimParams())
        try:
            sim.run(1.0)
            base, body = sim.base(), sim.body_state()
            rows = rotation_matrix(base.orientation)
            arm = [sum(rows[i][j] * (cog_x, 0.0, 0.0)[j] for j in range(3)) for i in range(3)]
            assert body.position == pytest.approx(
                [base.position[i] - arm[i] for i in range(3)], abs=1e-6)
            assert body.orientation == pytest.approx(base.orientation, abs=1e-6)
            model = ImuModel(replace(ImuParams(), latency=0.0), robot.imu_offset)
            samples = []
            for _ in range(1000):
                sim.step()
                samples += model.update(sim.t, sim.body_state)
            accel = np.mean([s.linear_acceleration for s in samples[1:]], axis=0)
            print(f'cog_x {cog_x}: mean acceleration {accel}, bias {model.accel_bias}')
            assert accel[2] == pytest.approx(GRAVITY + model.accel_bias[2], abs=0.05)
        finally:
            sim.close()
