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
The HIL lockstep (ROS-free): the PyBullet robot behind emulated joint boards on the HIL clock.

:class:`Hil` steps the physics (:meth:`chariot_sim.physics.ChariotSim.step_torques`) and the
emulated boards (:mod:`chariot_hw.emulator`) together every ``physics_dt`` of
:class:`HilClock`; in lockstep the bridge's control loop runs on the same clock
(:meth:`Hil.loop_sleep`), so every ``control_period`` of physics gets exactly one control cycle.
The ROS node around it is :mod:`chariot_ros.hil_node` (``chariot-hil``).

This package wires the physics to the hardware layer: it may import :mod:`chariot_model`,
:mod:`chariot_sim` and :mod:`chariot_hw`, never rclpy.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
import threading
import time

import can

from chariot_hw.config import HwConfig
from chariot_hw.emulator import BoardEmulator, STATE_FAULT
from chariot_hw.injection import inject_text, Injection
from chariot_sim.physics import ChariotSim

LOCKSTEP_TIMEOUT = 0.5           # [s] wall time the physics waits for a control cycle
TIME_EPS = 1e-9                  # [s] HIL time comparisons


@dataclass
class HilClock:
    """The HIL time [s]: the physics and the boards (watchdog, heartbeats) run on it."""

    t: float = 0.0

    def __call__(self) -> float:
        """Return the HIL time [s]."""
        return self.t


@dataclass
class PyBulletPlant:
    """The emulator's plant: the PyBullet robot, torque-driven, held until ``released``."""

    sim: ChariotSim
    released: bool = False
    _q: dict[str, float] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        """Read the power-up pose."""
        self._read()

    def _read(self) -> None:
        joints = self.sim.joints()
        self._q = dict(zip(joints.names, joints.position, strict=True))

    def positions(self) -> Mapping[str, float]:
        """Return every joint angle [rad] (as of the last physics step)."""
        return self._q

    def advance(self, torques: Mapping[str, float], dt: float) -> None:
        """Step the physics ``dt`` [s] with the joint torques (nothing while held)."""
        if not self.released:
            return
        for _ in range(max(1, round(dt / self.sim.params.physics_dt))):
            self.sim.step_torques(torques)
        self._read()


class Hil:
    """The physics and the emulated boards in lockstep on the HIL clock (ROS-free)."""

    def __init__(self, sim: ChariotSim, config: HwConfig, bus: can.BusABC,
                 real_time_factor: float = 1.0,
                 after_step: Callable[[int], None] | None = None) -> None:
        """Boards on ``bus`` around the robot; encoder counts zero at its power-up pose."""
        self.sim = sim
        self.config = config
        self.clock = HilClock()
        self.plant = PyBulletPlant(sim)
        self.home = dict(self.plant.positions())
        self.emulator = BoardEmulator(bus, self.clock, config, self.plant, self.home)
        self.real_time_factor = real_time_factor
        self.after_step = after_step
        self.steps = 0
        self.lag_resets = 0
        self.lockstep_timeouts = 0
        self.measured_rtf = 0.0
        self._cv = threading.Condition()
        self._loop_deadline: float | None = None    # [s] HIL time the control loop waits for
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def step(self) -> None:
        """Advance one ``physics_dt``: physics, then the boards answer, watchdog, heartbeats."""
        self.steps += 1
        self.clock.t = self.steps * self.sim.params.physics_dt
        self.emulator.step()
        if not self.plant.released and any(b.enabled for b in self.emulator.boards.values()):
            self.plant.released = True
        if self.after_step is not None:
            self.after_step(self.steps)

    def inject(self, text: str) -> Injection:
        """
        Inject a fault into the emulated boards (:mod:`chariot_hw.injection`'s commands).

        Raises :class:`chariot_hw.injection.InjectionError` for a malformed command (nothing
        changes); safe from any thread (the emulator's lock).
        """
        return inject_text(self.emulator, text)

    def board_summary(self) -> tuple[list[str], list[str]]:
        """Return the enabled boards and the faulted ones (with their fault bits)."""
        enabled, faulted = [], []
        for name, board in self.emulator.boards.items():
            if board.enabled:
                enabled.append(name)
            if board.state == STATE_FAULT:
                faulted.append(f'{name} (fault bits {board.fault_bits})')
        return enabled, faulted

    # -- the paced thread ------------------------------------------------------------------

    def start(self) -> None:
        """Step in a thread of its own, paced to ``real_time_factor`` x the wall clock."""
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, daemon=True, name='hil-physics')
        self._thread.start()

    def _run(self) -> None:
        max_lag = self.config.control_period
        wall0, t0 = time.monotonic(), self.clock.t
        run_wall, run_t = wall0, t0
        while not self._stop.is_set():
            self._hold_for_the_loop()      # wakes the loop at its deadline, not every step
            self.step()
            now = time.monotonic()
            if now > run_wall:
                self.measured_rtf = (self.clock.t - run_t) / (now - run_wall)
            ahead = (self.clock.t - t0) / self.real_time_factor - (now - wall0)
            if ahead > 0.0:
                time.sleep(ahead)
            elif ahead < -max_lag:      # fell behind: no burst of steps without commands
                self.lag_resets += 1
                wall0, t0 = now, self.clock.t

    def _hold_for_the_loop(self) -> None:
        """Wait at the lockstepped loop's deadline until it has run that cycle (bounded)."""
        with self._cv:
            give_up = time.monotonic() + LOCKSTEP_TIMEOUT
            while (self._loop_deadline is not None and not self._stop.is_set()
                   and self.clock.t >= self._loop_deadline - TIME_EPS):
                self._cv.notify_all()
                left = give_up - time.monotonic()
                if left <= 0.0:             # the loop stopped or stalls: run free meanwhile
                    self._loop_deadline = None
                    self.lockstep_timeouts += 1
                    break
                self._cv.wait(timeout=left)

    def loop_sleep(self, delay: float) -> None:
        """
        Sleep of the bridge's control loop in lockstep: wake when the HIL clock is ``delay`` on.

        Calling it tells the physics thread that this cycle's commands are on the bus; the
        thread then steps up to the next deadline and waits there for the next cycle (at most
        :data:`LOCKSTEP_TIMEOUT` of wall time, so a stopped loop does not freeze the physics).
        """
        with self._cv:
            self._loop_deadline = self.clock.t + delay
            self._cv.notify_all()
            while (self.clock.t < self._loop_deadline - TIME_EPS and not self._stop.is_set()
                   and self._thread is not None and self._thread.is_alive()):
                self._cv.wait(timeout=0.1)

    def stop(self) -> None:
        """Stop the thread."""
        self._stop.set()
        with self._cv:
            self._cv.notify_all()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
