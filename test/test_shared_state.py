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
The shared memory of the control process: layout round trips, sequence numbers, torn reads.

ROS-free.  The torn-read test writes from a second process (spawned), as the node and the
control process do, while this one reads as fast as it can.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
import multiprocessing
from multiprocessing import shared_memory
from multiprocessing.connection import Connection
import struct
import time

from hw_rig import CONFIG
import pytest

from chariot_gait.config import load_config
from chariot_hw.config import HwConfig, load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.intake import TargetSet, WheelCommand
from chariot_hw.loop import LoopStats
from chariot_hw.loop_process import emulated_bus
from chariot_hw.safe_state import SafeKind
from chariot_hw.shared_state import (decode_text, encode_text, Exchange, Inputs, SeqBlock,
                                     Shape)
from chariot_hw.snapshot import Mode
from chariot_model.feet import FootTarget
from chariot_model.geometry import RobotGeometry
from chariot_model.kinematics import IKResult
from chariot_model.modes import Phase
from chariot_model.wheel_driver import RobotReport

PAYLOAD = struct.Struct('<' + 'q' * 64)      # 512 bytes: one counter, 64 times


def load_rig_config() -> tuple[RobotGeometry, HwConfig]:
    """Return the robot and the bridge settings of config/chariot3.yaml."""
    robot = load_config(CONFIG).robot
    return robot, load_hw_config(CONFIG, robot)


@pytest.fixture
def exchange() -> Iterator[Exchange]:
    """Return an exchange of the Chariot 3 configuration (closed after the test)."""
    robot, hw = load_rig_config()
    ex = Exchange.create(Shape.of(hw, len(robot.legs)))
    yield ex
    ex.close()


def test_inputs_round_trip(exchange: Exchange) -> None:
    """Targets with their IK and IK points, the wheel command and both texts come back."""
    assert exchange.read_inputs() is None                 # nothing written yet
    legs = tuple(FootTarget(0.1 * i, -0.2, -0.3, 0.01, 0.02 * i, -0.03) for i in range(4))
    iks = tuple(IKResult((0.1, -0.2 * i, 1.3), i % 2 == 0, (0.5, 0.6, -0.7 * i))
                for i in range(4))
    points = tuple((0.1 * i, -0.2, -0.25 + 0.01 * i) for i in range(4))
    inputs = Inputs(TargetSet(12.5, legs, iks, points), WheelCommand(12.25, 0.3, -0.1),
                    'rejected: fl: foot speed 12 m/s', 'second gait source (publication 3)')
    seq = exchange.write_inputs(inputs)
    got = exchange.read_inputs()
    assert got == (seq, inputs)
    empty = Inputs(None, None, '', '')
    assert exchange.write_inputs(empty) == seq + 1
    assert exchange.read_inputs() == (seq + 1, empty)
    asked = Inputs(None, None, '', '', 'wheel')            # locomotion_mode's request
    assert exchange.write_inputs(asked) == seq + 2
    assert exchange.read_inputs() == (seq + 2, asked)


def test_snapshot_round_trip(exchange: Exchange) -> None:
    """A real controller's snapshot (boards, counters, odometry) and the cadence come back."""
    robot, hw = load_rig_config()
    hw = replace(hw, can_interface='virtual', can_channel='shared-state-snapshot')
    bus = emulated_bus(hw)
    try:
        ctrl = Controller(bus, time.monotonic, hw, robot)
        assert ctrl.wait_for_boards(1.0, time.sleep) == []
        ctrl.enable()
        for _ in range(5):
            ctrl.step()
            time.sleep(0.002)
        snap = replace(ctrl.snapshot, mode=Mode.SAFE, safe_kind=SafeKind.HOLD,
                       reason='foot targets stale for 0.250 s', target_issue='')
        stats = LoopStats(cycles=5, overruns=1, late_max=0.002, late_sum=0.004, realtime=True)
        seq = exchange.write_snapshot(snap, stats)
        got = exchange.read_snapshot()
    finally:
        bus.shutdown()
    assert got is not None
    got_seq, back, back_stats = got
    assert got_seq == seq
    assert back == snap
    assert back.boards == snap.boards and back.counters == snap.counters
    assert back.level == snap.level
    assert back_stats == stats
    report = RobotReport(phase=Phase.KICKSTAND, fault='IMU stale (0.051 s > 0.05 s)',
                         speed=0.25, feet_down=False, legs_tucked=True, still=False,
                         pitch=-0.02, available=False, note='hw_bridge safe: wheels: silent')
    wheel = replace(snap, locomotion=report)
    exchange.write_snapshot(wheel, stats)
    again = exchange.read_snapshot()
    assert again is not None and again[1] == wheel and again[1].locomotion == report
    lost = replace(snap, odom=replace(snap.odom, v=0.0, omega=0.0, known=False))
    exchange.write_snapshot(lost, stats)
    unknown = exchange.read_snapshot()
    assert unknown is not None and unknown[1] == lost and unknown[1].odom.known is False


def test_text_cut_on_a_character() -> None:
    """A text longer than its field is cut to whole UTF-8 characters."""
    length, data = encode_text('é' * 10, 5)
    assert (length, decode_text(length, data)) == (4, 'éé')
    assert decode_text(*encode_text('ok', 5)) == 'ok'


def test_sequence_numbers_count_writes() -> None:
    """Each write gets the next number; version() tells a reader whether anything is new."""
    memory = shared_memory.SharedMemory(create=True, size=SeqBlock.size_of(PAYLOAD))
    try:
        assert memory.buf is not None
        memory.buf[:] = bytes(len(memory.buf))
        block = SeqBlock(memory.buf, 0, PAYLOAD)
        assert block.version() == 0 and block.read() is None
        for n in range(1, 4):
            assert block.write([n] * 64) == n
            assert block.version() == n
            assert block.read() == (n, (n,) * 64)
        # a second writer object on the same memory goes on from the stored number
        assert SeqBlock(memory.buf, 0, PAYLOAD).write([9] * 64) == 4
        del block
    finally:
        memory.close()
        memory.unlink()


def test_a_read_during_a_write_is_refused() -> None:
    """Counters that disagree (a write under way) or a payload that fails its CRC: None."""
    memory = shared_memory.SharedMemory(create=True, size=SeqBlock.size_of(PAYLOAD))
    try:
        assert memory.buf is not None
        memory.buf[:] = bytes(len(memory.buf))
        block = SeqBlock(memory.buf, 0, PAYLOAD)
        block.write([1] * 64)
        struct.pack_into('<Q', memory.buf, 0, 2)          # the begin counter of write 2 ...
        memory.buf[8:16] = struct.pack('<q', 2)           # ... and half of its payload
        assert block.read() is None
        struct.pack_into('<Q', memory.buf, 0, 1)          # counters agree, payload does not
        assert block.read() is None
        memory.buf[8:16] = struct.pack('<q', 1)
        assert block.read() == (1, (1,) * 64)
        del block
    finally:
        memory.close()
        memory.unlink()


def _hammer(name: str, seconds: float, done: Connection) -> None:
    """Write payloads of one repeated number, as fast as possible (the writer process)."""
    memory = shared_memory.SharedMemory(name=name)
    assert memory.buf is not None
    block = SeqBlock(memory.buf, 0, PAYLOAD)
    end = time.monotonic() + seconds
    n = 0
    while time.monotonic() < end:
        n += 1
        block.write([n] * 64)
    done.send(n)
    del block
    memory.close()


def test_no_torn_read_with_a_writer_process() -> None:
    """Reads racing another process's writes only ever see one whole write, numbers rising."""
    memory = shared_memory.SharedMemory(create=True, size=SeqBlock.size_of(PAYLOAD))
    assert memory.buf is not None
    memory.buf[:] = bytes(len(memory.buf))
    context = multiprocessing.get_context('spawn')
    result, child = context.Pipe(duplex=False)
    writer = context.Process(target=_hammer, args=(memory.name, 1.5, child))
    try:
        block = SeqBlock(memory.buf, 0, PAYLOAD)
        writer.start()
        reads, refused, last = 0, 0, 0
        while block.version() == 0 and writer.is_alive():
            time.sleep(0.001)
        while writer.is_alive() and not result.poll():
            got = block.read()
            if got is None:
                refused += 1
                continue
            seq, values = got
            assert values == (values[0],) * 64, f'torn read at write {seq}'
            assert values[0] == seq              # the payload of exactly that write
            assert seq >= last
            last = seq
            reads += 1
        writes = result.recv()
        writer.join(timeout=5.0)
        del block
    finally:
        memory.close()
        memory.unlink()
    assert writes > 1000 and reads > 1000, (writes, reads, refused)
    assert last > 1000
