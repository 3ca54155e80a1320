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
The import direction of the layers (docs/architecture.md), read from the source with ``ast``.

Every import counts, also the ones inside functions: a layer imports only the layers below
it, nothing below chariot_ros imports rclpy or a ROS package, and no two modules import each
other (directly or round a longer loop).  The checker is tried on a small bad tree first, so
the test would notice a violation.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# layer -> the chariot packages it may import (besides itself)
ALLOWED: dict[str, set[str]] = {
    'chariot_model': set(),
    'chariot_gait': {'chariot_model'},
    'chariot_sim': {'chariot_model', 'chariot_gait'},
    'chariot_hw': {'chariot_model'},
    'chariot_hil': {'chariot_model', 'chariot_sim', 'chariot_hw'},
    'chariot_ros': {'chariot_model', 'chariot_gait', 'chariot_sim', 'chariot_hw', 'chariot_hil'},
}
ROS_TOP_LEVEL = {'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'launch', 'launch_ros',
                 'ament_index_python', 'tf2_ros', 'rosidl_runtime_py', 'lifecycle_msgs'}
ROS_PACKAGE = 'chariot_ros'


def is_ros(module: str) -> bool:
    """Tell whether ``module`` belongs to ROS (rclpy, a message or service package, ...)."""
    top = module.split('.')[0]
    return top in ROS_TOP_LEVEL or top.endswith(('_msgs', '_srvs', '_interfaces'))


def module_name(root: Path, path: Path) -> str:
    """Return the dotted module name of ``path`` under ``root``."""
    parts = list(path.relative_to(root).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def imports(path: Path) -> Iterator[tuple[int, str]]:
    """Yield (line, module) of every absolute import in a file, nested ones included."""
    tree = ast.parse(path.read_text(encoding='utf-8'), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module
            for alias in node.names:     # ``from chariot_hw import codec`` imports a module
                yield node.lineno, f'{node.module}.{alias.name}'


def import_graph(root: Path, packages: Mapping[str, set[str]]) -> dict[str, set[str]]:
    """Map every module of ``packages`` under ``root`` to the project modules it imports."""
    files = {module_name(root, p): p for package in packages
             for p in sorted((root / package).rglob('*.py'))}
    return {name: {mod for _, mod in imports(path) if mod in files and mod != name}
            for name, path in files.items()}


def violations(root: Path, allowed: Mapping[str, set[str]]) -> list[str]:
    """Return every import against the layering, as readable lines."""
    found = []
    for package, may in allowed.items():
        for path in sorted((root / package).rglob('*.py')):
            for line, module in imports(path):
                top = module.split('.')[0]
                where = f'{path.relative_to(root)}:{line}'
                if top in allowed and top != package and top not in may:
                    found.append(f'{where}: {package} imports {module}')
                if package != ROS_PACKAGE and is_ros(module):
                    found.append(f'{where}: {package} imports ROS ({module})')
    return found


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """Return the import cycles of ``graph`` (each as the modules round the loop)."""
    found: list[list[str]] = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                found.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)
    return found


def _write(root: Path, files: Mapping[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding='utf-8')


def test_the_checker_finds_bad_imports(tmp_path: Path) -> None:
    _write(tmp_path, {
        'chariot_model/__init__.py': '',
        'chariot_model/a.py': 'def f():\n    from chariot_hw import b\n',
        'chariot_model/c.py': 'import rclpy\n',
        'chariot_hw/__init__.py': '',
        'chariot_hw/b.py': 'from chariot_hw import d\n',
        'chariot_hw/d.py': 'import chariot_hw.b\nfrom std_msgs.msg import String\n',
    })
    allowed = {'chariot_model': set(), 'chariot_hw': {'chariot_model'}}
    found = violations(tmp_path, allowed)
    assert any('chariot_model/a.py:2: chariot_model imports chariot_hw' in v for v in found)
    assert any('chariot_model/c.py:1' in v and 'ROS (rclpy)' in v for v in found)
    assert any('chariot_hw/d.py:2' in v and 'ROS (std_msgs.msg)' in v for v in found)
    loops = cycles(import_graph(tmp_path, allowed))
    assert ['chariot_hw.b', 'chariot_hw.d', 'chariot_hw.b'] in loops


def test_every_package_is_a_known_layer() -> None:
    packages = {p.name for p in ROOT.iterdir() if (p / '__init__.py').is_file()
                and p.name.startswith('chariot_')}
    assert packages == set(ALLOWED), 'add the new package to ALLOWED and docs/architecture.md'


def test_layers_import_only_downward_and_no_ros_below_chariot_ros() -> None:
    found = violations(ROOT, ALLOWED)
    assert not found, '\n'.join(found)


def test_no_import_cycles() -> None:
    loops = cycles(import_graph(ROOT, ALLOWED))
    assert not loops, '\n'.join(' -> '.join(loop) for loop in loops)


@pytest.mark.parametrize('package', sorted(ALLOWED))
def test_package_docstring_says_what_it_may_import(package: str) -> None:
    doc = ast.get_docstring(ast.parse((ROOT / package / '__init__.py').read_text('utf-8')))
    assert doc is not None and ('may import' in doc.lower()), package
