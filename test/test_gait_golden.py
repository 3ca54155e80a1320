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

from gait_recording import BLOCK, canonical, DT, GAITS, GOLDEN, record_run, row, run_sources
import pytest

from chariot_gait.config import ChariotConfig
from chariot_gait.gait import FreeGait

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
