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
are bounded by :mod:`chariot_model.motion_limits` (speed, workspace and reach); a rejected
message never refreshes the targets, so the target watchdog sees it as missing.  The wheel
command is bounded by the wheel speed limit (``robot.joint_speed_max``'s wheel entry): a
command that would turn a wheel faster is scaled down, direction kept, and counted
(``wheel_clamped``, :attr:`Intake.wheel_issue`); a non-finite one is rejected.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
import enum
import math

from chariot_hw.counters import Counters
from chariot_model.feet import FootTarget, ik_point
from chariot_model.geometry import RobotGeometry
from chariot_model.kinematics import IKResult, LegKinematics
from chariot_model.motion_limits import check_foot_target, MotionLimits, TargetStatus


class Verdict(enum.Enum):
    """What :meth:`Intake.offer_targets` did with a message."""

    ACCEPTED = 'accepted'
    CLAMPED = 'clamped'          # accepted after clamping to the workspace / reach
    REJECTED = 'rejected'        # not used, the target watchdog not refreshed


@dataclass(frozen=True)
class TargetSet:
    """
    Accepted foot targets of every leg (configuration order) and their arrival time.

    ``points`` are, per leg, the target's own point for the IK (its sphere centre,
    :func:`chariot_model.feet.ik_point`) and ``ik`` caches their inverse kinematics, computed
    once on arrival: the cycle steers to exactly that point while the target is not
    extrapolated (zero velocity, or age 0).  ``velocities`` are the legs' (vx, vy, vz),
    derived once here for the cycles that extrapolate them.
    """

    t: float
    legs: tuple[FootTarget, ...]
    ik: tuple[IKResult, ...]
    points: tuple[tuple[float, float, float], ...]
    velocities: tuple[tuple[float, float, float], ...] = field(init=False, repr=False,
                                                               compare=False)

    def __post_init__(self) -> None:
        """Derive :attr:`velocities` from the targets (frozen: set once, here)."""
        object.__setattr__(self, 'velocities',
                           tuple((leg.vx, leg.vy, leg.vz) for leg in self.legs))


@dataclass(frozen=True)
class WheelCommand:
    """The body velocity for the wheels and its arrival time."""

    t: float
    v: float
    omega: float


class Intake:
    """Validate inputs and keep the latest accepted ones (see the module docstring)."""

    def __init__(self, robot: RobotGeometry, kinematics: Sequence[LegKinematics],
                 clock: Callable[[], float], counters: Counters,
                 target_timeout: float, clamp_timeout: float) -> None:
        """Accept targets for the legs of ``robot``, stamped with ``clock()`` [s]."""
        self.robot = robot
        self.limits = MotionLimits.of(robot)
        self.target_timeout = target_timeout
        self.clamp_timeout = clamp_timeout
        self._clamped_since: float | None = None   # first of the messages clamped in a row
        self.issue = ''                  # cause of the last rejected or clamped target
        self.source_fault = ''           # a second gait source seen (until restart)
        self._sequence: tuple[int, float] | None = None   # last publication number, time
        self.kinematics = tuple(kinematics)
        self.clock = clock
        self.counters = counters
        self.targets: TargetSet | None = None
        self.wheels: WheelCommand | None = None
        self.wheel_issue = ''            # cause of the last rejected or clamped wheel command
        self._half_tread = 0.5 * robot.tread
        self._wheel_rate_max = robot.joint_speed_max[3]    # [rad/s] the wheel joints' limit
        self._legs = {kin.name: i for i, kin in enumerate(self.kinematics)}
        self._sorted_legs = sorted(self._legs)

    def offer_targets(self, names: Sequence[str],
                      positions: Sequence[tuple[float, float, float]],
                      velocities: Sequence[tuple[float, float, float]],
                      sequence: int | None = None) -> Verdict:
        """
        Validate the foot targets of a foot_targets message and keep them for the next cycle.

        Rejected (the targets not refreshed): not every leg exactly once, any NaN/Inf, a foot
        velocity over ``robot.foot_speed_max``, a target beyond
        ``robot.target_reject_distance`` of what the leg can reach
        (:func:`chariot_model.motion_limits.check_foot_target`), or a publication
        ``sequence`` number (rclpy message info) that does not increase within
        ``target_timeout`` of the last: a second gait source, also a fault
        (:attr:`source_fault`).  Clamped: nearer, outside the workspace or the reach
        (velocity dropped); messages clamped in a row for longer than ``clamp_timeout`` are
        rejected (a gait source that keeps a foot where the leg cannot follow: the targets
        go stale and the posture hold latches, naming the clamp).  :attr:`issue` names the
        cause of the last one not accepted.
        """
        now = self.clock()
        if sorted(names) != self._sorted_legs or len(positions) != len(names):
            return self._reject('not every leg exactly once')
        if sequence is not None:
            last, self._sequence = self._sequence, (sequence, now)
            if last is not None and sequence <= last[0] and \
                    now - last[1] <= self.target_timeout:
                self.counters.targets_second_source += 1
                cause = (f'second gait source on foot_targets (publication {sequence} after '
                         f'{last[0]})')
                self.source_fault = self.source_fault or cause
                return self._reject(cause)
        vels = list(velocities) + [(0.0, 0.0, 0.0)] * (len(names) - len(velocities))
        legs: list[FootTarget | None] = [None] * len(self._legs)
        iks: list[IKResult | None] = [None] * len(self._legs)
        points: list[tuple[float, float, float] | None] = [None] * len(self._legs)
        issues = []
        robot, limits, kinematics = self.robot, self.limits, self.kinematics
        for name, pos, vel in zip(names, positions, vels, strict=False):
            i = self._legs[name]
            check = check_foot_target(robot.legs[i], kinematics[i], pos, vel, limits,
                                      robot.foot_radius, robot.ground_z)
            if check.status is TargetStatus.REJECTED:
                if check.cause.startswith('foot speed'):
                    self.counters.targets_rejected_speed += 1
                elif 'reject beyond' in check.cause:
                    self.counters.targets_rejected_distance += 1
                return self._reject(f'{name}: {check.cause}')
            if check.status is TargetStatus.CLAMPED:
                issues.append(f'{name}: {check.cause}')
            target = FootTarget(*check.position, *check.velocity)
            legs[i] = target
            # the IK of the target's own point, once: the cycle reuses it while it stays put
            point = points[i] = ik_point(target, robot)
            iks[i] = check.ik or kinematics[i].inverse(*point)
        if issues:                    # clamped: for too long in a row, rejected (no refresh)
            since = self._clamped_since = (now if self._clamped_since is None
                                           else self._clamped_since)
            if now - since > self.clamp_timeout:
                self.counters.targets_rejected_distance += 1
                return self._reject(f'clamped for {now - since:.3f} s '
                                    f'(clamp_timeout {self.clamp_timeout} s): '
                                    + '; '.join(issues))
        self.targets = TargetSet(now, tuple(leg for leg in legs if leg is not None),
                                 tuple(ik for ik in iks if ik is not None),
                                 tuple(point for point in points if point is not None))
        if issues:
            self.issue = '; '.join(issues)
            self.counters.targets_clamped += 1
            return Verdict.CLAMPED
        self._clamped_since = None
        self.counters.targets_accepted += 1
        return Verdict.ACCEPTED

    def restart(self) -> None:
        """Forget the publication numbers and a second-source fault (activation, reset)."""
        self._sequence, self.source_fault = None, ''
        self._clamped_since = None

    def _reject(self, cause: str) -> Verdict:
        self.counters.targets_rejected += 1
        self.issue = f'rejected: {cause}'
        return Verdict.REJECTED

    def reject(self, cause: str) -> None:
        """Count a message rejected before it reached :meth:`offer_targets`."""
        self._reject(cause)

    def offer_wheels(self, v: float, omega: float) -> bool:
        """
        Keep the body velocity for the wheels for the next cycle; False if not finite.

        A command that would turn a wheel (``(|v| + |omega| b / 2) / r``) faster than its
        speed limit is scaled down to it, direction kept: no command makes a wheel move
        faster than the robot may.
        """
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.counters.wheel_rejected += 1
            self.wheel_issue = 'rejected: wheel command not finite (NaN or Inf)'
            return False
        r, limit = self.robot.wheel_radius, self._wheel_rate_max
        fastest = (abs(v) + abs(omega) * self._half_tread) / r
        if fastest > limit:
            scale = limit / fastest
            self.counters.wheel_clamped += 1
            self.wheel_issue = (f'clamped: v {v:.4g} m/s, omega {omega:.4g} rad/s would turn a '
                                f'wheel at {fastest:.4g} rad/s > robot.joint_speed_max '
                                f'{limit:g} rad/s; scaled by {scale:.4g}')
            v, omega = v * scale, omega * scale
        self.wheels = WheelCommand(self.clock(), float(v), float(omega))
        return True
