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
Robot geometry of Chariot 3 (Table 1 of the paper) as frozen, validated dataclasses.

The shared ``robot.*`` parameters (the ``/**`` section of ``config/chariot3.yaml``) become a
:class:`RobotGeometry`: legs with their yaw-axis positions and annular-sector workspaces
(Sec. 2.2, Fig. 5), links, wheels, mass.  Imports only :mod:`chariot_model.validation`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

from chariot_model.params_file import node_section, read_parameter_file, SHARED
from chariot_model.schema import check_values, default_of, flatten, ParamSpec
from chariot_model.validation import ConfigError, finite, positive, require


# The shared ``robot.*`` parameters: the ``/**`` section every node reads (Table 1).
ROBOT_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('robot.leg_names', ['fl', 'fr', 'hl', 'hr'],
              'leg names; per-leg lists follow this order', read_only=True),
    ParamSpec('robot.leg_base_x', [0.46, 0.46, -0.46, -0.46],
              '[m] x of each leg yaw axis in base_link', -5.0, 5.0, True),
    ParamSpec('robot.leg_base_y', [0.20, -0.20, 0.20, -0.20],
              '[m] y of each leg yaw axis in base_link; the sign is the side', -5.0, 5.0, True),
    ParamSpec('robot.leg_base_z', [0.0, 0.0, 0.0, 0.0],
              '[m] hip height of each leg above the wheel axle', -5.0, 5.0, True),
    ParamSpec('robot.leg_toward', [1, 1, -1, -1],
              '+1: workspace angle grows toward +x (front legs), -1: toward -x',
              -1, 1, True),
    ParamSpec('robot.link_lengths', [0.08, 0.30, 0.38],
              '[m] lengths of the 1st (yaw), 2nd and 3rd (pitch) links', 1e-3, 5.0, True),
    ParamSpec('robot.workspace_r_min', 0.30, '[m] inner radius of the workspace sector',
              0.0, 5.0, True),
    ParamSpec('robot.workspace_r_max', 0.60, '[m] outer radius of the workspace sector',
              0.0, 5.0, True),
    ParamSpec('robot.workspace_angle_min_deg', -20.0,
              '[deg] start angle of the workspace sector from lateral-outward',
              -180.0, 180.0, True),
    ParamSpec('robot.workspace_angle_max_deg', 60.0,
              '[deg] end angle of the workspace sector from lateral-outward',
              -180.0, 180.0, True),
    ParamSpec('robot.wheel_diameter', 0.60,
              '[m] wheel diameter; the ground is at z = -diameter / 2 in base_link',
              0.01, 5.0, True),
    ParamSpec('robot.tread', 0.58, '[m] distance between the wheel contacts',
              0.01, 5.0, True),
    ParamSpec('robot.mass', 65.0, '[kg] robot mass', 0.1, 10000.0, True),
    ParamSpec('robot.cog_x', 0.0, '[m] centre of gravity x in base_link', -5.0, 5.0, True),
    ParamSpec('robot.cog_y', 0.0, '[m] centre of gravity y in base_link', -5.0, 5.0, True),
    ParamSpec('robot.joint_torque_max', [150.0, 300.0, 300.0, 200.0],
              '[N m] joint torque limits: yaw, hip, knee, wheel (the sim and the bridge)',
              1e-3, 1e4, True),
    ParamSpec('robot.joint_speed_max', [10.0, 10.0, 10.0, 20.0],
              '[rad/s] joint speed limits: yaw, hip, knee, wheel', 1e-3, 1e3, True),
    ParamSpec('robot.joint_accel_max', [2000.0, 2000.0, 2000.0],
              '[rad/s^2] leg joint references change their rate no faster: yaw, hip, knee',
              1.0, 1e6, True),
    ParamSpec('robot.foot_speed_max', 3.0,
              '[m/s] foot targets with a faster velocity are rejected (sim and bridge)',
              0.01, 100.0, True),
    ParamSpec('robot.target_reject_distance', 0.05,
              '[m] foot targets further than this from what the leg can reach (workspace, '
              'then reach) are rejected, nearer ones clamped', 0.001, 1.0, True),
    ParamSpec('robot.target_clamp_tolerance', 0.02,
              '[m] foot targets within this of what the leg can reach are used as they are',
              0.0, 0.5, True),
    ParamSpec('robot.foot_radius', 0.025, '[m] contact sphere of each foot; foot targets '
              'are its bottom, the IK reaches its centre', 0.0, 0.2, True),
    ParamSpec('robot.imu_offset', [0.0, 0.0, 0.0], '[m] origin of imu_link in base_link (axes '
              "base_link's; the body centre: the wheel-axle midpoint)", -2.0, 2.0, True),
)


@dataclass(frozen=True)
class Workspace:
    """
    Annular-sector workspace of one leg in the horizontal plane (Sec. 2.2, Fig. 5).

    Centred on the leg's yaw axis ``(base_x, base_y)``.  A body-frame direction ``phi`` maps
    to the workspace angle ``a`` by ``phi = zero_angle + turn * a``.
    """

    base_x: float     # [m]
    base_y: float     # [m]
    r_min: float      # [m]
    r_max: float      # [m]
    zero_angle: float  # [rad] body-frame direction of workspace angle 0 (lateral, outward)
    turn: float       # +1: workspace angle grows counter-clockwise, -1: clockwise
    a_min: float      # [rad]
    a_max: float      # [rad]

    def __post_init__(self) -> None:
        """Validate the sector."""
        require(0.0 <= self.r_min < self.r_max, 'workspace needs 0 <= r_min < r_max, got '
                f'{self.r_min}, {self.r_max}')
        require(self.a_min < self.a_max < self.a_min + math.pi,
                'workspace angle range must be increasing and narrower than 180 deg, got '
                f'{math.degrees(self.a_min)}..{math.degrees(self.a_max)} deg')
        require(self.turn in (1.0, -1.0), f'workspace turn must be +1 or -1, got {self.turn}')

    @property
    def centre(self) -> tuple[float, float]:
        """Workspace centre: mid radius, mid angle (the landing-point rule's reference)."""
        r = 0.5 * (self.r_min + self.r_max)
        phi = self.zero_angle + self.turn * 0.5 * (self.a_min + self.a_max)
        return (self.base_x + r * math.cos(phi), self.base_y + r * math.sin(phi))

    def angle_of(self, x: float, y: float) -> float:
        """Workspace angle [rad] of body-frame point (x, y), wrapped about the sector middle."""
        phi = math.atan2(y - self.base_y, x - self.base_x)
        mid = 0.5 * (self.a_min + self.a_max)
        rel = (phi - self.zero_angle) * self.turn - mid
        rel = (rel + math.pi) % (2.0 * math.pi) - math.pi
        return rel + mid

    def contains(self, x: float, y: float, tol: float = 1e-6) -> bool:
        """Whether (x, y) lies in the sector, ``tol`` [m] of slack on every border."""
        r = math.hypot(x - self.base_x, y - self.base_y)
        if r < self.r_min - tol or r > self.r_max + tol:
            return False
        a = self.angle_of(x, y)
        slack = tol / max(r, 1e-9)
        return self.a_min - slack <= a <= self.a_max + slack


@dataclass(frozen=True)
class LegGeometry:
    """One leg: name, yaw-axis position and workspace."""

    name: str
    base_z: float     # [m] hip height above the wheel axle
    workspace: Workspace

    @property
    def base_x(self) -> float:
        """Yaw-axis x [m] in base_link."""
        return self.workspace.base_x

    @property
    def base_y(self) -> float:
        """Yaw-axis y [m] in base_link."""
        return self.workspace.base_y


@dataclass(frozen=True)
class RobotGeometry:
    """Table 1 of the paper: legs, links, wheels, mass."""

    legs: tuple[LegGeometry, ...]
    link_lengths: tuple[float, float, float]   # [m]
    wheel_diameter: float                       # [m]
    tread: float                                # [m]
    mass: float                                 # [kg]
    cog_x: float = default_of(ROBOT_PARAMETERS, 'robot.cog_x')                # [m]
    cog_y: float = default_of(ROBOT_PARAMETERS, 'robot.cog_y')                # [m]
    foot_radius: float = default_of(ROBOT_PARAMETERS, 'robot.foot_radius')    # [m]
    # [rad/s^2] yaw, hip, knee
    joint_accel_max: tuple[float, ...] = default_of(ROBOT_PARAMETERS, 'robot.joint_accel_max')
    foot_speed_max: float = default_of(ROBOT_PARAMETERS, 'robot.foot_speed_max')        # [m/s]
    target_reject_distance: float = default_of(ROBOT_PARAMETERS,
                                               'robot.target_reject_distance')        # [m]
    target_clamp_tolerance: float = default_of(ROBOT_PARAMETERS,
                                               'robot.target_clamp_tolerance')        # [m]
    # [N m] yaw, hip, knee, wheel
    joint_torque_max: tuple[float, ...] = default_of(ROBOT_PARAMETERS, 'robot.joint_torque_max')
    # [rad/s] yaw, hip, knee, wheel
    joint_speed_max: tuple[float, ...] = default_of(ROBOT_PARAMETERS, 'robot.joint_speed_max')
    # [m] imu_link in base_link
    imu_offset: tuple[float, ...] = default_of(ROBOT_PARAMETERS, 'robot.imu_offset')

    def __post_init__(self) -> None:
        """Validate the robot."""
        require(len(self.legs) >= 2, 'robot needs at least two legs')
        names = [leg.name for leg in self.legs]
        require(len(set(names)) == len(names), f'leg names must be unique, got {names}')
        require(len(self.link_lengths) == 3 and all(v > 0 for v in self.link_lengths),
                f'link_lengths must be three positive lengths, got {self.link_lengths}')
        positive('robot.wheel_diameter', self.wheel_diameter)
        positive('robot.tread', self.tread)
        positive('robot.mass', self.mass)
        require(len(self.joint_torque_max) == 4 and all(t > 0 for t in self.joint_torque_max),
                'robot.joint_torque_max must be four limits > 0 (yaw, hip, knee, wheel), got '
                f'{self.joint_torque_max}')
        require(len(self.joint_speed_max) == 4 and all(w > 0 for w in self.joint_speed_max),
                'robot.joint_speed_max must be four limits > 0 (yaw, hip, knee, wheel), got '
                f'{self.joint_speed_max}')
        require(len(self.joint_accel_max) == 3 and all(a > 0 for a in self.joint_accel_max),
                f'robot.joint_accel_max must be three limits > 0, got {self.joint_accel_max}')
        require(0.0 <= self.target_clamp_tolerance < self.target_reject_distance,
                'robot.target_clamp_tolerance must be below robot.target_reject_distance, got '
                f'{self.target_clamp_tolerance} and {self.target_reject_distance}')
        finite('robot.foot_radius', self.foot_radius)
        require(0.0 <= self.foot_radius < 0.5 * min(self.link_lengths[1:]),
                f'robot.foot_radius must be in [0, half a link), got {self.foot_radius}')
        require(len(self.imu_offset) == 3 and all(math.isfinite(v) for v in self.imu_offset),
                f'robot.imu_offset must be three finite values (x, y, z), got {self.imu_offset}')

    @property
    def ground_z(self) -> float:
        """Height [m] of flat ground in base_link (the foot-target convention)."""
        return -0.5 * self.wheel_diameter

    @property
    def wheel_radius(self) -> float:
        """Wheel radius [m]; the ground lies at z = -wheel_radius in base_link."""
        return 0.5 * self.wheel_diameter

    @property
    def leg_names(self) -> tuple[str, ...]:
        """Leg names in configuration order."""
        return tuple(leg.name for leg in self.legs)

    def leg(self, name: str) -> LegGeometry:
        """Look a leg up by name."""
        for leg in self.legs:
            if leg.name == name:
                return leg
        raise KeyError(name)


def robot_from_params(params: Mapping[str, Any]) -> RobotGeometry:
    """
    Build the :class:`RobotGeometry` from the shared ``robot.*`` parameters.

    ``params`` is a nested mapping (a YAML section, or :func:`chariot_model.schema.nest` of
    declared values) whose ``robot`` entry holds them; the defaults of
    :data:`ROBOT_PARAMETERS` fill in what is absent, other keys are not looked at.
    """
    robot = params.get('robot', {})
    require(isinstance(robot, Mapping), f'robot must be a mapping, got {robot!r}')
    v = check_values(ROBOT_PARAMETERS, flatten(robot, 'robot.'), 'robot')
    names = v['robot.leg_names']
    require(bool(names) and all(names), f'robot.leg_names must be names, got {names!r}')
    count = len(names)
    per_leg_values = {key: v[key] for key in ('robot.leg_base_x', 'robot.leg_base_y',
                                              'robot.leg_base_z', 'robot.leg_toward')}
    for key, values in per_leg_values.items():
        require(len(values) == count,
                f'{key} must be a list of {count} values (one per leg), got {values!r}')
    a_min = math.radians(v['robot.workspace_angle_min_deg'])
    a_max = math.radians(v['robot.workspace_angle_max_deg'])
    legs = []
    for name, x, y, z, tw in zip(names, *per_leg_values.values(), strict=True):
        require(y != 0.0, f'leg {name}: leg_base_y must be nonzero (its sign is the side)')
        require(tw in (1, -1), f'leg {name}: leg_toward must be +1 or -1, got {tw}')
        side = 1.0 if y > 0.0 else -1.0
        legs.append(LegGeometry(
            name=name, base_z=z,
            workspace=Workspace(base_x=x, base_y=y, r_min=v['robot.workspace_r_min'],
                                r_max=v['robot.workspace_r_max'],
                                zero_angle=side * math.pi / 2.0, turn=-side * tw,
                                a_min=a_min, a_max=a_max)))
    links = v['robot.link_lengths']
    require(len(links) == 3, f'robot.link_lengths must be three lengths, got {links!r}')
    return RobotGeometry(
        legs=tuple(legs),
        link_lengths=(positive('robot.link_lengths[0]', links[0]),
                      positive('robot.link_lengths[1]', links[1]),
                      positive('robot.link_lengths[2]', links[2])),
        wheel_diameter=v['robot.wheel_diameter'], tread=v['robot.tread'], mass=v['robot.mass'],
        cog_x=v['robot.cog_x'], cog_y=v['robot.cog_y'], foot_radius=v['robot.foot_radius'],
        joint_torque_max=tuple(v['robot.joint_torque_max']),
        joint_speed_max=tuple(v['robot.joint_speed_max']),
        joint_accel_max=tuple(v['robot.joint_accel_max']),
        foot_speed_max=v['robot.foot_speed_max'],
        target_reject_distance=v['robot.target_reject_distance'],
        target_clamp_tolerance=v['robot.target_clamp_tolerance'],
        imu_offset=tuple(v['robot.imu_offset']))


def load_robot(path: str | Path) -> RobotGeometry:
    """Read the shared ``robot.*`` geometry (the ``/**`` section) of a parameter file."""
    doc = read_parameter_file(path)
    try:
        return robot_from_params(node_section(doc, SHARED))
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from exc
