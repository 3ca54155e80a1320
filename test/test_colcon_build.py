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

"""colcon builds the package as ament_python and installs what `ros2 run`/launch need."""

import ast
import importlib.util
import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest
from test_compiled import compiled_modules

ROOT = Path(__file__).resolve().parent.parent
IGNORED = ('.venv', '.git', 'build', 'install', 'log', 'out', '*.egg-info', '__pycache__',
           '.pytest_cache', '.mypy_cache', '.ruff_cache', '.hypothesis')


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
@pytest.mark.timeout(300)
def test_colcon_build(tmp_path: Path) -> None:
    src = tmp_path / 'src' / 'chariot'
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(*IGNORED))
    colcon = Path(sys.executable).parent / 'colcon'
    assert colcon.exists(), f'colcon not installed next to {sys.executable}'
    env = dict(os.environ, COLCON_HOME=str(tmp_path / 'colcon_home'))
    env.pop('COLCON_DEFAULTS_FILE', None)
    install = tmp_path / 'install'
    result = subprocess.run(
        [str(colcon), '--log-base', str(tmp_path / 'log'), 'build',
         '--base-paths', str(tmp_path / 'src'),
         '--build-base', str(tmp_path / 'build'), '--install-base', str(install),
         '--event-handlers', 'console_direct+'],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, (
        f'colcon build failed ({result.returncode})\nstdout:\n{result.stdout[-4000:]}'
        f'\nstderr:\n{result.stderr[-4000:]}')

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
    # the control cycle compiled by mypyc where it is installed (setup.cfg [chariot.compiled])
    if importlib.util.find_spec('mypyc') is not None and \
            os.environ.get('CHARIOT_PURE_PYTHON', '0') == '0':
        for module in compiled_modules():
            stem = site[0] / module[:-3]
            assert list(stem.parent.glob(stem.name + '.*.so')), f'{module} not compiled'
