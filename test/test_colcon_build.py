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
colcon builds the package as ament_python and installs what `ros2 run`/launch need.

This test builds its own package (the ``colcon_install`` fixture: one colcon build of a copy
of the checkout per session, the suite's only compile under ``make test``, started in the
background when the session starts, test/background.py): what it checks is
colcon's build, which the venv's pip install by ``make`` cannot show: the executables in
``lib/chariot`` (setup.cfg's ``[install]``), the ament index resource and ``share/chariot``
(package.xml, config, launch, urdf) under colcon's install base, the site-packages the launch
files import from, and that colcon's ``setup.py build/install`` compiles the control cycle.
"""

import ast
import os
from pathlib import Path

from builds import colcon_build, colcon_site, compiled_modules, compiling
import pytest

ROOT = Path(__file__).resolve().parent.parent


def console_scripts() -> list[str]:
    """Return the executable names declared in setup.py's CONSOLE_SCRIPTS."""
    tree = ast.parse((ROOT / 'setup.py').read_text(encoding='utf-8'))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == 'CONSOLE_SCRIPTS' for t in node.targets):
            entries = ast.literal_eval(node.value)
            return [entry.split('=')[0].strip() for entry in entries]
    raise AssertionError('setup.py defines no CONSOLE_SCRIPTS list')


@pytest.mark.slow
@pytest.mark.background.with_args(colcon_build)
@pytest.mark.timeout(600)
def test_colcon_build(colcon_install: Path) -> None:
    install = colcon_install
    lib = install / 'chariot' / 'lib' / 'chariot'
    scripts = console_scripts()
    assert 'chariot-scenario' in scripts
    for name in scripts:
        exe = lib / name
        assert exe.is_file() and os.access(exe, os.X_OK), f'{exe} missing or not executable'

    share = install / 'chariot' / 'share'
    expected = [
        share / 'chariot' / 'package.xml',
        share / 'chariot' / 'config' / 'chariot3.yaml',
        share / 'chariot' / 'config' / 'chariot.rviz',           # rviz:=true of the launches
        share / 'chariot' / 'launch' / 'sim.launch.py',
        share / 'chariot' / 'launch' / 'robot.launch.py',
        share / 'ament_index' / 'resource_index' / 'packages' / 'chariot',
    ]
    expected += [share / 'chariot' / 'config' / p.name
                 for p in (ROOT / 'config').iterdir() if p.is_file()]
    expected += [share / 'chariot' / 'launch' / p.name for p in (ROOT / 'launch').glob('*.py')]
    if (ROOT / 'urdf').is_dir():
        expected += [share / 'chariot' / 'urdf' / p.name
                     for p in (ROOT / 'urdf').iterdir() if p.is_file()]
    missing = [str(p.relative_to(install)) for p in expected if not p.is_file()]
    assert not missing, 'not installed: ' + ', '.join(missing)
    # the launch files import the shared description from the installed package
    site = list((install / 'chariot' / 'lib').glob('python3*/site-packages'))
    assert site and (site[0] / 'chariot_ros' / 'bringup.py').is_file(), site
    assert site == [colcon_site(install)]
    # the control cycle compiled by mypyc where it is installed (setup.cfg [chariot.compiled])
    if compiling():
        for module in compiled_modules():
            stem = site[0] / module[:-3]
            assert list(stem.parent.glob(stem.name + '.*.so')), f'{module} not compiled'
