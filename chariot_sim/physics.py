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
PyBullet physics of Chariot 3 (ROS-free): the world, the robot and its two control modes.

Used by the pybullet scenario engine (:mod:`chariot_sim.pybullet_engine`), by the sim node
(:mod:`chariot_ros.sim_node`) and by the HIL lockstep (:mod:`chariot_hil.lockstep`).  Headless
(``DIRECT``) unless ``gui`` is set.  The ground is :mod:`chariot_sim.terrain`'s.

Foot targets follow the contract of :mod:`chariot_model.feet` (contact point in base_link,
ground at ``z = -wheel_radius``).  Every physics step (``physics_dt``, 1 ms by default) of
the sim's own control (:meth:`ChariotSim.step`):

- each leg's target is advanced by its velocity since it was set and, while grounded, lowered
  until contact (:mod:`chariot_sim.landing`), turned into joint angles by the shared inverse
  kinematics and into torques by the shared PD + feed-forward law
  (:mod:`chariot_model.joint_control`); the leg joints' default velocity motors are disabled
  (``VELOCITY_CONTROL, force=0``) and the torques sent with ``TORQUE_CONTROL`` every step;
- the joint references (landing, IK, velocity feed-forward, tracker) are updated every step
  while a leg lands, right after a new target and while a speed or acceleration limit acts;
  a leg that follows its target at the target's own rate updates them every
  ``reference_period`` (5 ms) and in between moves them on at that rate (the PD runs every
  step); ``reference_period = physics_dt`` updates them every step;
- the wheels follow ``(v, omega)`` (:func:`chariot_model.wheels.wheel_rates`, velocity
  control with a torque limit).

Joint torques from outside (:meth:`ChariotSim.step_torques`, the emulated boards of
``chariot-hil``): every actuated joint, wheels included, in ``TORQUE_CONTROL`` with the given
torques; the sim's own IK, PD, landing and wheel velocity control are bypassed for that step.

Bounded motion as on the robot (:mod:`chariot_model.motion_limits`): a target not finite,
faster than ``robot.foot_speed_max`` or beyond ``robot.target_reject_distance`` of the reach
is ignored (the leg keeps its last good target), one nearer but outside is clamped (both
reported by :meth:`ChariotSim.set_targets`); the joint references move within
``robot.joint_speed_max``; with no targets for ``target_timeout`` of sim time the legs
hold their current pose, and with no wheel command for that long the wheels stop.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
import math
from pathlib import Path
import tempfile
from typing import Any

import numpy as np
import pybullet

from chariot_model.feet import FootTarget, grounded, ik_point, stance
from chariot_model.geometry import LegGeometry, RobotGeometry
from chariot_model.imu import BodyState
from chariot_model.joint_control import JointCommand, JointGains, leg_command, pd_torque
from chariot_model.kinematics import LegKinematics, robot_kinematics
from chariot_model.motion_limits import (check_foot_target, clamp_rates, MotionLimits,
                                         TargetStatus, track)
from chariot_model.odometry import quaternion_tilt, quaternion_yaw
from chariot_model.urdf import build_urdf, MassModel
from chariot_model.wheels import WHEEL_NAMES, wheel_rates
from chariot_sim.landing import LandingSearch
from chariot_sim.params import SimParams
from chariot_sim.render import render
from chariot_sim.terrain import make_ground


@dataclass(frozen=True)
class TargetReport:
    """What :meth:`ChariotSim.set_targets` did with each leg's target."""

    clamped: tuple[str, ...] = ()    # outside the workspace or out of reach: clamped
    ignored: tuple[str, ...] = ()    # rejected (not finite, too fast, too far): last holds
    causes: tuple[str, ...] = ()     # '<leg>: <cause>' of every clamped or ignored target


@dataclass
class _Leg:
    kin: LegKinematics
    geometry: LegGeometry
    joints: tuple[int, int, int]
    foot: int
    target: FootTarget
    foot_z: Callable[[], float]      # measured contact-point height (read at touchdown)
    grounded: bool = True            # placing or supporting: land on contact
    t_set: float = 0.0
    landing: LandingSearch = field(default_factory=LandingSearch)
    command: JointCommand | None = None
    rate: tuple[float, ...] = (0.0, 0.0, 0.0)   # [rad/s] of the tracked joint references
    coast: int = 0                   # steps the references move on at their rate, not updated


@dataclass(frozen=True)
class JointSample:
    """The state of every actuated joint: names, angles, rates, torques."""

    names: tuple[str, ...]
    position: tuple[float, ...]   # [rad]
    velocity: tuple[float, ...]   # [rad/s]
    effort: tuple[float, ...]     # [N m]


@dataclass(frozen=True)
class BaseState:
    """Ground-truth base pose and twist (world frame ``odom``; twist in base_link)."""

    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]   # x, y, z, w
    linear: tuple[float, float, float]               # [m/s] in base_link
    angular: tuple[float, float, float]              # [rad/s] in base_link

    @property
    def yaw(self) -> float:
        """Heading [rad]."""
        return quaternion_yaw(*self.orientation)

    @property
    def tilt(self) -> float:
        """Angle [rad] between the body's z axis and the vertical."""
        return quaternion_tilt(*self.orientation)


class ChariotSim:
    """The PyBullet world with the robot standing at the origin, feet at ``stance``."""

    def __init__(self, robot: RobotGeometry, params: SimParams,
                 feet: Sequence[tuple[float, float]] | None = None,
                 masses: MassModel | None = None) -> None:
        """
        Connect (DIRECT, or GUI with ``params.gui``), build the terrain and the robot.

        ``masses`` (default :class:`chariot_model.urdf.MassModel`) changes the physics'
        mass distribution only (the model error of docs/wheel-mode.md).
        """
        self.robot = robot
        self.params = params
        self.t = 0.0
        self.urdf = build_urdf(robot, masses)
        self.limits = MotionLimits.of(robot)      # the bridge's bounds (robot.* parameters)
        self.gains = JointGains(kp=params.kp, kd=params.kd, tau_max=(
            robot.joint_torque_max[0], robot.joint_torque_max[1], robot.joint_torque_max[2]))
        self._p = pybullet
        self._cid = pybullet.connect(pybullet.GUI if params.gui else pybullet.DIRECT)
        p = self._p
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=self._cid)
        p.setTimeStep(params.physics_dt, physicsClientId=self._cid)
        p.setPhysicsEngineParameter(numSolverIterations=params.solver_iterations,
                                    physicsClientId=self._cid)
        self.ground, ground_top = make_ground(p, self._cid, params)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / 'chariot3.urdf'
            path.write_text(self.urdf, encoding='utf-8')
            self.body = p.loadURDF(str(path), [0.0, 0.0, ground_top + robot.wheel_radius + 0.002],
                                   flags=p.URDF_USE_INERTIA_FROM_FILE | (
                                       p.URDF_USE_IMPLICIT_CYLINDER
                                       if params.wheel_mode_physics else 0),
                                   physicsClientId=self._cid)
        index = {p.getJointInfo(self.body, i, physicsClientId=self._cid)[1].decode(): i
                 for i in range(p.getNumJoints(self.body, physicsClientId=self._cid))}
        self._wheels = tuple(index[name] for name in WHEEL_NAMES)
        targets = stance(robot) if feet is None else \
            [FootTarget(x, y, robot.ground_z) for x, y in feet]
        self._legs: list[_Leg] = []
        for kin, geometry, target in zip(robot_kinematics(robot), robot.legs, targets,
                                         strict=True):
            joints = tuple(index[name] for name in kin.joint_names)
            leg = _Leg(kin=kin, geometry=geometry, joints=(joints[0], joints[1], joints[2]),
                       foot=index[f'{kin.name}_foot_joint'], target=target,
                       foot_z=partial(self._foot_z, len(self._legs)))
            for j, angle in zip(leg.joints, kin.inverse(*ik_point(target, robot)).q,
                                strict=True):
                p.resetJointState(self.body, j, angle, 0.0, physicsClientId=self._cid)
            self._legs.append(leg)
        self._leg_joints = [j for leg in self._legs for j in leg.joints]
        self._all_joints = self._leg_joints + list(self._wheels)
        self.joint_names = tuple(n for leg in self._legs for n in leg.kin.joint_names) + \
            WHEEL_NAMES
        p.setJointMotorControlArray(self.body, self._leg_joints, p.VELOCITY_CONTROL,
                                    forces=[0.0] * len(self._leg_joints),
                                    physicsClientId=self._cid)
        for link in [leg.foot for leg in self._legs] + list(self._wheels):
            p.changeDynamics(self.body, link, lateralFriction=params.friction,
                             physicsClientId=self._cid)
        p.changeDynamics(self.ground, -1, lateralFriction=params.friction,
                         physicsClientId=self._cid)
        if params.wheel_mode_physics:     # no artificial drag (docs/wheel-mode.md)
            for link in range(-1, p.getNumJoints(self.body, physicsClientId=self._cid)):
                p.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0,
                                 physicsClientId=self._cid)
        self._wheel_cmd = (0.0, 0.0)
        self._t_wheels = 0.0
        self._t_targets = 0.0
        self._holding = False
        self._tau = [0.0] * len(self._all_joints)
        self._contacts: set[int] | None = None    # links touching the ground (None: not read)
        self._wheel_sent: tuple[float, float] | None = None   # (v, omega) the motors have
        self._external = False    # the last step took its torques from step_torques()
        # physics steps between two updates of a leg's references, minus one
        self._coast_steps = max(0, round(params.reference_period / params.physics_dt) - 1)
        # wheel mode (set_leg_joints, set_wheel_torques, push); None: the walking control
        self._joint_goals: list[tuple[float, float, float]] | None = None
        self._joint_refs: list[list[float]] = []
        self._joint_speed = 0.0
        self._stop_on_contact = False
        self._landed = [False] * len(self._legs)
        self.leg_speed_ratio = 0.0     # largest |leg joint rate| / its limit in joint space
        self.tuck_gains = JointGains(kp=params.kp, kd=params.tuck_kd, tau_max=self.gains.tau_max)
        self._wheel_torques: tuple[float, float] | None = None
        self._wheels_free = False         # the wheel velocity motors are released
        self._push: tuple[tuple[float, float, float], float] | None = None   # force, until

    def close(self) -> None:
        """Disconnect from PyBullet."""
        if self._cid >= 0:
            self._p.disconnect(physicsClientId=self._cid)
            self._cid = -1

    # -- commands ----------------------------------------------------------------------

    def set_targets(self, targets: Sequence[FootTarget]) -> TargetReport:
        """
        Set every leg's foot target (config order); clamp or ignore bad ones.

        The bounds are the bridge's (:func:`chariot_model.motion_limits.check_foot_target`):
        a target not finite, faster than the foot speed limit or beyond the reject distance
        is ignored (the last good one holds), one nearer but outside is clamped.
        """
        clamped, ignored, causes = [], [], []
        for leg, target in zip(self._legs, targets, strict=True):
            name = leg.kin.name
            check = check_foot_target(leg.geometry, leg.kin, target.position, target.velocity,
                                      self.limits, self.robot.foot_radius, self.robot.ground_z)
            if check.status is TargetStatus.REJECTED:
                ignored.append(name)
                causes.append(f'{name}: {check.cause}')
                continue
            if check.status is TargetStatus.CLAMPED:
                clamped.append(name)
                causes.append(f'{name}: {check.cause}')
            down = grounded(target, self.robot)
            if not down and leg.grounded:
                leg.landing.restart()
            leg.target = FootTarget(*check.position, *check.velocity)
            leg.grounded, leg.t_set = down, self.t
            leg.coast = 0                # a new target: update the references next step
        self._t_targets = self.t
        self._holding = False
        return TargetReport(clamped=tuple(clamped), ignored=tuple(ignored),
                            causes=tuple(causes))

    def set_wheels(self, v: float, omega: float) -> bool:
        """Drive the wheels for body velocity (v [m/s], omega [rad/s]); False if not finite."""
        if not (math.isfinite(v) and math.isfinite(omega)):
            return False
        self._wheel_cmd = (float(v), float(omega))
        self._t_wheels = self.t
        return True

    # -- stepping ----------------------------------------------------------------------

    def _foot_z(self, k: int) -> float:
        return self.foot_positions()[k][2]

    def step(self) -> None:
        """Advance the physics by one ``physics_dt`` under the sim's own control."""
        p, cid = self._p, self._cid
        states = p.getJointStates(self.body, self._leg_joints, physicsClientId=cid)
        timeout = self.params.target_timeout
        legs = self._legs
        joint_space = self._joint_goals is not None
        if not joint_space and not self._holding and self.t - self._t_targets > timeout:
            self._holding = True
            for k, leg in enumerate(legs):
                held = [states[3 * k + i][0] for i in range(3)]
                leg.command = JointCommand(q_ref=(held[0], held[1], held[2]))
                leg.rate = (0.0, 0.0, 0.0)
        gains = self.gains
        torques: list[float] = []
        rows = iter(states)          # three joint states (yaw, hip, knee) per leg
        if joint_space:
            torques = self._joint_space_torques(states)
        elif self._holding:
            for leg, s0, s1, s2 in zip(legs, rows, rows, rows, strict=True):
                assert leg.command is not None
                torques.extend(pd_torque(gains, leg.command, (s0[0], s1[0], s2[0]),
                                         (s0[1], s1[1], s2[1])))
        else:
            # contacts only when a landing leg needs them (a grounded target not yet down)
            searching = False
            for leg in legs:
                if leg.grounded and leg.landing.hold_z is None:
                    searching = True
                    break
            contacts = self.touching() if searching else ()
            t, params, radius = self.t, self.params, self.robot.foot_radius
            dt = params.physics_dt
            for leg, s0, s1, s2 in zip(legs, rows, rows, rows, strict=True):
                q = (s0[0], s1[0], s2[0])
                command = leg.command
                if leg.coast > 0 and command is not None and \
                        not (leg.grounded and leg.landing.hold_z is None):
                    # between updates the references move on at their own (tracked) rate
                    leg.coast -= 1
                    ref, rate = command.q_ref, command.qd_ref
                    command = JointCommand(q_ref=(ref[0] + rate[0] * dt, ref[1] + rate[1] * dt,
                                                  ref[2] + rate[2] * dt),
                                           qd_ref=rate, tau_ff=command.tau_ff)
                else:
                    (x, y, z), vel = leg.landing.goal(leg.target, leg.grounded, t - leg.t_set,
                                                      leg.foot in contacts, leg.foot_z, params)
                    # the foot sphere's centre (chariot_model.feet.ik_point): the IK's point
                    wanted, _ = leg_command(leg.kin, gains, q, (x, y, z + radius), vel)
                    command = self._bounded(leg, wanted, q)
                    # coast only on a target reached at its own rate (no limit acting)
                    leg.coast = self._coast_steps if command is wanted else 0
                leg.command = command
                torques.extend(pd_torque(gains, command, q, (s0[1], s1[1], s2[1])))
        p.setJointMotorControlArray(self.body, self._leg_joints, p.TORQUE_CONTROL,
                                    forces=torques, physicsClientId=cid)
        wheel_torques = self._wheel_torques
        if wheel_torques is not None:
            if not self._wheels_free:             # release the velocity motors once
                p.setJointMotorControlArray(self.body, list(self._wheels), p.VELOCITY_CONTROL,
                                            forces=[0.0, 0.0], physicsClientId=cid)
                self._wheels_free = True
            p.setJointMotorControlArray(self.body, list(self._wheels), p.TORQUE_CONTROL,
                                        forces=list(wheel_torques), physicsClientId=cid)
        else:
            wheel_cmd = self._wheel_cmd if self.t - self._t_wheels <= timeout else (0.0, 0.0)
            if self._external or wheel_cmd != self._wheel_sent:    # the motors keep it
                p.setJointMotorControlArray(self.body, list(self._wheels), p.VELOCITY_CONTROL,
                                            targetVelocities=wheel_rates(self.robot, *wheel_cmd),
                                            forces=[self.robot.joint_torque_max[3]] * 2,
                                            physicsClientId=cid)
                self._wheel_sent = wheel_cmd
        if self._push is not None:
            self._apply_push()
        p.stepSimulation(physicsClientId=cid)
        self._contacts = None
        torques.extend(wheel_torques if wheel_torques is not None else (0.0, 0.0))
        self._tau = torques
        self._external = False
        self.t += self.params.physics_dt

    def _bounded(self, leg: _Leg, wanted: JointCommand, q: Sequence[float]) -> JointCommand:
        """
        Move the joint references towards ``wanted`` within the joint speed limits.

        When the tracker reaches ``wanted`` with its own rates (nearly every step of a walk),
        ``wanted`` itself is the command (the same values, no new object).
        """
        limits = self.limits
        previous = leg.command.q_ref if leg.command is not None else (q[0], q[1], q[2])
        ref, rates, _ = track(previous, leg.rate, wanted.q_ref,
                              clamp_rates(wanted.qd_ref, limits.joint_speed), limits.joint_speed,
                              limits.joint_accel, self.params.physics_dt)
        leg.rate = rates
        if ref == wanted.q_ref and rates == wanted.qd_ref:
            return wanted
        return JointCommand(q_ref=(ref[0], ref[1], ref[2]), qd_ref=(rates[0], rates[1], rates[2]),
                            tau_ff=wanted.tau_ff)

    def step_torques(self, torques: Mapping[str, float]) -> None:
        """
        Advance one ``physics_dt`` with joint torques [N m] given from outside.

        Every name of :attr:`joint_names` (legs and wheels) gets its torque with
        ``TORQUE_CONTROL`` (a missing name or a non-finite value: zero torque); the wheel
        velocity motors are released for this step (a later :meth:`step` takes them back).
        No IK, PD, landing, target timeout or torque limit of the sim applies: the caller (the
        emulated boards of ``chariot-hil``) is the joint controller; a :meth:`push` acts as in
        :meth:`step`.
        """
        p, cid = self._p, self._cid
        taus = [float(torques.get(name, 0.0)) for name in self.joint_names]
        taus = [tau if math.isfinite(tau) else 0.0 for tau in taus]
        wheels = list(self._wheels)
        p.setJointMotorControlArray(self.body, wheels, p.VELOCITY_CONTROL,
                                    forces=[0.0] * len(wheels), physicsClientId=cid)
        p.setJointMotorControlArray(self.body, self._all_joints, p.TORQUE_CONTROL,
                                    forces=taus, physicsClientId=cid)
        if self._push is not None:
            self._apply_push()
        p.stepSimulation(physicsClientId=cid)
        self._contacts = None
        self._tau = taus
        self._external = True
        self.t += self.params.physics_dt

    # -- wheel mode: legs in joint space, wheels by torque, pushes ------------------------

    def set_leg_joints(self, goals: Sequence[Sequence[float]], speed: float,
                       stop_on_contact: bool = False) -> None:
        """
        Move every leg's joint references to ``goals`` (config order) at ``speed`` [rad/s].

        The foot targets and the target timeout are set aside (:meth:`release_legs` takes
        them back); the references start where the legs are (or where the last call left
        them) and move at most ``speed``, within ``robot.joint_speed_max``, the PD law
        turning them into torques with ``sim.kp`` and ``sim.tuck_kd`` (the walking ``kd``
        chatter at the step rate with the legs up).  With ``stop_on_contact`` a leg whose
        foot touches the ground holds its references from then on (landing on contact, in
        joint space).
        """
        limit = min(float(speed), *self.robot.joint_speed_max[:3])
        if not (math.isfinite(limit) and limit > 0.0):
            raise ValueError(f'joint speed must be > 0, got {speed!r}')
        checked = []
        for leg, goal in zip(self._legs, goals, strict=True):
            clipped = []
            for value, (low, high) in zip(goal, leg.kin.limits, strict=True):
                if not math.isfinite(value):
                    raise ValueError(f'leg {leg.kin.name}: joint goal not finite: {goal!r}')
                clipped.append(min(max(float(value), low), high))
            checked.append((clipped[0], clipped[1], clipped[2]))
        if self._joint_goals is None:
            states = self._p.getJointStates(self.body, self._leg_joints,
                                            physicsClientId=self._cid)
            self._joint_refs = [[states[3 * k + i][0] for i in range(3)]
                                for k in range(len(self._legs))]
        if stop_on_contact and not self._stop_on_contact:
            self._landed = [False] * len(self._legs)
        self._joint_goals = checked
        self._joint_speed = limit
        self._stop_on_contact = stop_on_contact

    def hold_legs(self) -> None:
        """Hold every leg's joint references where they are now (joint space)."""
        if self._joint_goals is None:
            self.set_leg_joints(self.leg_angles(), self.robot.joint_speed_max[0])
        self._joint_goals = [(r[0], r[1], r[2]) for r in self._joint_refs]

    def release_legs(self) -> None:
        """Give the legs back to the foot targets (the next :meth:`set_targets`)."""
        if self._joint_goals is None:
            return
        for leg, ref in zip(self._legs, self._joint_refs, strict=True):
            leg.command = JointCommand(q_ref=(ref[0], ref[1], ref[2]))
            leg.rate = (0.0, 0.0, 0.0)
            leg.coast = 0
            leg.grounded = False          # the next grounded target searches for contact
            leg.landing.restart()
        self._joint_goals = None
        self._holding = False
        self._t_targets = self.t

    def legs_landed(self) -> list[bool]:
        """Whether each leg has touched down since ``set_leg_joints(stop_on_contact=True)``."""
        return list(self._landed)

    def _joint_space_torques(self, states: Sequence[Any]) -> list[float]:
        """Return the PD torques of the joint-space references (moved towards their goals)."""
        assert self._joint_goals is not None
        dt = self.params.physics_dt
        step = self._joint_speed * dt
        landing = self._stop_on_contact
        contacts = self.touching() if landing else set()
        gains = self.tuck_gains
        kp, kd, limit = gains.kp, gains.kd, gains.tau_max
        speed_max = self.robot.joint_speed_max
        torques: list[float] = []
        ratio = self.leg_speed_ratio
        landed = self._landed
        for k, (leg, goal, ref) in enumerate(zip(self._legs, self._joint_goals,
                                                 self._joint_refs, strict=True)):
            if landing and not landed[k] and leg.foot in contacts:
                landed[k] = True
            # references at their goals (the tuck held) or frozen on contact: no move
            still = (landing and landed[k]) or (
                ref[0] == goal[0] and ref[1] == goal[1] and ref[2] == goal[2])
            for i in range(3):
                position, velocity = states[3 * k + i][:2]
                rate = 0.0
                if not still:
                    move = goal[i] - ref[i]
                    move = step if move > step else (-step if move < -step else move)
                    ref[i] += move
                    rate = move / dt
                tau = kp[i] * (ref[i] - position) + kd[i] * (rate - velocity)
                torques.append(tau if -limit[i] <= tau <= limit[i] else
                               math.copysign(limit[i], tau) if math.isfinite(tau) else 0.0)
                speed = (velocity if velocity >= 0.0 else -velocity) / speed_max[i]
                if speed > ratio:
                    ratio = speed
        self.leg_speed_ratio = ratio
        return torques

    def set_wheel_torques(self, left: float, right: float) -> bool:
        """
        Drive the wheels by torque [N m] from now on (the balance law); False if not finite.

        Clipped to the wheel torque limit; :meth:`set_wheels` gives them back to their
        velocity loop.
        """
        if not (math.isfinite(left) and math.isfinite(right)):
            return False
        limit = self.robot.joint_torque_max[3]
        self._wheel_torques = (min(max(float(left), -limit), limit),
                               min(max(float(right), -limit), limit))
        return True

    def wheel_velocity_loop(self) -> None:
        """Give the wheels back to their velocity loop (the last :meth:`set_wheels`)."""
        if self._wheel_torques is not None:
            self._wheel_torques = None
            self._wheels_free = False
            self._wheel_sent = None       # the velocity motors are set again next step

    def push(self, force: Sequence[float], duration: float) -> None:
        """Push the body at its origin with ``force`` [N] (world frame) for ``duration``."""
        self._push = ((float(force[0]), float(force[1]), float(force[2])), self.t + duration)

    def _apply_push(self) -> None:
        assert self._push is not None
        force, until = self._push
        if self.t >= until - 1e-9:
            self._push = None
            return
        pos, _ = self._p.getBasePositionAndOrientation(self.body, physicsClientId=self._cid)
        self._p.applyExternalForce(self.body, -1, force, pos, self._p.WORLD_FRAME,
                                   physicsClientId=self._cid)

    def leg_angles(self) -> list[tuple[float, float, float]]:
        """Measured joint angles [rad] of every leg (yaw, hip, knee), config order."""
        states = self._p.getJointStates(self.body, self._leg_joints, physicsClientId=self._cid)
        return [(states[3 * k][0], states[3 * k + 1][0], states[3 * k + 2][0])
                for k in range(len(self._legs))]

    def run(self, seconds: float) -> None:
        """Step for ``seconds`` of sim time."""
        for _ in range(max(1, round(seconds / self.params.physics_dt))):
            self.step()

    # -- state -------------------------------------------------------------------------

    @property
    def holding(self) -> bool:
        """Tell whether the legs hold their pose after a target timeout."""
        return self._holding

    def wheels_stopped(self) -> bool:
        """Tell whether the wheel command has timed out."""
        return self.t - self._t_wheels > self.params.target_timeout

    def joints(self) -> JointSample:
        """Angles, rates and torques of the 12 leg joints and the 2 wheels."""
        states = self._p.getJointStates(self.body, self._all_joints, physicsClientId=self._cid)
        wheel_tau = self._tau[-2:] if self._external else [s[3] for s in states[-2:]]
        return JointSample(names=self.joint_names,
                           position=tuple(s[0] for s in states),
                           velocity=tuple(s[1] for s in states),
                           effort=tuple(self._tau[:-2] + wheel_tau))

    def base(self) -> BaseState:
        """Ground-truth pose (world) and twist (base_link) of the body."""
        p, cid = self._p, self._cid
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=cid)
        lin, ang = p.getBaseVelocity(self.body, physicsClientId=cid)
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        lin_b = rot.T @ np.asarray(lin)
        ang_b = rot.T @ np.asarray(ang)
        return BaseState(position=tuple(pos), orientation=tuple(orn),
                         linear=(float(lin_b[0]), float(lin_b[1]), float(lin_b[2])),
                         angular=(float(ang_b[0]), float(ang_b[1]), float(ang_b[2])))

    def body_state(self) -> BodyState:
        """
        Ground truth of base_link's own origin for the IMU: world pose, world velocities.

        PyBullet's base pose is its centre of mass (the URDF's inertial frame); base_link's
        origin is found through that frame's offset, its velocity is the COM's plus w x arm.
        """
        p, cid = self._p, self._cid
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=cid)
        lin, ang = p.getBaseVelocity(self.body, physicsClientId=cid)
        info = p.getDynamicsInfo(self.body, -1, physicsClientId=cid)
        origin, frame = p.multiplyTransforms(pos, orn, *p.invertTransform(info[3], info[4]))
        ax, ay, az = origin[0] - pos[0], origin[1] - pos[1], origin[2] - pos[2]   # COM -> origin
        wx, wy, wz = ang
        return BodyState(position=(origin[0], origin[1], origin[2]),
                         orientation=(frame[0], frame[1], frame[2], frame[3]),
                         linear_velocity=(lin[0] + wy * az - wz * ay, lin[1] + wz * ax - wx * az,
                                          lin[2] + wx * ay - wy * ax),
                         angular_velocity=(wx, wy, wz))

    def foot_positions(self) -> list[tuple[float, float, float]]:
        """Foot points (contact sphere bottom) in base_link, config order."""
        p, cid = self._p, self._cid
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=cid)
        inv_pos, inv_orn = p.invertTransform(pos, orn)
        out = []
        states = p.getLinkStates(self.body, [leg.foot for leg in self._legs],
                                 physicsClientId=cid)
        for state in states:
            local, _ = p.multiplyTransforms(inv_pos, inv_orn, state[4], (0, 0, 0, 1))
            out.append((local[0], local[1], local[2] - self.robot.foot_radius))
        return out

    def touching(self) -> set[int]:
        """Links of the robot touching the ground after the last step (read once per step)."""
        if self._contacts is None:
            self._contacts = {c[3] for c in self._p.getContactPoints(
                self.body, self.ground, physicsClientId=self._cid)}
        return self._contacts

    def foot_contacts(self) -> list[bool]:
        """Whether each foot touched the ground in the last step."""
        contacts = self.touching()
        return [leg.foot in contacts for leg in self._legs]

    def targets(self) -> list[FootTarget]:
        """Return the current (clamped) target of each leg."""
        return [leg.target for leg in self._legs]

    def body_ground_contact(self) -> bool:
        """Tell whether the body box touches the ground (it never should)."""
        if self._contacts is not None:
            return -1 in self._contacts
        # the body's own contacts only (link -1): no list of every wheel and foot contact
        return bool(self._p.getContactPoints(self.body, self.ground, -1,
                                             physicsClientId=self._cid))

    def render(self, width: int = 640, height: int = 480) -> Any:
        """Return an RGB image of the robot now (:func:`chariot_sim.render.render`)."""
        return render(self._p, self._cid, self.body, width, height)
