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
temporary directory: the colcon build, mypy, flake8, each a process of its own) has its job
started as soon as the session has collected it (conftest.py's ``pytest_collection_finish``),
the jobs one at a time in collection order in a worker thread, while the rest of the suite
runs on: the suite keeps about one of the machine's two cores busy, the jobs the other, at a
lower priority (:func:`niced`: the nodes of the DDS tests come first when both want a core).  The
tests that wait for a job run last (``pytest_collection_modifyitems``); each waits for its
job's result (``background.result(job)``) and asserts on it as it did when it ran the job
itself.  A job reads only the checkout and writes only its own directory (mypy: its cache in
the checkout, as before), so its result depends neither on when it ran nor on the other
tests; a job no collected test named is run when first asked for.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
import tempfile
from typing import Any

Job = Callable[[Path], Any]
NICENESS = 10


def niced(argv: list[str]) -> list[str]:
    """Return a command line run at a lower scheduling priority (its children too)."""
    return ['nice', '-n', str(NICENESS), *argv]


class Background:
    """Jobs run one at a time in a worker thread, each once, each in a directory of its own."""

    def __init__(self) -> None:
        """Start the worker thread and the jobs' temporary directory."""
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix='chariot-background')
        self._tmp = tempfile.TemporaryDirectory(prefix='chariot-background-')
        self._futures: dict[Job, Future[Any]] = {}
        self._directories: dict[Job, Path] = {}

    def start(self, job: Job) -> None:
        """Queue ``job`` unless it was queued already."""
        if job not in self._futures:
            where = Path(self._tmp.name) / f'{len(self._futures)}-{job.__name__}'
            where.mkdir()
            self._directories[job] = where
            self._futures[job] = self._pool.submit(job, where)

    def directory(self, job: Job) -> Path:
        """Return the directory ``job`` runs in (queued now if it was not)."""
        self.start(job)
        return self._directories[job]

    def result(self, job: Job) -> Any:
        """Return what ``job`` returned (queued now if it was not), or raise what it raised."""
        self.start(job)
        return self._futures[job].result()

    def close(self) -> None:
        """Wait for the running job, drop the queued ones and the temporary directory."""
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._tmp.cleanup()
