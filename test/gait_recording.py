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
Exact recording of gait outputs: the runs that pin free, creep and free_va bit for bit.

Each run steps one gait of config/chariot3.yaml through the commands of one ``chariot-sweep``
family (seed 0) or the Fig. 7 profile and hashes every field of every :class:`GaitOutput`
(floats by their exact hex form, types included).  ``python test/gait_recording.py`` writes
test/data/gait_golden.json from the current code; test_gait_golden.py compares against it, so
optimisations of the gait step are proven not to change a single output bit.
"""

from __future__ import annotations

import enum
import hashlib
import json
from pathlib import Path
from typing import Any

from chariot_gait.config import ChariotConfig, load_config
from chariot_gait.gait import FreeGait, GaitOutput
from chariot_sim.profiles import CommandProfile
from chariot_sim.sweep_families import commands, FAMILIES, MODE_FAMILIES

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / 'test' / 'data' / 'gait_golden.json'
DT = 0.03            # [s] the paper's gait period
CYCLES = 400         # cycles per sweep-family run (12 s)
BLOCK = 50           # cycles per block hash (locates the first differing cycles)
GAITS = ('free', 'creep', 'free_va')
RUNS_PER_FAMILY = {'joystick': 4}   # others: 2
SAMPLED = ('fig7', 'joystick:0')    # runs whose last output row is kept readable


def canonical(value: Any) -> Any:
    """Return ``value`` as nested lists of exact strings (type-tagged, floats in hex)."""
    if isinstance(value, enum.Enum):
        return f'e:{value.value}'
    if isinstance(value, bool):
        return f'b:{value}'
    if isinstance(value, int):
        return f'i:{value}'
    if isinstance(value, float):
        return f'f:{value.hex()}'
    if isinstance(value, str):
        return f's:{value}'
    if value is None:
        return 'n'
    if isinstance(value, tuple | list):
        return [canonical(item) for item in value]
    raise TypeError(f'unexpected output value {value!r}')


def row(output: GaitOutput) -> str:
    """Return one cycle's output as one exact line of JSON."""
    return json.dumps(canonical(output), separators=(',', ':'))


def fig7_commands() -> list[tuple[float, float]]:
    """Return the Fig. 7 profile's command of every cycle of its 20 s."""
    profile = CommandProfile.builtin('paper-fig7')
    return [profile.command_at(k * DT) for k in range(round(20.0 / DT))]


def run_sources() -> list[tuple[str, list[tuple[float, float]]]]:
    """Return (name, commands) of every recorded run, per gait."""
    out = [('fig7', fig7_commands())]
    for family in FAMILIES:
        if family in MODE_FAMILIES:     # mode requests: a physics run, not the gait's alone
            continue
        for index in range(RUNS_PER_FAMILY.get(family, 2)):
            out.append((f'{family}:{index}', commands(family, 0, index, CYCLES, DT)))
    return out


def record_run(cfg: ChariotConfig, gait_name: str,
               run: list[tuple[float, float]]) -> dict[str, Any]:
    """Step a fresh ``gait_name`` through ``run``; return its hash, block hashes, last row."""
    gait = FreeGait(cfg.robot, cfg.swing, cfg.gait(gait_name))
    total = hashlib.sha256()
    block = hashlib.sha256()
    blocks: list[str] = []
    line = ''
    for k, (v, omega) in enumerate(run):
        line = row(gait.step(v, omega, DT))
        total.update(line.encode() + b'\n')
        block.update(line.encode() + b'\n')
        if (k + 1) % BLOCK == 0 or k + 1 == len(run):
            blocks.append(block.hexdigest()[:16])
            block = hashlib.sha256()
    return {'cycles': len(run), 'sha256': total.hexdigest(), 'blocks': blocks,
            'last_row': line}


def record(cfg: ChariotConfig) -> dict[str, Any]:
    """Record every gait over every run: hashes per 'gait/run', a few readable last rows."""
    runs, samples = {}, {}
    for gait_name in GAITS:
        for name, run in run_sources():
            key = f'{gait_name}/{name}'
            runs[key] = record_run(cfg, gait_name, run)
            last = runs[key].pop('last_row')
            if name in SAMPLED:
                samples[key] = json.loads(last)
    return {'runs': runs, 'samples': samples}


def main() -> None:
    """Write the golden recording of the current code."""
    cfg = load_config(ROOT / 'config' / 'chariot3.yaml')
    golden = record(cfg)
    lines = ['{"runs": {']
    lines += [f' {json.dumps(key)}: {json.dumps(value)},' for key, value in golden['runs'].items()]
    lines[-1] = lines[-1].rstrip(',')
    lines += ['}, "samples": {']
    lines += [f' {json.dumps(key)}: {json.dumps(value)},'
              for key, value in golden['samples'].items()]
    lines[-1] = lines[-1].rstrip(',')
    lines += ['}}']
    GOLDEN.write_text('\n'.join(lines) + '\n')
    print(f'wrote {GOLDEN}')


if __name__ == '__main__':
    main()
