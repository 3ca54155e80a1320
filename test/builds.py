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
The package built and installed for the tests that need a build (not the source tree).

``make`` installs the package once into the venv; :func:`venv_site` tells whether the venv
running the tests holds this checkout's install (so test/test_compiled.py reuses it), and
:func:`colcon_build` is the suite's own colcon build of a copy of the checkout (the
``colcon_install`` fixture of conftest.py, once per session), which test/test_colcon_build.py
checks and test/test_compiled.py falls back to when the venv's install is not this tree's.
"""

from __future__ import annotations

import configparser
import filecmp
import importlib.util
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys

from background import niced

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = sorted(p.parent.name for p in ROOT.glob('chariot_*/__init__.py'))
# what setup.py installs beside the modules (share/chariot/...)
DATA = ('package.xml', 'config', 'launch', 'urdf')
# left out of a copy of the checkout to build from
IGNORED = ('.venv', '.git', 'build', 'install', 'log', 'out', '*.egg-info', '__pycache__',
           '.pytest_cache', '.mypy_cache', '.ruff_cache', '.hypothesis')


def compiled_modules() -> list[str]:
    """Return setup.cfg's list of compiled module files."""
    parser = configparser.ConfigParser()
    parser.read(ROOT / 'setup.cfg', encoding='utf-8')
    return parser.get('chariot.compiled', 'modules').split()


def compiling() -> bool:
    """Tell whether an install made here compiles the cycle (mypyc found, not pure Python)."""
    pure = os.environ.get('CHARIOT_PURE_PYTHON', '0') != '0'
    return importlib.util.find_spec('mypyc') is not None and not pure


def installed(code: str, cwd: Path,
              site: Path | None = None) -> subprocess.CompletedProcess[str]:
    """
    Run ``code`` with this interpreter away from the sources: the installed package.

    Run in ``cwd`` (not the checkout), with the checkout left off ``PYTHONPATH`` and the test
    helpers (test/, no package of chariot's) put on it; ``site`` (a site-packages directory
    of a build elsewhere) first, if given.
    """
    paths = [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep)
             if p and Path(p).resolve() != ROOT]
    paths = ([str(site)] if site else []) + paths + [str(ROOT / 'test')]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths))
    return subprocess.run([sys.executable, '-c', code], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def _same_files(source: Path, copy: Path, pattern: str) -> bool:
    """Tell whether ``copy`` holds exactly ``source``'s files matching ``pattern``, same bytes."""
    def names(top: Path) -> set[str]:
        return {str(p.relative_to(top)) for p in top.rglob(pattern)
                if p.is_file() and '__pycache__' not in p.parts}
    want = names(source)
    return names(copy) == want and all(
        filecmp.cmp(source / n, copy / n, shallow=False) for n in want)


def install_is_of_this_tree(site: Path, share: Path) -> bool:
    """
    Tell whether the package installed in ``site`` (its data in ``share``) is this checkout's.

    Every package's modules and the data files (package.xml, config, launch, urdf) are the
    sources' byte for byte, and the compiled modules are exactly setup.cfg's when an install
    here compiles (a pure-Python or a stale build is not this tree's).
    """
    for package in PACKAGES:
        if not _same_files(ROOT / package, site / package, '*.py'):
            return False
    for item in DATA:
        source = ROOT / item
        if source.is_file() and not filecmp.cmp(source, share / item, shallow=False):
            return False
        if source.is_dir() and not _same_files(source, share / item, '*'):
            return False
    built = {str(p.relative_to(site)).split('.')[0] + '.py'
             for package in PACKAGES for p in (site / package).rglob('*.so')}
    return built == (set(compiled_modules()) if compiling() else set())


def venv_site(tmp: Path) -> Path | None:
    """Return the site directory of the installed chariot if it is this tree's, else None."""
    where = installed('import json, sys, chariot_model\n'
                      'print(json.dumps([chariot_model.__file__, sys.prefix]))', tmp)
    if where.returncode != 0:
        return None
    module, prefix = json.loads(where.stdout)
    site = Path(module).parent.parent
    if site == ROOT or not install_is_of_this_tree(site, Path(prefix) / 'share' / 'chariot'):
        return None
    return site


def colcon_build(tmp: Path) -> Path:
    """Build a copy of the checkout with colcon in ``tmp`` (niced); return the install base."""
    src = tmp / 'src' / 'chariot'
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(*IGNORED))
    colcon = Path(sys.executable).parent / 'colcon'
    assert colcon.exists(), f'colcon not installed next to {sys.executable}'
    env = dict(os.environ, COLCON_HOME=str(tmp / 'colcon_home'))
    env.pop('COLCON_DEFAULTS_FILE', None)
    install = tmp / 'install'
    command = [str(colcon), '--log-base', str(tmp / 'log'), 'build',
               '--base-paths', str(tmp / 'src'),
               '--build-base', str(tmp / 'build'), '--install-base', str(install),
               '--event-handlers', 'console_direct+']
    result = subprocess.run(
        niced(command),
        cwd=tmp, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, (
        f'colcon build failed ({result.returncode})\nstdout:\n{result.stdout[-4000:]}'
        f'\nstderr:\n{result.stderr[-4000:]}')
    return install


def colcon_site(install: Path) -> Path:
    """Return the site-packages directory of a colcon install base."""
    sites = list((install / 'chariot' / 'lib').glob('python3*/site-packages'))
    assert len(sites) == 1, sites
    return sites[0]
