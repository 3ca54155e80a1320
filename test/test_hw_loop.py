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

from hw_rig import active_rig

from chariot_hw.controller import Mode
from chariot_hw.loop import ControlLoop, request_fifo


def test_cadence_and_overruns() -> None:
    calls: list[float] = []

    def step() -> None:
        calls.append(time.monotonic())
        if len(calls) == 10:
            time.sleep(0.012)          # one slow cycle: an overrun, deadlines skipped

    lines: list[str] = []
    loop = ControlLoop(step, 0.005, priority=0, log=lines.append)
    loop.start()
    time.sleep(0.5)
    loop.stop()
    assert not loop.running
    assert 'not requested' in lines[0]
    # no burst after the slow cycle, no drift: about 0.5 s / 5 ms cycles
    assert 80 <= loop.stats.cycles <= 101
    assert loop.stats.overruns >= 1
    gaps = [b - a for a, b in zip(calls[10:], calls[11:], strict=False)]
    assert min(gaps[:3]) > 0.002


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
                           log=lambda _: None, clock=time.monotonic)
        loop.run(cycles=40)
        assert loop.stats.overruns <= 2
        assert rig.ctrl.mode is Mode.SAFE and 'send failures' in rig.ctrl.reason
        assert rig.ctrl.counters.send_errors == 40 * len(rig.hw.boards)
