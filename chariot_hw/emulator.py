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
Emulated joint boards (ROS-free): the FPGA boards' side of the DBC protocol on a python-can bus.

Each :class:`EmulatedBoard` answers every valid ``BOARD_CMD`` with a ``BOARD_FB`` (16-bit
wrapping encoder counts of its joints, status bits, the counter echoed), sends a ``BOARD_HB``
every ``heartbeat_period`` and runs the boards' watchdog: without a valid command for
``board_timeout`` it drops the commanded torques and the enables, latches ``WatchdogTripped``
until a command with ``ClearFaults`` and meanwhile does what its last ``BOARD_CFG`` said
(:mod:`chariot_hw.board_config`: zero torque, damping or holding the counts measured at the
trip with its own gains; zero torque before any).  A command is valid with the right length
and checksum and a counter different from the previous one.

The joints themselves are a :class:`Plant`: :class:`SimplePlant` (independent inertias with
viscous friction) for the tests, the PyBullet robot for ``chariot-hil``.  Fault injection
(:mod:`chariot_hw.injection` parses the commands): ``silent`` (no frames at all, its watchdog
still runs), ``frozen`` (answers with the same frame), ``driver_fault``, ``encoder_fault``,
``drop`` (a fraction of its feedback frames lost, seeded), ``checksum`` (its feedback frames'
checksums wrong), ``count_offset`` (encoder jumps, counter wrap-around).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
import math
import random
import threading
import time
from typing import Protocol as TypingProtocol

import can

from chariot_hw import codec
from chariot_hw.board_config import watchdog_torque
from chariot_hw.config import BoardSpec, HwConfig
from chariot_hw.protocol import BoardConfig, Command, Feedback, Heartbeat, Protocol

STATE_BOOT, STATE_READY, STATE_ENABLED, STATE_FAULT = 0, 1, 2, 3


class Plant(TypingProtocol):
    """The joints behind the boards: angles out, torques in."""

    def positions(self) -> Mapping[str, float]:
        """Return every joint angle [rad]."""

    def advance(self, torques: Mapping[str, float], dt: float) -> None:
        """Apply joint torques [N m] for ``dt`` [s]."""


@dataclass
class SimplePlant:
    """Independent joints: ``inertia * qdd = tau - friction * qd`` (semi-implicit Euler)."""

    q: dict[str, float]
    inertia: float = 1.0          # [kg m^2]
    friction: float = 5.0         # [N m s/rad]
    substep: float = 0.0005       # [s]
    qd: dict[str, float] = field(default_factory=dict)

    def positions(self) -> Mapping[str, float]:
        """Return every joint angle [rad]."""
        return self.q

    def advance(self, torques: Mapping[str, float], dt: float) -> None:
        """Integrate ``dt`` with constant torques."""
        steps = max(1, math.ceil(dt / self.substep))
        h = dt / steps
        for name in self.q:
            tau = torques.get(name, 0.0)
            q, qd = self.q[name], self.qd.get(name, 0.0)
            for _ in range(steps):
                qd += h * (tau - self.friction * qd) / self.inertia
                q += h * qd
            self.q[name], self.qd[name] = q, qd


@dataclass
class EmulatedBoard:
    """State of one emulated board (its firmware's view)."""

    spec: BoardSpec
    torques_raw: list[int]
    enabled: int = 0
    watchdog_tripped: bool = False
    driver_fault: bool = False        # injected: stays until the test clears it
    encoder_fault: bool = False
    silent: bool = False              # injected: sends nothing, reads nothing
    last_counter: int | None = None
    last_valid: float = -math.inf
    rejected: int = 0
    commands: int = 0
    alive: int = 0
    next_heartbeat: float = 0.0
    count_offset: list[int] = field(default_factory=lambda: [0, 0, 0])
    frozen: bool = False              # injected: answers with the frame sent when frozen
    frozen_frame: can.Message | None = None
    drop: float = 0.0                 # injected: fraction of feedback frames not sent
    bad_checksum: bool = False        # injected: feedback frames with a wrong checksum
    injected_offset: list[int] = field(default_factory=lambda: [0, 0, 0])   # of the jumps
    # the watchdog's behaviour per channel (BOARD_CFG; None: never configured, zero torque)
    watchdog_config: list[BoardConfig | None] = field(default_factory=lambda: [None] * 3)
    hold_counts: list[int] = field(default_factory=lambda: [0, 0, 0])    # at the trip
    own_counts: list[int] = field(default_factory=lambda: [0, 0, 0])     # unwrapped, now
    own_rate: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])   # [counts/s]
    own_t: float = -math.inf

    @property
    def state(self) -> int:
        """Heartbeat state of the board."""
        if self.watchdog_tripped or self.driver_fault or self.encoder_fault:
            return STATE_FAULT
        return STATE_ENABLED if self.enabled else STATE_READY

    @property
    def fault_bits(self) -> int:
        """Fault bits as in the heartbeat (1 watchdog, 2 driver, 4 encoder)."""
        return (int(self.watchdog_tripped) | int(self.driver_fault) << 1
                | int(self.encoder_fault) << 2)


class BoardEmulator:
    """Every board of ``config`` on ``bus``, with their watchdogs, around a plant."""

    def __init__(self, bus: can.BusABC, clock: Callable[[], float], config: HwConfig,
                 plant: Plant, home: Mapping[str, float],
                 protocol: Protocol | None = None) -> None:
        """Boards in the READY state; encoder counts zero at ``home`` (the power-up pose)."""
        self.bus = bus
        self.clock = clock
        self.config = config
        self.plant = plant
        self.home = dict(home)
        self.protocol = protocol or Protocol(config.dbc_file)
        self.boards = {b.name: EmulatedBoard(spec=b, torques_raw=[0, 0, 0])
                       for b in config.boards}
        self._by_command = {self.protocol.command_id(b.board_id): self.boards[b.name]
                            for b in config.boards}
        self._by_config = {self.protocol.config_id(b.board_id): self.boards[b.name]
                           for b in config.boards}
        self.rng = random.Random(0)        # the ``drop`` injection's (seeded)
        self._t: float | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.lock = threading.Lock()

    # -- what the joints get -----------------------------------------------------------

    def joint_torques(self) -> dict[str, float]:
        """Joint torques [N m] the boards apply now (on its watchdog: its own law)."""
        out = {}
        for board in self.boards.values():
            own = board.watchdog_tripped and not (board.driver_fault or board.encoder_fault)
            for c, (joint, kind) in enumerate(zip(board.spec.joints, board.spec.kinds,
                                                  strict=True)):
                if own:
                    raw = watchdog_torque(board.watchdog_config[c], board.hold_counts[c],
                                          board.own_counts[c], board.own_rate[c])
                else:
                    on = board.enabled >> c & 1 and board.state != STATE_FAULT
                    raw = board.torques_raw[c] if on else 0
                motor = codec.raw_to_torque(raw, self.config.torque_lsb)
                out[joint] = codec.motor_to_joint_torque(motor, self.config.gear_ratio[kind]) \
                    if raw else 0.0
        return out

    def raw_counts(self, board: EmulatedBoard) -> list[int]:
        """Return the encoder counts of a board's joints now, unwrapped (its own view)."""
        q = self.plant.positions()
        out = [0, 0, 0]
        for c, (joint, kind) in enumerate(zip(board.spec.joints, board.spec.kinds,
                                              strict=True)):
            per_rad = codec.counts_per_radian(self.config.encoder_cpr[kind],
                                              self.config.gear_ratio[kind])
            out[c] = int(round((q[joint] - self.home[joint]) * per_rad)) + board.count_offset[c]
        return out

    def counts(self, board: EmulatedBoard) -> tuple[int, int, int]:
        """Return the encoder counts of a board's joints now (16-bit, wrapping)."""
        c0, c1, c2 = (c % codec.ENCODER_MODULUS for c in self.raw_counts(board))
        return (c0, c1, c2)

    def _measure(self, board: EmulatedBoard, now: float) -> None:
        """Sample the board's own encoders (its watchdog law's counts and rates)."""
        counts = self.raw_counts(board)
        dt = now - board.own_t
        for c, count in enumerate(counts):
            board.own_rate[c] = (count - board.own_counts[c]) / dt if 0.0 < dt < 1.0 else 0.0
        board.own_counts, board.own_t = counts, now

    # -- stepping ----------------------------------------------------------------------

    def step(self) -> None:
        """Advance the plant to now, answer the commands received, watchdog, heartbeats."""
        with self.lock:
            now = self.clock()
            if self._t is not None and now > self._t:
                self.plant.advance(self.joint_torques(), now - self._t)
            self._t = now
            while True:
                msg = self.bus.recv(timeout=0.0)
                if msg is None:
                    break
                self._receive(msg, now)
            for board in self.boards.values():
                if board.enabled and now - board.last_valid > self.config.board_timeout:
                    board.torques_raw = [0, 0, 0]
                    board.enabled = 0
                    board.watchdog_tripped = True
                    self._measure(board, now)
                    board.hold_counts = list(board.own_counts)
                    board.own_rate = [0.0, 0.0, 0.0]
                elif board.watchdog_tripped:
                    self._measure(board, now)
                if board.silent:
                    continue
                if now >= board.next_heartbeat:
                    board.next_heartbeat = now + self.config.heartbeat_period
                    board.alive = (board.alive + 1) & 0xFF
                    self._send(self.protocol.encode_heartbeat(board.spec.board_id, Heartbeat(
                        state=board.state, faults=board.fault_bits,
                        rejected=board.rejected, alive=board.alive)))

    def _receive(self, msg: can.Message, now: float) -> None:
        if msg.is_error_frame or msg.is_extended_id:
            return      # (a 29-bit ID is another frame, whatever its number)
        board = self._by_command.get(msg.arbitration_id)
        if board is None:
            self._configure(msg)
            return
        if board.silent:
            return
        cmd = self.protocol.decode_command(msg)
        if cmd is None or cmd.counter == board.last_counter:
            board.rejected += 1
            return
        board.last_counter = cmd.counter
        board.last_valid = now
        board.commands += 1
        self._apply(board, cmd)
        if board.frozen and board.frozen_frame is not None:
            self._send(board.frozen_frame)
            return
        fb = self.protocol.encode_feedback(board.spec.board_id, Feedback(
            counts=self.counts(board), enabled=bool(board.enabled),
            watchdog_tripped=board.watchdog_tripped, driver_fault=board.driver_fault,
            encoder_fault=board.encoder_fault, counter_echo=cmd.counter))
        if board.frozen:
            board.frozen_frame = fb
        if board.drop > 0.0 and self.rng.random() < board.drop:
            return
        if board.bad_checksum:
            fb.data[-1] ^= 0xFF
        self._send(fb)

    def _configure(self, msg: can.Message) -> None:
        """Take a BOARD_CFG frame (a malformed one is rejected and counted)."""
        board = self._by_config.get(msg.arbitration_id)
        if board is None or board.silent or msg.is_error_frame:
            return
        cfg = self.protocol.decode_config(msg)
        if cfg is None or cfg.channel >= len(board.spec.joints):
            board.rejected += 1
            return
        board.watchdog_config[cfg.channel] = cfg

    @staticmethod
    def _apply(board: EmulatedBoard, cmd: Command) -> None:
        if cmd.clear_faults:
            board.watchdog_tripped = False
        if board.state == STATE_FAULT:
            board.torques_raw, board.enabled = [0, 0, 0], 0
            return
        channels = len(board.spec.joints)
        board.enabled = cmd.enable & ((1 << channels) - 1)
        board.torques_raw = [cmd.torques[c] if board.enabled >> c & 1 else 0 for c in range(3)]

    def send_error(self, msg: can.Message) -> None:
        """Put an error frame on the bus (a bus-off, as the host's controller reports it)."""
        self._send(msg)

    def _send(self, msg: can.Message) -> None:
        try:
            self.bus.send(msg)
        except can.CanError:
            pass        # a board cannot do more about a lost frame than the host notices

    # -- background thread (configure tests, chariot-hil) ------------------------------

    def start(self, period: float = 0.001) -> None:
        """Step in a thread of its own every ``period`` [s] of wall clock."""
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, args=(period,), daemon=True,
                                        name='board-emulator')
        self._thread.start()

    def _run(self, period: float) -> None:
        deadline = time.monotonic()
        while not self._stop.is_set():
            self.step()
            deadline += period
            delay = deadline - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            else:
                deadline = time.monotonic()

    def stop(self) -> None:
        """Stop the thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
