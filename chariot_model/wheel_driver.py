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
Wheel mode's driver, ROS-free and shared by the PyBullet robot and the bridge's cycle.

:class:`WheelDriver` runs, every ``wheel_mode.control_period`` (5 ms, the bridge's cycle), the
shared mode machine and kickstand (:mod:`chariot_model.modes`) and the shared balance law
(:mod:`chariot_model.balance`: the LQR on pitch, pitch rate and the wheel rates, the integral
trim, the legs as a counterweight, Eq. B-5) on what a robot measures, and enters each phase's
actions: the legs moved in joint space to the tucked pose (``unload``, ``lift``) and back
down to the stance until each foot touches (``lower``, ``kickstand``: landing on contact),
the wheels torque-controlled while balancing and back in their velocity loop at rest once a
foot carries the pitch (``share``, ``hold``).  The walking phases (``walk``, ``settle``)
stay with the gait: :meth:`WheelDriver.gait_step` only steps the machine.

The robot is anything with the small :class:`WheelRobot` protocol: the PyBullet robot
(:class:`chariot_sim.wheel_mode.WheelModeDriver`'s adapter around
:class:`chariot_sim.physics.ChariotSim`) and the bridge's joint boards
(:mod:`chariot_hw.wheel_cycle`: the encoders, the IMU intake, a touch estimate from the
joint state).  Imports the standard library and :mod:`chariot_model`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from chariot_model.balance import (BalanceInput, BalanceLaw, BalanceOutput, BalanceParams,
                                   Counterweight, counterweight, pendulum_model,
                                   tucked_positions)
from chariot_model.feet import FootTarget, ik_point, stance
from chariot_model.geometry import RobotGeometry
from chariot_model.kinematics import robot_kinematics
from chariot_model.modes import (Decision, KickstandInputs, KickstandMonitor, Mode,
                                 ModeInputs, ModeMachine, ModeParams, Phase, TransitionRecord)
from chariot_model.urdf import build_urdf
from chariot_model.validation import require

Angles = tuple[float, float, float]
SHIFT_DEADBAND = 1e-4   # [m] counterweight goals closer than this to the last are not sent
STILL_REFERENCE = 1e-3  # [m/s], [m/s^2] the law's reference speed and acceleration: still


def reference_still(v_ref: float, accel_ref: float) -> bool:
    """Tell whether the balance law's reference is still (both within STILL_REFERENCE)."""
    return abs(v_ref) < STILL_REFERENCE and abs(accel_ref) < STILL_REFERENCE


@dataclass(frozen=True)
class Measurement:
    """What the balance law is given: IMU pitch and pitch rate, its age and health."""

    pitch: float         # [rad]
    pitch_rate: float    # [rad/s]
    age: float = 0.0     # [s] of the newest sample
    finite: bool = True


@dataclass(frozen=True)
class Health:
    """The kickstand's inputs a robot has beside the IMU sample (:class:`KickstandInputs`)."""

    imu_publishers: int = 1        # publishers seen on imu/data
    wheel_board_ok: bool = True    # the wheel board answers
    command_age: float = 0.0       # [s] since the newest command


@dataclass(frozen=True)
class RobotReport:
    """A robot's machine as it reports itself (``locomotion_state``: :mod:`chariot_ros`)."""

    phase: Phase
    fault: str | None = None       # latched (the kickstand's cause)
    speed: float = 0.0             # [m/s] measured forward speed
    feet_down: bool = True         # every foot touches (landed, while lowering)
    legs_tucked: bool = False      # every leg joint within tuck_tolerance of the tuck
    still: bool = True             # the balance law's reference is at rest
    pitch: float = 0.0             # [rad] measured (the IMU), nose down positive
    available: bool = True         # the robot can balance (else: why not, in ``note``)
    note: str = ''

    @property
    def mode(self) -> Mode:
        """Return the robot's mode."""
        return self.phase.mode


class WheelRobot(Protocol):
    """What the driver needs of a robot: its measurements and its actions."""

    def imu(self) -> Measurement:
        """Return the newest IMU sample's pitch and pitch rate, its age and finiteness."""

    def health(self) -> Health:
        """Return the rest of what the kickstand watches."""

    def leg_angles(self) -> Sequence[Sequence[float]]:
        """Return every leg's measured joint angles [rad] (config order: yaw, hip, knee)."""

    def wheel_angles(self) -> tuple[float, float]:
        """Return the wheel encoder angles [rad] (left, right)."""

    def wheel_rates(self) -> tuple[float, float]:
        """Return the wheel rates [rad/s] (left, right) as the robot measures them."""

    def feet_touching(self) -> Sequence[bool]:
        """Tell, per leg, whether its foot touches the ground now."""

    def feet_landed(self) -> Sequence[bool]:
        """Tell, per leg, whether it touched down since the last ``stop_on_contact`` move."""

    def body_speed(self) -> float:
        """Return the measured forward speed [m/s] of the body."""

    def set_leg_joints(self, goals: Sequence[Sequence[float]], speed: float,
                       stop_on_contact: bool = False) -> None:
        """Move every leg's joints to ``goals`` at ``speed`` [rad/s] (a leg stops on touch)."""

    def hold_legs(self) -> None:
        """Hold every leg's joint references where they are."""

    def set_wheel_torques(self, left: float, right: float) -> bool:
        """Drive the wheels by torque [N m] (clipped to the wheel torque limit)."""

    def stop_wheels(self) -> None:
        """Give the wheels back to their velocity loop, at rest."""


class WheelDriver:
    """The mode machine, kickstand and balance law driving a :class:`WheelRobot`."""

    def __init__(self, robot: WheelRobot, geometry: RobotGeometry, balance: BalanceParams,
                 modes: ModeParams, t: float = 0.0) -> None:
        """Build the model from the nominal URDF of ``geometry`` at the tucked pose."""
        self.robot = robot
        self.geometry = geometry
        self.params = modes
        self.machine = ModeMachine(modes, t, walking_since=0.0)   # walking from the start
        self.monitor = KickstandMonitor(modes)
        positions = tucked_positions(geometry, modes.tuck_hip, modes.tuck_knee)
        kins = robot_kinematics(geometry)
        self.tuck: list[Angles] = [(positions[k.joint_names[0]], positions[k.joint_names[1]],
                                    positions[k.joint_names[2]]) for k in kins]
        low = [FootTarget(t.x, t.y, t.z - modes.lower_depth) for t in stance(geometry)]
        self.down: list[Angles] = [k.inverse(*ik_point(t, geometry)).q
                                   for k, t in zip(kins, low, strict=True)]
        urdf = build_urdf(geometry)
        self.model = pendulum_model(geometry, urdf, positions)
        self.law = BalanceLaw(geometry, self.model, balance)
        # the legs as a counterweight while accelerating (Eq. B-5), hips only
        self.counterweight: Counterweight | None = None
        if balance.counterweight_max > 0.0:
            self.counterweight = counterweight(geometry, urdf, positions)
            require(self.counterweight.shift_max >= balance.counterweight_max,
                    f'wheel_mode.counterweight_max {balance.counterweight_max:g} m beyond '
                    f'what the legs give ({self.counterweight.shift_max:.3f} m)')
        self.counterweight_speed = balance.counterweight_speed
        self._shift_goal = 0.0       # [m] the counterweight's last goal
        self.control_period = balance.control_period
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
        return self.robot.body_speed()

    def request(self, mode: str, active: bool = True) -> Decision:
        """Ask the machine for ``mode`` (``active``: the robot can serve it)."""
        return self.machine.request(mode, ModeInputs(speed=self.speed(), active=active))

    def legs_tucked(self) -> bool:
        """Whether every leg joint is within ``tuck_tolerance`` of the tucked pose."""
        tol = self.params.tuck_tolerance
        pairs = zip(self.robot.leg_angles(), self.tuck, strict=True)
        return all(abs(q - g) <= tol for angles, goal in pairs
                   for q, g in zip(angles, goal, strict=True))

    def gait_step(self, swinging: bool, dt: float,
                  feet_down: bool | None = None) -> list[TransitionRecord]:
        """
        Step the machine after a gait cycle (``walk``, ``settle``); enter what follows.

        ``feet_down`` (None: every foot touching, :meth:`WheelRobot.feet_touching`) is what
        the machine reads as every foot down.
        """
        down = all(self.robot.feet_touching()) if feet_down is None else feet_down
        inputs = ModeInputs(speed=self.robot.body_speed(), feet_down=down, swinging=swinging)
        return self._advance(inputs, dt)

    def tick(self, cmd_v: float, cmd_omega: float,
             fault: str | None = None) -> list[TransitionRecord]:
        """
        One control period of the balancing and holding phases (call every period).

        ``fault`` is a cause from outside the kickstand's own checks (the bridge's latched
        safe state), taken before theirs.
        """
        robot, phase = self.robot, self.phase
        if phase in (Phase.LOWER, Phase.KICKSTAND) and not self._imu_off and \
                any(robot.feet_landed()):
            self._imu_off = True          # a foot carries the pitch now: wheels hold still
            robot.stop_wheels()
        found = None
        if phase.balancing and not self._imu_off:
            measured = self.measured = robot.imu()
            rates = self._encoder_rates()
            moving = phase is Phase.BALANCE
            airborne = phase is Phase.LIFT and not any(robot.feet_touching())
            weighing = phase in (Phase.BALANCE, Phase.SLOW) and self.counterweight is not None
            out = self.last = self.law.step(
                BalanceInput(measured.pitch, measured.pitch_rate, (rates[0], rates[1]),
                             self.com_shift() if weighing else 0.0),
                cmd_v if moving else 0.0, cmd_omega if moving else 0.0,
                trim=airborne or phase in (Phase.BALANCE, Phase.SLOW),
                stop=phase is Phase.SLOW)
            robot.set_wheel_torques(*out.torques)
            if weighing:
                self._move_counterweight(out.com_shift_ref)
            if phase is not Phase.KICKSTAND:
                health = robot.health()
                found = self.monitor.check(KickstandInputs(
                    imu_age=measured.age, imu_finite=measured.finite,
                    imu_publishers=health.imu_publishers,
                    pitch_error=measured.pitch - self.model.balance_pitch - out.trim,
                    saturated=out.saturated, wheel_board_ok=health.wheel_board_ok,
                    command_age=health.command_age), self.control_period)
        if fault is not None and phase is not Phase.KICKSTAND:
            found = fault
        feet = all(robot.feet_landed()) if phase in (Phase.LOWER, Phase.KICKSTAND) else \
            all(robot.feet_touching())
        last = self.last
        still = last is None or reference_still(last.v_ref, last.accel_ref)
        inputs = ModeInputs(speed=self.speed(), feet_down=feet, still=still,
                            legs_tucked=phase is Phase.LIFT and self.legs_tucked(),
                            fault=found)
        return self._advance(inputs, self.control_period)

    def report(self, available: bool = True, note: str = '') -> RobotReport:
        """Return the machine's phase, latched fault and what it measured last."""
        return RobotReport(phase=self.phase, fault=self.machine.fault, speed=self.speed(),
                           feet_down=self.inputs.feet_down, legs_tucked=self.legs_tucked(),
                           still=self.inputs.still, pitch=self.measured.pitch,
                           available=available, note=note)

    def com_shift(self) -> float:
        """Return the CoM shift [m] the legs give now (their hips' offsets from the tuck)."""
        assert self.counterweight is not None
        return self.counterweight.shift_of(self.robot.leg_angles())

    def _move_counterweight(self, shift: float) -> None:
        """Send the hips to the tuck moved for a CoM shift ``shift`` [m] (Eq. B-5)."""
        assert self.counterweight is not None
        settled = shift != 0.0 or self._shift_goal == 0.0      # a return to 0 is sent
        if settled and abs(shift - self._shift_goal) < SHIFT_DEADBAND:
            return        # the reference at a steady speed: nothing to send (cost per tick)
        self._shift_goal = shift
        self.robot.set_leg_joints(self.counterweight.goals(shift), self.counterweight_speed)

    def _encoder_rates(self) -> tuple[float, float]:
        """Return the wheel rates [rad/s] as the encoders give them: angle change per period."""
        angles = self.robot.wheel_angles()
        previous, self._wheel_angles = self._wheel_angles, angles
        if previous is None:
            return self.robot.wheel_rates()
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
        robot, p = self.robot, self.params
        if phase is Phase.UNLOAD:
            self._imu_off = False
            robot.set_leg_joints(self.tuck, p.unload_speed)
            robot.stop_wheels()
        elif phase is Phase.LIFT:
            self._shift_goal = 0.0
            self.law.reset()
            self._wheel_angles = None
            self.monitor.reset()
            robot.set_leg_joints(self.tuck, p.lift_speed)
        elif phase is Phase.LOWER:
            robot.set_leg_joints(self.down, p.lower_speed, stop_on_contact=True)
        elif phase is Phase.KICKSTAND:
            robot.set_leg_joints(self.down, p.kickstand_speed, stop_on_contact=True)
            cause = inputs.fault or ''
            if cause.startswith(('IMU', 'imu/data', 'wheel board', 'commands stale')):
                # nothing to balance on, or nothing to drive by (the body caught at rest, not
                # balanced with the legs coming down: the tucked model's law is off then)
                self._imu_off = True          # wheels hold still
                robot.stop_wheels()
        elif phase in (Phase.SHARE, Phase.HOLD):
            robot.hold_legs()
            robot.stop_wheels()
