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


"""package.xml names every package the code imports or the launch files start (rosdep)."""

from __future__ import annotations

import ast
from pathlib import Path
import sys
import xml.etree.ElementTree as ET

from test_launch import BRINGUP, node_calls

ROOT = Path(__file__).resolve().parent.parent
# Python libraries: import name -> rosdep key (rosdistro rosdep/python.yaml)
# bitstruct is cantools' own bit packer (its errors are cantools'), installed with it
PYTHON_KEYS = {'can': 'python3-can', 'cantools': 'python3-cantools-pip',
               'bitstruct': 'python3-cantools-pip',
               'pybullet': 'python3-pybullet-pip', 'pybullet_data': 'python3-pybullet-pip',
               'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
               'matplotlib': 'python3-matplotlib', 'pytest': 'python3-pytest',
               'hypothesis': 'python3-hypothesis', 'mypy': 'python3-mypy'}
DYNAMIC = {'tf2_msgs'}            # imported by name (chariot_ros/odom_tf.py) where installed
# optional extras, imported only when asked for (chariot-sweep --ray): pip install chariot[ray]
OPTIONAL = {'ray'}


def depends(kind: str) -> set[str]:
    """Return the ``<kind>`` entries of package.xml."""
    root = ET.parse(ROOT / 'package.xml').getroot()
    return {e.text.strip() for e in root.iter(kind) if e.text}


def imported(paths: list[Path]) -> set[str]:
    """Return the top-level modules imported by the given files (absolute imports)."""
    out = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
            if isinstance(node, ast.Import):
                out |= {alias.name.split('.')[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                out.add(node.module.split('.')[0])
    return out


def needed(modules: set[str]) -> set[str]:
    """Return the keys of package.xml that the third-party ``modules`` need."""
    keys = set()
    for module in modules - set(sys.stdlib_module_names) - {'__future__'}:
        if module.startswith('chariot_'):
            continue
        keys.add(PYTHON_KEYS.get(module, module))
    return keys


def test_every_runtime_import_is_an_exec_depend() -> None:
    code = [p for pkg in ROOT.glob('chariot_*') for p in pkg.rglob('*.py')]
    code += list((ROOT / 'launch').glob('*.py'))
    missing = ((needed(imported(code)) - OPTIONAL) | DYNAMIC) - depends('exec_depend')
    assert not missing, f'exec_depend missing in package.xml: {sorted(missing)}'


def test_every_started_package_is_an_exec_depend() -> None:
    packages = {n['package'] for n in node_calls(BRINGUP)} - {'chariot'}
    assert packages == {'joy', 'teleop_twist_joy', 'robot_state_publisher', 'rviz2'}
    assert packages | {'ros2launch'} <= depends('exec_depend')


def test_every_test_import_is_a_dependency() -> None:
    local = {p.stem for p in (ROOT / 'test').glob('*.py')}
    modules = imported(list((ROOT / 'test').glob('*.py'))) - local
    declared = depends('exec_depend') | depends('test_depend')
    missing = needed(modules) - declared
    assert not missing, f'test_depend missing in package.xml: {sorted(missing)}'
