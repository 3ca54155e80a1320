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
Planar body pose integrated from the (restricted) body velocity.

Kept apart from the gait controller, as odometry is in ros2_controllers' diff_drive_controller.
"""

from __future__ import annotations

from dataclasses import dataclass
import math


def arc_delta(v: float, omega: float, dt: float) -> tuple[float, float, float]:
    """
    Displacement (dx [m], dy [m], dyaw [rad]) over ``dt`` in the starting body frame.

    Exact for a constant (v [m/s], omega [rad/s]): the body runs on an arc of radius v / omega.
    """
    dyaw = omega * dt
    if abs(dyaw) < 1e-9:
        half = 0.5 * dyaw
        return v * dt * math.cos(half), v * dt * math.sin(half), dyaw
    radius = v / omega
    return radius * math.sin(dyaw), radius * (1.0 - math.cos(dyaw)), dyaw


def integrate_pose(x: float, y: float, yaw: float, v: float, omega: float,
                   dt: float) -> tuple[float, float, float]:
    """
    Return :meth:`Pose2D.integrate` of the pose (x, y, yaw) as plain numbers.

    The form for a loop that keeps its pose in floats (the bridge's wheel odometry, every
    control cycle): no pose object built.
    """
    dx, dy, dyaw = arc_delta(v, omega, dt)
    c, s = math.cos(yaw), math.sin(yaw)
    return x + c * dx - s * dy, y + s * dx + c * dy, yaw + dyaw


@dataclass(frozen=True)
class Pose2D:
    """Body pose in the world: position [m] and yaw [rad]."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def integrate(self, v: float, omega: float, dt: float) -> Pose2D:
        """Pose after moving at (v [m/s], omega [rad/s]) for ``dt`` [s], exactly on the arc."""
        return Pose2D(*integrate_pose(self.x, self.y, self.yaw, v, omega, dt))

    def relative_to(self, start: Pose2D) -> Pose2D:
        """Return this pose in the frame of ``start`` (heading wrapped to [-pi, pi])."""
        c, s = math.cos(-start.yaw), math.sin(-start.yaw)
        dx, dy = self.x - start.x, self.y - start.y
        return Pose2D(c * dx - s * dy, s * dx + c * dy,
                      math.remainder(self.yaw - start.yaw, math.tau))


def quaternion_yaw(x: float, y: float, z: float, w: float) -> float:
    """Return the heading [rad] of an orientation quaternion (rotation about z first)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_tilt(x: float, y: float, z: float, w: float) -> float:
    """Return the angle [rad] between the rotated z axis and the vertical."""
    return math.acos(min(1.0, max(-1.0, 1.0 - 2.0 * (x * x + y * y))))
