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
feed-forward law of :mod:`chariot_model.joint_control`; the joint references are speed- and
acceleration-limited from the measured pose (:func:`chariot_model.motion_limits.track`), so a
leg never moves faster than ``robot.joint_speed_max``, also right after an activation or a
reset; without targets they hold the pose measured then.  The wheels follow the body velocity
through a velocity loop (:func:`chariot_model.wheels.wheel_rates`).  Safe: the latched safe
state of :mod:`chariot_hw.safe_state`, an action per leg and for the wheels (posture hold and
lowering, wheels braked; damping; off).  After a mode change the torques cross-fade from
those sent at the change over ``torque_ramp_time``, except those of isolated boards (applied
at once).  Never NaN: a non-finite torque is counted and zeroed.
"""

from __future__ import annotations

from collections.abc import Sequence
import math

from chariot_hw import safe_state
from chariot_hw.config import HwConfig
from chariot_hw.counters import Counters
from chariot_hw.intake import TargetSet, WheelCommand
from chariot_hw.joints import Joint
from chariot_hw.safe_state import BoardAction, HoldPlan
from chariot_model.feet import ik_point_at
from chariot_model.geometry import RobotGeometry
from chariot_model.joint_control import JointGains, pd_joints
from chariot_model.kinematics import IKResult, LegKinematics
from chariot_model.motion_limits import (clamp_rates, govern_joints, MotionLimits,
                                         SpeedGovernor, track_joints)
from chariot_model.wheels import wheel_rates

_ZERO = (0.0, 0.0, 0.0)


def wheel_loop_torques(config: HwConfig, robot: RobotGeometry, v: float, omega: float,
                       qd: tuple[float, float]) -> tuple[float, float]:
    """
    Return the wheels' velocity loop [N m] (left, right) towards the body velocity (v, omega).

    ``wheel_kp`` times each wheel's rate error (:func:`chariot_model.wheels.wheel_rates`
    against the measured ``qd``): the active cycle's wheels and the kickstand's roll-out
    (:attr:`chariot_hw.wheel_cycle.BridgeWheel.torques`).
    """
    kp = config.wheel_kp
    left, right = wheel_rates(robot, v, omega)
    return kp * (left - qd[0]), kp * (right - qd[1])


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
        self.hold_gains = safe_state.hold_gains(config)
        self.limits = MotionLimits.of(robot)
        self.leg_joints = [tuple(idx) for idx in leg_joints]
        self.wheel_joints = tuple(wheel_joints)
        count = sum(len(idx) for idx in leg_joints) + len(wheel_joints)
        # what the cycle runs over, flat per joint index (the wheels' entries unused)
        self._legs = [(kin, idx[0], idx[1], idx[2])
                      for kin, idx in zip(self.kinematics, self.leg_joints, strict=True)]
        self._leg_order = [j for idx in self.leg_joints for j in idx]
        self._speed, self._accel = [0.0] * count, [0.0] * count
        for idx in self.leg_joints:
            for k, j in enumerate(idx):
                self._speed[j] = self.limits.joint_speed[k]
                self._accel[j] = self.limits.joint_accel[k]
        self._goal, self._goal_rate = [0.0] * count, [0.0] * count    # scratch, per cycle
        # the PD gains and torque limits of the legs, flat per joint index (joint_control)
        self._kp, self._kd, self._tau_legs = [0.0] * count, [0.0] * count, [0.0] * count
        for idx in self.leg_joints:
            for k, j in enumerate(idx):
                self._kp[j], self._kd[j] = self.gains.kp[k], self.gains.kd[k]
                self._tau_legs[j] = self.gains.tau_max[k]
        # the joint-space gains of wheel mode's legs (joint_space), flat per joint index
        self._tuck_kp, self._tuck_kd = [0.0] * count, [0.0] * count
        for idx in self.leg_joints:
            for k, j in enumerate(idx):
                self._tuck_kp[j], self._tuck_kd[j] = config.tuck_kp[k], config.tuck_kd[k]
        self._qd: list[float] | None = None         # this cycle's measured speeds (active)
        # the last extrapolated IK point of each leg and its IK (the same point: no new IK)
        self._last_ik: list[tuple[tuple[float, float, float], IKResult] | None] = \
            [None] * len(self._legs)
        self.ref: list[float] | None = None        # speed/accel-limited joint references
        self.ref_rate = [0.0] * count               # their rates [rad/s]
        self.last = [0.0] * count                   # the torques of the last cycle
        self._fade_from = list(self.last)           # the cross-fade's start
        self._fade_t = -math.inf                    # and its time
        self._tau_limits: list[float] = []          # tau_max per joint (on the first clamp)
        self.governor = SpeedGovernor(onset=config.speed_governor_onset,
                                      gain=config.speed_governor_gain,
                                      lookahead=config.speed_governor_lookahead)
        self._qd_before = [0.0] * count             # measured speeds of the last cycle
        self._governed_speeds: list[float] = []     # governor limits per joint (first use)
        self._recovery_governed: list[float] = []   # and during the blend
        self._govern = False                        # this cycle's torques: governed
        self._governed: list[int] = self._leg_order  # the joints governed this cycle
        self._unfaded: list[int] = []               # joints of isolated boards: no fade
        # the legs in joint space the cycle before (wheel mode): their torques, the same law's
        # on, are not faded (a fade there lets the references run away from the joints)
        self._joint_space_before = False
        self._steady: list[int] = []                # the leg joints of such a cycle
        # joint_space's last acceleration bound and the per-joint bounds it gives
        self._bounded: tuple[float | None, list[float]] = (None, self._accel)
        self._recovering = False                    # blending after activate / reset
        # the joint speed limits of that blend, per kind and flat per joint index
        self._recovery_speeds = self.recovery_speeds()
        self._recovery_speed = [config.recovery_speed * v for v in self._speed]

    def restart(self, now: float) -> None:
        """Blend from the measured pose (next known cycle), fading from the torques now."""
        self.ref = None
        self._recovering = True
        self.fade(now)

    def fade(self, now: float) -> None:
        """Cross-fade from the torques of the last cycle, from ``now`` on."""
        self._fade_t = now
        self._fade_from = list(self.last)

    def no_fade(self) -> None:
        """Apply the next torques at once (damping is dissipative: no fade into it)."""
        self._fade_t = -math.inf

    def isolate(self, joints: Sequence[int]) -> None:
        """Apply the torques of ``joints`` (isolated boards') at once, never cross-faded."""
        self._unfaded = list(joints)

    def stop(self) -> None:
        """Note that the drivers are off: nothing applied (the next fade starts from zero)."""
        self.last = [0.0] * len(self.last)

    def safe(self, joints: Sequence[Joint], legs: Sequence[BoardAction], wheels: BoardAction,
             plan: HoldPlan | None, now: float) -> list[float]:
        """
        Torques of the latched safe state: per leg (``legs``) and for the wheels its action.

        HOLD: the leg holds its posture of ``plan`` (and lowers), the wheels are braked; DAMP
        (or HOLD without a plan): damping; OFF: zero.  The held legs are governed.
        """
        self._joint_space_before, self._steady = False, []
        cfg = self.config
        out = [0.0] * len(joints)
        governed: list[int] = []
        for i, kin in enumerate(self.kinematics):
            idx = self.leg_joints[i]
            action = legs[i]
            if action is BoardAction.HOLD and plan is not None:
                ref = plan.reference(i, kin, now, cfg.hold_time, cfg.lowering_speed)
                taus = safe_state.hold_torques(self.hold_gains, ref, [joints[j].q for j in idx],
                                               [joints[j].qd for j in idx])
                for j, tau in zip(idx, taus, strict=True):
                    out[j] = tau
                    governed.append(j)
            elif action is not BoardAction.OFF:
                for j in idx:
                    out[j] = safe_state.damping_torque(cfg, joints[j].kind, joints[j].qd)
        for j in self.wheel_joints:
            if wheels is BoardAction.HOLD and plan is not None:
                out[j] = safe_state.brake_torque(cfg, joints[j].qd)
            elif wheels is not BoardAction.OFF:
                out[j] = safe_state.damping_torque(cfg, joints[j].kind, joints[j].qd)
        self._govern = bool(governed)
        self._governed = governed
        return out

    def active(self, joints: Sequence[Joint], targets: TargetSet | None,
               wheels: WheelCommand | None, now: float) -> list[float]:
        """Follow ``targets`` (None: hold the pose at the activation) and the wheel command."""
        n = len(joints)
        out = [0.0] * n
        self._joint_space_before, self._steady = False, []
        self._govern = True
        self._governed = self._leg_order
        q = [joint.q for joint in joints]
        qd = self._qd = [joint.qd for joint in joints]     # governed() reads them too
        if self.ref is None:               # blend from the measured pose, at rest
            self.ref = list(q)
            self.ref_rate = [0.0] * n
        ref, ref_rate = self.ref, self.ref_rate
        goal, goal_rate = self._goal, self._goal_rate
        legs = self._leg_order
        recovering = self._recovering
        if targets is None:                # hold: the references are their own goals
            for j in legs:
                goal[j] = ref[j]
                goal_rate[j] = 0.0
        else:
            self._goals(targets, q, now,
                        self._recovery_speeds if recovering else self.limits.joint_speed)
        if track_joints(ref, ref_rate, goal, goal_rate,
                        self._recovery_speed if recovering else self._speed, self._accel,
                        self.config.control_period, legs):
            self.counters.joint_slew_limited += 1
        elif targets is not None:
            self._recovering = False        # on target: the blend is over
        pd_joints(out, self._kp, self._kd, self._tau_legs, ref, ref_rate, q, qd, legs)
        v, omega = (wheels.v, wheels.omega) if wheels is not None else (0.0, 0.0)
        left, right = self.wheel_joints
        out[left], out[right] = wheel_loop_torques(self.config, self.robot, v, omega,
                                                   (qd[left], qd[right]))
        return out

    def joint_space(self, joints: Sequence[Joint], goals: Sequence[Sequence[float]],
                    speed: float, wheel_torques: tuple[float, float] | None,
                    legs: Sequence[BoardAction] = (),
                    wheels: BoardAction = BoardAction.HOLD,
                    accel: float | None = None) -> list[float]:
        """
        Move every leg's joints to ``goals`` (per leg: yaw, hip, knee) at ``speed`` [rad/s].

        Wheel mode's legs (:mod:`chariot_hw.wheel_cycle`): the references move from where
        they are towards the goals within ``speed`` and the joint limits
        (:func:`chariot_model.motion_limits.track_joints`: never faster than
        ``robot.joint_speed_max``), a PD with ``tuck_kp`` / ``tuck_kd`` turns them into
        torques; the
        wheels take ``wheel_torques`` (the balance law's) or, None, brake to rest (their
        velocity loop at zero).  ``legs`` (per leg, empty: all HOLD) and ``wheels`` are the
        safe state's actions: a leg or the wheels DAMP are damped, OFF get zero; ``accel``
        [rad/s^2] bounds the references' acceleration below ``robot.joint_accel_max`` (None:
        that alone).  From the second joint-space cycle on the legs' torques are not
        cross-faded (:meth:`finish`):
        they are this law's already, and a latched safe state's fade (the kickstand with the
        wheel board lost) made the PD's error wind up behind the moving references and
        whip the knees beyond ``robot.joint_speed_max`` (123 % measured).
        """
        self._steady = self._leg_order if self._joint_space_before else []
        self._joint_space_before = True
        n = len(joints)
        out = [0.0] * n
        q = [joint.q for joint in joints]
        qd = self._qd = [joint.qd for joint in joints]
        if self.ref is None:
            self.ref = list(q)
            self.ref_rate = [0.0] * n
        goal, goal_rate, limit = self._goal, self._goal_rate, self._speed
        speeds = [0.0] * n
        for i, idx in enumerate(self.leg_joints):
            for k, j in enumerate(idx):
                goal[j] = goals[i][k]
                goal_rate[j] = 0.0
                speeds[j] = speed if speed < limit[j] else limit[j]
        if accel is not None and accel != self._bounded[0]:    # (a new bound: rarely)
            self._bounded = (accel, [min(a, accel) for a in self._accel])
        track_joints(self.ref, self.ref_rate, goal, goal_rate, speeds,
                     self._accel if accel is None else self._bounded[1],
                     self.config.control_period, self._leg_order)
        pd_joints(out, self._tuck_kp, self._tuck_kd, self._tau_legs, self.ref, self.ref_rate, q,
                  qd, self._leg_order)
        cfg = self.config
        governed: list[int] = []
        for i, idx in enumerate(self.leg_joints):
            action = legs[i] if legs else BoardAction.HOLD
            for j in idx:
                if action is BoardAction.HOLD:
                    governed.append(j)
                else:
                    out[j] = 0.0 if action is BoardAction.OFF else \
                        safe_state.damping_torque(cfg, joints[j].kind, qd[j])
        for k, j in enumerate(self.wheel_joints):
            if wheels is BoardAction.OFF:
                out[j] = 0.0
            elif wheels is BoardAction.DAMP:
                out[j] = safe_state.damping_torque(cfg, joints[j].kind, qd[j])
            elif wheel_torques is not None:
                out[j] = wheel_torques[k]
            else:
                out[j] = safe_state.brake_torque(cfg, qd[j])
        self._govern = bool(governed)
        self._governed = governed
        return out

    def _goals(self, targets: TargetSet, q: Sequence[float], now: float,
               speeds: tuple[float, float, float]) -> None:
        """
        Set the joint goals and their rates of every leg from its target, at time ``now``.

        Per leg: the IK of the target's point (advanced by its velocity since it arrived,
        :func:`chariot_model.feet.ik_point_at`) and the joint rates of its velocity at the
        measured pose ``q`` (:func:`chariot_model.joint_control.leg_reference`'s rule),
        clamped to ``speeds``.
        """
        goal, goal_rate = self._goal, self._goal_rate
        sa, sb, sc = speeds
        age, robot = now - targets.t, self.robot
        feedforward = self.gains.velocity_feedforward
        velocities, points, ik_at = targets.velocities, targets.points, self._ik_at
        for i, (kin, a, b, c) in enumerate(self._legs):
            velocity = velocities[i]
            if velocity == _ZERO:          # standing: extrapolating gives the own point
                ik = ik_at(i, kin, points[i], targets)
                ra = rb = rc = 0.0
            else:
                ik = ik_at(i, kin, ik_point_at(targets.legs[i], age, robot), targets)
                if feedforward and ik.reachable:
                    ra, rb, rc = rates = kin.joint_velocities((q[a], q[b], q[c]), velocity)
                    if not (-sa <= ra <= sa and -sb <= rb <= sb and -sc <= rc <= sc):
                        ra, rb, rc = clamp_rates(rates, speeds)    # (it keeps rates within)
                else:
                    ra = rb = rc = 0.0
            goal[a], goal[b], goal[c] = ik.q
            goal_rate[a], goal_rate[b], goal_rate[c] = ra, rb, rc

    def _ik_at(self, leg: int, kin: LegKinematics, point: tuple[float, float, float],
               targets: TargetSet) -> IKResult:
        """
        Return the IK of ``point`` for ``leg``: cached when it is the target's own point.

        The IK computed on arrival (:attr:`TargetSet.ik`) when the point is the target's own,
        that of last cycle when it is the same extrapolated point (the age clipped), else
        computed now.
        """
        if point == targets.points[leg]:
            return targets.ik[leg]
        last = self._last_ik[leg]
        if last is not None and last[0] == point:    # the age clipped: the same point
            return last[1]
        ik = kin.inverse(*point)
        self._last_ik[leg] = (point, ik)
        return ik

    def finish(self, torques: list[float], joints: Sequence[Joint], now: float) -> list[float]:
        """Clamp, cross-fade after a mode change, and remember what goes out."""
        out = self.clamp(torques, joints)
        ramp = self.config.torque_ramp_time
        elapsed = now - self._fade_t
        if 0.0 <= elapsed < ramp:
            s = elapsed / ramp
            faded = [(1.0 - s) * a + s * b for a, b in zip(self._fade_from, out, strict=True)]
            for j in self._unfaded:
                faded[j] = out[j]
            for j in self._steady:
                faded[j] = out[j]
            if any(abs(a - b) > 1e-9 for a, b in zip(faded, out, strict=True)):
                self.counters.torques_ramped += 1
            out = faded
        self.governed(out, joints)
        self.last = out                # never changed after: the next cycle makes a new list
        return out

    def recovery_speeds(self) -> tuple[float, float, float]:
        """Joint speeds [rad/s] of the blend after an activation or a reset (until on target)."""
        f, speeds = self.config.recovery_speed, self.limits.joint_speed
        return (f * speeds[0], f * speeds[1], f * speeds[2])

    def governed(self, torques: list[float], joints: Sequence[Joint]) -> None:
        """
        Bound the leg torques in place by the joint speed governor (position-holding modes).

        :func:`chariot_model.motion_limits.govern_speed` on the measured leg joint speeds,
        after the cross-fade (a reset's fade must not weaken the brake); not in damping,
        which brakes on its own.  During the blend after an activation or a reset it holds
        the joints to ``recovery_governor_speed`` x the limit: the body righting itself drags
        loaded joints faster than the encoders' 5 ms estimate shows.  The measured speeds are
        remembered every cycle.
        """
        legs = self._governed
        qd = self._qd if self._qd is not None else [joint.qd for joint in joints]
        self._qd = None
        if self._govern:
            if not self._governed_speeds:          # the first call: the kinds never change
                f = self.config.recovery_governor_speed
                speeds = self.limits.joint_speed
                self._governed_speeds = [speeds[joint.kind] if joint.kind < 3 else 0.0
                                         for joint in joints]
                self._recovery_governed = [f * v for v in self._governed_speeds]
            limits = self._recovery_governed if self._recovering else self._governed_speeds
            if govern_joints(torques, qd, self._qd_before, limits, self.governor,
                             self.config.control_period, legs):
                self.counters.joint_speed_governed += 1
                tau_max = self.config.tau_max
                for j in legs:
                    tau, limit = torques[j], tau_max[joints[j].kind]
                    torques[j] = -limit if tau < -limit else (limit if tau > limit else tau)
        self._qd_before = qd           # a list of this cycle's, never changed after
        self._govern = False

    def clamp(self, torques: list[float], joints: Sequence[Joint]) -> list[float]:
        """Clamp every torque to its joint's ``tau_max``; non-finite ones become zero."""
        limits = self._tau_limits
        if len(limits) != len(joints):   # the first call: the joints' kinds never change
            limits = self._tau_limits = [self.config.tau_max[joint.kind] for joint in joints]
        for j, tau in enumerate(torques):
            limit = limits[j]
            if -limit <= tau <= limit:   # the common case first (False for NaN)
                continue
            if not math.isfinite(tau):
                self.counters.torques_nonfinite += 1
                tau = 0.0
            if abs(tau) > limit:
                self.counters.torques_clamped += 1
                tau = math.copysign(limit, tau)
            torques[j] = tau
        return torques
