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
The bridge's control law: joint torques for one cycle, clamped to ``tau_max`` (ROS-free).

Active: every leg follows its foot target (the contract of :mod:`chariot_model.feet`,
advanced by its velocity since it arrived) through the shared inverse kinematics and PD +
feed-forward law of :mod:`chariot_model.joint_control`, or holds the pose measured at the
activation until targets arrive; the wheels follow the body velocity through a velocity loop
(:func:`chariot_model.wheels.wheel_rates`).  Safe: latched damping, ``-damping * qd``, no
position and no stale torque held.  Never NaN: a non-finite torque is counted and zeroed.
"""

from __future__ import annotations

from collections.abc import Sequence
import math

from chariot_hw.config import HwConfig
from chariot_hw.counters import Counters
from chariot_hw.intake import TargetSet, WheelCommand
from chariot_hw.joints import Joint
from chariot_model.feet import extrapolate, ik_point
from chariot_model.geometry import RobotGeometry
from chariot_model.joint_control import JointCommand, JointGains, leg_command, pd_torque
from chariot_model.kinematics import LegKinematics
from chariot_model.wheels import wheel_rates


def _three(values: Sequence[float]) -> tuple[float, float, float]:
    """Return the leg joints' (yaw, hip, knee) entries of a per-joint-kind list."""
    return (values[0], values[1], values[2])


class ControlLaw:
    """Torques of the legs and wheels from the joint states and the inputs."""

    def __init__(self, robot: RobotGeometry, kinematics: Sequence[LegKinematics],
                 config: HwConfig, counters: Counters, leg_joints: Sequence[Sequence[int]],
                 wheel_joints: Sequence[int]) -> None:
        """Control the joints at ``leg_joints`` (per leg: yaw, hip, knee) and ``wheel_joints``."""
        self.robot = robot
        self.kinematics = tuple(kinematics)
        self.config = config
        self.counters = counters
        self.gains = JointGains(kp=_three(config.kp), kd=_three(config.kd),
                                tau_max=_three(config.tau_max))
        self.leg_joints = [tuple(idx) for idx in leg_joints]
        self.wheel_joints = tuple(wheel_joints)

    def safe(self, joints: Sequence[Joint]) -> list[float]:
        """Latched damping of every joint."""
        return self.clamp([-self.config.damping[j.kind] * j.qd for j in joints], joints)

    def active(self, joints: Sequence[Joint], hold: Sequence[float],
               targets: TargetSet | None, wheels: WheelCommand | None,
               now: float) -> list[float]:
        """Follow ``targets`` (None: hold the pose ``hold``) and the wheel command."""
        out = [0.0] * len(joints)
        for i, kin in enumerate(self.kinematics):
            idx = self.leg_joints[i]
            q = [joints[j].q for j in idx]
            qd = [joints[j].qd for j in idx]
            if targets is not None:
                leg = targets.legs[i]
                velocity, own = leg.velocity, ik_point(leg, self.robot)
                # standing (zero velocity): extrapolating gives the target's own point
                point = own if velocity == (0.0, 0.0, 0.0) else \
                    ik_point(extrapolate(leg, now - targets.t), self.robot)
                command, _ = leg_command(kin, self.gains, q, point, velocity,
                                         ik=targets.ik[i] if point == own else None)
            else:
                command = JointCommand(q_ref=(hold[idx[0]], hold[idx[1]], hold[idx[2]]))
            for j, tau in zip(idx, pd_torque(self.gains, command, q, qd), strict=True):
                out[j] = tau
        v, omega = (wheels.v, wheels.omega) if wheels is not None else (0.0, 0.0)
        for j, rate in zip(self.wheel_joints, wheel_rates(self.robot, v, omega), strict=True):
            out[j] = self.config.wheel_kp * (rate - joints[j].qd)
        return self.clamp(out, joints)

    def clamp(self, torques: list[float], joints: Sequence[Joint]) -> list[float]:
        """Clamp every torque to its joint's ``tau_max``; non-finite ones become zero."""
        for j, tau in enumerate(torques):
            limit = self.config.tau_max[joints[j].kind]
            if not math.isfinite(tau):
                self.counters.torques_nonfinite += 1
                tau = 0.0
            if abs(tau) > limit:
                self.counters.torques_clamped += 1
                tau = math.copysign(limit, tau)
            torques[j] = tau
        return torques
