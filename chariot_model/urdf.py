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
URDF of Chariot 3 (Table 1 of the paper), generated from the robot geometry.

``python -m chariot_model.urdf [--config PATH.yaml] [--out PATH.urdf]`` (console script
``chariot-urdf``) writes ``urdf/chariot3.urdf``, the committed and installed model
(``share/chariot/urdf/``).  The simulation builds the same text from the loaded configuration,
so the model always matches ``config/chariot3.yaml``.

Links and joints (all names are part of the interface):

- ``base_link``: the body, origin at the wheel-axle midpoint (x forward, y left, z up)
- ``wheel_left``, ``wheel_right``: continuous joints about y at ``(0, +-tread / 2, 0)``,
  wheels of ``wheel_diameter``
- per leg ``<leg>`` in ``fl, fr, hl, hr``: revolute ``<leg>_yaw`` (about z at the leg base;
  0 = laterally outward), ``<leg>_hip`` and ``<leg>_knee`` (pitch, positive down; see
  :mod:`chariot_model.kinematics`), then the fixed ``<leg>_foot_joint`` to the link
  ``<leg>_foot`` whose origin is the foot point (a sphere of ``robot.foot_radius`` makes the
  contact; the ground touches it ``foot_radius`` below that point)
- links ``<leg>_coxa`` (0.08 m), ``<leg>_thigh`` (0.30 m), ``<leg>_shank`` (0.38 m)
- ``imu_link`` (:data:`chariot_model.imu.IMU_FRAME`): the IMU, fixed (``imu_joint``) to
  ``base_link`` at ``robot.imu_offset`` (the body centre), axes those of base_link; no mass

The masses add up to the robot's total mass (65 kg): each leg and wheel a fixed share, the
body the rest.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import math
from pathlib import Path
import sys

from chariot_model.geometry import load_robot, RobotGeometry
from chariot_model.imu import IMU_FRAME
from chariot_model.kinematics import robot_kinematics
from chariot_model.resources import default_config_path
from chariot_model.wheels import WHEEL_NAMES

WHEEL_WIDTH = 0.05      # [m]
LINK_RADIUS = 0.025     # [m] leg links drawn as cylinders


@dataclass(frozen=True)
class MassModel:
    """Mass split [kg]: per leg link and per wheel; the body takes what remains."""

    coxa: float = 0.8
    thigh: float = 1.6
    shank: float = 1.2
    foot: float = 0.4
    wheel: float = 3.0
    body_size: tuple[float, float, float] = (1.0, 0.38, 0.12)   # [m] box of the body
    # [m] the body's centre of mass moved from (cog_x, cog_y, 0): a physics with another mass
    # distribution than the model's (docs/wheel-mode.md, model error); zero in the URDF file
    body_com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def body(self, robot: RobotGeometry) -> float:
        """Body mass [kg]: the total minus the legs and wheels."""
        legs = len(robot.legs) * (self.coxa + self.thigh + self.shank + self.foot)
        mass = robot.mass - legs - 2.0 * self.wheel
        if mass <= 0.0:
            raise ValueError(f'robot.mass {robot.mass} kg is less than its legs and wheels')
        return mass


def _f(value: float) -> str:
    return f'{value:.6g}'


def _box_inertia(m: float, x: float, y: float, z: float) -> str:
    return (f'<inertia ixx="{_f(m * (y * y + z * z) / 12)}" ixy="0" ixz="0" '
            f'iyy="{_f(m * (x * x + z * z) / 12)}" iyz="0" izz="{_f(m * (x * x + y * y) / 12)}"/>')


def _rod_x_inertia(m: float, length: float, r: float) -> str:
    """Inertia of a solid cylinder along x with its centre at the origin."""
    axial = 0.5 * m * r * r
    side = m * (3.0 * r * r + length * length) / 12.0
    return (f'<inertia ixx="{_f(axial)}" ixy="0" ixz="0" iyy="{_f(side)}" iyz="0" '
            f'izz="{_f(side)}"/>')


def _rod_link(name: str, length: float, mass: float) -> str:
    half = 0.5 * length
    return (f'  <link name="{name}">\n'
            f'    <inertial><origin xyz="{_f(half)} 0 0"/><mass value="{_f(mass)}"/>'
            f'{_rod_x_inertia(mass, length, LINK_RADIUS)}</inertial>\n'
            f'    <visual><origin xyz="{_f(half)} 0 0" rpy="0 {_f(math.pi / 2)} 0"/>'
            f'<geometry><cylinder radius="{_f(LINK_RADIUS)}" length="{_f(length)}"/></geometry>'
            '<material name="leg"/></visual>\n'
            '  </link>\n')


def _joint(name: str, kind: str, parent: str, child: str, xyz: tuple[float, float, float],
           rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
           axis: tuple[float, float, float] | None = None,
           limits: tuple[float, float, float, float] | None = None,
           effort: tuple[float, float] | None = None) -> str:
    text = (f'  <joint name="{name}" type="{kind}">\n'
            f'    <parent link="{parent}"/><child link="{child}"/>\n'
            f'    <origin xyz="{" ".join(_f(v) for v in xyz)}" '
            f'rpy="{" ".join(_f(v) for v in rpy)}"/>\n')
    if axis is not None:
        text += f'    <axis xyz="{" ".join(_f(v) for v in axis)}"/>\n'
    if limits is not None:
        low, high, tau, velocity = limits
        text += (f'    <limit lower="{_f(low)}" upper="{_f(high)}" effort="{_f(tau)}" '
                 f'velocity="{_f(velocity)}"/>\n')
    elif effort is not None:
        text += f'    <limit effort="{_f(effort[0])}" velocity="{_f(effort[1])}"/>\n'
    return text + '  </joint>\n'


def build_urdf(robot: RobotGeometry, masses: MassModel | None = None) -> str:
    """Return the URDF text of the robot (joint ranges cover each leg's workspace)."""
    masses = masses or MassModel()
    tau, speed = robot.joint_torque_max, robot.joint_speed_max
    bx, by, bz = masses.body_size
    dx, dy, dz = masses.body_com_offset
    body = masses.body(robot)
    radius = robot.wheel_radius
    parts = ['<?xml version="1.0"?>\n',
             '<!-- Chariot 3 (Nakajima, Nakano, Takahashi 2008, Table 1); generated by\n'
             '     python -m chariot_model.urdf from config/chariot3.yaml: do not edit. -->\n',
             '<robot name="chariot3">\n',
             '  <material name="body"><color rgba="0.2 0.4 0.8 1"/></material>\n',
             '  <material name="leg"><color rgba="0.8 0.5 0.1 1"/></material>\n',
             '  <material name="wheel"><color rgba="0.15 0.15 0.15 1"/></material>\n',
             '  <link name="base_link">\n'
             f'    <inertial><origin xyz="{_f(robot.cog_x + dx)} {_f(robot.cog_y + dy)} '
             f'{_f(dz)}"/>'
             f'<mass value="{_f(body)}"/>{_box_inertia(body, bx, by, bz)}</inertial>\n'
             f'    <visual><geometry><box size="{_f(bx)} {_f(by)} {_f(bz)}"/></geometry>'
             '<material name="body"/></visual>\n'
             f'    <collision><geometry><box size="{_f(bx)} {_f(by)} {_f(bz)}"/></geometry>'
             '</collision>\n'
             '  </link>\n']
    across = masses.wheel * (3.0 * radius ** 2 + WHEEL_WIDTH ** 2) / 12.0
    wheel_inertia = (f'<inertia ixx="{_f(across)}" ixy="0" ixz="0" iyy="{_f(across)}" iyz="0" '
                     f'izz="{_f(0.5 * masses.wheel * radius ** 2)}"/>')
    for name, side in zip(WHEEL_NAMES, (1.0, -1.0), strict=True):
        cyl = f'<cylinder radius="{_f(radius)}" length="{_f(WHEEL_WIDTH)}"/>'
        parts.append(f'  <link name="{name}_link">\n'
                     f'    <inertial><origin rpy="{_f(math.pi / 2)} 0 0"/>'
                     f'<mass value="{_f(masses.wheel)}"/>{wheel_inertia}</inertial>\n'
                     f'    <visual><origin rpy="{_f(math.pi / 2)} 0 0"/><geometry>{cyl}</geometry>'
                     '<material name="wheel"/></visual>\n'
                     f'    <collision><origin rpy="{_f(math.pi / 2)} 0 0"/><geometry>{cyl}'
                     '</geometry></collision>\n'
                     '  </link>\n')
        parts.append(_joint(name, 'continuous', 'base_link', f'{name}_link',
                            (0.0, side * 0.5 * robot.tread, 0.0), axis=(0.0, 1.0, 0.0),
                            effort=(robot.joint_torque_max[3], robot.joint_speed_max[3])))
    l0, l1, l2 = robot.link_lengths
    for kin in robot_kinematics(robot):
        leg = kin.name
        yaw, hip, knee = kin.joint_names
        parts.append(_rod_link(f'{leg}_coxa', l0, masses.coxa))
        parts.append(_rod_link(f'{leg}_thigh', l1, masses.thigh))
        parts.append(_rod_link(f'{leg}_shank', l2, masses.shank))
        sphere = f'<sphere radius="{_f(robot.foot_radius)}"/>'
        inertia = 0.4 * masses.foot * robot.foot_radius ** 2
        parts.append(f'  <link name="{leg}_foot">\n'
                     f'    <inertial><mass value="{_f(masses.foot)}"/><inertia ixx="{_f(inertia)}"'
                     f' ixy="0" ixz="0" iyy="{_f(inertia)}" iyz="0" izz="{_f(inertia)}"/>'
                     '</inertial>\n'
                     f'    <visual><geometry>{sphere}</geometry><material name="wheel"/>'
                     '</visual>\n'
                     f'    <collision><geometry>{sphere}</geometry></collision>\n'
                     '  </link>\n')
        limits = kin.limits
        parts.append(_joint(yaw, 'revolute', 'base_link', f'{leg}_coxa', kin.base,
                            rpy=(0.0, 0.0, kin.zero_angle), axis=(0.0, 0.0, 1.0),
                            limits=(*limits[0], tau[0], speed[0])))
        parts.append(_joint(hip, 'revolute', f'{leg}_coxa', f'{leg}_thigh', (l0, 0.0, 0.0),
                            axis=(0.0, 1.0, 0.0),
                            limits=(*limits[1], tau[1], speed[1])))
        parts.append(_joint(knee, 'revolute', f'{leg}_thigh', f'{leg}_shank', (l1, 0.0, 0.0),
                            axis=(0.0, 1.0, 0.0),
                            limits=(*limits[2], tau[2], speed[2])))
        parts.append(_joint(f'{leg}_foot_joint', 'fixed', f'{leg}_shank', f'{leg}_foot',
                            (l2, 0.0, 0.0)))
    # the IMU: a frame only; its mass is zero (PyBullet would give a link without an
    # inertial 1 kg), so the dynamics are the robot's without it
    parts.append(f'  <link name="{IMU_FRAME}"><inertial><mass value="0"/><inertia ixx="0" '
                 'ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>\n')
    parts.append(_joint('imu_joint', 'fixed', 'base_link', IMU_FRAME,
                        (robot.imu_offset[0], robot.imu_offset[1], robot.imu_offset[2])))
    parts.append('</robot>\n')
    return ''.join(parts)


def main(argv: list[str] | None = None) -> int:
    """Write the URDF generated from a parameter file (default: the installed one)."""
    parser = argparse.ArgumentParser(prog='chariot-urdf', description=__doc__.split('\n')[1])
    parser.add_argument('--config', type=Path, default=None, help='parameter file')
    parser.add_argument('--out', type=Path, default=Path('urdf/chariot3.urdf'),
                        help='output file (default: urdf/chariot3.urdf)')
    args = parser.parse_args(argv)
    robot = load_robot(args.config if args.config is not None else default_config_path())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(build_urdf(robot), encoding='utf-8')
    print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
