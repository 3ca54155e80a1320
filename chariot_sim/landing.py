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
Landing on contact: how a placing or supporting foot finds the ground the target misses.

While a leg's target is grounded (placing or supporting, :func:`chariot_model.feet.grounded`)
and its foot has not touched the ground, the foot is lowered below the target at
``landing_speed`` (at most ``landing_max_depth``) until contact; at contact the foot holds
that height (``landing_preload`` lower, to keep it pressed) until the target lifts again.
This is how the sim walks on rough ground with targets planned for flat ground.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from chariot_model.feet import extrapolate, FootTarget
from chariot_sim.params import SimParams

Vec3 = tuple[float, float, float]


@dataclass
class LandingSearch:
    """One leg's search for the ground, from its last lift-off."""

    depth: float = 0.0               # [m] lowered below the target while searching
    hold_z: float | None = None      # [m] base_link z held since touchdown

    def restart(self) -> None:
        """Forget the touchdown (the leg lifts)."""
        self.depth, self.hold_z = 0.0, None

    def goal(self, target: FootTarget, grounded: bool, age: float, touching: bool,
             foot_z: Callable[[], float], params: SimParams) -> tuple[Vec3, Vec3]:
        """
        Return the contact point [m] to command now, and its velocity [m/s].

        ``age`` [s] since the target was set; ``foot_z()`` the measured contact-point height,
        read only at touchdown.
        """
        now = extrapolate(target, age)
        x, y, z = now.x, now.y, now.z
        vel = (target.vx, target.vy, target.vz)
        if grounded:
            if self.hold_z is None and touching:
                self.hold_z = min(z, foot_z()) - params.landing_preload
            if self.hold_z is not None:
                z = self.hold_z
                vel = (target.vx, target.vy, 0.0)
            elif age > 0.0 and z <= target.z + 1e-9 and target.vz >= 0.0:
                self.depth = min(self.depth + params.landing_speed * params.physics_dt,
                                 params.landing_max_depth)
                z -= self.depth
                vel = (target.vx, target.vy, -params.landing_speed)
        return (x, y, z), vel
