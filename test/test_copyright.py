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

"""Every Python file carries the Apache-2.0 header of docs/LICENSE_HEADER.txt.

A small stand-in for ament_copyright, which is not on PyPI.  A shebang line may come first.
"""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# The Python packages of the repo (chariot_gait, chariot_hw, chariot_sim, ...).
PACKAGES = sorted(p.name for p in ROOT.iterdir()
                  if (p / '__init__.py').is_file() and p.name != 'test')
CHECKED_DIRS = [*PACKAGES, 'test', 'launch', 'bench']
CHECKED_FILES = ['setup.py']


def python_files() -> list[Path]:
    """Return the Python files the header rule applies to."""
    files = [ROOT / f for f in CHECKED_FILES if (ROOT / f).is_file()]
    for d in CHECKED_DIRS:
        files.extend(p for p in sorted((ROOT / d).rglob('*.py')) if '__pycache__' not in p.parts)
    return files


def has_header(path: Path, header: str) -> bool:
    """Tell whether the file starts with the header, after an optional shebang line."""
    text = path.read_text(encoding='utf-8')
    if text.startswith('#!'):
        text = text.split('\n', 1)[1] if '\n' in text else ''
    return text.startswith(header)


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright() -> None:
    header = (ROOT / 'docs' / 'LICENSE_HEADER.txt').read_text(encoding='utf-8').rstrip('\n')
    header += '\n'
    files = python_files()
    assert files, 'no Python files found to check'
    bad = [str(p.relative_to(ROOT)) for p in files if not has_header(p, header)]
    assert not bad, 'missing the docs/LICENSE_HEADER.txt header:\n' + '\n'.join(bad)
