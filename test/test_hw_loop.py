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


"""The control thread: cadence by absolute deadlines, overruns, the SCHED_FIFO log line."""

from __future__ import annotations

import os
import time

from hw_rig import active_rig, FakeClock
import pytest

from chariot_hw.loop import ControlLoop, request_fifo
from chariot_hw.snapshot import Mode


def test_cadence_and_overruns() -> None:
    clock = FakeClock()
    start = clock.t
    calls: list[float] = []

    def step() -> None:
        calls.append(clock.t)
        if len(calls) == 10:
            clock.t += 0.012           # one slow cycle: an overrun, deadlines skipped

    lines: list[str] = []
    loop = ControlLoop(step, 0.005, priority=0, log=lines.append, clock=clock,
                       sleep=clock.sleep)
    stats = loop.run(cycles=100)
    assert 'not requested' in lines[0]
    assert stats.cycles == 100 and stats.overruns == 1
    # every cycle on the absolute grid start + k * period: no drift ...
    ticks = [(t - start) / 0.005 for t in calls]
    assert all(abs(k - round(k)) < 1e-6 for k in ticks)
    assert [round(k) for k in ticks[:10]] == list(range(1, 11))
    # ... and no burst after the slow cycle: its two missed deadlines are skipped
    assert round(ticks[10]) == 13
    assert all(round(b) - round(a) == 1 for a, b in zip(ticks[10:], ticks[11:], strict=False))


def test_thread_starts_and_stops() -> None:
    lines: list[str] = []
    loop = ControlLoop(lambda: None, 0.005, priority=0, log=lines.append)
    loop.start()
    deadline = time.monotonic() + 5.0
    while loop.stats.cycles < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    loop.stop()
    assert not loop.running
    assert loop.stats.cycles >= 3
    assert 'not requested' in lines[0]


def test_fifo_request_says_what_it_got() -> None:
    granted, line = request_fifo(1)
    assert ('SCHED_FIFO priority 1' in line) if granted else ('could NOT get' in line)
    lines: list[str] = []
    loop = ControlLoop(lambda: None, 0.005, priority=10, log=lines.append)
    loop.run(cycles=3)              # in this thread: restore the policy afterwards
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    assert 'SCHED_FIFO' in lines[0]


def test_loop_keeps_its_cadence_while_sends_fail() -> None:
    for rig in active_rig():
        rig.bus.fail = True
        loop = ControlLoop(rig.ctrl.step, rig.hw.control_period, priority=0,
                           log=lambda _: None, clock=rig.clock, sleep=rig.clock.sleep)
        start = rig.clock.t
        loop.run(cycles=40)                 # the failing sends never stop or delay the loop
        assert loop.stats.cycles == 40 and loop.stats.overruns == 0
        assert rig.clock.t - start == pytest.approx(40 * rig.hw.control_period)
        assert rig.ctrl.mode is Mode.SAFE and 'send failures' in rig.ctrl.reason
        assert rig.ctrl.counters.send_errors == 40 * len(rig.hw.boards)
