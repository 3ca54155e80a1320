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
What the bridge does in the latched safe state, per fault and per board (ROS-free).

Three safe states (the table fault -> safe state is in docs/hardware.md):

- :attr:`SafeKind.HOLD` when the sensors are fine (foot targets stale, a second gait source,
  board watchdog or driver bits): the legs hold the joint angles measured at the latch with
  the ``hold_kp`` / ``hold_kd`` gains, the wheels are braked (velocity loop to zero); after
  ``hold_time`` the feet that are off the ground are lowered at ``lowering_speed`` to the
  rest pose, every foot on the ground below where it was held (the supporting feet do not
  move, so the body stays level on its wheels and feet).
- :attr:`SafeKind.DAMP` when the position feedback cannot be trusted (encoder jump, missing
  feedback, encoder fault bit, bus-off, error frames, failed sends): pure damping
  ``-damping * qd``, no position held.  A HOLD escalates to DAMP when such a fault follows.
- :attr:`SafeKind.ISOLATE` when the faults are confined to boards (no feedback, frozen
  feedback, an encoder jump or fault bit, driver or watchdog bits, feedback dropped or
  malformed beyond ``drop_limit``): the faulty boards are isolated (:attr:`BoardAction.OFF`,
  zero torque with the drivers disabled, when their feedback is untrusted;
  :attr:`BoardAction.DAMP` when it is still trusted), the healthy legs hold as in HOLD and
  the wheels are braked (the four legs hold when the wheel board is the faulty one).  When
  the healthy boards cannot carry the body (:func:`supported`: the wheels with at least one
  front and one hind leg, or the four legs) it is DAMP instead; a bus-wide fault (bus-off,
  error frames, failed sends) is DAMP as before.

The safe state is data per board (:func:`board_actions`: a :class:`BoardAction` per board),
which the control law applies joint by joint; another safe state (say, legs brought down to
catch a body balancing on its wheels) is another assignment of actions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import enum
import math

from chariot_hw.config import HwConfig
from chariot_model.joint_control import JointCommand, JointGains, pd_torque
from chariot_model.kinematics import LegKinematics

Vec3 = tuple[float, float, float]


class SafeKind(enum.Enum):
    """Which safe state a fault leads to (in the order of escalation)."""

    HOLD = 'hold posture, then lower'
    DAMP = 'damping'
    ISOLATE = 'boards isolated, the rest hold'


# How far each kind has escalated: a latched safe state only moves up this order.
RANK = {SafeKind.HOLD: 0, SafeKind.ISOLATE: 1, SafeKind.DAMP: 2}


class BoardAction(enum.Enum):
    """What one board's joints do in the safe state."""

    HOLD = 'hold'            # legs: posture hold, then lowering; wheels: braked
    DAMP = 'damp'            # -damping * qd, drivers enabled
    OFF = 'off'              # zero torque, drivers disabled


@dataclass(frozen=True)
class Fault:
    """
    One latched cause and whether the position feedback is still trusted with it.

    ``board`` is the index of the board it is confined to (-1: the robot or the bus).
    """

    reason: str
    trusted: bool
    board: int = -1


def kind_of(faults: Sequence[Fault]) -> SafeKind:
    """DAMP if any fault makes the feedback untrusted, else HOLD (whole-robot kinds)."""
    return SafeKind.HOLD if all(f.trusted for f in faults) else SafeKind.DAMP


def supported(isolated: Sequence[int], roles: Sequence[str]) -> bool:
    """
    Tell whether the boards not ``isolated`` can carry the body (paper Sec. 2.1).

    ``roles[b]`` is ``front``, ``hind`` (a leg's board) or ``wheels``: the wheels with at least
    one front and one hind leg keep the margin; without the wheels, all four legs.
    """
    healthy = [role for b, role in enumerate(roles) if b not in isolated]
    if 'wheels' in healthy:
        return 'front' in healthy and 'hind' in healthy
    return len(healthy) == len(roles) - 1 and 'wheels' in roles


def board_actions(kind: SafeKind, isolated: Mapping[int, bool],
                  boards: int) -> tuple[BoardAction, ...]:
    """
    Return the action of every board in the safe state ``kind``.

    ``isolated`` maps the isolated boards to whether their feedback is still trusted (DAMP)
    or not (OFF); the others HOLD, or all DAMP in :attr:`SafeKind.DAMP` (a lost board gets
    zero torque there too, by its liveness).
    """
    if kind is SafeKind.DAMP:
        return (BoardAction.DAMP,) * boards
    actions = []
    for b in range(boards):
        trusted = isolated.get(b)
        actions.append(BoardAction.HOLD if trusted is None else
                       BoardAction.DAMP if trusted else BoardAction.OFF)
    return tuple(actions)


@dataclass(frozen=True)
class LegHold:
    """The held posture of one leg and its rest pose."""

    q: Vec3                  # [rad] measured at the latch
    start: Vec3              # [m] foot point of ``q`` (IK frame: the foot sphere's centre)
    rest: Vec3               # [m] foot point of the rest pose (on the ground below ``start``)


@dataclass(frozen=True)
class HoldPlan:
    """Posture hold then lowering, from the latch time ``t0``."""

    t0: float
    legs: tuple[LegHold, ...]

    @classmethod
    def at(cls, t0: float, kinematics: Sequence[LegKinematics],
           postures: Sequence[Vec3], ground_z: float) -> HoldPlan:
        """Plan from the measured leg ``postures``; the rest foot points are at ``ground_z``."""
        legs = []
        for kin, q in zip(kinematics, postures, strict=True):
            start = kin.forward(q)
            rest = (start[0], start[1], ground_z) if start[2] > ground_z else start
            legs.append(LegHold(q=q, start=start, rest=rest))
        return cls(t0=t0, legs=tuple(legs))

    def reference(self, leg: int, kin: LegKinematics, now: float, hold_time: float,
                  lowering_speed: float) -> Vec3:
        """Joint reference [rad] of leg ``leg`` at ``now``: held, then lowering to rest."""
        hold = self.legs[leg]
        travel = _distance(hold.start, hold.rest)
        lowering = now - self.t0 - hold_time
        if lowering <= 0.0 or travel < 1e-6:
            return hold.q
        s = min(1.0, lowering_speed * lowering / travel)
        point = tuple(a + s * (b - a) for a, b in zip(hold.start, hold.rest, strict=True))
        return kin.inverse(point[0], point[1], point[2]).q


def _distance(a: Sequence[float], b: Sequence[float]) -> float:
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b, strict=True)))


def hold_gains(config: HwConfig) -> JointGains:
    """PD gains of the posture hold (no velocity feed-forward)."""
    return JointGains(kp=(config.hold_kp[0], config.hold_kp[1], config.hold_kp[2]),
                      kd=(config.hold_kd[0], config.hold_kd[1], config.hold_kd[2]),
                      tau_max=(config.tau_max[0], config.tau_max[1], config.tau_max[2]),
                      velocity_feedforward=False)


def hold_torques(gains: JointGains, reference: Vec3, q: Sequence[float],
                 qd: Sequence[float]) -> Vec3:
    """Torques [N m] holding one leg at ``reference`` (PD, zero reference rate)."""
    return pd_torque(gains, JointCommand(q_ref=reference), q, qd)


def brake_torque(config: HwConfig, qd: float) -> float:
    """Wheel torque [N m] of the brake: the velocity loop towards standstill."""
    return -config.wheel_kp * qd


def damping_torque(config: HwConfig, kind: int, qd: float) -> float:
    """Torque [N m] of the damping safe state for a joint of kind ``kind``."""
    return -config.damping[kind] * qd
