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
Velocity restriction of Sec. 2.3 (Eqs. 9-11), kept apart from the gait controller.

Eq. 9 requires t_m(g,1) > t'_r(g,0) for every group with a swinging leg: the support leg
nearest its limit must not reach it before the swing leg has completely returned.  Eqs. 10 and
11 give the largest admissible straight speed and yaw rate; the command vector is scaled by one
factor so that its direction, and hence the turning centre, stays put.  In scale form both
equations read ``k <= (l_max(g,1) - l(g,1)) / (l_dot(g,1) * t'_r(g,0))`` with l_dot of Eq. 1
at the full command.
"""

from __future__ import annotations

import math


def v_max_straight(remaining: float, t_r_prime: float) -> float:
    """Eq. 10: |v_max| = (l_max(g,1) - l(g,1)) / t'_r(g,0) [m/s] for one group."""
    if t_r_prime <= 0.0:
        return math.inf
    return max(remaining, 0.0) / t_r_prime


def omega_max_turning(remaining: float, rho: float, t_r_prime: float) -> float:
    """Eq. 11: |omega_max| = (l_max(g,1) - l(g,1)) / (rho(g,1) t'_r(g,0)) [rad/s]."""
    if t_r_prime <= 0.0 or rho <= 0.0:
        return math.inf
    return max(remaining, 0.0) / (rho * t_r_prime)


def speed_scale_limit(remaining: float, ldot: float, t_r_prime: float) -> float:
    """
    Eqs. 10-11 in scale form: the largest k in k * (v, omega) that satisfies Eq. 9.

    ``remaining`` = l_max(g,1) - l(g,1) [m], ``ldot`` = l_dot(g,1) [m/s] of Eq. 1 at the full
    command, ``t_r_prime`` = t'_r(g,0) [s] of Eq. 8.  Infinite when nothing restricts.
    """
    denom = ldot * t_r_prime
    if denom <= 0.0:
        return math.inf
    return max(remaining, 0.0) / denom


def guard_scale_limit(remaining: float, ldot: float, dt: float) -> float:
    """
    Workspace guard: the largest k keeping a supporting foot inside within ``dt`` [s].

    Not in the paper (READING.md, open points): Eq. 9 does not cover a placing leg nor a
    command change, so every supporting foot is also held to ``k * ldot * dt <= l_max - l``.
    """
    denom = ldot * dt
    if denom <= 0.0:
        return math.inf
    return max(remaining, 0.0) / denom


def scale_command(v: float, omega: float, scale: float) -> tuple[float, float]:
    """Scale the command vector by ``min(scale, 1)``, keeping its direction (Sec. 2.3)."""
    k = min(max(scale, 0.0), 1.0)
    return v * k, omega * k
