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
The compiled control cycle (setup.cfg ``[chariot.compiled]``, built by setup.py with mypyc).

The suite imports the sources; these tests run the golden frames of test/test_hw_frames.py
and the gait's Fig. 7 goldens through an *installed* package (compiled where mypyc is found),
so the compiled cycle is held to the same bits as the source.

They reuse the package ``make`` installed into the venv running them when that install is of
this source tree (builds.install_is_of_this_tree: every module and data file it installed has
the content of its source, and the compiled modules are the ones setup.cfg names), so ``make
test`` compiles nothing for them.  Otherwise (run by hand after editing, or without ``make
install``) they run the suite's colcon build (the ``installed_site`` fixture of conftest.py:
the ``colcon_install`` that test/test_colcon_build.py checks, built once per session).
"""

from __future__ import annotations

import json
from pathlib import Path

from builds import compiled_modules, compiling, installed, ROOT
import pytest

ROS_FREE = ('chariot_model', 'chariot_hw')


def test_the_compiled_modules_are_ros_free_sources() -> None:
    modules = compiled_modules()
    assert modules and len(set(modules)) == len(modules)
    for module in modules:
        assert (ROOT / module).is_file(), module
        assert module.split('/')[0] in ROS_FREE, f'{module}: not a ROS-free package'


@pytest.mark.timeout(600)
def test_installed_cycle_gives_the_golden_frames(tmp_path: Path,
                                                 installed_site: Path | None) -> None:
    """The installed (compiled) modules give test_hw_frames' recorded frames and snapshots."""
    names = [m[:-3].replace('/', '.') for m in compiled_modules()]
    where = installed('import importlib, json\n'
                      'print(json.dumps([importlib.import_module(n).__file__\n'
                      f'                  for n in {names!r}]))', tmp_path, installed_site)
    assert where.returncode == 0, where.stderr
    files = [Path(f) for f in json.loads(where.stdout)]
    assert all(f.parent.parent != ROOT for f in files), files    # not the sources
    if compiling():
        assert all(f.suffix == '.so' for f in files), files      # compiled where mypyc is
    check = installed(
        'import json\n'
        'from test_hw_frames import GOLDEN, scripted_run\n'
        'recorded = json.loads(GOLDEN.read_text(encoding="utf-8"))\n'
        'got = scripted_run()\n'
        'bad = [name for name in recorded if got.get(name) != recorded[name]]\n'
        'assert list(got) == list(recorded) and not bad, bad\n'
        'import chariot_hw.joints\n'
        'print("golden ok", chariot_hw.joints.__file__)\n', tmp_path, installed_site)
    assert check.returncode == 0, check.stderr[-3000:]
    assert check.stdout.startswith('golden ok') and str(files[names.index(
        'chariot_hw.joints')]) in check.stdout


@pytest.mark.timeout(600)
def test_installed_gait_gives_the_golden_fig7_runs(tmp_path: Path,
                                                   installed_site: Path | None) -> None:
    """The gait on the installed modules (feet and odometry compiled) hashes as recorded."""
    check = installed(
        'import json\n'
        'from gait_recording import GAITS, GOLDEN, record_run, run_sources\n'
        'from chariot_gait.config import load_config\n'
        'import chariot_model.feet\n'
        f'cfg = load_config({str(ROOT / "config" / "chariot3.yaml")!r})\n'
        'want = json.loads(GOLDEN.read_text(encoding="utf-8"))["runs"]\n'
        'run = dict(run_sources())["fig7"]\n'
        'bad = [g for g in GAITS if record_run(cfg, g, run)["sha256"] != '
        'want[g + "/fig7"]["sha256"]]\n'
        'assert not bad, bad\n'
        'print("golden ok", chariot_model.feet.__file__)\n', tmp_path, installed_site)
    assert check.returncode == 0, check.stderr[-3000:]
    assert check.stdout.startswith('golden ok') and ROOT / 'chariot_model' not in \
        Path(check.stdout.split()[-1]).parents


def test_installed_balance_step_gives_the_numbers_of_the_old_step(
        tmp_path: Path, installed_site: Path | None) -> None:
    """The compiled balance step (chariot_model.balance_step) gives the old step's bits."""
    check = installed(
        'from test_balance_step import test_step_gives_the_numbers_of_the_old_step as same\n'
        'import chariot_model.balance_step\n'
        'for changes in ({}, {"counterweight_max": 0.0, "trim_gain": 0.0},\n'
        '                {"accel_max": 5.0, "jerk_max": 100.0}):\n'
        '    same(changes)\n'
        'print("bits ok", chariot_model.balance_step.__file__)\n', tmp_path, installed_site)
    assert check.returncode == 0, check.stderr[-3000:]
    where = Path(check.stdout.split()[-1])
    assert check.stdout.startswith('bits ok') and ROOT / 'chariot_model' not in where.parents
    if compiling():
        assert where.suffix == '.so', where
