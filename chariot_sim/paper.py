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
The paper's comparisons, reproduced with the kinematic engine (``chariot-paper``).

- Fig. 7: free/creep ratio of the time-averaged restricted straight speed over 0-20 s (paper:
  3.59) and of the mean |omega| over 10-20 s (paper: 4.40);
- Fig. 3: ratio of the sustained speeds at a saturating straight command and at a saturating
  turn in place (theory: 3), averaged after a start-up window;
- Fig. 2: minimum static stability margin of both gaits (paper: equal);
- beyond the paper: the sustained speeds of the velocity-aware gait ``free_va`` and of its two
  settings alone (``lift_rule``, ``swing_path``; docs/free-gait.md, "Faster than the paper").

Prints one JSON document; ``docs/free-gait.md`` discusses the figures.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

from chariot_gait.config import ChariotConfig, GaitParams, load_config
from chariot_gait.gait import FreeGait
from chariot_model.resources import default_config_path


def run(cfg: ChariotConfig, params: GaitParams, segments: Sequence[tuple[float, float, float]],
        dt: float) -> list[tuple[float, float, float, float]]:
    """Run (duration, v, omega) segments; return (t_end, v, omega, margin) per cycle."""
    gait = FreeGait(cfg.robot, cfg.swing, params)
    rows = []
    k = 0
    for duration, v, omega in segments:
        for _ in range(int(round(duration / dt))):
            out = gait.step(v, omega, dt)
            k += 1
            rows.append((k * dt, out.v, out.omega, out.stability_margin))
    return rows


def window_mean(rows: Sequence[tuple[float, float, float, float]], column: int, start: float,
                end: float, dt: float) -> float:
    """Time average of |column| over cycles that end in (start, end]."""
    values = [abs(row[column]) for row in rows if start < row[0] - 1e-9 and row[0] <= end + 1e-9]
    return sum(values) / len(values) if values else math.nan


def compare(cfg: ChariotConfig, creep: GaitParams, free: GaitParams) -> dict[str, Any]:
    """All comparisons of the module docstring for one pair of gait settings."""
    dt = free.period
    fig7 = [(10.0, 0.25, 0.0), (10.0, 0.10, -math.radians(10.0))]
    sat_v = [(60.0, 2.0, 0.0)]
    sat_w = [(60.0, 0.0, 3.0)]
    result: dict[str, Any] = {}
    rows = {name: run(cfg, params, fig7, dt) for name, params in (('free', free),
                                                                  ('creep', creep))}
    for name in rows:
        result[f'fig7_{name}_mean_v'] = window_mean(rows[name], 1, 0.0, 20.0, dt)
        result[f'fig7_{name}_mean_abs_omega_10_20'] = window_mean(rows[name], 2, 10.0, 20.0, dt)
        result[f'fig7_{name}_min_margin_m'] = min(r[3] for r in rows[name])
    result['fig7_ratio_v'] = result['fig7_free_mean_v'] / result['fig7_creep_mean_v']
    result['fig7_ratio_omega'] = (result['fig7_free_mean_abs_omega_10_20']
                                  / result['fig7_creep_mean_abs_omega_10_20'])
    for label, seq, column in (('straight', sat_v, 1), ('turn_in_place', sat_w, 2)):
        sustained = {name: window_mean(run(cfg, params, seq, dt), column, 20.0, 60.0, dt)
                     for name, params in (('free', free), ('creep', creep))}
        result[f'sustained_{label}_free'] = sustained['free']
        result[f'sustained_{label}_creep'] = sustained['creep']
        result[f'sustained_{label}_ratio'] = sustained['free'] / sustained['creep']
    return result


def sustained(cfg: ChariotConfig, params: GaitParams) -> dict[str, float]:
    """Sustained straight speed and turn in place at a saturating command (20-60 s)."""
    dt = params.period
    return {
        'sustained_straight': window_mean(run(cfg, params, [(60.0, 2.0, 0.0)], dt), 1, 20.0,
                                          60.0, dt),
        'sustained_turn_in_place': window_mean(run(cfg, params, [(60.0, 0.0, 3.0)], dt), 2,
                                               20.0, 60.0, dt),
    }


def velocity_aware(cfg: ChariotConfig) -> dict[str, dict[str, float]]:
    """Sustained speeds of free, free_va, and of free_va's two settings one at a time."""
    free, va = cfg.gait('free'), cfg.gait('free_va')
    return {
        'free': sustained(cfg, free),
        'free_blended_swing': sustained(cfg, dataclasses.replace(
            free, swing_path='blended', blend_clearance=va.blend_clearance,
            blend_run=va.blend_run)),
        'free_va_rectangular_swing': sustained(cfg, dataclasses.replace(
            va, swing_path='rectangular')),
        'free_va': sustained(cfg, va),
    }


def main(argv: list[str] | None = None) -> int:
    """Print the comparisons as JSON, for the default settings and the paper's rules alone."""
    parser = argparse.ArgumentParser(prog='chariot-paper',
                                     description='Reproduce the comparisons of Figs. 2, 3, 7.')
    parser.add_argument('--config', type=Path, default=None, help='parameter file')
    args = parser.parse_args(argv)
    cfg = load_config(args.config or default_config_path())
    # the paper's rules alone (the creep runs them by default as well)
    report = {
        'paper': {'fig7_ratio_v': 3.59, 'fig7_ratio_omega': 4.40, 'sustained_ratio_theory': 3.0},
        'defaults': compare(cfg, cfg.gait('creep'), cfg.gait('free')),
        'paper_rules_alone': compare(
            cfg, dataclasses.replace(cfg.gait('creep'), halt_remedy='none'),
            dataclasses.replace(cfg.gait('free'), halt_remedy='none')),
    }
    if 'free_va' in cfg.gaits:
        report['velocity_aware'] = velocity_aware(cfg)
    print(json.dumps(report, indent=2, sort_keys=True))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
