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

"""ruff check (configuration in ruff.toml) over all the Python code."""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parent.parent
# The Python packages of the repo (chariot_gait, chariot_hw, chariot_sim, ...).
PACKAGES = sorted(p.name for p in ROOT.iterdir()
                  if (p / '__init__.py').is_file() and p.name != 'test')
CHECKED = [*PACKAGES, 'test', 'launch', 'bench', 'setup.py']


@pytest.mark.linter
def test_ruff() -> None:
    paths = [p for p in CHECKED if (ROOT / p).exists()]
    result = subprocess.run(
        [sys.executable, '-m', 'ruff', 'check', '--no-cache', '--config',
         str(ROOT / 'ruff.toml'), *paths],
        cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
