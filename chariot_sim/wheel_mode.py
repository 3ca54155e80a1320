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
Wheel mode on the PyBullet robot: the shared driver on a :class:`ChariotSim`.

:class:`WheelModeDriver` is :class:`chariot_model.wheel_driver.WheelDriver` (the mode machine,
kickstand, balance law and phase actions the bridge runs too) on :class:`SimRobot`, the
:class:`~chariot_model.wheel_driver.WheelRobot` of the PyBullet robot: the pitch and pitch
rate of the IMU model (:mod:`chariot_model.imu`: noisy, biased, delayed samples of the
physics' true state, fed every physics step by :meth:`WheelModeDriver.sense`), the wheel
encoders, the feet's contacts, the wheels torque-controlled
(:meth:`chariot_sim.physics.ChariotSim.set_wheel_torques`) and the legs moved in joint space
(:meth:`chariot_sim.physics.ChariotSim.set_leg_joints`).  The walking phases (``walk``,
``settle``) stay with the gait (:mod:`chariot_sim.pybullet_engine`).
"""

from __future__ import annotations

from collections.abc import Sequence
import math

from chariot_model.balance import BalanceInput, BalanceLaw, BalanceParams
from chariot_model.geometry import RobotGeometry
from chariot_model.imu import ImuModel, ImuParams, ImuSample
from chariot_model.modes import ModeParams
from chariot_model.wheel_driver import Health, Measurement, reference_still, WheelDriver
from chariot_sim.physics import ChariotSim

SLOW_DOWN_MAX = 60.0   # [s] a reference not still after this long: the slow-down is inf


def slow_down_time(law: BalanceLaw) -> float:
    """
    Return how long [s] the ``slow`` phase commands from the law's state now: to a still reference.

    ``slow`` asks the law for a stop (``BalanceStep.step(stop=True)``: the time-optimal
    braking path within the acceleration limit and ``jerk_max``, at rest in finite time); the
    phase ends when the reference is still (speed and acceleration below
    :data:`chariot_model.wheel_driver.STILL_REFERENCE`) and the measured speed below
    ``stop_speed``.  A copy of the law is stepped on that path on a body that follows its
    reference exactly (no lag, no push), so the time is the commanded slowing and nothing
    else.
    """
    probe = law.stepper.copy()      # the law's own state, stepped apart from it
    dt = law.params.control_period
    radius = law.model.wheel_radius
    t = 0.0
    while not reference_still(probe.v_ref, probe.accel_ref):
        if t >= SLOW_DOWN_MAX:
            return math.inf
        rate = probe.v_ref / radius
        probe.step(BalanceInput(0.0, 0.0, (rate, rate), 0.0), 0.0, 0.0, False, True)
        t += dt
    return t


class SimRobot:
    """The :class:`~chariot_model.wheel_driver.WheelRobot` of a :class:`ChariotSim`."""

    def __init__(self, sim: ChariotSim) -> None:
        """Measure and drive ``sim``; :attr:`sample` is the newest released IMU sample."""
        self.sim = sim
        self.sample: ImuSample | None = None
        self._checked: tuple[ImuSample | None, bool] = (None, True)   # (sample, finite)

    def imu(self) -> Measurement:
        """Return the newest IMU sample's pitch and pitch rate, age and finiteness."""
        sample = self.sample
        if sample is None:
            return Measurement(0.0, 0.0, age=math.inf)
        if sample is not self._checked[0]:       # each sample checked once (39 values)
            self._checked = (sample, sample.is_finite())
        return Measurement(pitch=sample.pitch, pitch_rate=sample.pitch_rate,
                           age=self.sim.t - sample.stamp, finite=self._checked[1])

    def health(self) -> Health:
        """Return a healthy robot: one IMU, the wheels answer, commands fresh (the sim's)."""
        return Health()

    def leg_angles(self) -> Sequence[Sequence[float]]:
        """Return every leg's joint angles [rad]."""
        return self.sim.leg_angles()

    def wheel_angles(self) -> tuple[float, float]:
        """Return the wheel angles [rad]."""
        angles = self.sim.joints().position[-2:]
        return (angles[0], angles[1])

    def wheel_rates(self) -> tuple[float, float]:
        """Return the wheel rates [rad/s] of the physics."""
        rates = self.sim.joints().velocity[-2:]
        return (rates[0], rates[1])

    def feet_touching(self) -> Sequence[bool]:
        """Tell which feet touch the ground (the physics' contacts)."""
        return self.sim.foot_contacts()

    def feet_landed(self) -> Sequence[bool]:
        """Tell which legs touched down since their stop-on-contact move."""
        return self.sim.legs_landed()

    def body_speed(self) -> float:
        """Return the body's forward speed [m/s] (ground truth)."""
        return self.sim.base().linear[0]

    def set_leg_joints(self, goals: Sequence[Sequence[float]], speed: float,
                       stop_on_contact: bool = False) -> None:
        """Move the legs in joint space (:meth:`ChariotSim.set_leg_joints`)."""
        self.sim.set_leg_joints(goals, speed, stop_on_contact=stop_on_contact)

    def hold_legs(self) -> None:
        """Hold the legs where their references are."""
        self.sim.hold_legs()

    def set_wheel_torques(self, left: float, right: float) -> bool:
        """Drive the wheels by torque [N m]."""
        return self.sim.set_wheel_torques(left, right)

    def stop_wheels(self) -> None:
        """Give the wheels back to their velocity loop, at rest."""
        self.sim.wheel_velocity_loop()
        self.sim.set_wheels(0.0, 0.0)


class WheelModeDriver(WheelDriver):
    """The shared :class:`WheelDriver` driving a :class:`ChariotSim` (see the module)."""

    def __init__(self, sim: ChariotSim, robot: RobotGeometry, balance: BalanceParams,
                 modes: ModeParams, imu: ImuParams | None = None) -> None:
        """
        Build the model from the nominal URDF (not the physics' own) at the tucked pose.

        ``imu`` (default: :class:`chariot_model.imu.ImuParams`' defaults, a BMI088) sets
        the IMU's noise, bias and latency.
        """
        self.sim = sim
        self.sim_robot = SimRobot(sim)
        super().__init__(self.sim_robot, robot, balance, modes, sim.t)
        self.imu = ImuModel(imu or ImuParams(), robot.imu_offset)
        self.control_steps = max(1, round(balance.control_period / sim.params.physics_dt))

    @property
    def sample(self) -> ImuSample | None:
        """Return the newest IMU sample released: the balance law's measurement."""
        return self.sim_robot.sample

    @sample.setter
    def sample(self, sample: ImuSample | None) -> None:
        self.sim_robot.sample = sample

    def sense(self) -> None:
        """Run the IMU after a physics step (every step: it samples at its own rate)."""
        for sample in self.imu.update(self.sim.t, self.sim.body_state):
            self.sample = sample

    def measure(self) -> Measurement:
        """Return the newest IMU sample's pitch and pitch rate, age and finiteness."""
        return self.sim_robot.imu()

    def stance_feet(self) -> Sequence[tuple[float, float]]:
        """Return the measured feet (x, y) in base_link: where the gait restarts."""
        return [(x, y) for x, y, _ in self.sim.foot_positions()]
