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
The momentary trajectory exactly as chariot_gait.trajectory computed it before issue 12b.

Kept as the oracle of test_gait_golden.py: the optimised routine must return the very same
Trajectory (every float bit) for any point and direction, not only on the recorded runs.
"""

from __future__ import annotations

from collections.abc import Callable
import math

from chariot_gait.trajectory import (_EPS_PARAM, _LINE_SPAN, Direction, make_trajectory,
                                     path_speed, Trajectory, TWO_PI)
from chariot_model.geometry import Workspace


def _ref_circle_crossings(ws: Workspace, ox: float, oy: float, rho: float) -> list[float]:
    """Return the angles about O where the circle (O, rho) meets the workspace's border lines."""
    angles: list[float] = []
    bx, by = ws.base_x - ox, ws.base_y - oy
    d = math.hypot(bx, by)
    beta = math.atan2(by, bx)
    for r in (ws.r_min, ws.r_max):
        if d > 0.0 and abs(rho - r) < d < rho + r:
            gamma = math.acos(max(-1.0, min(1.0, (rho * rho - r * r + d * d) / (2 * d * rho))))
            angles.extend((beta + gamma, beta - gamma))
    for a in (ws.a_min, ws.a_max):
        phi = ws.zero_angle + ws.turn * a
        ux, uy = math.cos(phi), math.sin(phi)
        half_b = bx * ux + by * uy
        disc = half_b * half_b - (bx * bx + by * by - rho * rho)
        if disc > 0.0:
            root = math.sqrt(disc)
            for t in (-half_b + root, -half_b - root):
                angles.append(math.atan2(by + t * uy, bx + t * ux))
    return angles


def _ref_line_crossings(ws: Workspace, px: float, py: float, dx: float) -> list[float]:
    """Return the distances along x = px + dx * s, y = py where the line meets the border lines."""
    params: list[float] = []
    wx, wy = px - ws.base_x, py - ws.base_y
    for r in (ws.r_min, ws.r_max):
        half_b = wx * dx
        disc = half_b * half_b - (wx * wx + wy * wy - r * r)
        if disc > 0.0:
            root = math.sqrt(disc)
            params.extend((-half_b + root, -half_b - root))
    for a in (ws.a_min, ws.a_max):
        phi = ws.zero_angle + ws.turn * a
        ux, uy = math.cos(phi), math.sin(phi)
        denom = dx * uy        # cross(d, u) with d = (dx, 0)
        if denom != 0.0:
            params.append((-wx * uy + wy * ux) / denom)   # cross(B - P, u) / cross(d, u)
    return params


def _ref_walk(breaks: list[float], inside_at: Callable[[float], bool]) -> float:
    """Follow the path from u = 0 across ``breaks`` while it stays inside; return the end."""
    prev = 0.0
    for u in breaks:
        if not inside_at(0.5 * (prev + u)):
            break
        prev = u
    return prev


def reference_trajectory(ws: Workspace, direction: Direction,
                         x: float, y: float) -> Trajectory:
    """Compute the momentary trajectory as before the optimisation (e45cbcc): the oracle."""
    speed = path_speed(direction, x, y)
    if direction.turning:
        ox, oy = 0.0, direction.centre_y
        rho = math.hypot(x - ox, y - oy)
        sense = -1.0 if direction.omega > 0.0 else 1.0   # ground turns against the body
        if rho <= 1e-12:
            return make_trajectory(x, y, True, ox, oy, 0.0, 0.0, sense, 0.0, 0.0, 0.0)
        alpha0 = math.atan2(y - oy, x - ox)
        cross = sorted({(sense * (a - alpha0)) % TWO_PI
                        for a in _ref_circle_crossings(ws, ox, oy, rho)})
        cross = [u for u in cross if _EPS_PARAM < u < TWO_PI - _EPS_PARAM]

        def inside_at(u: float) -> bool:
            a = alpha0 + sense * u
            return ws.contains(ox + rho * math.cos(a), oy + rho * math.sin(a))

        forward = cross + [TWO_PI]
        backward = [u - TWO_PI for u in reversed(cross)] + [-TWO_PI]
        u_r = _ref_walk(forward, inside_at)
        u_q = 0.0 if u_r >= TWO_PI else _ref_walk(backward, inside_at)
        return make_trajectory(x, y, True, ox, oy, rho, alpha0, sense, speed, u_q, u_r)
    sense = -1.0 if direction.v > 0.0 else 1.0            # ground runs against the body
    params = sorted(_ref_line_crossings(ws, x, y, sense))

    def inside_line(s: float) -> bool:
        return ws.contains(x + sense * s, y)

    forward = [s for s in params if _EPS_PARAM < s < _LINE_SPAN] + [_LINE_SPAN]
    backward = [s for s in reversed(params) if -_LINE_SPAN < s < -_EPS_PARAM] + [-_LINE_SPAN]
    u_r = _ref_walk(forward, inside_line)
    u_q = _ref_walk(backward, inside_line)
    return make_trajectory(x, y, False, 0.0, 0.0, 0.0, 0.0, sense, speed, u_q, u_r)
