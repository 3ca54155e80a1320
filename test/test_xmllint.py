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

"""Well-formed XML everywhere, and a package.xml with the format-3 essentials.

A stand-in for ament_xmllint, which is not on PyPI (no schema validation: the schema would
have to be downloaded).
"""

from pathlib import Path
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parent.parent
SKIPPED_DIRS = {'.venv', 'build', 'install', 'log', 'out', '.git', '__pycache__'}


def xml_files() -> list[Path]:
    """Return the repository's .xml/.urdf/.xacro/.sdf files outside build products."""
    found = []
    for path in sorted(ROOT.rglob('*')):
        rel = path.relative_to(ROOT)
        if any(part in SKIPPED_DIRS or part.startswith('.') for part in rel.parts[:-1]):
            continue
        if path.is_file() and path.suffix in ('.xml', '.urdf', '.xacro', '.sdf', '.launch'):
            found.append(path)
    return found


@pytest.mark.linter
@pytest.mark.xmllint
def test_xml_well_formed() -> None:
    files = xml_files()
    assert ROOT / 'package.xml' in files
    errors = []
    for path in files:
        try:
            ET.parse(path)
        except ET.ParseError as exc:
            errors.append(f'{path.relative_to(ROOT)}: {exc}')
    assert not errors, 'malformed XML:\n' + '\n'.join(errors)


@pytest.mark.linter
@pytest.mark.xmllint
def test_package_xml_format3() -> None:
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.tag == 'package'
    assert root.get('format') == '3'

    def texts(tag: str) -> list[str]:
        return [(e.text or '').strip() for e in root.findall(tag)]

    assert texts('name') == ['chariot']
    version = texts('version')
    assert len(version) == 1 and all(p.isdigit() for p in version[0].split('.')), version
    assert len(version[0].split('.')) == 3, version
    assert texts('description') and texts('description')[0]
    maintainers = root.findall('maintainer')
    assert maintainers and all(m.get('email') and (m.text or '').strip() for m in maintainers)
    assert texts('license') == ['Apache-2.0']
    assert 'ament_python' in texts('buildtool_depend')
    exec_deps = set(texts('exec_depend')) | set(texts('depend'))
    for dep in ('rclpy', 'std_msgs', 'geometry_msgs', 'sensor_msgs', 'python3-numpy',
                'python3-yaml'):
        assert dep in exec_deps, f'missing exec_depend {dep}'
    test_deps = set(texts('test_depend'))
    for dep in ('ament_flake8', 'ament_pep257', 'python3-pytest'):
        assert dep in test_deps, f'missing test_depend {dep}'
    assert [(e.text or '').strip() for e in root.findall('export/build_type')] == [
        'ament_python']
