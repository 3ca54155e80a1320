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
Static stability margin of the support polygon (Sec. 2.1, Fig. 2).

The support polygon is the convex hull of the two wheel contacts and the supporting feet; the
margin is the distance from the projection of the centre of gravity to the nearest edge,
negative when the projection lies outside.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
import itertools
import math

from chariot_model.geometry import RobotGeometry, Workspace

Point = tuple[float, float]
MAX_COMBINATIONS = 2_000_000   # worst_margin refuses grids larger than this


def _chain(points: Sequence[Point]) -> list[Point]:
    """One chain of Andrew's monotone chain: ``points`` in their order, left turns only."""
    chain: list[Point] = []
    pop, push = chain.pop, chain.append
    for p in points:
        px, py = p
        while len(chain) >= 2:
            ox, oy = chain[-2]
            ax, ay = chain[-1]
            if (ax - ox) * (py - oy) - (ay - oy) * (px - ox) > 0.0:
                break
            pop()
        push(p)
    return chain


def convex_hull(points: Iterable[Point]) -> list[Point]:
    """Counter-clockwise convex hull (Andrew's monotone chain), collinear points dropped."""
    pts = sorted(points)
    if len(pts) <= 2:
        return pts
    # the lower, then the upper chain; each ends where the other starts
    return _chain(pts)[:-1] + _chain(pts[::-1])[:-1]


def stability_margin(support: Sequence[Point], cog: Point) -> float:
    """
    Signed distance [m] from ``cog`` to the nearest edge of the hull of ``support``.

    :func:`convex_hull`'s lower and upper chains give its edges in its order, the lower chain
    left to right and then the upper one back, so the margin is taken over them without
    joining them into the hull's list (the gait asks every cycle; ``test_gait_fast_forms``
    checks it against the hull's edges).
    """
    pts = sorted(support)
    if len(pts) <= 2:
        return -math.inf
    lower, upper = _chain(pts), _chain(pts[::-1])
    if len(lower) + len(upper) < 5:  # a hull of fewer than 3 points (each chain ends where
        return -math.inf             # the other starts)
    margin = math.inf
    cx, cy = cog
    hypot = math.hypot
    ax, ay = lower[0]
    for chain in (lower, upper):     # edges hull[0] -> hull[1], ..., hull[-1] -> hull[0]
        for bx, by in chain[1:]:
            # left of a counter-clockwise edge is inside: positive distance
            dist = ((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)) / hypot(bx - ax, by - ay)
            if dist < margin:        # min(margin, dist)
                margin = dist
            ax, ay = bx, by
    return margin


def workspace_grid(ws: Workspace, count: int) -> list[Point]:
    """``count`` x ``count`` points of radius and angle spanning the sector, borders included."""
    points = []
    for i in range(count):
        r = ws.r_min + (ws.r_max - ws.r_min) * i / (count - 1)
        for j in range(count):
            phi = ws.zero_angle + ws.turn * (ws.a_min + (ws.a_max - ws.a_min) * j / (count - 1))
            points.append((ws.base_x + r * math.cos(phi), ws.base_y + r * math.sin(phi)))
    return points


def worst_margin(robot: RobotGeometry, groups: Sequence[Sequence[str]], count: int) -> float:
    """
    Return the least margin a grouped gait can reach (Fig. 2), one leg of each group up.

    Wheels plus, of every group, all legs but one, each foot anywhere in its workspace
    (sampled on :func:`workspace_grid`).  Any gait with at most one swing per group and its
    support feet inside their workspaces keeps at least this margin.
    """
    grids = {leg.name: workspace_grid(leg.workspace, count) for leg in robot.legs}
    wheels = [(0.0, 0.5 * robot.tread), (0.0, -0.5 * robot.tread)]
    cog = (robot.cog_x, robot.cog_y)
    worst = math.inf
    for swinging in itertools.product(*groups):
        support = [name for group in groups for name in group if name not in swinging]
        if count ** (2 * len(support)) > MAX_COMBINATIONS:
            raise ValueError(f'worst_margin: {len(support)} support legs on a {count}x{count} '
                             'grid is too many combinations')
        for feet in itertools.product(*(grids[name] for name in support)):
            worst = min(worst, stability_margin(wheels + list(feet), cog))
    return worst
