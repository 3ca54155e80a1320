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
Slow self-contained checks of the suite, started in the background when the session starts.

A test marked ``@pytest.mark.background.with_args(job)`` (``job``: a function of a fresh
directory: the colcon build, mypy, flake8, each a process of its own) has its job started as
soon as the session has collected it (conftest.py's ``pytest_collection_finish``), the jobs one
at a time in collection order in a worker thread, while the rest of the suite runs on, at a
lower priority (:func:`niced`: the tests' own processes come first when both want a core).
The tests that wait for a job run last (``pytest_collection_modifyitems``); each waits for its
job's result (``background.result(job)``) and asserts on it as it did when it ran the job
itself.  A job reads only the checkout and writes only its own directory (mypy: its cache in
the checkout, as before), so its result depends neither on when it ran nor on the other
tests; a job no collected test named is run when first asked for.

Under pytest-xdist (``make test`` runs two workers) the jobs still run once per session: the
controller makes the jobs' directory and hands it to the workers (``pytest_configure_node``);
the first worker (``gw0``) starts them, and every job runs under an exclusive file lock and
leaves its outcome (what it returned or raised, pickled) beside its directory, so a worker that
asks for a job waits for the lock and reads the outcome, or runs the job itself if nobody had
(:meth:`Background.result`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
import fcntl
from pathlib import Path
import pickle
import subprocess
import tempfile
from typing import Any

Job = Callable[[Path], Any]
NICENESS = 10


def niced(argv: list[str]) -> list[str]:
    """Return a command line run at a lower scheduling priority (its children too)."""
    return ['nice', '-n', str(NICENESS), *argv]


@contextmanager
def locked(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``path`` (created if missing), across processes."""
    with open(path, 'a+b') as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class Background:
    """
    Jobs run one at a time in a worker thread, each once per session, each in its directory.

    ``base``: the session's jobs' directory, shared by the xdist workers (default: a temporary
    directory of this process, removed by :meth:`close`); ``starts``: whether this process
    starts the collected jobs (the one process, or xdist's first worker).
    """

    def __init__(self, base: Path | None = None, starts: bool = True) -> None:
        """Start the worker thread; make the jobs' temporary directory unless given one."""
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix='chariot-background')
        self._tmp = None if base else tempfile.TemporaryDirectory(prefix='chariot-background-')
        self.base = base or Path(self._tmp.name)     # type: ignore[union-attr]
        self.starts = starts
        self._futures: dict[Job, Future[Any]] = {}

    def start(self, job: Job) -> None:
        """Queue ``job`` unless it was queued already (only in the process that starts jobs)."""
        if self.starts and job not in self._futures:
            self._futures[job] = self._pool.submit(self._outcome, job)

    def directory(self, job: Job) -> Path:
        """Return the directory ``job`` runs in."""
        return self.base / job.__name__

    def result(self, job: Job) -> Any:
        """Return what ``job`` returned, or raise what it raised (run now if nobody had)."""
        future = self._futures.get(job)
        ok, value = future.result() if future is not None else self._outcome(job)
        if not ok:
            raise value
        return value

    def _outcome(self, job: Job) -> tuple[bool, Any]:
        """Run ``job`` unless a process of the session did; return (returned?, value)."""
        where = self.directory(job)
        record = where.with_suffix('.outcome')
        with locked(where.with_suffix('.lock')):
            if not record.exists():
                where.mkdir(exist_ok=True)
                try:
                    outcome: tuple[bool, Any] = (True, job(where))
                except (AssertionError, OSError, subprocess.SubprocessError) as error:
                    outcome = (False, error)
                record.write_bytes(pickle.dumps(outcome))
            loaded: tuple[bool, Any] = pickle.loads(record.read_bytes())
            return loaded

    def close(self) -> None:
        """Wait for the running job, drop the queued ones and the temporary directory."""
        self._pool.shutdown(wait=True, cancel_futures=True)
        if self._tmp is not None:
            self._tmp.cleanup()
