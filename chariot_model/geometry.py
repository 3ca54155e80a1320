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

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

from chariot_model.params_file import node_section, read_parameter_file, SHARED
from chariot_model.validation import ConfigError, finite, get, per_leg, positive, require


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
    cog_x: float = 0.0                          # [m]
    cog_y: float = 0.0                          # [m]
    foot_radius: float = 0.025                  # [m] contact sphere of each foot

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
        finite('robot.foot_radius', self.foot_radius)
        require(0.0 <= self.foot_radius < 0.5 * min(self.link_lengths[1:]),
                f'robot.foot_radius must be in [0, half a link), got {self.foot_radius}')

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
    """Build the :class:`RobotGeometry` from the shared ``robot.*`` parameters."""
    names = get(params, 'robot.leg_names')
    require(isinstance(names, Sequence) and not isinstance(names, str)
            and all(isinstance(n, str) and n for n in names),
            f'robot.leg_names must be a list of names, got {names!r}')
    count = len(names)
    xs = per_leg(params, 'robot.leg_base_x', count)
    ys = per_leg(params, 'robot.leg_base_y', count)
    zs = per_leg(params, 'robot.leg_base_z', count)
    toward = per_leg(params, 'robot.leg_toward', count)
    r_min = finite('robot.workspace_r_min', get(params, 'robot.workspace_r_min'))
    r_max = finite('robot.workspace_r_max', get(params, 'robot.workspace_r_max'))
    a_min = math.radians(finite('robot.workspace_angle_min_deg',
                                get(params, 'robot.workspace_angle_min_deg')))
    a_max = math.radians(finite('robot.workspace_angle_max_deg',
                                get(params, 'robot.workspace_angle_max_deg')))
    legs = []
    for name, x, y, z, tw in zip(names, xs, ys, zs, toward, strict=True):
        require(y != 0.0, f'leg {name}: leg_base_y must be nonzero (its sign is the side)')
        require(tw in (1.0, -1.0), f'leg {name}: leg_toward must be +1 or -1, got {tw}')
        side = 1.0 if y > 0.0 else -1.0
        legs.append(LegGeometry(
            name=name, base_z=z,
            workspace=Workspace(base_x=x, base_y=y, r_min=r_min, r_max=r_max,
                                zero_angle=side * math.pi / 2.0, turn=-side * tw,
                                a_min=a_min, a_max=a_max)))
    links = get(params, 'robot.link_lengths')
    require(isinstance(links, Sequence) and len(links) == 3,
            f'robot.link_lengths must be three lengths, got {links!r}')
    return RobotGeometry(
        legs=tuple(legs),
        link_lengths=(positive('robot.link_lengths[0]', links[0]),
                      positive('robot.link_lengths[1]', links[1]),
                      positive('robot.link_lengths[2]', links[2])),
        wheel_diameter=positive('robot.wheel_diameter', get(params, 'robot.wheel_diameter')),
        tread=positive('robot.tread', get(params, 'robot.tread')),
        mass=positive('robot.mass', get(params, 'robot.mass')),
        cog_x=finite('robot.cog_x', get(params, 'robot.cog_x', 0.0)),
        cog_y=finite('robot.cog_y', get(params, 'robot.cog_y', 0.0)),
        foot_radius=finite('robot.foot_radius', get(params, 'robot.foot_radius', 0.025)))


def load_robot(path: str | Path) -> RobotGeometry:
    """Read the shared ``robot.*`` geometry (the ``/**`` section) of a parameter file."""
    doc = read_parameter_file(path)
    try:
        return robot_from_params(node_section(doc, SHARED))
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from exc
