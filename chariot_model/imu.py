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
The IMU of Chariot 3 (ROS-free): samples as a MEMS IMU gives them, from the physics' truth.

The paper's robot balances on its wheels in wheel mode (Sec. 1), which needs the body's pitch
and pitch rate; this module is the one model of the sensor that measures them, shared by the
sim node and chariot-hil (which publish ``imu/data``) and read by the balance law.  It may
import the standard library, numpy and :mod:`chariot_model` only.

- :class:`ImuSample`: one sample as sensor_msgs/Imu carries it (REP 145): the orientation
  of ``imu_link`` in the world (``odom``) frame as a quaternion (x, y, z, w), the angular
  velocity [rad/s] and the linear acceleration [m/s^2] in ``imu_link``, the latter the
  specific force a real accelerometer reads (gravity's reaction included: level and at rest
  its z reads +9.81), each with a 3x3 covariance (row-major 9-tuple).
- :class:`ImuParams` (:data:`IMU_PARAMETERS`, the ``imu.*`` parameters of the ``sim``
  section): rate, white noise densities, constant bias spread and bias random walk of the
  gyroscope and the accelerometer, the orientation's noise, the latency and the seed.
- :class:`ImuModel`: fed the true state of the body (:class:`BodyState`: world position,
  orientation, linear and angular velocity, as PyBullet gives them) and the sim time every
  physics step, it measures at ``rate_hz`` and releases each sample ``latency`` later.
- :func:`roll_of`, :func:`pitch_of`, :func:`roll_pitch_yaw`, :func:`pitch_rate`: angles of a
  quaternion and the pitch rate, REP 103 (x forward, y left, z up; roll about x, pitch about
  y, yaw about z, the rotation ``Rz(yaw) Ry(pitch) Rx(roll)``): **positive pitch is nose
  down** (a positive rotation about +y turns x toward -z).

Defaults: a Bosch BMI088 (the IMU of many robots and flight controllers), typical figures of
its datasheet (BST-BMI088-DS001): gyroscope noise density 0.014 deg/s/sqrt(Hz) (2.44e-4
rad/s/sqrt(Hz)), zero-rate offset +-1 deg/s, bias stability 2 deg/h; accelerometer noise
density 175 ug/sqrt(Hz) (1.72e-3 m/s^2/sqrt(Hz)), zero-g offset +-20 mg (0.196 m/s^2); output
data rate up to 2 kHz (gyroscope) / 1.6 kHz (accelerometer), run here at 400 Hz.  The
gyroscope's constant bias defaults to 0.1 deg/s (1.75e-3 rad/s, 1 sigma): what is left of the
+-1 deg/s offset after the at-rest calibration every IMU driver does at start-up; the
accelerometer's is the datasheet's 20 mg, uncalibrated.  The random walks (1e-4
rad/s^2/sqrt(Hz) and 4e-4 m/s^3/sqrt(Hz)) are no datasheet figures: values of the order
calibrations of MEMS IMUs of this class find (Allan variance), on the pessimistic side.
The chip gives no orientation: ``imu/data``'s is that of an attitude filter (e.g.
imu_filter_madgwick) behind it, modelled as the true orientation turned by a white small
rotation of ``orientation_noise`` (0.1 deg, 1 sigma) per axis; its yaw does not drift.  The
latency (2 ms) stands for the sensor's filter delay and the driver's transport.

Noise model (as Kalibr's): white noise of density ``N`` sampled at ``rate_hz`` has the
standard deviation ``N * sqrt(rate_hz)`` per sample; a bias random walk of density ``W`` moves
by ``W * sqrt(dt)`` (1 sigma) over ``dt``.  The covariances published are diagonal: the
white noise' variance plus the spread of the constant bias (the error of one sample about the
truth).  Each sample's ``stamp`` is its measurement time, the state it holds that of
``stamp``; it is released at ``stamp + latency``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from chariot_model.odometry import quaternion_yaw
from chariot_model.schema import check_values, default_of, ParamSpec
from chariot_model.validation import ConfigError

IMU_FRAME = 'imu_link'          # the URDF link of the IMU (tf_prefix put before it)
GRAVITY = 9.81                  # [m/s^2] the physics' gravity (chariot_sim.physics)
TIME_EPS = 1e-9                 # [s] sample-time comparisons

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Cov9 = tuple[float, float, float, float, float, float, float, float, float]

IMU_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('imu.rate_hz', 400.0, '[Hz] IMU output rate (imu/data), sampled on the sim '
              'clock; at most one sample per physics step', 200.0, 4000.0, True),
    ParamSpec('imu.latency', 0.002, '[s] each sample is published this long after it is '
              'measured (its stamp: the measurement time)', 0.0, 0.1, True),
    ParamSpec('imu.gyro_noise_density', 2.44e-4, '[rad/s/sqrt(Hz)] gyroscope white noise '
              '(BMI088: 0.014 deg/s/sqrt(Hz))', 0.0, 0.1, True),
    ParamSpec('imu.accel_noise_density', 1.72e-3, '[m/s^2/sqrt(Hz)] accelerometer white '
              'noise (BMI088: 175 ug/sqrt(Hz))', 0.0, 1.0, True),
    ParamSpec('imu.gyro_bias_stddev', 1.75e-3, '[rad/s] spread (1 sigma) of the constant '
              'gyroscope bias drawn per axis at start (0.1 deg/s: after start-up '
              'calibration)', 0.0, 0.5, True),
    ParamSpec('imu.gyro_bias_walk', 1.0e-4, '[rad/s^2/sqrt(Hz)] gyroscope bias random walk',
              0.0, 0.1, True),
    ParamSpec('imu.accel_bias_stddev', 0.196, '[m/s^2] spread (1 sigma) of the constant '
              'accelerometer bias drawn per axis at start (BMI088 zero-g offset 20 mg)',
              0.0, 5.0, True),
    ParamSpec('imu.accel_bias_walk', 4.0e-4, '[m/s^3/sqrt(Hz)] accelerometer bias random walk',
              0.0, 1.0, True),
    ParamSpec('imu.orientation_noise', 1.75e-3, '[rad] white noise (1 sigma, per axis) of '
              "the orientation (an attitude filter's output; 0.1 deg)", 0.0, 0.5, True),
    ParamSpec('imu.seed', 0, 'seed of the IMU noise and biases', 0, 2 ** 31 - 1, True),
)


def _default(name: str) -> Any:
    return default_of(IMU_PARAMETERS, name)


@dataclass(frozen=True)
class ImuParams:
    """The IMU's settings (see the module docstring for the defaults' source)."""

    rate_hz: float = _default('imu.rate_hz')                          # [Hz]
    latency: float = _default('imu.latency')                          # [s]
    gyro_noise_density: float = _default('imu.gyro_noise_density')    # [rad/s/sqrt(Hz)]
    accel_noise_density: float = _default('imu.accel_noise_density')  # [m/s^2/sqrt(Hz)]
    gyro_bias_stddev: float = _default('imu.gyro_bias_stddev')        # [rad/s]
    gyro_bias_walk: float = _default('imu.gyro_bias_walk')            # [rad/s^2/sqrt(Hz)]
    accel_bias_stddev: float = _default('imu.accel_bias_stddev')      # [m/s^2]
    accel_bias_walk: float = _default('imu.accel_bias_walk')          # [m/s^3/sqrt(Hz)]
    orientation_noise: float = _default('imu.orientation_noise')      # [rad]
    seed: int = _default('imu.seed')

    def __post_init__(self) -> None:
        """Validate the settings with the schema's ranges."""
        check_values(IMU_PARAMETERS, {f'imu.{name}': getattr(self, name)
                                      for name in IMU_FIELDS}, 'imu')

    @property
    def period(self) -> float:
        """Return the sample period [s]."""
        return 1.0 / self.rate_hz

    @property
    def gyro_noise_std(self) -> float:
        """Return the gyroscope's white noise per sample [rad/s] (1 sigma)."""
        return self.gyro_noise_density * math.sqrt(self.rate_hz)

    @property
    def accel_noise_std(self) -> float:
        """Return the accelerometer's white noise per sample [m/s^2] (1 sigma)."""
        return self.accel_noise_density * math.sqrt(self.rate_hz)


IMU_FIELDS = ('rate_hz', 'latency', 'gyro_noise_density', 'accel_noise_density',
              'gyro_bias_stddev', 'gyro_bias_walk', 'accel_bias_stddev', 'accel_bias_walk',
              'orientation_noise', 'seed')


def imu_from_params(values: Mapping[str, Any]) -> ImuParams:
    """
    Build :class:`ImuParams` from the ``imu.*`` values among ``values`` (dotted names).

    Other names are not looked at (the rest of the sim section); absent ones take their
    defaults; a value out of range raises :class:`ConfigError` naming it.
    """
    given = {name: value for name, value in values.items() if name.startswith('imu.')}
    checked = check_values(IMU_PARAMETERS, given, 'imu')
    return ImuParams(**{name: checked[f'imu.{name}'] for name in IMU_FIELDS})


# -- quaternions and angles (x, y, z, w; REP 103) ---------------------------------------------

def quaternion_multiply(a: Sequence[float], b: Sequence[float]) -> Quat:
    """Return the Hamilton product ``a * b`` (apply ``b`` first, then ``a``)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def quaternion_from_rotation_vector(rx: float, ry: float, rz: float) -> Quat:
    """Return the rotation of angle ``|r|`` [rad] about the axis ``r``."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-12:
        return (0.5 * rx, 0.5 * ry, 0.5 * rz, 1.0)
    s = math.sin(0.5 * angle) / angle
    return (rx * s, ry * s, rz * s, math.cos(0.5 * angle))


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> Quat:
    """Return the orientation ``Rz(yaw) Ry(pitch) Rx(roll)`` [rad] (REP 103)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def rotation_matrix(q: Sequence[float]) -> tuple[Vec3, Vec3, Vec3]:
    """Return the rows of the rotation matrix of unit quaternion ``q`` (body -> world)."""
    x, y, z, w = q
    return ((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)),
            (2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)),
            (2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)))


def roll_of(q: Sequence[float]) -> float:
    """Return the roll [rad] of orientation ``q``: about x, positive left side up."""
    x, y, z, w = q
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def pitch_of(q: Sequence[float]) -> float:
    """Return the pitch [rad] of orientation ``q``: about the body y axis, positive nose down."""
    x, y, z, w = q
    return math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))


def roll_pitch_yaw(q: Sequence[float]) -> Vec3:
    """Return (roll, pitch, yaw) [rad] of ``q``: ``q = Rz(yaw) Ry(pitch) Rx(roll)``."""
    return roll_of(q), pitch_of(q), quaternion_yaw(*q)


def pitch_rate(q: Sequence[float], angular_velocity: Sequence[float]) -> float:
    """
    Return the rate [rad/s] of :func:`pitch_of` from body angular velocity (gyroscope).

    ``d pitch / dt = w_y cos(roll) - w_z sin(roll)`` (the ZYX Euler-angle kinematics): the
    gyroscope's y rate when the body does not roll.
    """
    roll = roll_of(q)
    return angular_velocity[1] * math.cos(roll) - angular_velocity[2] * math.sin(roll)


def covariance(values: Sequence[float]) -> Cov9:
    """Return nine values (a row-major 3x3 covariance) as a :data:`Cov9`."""
    if len(values) != 9:
        raise ValueError(f'a 3x3 covariance needs 9 values, got {len(values)}')
    v = [float(x) for x in values]
    return (v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8])


def diagonal(variance: float) -> Cov9:
    """Return the row-major 3x3 covariance with ``variance`` on its diagonal."""
    v = float(variance)
    return (v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, v)


# -- samples and the model --------------------------------------------------------------------

@dataclass(frozen=True)
class ImuSample:
    """One IMU sample, as sensor_msgs/Imu carries it (REP 145; see the module docstring)."""

    stamp: float                       # [s] measurement time (sim clock)
    orientation: Quat                  # imu_link in the world frame, (x, y, z, w)
    angular_velocity: Vec3             # [rad/s] in imu_link
    linear_acceleration: Vec3          # [m/s^2] specific force in imu_link (+9.81 z at rest)
    orientation_covariance: Cov9 = diagonal(0.0)          # [rad^2] row-major
    angular_velocity_covariance: Cov9 = diagonal(0.0)     # [(rad/s)^2]
    linear_acceleration_covariance: Cov9 = diagonal(0.0)  # [(m/s^2)^2]

    def is_finite(self) -> bool:
        """Tell whether every value (stamp, data, covariances) is a finite number."""
        return all(math.isfinite(v) for v in (
            self.stamp, *self.orientation, *self.angular_velocity, *self.linear_acceleration,
            *self.orientation_covariance, *self.angular_velocity_covariance,
            *self.linear_acceleration_covariance))

    @property
    def pitch(self) -> float:
        """Return the pitch [rad] of the orientation (:func:`pitch_of`, nose down > 0)."""
        return pitch_of(self.orientation)

    @property
    def roll(self) -> float:
        """Return the roll [rad] of the orientation (:func:`roll_of`)."""
        return roll_of(self.orientation)

    @property
    def pitch_rate(self) -> float:
        """Return the pitch rate [rad/s] from the angular velocity (:func:`pitch_rate`)."""
        return pitch_rate(self.orientation, self.angular_velocity)


@dataclass(frozen=True)
class BodyState:
    """
    The true state of the body's frame (base_link) as the physics gives it.

    ``linear_velocity`` and ``angular_velocity`` are in the world frame, as PyBullet's
    ``getBaseVelocity``.
    """

    position: Vec3                     # [m] world
    orientation: Quat                  # base_link in the world, (x, y, z, w)
    linear_velocity: Vec3              # [m/s] world
    angular_velocity: Vec3             # [rad/s] world


def _cross(a: Sequence[float], b: Sequence[float]) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _apply(rows: tuple[Vec3, Vec3, Vec3], v: Sequence[float]) -> Vec3:
    return (rows[0][0] * v[0] + rows[0][1] * v[1] + rows[0][2] * v[2],
            rows[1][0] * v[0] + rows[1][1] * v[1] + rows[1][2] * v[2],
            rows[2][0] * v[0] + rows[2][1] * v[1] + rows[2][2] * v[2])


def _apply_transposed(rows: tuple[Vec3, Vec3, Vec3], v: Sequence[float]) -> Vec3:
    return (rows[0][0] * v[0] + rows[1][0] * v[1] + rows[2][0] * v[2],
            rows[0][1] * v[0] + rows[1][1] * v[1] + rows[2][1] * v[2],
            rows[0][2] * v[0] + rows[1][2] * v[1] + rows[2][2] * v[2])


class ImuModel:
    """
    Noisy, biased, delayed IMU samples of a body's true state, seeded (module docstring).

    Feed it every physics step (:meth:`update`); it measures at the first step at or after
    each multiple of the period (never twice in a step) and returns each sample once its
    latency has passed.  The accelerometer reads the mean acceleration of the IMU's point
    over the last sample interval (the velocity difference, as an integrating sensor), minus
    gravity, in ``imu_link``; the first sample reads gravity alone.  ``offset`` [m] is the
    IMU's position in base_link (its axes are base_link's).
    """

    def __init__(self, params: ImuParams, offset: Sequence[float] = (0.0, 0.0, 0.0),
                 gravity: float = GRAVITY) -> None:
        """Draw the constant biases from ``params.seed``; nothing is measured yet."""
        self.params = params
        self.offset: Vec3 = (float(offset[0]), float(offset[1]), float(offset[2]))
        self.gravity = gravity
        self._rng = np.random.default_rng(params.seed)
        gyro0 = self._rng.standard_normal(3) * params.gyro_bias_stddev
        accel0 = self._rng.standard_normal(3) * params.accel_bias_stddev
        self.gyro_bias: list[float] = [float(v) for v in gyro0]     # [rad/s] now
        self.accel_bias: list[float] = [float(v) for v in accel0]   # [m/s^2] now
        self._period = params.period
        self._next = 0                      # index of the next sample time
        self._previous: tuple[float, Vec3] | None = None   # (t, IMU point velocity, world)
        self._pending: deque[tuple[float, ImuSample]] = deque()
        g2, a2 = params.gyro_noise_std ** 2, params.accel_noise_std ** 2
        self.covariances = (diagonal(params.orientation_noise ** 2),
                            diagonal(g2 + params.gyro_bias_stddev ** 2),
                            diagonal(a2 + params.accel_bias_stddev ** 2))

    def due(self, t: float) -> bool:
        """Tell whether a measurement is due at sim time ``t`` [s]."""
        return t >= self._next * self._period - TIME_EPS

    def measure(self, t: float, state: BodyState) -> ImuSample:
        """Measure ``state`` at sim time ``t`` [s]; queue the sample for its release."""
        params = self.params
        rows = rotation_matrix(state.orientation)
        omega = state.angular_velocity
        lever = _apply(rows, self.offset)                    # IMU point from the origin, world
        w_x_r = _cross(omega, lever)
        velocity: Vec3 = (state.linear_velocity[0] + w_x_r[0],
                          state.linear_velocity[1] + w_x_r[1],
                          state.linear_velocity[2] + w_x_r[2])
        previous = self._previous
        if previous is not None and t - previous[0] > TIME_EPS:
            dt = t - previous[0]
            accel = tuple((velocity[i] - previous[1][i]) / dt for i in range(3))
        else:
            dt = self._period
            accel = (0.0, 0.0, 0.0)
        self._previous = (t, velocity)
        force = _apply_transposed(rows, (accel[0], accel[1], accel[2] + self.gravity))
        rate = _apply_transposed(rows, omega)
        n = self._rng.standard_normal(15).tolist()
        walk_g = params.gyro_bias_walk * math.sqrt(dt)
        walk_a = params.accel_bias_walk * math.sqrt(dt)
        gb, ab = self.gyro_bias, self.accel_bias
        for i in range(3):
            gb[i] += walk_g * n[9 + i]
            ab[i] += walk_a * n[12 + i]
        sg, sa, so = params.gyro_noise_std, params.accel_noise_std, params.orientation_noise
        turned = quaternion_multiply(state.orientation, quaternion_from_rotation_vector(
            so * n[6], so * n[7], so * n[8]))
        norm = math.sqrt(sum(c * c for c in turned))
        sample = ImuSample(
            stamp=t,
            orientation=(turned[0] / norm, turned[1] / norm, turned[2] / norm, turned[3] / norm),
            angular_velocity=(rate[0] + gb[0] + sg * n[0], rate[1] + gb[1] + sg * n[1],
                              rate[2] + gb[2] + sg * n[2]),
            linear_acceleration=(force[0] + ab[0] + sa * n[3], force[1] + ab[1] + sa * n[4],
                                 force[2] + ab[2] + sa * n[5]),
            orientation_covariance=self.covariances[0],
            angular_velocity_covariance=self.covariances[1],
            linear_acceleration_covariance=self.covariances[2])
        self._pending.append((t + params.latency, sample))
        self._next = math.floor((t + TIME_EPS) / self._period) + 1
        return sample

    def ready(self, t: float) -> list[ImuSample]:
        """Return (once) the samples whose release time has come by sim time ``t`` [s]."""
        out = []
        pending = self._pending
        while pending and pending[0][0] <= t + TIME_EPS:
            out.append(pending.popleft()[1])
        return out

    def update(self, t: float, read: Callable[[], BodyState]) -> list[ImuSample]:
        """
        Run the IMU at sim time ``t`` [s] (call it every physics step).

        ``read`` returns the body's true state; it is only called when a measurement is due.
        Returns the samples released now (oldest first).
        """
        if self.due(t):
            self.measure(t, read())
        return self.ready(t)


def check_rate(params: ImuParams, physics_dt: float) -> None:
    """Raise :class:`ConfigError` if the physics steps too seldom for the IMU's rate."""
    if physics_dt > params.period + TIME_EPS:
        raise ConfigError(f'imu.rate_hz {params.rate_hz:g} needs a physics step of at most '
                          f'{params.period:g} s, got physics_dt {physics_dt:g} s')
