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
Static typing of every ROS-free package (all but chariot_ros; configuration in mypy.ini).

mypy runs in a process of its own, in the background from the session's start
(test/background.py).
"""

from pathlib import Path
import subprocess
import sys

from background import Background, niced
import pytest

ROOT = Path(__file__).resolve().parent.parent
ROS_FREE = sorted(p.name for p in ROOT.iterdir() if (p / '__init__.py').is_file()
                  and p.name.startswith('chariot_') and p.name != 'chariot_ros')


def run_mypy(tmp: Path) -> subprocess.CompletedProcess[str]:
    """Run mypy over the ROS-free packages in the checkout (``tmp`` unused: no output)."""
    return subprocess.run(
        niced([sys.executable, '-m', 'mypy', '--config-file', str(ROOT / 'mypy.ini'),
               *(str(ROOT / p) for p in ROS_FREE)]),
        cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)


@pytest.mark.linter
@pytest.mark.background.with_args(run_mypy)
@pytest.mark.timeout(300)
def test_mypy(background: Background) -> None:
    assert 'chariot_model' in ROS_FREE and 'chariot_hw' in ROS_FREE
    result = background.result(run_mypy)
    assert result.returncode == 0, result.stdout + result.stderr
