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
flake8 with the ament style (ament_flake8, our setup.cfg: 99 columns, google imports).

ament_flake8 checks files in a multiprocessing pool, whose forked workers can deadlock in a
process that earlier tests filled with DDS and PyBullet threads, so it runs in a fresh
interpreter, in the background from the session's start (test/background.py).
"""

from pathlib import Path
import subprocess
import sys

from background import Background, niced
import pytest

ROOT = Path(__file__).resolve().parent.parent
# The Python packages of the repo (chariot_gait, chariot_hw, chariot_sim, ...).
PACKAGES = sorted(p.name for p in ROOT.iterdir()
                  if (p / '__init__.py').is_file() and p.name != 'test')
CHECKED = [*PACKAGES, 'test', 'launch', 'bench', 'setup.py']
RUN = ('import sys\n'
       'from ament_flake8.main import main_with_errors\n'
       'rc, errors = main_with_errors(argv=sys.argv[1:])\n'
       'print("\\n".join(errors))\n'
       'sys.exit(rc)\n')


def run_flake8(tmp: Path) -> subprocess.CompletedProcess[str]:
    """Run ament_flake8 over the code in the checkout (``tmp`` unused: no output)."""
    # ament_flake8 walks the working directory to exclude dot- and underscore-directories.
    paths = [str(ROOT / p) for p in CHECKED if (ROOT / p).exists()]
    return subprocess.run(niced([sys.executable, '-c', RUN, '--config',
                                 str(ROOT / 'setup.cfg'), *paths]),
                          cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)


@pytest.mark.flake8
@pytest.mark.linter
@pytest.mark.background.with_args(run_flake8)
@pytest.mark.timeout(300)
def test_flake8(background: Background) -> None:
    result = background.result(run_flake8)
    assert result.returncode == 0, f'code style errors:\n{result.stdout}\n{result.stderr}'
