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
Wheel mode in the bridge's control cycle: the boards as the shared driver's robot (ROS-free).

:class:`BridgeWheel` is the :class:`chariot_model.wheel_driver.WheelRobot` of the joint
boards, the one :class:`~chariot_model.wheel_driver.WheelDriver` (mode machine, kickstand,
balance law, phase actions; the sim runs the same) stepped by
:class:`chariot_hw.controller.Controller` every cycle:

- measurements, taken at the start of each cycle (:meth:`BridgeWheel.sense`): the leg and
  wheel joint states from the encoders, the newest ``imu/data`` sample the IMU intake accepted
  (pitch, pitch rate; its age from its receive time, finiteness; a second publisher counts as
  two), the wheel board's health, the age of the newest ``cmd_vel_limited``, the odometry's
  speed;
- the feet: the robot has no foot switches.  A foot touches (:meth:`BridgeWheel.feet_touching`)
  when the forward kinematics of its measured joints put the foot sphere within
  :data:`TOUCH_HEIGHT` of the ground (the body level on its wheels); while lowering on contact,
  a leg has landed (:meth:`BridgeWheel.feet_landed`) when its hip or knee lags its reference by
  more than ``touch_error`` while the joint has (nearly) stopped (below
  :data:`STALL_FRACTION` of the lowering speed) and its foot is within :data:`TOUCH_BAND` of
  the ground by the kinematics (a leg starting to move lags too, far above the ground): the
  ground holds the foot while the reference goes on down (it aims ``lower_depth`` below the
  ground); or, stopped within that band, when its reference has reached the goal (the
  lowering is over: a fast kickstand's reference arrives before the lag grows; a foot that
  found no ground by then counts as landed too: the limit of an estimate without switches),
  the band then also taken about the axle of the body pitched as the newest finite IMU
  sample says (the last one carried while the IMU is silent or NaN): the front feet of a
  body fallen forward onto them stop 5-10 cm "above" a level body's ground, and with the
  wheel board silent the kickstand never reached its hold over DDS (1.5 m/s, 12.6 deg).
  That leg then holds where the ground stopped it (its measured joints);
- the IMU over DDS comes late and in bursts (an executor's): the pitch the law gets is the
  newest sample's carried forward by its pitch rate over the time since it was taken, at most
  ``wheel_mode.imu_timeout``.  That time is the time since it arrived plus its transport
  beyond the quickest seen (receive time minus stamp, less its running minimum, which creeps
  up by :data:`OFFSET_CREEP` per sample: the stamp's clock need not be the bridge's, only
  steady);
- actions: the joint goals and their speed, the wheel torques or the wheels' velocity loop at
  rest, kept here and turned into torques by
  :meth:`chariot_hw.control_law.ControlLaw.joint_space` (speed-limited through
  :mod:`chariot_model.motion_limits`, never beyond ``robot.joint_speed_max``).  The joint
  speed asked is cut to ``hw_bridge.tuck_speed_max`` (3.5 rad/s): what the soft 5 ms PD of a
  leg in joint space (``tuck_kp`` / ``tuck_kd``) follows; the kickstand's 8 rad/s reference
  ran away from the joints (0.5 rad behind), the torques saturated, the speed governor cut
  them and the knees whipped to 35 rad/s (3.5x the limit: encoder jumps isolated boards);
  the moves not on contact within ``hw_bridge.tuck_accel_max`` too (60 rad/s^2: the tuck's
  end set the knees ringing), the tuck itself (unload, lift) within
  ``hw_bridge.lift_accel_max`` (5 rad/s^2: from a walked stance the tucked legs rang beyond
  ``tuck_tolerance`` until the lift's timeout);
- the kickstand without the IMU or the command (the balance law let go): the wheels do not
  stop hard (at 1.5 m/s that pitched the body onto legs still coming down), their velocity
  loop rolls out from the law's last speed reference at ``hw_bridge.kickstand_roll_decel``
  until a leg landed, then at ``kickstand_decel`` (:attr:`BridgeWheel.rolling`).  Without
  the wheel board nothing brakes: the legs catch the body at speed.

May import :mod:`chariot_model` and :mod:`chariot_hw`.
"""

from __future__ import annotations

from collections.abc import Sequence
import math

from chariot_hw.config import HwConfig
from chariot_hw.control_law import wheel_loop_torques
from chariot_hw.imu_intake import ImuInput
from chariot_hw.intake import WheelCommand
from chariot_model.balance import BalanceParams
from chariot_model.geometry import RobotGeometry
from chariot_model.kinematics import LegKinematics
from chariot_model.modes import GAIT_PHASES, Mode, ModeParams, Phase
from chariot_model.wheel_driver import Health, Measurement, WheelDriver

TOUCH_HEIGHT = 0.01      # [m] a foot sphere this near the ground (kinematics): touching
TOUCH_BAND = 0.05        # [m] a lowering foot can have landed only this near the ground
STALL_FRACTION = 0.5     # [-] of the lowering speed: a joint slower than this has stopped
ARRIVED = 1e-3           # [rad] a reference this near its goal: the lowering is over
OFFSET_CREEP = 1e-4      # [s] per sample: the least transport offset forgets this fast


class BridgeWheel:
    """The boards as a :class:`~chariot_model.wheel_driver.WheelRobot` (see the module)."""

    def __init__(self, robot: RobotGeometry, kinematics: Sequence[LegKinematics],
                 balance: BalanceParams, modes: ModeParams, config: HwConfig,
                 t: float = 0.0) -> None:
        """Drive the legs of ``kinematics``; ``config``'s touch and roll-out as in the module."""
        self.geometry = robot
        self.kinematics = tuple(kinematics)
        self.touch_error = config.touch_error
        self._config = config
        self._roll_decel = (config.kickstand_roll_decel, config.kickstand_decel)
        self._speed_max = config.tuck_speed_max
        self._accel_max = config.tuck_accel_max
        self._lift_accel = min(config.lift_accel_max, config.tuck_accel_max)
        self._ground = robot.ground_z + robot.foot_radius + TOUCH_HEIGHT
        self._band = robot.ground_z + robot.foot_radius + TOUCH_BAND
        legs = len(self.kinematics)
        self.q: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * legs
        self.qd: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * legs
        self.ref: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * legs
        self.wheel_q = (0.0, 0.0)
        self.wheel_qd = (0.0, 0.0)
        self._now = 0.0
        self._imu: ImuInput | None = None
        # the body's pitch for a foot's height: the newest finite sample's (its cos, sin)
        self._tilt: tuple[ImuInput | None, float, float] = (None, 1.0, 0.0)
        self._checked: tuple[ImuInput | None, bool] = (None, True)
        self._offset = math.inf       # [s] least receive time minus stamp seen (see imu())
        self._late = 0.0              # [s] the newest sample's transport beyond that least
        self._ahead_max = modes.imu_timeout
        self._health = Health()
        self._speed = 0.0
        # the actions: joint goals (None: the gait's targets), their speed, stop on contact
        self.goals: list[tuple[float, float, float]] | None = None
        self.goal_speed = 0.0
        self.goal_accel: float | None = None   # [rad/s^2] their bound (None: the robot's)
        self.stop_on_contact = False
        self.landed = [False] * legs
        self._torques: tuple[float, float] | None = None   # the balance law's
        self.rolling: float | None = None   # [m/s] the kickstand's roll-out reference
        self.driver = WheelDriver(self, robot, balance, modes, t)
        self.wanted: str | None = None      # the mode locomotion_mode asks for
        self.refusal = ''                   # the last refused request's reason

    # -- measurements, once per cycle ------------------------------------------------------

    def sense(self, now: float, q: Sequence[Sequence[float]], qd: Sequence[Sequence[float]],
              ref: Sequence[Sequence[float]] | None, wheels: Sequence[float],
              imu: ImuInput | None, imu_second_source: bool, wheel_board_ok: bool,
              command: WheelCommand | None, speed: float) -> None:
        """
        Take this cycle's measurements (per leg ``q``, ``qd``, the law's references ``ref``).

        ``wheels`` is (left angle, right angle, left rate, right rate).  Lowering on contact,
        the legs that landed hold their references from now on.
        """
        self.q = [(a[0], a[1], a[2]) for a in q]
        self.qd = [(a[0], a[1], a[2]) for a in qd]
        self.ref = self.q if ref is None else [(a[0], a[1], a[2]) for a in ref]
        self.wheel_q = (wheels[0], wheels[1])
        self.wheel_qd = (wheels[2], wheels[3])
        self._imu = imu
        if imu is not None and imu is not self._tilt[0] and math.isfinite(imu.sample.pitch):
            pitch = imu.sample.pitch
            self._tilt = (imu, math.cos(pitch), math.sin(pitch))
        self._health = Health(imu_publishers=2 if imu_second_source else 1,
                              wheel_board_ok=wheel_board_ok,
                              command_age=math.inf if command is None else now - command.t)
        dt, self._now = now - self._now, now
        self._speed = speed if math.isfinite(speed) else 0.0
        if self.rolling is not None:
            self._roll(dt)
        if self.stop_on_contact and self.goals is not None:
            for i in range(len(self.landed)):
                if not self.landed[i] and self._touched(i):
                    self.landed[i] = True
                    self.goals[i] = self.q[i]     # where the ground stopped it

    def note_speed(self, speed: float) -> None:
        """Take the odometry's speed alone (the gait's phases: all the machine reads)."""
        self._speed = speed if math.isfinite(speed) else 0.0

    def _touched(self, leg: int) -> bool:
        """Whether leg ``leg``'s hip or knee lags its reference while it has stopped."""
        stall = STALL_FRACTION * self.goal_speed
        q, qd, ref = self.q[leg], self.qd[leg], self.ref[leg]
        stopped = all(abs(qd[k]) < stall for k in (1, 2))
        if not stopped:
            return False
        assert self.goals is not None
        goal = self.goals[leg]
        arrived = all(abs(ref[k] - goal[k]) < ARRIVED for k in (1, 2))
        x, _, z = self.kinematics[leg].forward(q)
        if z <= self._band:
            return arrived or any(abs(ref[k] - q[k]) > self.touch_error for k in (1, 2))
        _, cos, sin = self._tilt     # above the band of a level body: of the pitched one?
        return arrived and z * cos - x * sin <= self._band

    def imu(self) -> Measurement:
        """
        Return the newest accepted sample's pitch and pitch rate, age and finiteness.

        The pitch is carried forward by the pitch rate over the sample's lateness (module
        docstring); the age (the kickstand's watchdog) is the time since it arrived.
        """
        held = self._imu
        if held is None:
            return Measurement(0.0, 0.0, age=math.inf)
        sample = held.sample
        if held is not self._checked[0]:
            finite = sample.is_finite()
            self._checked = (held, finite)
            if finite:
                offset = held.received - sample.stamp
                self._offset = min(offset, self._offset + OFFSET_CREEP)
                self._late = offset - self._offset
        age = self._now - held.received
        ahead = min(age + self._late, self._ahead_max)
        return Measurement(pitch=sample.pitch + sample.pitch_rate * ahead,
                           pitch_rate=sample.pitch_rate, age=age, finite=self._checked[1])

    def health(self) -> Health:
        """Return the IMU's publishers, the wheel board's health, the command's age."""
        return self._health

    def leg_angles(self) -> Sequence[Sequence[float]]:
        """Return every leg's measured joint angles [rad]."""
        return self.q

    def wheel_angles(self) -> tuple[float, float]:
        """Return the wheel encoder angles [rad]."""
        return self.wheel_q

    def wheel_rates(self) -> tuple[float, float]:
        """Return the wheel rates [rad/s] of the encoders."""
        return self.wheel_qd

    def feet_touching(self) -> Sequence[bool]:
        """
        Tell which feet are at the ground by the forward kinematics (module docstring).

        In ``unload`` every foot counts as down: without foot switches a rising foot's height
        tells nothing of the weight it still carries, so the bridge's legs unload for the
        whole ``unload_time`` (the sim, with contacts, lifts as soon as a foot leaves).
        """
        if self.driver.phase is Phase.UNLOAD:
            return [True] * len(self.q)
        ground = self._ground
        pairs = zip(self.kinematics, self.q, strict=True)
        return [kin.forward(q)[2] <= ground for kin, q in pairs]

    def feet_landed(self) -> Sequence[bool]:
        """Tell which legs landed since their stop-on-contact move (module docstring)."""
        return list(self.landed)

    def body_speed(self) -> float:
        """Return the odometry's forward speed [m/s]."""
        return self._speed

    # -- actions ---------------------------------------------------------------------------

    def set_leg_joints(self, goals: Sequence[Sequence[float]], speed: float,
                       stop_on_contact: bool = False) -> None:
        """
        Move the legs to ``goals`` at ``speed`` [rad/s], at most ``hw_bridge.tuck_speed_max``.

        That bound is what the 5 ms joint-space PD follows (module docstring): a reference
        faster than that runs away from the joint, the PD's error winds up and the joint,
        torque-saturated then governed, whips beyond ``robot.joint_speed_max`` (the
        kickstand's 8 rad/s drove the knees to 35 rad/s and tripped the encoder-jump check).
        A move not on contact (unload, lift, the counterweight) also starts and stops within
        ``hw_bridge.tuck_accel_max``: the lift's reference stopping at once set the tucked
        knees ringing at 111 % of their limit; the descents keep the robot's (a slower start
        caught the body later: 22-30 deg at 1.5 m/s).  The tuck itself (unload, lift) starts
        and stops within ``hw_bridge.lift_accel_max``: from a walked stance the legs move
        unlike, and at ``tuck_accel_max`` they set the tucked legs and the body on its wheels
        ringing at about 2.3 Hz beyond ``tuck_tolerance`` (1.6 s hand-stepped, on chariot-hil
        until ``transition_timeout``); the counterweight keeps ``tuck_accel_max`` (at 5 its
        lag pitched the body beyond the kickstand's bound accelerating to 1.5 m/s).
        """
        self.goals = [(g[0], g[1], g[2]) for g in goals]
        self.goal_speed = min(float(speed), self._speed_max)
        tuck = self.driver.phase in (Phase.UNLOAD, Phase.LIFT)
        self.goal_accel = None if stop_on_contact else (
            self._lift_accel if tuck else self._accel_max)
        if stop_on_contact and not self.stop_on_contact:
            self.landed = [False] * len(self.landed)
        self.stop_on_contact = stop_on_contact

    def hold_legs(self) -> None:
        """Hold every leg where its reference is."""
        if self.goals is None:
            self.goal_speed = min(*self.geometry.joint_speed_max[:3], self._speed_max)
        self.goals = list(self.ref)
        self.stop_on_contact = False

    def set_wheel_torques(self, left: float, right: float) -> bool:
        """Drive the wheels by torque [N m] (the control law clamps them to tau_max)."""
        if not (math.isfinite(left) and math.isfinite(right)):
            return False
        self._torques = (float(left), float(right))
        self.rolling = None
        return True

    def stop_wheels(self) -> None:
        """
        Give the wheels back to their velocity loop, at rest, or in the kickstand rolling out.

        In ``kickstand`` the loop's reference starts at the measured speed and comes down at
        ``kickstand_roll_decel`` until a leg landed, then at ``kickstand_decel`` (module
        docstring); elsewhere (and once at rest) it is at rest at once.
        """
        self._torques = None
        if self.rolling is None and self.driver.phase is Phase.KICKSTAND:
            last = self.driver.last       # the law's reference while it balanced (a brake
            self.rolling = self._speed if last is None else last.v_ref   # under way: its)
            self._roll(0.0)

    def _roll(self, dt: float) -> None:
        """Bring the roll-out reference ``dt`` [s] nearer rest (None once there)."""
        assert self.rolling is not None
        step = self._roll_decel[any(self.landed)] * dt
        v = self.rolling
        v = v - step if v > step else (v + step if v < -step else 0.0)
        self.rolling = v if v != 0.0 else None

    @property
    def torques(self) -> tuple[float, float] | None:
        """Return the wheel torques [N m] of this cycle (None: the velocity loop at rest)."""
        if self.rolling is None:
            return self._torques
        return wheel_loop_torques(self._config, self.geometry, self.rolling, 0.0, self.wheel_qd)

    # -- the mode --------------------------------------------------------------------------

    @property
    def joint_space(self) -> bool:
        """Tell whether the driver has the legs this cycle (a phase not the gait's)."""
        return self.driver.phase not in GAIT_PHASES

    def follow(self, active: bool) -> None:
        """Ask the machine for the wanted mode while it is not in it or on its way there."""
        wanted, machine = self.wanted, self.driver.machine
        if wanted is None:
            return
        current = Mode.WHEEL if machine.mode in (Mode.TO_WHEEL, Mode.WHEEL) else Mode.LEG_WHEEL
        if current.value == wanted:
            return
        decision = self.driver.request(wanted, active=active)
        self.refusal = '' if decision.accepted else decision.reason

    def release(self) -> None:
        """Give the legs back to the gait's targets (the machine is walking again)."""
        self.goals = None
        self.stop_on_contact = False
        self._torques = self.rolling = None
