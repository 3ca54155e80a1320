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
The suite's background jobs run once per session, also across pytest-xdist workers.

Two processes share one jobs' directory as two workers do (test/background.py): each job runs
once (in the one that starts jobs, unless the other asked first), the other waits for the lock
and reads the outcome; a failed job raises its error in both.
"""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

from background import Background

WORKER = """
import sys, time
from pathlib import Path
from background import Background
base, who = Path(sys.argv[1]), sys.argv[2]
def made(where):
    with open(base / 'runs.txt', 'a') as runs:
        runs.write(who + '\\n')
    time.sleep(1.0)
    return 'made by ' + who
def broken(where):
    assert False, 'the job failed'
jobs = Background(base, starts=who == 'gw0')
jobs.start(made)
jobs.start(broken)
print(who, jobs.result(made))
try:
    jobs.result(broken)
except AssertionError as error:
    print(who, 'raised:', error)
jobs.close()
"""


def test_two_workers_share_each_job(tmp_path: Path) -> None:
    here = str(Path(__file__).parent)
    workers = [subprocess.Popen([sys.executable, '-c', WORKER, str(tmp_path), who],
                                env={'PYTHONPATH': here, 'PATH': '/usr/bin:/bin'},
                                stdout=subprocess.PIPE, text=True)
               for who in ('gw1', 'gw0')]          # the waiting one asks first
    outputs = [w.communicate(timeout=60)[0] for w in workers]
    assert all(w.returncode == 0 for w in workers), outputs
    runs = (tmp_path / 'runs.txt').read_text().split()
    assert len(runs) == 1, runs              # once: by gw0, or by gw1 if it asked first
    for who, output in zip(('gw1', 'gw0'), outputs, strict=True):
        assert f'{who} made by {runs[0]}' in output, output
        assert f'{who} raised: the job failed' in output, output


def test_a_job_nobody_started_is_run_when_asked(tmp_path: Path) -> None:
    jobs = Background(tmp_path, starts=False)
    jobs.start(len)                          # a non-starting process queues nothing
    assert not (tmp_path / 'len.outcome').exists()

    def job(where: Path) -> str:
        return where.name

    assert jobs.result(job) == 'job'
    assert jobs.directory(job) == tmp_path / 'job'
    jobs.close()
    assert tmp_path.exists()                 # a given directory is the caller's to remove
