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
The blended swing's timing and path as chariot_gait.blended_swing computed them before issue 12b.

The air time's loop and the path's event pieces of the commit before the gait step's second
speed-up, kept as the oracle of test_gait_fast_forms.py: the BlendedPath methods must return
the very same floats (every bit) for any state.
"""

from __future__ import annotations

import math

from chariot_gait.blended_swing import _EPS, BlendedPath


def ref_air_time(self: BlendedPath, rem: float, z: float, peak: float) -> float:
    """Time [s] from (rem, z >= h_c) in the air to (x_d, h_c): steps 2-4."""
    # Each rising piece ends in a new state and adds its time in front of the rest's:
    # t_1 + (t_2 + (... + t_last)), summed innermost first below (a loop, not recursion;
    # ramps(), ramp_start() and descent_run() inline).
    terms = []
    h_lift, speed = self.h_lift, self.speed
    while peak < 0.0 and z < h_lift - _EPS:              # rising: ramp, or straight up
        if rem >= self.run + (h_lift - z) / self.slope - _EPS:          # ramps(rem, z)
            vh, vz = self._ramp
            t = (h_lift - z) / vz
            terms.append(t)
            rem = peak = rem - vh * t
            z = h_lift
            continue
        z_next = min(h_lift, max(z, h_lift - self.slope * (rem - self.run)))
        if z_next >= h_lift - _EPS:
            terms.append((h_lift - z) / speed)
            z, peak = h_lift, rem
        else:
            terms.append((z_next - z) / speed)
            z = z_next + _EPS
    run = min(self.run, 0.5 * max(peak, 0.0))           # descent_run(max(peak, 0))
    if rem > run + _EPS and z >= h_lift - _EPS:           # cruise, then descend
        total = (rem - run + math.hypot(run, h_lift - self.h_clear)) / speed
    else:
        total = math.hypot(rem, z - self.h_clear) / speed
    for term in reversed(terms):
        total = term + total
    return total


def ref_full_time(self: BlendedPath, distance: float) -> float:
    """(B-1): T_b(D), the whole swing over horizontal distance ``distance`` [s]."""
    rises, ramp_from, t, run_up, rise, up, down = self._from_clear
    if not (rises and distance >= ramp_from):
        return up + ref_air_time(self, distance, self.h_clear, -1.0) + down
    # air_time(distance, h_c, -1) with its ramp unrolled: the same operations in order
    rem = distance - run_up
    run = min(self.run, 0.5 * max(rem, 0.0))             # descent_run, inline
    if rem > run + _EPS:                                       # cruise, then descend
        air = (rem - run + math.hypot(run, rise)) / self.speed
    else:
        air = math.hypot(rem, rise) / self.speed
    return up + (t + air) + down


def ref_remaining_time(self: BlendedPath, phase: str, z: float, distance: float,
                       peak: float) -> float:
    """Time [s] left to touch-down from phase ``lift`` / ``swing`` / ``place``."""
    if phase == 'place':
        return max(z, 0.0) / self.v_down
    if phase == 'lift':
        up = max(self.h_clear - z, 0.0) / self.v_up
        return up + ref_air_time(self, distance, max(z, self.h_clear), -1.0) \
            + self.h_clear / self.v_down
    return ref_air_time(self, distance, max(z, self.h_clear), peak) + \
        self.h_clear / self.v_down


def ref_velocity(self: BlendedPath, phase: str, x: float, y: float, z: float, peak: float,
                 target: tuple[float, float]) -> tuple[float, float, float]:
    """Return the foot's velocity [m/s] relative to the body in ``phase`` at (x, y, z)."""
    if phase == 'lift' and z < self.h_clear:
        return 0.0, 0.0, self.v_up
    if phase == 'place':
        return 0.0, 0.0, -self.v_down
    ex, ey = target[0] - x, target[1] - y
    rem = math.hypot(ex, ey)
    ux, uy = (ex / rem, ey / rem) if rem > 0.0 else (0.0, 0.0)
    if peak < 0.0 and z < self.h_lift - _EPS:
        if rem >= self.run + (self.h_lift - z) / self.slope - _EPS:     # ramps(rem, z)
            vh, vz = self._ramp
            return ux * vh, uy * vh, vz
        return 0.0, 0.0, self.speed
    if (rem > min(self.run, 0.5 * max(peak, 0.0)) + _EPS       # descent_run, inline
            and z >= self.h_lift - _EPS):
        return ux * self.speed, uy * self.speed, 0.0
    d3 = math.hypot(rem, z - self.h_clear)
    k = self.speed / d3 if d3 > 0.0 else 0.0
    return ex * k, ey * k, (self.h_clear - z) * k


def ref_advance(self: BlendedPath, phase: str, x: float, y: float, z: float, peak: float,
                target: tuple[float, float],
                dt: float) -> tuple[str, float, float, float, float, float]:
    """
    Follow the path for ``dt`` [s]: (phase, x, y, z, peak, time left after touch-down).

    Phases are the rectangular swing's names: ``lift`` (step 1), ``swing`` (steps 2-4),
    ``place`` (step 5), ``support`` once landed; ``peak`` is the horizontal distance
    left when the foot reached h_lift in this swing (-1 before; it descends only after).
    """
    left = dt
    for _ in range(16):     # each pass ends at an event or uses up ``left``
        if left <= 0.0 or phase == 'support':
            break
        if phase == 'lift':
            peak = -1.0
            if z >= self.h_clear:
                phase = 'swing'
                continue
            need = (self.h_clear - z) / self.v_up
            if need <= left:
                z, left, phase = self.h_clear, left - need, 'swing'
            else:
                z, left = z + self.v_up * left, 0.0
        elif phase == 'place':
            need = z / self.v_down
            if need <= left:
                z, left, phase, peak = 0.0, left - need, 'support', -1.0
            else:
                z, left = z - self.v_down * left, 0.0
        else:
            phase, x, y, z, peak, left = ref_air(self, x, y, z, peak, target, left)
    return phase, x, y, z, peak, (left if phase == 'support' else 0.0)


def ref_air(self: BlendedPath, x: float, y: float, z: float, peak: float,
            target: tuple[float, float],
            left: float) -> tuple[str, float, float, float, float, float]:
    """One event-to-event piece of steps 2-4."""
    ex, ey = target[0] - x, target[1] - y
    rem = math.hypot(ex, ey)
    ux, uy = (ex / rem, ey / rem) if rem > 0.0 else (0.0, 0.0)
    if peak < 0.0 and z < self.h_lift - _EPS:          # step 2 (or straight up)
        if rem >= self.run + (self.h_lift - z) / self.slope - _EPS:     # ramps(rem, z)
            vh, vz = self._ramp
            z_end = self.h_lift
        else:                                               # ramp_start(rem), inline
            vh, vz = 0.0, self.speed
            z_end = min(self.h_lift, max(z, self.h_lift - self.slope * (rem - self.run))
                        + _EPS)
        t_end = (z_end - z) / vz
        if t_end <= left:
            nx, ny = x + ux * vh * t_end, y + uy * vh * t_end
            done = z_end >= self.h_lift - _EPS
            return ('swing', nx, ny, z_end,
                    math.hypot(target[0] - nx, target[1] - ny) if done else -1.0,
                    left - t_end)
        return 'swing', x + ux * vh * left, y + uy * vh * left, z + vz * left, -1.0, 0.0
    run = min(self.run, 0.5 * max(peak, 0.0))            # descent_run, inline
    if rem > run + _EPS and z >= self.h_lift - _EPS:      # step 3
        t = min((rem - run) / self.speed, left)
        step = self.speed * t
        return 'swing', x + ux * step, y + uy * step, self.h_lift, peak, left - t
    d3 = math.hypot(rem, z - self.h_clear)                # step 4
    need = d3 / self.speed
    if need <= left:
        return 'place', target[0], target[1], self.h_clear, peak, left - need
    f = self.speed * left / d3
    return 'swing', x + ex * f, y + ey * f, z + (self.h_clear - z) * f, peak, 0.0
