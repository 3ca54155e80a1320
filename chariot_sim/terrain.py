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
The ground of the simulation: a plane, or a seeded heightfield of smooth random bumps.

``rough``: heights in ``[0, rough_height]``, bilinear over a seeded grid of bumps
``rough_bump`` apart, sampled every ``rough_cell`` (snapped so every bump is a vertex) on a
``rough_size`` square centred on the start.  The same seed always gives the same terrain.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from chariot_sim.params import SimParams


def terrain_heights(params: SimParams) -> tuple[np.ndarray, float]:
    """
    Return the rough terrain's heightfield (heights in [0, rough_height]) and its cell [m].

    The relief: seeded random heights on a grid of nodes about ``rough_bump`` apart across
    the ``rough_size`` square, bilinear in between.  The heightfield samples it with a whole
    number of cells per node spacing (the one nearest to ``rough_cell``), so every node is a
    vertex: a coarser collision cell keeps every bump's height and place (the relief and its
    statistics) and only leaves out interpolated vertices in between, which the collision
    triangles interpolate again.  The cell sets the collision cost: the wheels' contact tests
    run over every triangle under them.
    """
    rng = np.random.default_rng(params.terrain_seed)
    m = int(params.rough_size / params.rough_bump) + 2
    coarse = rng.random((m, m))
    spacing = params.rough_size / (m - 1)
    per_node = max(1, round(spacing / params.rough_cell))
    idx = np.arange(per_node * (m - 1) + 1) / per_node
    i0 = np.minimum(idx.astype(int), m - 2)
    f = idx - i0
    rows = coarse[i0] * (1 - f)[:, None] + coarse[i0 + 1] * f[:, None]
    grid = rows[:, i0] * (1 - f)[None, :] + rows[:, i0 + 1] * f[None, :]
    grid = (grid - grid.min()) / max(float(np.ptp(grid)), 1e-9)
    heights: np.ndarray = grid * params.rough_height
    return heights, spacing / per_node


def make_ground(p: Any, cid: int, params: SimParams) -> tuple[int, float]:
    """Create the ground in PyBullet client ``cid``; return its body id and top height."""
    if params.terrain == 'flat':
        shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        return p.createMultiBody(0, shape, physicsClientId=cid), 0.0
    heights, cell = terrain_heights(params)
    n = heights.shape[0]
    shape = p.createCollisionShape(
        p.GEOM_HEIGHTFIELD, meshScale=[cell, cell, 1.0],
        heightfieldData=heights.ravel().tolist(), numHeightfieldRows=n,
        numHeightfieldColumns=n, physicsClientId=cid)
    # PyBullet centres the heightfield's height range on the body origin.
    mid = 0.5 * (float(heights.max()) + float(heights.min()))
    body = p.createMultiBody(0, shape, basePosition=[0.0, 0.0, mid], physicsClientId=cid)
    return body, float(heights.max())
