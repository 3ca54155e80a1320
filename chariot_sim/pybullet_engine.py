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
The ``pybullet`` scenario engine: the gait library and the physics in one process, no ROS.

Each engine step runs one gait cycle, hands its foot targets and restricted velocity to
:class:`chariot_sim.physics.ChariotSim` exactly as the ROS sim node would (same kinematics and
joint control), and steps the physics ``round(dt / physics_dt)`` times.  The recorded state
comes from the physics: the body pose from the simulated base, the feet from the simulated
foot links in the body frame (``z`` above the nominal ground plane ``-wheel_radius``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
import math
from pathlib import Path
from typing import Any

from chariot_gait.config import ChariotConfig
from chariot_gait.gait import FreeGait, GaitOutput, LegOutput, Phase as LegPhase
from chariot_model.feet import FootTarget
from chariot_model.geometry import RobotGeometry
from chariot_model.imu import pitch_of, roll_of
from chariot_model.modes import (Decision, GAIT_PHASES, Mode, Phase, phase_times,
                                 TRANSITION_MODES, TransitionRecord, TransitionTiming)
from chariot_model.urdf import MassModel
from chariot_sim.engine import EngineStep
from chariot_sim.params import SimParams
from chariot_sim.physics import BaseState, ChariotSim
from chariot_sim.wheel_mode import slow_down_time, WheelModeDriver


def foot_targets(out: GaitOutput, robot: RobotGeometry,
                 press: Sequence[float] | None = None) -> list[FootTarget]:
    """
    Turn a gait output into foot targets: exactly what the gait node's foot_targets carry.

    ``press`` [m], per leg: its support foot aims this far below the ground (settle).
    """
    depth = press or (0.0,) * len(out.legs)
    return [FootTarget.from_height(
        leg.x, leg.y, leg.z - d if leg.phase is LegPhase.SUPPORT else leg.z,
        leg.vx, leg.vy, leg.vz, robot) for leg, d in zip(out.legs, depth, strict=True)]


RENDER_AFTER = 1.0   # [s] in a mode before its render is kept (robot_<mode>.png)


def _rounded(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else round(value, 6)


def _timing_fields(record: TransitionRecord, timing: TransitionTiming | None) -> dict[str, Any]:
    """Return a transition's request and budget keys of summary.json (None: not timed)."""
    return {
        'requested_t': _rounded(record.requested_t),
        'speed_at_request_mps': round(record.request_speed, 6),
        'since_request_s': _rounded(record.since_request) if timing is not None else None,
        'slow_down_s': _rounded(timing.slow_down) if timing is not None else None,
        'slow_down_floor_s': _rounded(timing.slow_down_floor) if timing is not None else None,
        'budget_s': _rounded(timing.budget) if timing is not None else None,
        'within_budget': timing.within if timing is not None else None,
    }


class PyBulletEngine:
    """Gait + PyBullet physics; the scenario runner's ``pybullet`` engine."""

    name = 'pybullet'

    def __init__(self, config: ChariotConfig, gait_name: str,
                 params: SimParams | None = None, masses: MassModel | None = None,
                 wheel_mode: bool = False) -> None:
        """
        Build the gait ``gait_name`` of ``config`` and the simulated robot.

        ``wheel_mode``: the run will request modes, so the wheels are round cylinders
        and no default damping (``sim.wheel_mode_physics``); ``masses`` changes the physics' mass
        distribution only (the model error of docs/wheel-mode.md).
        """
        self.config = config
        self.gait_name = gait_name
        self.gait = FreeGait(config.robot, config.swing, config.gait(gait_name))
        params = params or SimParams()
        if wheel_mode:
            params = replace(params, wheel_mode_physics=True)
        self.sim = ChariotSim(config.robot, params, masses=masses)
        self.max_tilt = 0.0            # [rad] largest body tilt seen
        self.body_touched = False      # the body box touched the ground
        self.last_output: GaitOutput | None = None   # the gait's own output (the targets)
        # wheel mode: built at the first mode request (a leg-wheel run never builds it)
        self.driver: WheelModeDriver | None = None
        self.transitions: list[TransitionRecord] = []
        self.refusals: list[tuple[float, str, str]] = []   # (t, mode, reason)
        self.max_joint_speed_ratio = 0.0   # largest |leg joint rate| / its limit (mode runs)
        self.renders: dict[str, Any] = {}    # mode -> image of the robot in it (mode runs)
        self._mode_seen, self._mode_since = Mode.LEG_WHEEL.value, 0.0
        self._press = [0.0] * len(config.robot.leg_names)   # [m] settle's, per support foot
        # accepted requests: the machine's time then -> the slow-down and its floor [s], the
        # body's tilt then [rad]
        self._requests: dict[float, tuple[float, float, float]] = {}
        # each cycle in a transition or with a request pending: (t, tilt, joint ratio, contact)
        self._transition_steps: list[tuple[float, float, float, bool]] = []

    def request_mode(self, mode: str) -> Decision:
        """Ask for locomotion mode ``mode`` (``leg_wheel`` or ``wheel``)."""
        if self.driver is None:
            if mode == Mode.LEG_WHEEL.value:
                return Decision(True, 'already in leg_wheel')
            self.driver = WheelModeDriver(self.sim, self.config.robot, self.config.balance,
                                          self.config.modes)
        driver = self.driver
        slowing = self._slow_down(driver)
        decision = driver.request(mode)
        if decision.accepted and driver.machine.pending is not None:
            self._requests[driver.machine.t] = (*slowing, self.sim.base().tilt)
        if not decision.accepted and (not self.refusals or
                                      self.refusals[-1][1:] != (mode, decision.reason)):
            self.refusals.append((self.sim.t, mode, decision.reason))
        return decision

    def _slow_down(self, driver: WheelModeDriver) -> tuple[float, float]:
        """
        Return what slowing a request now makes the machine command, and its floor [s].

        In wheel mode (to_leg_wheel): the law's reference to rest (:func:`slow_down_time`);
        its floor, the speed over the acceleration limit.  Walking (to_wheel): the gait stops
        at once under settle's zero command and places its swinging feet straight down
        (:meth:`FreeGait.land_swings`: at most ``h_lift / v_down``).
        """
        if driver.phase is Phase.BALANCE:
            law = driver.law
            return slow_down_time(law), abs(law.stepper.v_ref) / law.accel_limit
        out = self.last_output
        if out is None or out.swing_count == 0:
            return 0.0, 0.0
        swing = self.config.swing
        place = swing.h_lift / swing.v_down
        return place, place

    def _request(self, record: TransitionRecord) -> tuple[float, float, float]:
        """Return the slow-down, its floor [s] and the tilt [rad] of ``record``'s request."""
        none = (0.0, 0.0, math.nan)
        return none if record.requested_t is None else \
            self._requests.get(record.requested_t, none)

    def transition_timings(self) -> list[TransitionTiming | None]:
        """Time every mode change against its budget (None: it ends no requested transition)."""
        timings = []
        for r in self.transitions:
            slow_down, floor, _ = self._request(r)
            timings.append(TransitionTiming.of(r, slow_down, floor))
        return timings

    @property
    def mode(self) -> str:
        """Return the current locomotion mode."""
        return Mode.LEG_WHEEL.value if self.driver is None else self.driver.machine.mode.value

    def step(self, cmd_v: float, cmd_omega: float, dt: float) -> EngineStep:
        """Run one gait cycle (or ``dt`` of wheel mode) and of physics; report the state."""
        driver = self.driver
        steps = max(1, round(dt / self.sim.params.physics_dt))
        touched = False
        if driver is None or driver.phase in GAIT_PHASES:
            # settle, and the cycle a wheel request waits for (the machine steps after the
            # gait): zero command, so that no leg lifts on the wheel-mode command
            settle = driver is not None and (driver.phase is Phase.SETTLE or
                                             driver.machine.pending is Mode.WHEEL)
            if settle:     # a swing is not finished to its landing point: placed at once
                self.gait.land_swings()
            out = self.gait.step(0.0 if settle else cmd_v, 0.0 if settle else cmd_omega, dt)
            self.last_output = out
            robot = self.config.robot
            self._press_feet(out, settle, dt)
            self.sim.set_targets(foot_targets(out, robot, self._press))
            self.sim.set_wheels(out.v, out.omega)
            for _ in range(steps):
                self.sim.step()
                if driver is not None:
                    driver.sense()
                touched = touched or self.sim.body_ground_contact()
            if driver is not None:
                self.transitions += driver.gait_step(out.swing_count > 0, dt,
                                                     self._feet_down())
            feet = self.sim.foot_positions()
            legs = tuple(leg._replace(x=fx, y=fy, z=fz - robot.ground_z)
                         for leg, (fx, fy, fz) in zip(out.legs, feet, strict=True))
            out = out._replace(legs=legs)
        else:
            out, touched = self._wheel_step(driver, cmd_v, cmd_omega, steps)
        self.body_touched = self.body_touched or touched
        ratio = 0.0
        if driver is not None:
            ratio = self._watch_joints()
            self._render_modes()
        base = self.sim.base()
        self.max_tilt = max(self.max_tilt, base.tilt)
        if driver is not None and (driver.phase.mode.value in TRANSITION_MODES or
                                   driver.machine.pending is not None):
            self._transition_steps.append((self.sim.t, base.tilt, ratio, touched))
        pitch, roll = pitch_of(base.orientation), roll_of(base.orientation)
        return EngineStep(gait=out, x=base.position[0], y=base.position[1], yaw=base.yaw,
                          mode=self.mode, pitch=pitch, roll=roll, body_contact=touched)

    def _feet_down(self) -> bool:
        """
        Tell whether every foot is down as far as it goes: touching, or its search exhausted.

        A support foot that pressed ``settle_press`` below the ground without touching is
        out of its leg's reach (a rear foot at full extension, the body pitched on its
        wheels): waiting longer for it (``settle_grace``) only wastes the transition's time.
        """
        limit = self.config.modes.settle_press - 1e-9
        return all(touching or press >= limit
                   for touching, press in zip(self.sim.foot_contacts(), self._press, strict=True))

    def _press_feet(self, out: GaitOutput, settle: bool, dt: float) -> None:
        """
        Settle: a support foot that does not touch goes down until it does (landing on contact).

        At ``settle_press_speed``, at most ``settle_press`` below the ground; a foot that
        touches holds its depth.  The wheels carry the body, its pitch lifts the feet at one
        end: a support foot at the ground's nominal height may hang in the air (1.9 cm).
        """
        if not settle:
            self._press = [0.0] * len(self._press)
            return
        modes = self.config.modes
        step = modes.settle_press_speed * dt
        touching = self.sim.foot_contacts()
        for i, leg in enumerate(out.legs):
            if leg.phase is LegPhase.SUPPORT and not touching[i]:
                self._press[i] = min(self._press[i] + step, modes.settle_press)

    def _wheel_step(self, driver: WheelModeDriver, cmd_v: float, cmd_omega: float,
                    steps: int) -> tuple[GaitOutput, bool]:
        """Run ``steps`` physics steps of the balancing and holding phases."""
        touched = False
        for k in range(steps):
            if driver.walking():          # back on the legs: the gait restarts next cycle
                break
            if k % driver.control_steps == 0:
                self.transitions += driver.tick(cmd_v, cmd_omega)
                if driver.walking():
                    self._restart_gait(driver)
            self.sim.step()
            driver.sense()
            touched = touched or self.sim.body_ground_contact()
        robot = self.config.robot
        feet = self.sim.foot_positions()
        last = driver.last
        phase = LegPhase.SUPPORT if driver.phase in (Phase.SHARE, Phase.HOLD, Phase.WALK) \
            else LegPhase.SWING
        legs = tuple(LegOutput(name=name, phase=phase, x=fx, y=fy, z=fz - robot.ground_z,
                               vx=0.0, vy=0.0, vz=0.0, l_norm=math.nan, t_m=math.inf,
                               t_r=math.inf)
                     for name, (fx, fy, fz) in zip(robot.leg_names, feet, strict=True))
        v = last.v if last is not None else 0.0
        omega = last.omega if last is not None else 0.0
        out = GaitOutput(cmd_v=cmd_v, cmd_omega=cmd_omega, v=v, omega=omega, scale=1.0,
                         legs=legs, groups=(), stability_margin=math.nan, swing_count=0,
                         guard_active=False)
        return out, touched

    def _restart_gait(self, driver: WheelModeDriver) -> None:
        """Restart the gait from the measured stance (the legs back to their targets)."""
        config = self.config
        self.gait = FreeGait(config.robot, config.swing, config.gait(self.gait_name),
                             stance=driver.stance_feet(), clamp_stance=True)
        self.sim.release_legs()
        self.sim.set_targets(foot_targets(self.gait.step(0.0, 0.0, 1e-3), config.robot))
        self.sim.set_wheels(0.0, 0.0)

    def _render_modes(self) -> None:
        """Keep a render of the robot in each mode, once it has held it for a second."""
        mode = self.mode
        if mode != self._mode_seen:
            self._mode_seen, self._mode_since = mode, self.sim.t
        if mode in (Mode.LEG_WHEEL.value, Mode.WHEEL.value) and mode not in self.renders \
                and self.sim.t - self._mode_since >= RENDER_AFTER and self.transitions:
            self.renders[mode] = self.sim.render()

    def mode_report(self) -> dict[str, Any]:
        """Return the mode changes of the run for summary.json (``transitions``, ...)."""
        timings = self.transition_timings()
        log = self.driver.machine.phase_log if self.driver is not None else []

        def phases(r: TransitionRecord, timing: TransitionTiming | None) -> dict[str, Any]:
            if timing is None or r.requested_t is None:
                return {'phases_s': None, 'tilt_at_request_deg': None, 'max_tilt_deg': None,
                        'max_leg_joint_speed_ratio': None, 'body_contact': None}
            start, end = r.requested_t - 1e-6, r.t + 1e-6       # cycles of the transition
            steps = [step for step in self._transition_steps if start < step[0] <= end]
            return {
                'phases_s': {name: round(seconds, 6) for name, seconds
                             in phase_times(log, r.requested_t, r.t).items()},
                'tilt_at_request_deg': _rounded(math.degrees(self._request(r)[2])),
                'max_tilt_deg': round(math.degrees(max((s[1] for s in steps), default=0.0)), 4),
                'max_leg_joint_speed_ratio': round(max((s[2] for s in steps), default=0.0), 4),
                'body_contact': any(s[3] for s in steps),
            }
        return {
            'transitions': [{'from': r.source, 'to': r.target, 't': round(r.t, 6),
                             'duration_s': round(r.duration, 6), 'cause': r.cause,
                             **_timing_fields(r, timing), **phases(r, timing)}
                            for r, timing in zip(self.transitions, timings, strict=True)],
            'refusals': [{'t': round(t, 6), 'mode': mode, 'reason': reason}
                         for t, mode, reason in self.refusals],
            'max_leg_joint_speed_ratio': round(self.max_joint_speed_ratio, 4),
            'kickstand': self.driver.machine.fault if self.driver is not None else None,
            'transitions_timed': sum(timing is not None for timing in timings),
            'transitions_late': sum(timing is not None and not timing.within
                                    for timing in timings),
        }

    def _watch_joints(self) -> float:
        """Track the fastest leg joint against its limit (joint space every step); return it."""
        limits = self.config.robot.joint_speed_max
        rates = self.sim.joints().velocity[:-2]
        ratio = max(max(abs(w) / limits[i % 3] for i, w in enumerate(rates)),
                    self.sim.leg_speed_ratio)
        self.max_joint_speed_ratio = max(self.max_joint_speed_ratio, ratio)
        return ratio

    def base(self) -> BaseState:
        """Ground-truth state of the simulated body."""
        return self.sim.base()

    def write_outputs(self, out: Path) -> list[Path]:
        """Write robot.png (PyBullet TinyRenderer image of the robot now) into ``out``."""
        import matplotlib
        matplotlib.use('Agg')
        from matplotlib import pyplot
        path = out / 'robot.png'
        pyplot.imsave(path, self.sim.render())
        written = [path]
        for mode, image in self.renders.items():
            written.append(out / f'robot_{mode}.png')
            pyplot.imsave(written[-1], image)
        return written

    def close(self) -> None:
        """Disconnect the physics."""
        self.sim.close()
