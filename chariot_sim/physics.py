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
PyBullet physics of Chariot 3 (ROS-free): the world, the robot and its joint control.

Used by the pybullet scenario engine (:mod:`chariot_sim.pybullet_engine`) and by the ROS node
(:mod:`chariot_ros.sim_node`).  Headless (``DIRECT``) unless ``gui`` is set.

Every physics step (``physics_dt``, 1 ms by default):

- each leg's foot target (``base_link``, ground at ``z = -wheel_radius``) is advanced by its
  feed-forward velocity since it was set, turned into joint angles by the shared inverse
  kinematics (:mod:`chariot_model.kinematics`) and into joint torques by the shared PD +
  feed-forward law (:mod:`chariot_model.joint_control`); the default velocity motors of the leg
  joints are disabled (``VELOCITY_CONTROL, force=0``) and the torques sent with
  ``TORQUE_CONTROL`` every step;
- the wheels follow ``(v, omega)`` through the tread and wheel radius (velocity control with
  a torque limit);
- landing on contact: while a leg's target is placing or supporting (``grounded``) and its
  foot has not touched the ground, the foot is lowered below the target at
  ``landing_speed`` (at most ``landing_max_depth``) until contact; at contact the foot holds
  that height (``landing_preload`` lower, to keep it pressed) until it lifts again.

Joint torques from outside (:meth:`ChariotSim.step_torques`, the emulated boards of
``chariot-hil``): every actuated joint, wheels included, in ``TORQUE_CONTROL`` with the given
torques; the sim's own IK, PD, landing and wheel velocity control are bypassed for that step.

Bad input: a non-finite target is ignored (the leg keeps its last good target); a target
outside the workspace is clamped to it (reported by :meth:`ChariotSim.set_targets`); with no
targets for ``target_timeout`` of sim time the legs hold their current pose, and with no
wheel command for that long the wheels stop.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
import math
from pathlib import Path
import tempfile
from typing import Any

import numpy as np
import pybullet

from chariot_model.geometry import RobotGeometry
from chariot_model.joint_control import JointCommand, JointGains, leg_command, pd_torque
from chariot_model.kinematics import LegKinematics, robot_kinematics
from chariot_model.motion_limits import (check_foot_target, clamp_rates, MotionLimits,
                                         TargetStatus, track)
from chariot_model.urdf import build_urdf, FOOT_RADIUS, WHEEL_NAMES

TERRAINS = ('flat', 'rough')
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class SimParams:
    """Settings of the simulation (the ``sim:`` section of config/chariot3.yaml)."""

    physics_dt: float = 0.001           # [s]
    gui: bool = False
    terrain: str = 'flat'               # flat | rough
    terrain_seed: int = 0
    rough_height: float = 0.03          # [m] highest bump of the rough terrain
    rough_cell: float = 0.1             # [m] heightfield cell size
    rough_bump: float = 0.4             # [m] spacing of the random bump heights
    rough_size: float = 16.0            # [m] side of the rough square (centred on the start)
    friction: float = 1.0               # [-] feet, wheels and ground
    wheel_torque: float = 200.0         # [N m] wheel motor limit
    landing_speed: float = 0.5          # [m/s] lowering speed until contact
    landing_max_depth: float = 0.08     # [m] deepest search below the target
    landing_preload: float = 0.005      # [m] held below the touchdown height
    workspace_tolerance: float = 0.02   # [m] slack before a target counts as outside
    target_timeout: float = 0.5         # [s] of sim time without targets: hold, stop wheels
    gains: JointGains = field(default_factory=JointGains)
    limits: MotionLimits = field(default_factory=MotionLimits)   # shared with the bridge

    def __post_init__(self) -> None:
        """Validate the settings."""
        if self.terrain not in TERRAINS:
            raise ValueError(f'terrain must be one of {TERRAINS}, got {self.terrain!r}')
        for key in ('physics_dt', 'rough_cell', 'rough_bump', 'rough_size', 'wheel_torque',
                    'landing_speed', 'target_timeout'):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{key} must be > 0, got {value!r}')
        for key in ('rough_height', 'friction', 'landing_max_depth', 'landing_preload',
                    'workspace_tolerance'):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{key} must be >= 0, got {value!r}')


@dataclass(frozen=True)
class FootTarget:
    """A foot target in base_link (ground at z = -wheel_radius) and its velocity."""

    x: float
    y: float
    z: float
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0
    grounded: bool = True   # placing or supporting: land on contact

    def finite(self) -> bool:
        """Tell whether every number is finite."""
        return all(math.isfinite(v) for v in (self.x, self.y, self.z, self.vx, self.vy, self.vz))


def infer_grounded(z_above_ground: float, vz: float, tol: float = 1e-3) -> bool:
    """
    Tell from a target alone whether the leg places or supports (the ROS message has no phase).

    Placing: moving down; supporting: on the ground and not rising.
    """
    return vz < -tol or (z_above_ground <= tol and vz <= tol)


@dataclass(frozen=True)
class TargetReport:
    """What :meth:`ChariotSim.set_targets` did with each leg's target."""

    clamped: tuple[str, ...] = ()    # outside the workspace or out of reach: clamped
    ignored: tuple[str, ...] = ()    # rejected (not finite, too fast, too far): last holds
    causes: tuple[str, ...] = ()     # '<leg>: <cause>' of every clamped or ignored target


@dataclass
class _Leg:
    kin: LegKinematics
    joints: tuple[int, int, int]
    foot: int
    target: FootTarget
    t_set: float = 0.0
    touched: bool = False
    depth: float = 0.0               # [m] lowered below the target while searching
    hold_z: float | None = None      # [m] base_link z held since touchdown
    command: JointCommand | None = None
    rate: tuple[float, ...] = (0.0, 0.0, 0.0)   # [rad/s] of the tracked joint references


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
        x, y, z, w = self.orientation
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    @property
    def tilt(self) -> float:
        """Angle [rad] between the body's z axis and the vertical."""
        x, y, z, w = self.orientation
        return math.acos(min(1.0, max(-1.0, 1.0 - 2.0 * (x * x + y * y))))


def _terrain_heights(params: SimParams) -> np.ndarray:
    """Return smooth random bumps in [0, rough_height] (bilinear over a seeded grid)."""
    rng = np.random.default_rng(params.terrain_seed)
    n = int(round(params.rough_size / params.rough_cell)) | 1
    m = int(params.rough_size / params.rough_bump) + 2
    coarse = rng.random((m, m))
    idx = np.linspace(0.0, coarse.shape[0] - 1.001, n)
    i0 = idx.astype(int)
    f = idx - i0
    rows = coarse[i0] * (1 - f)[:, None] + coarse[i0 + 1] * f[:, None]
    grid = rows[:, i0] * (1 - f)[None, :] + rows[:, i0 + 1] * f[None, :]
    grid = (grid - grid.min()) / max(float(np.ptp(grid)), 1e-9)
    return grid * params.rough_height


class ChariotSim:
    """The PyBullet world with the robot standing at the origin, feet at ``stance``."""

    def __init__(self, robot: RobotGeometry, params: SimParams,
                 stance: Sequence[tuple[float, float]] | None = None) -> None:
        """Connect (DIRECT, or GUI with ``params.gui``), build the terrain and the robot."""
        self.robot = robot
        self.params = params
        self.t = 0.0
        self.urdf = build_urdf(robot, gains=params.gains)
        self._p = pybullet
        self._cid = pybullet.connect(pybullet.GUI if params.gui else pybullet.DIRECT)
        p = self._p
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=self._cid)
        p.setTimeStep(params.physics_dt, physicsClientId=self._cid)
        self.ground, ground_top = self._make_ground()
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / 'chariot3.urdf'
            path.write_text(self.urdf, encoding='utf-8')
            radius = robot.wheel_radius
            self.body = p.loadURDF(str(path), [0.0, 0.0, ground_top + radius + 0.002],
                                   flags=p.URDF_USE_INERTIA_FROM_FILE,
                                   physicsClientId=self._cid)
        index = {p.getJointInfo(self.body, i, physicsClientId=self._cid)[1].decode(): i
                 for i in range(p.getNumJoints(self.body, physicsClientId=self._cid))}
        self._wheels = tuple(index[name] for name in WHEEL_NAMES)
        if stance is None:
            stance = [leg.workspace.centre for leg in robot.legs]
        self._legs: list[_Leg] = []
        for kin, (x, y) in zip(robot_kinematics(robot), stance, strict=True):
            joints = tuple(index[name] for name in kin.joint_names)
            target = FootTarget(x=x, y=y, z=-radius)
            leg = _Leg(kin=kin, joints=(joints[0], joints[1], joints[2]),
                       foot=index[f'{kin.name}_foot_joint'], target=target)
            q = kin.inverse(x, y, -radius + FOOT_RADIUS).q
            for j, angle in zip(leg.joints, q, strict=True):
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
        self._wheel_cmd = (0.0, 0.0)
        self._t_wheels = 0.0
        self._t_targets = 0.0
        self._holding = False
        self._tau = [0.0] * len(self._all_joints)
        self._contacts: set[int] = set()
        self._external = False    # the last step took its torques from step_torques()

    # -- world -------------------------------------------------------------------------

    def _make_ground(self) -> tuple[int, float]:
        """Create the ground; return its body id and its height at the origin."""
        p, cid = self._p, self._cid
        if self.params.terrain == 'flat':
            shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
            return p.createMultiBody(0, shape, physicsClientId=cid), 0.0
        heights = _terrain_heights(self.params)
        n = heights.shape[0]
        cell = self.params.rough_cell
        shape = p.createCollisionShape(
            p.GEOM_HEIGHTFIELD, meshScale=[cell, cell, 1.0],
            heightfieldData=heights.ravel().tolist(), numHeightfieldRows=n,
            numHeightfieldColumns=n, physicsClientId=cid)
        # PyBullet centres the heightfield's height range on the body origin.
        mid = 0.5 * (float(heights.max()) + float(heights.min()))
        body = p.createMultiBody(0, shape, basePosition=[0.0, 0.0, mid], physicsClientId=cid)
        return body, float(heights.max())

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
        limits = replace(self.params.limits, clamp_tolerance=self.params.workspace_tolerance)
        for leg, target in zip(self._legs, targets, strict=True):
            name = leg.kin.name
            check = check_foot_target(self.robot.leg(name), leg.kin,
                                      (target.x, target.y, target.z),
                                      (target.vx, target.vy, target.vz), limits, FOOT_RADIUS)
            if check.status is TargetStatus.REJECTED:
                ignored.append(name)
                causes.append(f'{name}: {check.cause}')
                continue
            if check.status is TargetStatus.CLAMPED:
                clamped.append(name)
                causes.append(f'{name}: {check.cause}')
                (x, y, z), (vx, vy, vz) = check.position, check.velocity
                target = FootTarget(x=x, y=y, z=z, vx=vx, vy=vy, vz=vz,
                                    grounded=target.grounded)
            if not target.grounded and leg.target.grounded:
                leg.touched, leg.depth, leg.hold_z = False, 0.0, None
            leg.target = target
            leg.t_set = self.t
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

    def _foot_goal(self, leg: _Leg, touching: bool) -> tuple[Vec3, Vec3]:
        """Return the foot point (contact sphere centre) to command now, and its velocity."""
        target = leg.target
        age = min(self.t - leg.t_set, 0.1)
        x = target.x + target.vx * age
        y = target.y + target.vy * age
        z = target.z + target.vz * age
        vel = (target.vx, target.vy, target.vz)
        if target.grounded:
            if leg.hold_z is None and touching:
                leg.hold_z = min(z, self._foot_z(leg)) - self.params.landing_preload
            if leg.hold_z is not None:
                z = leg.hold_z
                vel = (target.vx, target.vy, 0.0)
            elif age > 0.0 and z <= target.z + 1e-9 and target.vz >= 0.0:
                leg.depth = min(leg.depth + self.params.landing_speed * self.params.physics_dt,
                                self.params.landing_max_depth)
                z -= leg.depth
                vel = (target.vx, target.vy, -self.params.landing_speed)
        return (x, y, z + FOOT_RADIUS), vel

    def _foot_z(self, leg: _Leg) -> float:
        return self.foot_positions()[self._legs.index(leg)][2]

    def step(self) -> None:
        """Advance the physics by one ``physics_dt``."""
        p, cid = self._p, self._cid
        states = p.getJointStates(self.body, self._leg_joints, physicsClientId=cid)
        points = p.getContactPoints(self.body, self.ground, physicsClientId=cid)
        contacts = {c[3] for c in points}
        self._contacts = contacts
        timeout = self.params.target_timeout
        if not self._holding and self.t - self._t_targets > timeout:
            self._holding = True
            for k, leg in enumerate(self._legs):
                q = tuple(states[3 * k + i][0] for i in range(3))
                leg.command = JointCommand(q_ref=(q[0], q[1], q[2]))
                leg.rate = (0.0, 0.0, 0.0)
        gains = self.params.gains
        torques = []
        for k, leg in enumerate(self._legs):
            q = [states[3 * k + i][0] for i in range(3)]
            qd = [states[3 * k + i][1] for i in range(3)]
            if not self._holding:
                goal, vel = self._foot_goal(leg, leg.foot in contacts)
                wanted, _ = leg_command(leg.kin, gains, q, goal, vel)
                leg.command = self._bounded(leg, wanted, q)
            assert leg.command is not None
            torques.extend(pd_torque(gains, leg.command, q, qd))
        p.setJointMotorControlArray(self.body, self._leg_joints, p.TORQUE_CONTROL,
                                    forces=torques, physicsClientId=cid)
        v, omega = self._wheel_cmd
        if self.t - self._t_wheels > timeout:
            v, omega = 0.0, 0.0
        radius = self.robot.wheel_radius
        half = 0.5 * self.robot.tread
        rates = [(v - omega * half) / radius, (v + omega * half) / radius]
        p.setJointMotorControlArray(self.body, list(self._wheels), p.VELOCITY_CONTROL,
                                    targetVelocities=rates,
                                    forces=[self.params.wheel_torque] * 2,
                                    physicsClientId=cid)
        p.stepSimulation(physicsClientId=cid)
        self._tau = torques + [0.0, 0.0]
        self._external = False
        self.t += self.params.physics_dt

    def _bounded(self, leg: _Leg, wanted: JointCommand, q: Sequence[float]) -> JointCommand:
        """Move the joint references towards ``wanted`` within the joint speed limits."""
        limits = self.params.limits
        previous = leg.command.q_ref if leg.command is not None else (q[0], q[1], q[2])
        ref, rates, _ = track(previous, leg.rate, wanted.q_ref,
                              clamp_rates(wanted.qd_ref, limits.joint_speed), limits.joint_speed,
                              limits.joint_accel, self.params.physics_dt)
        leg.rate = rates
        return JointCommand(q_ref=(ref[0], ref[1], ref[2]), qd_ref=(rates[0], rates[1], rates[2]),
                            tau_ff=wanted.tau_ff)

    def step_torques(self, torques: Mapping[str, float]) -> None:
        """
        Advance one ``physics_dt`` with joint torques [N m] given from outside.

        Every name of :attr:`joint_names` (legs and wheels) gets its torque with
        ``TORQUE_CONTROL`` (a missing name or a non-finite value: zero torque); the wheel
        velocity motors are released for this step (a later :meth:`step` takes them back).
        No IK, PD, landing, target timeout or torque limit of the sim applies: the caller (the
        emulated boards of ``chariot-hil``) is the joint controller.
        """
        p, cid = self._p, self._cid
        taus = [float(torques.get(name, 0.0)) for name in self.joint_names]
        taus = [tau if math.isfinite(tau) else 0.0 for tau in taus]
        wheels = list(self._wheels)
        p.setJointMotorControlArray(self.body, wheels, p.VELOCITY_CONTROL,
                                    forces=[0.0] * len(wheels), physicsClientId=cid)
        p.setJointMotorControlArray(self.body, self._all_joints, p.TORQUE_CONTROL,
                                    forces=taus, physicsClientId=cid)
        p.stepSimulation(physicsClientId=cid)
        self._contacts = {c[3] for c in p.getContactPoints(self.body, self.ground,
                                                           physicsClientId=cid)}
        self._tau = taus
        self._external = True
        self.t += self.params.physics_dt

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
            out.append((local[0], local[1], local[2] - FOOT_RADIUS))
        return out

    def foot_contacts(self) -> list[bool]:
        """Whether each foot touched the ground in the last step."""
        return [leg.foot in self._contacts for leg in self._legs]

    def targets(self) -> list[FootTarget]:
        """Return the current (clamped) target of each leg."""
        return [leg.target for leg in self._legs]

    def body_ground_contact(self) -> bool:
        """Tell whether the body box touches the ground (it never should)."""
        return -1 in self._contacts

    def render(self, width: int = 640, height: int = 480) -> Any:
        """Return an RGB image (height x width x 3, uint8) of the robot (TinyRenderer)."""
        p, cid = self._p, self._cid
        pos, _ = p.getBasePositionAndOrientation(self.body, physicsClientId=cid)
        view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=pos, distance=2.6,
                                                   yaw=35.0, pitch=-30.0, roll=0.0,
                                                   upAxisIndex=2, physicsClientId=cid)
        proj = p.computeProjectionMatrixFOV(fov=50.0, aspect=width / height, nearVal=0.05,
                                            farVal=30.0, physicsClientId=cid)
        img = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER,
                               physicsClientId=cid)
        rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (height, width, 4))
        return rgba[:, :, :3]
