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
The bridge's fault checks, run once per control cycle (ROS-free); docs/hardware.md lists them.

:class:`BusHealth` collects what the frame reader and the sender see of the bus (error
frames, bus-off, failed sends); :func:`check_faults` turns that, the boards' liveness and
fault bits, and the age of the foot targets into the reasons that latch the safe state.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import can

from chariot_hw.boards import Board, fault_bits
from chariot_hw.config import HwConfig
from chariot_hw.intake import TargetSet
from chariot_hw.safe_state import Fault

CAN_ERR_BUSOFF = 0x40            # SocketCAN error class bit of bus-off (linux/can/error.h)
_STATE_NAMES = {state: state.name.lower() for state in can.BusState}   # as published


@dataclass
class BusHealth:
    """What the cycle saw of the bus itself."""

    error_this_cycle: bool = False
    error_cycles: int = 0        # consecutive cycles with error frames
    bus_off: bool = False
    send_failures: int = 0       # consecutive failed sends

    def clear(self) -> None:
        """Forget the bus faults (activation, reset)."""
        self.error_cycles, self.bus_off, self.send_failures = 0, False, 0

    def error_frame(self, arbitration_id: int) -> None:
        """Note an error frame (bus-off by its SocketCAN error class)."""
        self.error_this_cycle = True
        if arbitration_id & CAN_ERR_BUSOFF:
            self.bus_off = True

    def state_name(self, bus: can.BusABC) -> str:
        """Return the bus state as published (``bus-off``, ``active``, ...)."""
        if self.bus_off:
            return 'bus-off'
        state = getattr(bus, 'state', can.BusState.ACTIVE)
        name = _STATE_NAMES.get(state)        # the names of python-can's states, made once
        return name if name is not None else state.name.lower()


def check_faults(config: HwConfig, boards: Sequence[Board], health: BusHealth,
                 bus: can.BusABC, clearing: bool, targets: TargetSet | None,
                 armed_at: float, active: bool, now: float, target_issue: str = '',
                 source_fault: str = '') -> list[Fault]:
    """
    Return the faults found this cycle (empty: none), each saying if the angles are trusted.

    Per board (each fault confined to its board, :attr:`Fault.board`): no valid feedback for
    ``feedback_timeout_cycles`` (lost; the malformed frames meanwhile named), the same
    feedback frame ``frozen_cycles`` times in a row while its drivers are enabled (frozen),
    feedback missing or malformed in more than ``drop_limit`` of the cycles (a moving average
    over ``drop_window_cycles``; a frame that comes a cycle late is not missing), an encoder
    jump (found by the reader) and the fault bits, which count once the clear-faults cycles
    after an activation are over.  The feedback of a
    lost or frozen board, or after an encoder jump or fault, is not trusted.  Then the bus
    (bus-off, error frames, failed sends: untrusted, the whole robot) and the targets, stale
    only once some arrived since the activation (the legs hold until then).  Every board's
    run of healthy cycles (fresh, intact, a new frame, no jump, no driver or encoder bit) is
    counted for its rejoining (a cycle whose frame comes late, in the next cycle, neither
    counts nor breaks the run; no frame for ``feedback_timeout_cycles`` does).
    """
    faults: list[Fault] = []
    alpha = 1.0 / config.drop_window_cycles
    for b, board in enumerate(boards):
        fresh = board.fresh
        if fresh:
            board.missed = 0
        elif board.expect:
            board.missed += 1
        if fresh or board.expect:      # a late frame (two in the next cycle) cancels out
            miss = 1.0 if board.suspect else 1.0 - board.frames_cycle
            rate = board.miss_rate + alpha * (miss - board.miss_rate)
            board.miss_rate = rate if rate > 0.0 else 0.0
        raw = board.feedback_raw
        if fresh and not board.suspect and raw is not None and not (raw[5] or raw[6]):
            board.healthy += 1
        elif fresh or board.missed >= config.feedback_timeout_cycles:
            board.healthy = 0          # a bad frame, or no frames: a late one does not count
        # before the loss: a frozen board's repeated frames answer no command (its echo is
        # stuck), so it misses its answers as a silent one does, but it names the cause
        if board.repeats >= config.frozen_cycles and board.trusted:
            board.trusted = False
            board.fault = board.fault or (f'feedback frozen (the same frame {board.repeats} '
                                          'cycles in a row, drivers enabled)')
        if board.missed >= config.feedback_timeout_cycles and not board.lost:
            board.lost, board.trusted = True, False
            bad = f' ({board.malformed_run} malformed frames)' if board.malformed_run else ''
            board.fault = board.fault or f'no feedback for {board.missed} cycles{bad}'
        if board.miss_rate > config.drop_limit and not board.fault:
            board.fault = (f'feedback missing or malformed in {100 * board.miss_rate:.0f} % '
                           f'of the cycles (limit {100 * config.drop_limit:.0f} %)')
        if fresh and board.faulted and not clearing and raw is not None:
            if raw[6]:
                board.trusted = False
            board.fault = board.fault or f'board reports {fault_bits(board.feedback)}'
        if board.fault:
            faults.append(Fault(f'{board.name}: {board.fault}', board.trusted, b))
    health.error_cycles = health.error_cycles + 1 if health.error_this_cycle else 0
    state = getattr(bus, 'state', can.BusState.ACTIVE)
    if health.bus_off or state is can.BusState.ERROR:
        faults.append(Fault('bus off', False))
    elif health.error_cycles >= config.feedback_timeout_cycles:
        faults.append(Fault(f'error frames in {health.error_cycles} consecutive cycles', False))
    if health.send_failures >= config.send_error_limit:
        faults.append(Fault(f'{health.send_failures} consecutive send failures', False))
    if (active and targets is not None and targets.t >= armed_at
            and now - targets.t > config.target_timeout):
        last = f' (last {target_issue})' if target_issue.startswith('rejected') else ''
        faults.append(Fault(f'foot targets stale for {now - targets.t:.3f} s{last}', True))
    if source_fault:
        faults.append(Fault(source_fault, True))
    return faults
