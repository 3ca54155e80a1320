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
Mass properties read from a URDF text: the links' masses and inertias at given joint angles.

The balance law (:mod:`chariot_model.balance`) linearises the robot at its tucked pose from
the URDF's own ``<inertial>`` entries (the model PyBullet loads, :mod:`chariot_model.urdf`), not
from a second set of numbers.  :func:`link_masses` walks the joint tree from the root link,
placing every link's inertial frame in the root frame (``base_link``) for the joint positions
given (revolute and continuous joints turn about their axis, fixed joints do not move; a joint
not given is at 0); :func:`composite` sums links into one rigid body (mass, centre of mass,
inertia about that centre, parallel-axis theorem).  Imports numpy and the standard library.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
import math
import xml.etree.ElementTree as ElementTree

import numpy as np


@dataclass(frozen=True)
class RigidBody:
    """Mass [kg], centre of mass [m] and inertia about it [kg m^2], in the root frame."""

    mass: float
    com: np.ndarray        # (3,)
    inertia: np.ndarray    # (3, 3) about ``com``, axes of the root frame

    def inertia_about(self, point: Iterable[float]) -> np.ndarray:
        """Return the inertia [kg m^2] about ``point`` (parallel-axis theorem)."""
        d = self.com - np.asarray(tuple(point), dtype=float)
        return self.inertia + self.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))


def _rotation(rpy: tuple[float, float, float]) -> np.ndarray:
    """URDF fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    rotation: np.ndarray = np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)
    return rotation


def _triple(text: str | None) -> tuple[float, float, float]:
    if not text:
        return (0.0, 0.0, 0.0)
    values = [float(v) for v in text.split()]
    return (values[0], values[1], values[2])


def _origin(element: ElementTree.Element | None) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation of an ``<origin>`` (identity when absent)."""
    if element is None:
        return np.eye(3), np.zeros(3)
    return _rotation(_triple(element.get('rpy'))), np.array(_triple(element.get('xyz')))


def link_masses(urdf: str, positions: Mapping[str, float] | None = None
                ) -> dict[str, RigidBody]:
    """
    Every link with an ``<inertial>``, as a :class:`RigidBody` in the root link's frame.

    ``positions`` maps joint names to angles [rad]; joints not named are at 0.
    """
    positions = positions or {}
    robot = ElementTree.fromstring(urdf)
    inertials: dict[str, RigidBody] = {}
    children: dict[str, list[ElementTree.Element]] = {}
    child_links = set()
    for joint in robot.iter('joint'):
        parent = joint.find('parent')
        child = joint.find('child')
        assert parent is not None and child is not None
        children.setdefault(parent.get('link', ''), []).append(joint)
        child_links.add(child.get('link', ''))
    links = {link.get('name', ''): link for link in robot.iter('link')}
    roots = [name for name in links if name not in child_links]
    if len(roots) != 1:
        raise ValueError(f'URDF needs one root link, found {roots}')
    stack = [(roots[0], np.eye(3), np.zeros(3))]
    while stack:
        name, rot, pos = stack.pop()
        inertial = links[name].find('inertial')
        if inertial is not None:
            i_rot, i_pos = _origin(inertial.find('origin'))
            mass_el, inertia_el = inertial.find('mass'), inertial.find('inertia')
            assert mass_el is not None and inertia_el is not None
            g = {k: float(inertia_el.get(k, '0')) for k in
                 ('ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz')}
            local = np.array([[g['ixx'], g['ixy'], g['ixz']], [g['ixy'], g['iyy'], g['iyz']],
                              [g['ixz'], g['iyz'], g['izz']]])
            frame = rot @ i_rot
            inertials[name] = RigidBody(mass=float(mass_el.get('value', '0')),
                                        com=pos + rot @ i_pos,
                                        inertia=frame @ local @ frame.T)
        for joint in children.get(name, []):
            j_rot, j_pos = _origin(joint.find('origin'))
            rot_j, pos_j = rot @ j_rot, pos + rot @ j_pos
            if joint.get('type') in ('revolute', 'continuous'):
                axis_el = joint.find('axis')
                axis = np.array(_triple(axis_el.get('xyz') if axis_el is not None
                                        else '1 0 0'))
                axis = axis / np.linalg.norm(axis)
                rot_j = rot_j @ _axis_rotation(axis, float(positions.get(joint.get('name', ''),
                                                                         0.0)))
            child = joint.find('child')
            assert child is not None
            stack.append((child.get('link', ''), rot_j, pos_j))
    return inertials


def composite(bodies: Iterable[RigidBody]) -> RigidBody:
    """Sum rigid bodies into one: total mass, centre of mass, inertia about that centre."""
    bodies = list(bodies)
    mass = sum(b.mass for b in bodies)
    if mass <= 0.0:
        raise ValueError('no mass to sum')
    com = sum((b.mass * b.com for b in bodies), np.zeros(3)) / mass
    inertia = sum((b.inertia_about(com) for b in bodies), np.zeros((3, 3)))
    return RigidBody(mass=mass, com=com, inertia=inertia)
