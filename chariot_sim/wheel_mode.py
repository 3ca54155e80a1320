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
Wheel mode on the PyBullet robot: the mode machine, the balance law and the tucked legs.

:class:`WheelModeDriver` runs, every ``wheel_mode.control_period`` (5 ms, the bridge's cycle),
what the bridge will run on the robot: the shared mode machine and kickstand
(:mod:`chariot_model.modes`) and the shared balance law (:mod:`chariot_model.balance`) on the
pitch and pitch rate of the IMU model (:mod:`chariot_model.imu`: noisy, biased, delayed
samples of the physics' true state, fed every physics step by :meth:`WheelModeDriver.sense`)
and the wheel encoder rates,
the wheels torque-controlled (:meth:`chariot_sim.physics.ChariotSim.set_wheel_torques`), the
legs moved in joint space to the tucked pose and back down to the stance until each foot
touches (:meth:`chariot_sim.physics.ChariotSim.set_leg_joints`).  The walking phases
(``walk``, ``settle``) stay with the gait (:mod:`chariot_sim.pybullet_engine`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

from chariot_model.balance import (BalanceInput, BalanceLaw, BalanceOutput, BalanceParams,
                                   Counterweight, counterweight, pendulum_model,
                                   tucked_positions)
from chariot_model.feet import FootTarget, ik_point, stance
from chariot_model.geometry import RobotGeometry
from chariot_model.imu import ImuModel, ImuParams, ImuSample
from chariot_model.kinematics import robot_kinematics
from chariot_model.modes import (Decision, KickstandInputs, KickstandMonitor, ModeInputs,
                                 ModeMachine, ModeParams, Phase, TransitionRecord)
from chariot_model.urdf import build_urdf
from chariot_model.validation import require
from chariot_sim.physics import ChariotSim

Angles = tuple[float, float, float]
SHIFT_DEADBAND = 1e-4   # [m] counterweight goals closer than this to the last are not sent


@dataclass(frozen=True)
class Measurement:
    """What the balance law is given: IMU pitch and pitch rate, its age and health."""

    pitch: float         # [rad]
    pitch_rate: float    # [rad/s]
    age: float = 0.0     # [s] of the newest sample
    finite: bool = True


class WheelModeDriver:
    """The mode machine, kickstand and balance law driving a :class:`ChariotSim`."""

    def __init__(self, sim: ChariotSim, robot: RobotGeometry, balance: BalanceParams,
                 modes: ModeParams, imu: ImuParams | None = None) -> None:
        """
        Build the model from the nominal URDF (not the physics' own) at the tucked pose.

        ``imu`` (default: :class:`chariot_model.imu.ImuParams`' defaults, a BMI088) sets
        the IMU's noise, bias and latency.
        """
        self.sim = sim
        self.imu = ImuModel(imu or ImuParams(), robot.imu_offset)
        self.sample: ImuSample | None = None     # the newest released IMU sample
        self._checked: tuple[ImuSample | None, bool] = (None, True)   # (sample, finite)
        self.robot = robot
        self.params = modes
        self.machine = ModeMachine(modes, sim.t, walking_since=0.0)   # walking from the start
        self.monitor = KickstandMonitor(modes)
        positions = tucked_positions(robot, modes.tuck_hip, modes.tuck_knee)
        kins = robot_kinematics(robot)
        self.tuck: list[Angles] = [(positions[k.joint_names[0]], positions[k.joint_names[1]],
                                    positions[k.joint_names[2]]) for k in kins]
        low = [FootTarget(t.x, t.y, t.z - modes.lower_depth) for t in stance(robot)]
        self.down: list[Angles] = [k.inverse(*ik_point(t, robot)).q
                                   for k, t in zip(kins, low, strict=True)]
        urdf = build_urdf(robot)
        self.model = pendulum_model(robot, urdf, positions)
        self.law = BalanceLaw(robot, self.model, balance)
        # the legs as a counterweight while accelerating (Eq. B-5), hips only
        self.counterweight: Counterweight | None = None
        if balance.counterweight_max > 0.0:
            self.counterweight = counterweight(robot, urdf, positions)
            require(self.counterweight.shift_max >= balance.counterweight_max,
                    f'wheel_mode.counterweight_max {balance.counterweight_max:g} m beyond '
                    f'what the legs give ({self.counterweight.shift_max:.3f} m)')
        self.counterweight_speed = balance.counterweight_speed
        self._shift_goal = 0.0       # [m] the counterweight's last goal
        dt = sim.params.physics_dt
        self.control_period = balance.control_period
        self.control_steps = max(1, round(balance.control_period / dt))
        self.last: BalanceOutput | None = None
        self.measured = Measurement(0.0, 0.0)
        self._imu_off = False        # wheels not balanced (IMU fault, or a foot down again)
        self._wheel_angles: tuple[float, float] | None = None   # at the last balancing tick
        self.inputs = ModeInputs()   # what the machine read at its last step (a report's)

    @property
    def phase(self) -> Phase:
        """Return the machine's phase."""
        return self.machine.phase

    def walking(self) -> bool:
        """Tell whether the machine is back in the gait's own phase (``walk``)."""
        return self.machine.phase is Phase.WALK

    def speed(self) -> float:
        """Measured forward speed [m/s] (the law's in wheel mode, the body's otherwise)."""
        if self.phase.balancing and self.last is not None:
            return self.last.v
        return self.sim.base().linear[0]

    def request(self, mode: str) -> Decision:
        """Ask the machine for ``mode``."""
        return self.machine.request(mode, ModeInputs(speed=self.speed()))

    def sense(self) -> None:
        """Run the IMU after a physics step (every step: it samples at its own rate)."""
        for sample in self.imu.update(self.sim.t, self.sim.body_state):
            self.sample = sample

    def measure(self) -> Measurement:
        """Return the newest IMU sample's pitch and pitch rate, age and finiteness."""
        sample = self.sample
        if sample is None:
            return Measurement(0.0, 0.0, age=math.inf)
        if sample is not self._checked[0]:       # each sample checked once (39 values)
            self._checked = (sample, sample.is_finite())
        return Measurement(pitch=sample.pitch, pitch_rate=sample.pitch_rate,
                           age=self.sim.t - sample.stamp, finite=self._checked[1])

    def legs_tucked(self) -> bool:
        """Whether every leg joint is within ``tuck_tolerance`` of the tucked pose."""
        tol = self.params.tuck_tolerance
        pairs = zip(self.sim.leg_angles(), self.tuck, strict=True)
        return all(abs(q - g) <= tol for angles, goal in pairs
                   for q, g in zip(angles, goal, strict=True))

    def gait_step(self, swinging: bool, dt: float) -> list[TransitionRecord]:
        """Step the machine after a gait cycle (``walk``, ``settle``); enter what follows."""
        inputs = ModeInputs(speed=self.sim.base().linear[0],
                            feet_down=all(self.sim.foot_contacts()), swinging=swinging)
        return self._advance(inputs, dt)

    def tick(self, cmd_v: float, cmd_omega: float) -> list[TransitionRecord]:
        """One control period of the balancing and holding phases (call every period)."""
        sim, phase = self.sim, self.phase
        fault = None
        if phase in (Phase.LOWER, Phase.KICKSTAND) and not self._imu_off and \
                any(sim.legs_landed()):
            self._imu_off = True          # a foot carries the pitch now: wheels hold still
            sim.wheel_velocity_loop()
            sim.set_wheels(0.0, 0.0)
        if phase.balancing and not self._imu_off:
            measured = self.measured = self.measure()
            rates = self._encoder_rates()
            moving = phase is Phase.BALANCE
            airborne = phase is Phase.LIFT and not any(sim.foot_contacts())
            weighing = phase in (Phase.BALANCE, Phase.SLOW) and self.counterweight is not None
            out = self.last = self.law.step(
                BalanceInput(measured.pitch, measured.pitch_rate, (rates[0], rates[1]),
                             self.com_shift() if weighing else 0.0),
                cmd_v if moving else 0.0, cmd_omega if moving else 0.0,
                trim=airborne or phase in (Phase.BALANCE, Phase.SLOW))
            sim.set_wheel_torques(*out.torques)
            if weighing:
                self._move_counterweight(out.com_shift_ref)
            if phase is not Phase.KICKSTAND:
                fault = self.monitor.check(KickstandInputs(
                    imu_age=measured.age, imu_finite=measured.finite,
                    pitch_error=measured.pitch - self.model.balance_pitch - out.trim,
                    saturated=out.saturated), self.control_period)
        feet = all(sim.legs_landed()) if phase in (Phase.LOWER, Phase.KICKSTAND) else \
            all(sim.foot_contacts())
        last = self.last
        still = last is None or (abs(last.v_ref) < 1e-3 and abs(last.accel_ref) < 1e-3)
        inputs = ModeInputs(speed=self.speed(), feet_down=feet, still=still,
                            legs_tucked=phase is Phase.LIFT and self.legs_tucked(), fault=fault)
        return self._advance(inputs, self.control_period)

    def com_shift(self) -> float:
        """Return the CoM shift [m] the legs give now (their hips' offsets from the tuck)."""
        assert self.counterweight is not None
        return self.counterweight.shift_of(self.sim.leg_angles())

    def _move_counterweight(self, shift: float) -> None:
        """Send the hips to the tuck moved for a CoM shift ``shift`` [m] (Eq. B-5)."""
        assert self.counterweight is not None
        settled = shift != 0.0 or self._shift_goal == 0.0      # a return to 0 is sent
        if settled and abs(shift - self._shift_goal) < SHIFT_DEADBAND:
            return        # the reference at a steady speed: nothing to send (cost per tick)
        self._shift_goal = shift
        self.sim.set_leg_joints(self.counterweight.goals(shift), self.counterweight_speed)

    def _encoder_rates(self) -> tuple[float, float]:
        """Return the wheel rates [rad/s] as the bridge has them: angle change per period."""
        angles = self.sim.joints().position[-2:]
        previous, self._wheel_angles = self._wheel_angles, (angles[0], angles[1])
        if previous is None:
            rates = self.sim.joints().velocity[-2:]
            return (rates[0], rates[1])
        dt = self.control_period
        return ((angles[0] - previous[0]) / dt, (angles[1] - previous[1]) / dt)

    def _advance(self, inputs: ModeInputs, dt: float) -> list[TransitionRecord]:
        before = self.phase
        self.inputs = inputs
        records = self.machine.step(inputs, dt)
        if self.phase is not before:
            self._enter(self.phase, inputs)
        return records

    def _enter(self, phase: Phase, inputs: ModeInputs) -> None:
        sim, p = self.sim, self.params
        if phase is Phase.UNLOAD:
            self._imu_off = False
            sim.set_leg_joints(self.tuck, p.unload_speed)
            sim.set_wheels(0.0, 0.0)
        elif phase is Phase.LIFT:
            self._shift_goal = 0.0
            self.law.reset()
            self._wheel_angles = None
            self.monitor.reset()
            sim.set_leg_joints(self.tuck, p.lift_speed)
        elif phase is Phase.LOWER:
            sim.set_leg_joints(self.down, p.lower_speed, stop_on_contact=True)
        elif phase is Phase.KICKSTAND:
            sim.set_leg_joints(self.down, p.kickstand_speed, stop_on_contact=True)
            if inputs.fault is not None and inputs.fault.startswith('IMU'):
                self._imu_off = True          # no pitch to balance on: wheels hold still
                sim.wheel_velocity_loop()
                sim.set_wheels(0.0, 0.0)
        elif phase in (Phase.SHARE, Phase.HOLD):
            sim.hold_legs()
            sim.wheel_velocity_loop()
            sim.set_wheels(0.0, 0.0)

    def stance_feet(self) -> Sequence[tuple[float, float]]:
        """Return the measured feet (x, y) in base_link: where the gait restarts."""
        return [(x, y) for x, y, _ in self.sim.foot_positions()]
