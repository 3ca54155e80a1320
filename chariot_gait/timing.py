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
Swing timing: Eqs. 3, 4, 5 and 8 of the paper (Sec. 2.2, 2.3), as pure functions.

Leg numbering inside a group: the swinging leg is number 0; support legs are numbered 1, 2, ...
in order of increasing t_m (1 = nearest its movable limit).
"""

from __future__ import annotations

import math

from chariot_gait.config import SwingParams


def t_down(height: float, swing: SwingParams) -> float:
    """Eq. 4: the least time [s] for the swing leg to land, h(g,0) / v_down."""
    return max(height, 0.0) / swing.v_down


def t_up_remaining(height: float, swing: SwingParams) -> float:
    """t_up(g,0) of Eq. 8: the remaining lifting time [s], (h_lift - h) / v_up."""
    return max(swing.h_lift - height, 0.0) / swing.v_up


def t_r_swing_leg(swinging: bool, height: float, swing: SwingParams, t_cr: float) -> float:
    """Eq. 5: t_r(g,0) = T_cr without a returning leg, else t_down(g,0) + T_cr [s]."""
    if not swinging:
        return t_cr
    return t_down(height, swing) + t_cr


def t_r_complete(phase: str, height: float, distance: float, swing: SwingParams,
                 t_cr: float) -> float:
    """
    Eq. 8: t'_r(g,0), the complete remaining swing time of the group's swing leg [s].

    ``phase`` is ``'support'`` (no returning leg), ``'lift'``, ``'swing'`` or ``'place'``;
    ``height`` the swing foot's height [m]; ``distance`` = |x_d(g,0) - x(g,0)| [m], the
    horizontal distance still to go.
    """
    if phase == 'support':
        return t_cr
    if phase == 'place':
        return t_down(height, swing) + t_cr
    t_up = t_up_remaining(height, swing) if phase == 'lift' else 0.0
    return t_up + distance / swing.v_r + swing.t_down + t_cr


def t_r_support_leg(t_r_previous: float, distance: float, swing: SwingParams) -> float:
    """
    Eq. 3: the time t_r(g,i) [s] at which support leg i would finish its swing.

    t_r(g,i) = t_r(g,i-1) + T_up + |x_d(g,i) - x(g,i)(l + l_dot t_r(g,i-1))| / v_r + T_down.
    ``distance`` is the horizontal distance from where leg i will be when leg i-1 has
    finished (its point at path length l + l_dot * t_r(g,i-1)) to its landing point x_d.
    """
    if math.isinf(t_r_previous):
        return math.inf
    return t_r_previous + swing.t_up + distance / swing.v_r + swing.t_down
