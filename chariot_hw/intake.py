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
The bridge's inputs: foot targets and the wheel command, validated and handed to the cycle.

ROS callbacks (any thread) call :meth:`Intake.offer_targets` / :meth:`Intake.offer_wheels`;
an accepted input is stored as one immutable value that the next control cycle picks up, so
no lock is needed.  Targets follow the foot-target contract of :mod:`chariot_model.feet` and
are bounded there (workspace and reach); a rejected message never refreshes the targets, so
the target watchdog sees it as missing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import enum
import math

from chariot_hw.counters import Counters
from chariot_model.feet import bound_target, FootTarget, ik_point
from chariot_model.geometry import RobotGeometry
from chariot_model.kinematics import IKResult, LegKinematics


class Verdict(enum.Enum):
    """What :meth:`Intake.offer_targets` did with a message."""

    ACCEPTED = 'accepted'
    CLAMPED = 'clamped'          # accepted after clamping to the workspace / reach
    REJECTED = 'rejected'        # not used, the target watchdog not refreshed


@dataclass(frozen=True)
class TargetSet:
    """
    Accepted foot targets of every leg (configuration order) and their arrival time.

    ``ik`` caches, per leg, the inverse kinematics of the target's own point (its sphere
    centre, :func:`chariot_model.feet.ik_point`), computed once on arrival: the cycle steers
    to exactly that point while the target is not extrapolated (zero velocity, or age 0).
    """

    t: float
    legs: tuple[FootTarget, ...]
    ik: tuple[IKResult, ...]


@dataclass(frozen=True)
class WheelCommand:
    """The body velocity for the wheels and its arrival time."""

    t: float
    v: float
    omega: float


class Intake:
    """Validate inputs and keep the latest accepted ones (see the module docstring)."""

    def __init__(self, robot: RobotGeometry, kinematics: Sequence[LegKinematics],
                 clock: Callable[[], float], counters: Counters) -> None:
        """Accept targets for the legs of ``robot``, stamped with ``clock()`` [s]."""
        self.robot = robot
        self.kinematics = tuple(kinematics)
        self.clock = clock
        self.counters = counters
        self.targets: TargetSet | None = None
        self.wheels: WheelCommand | None = None
        self._legs = {kin.name: i for i, kin in enumerate(self.kinematics)}

    def offer_targets(self, names: Sequence[str],
                      positions: Sequence[tuple[float, float, float]],
                      velocities: Sequence[tuple[float, float, float]]) -> Verdict:
        """
        Validate the foot targets of a foot_targets message and keep them for the next cycle.

        Rejected: not every leg exactly once, or any NaN/Inf.  Clamped: outside the
        workspace or the reach of the leg (velocity dropped).
        """
        if sorted(names) != sorted(self._legs) or len(positions) != len(names):
            self.counters.targets_rejected += 1
            return Verdict.REJECTED
        vels = list(velocities) + [(0.0, 0.0, 0.0)] * (len(names) - len(velocities))
        values = [c for p in positions for c in p] + [c for v in vels for c in v]
        if not all(math.isfinite(c) for c in values):
            self.counters.targets_rejected += 1
            return Verdict.REJECTED
        legs: list[FootTarget | None] = [None] * len(self._legs)
        iks: list[IKResult | None] = [None] * len(self._legs)
        clamped = False
        for name, pos, vel in zip(names, positions, vels, strict=False):
            i = self._legs[name]
            bounded = bound_target(self.kinematics[i], self.robot.legs[i], self.robot,
                                   FootTarget(float(pos[0]), float(pos[1]), float(pos[2]),
                                              float(vel[0]), float(vel[1]), float(vel[2])))
            clamped = clamped or bounded.clamped
            legs[i] = bounded.target
            # unclamped: the reach check's IK is the cycle's own at the target's point
            iks[i] = (self.kinematics[i].inverse(*ik_point(bounded.target, self.robot))
                      if bounded.clamped else bounded.ik)
        self.targets = TargetSet(self.clock(), tuple(leg for leg in legs if leg is not None),
                                 tuple(ik for ik in iks if ik is not None))
        if clamped:
            self.counters.targets_clamped += 1
            return Verdict.CLAMPED
        self.counters.targets_accepted += 1
        return Verdict.ACCEPTED

    def reject(self) -> None:
        """Count a message rejected before it reached :meth:`offer_targets` (no point)."""
        self.counters.targets_rejected += 1

    def offer_wheels(self, v: float, omega: float) -> bool:
        """Keep the body velocity for the wheels for the next cycle; False if not finite."""
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.counters.wheel_rejected += 1
            return False
        self.wheels = WheelCommand(self.clock(), float(v), float(omega))
        return True
