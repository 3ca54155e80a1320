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

"""Static typing of every ROS-free package (all but chariot_ros; configuration in mypy.ini)."""

from pathlib import Path

from mypy import api
import pytest

ROOT = Path(__file__).resolve().parent.parent
ROS_FREE = sorted(p.name for p in ROOT.iterdir() if (p / '__init__.py').is_file()
                  and p.name.startswith('chariot_') and p.name != 'chariot_ros')


@pytest.mark.linter
@pytest.mark.timeout(300)
def test_mypy(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    assert 'chariot_model' in ROS_FREE and 'chariot_hw' in ROS_FREE
    stdout, stderr, status = api.run(
        ['--config-file', str(ROOT / 'mypy.ini'), *(str(ROOT / p) for p in ROS_FREE)])
    assert status == 0, stdout + stderr
