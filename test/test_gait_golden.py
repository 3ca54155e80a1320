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
Bit-for-bit identity of the gait outputs with the golden recording (test/data/gait_golden.json).

The recording was made from the code before the gait step was optimised (issue 12, p99 of the
joystick family); every GaitOutput field of free, creep and free_va over the sweep's families
and the Fig. 7 profile must stay exactly as recorded.  Regenerate it only for an intended
change of behaviour: ``python test/gait_recording.py``.
"""

from __future__ import annotations

import json
import math
import random

from gait_recording import BLOCK, canonical, DT, GAITS, GOLDEN, record_run, row, run_sources
import pytest
from reference_trajectory import reference_trajectory

from chariot_gait.config import ChariotConfig
from chariot_gait.gait import FreeGait
from chariot_gait.trajectory import (_inside, Direction, landing_point,
                                     momentary_trajectory, workspace_border)

GOLDEN_DATA = json.loads(GOLDEN.read_text())
SOURCES = dict(run_sources())


def test_the_recording_covers_every_gait_and_run() -> None:
    """Every gait has a recorded hash for the Fig. 7 profile and every sweep family's runs."""
    assert set(GOLDEN_DATA['runs']) == {f'{g}/{name}' for g in GAITS for name in SOURCES}


def test_canonical_form_is_exact() -> None:
    """The hashed form tells -0.0 from 0.0, 1 from 1.0 and the last bit of a float."""
    assert canonical(-0.0) != canonical(0.0)
    assert canonical(1) != canonical(1.0)
    assert canonical(0.1 + 0.2) != canonical(0.3)
    assert canonical(float('inf')) != canonical(float('nan'))


@pytest.mark.parametrize('key', sorted(GOLDEN_DATA['runs']))
def test_outputs_match_the_golden_recording(cfg: ChariotConfig, key: str) -> None:
    """Every output field of every cycle of the run hashes as recorded."""
    gait_name, name = key.split('/')
    got = record_run(cfg, gait_name, SOURCES[name])
    want = GOLDEN_DATA['runs'][key]
    assert got['cycles'] == want['cycles']
    if got['sha256'] != want['sha256']:
        block = next(i for i, (a, b) in enumerate(zip(got['blocks'], want['blocks'],
                                                      strict=True)) if a != b)
        pytest.fail(f'{key}: outputs differ from the recording, first in cycles '
                    f'{block * BLOCK}..{block * BLOCK + BLOCK - 1}')


@pytest.mark.parametrize('key', sorted(GOLDEN_DATA['samples']))
def test_sample_rows_match(cfg: ChariotConfig, key: str) -> None:
    """The readable last rows of the sampled runs are equal field by field."""
    gait_name, name = key.split('/')
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait(gait_name))
    for v, omega in SOURCES[name]:
        output = gait.step(v, omega, DT)
    assert json.loads(row(output)) == GOLDEN_DATA['samples'][key]


def test_border_containment_is_workspace_contains(cfg: ChariotConfig) -> None:
    """The trajectory's inline containment answers exactly as Workspace.contains, borders too."""
    rng = random.Random(12)
    for leg in cfg.robot.legs:
        ws = leg.workspace
        border = workspace_border(ws)
        for k in range(4000):
            r = rng.choice([ws.r_min, ws.r_max, rng.uniform(0.0, 1.5 * ws.r_max)])
            r += rng.choice([0.0, 1e-6, -1e-6, 1e-7 * rng.uniform(-20.0, 20.0)])
            a = rng.choice([ws.a_min, ws.a_max, rng.uniform(-math.pi, math.pi)])
            a += rng.choice([0.0, 1e-6, -1e-6, 1e-7 * rng.uniform(-20.0, 20.0)])
            phi = ws.zero_angle + ws.turn * a
            x, y = ws.base_x + r * math.cos(phi), ws.base_y + r * math.sin(phi)
            assert _inside(border, x, y) == ws.contains(x, y), (leg.name, k, x, y)


def test_landing_point_is_the_entry_of_the_centre_trajectory(cfg: ChariotConfig) -> None:
    """landing_point's shortcut gives exactly point_at(0) of the centre's trajectory."""
    rng = random.Random(7)
    for _ in range(500):
        direction = Direction.of(rng.uniform(-1.0, 1.0), rng.choice([0.0, rng.uniform(-1, 1)]))
        for leg in cfg.robot.legs:
            ws = leg.workspace
            want = momentary_trajectory(ws, direction, *ws.centre).point_at(0.0)
            assert canonical(landing_point(ws, direction)) == canonical(want)


def test_trajectories_equal_the_pre_optimisation_routine(cfg: ChariotConfig) -> None:
    """Every field of momentary_trajectory is bit for bit the old routine's, anywhere."""
    rng = random.Random(3)
    for k in range(3000):
        v = rng.choice([0.0, rng.uniform(-1.0, 1.0)])
        omega = rng.choice([0.0, rng.uniform(-1.5, 1.5), 1e-5 * rng.uniform(-1.0, 1.0)])
        if v == 0.0 and omega == 0.0:
            continue
        direction = Direction.of(v, omega)
        for leg in cfg.robot.legs:
            ws = leg.workspace
            x = ws.base_x + rng.uniform(-1.2, 1.2) * ws.r_max
            y = ws.base_y + rng.uniform(-1.2, 1.2) * ws.r_max
            if k % 3 == 0:
                x, y = ws.centre
            got = momentary_trajectory(ws, direction, x, y)
            want = reference_trajectory(ws, direction, x, y)
            assert canonical(tuple(got)) == canonical(tuple(want)), (k, leg.name, x, y)


def test_trajectories_from_border_points_equal_the_pre_optimisation_routine(
        cfg: ChariotConfig) -> None:
    """From x_d and points a micrometre about it (feet on a border): bit for bit the old one."""
    rng = random.Random(11)
    for k in range(1500):
        direction = Direction.of(rng.uniform(-1.0, 1.0), rng.choice([0.0, rng.uniform(-2, 2)]))
        other = Direction.of(rng.uniform(-1.0, 1.0), rng.uniform(-2.0, 2.0))
        for leg in cfg.robot.legs:
            ws = leg.workspace
            x, y = landing_point(ws, direction)
            x += rng.choice([0.0, 1e-6, -1e-6, 1e-7 * rng.uniform(-20.0, 20.0)])
            y += rng.choice([0.0, 1e-6, -1e-6, 1e-7 * rng.uniform(-20.0, 20.0)])
            for d in (direction, other):
                got = momentary_trajectory(ws, d, x, y)
                want = reference_trajectory(ws, d, x, y)
                assert canonical(tuple(got)) == canonical(tuple(want)), (k, leg.name, x, y)
