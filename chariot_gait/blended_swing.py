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
The blended swing path (setting ``swing_path: blended``), beside the rectangular swing of Eq. 3.

The rectangular swing lifts to h_lift, moves horizontally at v_r and places, so a return over
a horizontal distance D takes T_up + D / v_r + T_down.  The blended path keeps the actuator
limits (the foot never moves faster relative to the body than V = max(v_up, v_r, v_down), in
any direction) and the lift height over the middle of the path, but starts moving toward x_d
once the foot has cleared ``h_c`` (``blend_clearance``) and places while still moving:

1. lift vertically at v_up from the ground to h_c;
2. ramp up at speed V along the slope s = (h_lift - h_c) / a (``a`` = ``blend_run``, the
   horizontal run of a ramp) until h_lift, if there is room (rem >= a + (h_lift - z) / s, so
   a return of D >= 2a keeps h_lift over its middle D - 2a), else rise straight up at V until
   there is;
3. cruise at h_lift at speed V until rem = a_d = min(a, rem_peak / 2) (``rem`` = the
   horizontal distance left to x_d, ``rem_peak`` its value when the foot reached h_lift), so
   h_lift holds over at least the middle half of what is left at the peak;
4. once it has reached h_lift, descend along the straight line to (x_d, h_c) at speed V;
5. place vertically at v_down.

For D >= 2a the air part takes (2 l + D - 2a) / V with l = sqrt(a^2 + (h_lift - h_c)^2), and
the whole swing

    T_b(D) = h_c / v_up + (2 l + D - 2 a) / V + h_c / v_down                   (B-1)

(shorter returns rise straight up first and descend over a_d < a; :meth:`BlendedPath.air_time`
gives every case).  T_b replaces T_up + D / v_r + T_down in Eqs. 3 and 8; Eqs. 4-5 (the least
time to land, h / v_down) stay.  The path is followed from the foot's current state every
cycle, so a moving x_d (a new command) bends it smoothly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
import math

_EPS = 1e-9


@dataclass(frozen=True)
class BlendedPath:
    """Blended swing geometry and speeds; all lengths [m], speeds [m/s]."""

    h_lift: float
    h_clear: float
    run: float
    v_up: float
    v_down: float
    speed: float          # V = max(v_up, v_r, v_down)

    def __post_init__(self) -> None:
        """Check the shape: 0 < h_clear < h_lift, run > 0, speeds > 0."""
        if not (0.0 < self.h_clear < self.h_lift and self.run > 0.0
                and min(self.v_up, self.v_down, self.speed) > 0.0):
            raise ValueError(f'blended swing needs 0 < h_clear < h_lift and run > 0, got '
                             f'h_clear={self.h_clear}, h_lift={self.h_lift}, run={self.run}')

    @cached_property
    def slope(self) -> float:
        """Return s = (h_lift - h_c) / a of the ramps (computed once: the gait asks often)."""
        return (self.h_lift - self.h_clear) / self.run

    def _ramp_velocity(self) -> tuple[float, float]:
        """(horizontal, vertical) speed on a ramp: speed V along the slope s."""
        return self._ramp

    @cached_property
    def _ramp(self) -> tuple[float, float]:
        norm = math.hypot(1.0, self.slope)
        return self.speed / norm, self.speed * self.slope / norm

    def ramps(self, rem: float, z: float) -> bool:
        """Whether a rising foot has room to ramp: rem >= a + (h_lift - z) / s (step 2)."""
        return rem >= self.run + (self.h_lift - z) / self.slope - _EPS

    def ramp_start(self, rem: float) -> float:
        """Return the height from which a foot ``rem`` from x_d has room to ramp (step 2)."""
        return self.h_lift - self.slope * (rem - self.run)

    def descent_run(self, peak: float) -> float:
        """Horizontal run [m] of the descent: a, at most half the distance left at the peak."""
        return min(self.run, 0.5 * peak)

    @cached_property
    def _consts(self) -> tuple[float, float, float, float, float, float, float, float]:
        """h_lift, V, a, s, the ramp's (vh, vz), h_c and h_lift - eps (held once)."""
        vh, vz = self._ramp
        return (self.h_lift, self.speed, self.run, self.slope, vh, vz, self.h_clear,
                self.h_lift - _EPS)

    def air_time(self, rem: float, z: float, peak: float) -> float:
        """Time [s] from (rem, z >= h_c) in the air to (x_d, h_c): steps 2-4."""
        # Each rising piece ends in a new state and adds its time in front of the rest's:
        # t_1 + (t_2 + (... + t_last)), summed innermost first below (a loop, not recursion;
        # ramps(), ramp_start() and descent_run() inline, min / max as the conditionals they
        # evaluate, min(a, b) = b if b < a else a, max(a, b) = b if b > a else a).
        h_lift, speed, run_a, slope, vh, vz, h_clear, top = self._consts
        terms = []
        while peak < 0.0 and z < top:                        # rising: ramp, or straight up
            if rem >= run_a + (h_lift - z) / slope - _EPS:                  # ramps(rem, z)
                t = (h_lift - z) / vz
                terms.append(t)
                rem = peak = rem - vh * t
                z = h_lift
                continue
            low = h_lift - slope * (rem - run_a)
            z_next = low if low > z else z                   # max(z, low)
            if not z_next < h_lift:                          # min(h_lift, z_next)
                z_next = h_lift
            if z_next >= top:
                terms.append((h_lift - z) / speed)
                z, peak = h_lift, rem
            else:
                terms.append((z_next - z) / speed)
                z = z_next + _EPS
        half = 0.5 * (0.0 if 0.0 > peak else peak)           # descent_run(max(peak, 0))
        run = half if half < run_a else run_a
        if rem > run + _EPS and z >= top:                     # cruise, then descend
            total = (rem - run + math.hypot(run, h_lift - h_clear)) / speed
        else:
            total = math.hypot(rem, z - h_clear) / speed
        for term in reversed(terms):
            total = term + total
        return total

    @cached_property
    def _from_clear(self) -> tuple[bool, float, float, float, float, float, float]:
        """Constants of :meth:`air_time` from (rem, h_c, -1): what :meth:`full_time` asks."""
        vh, vz = self._ramp_velocity()
        t = (self.h_lift - self.h_clear) / vz
        return (self.h_clear < self.h_lift - _EPS,                      # rising at h_c
                self.run + (self.h_lift - self.h_clear) / self.slope - _EPS,   # ramps() bound
                t, vh * t, self.h_lift - self.h_clear,
                self.h_clear / self.v_up, self.h_clear / self.v_down)

    def full_time(self, distance: float) -> float:
        """(B-1): T_b(D), the whole swing over horizontal distance ``distance`` [s]."""
        rises, ramp_from, t, run_up, rise, up, down = self._from_clear
        if not (rises and distance >= ramp_from):
            return up + self.air_time(distance, self.h_clear, -1.0) + down
        # air_time(distance, h_c, -1) with its ramp unrolled: the same operations in order
        rem = distance - run_up
        run = min(self.run, 0.5 * max(rem, 0.0))             # descent_run, inline
        if rem > run + _EPS:                                       # cruise, then descend
            air = (rem - run + math.hypot(run, rise)) / self.speed
        else:
            air = math.hypot(rem, rise) / self.speed
        return up + (t + air) + down

    def remaining_time(self, phase: str, z: float, distance: float, peak: float) -> float:
        """Time [s] left to touch-down from phase ``lift`` / ``swing`` / ``place``."""
        h_clear = self.h_clear
        if phase == 'place':
            return (0.0 if 0.0 > z else z) / self.v_down                # max(z, 0.0)
        if phase == 'lift':
            rise = h_clear - z
            up = (0.0 if 0.0 > rise else rise) / self.v_up               # max(rise, 0.0)
            return up + self.air_time(distance, h_clear if h_clear > z else z, -1.0) \
                + h_clear / self.v_down
        return self.air_time(distance, h_clear if h_clear > z else z, peak) + \
            h_clear / self.v_down

    def velocity(self, phase: str, x: float, y: float, z: float, peak: float,
                 target: tuple[float, float]) -> tuple[float, float, float]:
        """Return the foot's velocity [m/s] relative to the body in ``phase`` at (x, y, z)."""
        h_lift, speed, run_a, slope, vh, vz, h_clear, top = self._consts
        if phase == 'lift' and z < h_clear:
            return 0.0, 0.0, self.v_up
        if phase == 'place':
            return 0.0, 0.0, -self.v_down
        ex, ey = target[0] - x, target[1] - y
        rem = math.hypot(ex, ey)
        ux, uy = (ex / rem, ey / rem) if rem > 0.0 else (0.0, 0.0)
        if peak < 0.0 and z < top:
            if rem >= run_a + (h_lift - z) / slope - _EPS:                  # ramps(rem, z)
                return ux * vh, uy * vh, vz
            return 0.0, 0.0, speed
        half = 0.5 * (0.0 if 0.0 > peak else peak)           # descent_run, inline
        if rem > (half if half < run_a else run_a) + _EPS and z >= top:
            return ux * speed, uy * speed, 0.0
        d3 = math.hypot(rem, z - h_clear)
        k = speed / d3 if d3 > 0.0 else 0.0
        return ex * k, ey * k, (h_clear - z) * k

    def advance(self, phase: str, x: float, y: float, z: float, peak: float,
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
                phase, x, y, z, peak, left = self._air(x, y, z, peak, target, left)
        return phase, x, y, z, peak, (left if phase == 'support' else 0.0)

    def _air(self, x: float, y: float, z: float, peak: float, target: tuple[float, float],
             left: float) -> tuple[str, float, float, float, float, float]:
        """One event-to-event piece of steps 2-4."""
        h_lift, speed, run_a, slope, vh, vz, h_clear, top = self._consts
        tx, ty = target
        ex, ey = tx - x, ty - y
        rem = math.hypot(ex, ey)
        ux, uy = (ex / rem, ey / rem) if rem > 0.0 else (0.0, 0.0)
        if peak < 0.0 and z < top:                           # step 2 (or straight up)
            if rem >= run_a + (h_lift - z) / slope - _EPS:                  # ramps(rem, z)
                z_end = h_lift
            else:                                            # ramp_start(rem), inline
                vh, vz = 0.0, speed
                low = h_lift - slope * (rem - run_a)
                z_end = (low if low > z else z) + _EPS                      # max(z, low)
                if not z_end < h_lift:                                      # min(h_lift, .)
                    z_end = h_lift
            t_end = (z_end - z) / vz
            if t_end <= left:
                nx, ny = x + ux * vh * t_end, y + uy * vh * t_end
                return ('swing', nx, ny, z_end,
                        math.hypot(tx - nx, ty - ny) if z_end >= top else -1.0,
                        left - t_end)
            return 'swing', x + ux * vh * left, y + uy * vh * left, z + vz * left, -1.0, 0.0
        half = 0.5 * (0.0 if 0.0 > peak else peak)           # descent_run, inline
        run = half if half < run_a else run_a
        if rem > run + _EPS and z >= top:                     # step 3
            t = (rem - run) / speed
            if left < t:                                     # min(t, left)
                t = left
            step = speed * t
            return 'swing', x + ux * step, y + uy * step, h_lift, peak, left - t
        d3 = math.hypot(rem, z - h_clear)                     # step 4
        need = d3 / speed
        if need <= left:
            return 'place', tx, ty, h_clear, peak, left - need
        f = speed * left / d3
        return 'swing', x + ex * f, y + ey * f, z + (h_clear - z) * f, peak, 0.0
