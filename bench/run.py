#!/usr/bin/env python3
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

"""Run every bench/bench_*.py script in turn and print its output (`make bench`)."""

from pathlib import Path
import subprocess
import sys


def main() -> int:
    """Run the benchmarks; return non-zero if any of them failed."""
    here = Path(__file__).resolve().parent
    scripts = sorted(here.glob('bench_*.py'))
    if not scripts:
        print(f'no benchmarks (bench_*.py) in {here}')
        return 0
    failed = []
    for script in scripts:
        print(f'=== {script.name}', flush=True)
        result = subprocess.run([sys.executable, str(script)], cwd=here.parent)
        if result.returncode != 0:
            failed.append(script.name)
            print(f'--- {script.name} exited with {result.returncode}', flush=True)
    if failed:
        print('failed: ' + ', '.join(failed))
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
