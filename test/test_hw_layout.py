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
The compiled frame layouts against cantools: bit-identical frames, identical decodes.

cantools' strict raw encoding (``encode(scaling=False, strict=True)``) and its decoding are the
reference, over random raw values and every edge of every signal (DBC range ends and one beyond,
bit-width ends and one beyond, zero) of the three frames, and of a big-endian / scaled DBC.
The Protocol's frames (checksum sealed, board IDs, saturation, wrap-around, counters) against
cantools plus the checksum of the DBC comment.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import bitstruct
import can
import cantools
from cantools.database import EncodeError
from hypothesis import example, given, settings
from hypothesis import strategies as st
import pytest

from chariot_hw import codec
from chariot_hw.layout import FrameLayout, SignalLayout
from chariot_hw.protocol import (CMD_SIGNALS, Command, FB_SIGNALS, Feedback, HB_SIGNALS,
                                 Heartbeat, Protocol)

PROTOCOL = Protocol()
ORDERS = {'cmd': CMD_SIGNALS, 'fb': FB_SIGNALS, 'hb': HB_SIGNALS}
MESSAGES = {'cmd': 'BOARD_CMD', 'fb': 'BOARD_FB', 'hb': 'BOARD_HB'}

# Mixed byte orders, signed and unsigned, a scale and offset, a value table reaching past the
# range, an odd-sized frame: what the joint-board DBC does not exercise.
MIXED_DBC = """VERSION ""
BS_:
BU_: A
BO_ 291 MIXED: 6 A
 SG_ BigSigned : 7|12@0- (1,0) [-2000|2000] "" A
 SG_ BigScaled : 11|10@0+ (0.5,-10) [-10|200] "" A
 SG_ LittleOdd : 26|7@1+ (1,0) [0|100] "" A
 SG_ LittleSigned : 33|9@1- (2,1) [-300|300] "" A
 SG_ Mode : 47|5@0+ (1,0) [0|3] "" A
VAL_ 291 Mode 0 "OFF" 1 "ON" 30 "SPECIAL" ;
"""


def edges(layout: SignalLayout, signal: Any) -> list[int]:
    """Raw values at and around every boundary of a signal."""
    lo, hi = layout.width_range
    values = {lo - 1, lo, lo + 1, hi - 1, hi, hi + 1, 0, layout.raw_min - 1, layout.raw_min,
              layout.raw_max, layout.raw_max + 1, *layout.choices}
    conv = signal.conversion
    for bound in (signal.minimum, signal.maximum):
        if bound is not None:
            raw = round((bound - conv.offset) / conv.scale)
            values.update({raw - 1, raw, raw + 1})
    return sorted(values)


@cache
def raw_values(message: Any, layout: FrameLayout) -> st.SearchStrategy[tuple[int, ...]]:
    """Random raw values for every signal: mostly in the bit width, often an edge (built once)."""
    parts = []
    for sl in layout.signals:
        signal = message.get_signal_by_name(sl.name)
        lo, hi = sl.width_range
        parts.append(st.one_of(st.sampled_from(edges(sl, signal)), st.integers(lo - 3, hi + 3)))
    return st.tuples(*parts)


def cantools_encode(message: Any, names: tuple[str, ...], values: tuple[int, ...]) -> bytes | None:
    """Encode with cantools' strict raw encoding; None where it rejects the values."""
    try:
        return message.encode(dict(zip(names, values, strict=True)), scaling=False, strict=True)
    except (EncodeError, bitstruct.Error):
        return None


def layout_encode(layout: FrameLayout, values: tuple[int, ...]) -> bytes | None:
    """Encode with the compiled layout; None where it rejects the values."""
    try:
        return layout.encode(values)
    except EncodeError:
        return None


def check_encode(message: Any, layout: FrameLayout, values: tuple[int, ...]) -> None:
    names = tuple(s.name for s in layout.signals)
    assert layout_encode(layout, values) == cantools_encode(message, names, values)


def check_decode(message: Any, layout: FrameLayout, data: bytes) -> None:
    decoded = message.decode(data, scaling=False, decode_choices=False)
    assert layout.decode(data) == tuple(decoded[s.name] for s in layout.signals)


@pytest.mark.parametrize('kind', sorted(ORDERS))
@settings(max_examples=600, deadline=None)
@given(data=st.data())
def test_frames_bit_identical_to_cantools_strict(kind: str, data: st.DataObject) -> None:
    message = PROTOCOL.db.get_message_by_name(MESSAGES[kind])
    layout = PROTOCOL.layouts[kind]
    check_encode(message, layout, data.draw(raw_values(message, layout)))


@pytest.mark.parametrize('kind', sorted(ORDERS))
def test_every_edge_of_every_signal_alone(kind: str) -> None:
    message = PROTOCOL.db.get_message_by_name(MESSAGES[kind])
    layout = PROTOCOL.layouts[kind]
    rejected = 0
    for i, sl in enumerate(layout.signals):
        for value in edges(sl, message.get_signal_by_name(sl.name)):
            values = tuple(value if k == i else max(0, s.raw_min)
                           for k, s in enumerate(layout.signals))
            check_encode(message, layout, values)
            rejected += layout_encode(layout, values) is None
    assert rejected >= 2 * len(layout.signals)    # every signal has rejected edges


@pytest.mark.parametrize('kind', sorted(ORDERS))
@settings(max_examples=400, deadline=None)
@given(data=st.data())
def test_decodes_identical_to_cantools(kind: str, data: st.DataObject) -> None:
    message = PROTOCOL.db.get_message_by_name(MESSAGES[kind])
    layout = PROTOCOL.layouts[kind]
    payload = data.draw(st.one_of(
        st.binary(min_size=layout.length, max_size=layout.length),
        st.sampled_from([bytes(layout.length), b'\xff' * layout.length,
                         b'\x80' * layout.length, b'\x7f' * layout.length])))
    check_decode(message, layout, payload)


def test_mixed_byte_orders_scales_and_choices() -> None:
    message = cantools.database.load_string(MIXED_DBC, 'dbc').get_message_by_name('MIXED')
    names = ('LittleSigned', 'BigSigned', 'Mode', 'LittleOdd', 'BigScaled')   # any order
    layout = FrameLayout.from_message(message, names)
    assert layout.signals[2].choices == frozenset({0, 1, 30})        # 30: outside [0|3]
    scaled = layout.signals[4]
    assert (scaled.raw_min, scaled.raw_max) == (0, 420)              # (200 + 10) / 0.5

    @settings(max_examples=1500, deadline=None)
    @given(raw_values(message, layout))
    def encodes(values: tuple[int, ...]) -> None:
        check_encode(message, layout, values)

    @settings(max_examples=500, deadline=None)
    @given(st.binary(min_size=6, max_size=6))
    def decodes(payload: bytes) -> None:
        check_decode(message, layout, payload)

    encodes()
    decodes()


LITTLE_DBC = """VERSION ""
BS_:
BU_: A
BO_ 292 LITTLE: 5 A
 SG_ OddSigned : 3|9@1- (2,1) [-300|300] "" A
 SG_ Wide : 12|13@1- (1,0) [-4096|4095] "" A
 SG_ Narrow : 25|3@1+ (1,0) [0|5] "" A
 SG_ Mode : 28|5@1+ (1,0) [0|3] "" A
 SG_ Tail : 33|7@1- (1,0) [-64|63] "" A
VAL_ 292 Mode 0 "OFF" 1 "ON" 30 "SPECIAL" ;
"""


@cache
def compiled_layouts() -> list[tuple[Any, FrameLayout]]:
    """Return the three protocol frames and a little-endian frame of odd signed signals (once)."""
    message = cantools.database.load_string(LITTLE_DBC, 'dbc').get_message_by_name('LITTLE')
    little = FrameLayout.from_message(message, ('Tail', 'OddSigned', 'Mode', 'Wide', 'Narrow'))
    return [(PROTOCOL.db.get_message_by_name(MESSAGES[kind]), PROTOCOL.layouts[kind])
            for kind in sorted(ORDERS)] + [(message, little)]


@pytest.mark.parametrize('which', range(4))
@settings(max_examples=500, deadline=None)
@given(data=st.data())
def test_compiled_paths_equal_the_plans(which: int, data: st.DataObject) -> None:
    """The compiled little-endian pack / unpack equal the plan loops (and cantools)."""
    message, layout = compiled_layouts()[which]
    assert layout.pack != layout._encode and layout.unpack != layout._decode   # compiled
    values = data.draw(raw_values(message, layout))
    try:
        planned: bytes | None = layout._encode(values)
    except EncodeError:
        planned = None
    assert layout_encode(layout, values) == planned
    check_encode(message, layout, values)
    payload = data.draw(st.binary(min_size=layout.length, max_size=layout.length))
    assert layout.decode(payload) == layout._decode(payload)
    check_decode(message, layout, payload)


def test_layouts_reject_what_they_do_not_compile() -> None:
    message = PROTOCOL.db.get_message_by_name('BOARD_HB')
    with pytest.raises(ValueError, match='signals'):
        FrameLayout.from_message(message, ('State', 'Faults', 'RejectedFrames'))
    with pytest.raises(ValueError, match='signals'):
        FrameLayout.from_message(message, ('State', 'Faults', 'RejectedFrames', 'Alive',
                                           'Alive'))
    mux = cantools.database.load_string("""VERSION ""
BS_:
BU_: A
BO_ 1 MUX: 2 A
 SG_ Sel M : 0|8@1+ (1,0) [0|1] "" A
 SG_ Val m0 : 8|8@1+ (1,0) [0|255] "" A
""", 'dbc').get_message_by_name('MUX')
    with pytest.raises(ValueError, match='multiplexed'):
        FrameLayout.from_message(mux, ('Sel', 'Val'))
    with pytest.raises(EncodeError):
        PROTOCOL.layouts['hb'].encode((1, 2, 3))
    with pytest.raises(ValueError):
        PROTOCOL.layouts['hb'].decode(b'\0\0\0')


def sealed(frame_id: int, data: bytes) -> bytes:
    """Seal with the DBC's checksum: 0xFF - ((sum of bytes 0..n-2 + ID bytes) mod 256)."""
    return data[:-1] + bytes([codec.checksum(frame_id, data[:-1])])


def message_of(frame_id: int, data: bytes) -> can.Message:
    return can.Message(arbitration_id=frame_id, data=data, is_extended_id=False)


@settings(max_examples=500, deadline=None)
@given(st.tuples(*[st.one_of(st.sampled_from([-32767, -32766, -1, 0, 1, 32766, 32767]),
                             st.integers(-32767, 32767))] * 3),
       st.integers(0, 7), st.booleans(), st.integers(0, 15), st.integers(0, 127))
@example((32767, -32767, 0), 7, True, 15, 127)
@example((-32767, 32767, -1), 0, False, 0, 0)
def test_command_frames_match_cantools(torques: tuple[int, int, int], enable: int,
                                       clear: bool, counter: int, board: int) -> None:
    cmd = Command(torques=torques, enable=enable, clear_faults=clear, counter=counter)
    msg = PROTOCOL.encode_command(board, cmd)
    frame_id = 0x100 + board
    reference = sealed(frame_id, PROTOCOL.db.get_message_by_name('BOARD_CMD').encode(
        {'Torque0': torques[0], 'Torque1': torques[1], 'Torque2': torques[2], 'Enable': enable,
         'ClearFaults': int(clear), 'Counter': counter, 'Checksum': 0},
        scaling=False, strict=True))
    assert (msg.arbitration_id, bytes(msg.data)) == (frame_id, reference)
    assert PROTOCOL.decode_command(message_of(frame_id, reference)) == cmd


def test_saturated_commands_encode_and_beyond_is_rejected() -> None:
    # the pure codec saturates at +-32767; -32768 (the 16-bit end) is outside the DBC range
    raw = codec.torque_to_raw(-1e9, 0.001)
    msg = PROTOCOL.encode_command(1, Command((raw, -raw, 0), 7, False, 3))
    assert bytes(msg.data[:4]) == b'\x01\x80\xff\x7f'
    for bad in (-32768, 32768):
        with pytest.raises(EncodeError):
            PROTOCOL.encode_command(1, Command((bad, 0, 0), 7, False, 3))
        with pytest.raises(EncodeError):
            PROTOCOL.db.get_message_by_name('BOARD_CMD').encode(
                {'Torque0': bad, 'Torque1': 0, 'Torque2': 0, 'Enable': 7, 'ClearFaults': 0,
                 'Counter': 3, 'Checksum': 0}, scaling=False, strict=True)
    for counter in (16, -1):
        with pytest.raises(EncodeError):
            PROTOCOL.encode_command(1, Command((0, 0, 0), 7, False, counter))


@settings(max_examples=500, deadline=None)
@given(st.tuples(*[st.one_of(st.sampled_from([0, 1, 32767, 32768, 65534, 65535]),
                             st.integers(0, 65535))] * 3),
       st.lists(st.booleans(), min_size=4, max_size=4), st.integers(0, 15),
       st.integers(0, 127))
def test_feedback_frames_match_cantools(counts: tuple[int, int, int], bits: list[bool],
                                        echo: int, board: int) -> None:
    fb = Feedback(counts=counts, enabled=bits[0], watchdog_tripped=bits[1],
                  driver_fault=bits[2], encoder_fault=bits[3], counter_echo=echo)
    msg = PROTOCOL.encode_feedback(board, fb)
    frame_id = 0x180 + board
    reference = sealed(frame_id, PROTOCOL.db.get_message_by_name('BOARD_FB').encode(
        {'Encoder0': counts[0], 'Encoder1': counts[1], 'Encoder2': counts[2],
         'Enabled': int(bits[0]), 'WatchdogTripped': int(bits[1]), 'DriverFault': int(bits[2]),
         'EncoderFault': int(bits[3]), 'CounterEcho': echo, 'Checksum': 0},
        scaling=False, strict=True))
    assert (msg.arbitration_id, bytes(msg.data)) == (frame_id, reference)
    assert PROTOCOL.decode_feedback(message_of(frame_id, reference)) == fb


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 3), st.integers(0, 1000), st.integers(0, 1000), st.integers(0, 1000),
       st.integers(0, 127))
@example(3, 255, 255, 255, 0)
@example(0, 256, 256, 256, 127)
def test_heartbeat_frames_match_cantools(state: int, faults: int, rejected: int, alive: int,
                                         board: int) -> None:
    msg = PROTOCOL.encode_heartbeat(board, Heartbeat(state, faults, rejected, alive))
    reference = PROTOCOL.db.get_message_by_name('BOARD_HB').encode(
        {'State': state, 'Faults': faults & 0xFF, 'RejectedFrames': min(rejected, 0xFF),
         'Alive': alive & 0xFF}, scaling=False, strict=True)       # wrap, saturate, wrap
    assert (msg.arbitration_id, bytes(msg.data)) == (0x700 + board, reference)
    assert PROTOCOL.decode_heartbeat(msg) == Heartbeat(state, faults & 0xFF,
                                                       min(rejected, 0xFF), alive & 0xFF)


@settings(max_examples=300, deadline=None)
@given(st.binary(min_size=8, max_size=8), st.integers(0, 127))
def test_protocol_decodes_match_cantools_on_any_payload(payload: bytes, board: int) -> None:
    cmd_id, fb_id = 0x100 + board, 0x180 + board
    for frame_id, decode, name in ((cmd_id, PROTOCOL.decode_command, 'BOARD_CMD'),
                                   (fb_id, PROTOCOL.decode_feedback, 'BOARD_FB')):
        for data in (payload, sealed(frame_id, payload)):
            got = decode(message_of(frame_id, data))
            if data[-1] != codec.checksum(frame_id, data[:-1]):
                assert got is None
                continue
            s = PROTOCOL.db.get_message_by_name(name).decode(
                data, scaling=False, decode_choices=False)
            if name == 'BOARD_CMD':
                assert got == Command((s['Torque0'], s['Torque1'], s['Torque2']), s['Enable'],
                                      bool(s['ClearFaults']), s['Counter'])
            else:
                assert got == Feedback((s['Encoder0'], s['Encoder1'], s['Encoder2']),
                                       bool(s['Enabled']), bool(s['WatchdogTripped']),
                                       bool(s['DriverFault']), bool(s['EncoderFault']),
                                       s['CounterEcho'])
    hb = PROTOCOL.decode_heartbeat(message_of(0x700 + board, payload[:4]))
    s = PROTOCOL.db.get_message_by_name('BOARD_HB').decode(
        payload[:4], scaling=False, decode_choices=False)
    expected = (Heartbeat(s['State'], s['Faults'], s['RejectedFrames'], s['Alive'])
                if s['State'] <= 3 else None)
    assert hb == expected
