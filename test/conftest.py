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

"""Shared fixtures: the Chariot 3 configuration, a gait runner, the suite's package builds."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from background import Background
from builds import colcon_build, colcon_site, install_is_of_this_tree, venv_site
import pytest

from chariot_gait.config import ChariotConfig, GaitParams, load_config
from chariot_gait.gait import FreeGait, GaitOutput, MIN_COMMAND

ROOT = Path(__file__).resolve().parent.parent
DT = 0.03   # [s] the paper's gait period
BACKGROUND = pytest.StashKey[Background]()


def pytest_configure(config: pytest.Config) -> None:
    """Give the session its background jobs (test/background.py)."""
    config.stash[BACKGROUND] = Background()


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Run the tests that wait for a background job last, when their jobs are done."""
    items.sort(key=lambda item: item.get_closest_marker('background') is not None)


def pytest_collection_finish(session: pytest.Session) -> None:
    """Start the background jobs of the collected tests (marked ``background.with_args(job)``)."""
    if session.config.option.collectonly:
        return
    for item in session.items:
        for mark in item.iter_markers('background'):
            session.config.stash[BACKGROUND].start(mark.args[0])


def pytest_unconfigure(config: pytest.Config) -> None:
    """Wait for a job still running; drop the jobs' files."""
    config.stash[BACKGROUND].close()


@pytest.fixture(scope='session')
def background(request: pytest.FixtureRequest) -> Background:
    """Return the session's background jobs."""
    return request.config.stash[BACKGROUND]


@pytest.fixture(scope='session')
def cfg() -> ChariotConfig:
    """Load the Chariot 3 configuration shipped in config/chariot3.yaml."""
    return load_config(ROOT / 'config' / 'chariot3.yaml')


@pytest.fixture(scope='session')
def colcon_install(background: Background) -> Path:
    """Return the install base of the session's colcon build of a copy of the checkout."""
    install: Path = background.result(colcon_build)
    return install


@pytest.fixture(scope='session')
def installed_site(request: pytest.FixtureRequest,
                   tmp_path_factory: pytest.TempPathFactory) -> Path | None:
    """
    Return None to run the venv's install (this tree's: make's), else a build's site-packages.

    The build is the session's colcon build (:func:`colcon_install`), made only when the
    venv's install is not this checkout's; it is checked to be this tree's like the venv's.
    """
    if venv_site(tmp_path_factory.mktemp('installed')) is not None:
        return None
    install: Path = request.getfixturevalue('colcon_install')
    site = colcon_site(install)
    assert install_is_of_this_tree(site, install / 'chariot' / 'share' / 'chariot'), site
    return site


@dataclass
class RunStats:
    """What a command sequence did to the gait, counted per cycle."""

    outputs: list[GaitOutput] = field(default_factory=list)
    group_violations: int = 0
    workspace_violations: int = 0
    max_swing: int = 0
    longest_halt: float = 0.0


def run_segments(cfg: ChariotConfig, params: GaitParams,
                 segments: Iterable[tuple[float, float, float]], dt: float = DT,
                 gait: FreeGait | None = None) -> RunStats:
    """Run (duration [s], v, omega) segments; count the properties the paper promises."""
    gait = gait or FreeGait(cfg.robot, cfg.swing, params)
    stats = RunStats()
    halt = 0.0
    for duration, v, omega in segments:
        for _ in range(int(round(duration / dt))):
            out = gait.step(v, omega, dt)
            stats.outputs.append(out)
            phases = {leg.name: leg.phase.value for leg in out.legs}
            for group in out.groups:
                if sum(phases[name] != 'support' for name in group.legs) > 1:
                    stats.group_violations += 1
            for leg in out.legs:
                ws = cfg.robot.leg(leg.name).workspace
                if leg.phase.value == 'support' and not ws.contains(leg.x, leg.y):
                    stats.workspace_violations += 1
            stats.max_swing = max(stats.max_swing, out.swing_count)
            commanded = abs(v) >= MIN_COMMAND or abs(omega) >= MIN_COMMAND
            halted = commanded and out.scale < 0.01
            halt = halt + dt if halted else 0.0
            stats.longest_halt = max(stats.longest_halt, halt)
    return stats
