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

"""Plots of ``chariot-sweep``: a histogram of stall lengths and tracking per family."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from chariot_sim.plots import _pyplot, _save

Row = Mapping[str, Any]


def _series(rows: Sequence[Row]) -> dict[tuple[str, str], list[Row]]:
    groups: dict[tuple[str, str], list[Row]] = {}
    for row in rows:
        groups.setdefault((row['gait'], row['family']), []).append(row)
    return groups


def plot_stalls(rows: Sequence[Row], path: Path) -> Path:
    """Histogram of every run's longest stall [s], one series per gait and family."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(8, 4.5))
    longest = max((row['longest_stall_s'] for row in rows), default=0.0)
    bins = [i * max(longest, 0.3) / 30 for i in range(31)]
    for (gait, family), members in _series(rows).items():
        axes.hist([row['longest_stall_s'] for row in members], bins=bins, histtype='step',
                  label=f'{gait} / {family}')
    axes.axvline(1.0, color='red', linestyle='--', label='halt limit 1 s')
    axes.set_xlabel('longest stall of a run [s]')
    axes.set_ylabel('runs')
    axes.set_yscale('log')
    axes.set_title('stall lengths (speed below 1% of a nonzero command)')
    axes.legend(fontsize=7)
    figure.tight_layout()
    return _save(figure, path)


def plot_tracking(rows: Sequence[Row], path: Path) -> Path:
    """Box plots of distance and turn achieved / commanded per gait and family."""
    plt = _pyplot()
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    series = _series(rows)
    labels = [f'{gait}\n{family}' for gait, family in series]
    for axes, key, title in ((left, 'tracking_distance', 'distance achieved / commanded'),
                             (right, 'tracking_turn', 'turn achieved / commanded')):
        data = [[row[key] for row in members if row[key] is not None] or [0.0]
                for members in series.values()]
        axes.boxplot(data, tick_labels=labels)
        axes.set_title(title)
        axes.tick_params(axis='x', labelsize=7)
        axes.grid(True, axis='y', alpha=0.3)
    figure.tight_layout()
    return _save(figure, path)
