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
What a control cycle publishes: the bridge's :class:`Mode` and its :class:`Snapshot`, ROS-free.

Kept apart from :mod:`chariot_hw.controller` (which makes one every cycle) as a plain Python
class: the controller is compiled with mypyc (setup.cfg ``[chariot.compiled]``), the snapshot
is built by updating its instance dictionary (:meth:`Snapshot.of`) and caches its reports,
which a compiled class does not allow.  May import: the standard library and
:mod:`chariot_hw.boards`, :mod:`chariot_hw.counters`, :mod:`chariot_hw.safe_state`,
:mod:`chariot_model.wheels`, :mod:`chariot_model.wheel_driver`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import enum
from functools import cached_property
from typing import Any

from chariot_hw.boards import board_level, board_report, BoardReport, BoardState, ERROR, OK
from chariot_hw.counters import COUNTER_NAMES
from chariot_hw.safe_state import SafeKind
from chariot_model.wheel_driver import RobotReport
from chariot_model.wheels import WheelOdometryState

_new_object = object.__new__     # Snapshot.of's


class Mode(enum.Enum):
    """State of the bridge's output."""

    DISABLED = 'disabled'        # drivers off, nothing sent
    ACTIVE = 'active'            # tracking the foot targets
    SAFE = 'safe'                # latched hold or damping; left by reset() or enable()


@dataclass(frozen=True)
class Snapshot:
    """
    Everything the node publishes, as of the end of one cycle.

    The cycle captures the boards' state and the counters as plain tuples;
    :attr:`boards` and :attr:`counters` are built from them when first read (the diagnostics
    read them once a second, the cycle runs every 5 ms).
    """

    t: float
    mode: Mode
    reason: str
    names: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]
    odom: WheelOdometryState
    bus_state: str
    waiting_for_targets: bool
    board_names: tuple[tuple[str, int], ...] = field(repr=False)    # (name, board_id)
    board_states: tuple[BoardState, ...] = field(repr=False)
    heartbeat_period: float = field(repr=False)
    counter_values: tuple[int, ...] = field(repr=False)
    safe_kind: SafeKind | None = None      # which safe state (Mode.SAFE only)
    target_issue: str = ''                 # cause of the last rejected / clamped target
    locomotion: RobotReport | None = None  # wheel mode's machine (None: leg-wheel only)

    @classmethod
    def of(cls, **fields: Any) -> Snapshot:
        """
        Make a snapshot of every field by name, as the generated ``__init__`` would.

        The cycle's constructor (every 5 ms): the fields set in one update of the instance's
        dictionary instead of a frozen ``object.__setattr__`` per field (a third of the
        cost); every field must be named (test/test_control_step_equivalence.py checks the
        cycle's snapshot against the generated constructor).
        """
        snap = _new_object(cls)
        state = vars(snap)
        state.update(fields)
        # :attr:`level` cached at once: the cycle reads it, and a cached_property's first read
        # takes a lock (Python 3.11: one per property, shared with the ROS thread's readers)
        state['level'] = snap._level()
        return snap

    @cached_property
    def boards(self) -> tuple[BoardReport, ...]:
        """Return the health of every board (:func:`chariot_hw.boards.board_report`)."""
        return tuple(board_report(name, board_id, state, self.t, self.heartbeat_period)
                     for (name, board_id), state in zip(self.board_names, self.board_states,
                                                        strict=True))

    @cached_property
    def counters(self) -> dict[str, int]:
        """Return the event counters by name (:class:`chariot_hw.counters.Counters`)."""
        return dict(zip(COUNTER_NAMES, self.counter_values, strict=True))

    @cached_property
    def isolated(self) -> tuple[tuple[str, str], ...]:
        """
        Return the isolated boards with their faults: (name, fault) in configuration order.

        In :attr:`SafeKind.ISOLATE` every board with a fault is isolated; otherwise none is.
        """
        if self.mode is not Mode.SAFE or self.safe_kind is not SafeKind.ISOLATE:
            return ()
        return tuple((name, state[8]) for (name, _), state in
                     zip(self.board_names, self.board_states, strict=True) if state[8])

    @cached_property
    def board_actions(self) -> tuple[str, ...]:
        """
        Return what each board's joints do, configuration order: '' while not in SAFE.

        ``hold`` (posture hold and lowering; the wheels braked), ``damp`` (damping
        everywhere: :attr:`SafeKind.DAMP`) or ``isolated`` (off, or damped while its feedback
        is trusted; the bridge's own :attr:`chariot_hw.controller.Controller.actions` say
        which).
        """
        if self.mode is not Mode.SAFE:
            return ('',) * len(self.board_names)
        if self.safe_kind is SafeKind.DAMP or self.safe_kind is None:
            return ('damp',) * len(self.board_names)
        out = {name for name, _ in self.isolated}
        return tuple('isolated' if name in out else 'hold' for name, _ in self.board_names)

    @cached_property
    def bridge_mode(self) -> str:
        """
        Return the text of ``bridge_mode``: the mode, and which boards are out when isolated.

        ``active``, ``disabled``, ``safe``, or e.g. ``safe (out: fl)`` / ``safe (out: fl,
        wheels)``; its first word is the mode.
        """
        out = [name for name, _ in self.isolated]
        return f'{self.mode.value} (out: {", ".join(out)})' if out else self.mode.value

    @cached_property
    def level(self) -> int:
        """
        Overall level: ERROR in the safe state, else the worst board.

        From the captured states (:func:`chariot_hw.boards.board_level`, what
        :attr:`boards` reports), so the cycle's level check builds no reports.  The cycle's
        snapshots hold it from :meth:`of` on.
        """
        return self._level()

    def _level(self) -> int:
        if self.mode is Mode.SAFE:
            return ERROR
        t, period = self.t, self.heartbeat_period
        level = OK
        for state in self.board_states:       # the worst board (max, without a list)
            board = board_level(state, t, period)
            if board > level:
                level = board
        return level
