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
The two driven wheels: wheel rates for a body velocity, and wheel odometry.

The body is non-holonomic (READING.md): a command is (v, omega).  Each wheel of radius
``wheel_diameter / 2`` sits ``tread / 2`` to its side of the axle midpoint, so
``rate_left = (v - omega tread / 2) / r`` and ``rate_right = (v + omega tread / 2) / r``.
Wheel odometry integrates the wheel angles back into a pose by the same exact arc as the gait
(:func:`chariot_model.odometry.arc_delta`).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from chariot_model.geometry import RobotGeometry
from chariot_model.odometry import integrate_pose

WHEEL_NAMES = ('wheel_left', 'wheel_right')


def wheel_rates(robot: RobotGeometry, v: float, omega: float) -> tuple[float, float]:
    """Return the (left, right) wheel rates [rad/s] for the body velocity (v, omega)."""
    half = 0.5 * robot.tread
    radius = robot.wheel_radius
    return (v - omega * half) / radius, (v + omega * half) / radius


@dataclass(frozen=True)
class WheelOdometryState:
    """Wheel odometry: pose in odom, twist in base_link."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    v: float = 0.0
    omega: float = 0.0
    known: bool = True           # False: the encoders are lost (:meth:`WheelOdometry.lose`)


class WheelOdometry:
    """Integrate wheel angles [rad] into a planar pose (exact arcs between two readings)."""

    def __init__(self, robot: RobotGeometry) -> None:
        """Start at the origin of odom, before any reading."""
        self.robot = robot
        self.state = WheelOdometryState()
        self._pose = (0.0, 0.0, 0.0)     # x, y, yaw (unwrapped) of odom
        self._angles: tuple[float, float] | None = None

    def lose(self) -> WheelOdometryState:
        """
        Take the wheel encoders as lost (their board silent or its counts untrusted).

        The pose stays where the last reading put it; the twist is not measured any more, so
        it reads zero with ``known`` False (the bridge's odom then carries
        :data:`chariot_model.frames.UNKNOWN_VARIANCE`), not the last rates held on: after a
        lost wheel board at 1.5 m/s the kickstand's hold went on reporting +1.5 m/s while the
        robot stood on its legs.  The next reading starts the integration anew (the counts
        may have moved or been re-homed meanwhile).
        """
        state = self.state
        if state.known:
            self.state = WheelOdometryState(state.x, state.y, state.yaw, 0.0, 0.0, known=False)
        self._angles = None
        return self.state

    def update(self, left: float, right: float, left_rate: float,
               right_rate: float) -> WheelOdometryState:
        """Take new wheel angles and rates [rad, rad/s]; return the odometry."""
        radius, tread = self.robot.wheel_radius, self.robot.tread
        prev, self._angles = self._angles, (left, right)
        x, y, yaw = self._pose
        if prev is not None:
            d_left = (left - prev[0]) * radius
            d_right = (right - prev[1]) * radius
            # ds and dyaw over the interval, as (v, omega) over a unit time: the exact arc
            x, y, yaw = self._pose = integrate_pose(x, y, yaw, 0.5 * (d_left + d_right),
                                                    (d_right - d_left) / tread, 1.0)
        self.state = WheelOdometryState(x, y, math.atan2(math.sin(yaw), math.cos(yaw)),
                                        0.5 * (left_rate + right_rate) * radius,
                                        (right_rate - left_rate) * radius / tread)
        return self.state
