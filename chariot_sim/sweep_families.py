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
Random command families of ``chariot-sweep``: one command per gait cycle, from a seed.

Every run's commands come from its index and ``random.Random(f'{seed}:{family}:{index}')``
alone (string seeds hash the same in every process), so a run gives the same commands wherever
it runs.

- ``piecewise``: constant (v, omega) segments of 0.5-5 s, up to and beyond saturation
  (|v| <= 1.2 m/s, |omega| <= 1.5 rad/s; each component zero with probability 0.2);
- ``joystick``: a thumb stick: a random walk (Ornstein-Uhlenbeck, time constant 1.5 s) of
  where the thumb aims in [-1, 1]^2, followed by the stick with a 0.25 s lag, plus per-cycle
  noise, scaled to 0.6 m/s and 1.0 rad/s, so the command changes a little every cycle;
- ``reversal``: abrupt sign changes of a straight or curved command every 1-4 s;
- ``spin_flip``: turn in place, flipping the sense every 0.5-3 s (|omega| 0.2-1.5 rad/s);
- ``saturation``: the sustained-speed commands of ``chariot-paper`` (even runs straight at
  2.0 m/s, odd runs turning in place at 3.0 rad/s), for the physics check of a gait;
- ``modes``: random locomotion-mode requests (docs/wheel-mode.md) with random commands:
  segments of 3-8 s, each asking ``leg_wheel`` (|v| <= 0.3 m/s, |omega| <= 0.4 rad/s) or
  ``wheel`` (|v| <= 2.0 m/s, |omega| <= 1.5 rad/s), the first one ``leg_wheel``; the
  requests are :func:`mode_requests` (the pybullet engine only).
"""

from __future__ import annotations

from collections.abc import Callable
import math
import random

Command = tuple[float, float]
Generator = Callable[[random.Random, int, float, int], list[Command]]   # rng, cycles, dt, run


def _segments(rng: random.Random, cycles: int, dt: float, low: float, high: float,
              pick: Callable[[int], Command]) -> list[Command]:
    """Hold ``pick(segment index)`` for random spans of ``low``-``high`` seconds."""
    out: list[Command] = []
    index = 0
    while len(out) < cycles:
        span = max(1, round(rng.uniform(low, high) / dt))
        command = pick(index)
        out.extend([command] * span)
        index += 1
    return out[:cycles]


def piecewise(rng: random.Random, cycles: int, dt: float, index: int) -> list[Command]:
    """Piecewise-constant commands up to and beyond saturation."""
    def pick(_: int) -> Command:
        v = 0.0 if rng.random() < 0.2 else rng.uniform(-1.2, 1.2)
        omega = 0.0 if rng.random() < 0.2 else rng.uniform(-1.5, 1.5)
        return v, omega
    return _segments(rng, cycles, dt, 0.5, 5.0, pick)


def joystick(rng: random.Random, cycles: int, dt: float, index: int) -> list[Command]:
    """Move a thumb stick: a smooth random walk with noise, a new command every cycle."""
    tau, sigma, thumb, noise = 1.5, 0.6, 0.25, 0.01
    target = [rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.8)]
    stick = list(target)
    decay = math.exp(-dt / tau)
    kick = sigma * math.sqrt(1.0 - decay * decay)
    follow = 1.0 - math.exp(-dt / thumb)
    out: list[Command] = []
    for _ in range(cycles):
        for axis in (0, 1):
            target[axis] = max(-1.0, min(1.0, decay * target[axis]
                                         + kick * rng.gauss(0.0, 1.0)))
            stick[axis] += follow * (target[axis] - stick[axis])
        out.append((0.6 * (stick[1] + noise * rng.gauss(0.0, 1.0)),
                    1.0 * (stick[0] + noise * rng.gauss(0.0, 1.0))))
    return out


def reversal(rng: random.Random, cycles: int, dt: float, index: int) -> list[Command]:
    """Abrupt reversals of a straight or curved command."""
    v = rng.uniform(0.1, 1.0)
    omega = 0.0 if rng.random() < 0.5 else rng.uniform(-0.8, 0.8)
    return _segments(rng, cycles, dt, 1.0, 4.0,
                     lambda i: (v, omega) if i % 2 == 0 else (-v, -omega))


def spin_flip(rng: random.Random, cycles: int, dt: float, index: int) -> list[Command]:
    """Turn in place, flipping the sense of rotation."""
    omega = rng.uniform(0.2, 1.5)
    return _segments(rng, cycles, dt, 0.5, 3.0,
                     lambda i: (0.0, omega if i % 2 == 0 else -omega))


def saturation(rng: random.Random, cycles: int, dt: float, index: int) -> list[Command]:
    """Hold a saturating straight command (even ``index``) or turn in place (odd)."""
    return [(2.0, 0.0) if index % 2 == 0 else (0.0, 3.0)] * cycles


def _mode_plan(rng: random.Random, cycles: int, dt: float) -> list[tuple[Command, str]]:
    """Return the ``modes`` family's (command, requested mode) of every cycle."""
    out: list[tuple[Command, str]] = []
    mode = 'leg_wheel'
    while len(out) < cycles:
        span = max(1, round(rng.uniform(3.0, 8.0) / dt))
        if out:
            mode = 'wheel' if rng.random() < 0.6 else 'leg_wheel'
        if mode == 'wheel':
            v = 0.0 if rng.random() < 0.2 else rng.uniform(-2.0, 2.0)
            omega = 0.0 if rng.random() < 0.4 else rng.uniform(-1.5, 1.5)
        else:
            v = 0.0 if rng.random() < 0.2 else rng.uniform(-0.3, 0.3)
            omega = 0.0 if rng.random() < 0.5 else rng.uniform(-0.4, 0.4)
        out.extend([((v, omega), mode)] * span)
    return out[:cycles]


def modes(rng: random.Random, cycles: int, dt: float, index: int) -> list[Command]:
    """Random commands under random mode requests (:func:`mode_requests`)."""
    return [command for command, _ in _mode_plan(rng, cycles, dt)]


FAMILIES: dict[str, Generator] = {
    'piecewise': piecewise,
    'joystick': joystick,
    'reversal': reversal,
    'spin_flip': spin_flip,
    'saturation': saturation,
    'modes': modes,
}
MODE_FAMILIES = ('modes',)     # families that request locomotion modes (pybullet engine)


def commands(family: str, seed: int, index: int, cycles: int, dt: float) -> list[Command]:
    """Return the command of every cycle of run ``index`` of ``family`` under ``seed``."""
    rng = random.Random(f'{seed}:{family}:{index}')
    return FAMILIES[family](rng, cycles, dt, index)


def mode_requests(family: str, seed: int, index: int, cycles: int, dt: float
                  ) -> list[str | None]:
    """Return the mode requested at every cycle of run ``index`` (None: the family has none)."""
    if family not in MODE_FAMILIES:
        return [None] * cycles
    rng = random.Random(f'{seed}:{family}:{index}')
    return [mode for _, mode in _mode_plan(rng, cycles, dt)]
