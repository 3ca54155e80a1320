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
The foot-target contract: one type, one height convention, shared by the sim and the bridge.

A :class:`FootTarget` is where a foot's **contact point** (the bottom of its sphere) should be,
in ``base_link`` (x forward, y left, z up, origin at the wheel-axle midpoint), with its
velocity; flat ground lies at ``z = robot.ground_z = -wheel_radius``.  This is what the gait
node's ``foot_targets`` carries (``transforms[i].translation``, ``velocities[i].linear``), what
the sim (:mod:`chariot_sim.physics`) and the bridge (:mod:`chariot_hw.controller`) accept, and
what the ROS-free pybullet engine hands over.  The gait's own output uses the height above the
ground (:meth:`FootTarget.from_height` converts); the inverse kinematics reaches the sphere's
centre, ``foot_radius`` above the contact point (:func:`ik_point`).

Also here, so that no layer has its own copy: whether a target places or supports
(:func:`grounded`: the message has no phase), the workspace clamp (:func:`clamp_to_workspace`;
the bounds a target must keep, with reach and speed, are :mod:`chariot_model.motion_limits`),
the extrapolation of a target by its velocity (:func:`extrapolate`), and the power-up (home)
pose (:func:`home_pose`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

from chariot_model.geometry import LegGeometry, RobotGeometry
from chariot_model.kinematics import LegKinematics, robot_kinematics

GROUNDED_TOLERANCE = 1e-3    # [m], [m/s] of height and vertical speed
MAX_EXTRAPOLATION = 0.1      # [s] a target is advanced by its velocity at most this long
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class FootTarget:
    """A foot's contact point [m] in base_link (ground at ``robot.ground_z``), velocity [m/s]."""

    x: float
    y: float
    z: float
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0

    @classmethod
    def from_height(cls, x: float, y: float, height: float, vx: float, vy: float, vz: float,
                    robot: RobotGeometry) -> FootTarget:
        """Build a target from a height above flat ground (the gait's convention)."""
        return cls(x, y, height + robot.ground_z, vx, vy, vz)

    @property
    def position(self) -> Vec3:
        """Return the contact point x, y, z [m]."""
        return (self.x, self.y, self.z)

    @property
    def velocity(self) -> Vec3:
        """Return vx, vy, vz [m/s]."""
        return (self.vx, self.vy, self.vz)

    def finite(self) -> bool:
        """Tell whether every number is finite."""
        return all(math.isfinite(v) for v in (self.x, self.y, self.z, self.vx, self.vy, self.vz))


def grounded(target: FootTarget, robot: RobotGeometry,
             tol: float = GROUNDED_TOLERANCE) -> bool:
    """
    Tell from a target alone whether the leg places or supports (the message has no phase).

    Placing: moving down; supporting: on the ground and not rising.  For the gait's output
    this is exactly its phase PLACE or SUPPORT (LIFT rises, SWING is ``h_lift`` up).
    """
    return grounded_at(target.z, target.vz, robot.ground_z, tol)


def gait_swinging(targets: Sequence[FootTarget], robot: RobotGeometry,
                  tol: float = GROUNDED_TOLERANCE) -> bool:
    """
    Tell from the gait's foot targets whether a leg swings (a robot's view of the gait).

    Every leg supports when its target is on the ground and not moving up or down (the gait's
    SUPPORT); any other (lifting, swinging, placing: the gait's ``swing_count``) swings.  The
    robot side's mode machine reads this in ``settle`` (``ModeInputs.swinging``): it sees the
    gait only through the targets.
    """
    ground = robot.ground_z
    return not all(t.z - ground <= tol and abs(t.vz) <= tol for t in targets)


def grounded_at(z: float, vz: float, ground_z: float, tol: float = GROUNDED_TOLERANCE) -> bool:
    """Return :func:`grounded` for a contact point at height ``z`` moving at ``vz``."""
    return vz < -tol or (z - ground_z <= tol and vz <= tol)


def _advanced(target: FootTarget, age: float, limit: float) -> Vec3:
    """Return the contact point of ``target`` advanced by its velocity for ``age`` clipped."""
    age = 0.0 if 0.0 > age else age            # min(max(age, 0.0), limit), as the builtins pick
    age = limit if limit < age else age
    return (target.x + target.vx * age, target.y + target.vy * age, target.z + target.vz * age)


def extrapolate(target: FootTarget, age: float, limit: float = MAX_EXTRAPOLATION) -> FootTarget:
    """Advance ``target`` by its velocity for ``age`` [s], clipped to ``[0, limit]``."""
    x, y, z = _advanced(target, age, limit)
    return FootTarget(x, y, z, target.vx, target.vy, target.vz)


def ik_point(target: FootTarget, robot: RobotGeometry) -> Vec3:
    """Return the foot sphere's centre [m] for a contact point: what the IK reaches."""
    return (target.x, target.y, target.z + robot.foot_radius)


def ik_point_at(target: FootTarget, age: float, robot: RobotGeometry,
                limit: float = MAX_EXTRAPOLATION) -> Vec3:
    """
    Return ``ik_point(extrapolate(target, age, limit), robot)``, without building the target.

    The control loops' form: one foot target extrapolated per leg and cycle.
    """
    x, y, z = _advanced(target, age, limit)
    return (x, y, z + robot.foot_radius)


def clamp_to_workspace(leg: LegGeometry, x: float, y: float) -> tuple[float, float, bool]:
    """
    Clamp a horizontal foot point to the leg's workspace sector.

    Returns ``(x, y, inside)``; ``inside`` is False when the point had to move.
    """
    ws = leg.workspace
    if ws.contains(x, y):
        return x, y, True
    r = math.hypot(x - ws.base_x, y - ws.base_y)
    a = ws.angle_of(x, y) if r > 0.0 else 0.5 * (ws.a_min + ws.a_max)
    r = min(max(r, ws.r_min), ws.r_max)
    a = min(max(a, ws.a_min), ws.a_max)
    phi = ws.zero_angle + ws.turn * a
    return ws.base_x + r * math.cos(phi), ws.base_y + r * math.sin(phi), False


def stance(robot: RobotGeometry) -> list[FootTarget]:
    """Every foot on flat ground at its workspace centre (the home stance)."""
    return [FootTarget(*leg.workspace.centre, robot.ground_z) for leg in robot.legs]


def home_pose(robot: RobotGeometry,
              kinematics: Sequence[LegKinematics] | None = None) -> dict[str, float]:
    """
    Joint angles of the power-up pose, where the boards zero their encoder counts.

    Every foot on the ground at its workspace centre (knee up), wheels at zero.
    """
    kins = robot_kinematics(robot) if kinematics is None else kinematics
    homes = {'wheel_left': 0.0, 'wheel_right': 0.0}
    for kin, target in zip(kins, stance(robot), strict=True):
        for name, q in zip(kin.joint_names, kin.inverse(*ik_point(target, robot)).q,
                           strict=True):
            homes[name] = q
    return homes
