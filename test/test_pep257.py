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

"""Docstring conventions (ament_pep257, the ament convention) of the Python packages."""

from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parent.parent
# The Python packages of the repo (chariot_gait, chariot_hw, chariot_sim, ...).
PACKAGES = sorted(p.name for p in ROOT.iterdir()
                  if (p / '__init__.py').is_file() and p.name != 'test')
CHECKED = PACKAGES


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257() -> None:
    paths = [str(ROOT / p) for p in CHECKED if (ROOT / p).exists()]
    rc = main(argv=paths)
    assert rc == 0, 'Found code style errors / warnings (see the captured stdout above)'
