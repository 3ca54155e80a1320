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
import os
from pathlib import Path
from typing import Any

from background import Background
from builds import colcon_build, colcon_site, install_is_of_this_tree, venv_site
import pytest
from ros_helpers import DOMAIN_OFFSET_VARIABLE, shifted_domain

from chariot_gait.config import ChariotConfig, GaitParams, load_config
from chariot_gait.gait import FreeGait, GaitOutput, MIN_COMMAND

ROOT = Path(__file__).resolve().parent.parent
DT = 0.03   # [s] the paper's gait period
BACKGROUND = pytest.StashKey[Background]()
BACKGROUND_INPUT = 'chariot_background'   # the workerinput key of the jobs' directory
WORKER_DOMAIN_SHIFT = 116                  # half of the 232 domains (ros_helpers)


def pytest_configure(config: pytest.Config) -> None:
    """
    Give the session its background jobs (test/background.py); set an xdist worker's domains.

    Under pytest-xdist the controller's jobs' directory is every worker's, and worker ``gwN``
    shifts every test's ROS_DOMAIN_ID (:func:`ros_helpers.shifted_domain`) by N x
    :data:`WORKER_DOMAIN_SHIFT`, so that two workers running DDS tests at once never share a
    domain (the tests' nominal domains, 57..171, must stay within a window of 116).
    """
    workerinput = getattr(config, 'workerinput', None)
    if workerinput is None:
        config.stash[BACKGROUND] = Background()
        if config.pluginmanager.hasplugin('xdist'):
            config.pluginmanager.register(XdistController(config.stash[BACKGROUND]))
        return
    index = int(workerinput['workerid'].removeprefix('gw'))
    offset = int(os.environ.get(DOMAIN_OFFSET_VARIABLE, '0') or '0') + index * WORKER_DOMAIN_SHIFT
    os.environ[DOMAIN_OFFSET_VARIABLE] = str(offset)
    os.environ['ROS_DOMAIN_ID'] = str(shifted_domain(int(os.environ.get('ROS_DOMAIN_ID', '0'))))
    config.stash[BACKGROUND] = Background(Path(workerinput[BACKGROUND_INPUT]),
                                          starts=index == 0)


class XdistController:
    """The xdist controller's hook: hand the jobs' directory to every worker."""

    def __init__(self, background: Background) -> None:
        """Hand ``background``'s directory on."""
        self.background = background

    def pytest_configure_node(self, node: Any) -> None:
        """Give a worker the session's jobs' directory."""
        node.workerinput[BACKGROUND_INPUT] = str(self.background.base)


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
