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
Joint control of the legs: PD plus feed-forward joint torques (ROS-free).

The same law runs in the simulation (:mod:`chariot_sim.physics`, PyBullet torque control, every
1 ms) and in the hardware bridge (:mod:`chariot_hw.controller`, every 5 ms on feedback one
cycle old)::

    tau = clip(kp * (q_ref - q) + kd * (qd_ref - qd) + tau_ff, -tau_max, tau_max)

``qd_ref`` is the optional velocity feed-forward: the foot target's velocity mapped through
the leg Jacobian (:meth:`chariot_model.kinematics.LegKinematics.joint_velocities`).
Gains and limits are per joint kind (yaw, hip, knee) in :class:`JointGains`: the sim has its
own for its 1 kHz loop (``sim.kp`` / ``kd``), the bridge its own for 5 ms (``hw_bridge.kp`` /
``kd``; the sim's would whip the legs there, docs/hardware.md, "Gains for the 5 ms cycle");
the torque limits are the robot's (``robot.joint_torque_max``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
import math
from typing import NamedTuple

import numpy as np

from chariot_model.kinematics import IKResult, LegKinematics


@dataclass(frozen=True)
class JointGains:
    """PD gains and torque limits of the three joints of a leg (yaw, hip, knee)."""

    kp: tuple[float, float, float]          # [N m / rad]
    kd: tuple[float, float, float]          # [N m s / rad]
    tau_max: tuple[float, float, float]     # [N m]
    velocity_feedforward: bool = True   # map the foot velocity through the Jacobian

    def __post_init__(self) -> None:
        """Validate: three finite, non-negative gains and positive limits per joint."""
        for key in ('kp', 'kd', 'tau_max'):
            values = getattr(self, key)
            if len(values) != 3 or not all(math.isfinite(v) and v >= 0.0 for v in values):
                raise ValueError(f'{key} must be three finite values >= 0, got {values!r}')
        if not all(v > 0.0 for v in self.tau_max):
            raise ValueError(f'tau_max must be > 0, got {self.tau_max!r}')


class JointCommand(NamedTuple):
    """
    What a leg's joints should do: reference angles and rates, torque feed-forward.

    An immutable named tuple rather than a dataclass (as :class:`IKResult`): the control loops
    build one per leg and cycle, and a tuple is several times cheaper to make.
    """

    q_ref: tuple[float, float, float]                 # [rad]
    qd_ref: tuple[float, float, float] = (0.0, 0.0, 0.0)   # [rad/s]
    tau_ff: tuple[float, float, float] = (0.0, 0.0, 0.0)   # [N m]


def pd_torque(gains: JointGains, command: JointCommand, q: Sequence[float],
              qd: Sequence[float]) -> tuple[float, float, float]:
    """Joint torques [N m] of the PD + feed-forward law, clipped to ``tau_max``."""
    kp, kd, limit = gains.kp, gains.kd, gains.tau_max
    q_ref, qd_ref, tau_ff = command.q_ref, command.qd_ref, command.tau_ff
    t0 = kp[0] * (q_ref[0] - q[0]) + kd[0] * (qd_ref[0] - qd[0]) + tau_ff[0]
    t1 = kp[1] * (q_ref[1] - q[1]) + kd[1] * (qd_ref[1] - qd[1]) + tau_ff[1]
    t2 = kp[2] * (q_ref[2] - q[2]) + kd[2] * (qd_ref[2] - qd[2]) + tau_ff[2]
    if -limit[0] <= t0 <= limit[0] and -limit[1] <= t1 <= limit[1] and \
            -limit[2] <= t2 <= limit[2]:
        return (t0, t1, t2)            # within the limits: what _clip returns, without calls
    return (_clip(t0, limit[0]), _clip(t1, limit[1]), _clip(t2, limit[2]))


def pd_joints(out: list[float], kp: Sequence[float], kd: Sequence[float],
              tau_max: Sequence[float], q_ref: Sequence[float], qd_ref: Sequence[float],
              q: Sequence[float], qd: Sequence[float], joints: Iterable[int]) -> None:
    """
    :func:`pd_torque` without feed-forward, in place, for the entries ``joints`` of flat lists.

    The control loops' form (every leg joint of the bridge in one pass, no
    :class:`JointCommand` built): ``out[j]`` becomes the clipped PD torque of joint ``j``
    from its gains ``kp[j]``, ``kd[j]`` and limit ``tau_max[j]``; the other entries are not
    read or written.  The same floats as :func:`pd_torque` with a zero ``tau_ff`` (its
    ``+ 0.0`` kept: it turns a -0.0 sum into 0.0).
    """
    for j in joints:
        t = kp[j] * (q_ref[j] - q[j]) + kd[j] * (qd_ref[j] - qd[j]) + 0.0
        limit = tau_max[j]
        out[j] = t if -limit <= t <= limit else _clip(t, limit)


def _clip(tau: float, limit: float) -> float:
    """Clip a torque to +-``limit``; a non-finite one becomes zero."""
    if -limit <= tau <= limit:          # the common case first (False for NaN)
        return tau
    if not math.isfinite(tau):
        return 0.0
    return limit if tau > limit else -limit


def leg_reference(kin: LegKinematics, gains: JointGains, q: Sequence[float],
                  target: tuple[float, float, float],
                  velocity: tuple[float, float, float] = (0.0, 0.0, 0.0),
                  ik: IKResult | None = None) -> tuple[IKResult, tuple[float, float, float]]:
    """
    Return the IK of a foot target and the joint rates of its velocity (:func:`leg_command`).

    The control loops' form of :func:`leg_command`: no :class:`JointCommand` built; the angles
    are ``ik.q`` and whether the target was reachable ``ik.reachable``.
    """
    if ik is None:
        ik = kin.inverse(*target)
    if gains.velocity_feedforward and ik.reachable and velocity != (0.0, 0.0, 0.0):
        return ik, kin.joint_velocities(q, velocity)
    return ik, (0.0, 0.0, 0.0)


def leg_command(kin: LegKinematics, gains: JointGains, q: Sequence[float],
                target: tuple[float, float, float],
                velocity: tuple[float, float, float] = (0.0, 0.0, 0.0),
                tau_ff: tuple[float, float, float] = (0.0, 0.0, 0.0),
                ik: IKResult | None = None) -> tuple[JointCommand, bool]:
    """
    Joint command for a foot target and its velocity; also whether the target was reachable.

    The IK clamps unreachable targets (:meth:`LegKinematics.inverse`); ``ik``, when given, is
    the IK of exactly ``target`` computed before (a cache: not computed again).  The rates come
    from the Jacobian at the measured pose ``q`` when ``gains.velocity_feedforward`` is set and
    the velocity is not zero (zero rates then, without the Jacobian).
    """
    ik, qd_ref = leg_reference(kin, gains, q, target, velocity, ik)
    return JointCommand(q_ref=ik.q, qd_ref=qd_ref, tau_ff=tau_ff), ik.reachable


def gravity_feedforward(kin: LegKinematics, q: Sequence[float],
                        foot_force: tuple[float, float, float]) -> tuple[float, float, float]:
    """Joint torques [N m] that make the foot push with ``foot_force`` [N] (J^T F)."""
    tau = kin.jacobian(q).T @ np.asarray(foot_force, dtype=float)
    if not np.all(np.isfinite(tau)):
        return (0.0, 0.0, 0.0)
    return (float(tau[0]), float(tau[1]), float(tau[2]))
