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
CAN fuzzing of the hand-stepped HIL chain (:mod:`chariot_hil.can_fuzz`, bench/bench_can_fuzz.py).

A few thousand frames of every kind while the free gait walks, through the bench's code path,
and the checks themselves: each would catch the property it stands for.
"""

from __future__ import annotations

from collections.abc import Iterator
import functools
import math
import random

import can
from hw_rig import make_rig
import pytest
from test_hil import CONFIG

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_hil.can_fuzz import FrameFuzzer, FuzzRun, KINDS
from chariot_hw.codec import checksum
from chariot_hw.protocol import Command, Feedback, Heartbeat, Protocol
from chariot_hw.snapshot import Mode
from chariot_sim.physics import JointSample


def new_gait() -> functools.partial:
    """Return a new free gait walking at 0.2 m/s."""
    cfg = load_config(CONFIG)
    return functools.partial(FreeGait(cfg.robot, cfg.swing, cfg.gait('free')).step, 0.2, 0.0)


@pytest.fixture
def fuzz() -> Iterator[FuzzRun]:
    """Yield a standing chain with the fuzzer on its bus (seed 3)."""
    run = FuzzRun(CONFIG, new_gait, seed=3, frames_per_cycle=30, burst_cycles=10,
                  settle_cycles=5, recover_cycles=60)
    try:
        yield run
    finally:
        run.close()


def test_fuzzing_a_walking_chain_stays_finite_and_within_the_limits(fuzz: FuzzRun) -> None:
    fig = fuzz.run(len(KINDS) * 300, warmup=0.5)
    assert fig.total_frames == len(KINDS) * 300
    assert set(fig.frames) == set(KINDS)
    assert fig.exceptions == 0, fig.exception_texts
    assert fig.nonfinite == 0
    assert fig.torque_over_limit == 0
    assert fig.position_over_limit == 0, fig.worst_position_excess
    assert fig.speed_over_limit == 0, (fig.peak_leg_speed, fig.peak_wheel_speed)
    assert fig.passed()
    counters = fuzz.ctrl.snapshot.counters
    assert counters['malformed_frames'] > 0 and counters['unknown_frames'] > 0  # it got there
    assert fig.walked > 0.15                           # the walk went on between bursts
    assert fig.peak_tilt < 20.0


def test_the_checks_catch_a_broken_property(fuzz: FuzzRun) -> None:
    fuzz.cycle(0, '')
    fig = fuzz.figures
    assert fig.passed()
    law = fuzz.ctrl.law
    law.last = [math.nan] + list(law.last[1:])         # a non-finite torque
    fuzz._check_bridge()
    assert fig.nonfinite == 1 and not fig.passed()
    law.last = [1e4] + list(law.last[1:])              # beyond tau_max
    fuzz._check_bridge()
    assert fig.torque_over_limit == 1
    sample = fuzz.sim.joints()
    knee = sample.names.index('fl_knee')
    velocity = list(sample.velocity)
    position = list(sample.position)
    velocity[knee], position[knee] = 10.5, math.pi    # over 10 rad/s, beyond its range
    fuzz.sim.joints = lambda: JointSample(sample.names, tuple(position), tuple(velocity),
                                          sample.effort)
    fuzz._check_physics()
    assert fig.speed_over_limit == 1 and fig.position_over_limit == 1
    assert fig.peak_leg_speed == 10.5 and fig.worst_position_excess > 0.0


def real_frames(protocol: Protocol) -> list[can.Message]:
    """Return a command, a feedback and a heartbeat frame of board 1."""
    return [protocol.encode_command(1, Command((100, -200, 300), 7, False, 5)),
            protocol.encode_feedback(1, Feedback((10, 20, 30000), True, False, False, False, 5)),
            protocol.encode_heartbeat(1, Heartbeat(2, 0, 0, 17))]


def fuzzer(seed: int) -> FrameFuzzer:
    """Return a fuzzer that saw the frames of :func:`real_frames`."""
    protocol = Protocol()
    fz = FrameFuzzer(random.Random(seed), protocol, [1, 2, 3, 4, 5])
    for msg in real_frames(protocol):
        fz.record(msg)
    return fz


def changed_signals(protocol: Protocol, kind: str, a: bytes, b: bytes) -> list[str]:
    """Return the names of the signals (checksum excluded) that differ between two frames."""
    layout = protocol.layouts[kind]
    return [s.name for s, x, y in zip(layout.signals, layout.decode(a), layout.decode(b),
                                      strict=True) if x != y and s.name != 'Checksum']


def test_fuzz_frames_are_what_their_kind_says() -> None:
    fz = fuzzer(5)
    protocol = fz.protocol
    cmd, fb, hb = real_frames(protocol)
    for _ in range(200):
        msg = fz.frame('random_id')
        bits = 29 if msg.is_extended_id else 11
        assert 0 <= msg.dlc <= 8 and msg.arbitration_id < (1 << bits)
        msg = fz.frame('own_id')
        assert msg.arbitration_id in fz.own_ids and not msg.is_extended_id
        for kind, src in (('cmd', cmd), ('fb', fb)):
            sealed, stale = fz.frame(f'{kind}_resealed'), fz.frame(f'{kind}_stale_checksum')
            assert len(changed_signals(protocol, kind, src.data, sealed.data)) == 1
            assert sealed.data[-1] == checksum(sealed.arbitration_id, sealed.data[:-1])
            assert len(changed_signals(protocol, kind, src.data, stale.data)) == 1
            assert stale.data[-1] == src.data[-1]
            assert fz.frame(f'{kind}_replay').data == src.data
        assert len(changed_signals(protocol, 'hb', hb.data, fz.frame('hb_field').data)) == 1
        flipped = fz.frame('flag_flip')
        assert flipped.is_extended_id or flipped.is_remote_frame or flipped.is_error_frame
    assert fz.own_ids == [0x101, 0x181, 0x701, 0x601, 0x102, 0x182, 0x702, 0x602,
                          0x103, 0x183, 0x703, 0x603, 0x104, 0x184, 0x704, 0x604,
                          0x105, 0x185, 0x705, 0x605]


def test_fuzz_frames_are_seeded() -> None:
    a, b = fuzzer(9), fuzzer(9)
    for kind in KINDS * 20:
        x, y = a.frame(kind), b.frame(kind)
        assert (x.arbitration_id, bytes(x.data), x.is_extended_id, x.is_remote_frame,
                x.is_error_frame) == (y.arbitration_id, bytes(y.data), y.is_extended_id,
                                      y.is_remote_frame, y.is_error_frame)


def test_feedback_answering_no_command_leaves_the_joints_alone() -> None:
    """
    Regression (found by the fuzz): frames between two answers must not move the joints.

    Two copies of board fl's answer with its counts wound half way round the 16-bit circle
    each used to be taken as feedback: jumps, and, unwrapped the shortest way, the knee 65536
    counts (1 rad) off for good, ~/reset or not.  Only the answer to a command counts now.
    """
    rig = make_rig()
    try:
        rig.emu.step()
        assert rig.ctrl.wait_for_boards(0.0) == []
        rig.ctrl.enable()
        rig.feed(20)
        board = rig.hw.board('fl')
        echo = [c for b, c in rig.sent if b == board.board_id][-1].counter   # answered
        counts = rig.emu.counts(rig.emu.boards['fl'])
        for turn in (30000, 60000):
            spoof = Feedback(counts=(counts[0], counts[1], (counts[2] + turn) % 65536),
                             enabled=True, watchdog_tripped=False, driver_fault=False,
                             encoder_fault=False, counter_echo=echo)
            rig.sniffer.send(rig.protocol.encode_feedback(board.board_id, spoof))
        rig.sniffer.send(rig.protocol.encode_feedback(board.board_id, Feedback(
            counts=counts, enabled=True, watchdog_tripped=False, driver_fault=False,
            encoder_fault=False, counter_echo=(echo + 7) % 16)))   # a replay of another cycle
        unknown = rig.ctrl.counters.unknown_frames
        snap = rig.feed(5)
        assert snap.mode is Mode.ACTIVE, snap.reason
        assert rig.ctrl.counters.unknown_frames == unknown + 3      # counted, not read
        assert rig.ctrl.counters.malformed_frames == rig.ctrl.counters.encoder_jumps == 0
        measured = dict(zip(snap.names, snap.position, strict=True))
        assert all(abs(measured[j] - rig.plant.q[j]) < 0.01 for j in board.joints)
    finally:
        rig.close()


def test_boards_ignore_a_29_bit_copy_of_their_command() -> None:
    """Regression (found by the fuzz, flag_flip): the emulated boards took 29-bit frames."""
    rig = make_rig()
    try:
        rig.emu.step()
        assert rig.ctrl.wait_for_boards(0.0) == []
        rig.ctrl.enable()
        rig.feed(5)
        board = rig.emu.boards['fl']
        before = (list(board.torques_raw), board.commands)
        frame = rig.protocol.encode_command(rig.hw.board('fl').board_id, Command(
            (20000, 20000, 20000), 7, False, (board.last_counter + 3) % 16))
        rig.sniffer.send(can.Message(arbitration_id=frame.arbitration_id, data=frame.data,
                                     is_extended_id=True))
        rig.emu.step()
        assert (board.torques_raw, board.commands) == before
        rig.sniffer.send(frame)                          # the same as an 11-bit frame: taken
        rig.emu.step()
        assert board.torques_raw == [20000, 20000, 20000]
    finally:
        rig.close()
