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


"""The pure codec and the DBC frames: round trips, saturation, wrap-around, bus load."""

from __future__ import annotations

import math

import can
from hypothesis import given
from hypothesis import strategies as st
import pytest

from chariot_hw import codec
from chariot_hw.protocol import Command, Feedback, Heartbeat, Protocol

LSB = 0.001


@pytest.fixture(scope='module')
def protocol() -> Protocol:
    """Load the shipped DBC file."""
    return Protocol()


@given(st.floats(-32.767, 32.767))
def test_torque_round_trip_within_half_an_lsb(torque: float) -> None:
    raw = codec.torque_to_raw(torque, LSB)
    assert abs(codec.raw_to_torque(raw, LSB) - torque) <= 0.5 * LSB + 1e-12


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_torque_never_wraps_or_goes_nan(torque: float) -> None:
    raw = codec.torque_to_raw(torque, LSB)
    assert -codec.TORQUE_RAW_MAX <= raw <= codec.TORQUE_RAW_MAX
    if math.isnan(torque):
        assert raw == 0
    elif torque >= 32.767:
        assert raw == codec.TORQUE_RAW_MAX
    elif torque <= -32.767:
        assert raw == -codec.TORQUE_RAW_MAX
    else:
        assert (raw >= 0) == (torque >= -0.5 * LSB) or raw == 0


def test_saturation_examples() -> None:
    assert codec.torque_to_raw(1e9, LSB) == 32767
    assert codec.torque_to_raw(-1e9, LSB) == -32767
    assert codec.torque_to_raw(32.768, LSB) == 32767      # not -32768
    assert codec.torque_to_raw(math.inf, LSB) == 32767
    assert codec.torque_to_raw(-math.inf, LSB) == -32767


@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(0.01, 30.0))
def test_torque_never_exceeds_the_limit(torque: float, limit: float) -> None:
    raw = codec.torque_to_raw(torque, LSB, codec.raw_limit(limit, LSB))
    assert abs(codec.raw_to_torque(raw, LSB)) <= limit + 1e-12


@given(st.integers(0, 65535), st.integers(-32767, 32767))
def test_counts_delta_undoes_wrapping(start: int, step: int) -> None:
    new = (start + step) % codec.ENCODER_MODULUS
    assert codec.counts_delta(new, start) == step


def test_wrap_is_not_a_jump() -> None:
    assert codec.counts_delta(2, 65533) == 5
    assert codec.counts_delta(65533, 2) == -5
    assert codec.counts_signed(65535) == -1


@given(st.floats(-3.0, 3.0), st.sampled_from([(4096.0, 50.0), (4096.0, 100.0), (2048.0, 30.0)]))
def test_angle_counts_round_trip(angle: float, enc: tuple[float, float]) -> None:
    per_rad = codec.counts_per_radian(*enc)
    count = codec.angle_to_counts(angle, *enc)
    back = codec.counts_signed(count) / per_rad
    if abs(angle * per_rad) < 32767:
        assert abs(back - angle) <= 0.5 / per_rad + 1e-12


def test_counter_rolls_over() -> None:
    assert codec.next_counter(15) == 0
    assert codec.next_counter(3) == 4


def test_worst_case_frame_lengths() -> None:
    # Davis et al. 2007: 8-byte standard frame 135 bit, 0-byte 55 bit; extended 8 bytes 160.
    assert codec.frame_bits_worst_case(8) == 135
    assert codec.frame_bits_worst_case(0) == 55
    assert codec.frame_bits_worst_case(8, extended=True) == 160
    with pytest.raises(ValueError):
        codec.frame_bits_worst_case(9)


def test_bus_load_at_200_hz_is_under_half(protocol: Protocol) -> None:
    lengths = protocol.lengths
    boards = 5
    streams = [(200.0 * boards, lengths['cmd']), (200.0 * boards, lengths['fb']),
               (10.0 * boards, lengths['hb'])]
    load = codec.bus_load(streams, 1e6)
    assert load == pytest.approx((2000 * 135 + 50 * 95) / 1e6)
    assert load < 0.5


@given(st.tuples(*[st.integers(-32767, 32767)] * 3), st.integers(0, 7), st.booleans(),
       st.integers(0, 15), st.integers(0, 127))
def test_command_frame_round_trip(torques: tuple[int, int, int], enable: int, clear: bool,
                                  counter: int, board: int) -> None:
    protocol = Protocol()
    cmd = Command(torques=torques, enable=enable, clear_faults=clear, counter=counter)
    msg = protocol.encode_command(board, cmd)
    assert msg.arbitration_id == 0x100 + board and len(msg.data) == 8
    assert protocol.decode_command(msg) == cmd
    assert protocol.classify(msg.arbitration_id) == ('cmd', board)


@given(st.tuples(*[st.integers(0, 65535)] * 3), st.lists(st.booleans(), min_size=4,
                                                         max_size=4), st.integers(0, 15))
def test_feedback_frame_round_trip(counts: tuple[int, int, int], bits: list[bool],
                                   echo: int) -> None:
    protocol = Protocol()
    fb = Feedback(counts=counts, enabled=bits[0], watchdog_tripped=bits[1],
                  driver_fault=bits[2], encoder_fault=bits[3], counter_echo=echo)
    assert protocol.decode_feedback(protocol.encode_feedback(3, fb)) == fb


def test_heartbeat_round_trip(protocol: Protocol) -> None:
    hb = Heartbeat(state=2, faults=5, rejected=7, alive=200)
    msg = protocol.encode_heartbeat(4, hb)
    assert msg.arbitration_id == 0x704
    assert protocol.decode_heartbeat(msg) == hb


def test_malformed_frames_decode_to_none(protocol: Protocol) -> None:
    fb = Feedback(counts=(1, 2, 3), enabled=True, watchdog_tripped=False, driver_fault=False,
                  encoder_fault=False, counter_echo=4)
    msg = protocol.encode_feedback(1, fb)
    corrupt = bytearray(msg.data)
    corrupt[0] ^= 0x01
    assert protocol.decode_feedback(can.Message(arbitration_id=msg.arbitration_id,
                                                data=corrupt, is_extended_id=False)) is None
    short = can.Message(arbitration_id=msg.arbitration_id, data=msg.data[:7],
                        is_extended_id=False)
    assert protocol.decode_feedback(short) is None
    # the checksum covers the ID: the same payload under another board's ID is rejected
    other = can.Message(arbitration_id=msg.arbitration_id + 1, data=msg.data,
                        is_extended_id=False)
    assert protocol.decode_feedback(other) is None
    assert protocol.decode_heartbeat(can.Message(arbitration_id=0x701, data=b'\x09\0\0\0',
                                                 is_extended_id=False)) is None
    assert protocol.classify(0x123 + 0x100) is None


def test_a_dbc_without_a_last_byte_checksum_is_rejected(tmp_path) -> None:
    """The cycle seals and checks frames by their last byte: a DBC placing it elsewhere fails."""
    source = Protocol().path.read_text()
    assert source.count(' SG_ Checksum : 56|8@1+') == 3       # BOARD_CMD, BOARD_FB, BOARD_CFG
    for start, length in ((48, 8), (57, 7)):
        changed = tmp_path / f'moved_{start}.dbc'
        text = source.replace(' SG_ Checksum : 56|8@1+', f' SG_ Checksum : {start}|{length}@1+',
                              1)
        if start == 48:     # the command frame's byte 6 is Enable / ClearFaults / Counter
            text = text.replace(' SG_ Enable : 48|3@1+', ' SG_ Enable : 56|3@1+', 1) \
                .replace(' SG_ ClearFaults : 51|1@1+', ' SG_ ClearFaults : 59|1@1+', 1) \
                .replace(' SG_ Counter : 52|4@1+', ' SG_ Counter : 60|4@1+', 1)
        changed.write_text(text)
        with pytest.raises(ValueError, match='Checksum'):
            Protocol(changed)
