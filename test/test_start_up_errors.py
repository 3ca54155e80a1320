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
Start-up errors of every executable: one clear line and a non-zero exit, no traceback.

A missing or malformed ``--params-file``, ``-p foo`` (rclpy's RCLError at init), a string for
a number, a file that is not UTF-8 and a duplicated YAML key (chariot_model.params_file, which
rcl would resolve silently to the last value), in the four node executables and chariot-run.
"""

from __future__ import annotations

from pathlib import Path
import subprocess

import pytest
from ros_helpers import CONFIG, node_command, node_env, ROOT, shifted_domain

from chariot_ros.run import main as run_main

DOMAIN_ID = shifted_domain(82)
MODULES = ('chariot_ros.gait_node', 'chariot_ros.sim_node', 'chariot_ros.bridge_node',
           'chariot_ros.hil_node')


def bad_files(tmp: Path) -> dict[str, tuple[Path, str]]:
    """Write the bad parameter files; return name -> (path, expected text)."""
    text = CONFIG.read_text(encoding='utf-8')
    latin = tmp / 'latin.yaml'
    latin.write_bytes(text.replace('# Chariot 3', '# Chariot 3 caf\u00e9', 1).encode('latin-1'))
    dup = tmp / 'dup.yaml'
    dup.write_text(text.replace('    gait_period: 0.03', '    gait_period: 0.03\n'
                                '    gait_period: 0.05', 1), encoding='utf-8')
    word = tmp / 'word.yaml'
    word.write_text(text.replace('      mass: 65.0 ', '      mass: heavy ', 1), encoding='utf-8')
    broken = tmp / 'broken.yaml'
    broken.write_text('gait:\n  ros__parameters:\n    a: [1, 2\n', encoding='utf-8')
    return {'missing': (tmp / 'nowhere.yaml', 'nowhere.yaml: No such file'),
            'not-utf8': (latin, 'is not UTF-8 text'),
            'duplicated': (dup, "key 'gait_period' given twice"),
            'malformed': (broken, 'broken.yaml is not valid YAML'),
            'string for a number': (word, "parameter 'robot.mass' to 'heavy'")}


@pytest.mark.parametrize('module', MODULES)
def test_bad_ros_arguments_one_line_exit_1(module: str, tmp_path: Path) -> None:
    cases = [(node_command(params_file=path, module=module), needle)
             for path, needle in bad_files(tmp_path).values()]
    cases.append((node_command('-p', 'foo', module=module),
                  "Couldn't parse parameter override rule: '-p foo'"))
    # the cases are independent processes, started together (each reads its own file)
    running = [(subprocess.Popen(command, cwd=ROOT, env=node_env(DOMAIN_ID), text=True,
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT), needle)
               for command, needle in cases]
    try:
        for popen, needle in running:
            output, _ = popen.communicate(timeout=60)
            command = popen.args
            assert popen.returncode == 1, (command, output)
            assert needle in output, (command, output)
            assert 'Traceback' not in output, (command, output)
            errors = [line for line in output.splitlines() if 'invalid' in line]
            assert len(errors) == 1, output
    finally:
        for popen, _ in running:
            if popen.poll() is None:
                popen.kill()
                popen.wait()


def test_chariot_run_bad_files_one_line_exit_2(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    for name in ('not-utf8', 'duplicated'):
        path, needle = bad_files(tmp_path)[name]
        assert run_main(['chariot-run', '--params-file', str(path), 'gait']) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith('chariot-run: error: ') and needle in err[0]
