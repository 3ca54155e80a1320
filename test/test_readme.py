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
README.md's shell blocks run as shown where they need no ROS install, and its claims hold.

Every ```` ```sh ```` block of the README is read.  A block is left out when one of its
commands needs what a checkout with the venv has not: a ROS 2 install (``ros2``, ``colcon``,
``rosdep``, ``source /opt/ros/...``: the workspace build, the launch lines, ``ros2 run``,
``ros2 lifecycle``; their substance is tested without ROS by test_colcon_build.py and
test_launch.py) or the robot (``sudo``, ``ip``, ``candump``: the CAN interface).  Every other
command must be one of

- ``make TARGET...``: checked with ``make -n`` (the targets exist, the recipes expand; running
  ``make demo`` or ``make test`` inside the suite would run the suite in itself), and
- ``.venv/bin/NAME ARGS``, NAME a console script of setup.py: run as shown, its entry point
  on this interpreter with the sources on ``PYTHONPATH``, in a temporary working directory
  (so relative ``--out`` paths land there), exit code 0; these run as a background job of
  the session (test/background.py).

A command of neither kind fails the test (a new block must be classified here).  Also: the
``make lint`` line names exactly mypy.ini's packages, the numbers of the README's table are
``chariot-paper``'s, and ``make demo``'s "next" lines are README commands.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import re
import shlex
import subprocess
import sys

from background import Background, niced
import pytest
from test_gait_node_units import setup_scripts

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / 'README.md'
NEEDS_ROS = {'ros2', 'colcon', 'rosdep', 'source'}
NEEDS_ROBOT = {'sudo', 'ip', 'candump'}
VENV_BIN = '.venv/bin/'


def sh_blocks() -> list[list[str]]:
    """Return the command lines of every ```sh block (comments and blank lines dropped)."""
    blocks = re.findall(r'^ *```sh\n(.*?)^ *```', README.read_text(encoding='utf-8'),
                        re.MULTILINE | re.DOTALL)
    out = []
    for block in blocks:
        lines = [line.split('  #')[0].strip() for line in block.splitlines()]
        out.append([line for line in lines if line and not line.startswith('#')])
    return out


def programs(line: str) -> list[str]:
    """Return the programs a command line runs (``a && b``: both)."""
    return [shlex.split(part)[0] for part in re.split(r'&&|\|', line) if part.strip()]


def runnable() -> list[str]:
    """Return the command lines of the blocks that need neither a ROS install nor the robot."""
    out = []
    for block in sh_blocks():
        used = {p for line in block for p in programs(line)}
        if not used & (NEEDS_ROS | NEEDS_ROBOT):
            out += block
    return out


def test_the_blocks_are_classified() -> None:
    """Every runnable line is a make line or a console script; the left-out blocks are known."""
    lines = runnable()
    scripts = setup_scripts()
    for line in lines:
        assert not re.search(r'[|&;<>`$]', line), f'{line}: a plain command, please'
        word = shlex.split(line)[0]
        assert word == 'make' or (word.startswith(VENV_BIN)
                                  and word[len(VENV_BIN):] in scripts), line
    firsts = {shlex.split(line)[0] for line in lines}
    assert {'make', VENV_BIN + 'chariot-scenario', VENV_BIN + 'chariot-paper',
            VENV_BIN + 'chariot-sweep', VENV_BIN + 'chariot-urdf'} <= firsts, firsts
    left_out = [block for block in sh_blocks() if not set(block) <= set(lines)]
    # the workspace build, the simulated robot, CAN, the robot's launch, lifecycle by hand
    assert len(left_out) == 5, left_out


def test_make_lines_expand() -> None:
    for line in runnable():
        words = shlex.split(line)
        if words[0] != 'make':
            continue
        result = subprocess.run(['make', '-n', *words[1:]], cwd=ROOT, capture_output=True,
                                text=True, timeout=60, check=False)
        assert result.returncode == 0, (line, result.stderr)
        want = {'demo': 'chariot-scenario --engine pybullet', 'test': '-m pytest test'}
        for target in words[1:]:
            assert want.get(target, '') in result.stdout, (line, result.stdout)


def run_script(line: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run a ``.venv/bin/NAME ARGS`` line: NAME's entry point, the sources on the path."""
    name, *args = shlex.split(line)
    module, function = setup_scripts()[name[len(VENV_BIN):]].split(':')
    code = (f'import sys\nfrom {module} import {function}\n'
            f'sys.argv[0] = {name!r}\nsys.exit({function}())')
    paths = [str(ROOT)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths), MPLBACKEND='Agg')
    return subprocess.run(niced([sys.executable, '-c', code, *args]), cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300, check=False)


def run_script_lines(tmp: Path) -> dict[str, subprocess.CompletedProcess[str]]:
    """Run every console-script line of the runnable blocks in ``tmp``, in order."""
    return {line: run_script(line, tmp) for line in runnable() if line.startswith(VENV_BIN)}


@pytest.mark.background.with_args(run_script_lines)
@pytest.mark.timeout(600)
def test_console_script_lines_run_as_shown(background: Background) -> None:
    """Each line exits with 0 and writes its ``--out``; run in the background (niced)."""
    results: dict[str, subprocess.CompletedProcess[str]] = background.result(run_script_lines)
    tmp = background.directory(run_script_lines)
    ran = {}
    for line, result in results.items():
        assert result.returncode == 0, (line, result.stdout[-2000:], result.stderr[-3000:])
        ran[shlex.split(line)[0][len(VENV_BIN):]] = result
        for flag, value in zip(shlex.split(line), shlex.split(line)[1:], strict=False):
            if flag == '--out':
                assert (tmp / value).exists(), line
    # the table of "The gait and the paper's results" is chariot-paper's output
    report = json.loads(ran['chariot-paper'].stdout)
    table = README.read_text(encoding='utf-8').split('| | paper | here |')[1].split('\n\n')[0]
    cells = [re.split(r'(?<!\\)\|', row)[3].strip() for row in table.strip().splitlines()[1:]]
    defaults = report['defaults']
    assert cells[0] == f'{defaults["fig7_ratio_v"]:.2f}', (cells, defaults)
    assert cells[1] == f'{defaults["fig7_ratio_omega"]:.2f}', (cells, defaults)
    assert cells[2] == (f'{defaults["sustained_straight_ratio"]:.2f} / '
                        f'{defaults["sustained_turn_in_place_ratio"]:.2f}'), (cells, defaults)
    assert cells[3] == (f'{defaults["fig7_free_min_margin_m"]:.3f} / '
                        f'{defaults["fig7_creep_min_margin_m"]:.3f} m'), (cells, defaults)


def test_make_lint_line_names_mypys_packages() -> None:
    text = README.read_text(encoding='utf-8')
    line = text[text.index('- `make lint`'):].split('\n- ')[0]
    named = set(re.findall(r'`(chariot_\w+)`', line))
    ini = (ROOT / 'mypy.ini').read_text(encoding='utf-8')
    files = re.search(r'^files = (.*)$', ini, re.MULTILINE)
    assert files is not None
    assert named == {f.strip() for f in files.group(1).split(',')}, named


def test_demo_prints_readme_commands() -> None:
    makefile = (ROOT / 'Makefile').read_text(encoding='utf-8')
    recipe = makefile[makefile.index('\ndemo:'):].split('\n\n')[0]
    shown = [line.split('"')[1].split('  #')[0].strip() for line in recipe.splitlines()
             if line.startswith('\t@echo "  ')]
    text = README.read_text(encoding='utf-8').replace('\n', ' ')
    assert len(shown) >= 4, recipe
    for command in shown:
        command = command.replace('$(VENV)/', '.venv/')
        assert command in text or ' '.join(command.split()) in ' '.join(text.split()), command
    assert any('ros2 launch' in c for c in shown) and any('chariot-paper' in c for c in shown)
    assert any('chariot-sweep' in c for c in shown)
