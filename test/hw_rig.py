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
Shared rig of the bridge tests: controller and emulated boards on a virtual CAN bus.

Everything is stepped by hand on a fake clock (no threads, no ROS), so each fault is
reproducible to the cycle.  A third bus on the channel sniffs every frame and injects bad
ones.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
import itertools
from pathlib import Path
from typing import Any

import can

from chariot_gait.config import load_config
from chariot_hw.config import HwConfig, load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.emulator import BoardEmulator, SimplePlant
from chariot_hw.protocol import Command, Protocol
from chariot_hw.snapshot import Snapshot
from chariot_model.geometry import RobotGeometry

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'
_CHANNELS = itertools.count()


@dataclass
class FakeClock:
    """A clock advanced by the test."""

    t: float = 100.0

    def __call__(self) -> float:
        """Return the time [s]."""
        return self.t

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass (a stand-in for time.sleep)."""
        self.t += seconds


class FlakyBus(can.BusABC):
    """A bus that delegates to ``inner`` and raises CanOperationError on send when told."""

    def __init__(self, inner: can.BusABC) -> None:
        """Wrap ``inner``."""
        self.inner = inner
        self.fail = False
        self.forced_state: can.BusState | None = None
        super().__init__(channel=None)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Send, or raise when ``fail`` is set."""
        if self.fail:
            raise can.CanOperationError('Transmit buffer full (injected)')
        self.inner.send(msg, timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return self.inner.recv(timeout), False

    @property
    def state(self) -> can.BusState:
        """Return the forced bus state, else active."""
        return self.forced_state or can.BusState.ACTIVE

    def shutdown(self) -> None:
        """Close the inner bus."""
        self.inner.shutdown()
        super().shutdown()


@dataclass
class Rig:
    """Controller + emulator + sniffer on one virtual channel."""

    robot: RobotGeometry
    hw: HwConfig
    clock: FakeClock
    bus: FlakyBus
    board_bus: can.BusABC
    sniffer: can.BusABC
    ctrl: Controller
    emu: BoardEmulator
    plant: SimplePlant
    protocol: Protocol
    sent: list[tuple[int, Command]] = field(default_factory=list)

    def cycle(self, n: int = 1) -> Snapshot:
        """Run ``n`` control cycles (controller, time passes, boards answer)."""
        snap = self.ctrl.snapshot
        for _ in range(n):
            snap = self.ctrl.step()
            self.clock.t += self.hw.control_period
            self.emu.step()
            self.sniff()
        return snap

    def sniff(self) -> None:
        """Record the command frames seen on the bus."""
        while True:
            msg = self.sniffer.recv(timeout=0.0)
            if msg is None:
                return
            kind = self.protocol.classify(msg.arbitration_id)
            if kind is not None and kind[0] == 'cmd':
                cmd = self.protocol.decode_command(msg)
                assert cmd is not None, f'malformed command frame on the bus: {msg}'
                self.sent.append((kind[1], cmd))

    def feed(self, cycles: int, v: float = 0.0, targets: Any = None) -> Snapshot:
        """Offer foot targets (default: stand at the workspace centres) every cycle."""
        names = list(self.robot.leg_names)
        if targets is None:
            targets = [(*leg.workspace.centre, -self.robot.wheel_radius)
                       for leg in self.robot.legs]
        snap = self.ctrl.snapshot
        for _ in range(cycles):
            self.ctrl.offer_targets(names, targets, [(0.0, 0.0, 0.0)] * len(names))
            self.ctrl.offer_wheels(v, 0.0)
            snap = self.cycle()
        return snap

    def close(self) -> None:
        """Shut the buses down."""
        for bus in (self.bus, self.board_bus, self.sniffer):
            bus.shutdown()


def make_rig(**overrides: Any) -> Rig:
    """Build a rig; ``overrides`` replace HwConfig fields."""
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    if overrides:
        hw = HwConfig(**{**vars(hw), **overrides})
    channel = f'hw-test-{next(_CHANNELS)}'
    clock = FakeClock()
    bus = FlakyBus(can.Bus(interface='virtual', channel=channel))
    board_bus = can.Bus(interface='virtual', channel=channel)
    sniffer = can.Bus(interface='virtual', channel=channel)
    protocol = Protocol()
    ctrl = Controller(bus, clock, hw, robot, protocol)
    home = ctrl.home_pose()
    plant = SimplePlant(dict(home))
    emu = BoardEmulator(board_bus, clock, hw, plant, home, protocol)
    return Rig(robot, hw, clock, bus, board_bus, sniffer, ctrl, emu, plant, protocol)


def active_rig(**overrides: Any) -> Iterator[Rig]:
    """Yield a configured, enabled rig standing on fresh targets (for fixtures)."""
    rig = make_rig(**overrides)
    rig.emu.step()
    assert rig.ctrl.wait_for_boards(0.0) == []
    rig.ctrl.enable()
    rig.feed(20)
    try:
        yield rig
    finally:
        rig.close()
