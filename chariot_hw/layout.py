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
Frame layouts compiled once from the DBC file: raw signals packed with integer shifts.

The DBC file stays the single definition of the protocol: cantools loads it and
:meth:`FrameLayout.from_message` reads each signal's start bit, length, signedness, byte order
and range from the loaded message, once, into a shift and a mask over the frame read as one
integer.  Encoding a frame is then a few integer operations per signal instead of cantools'
per-call dictionary handling, signal lookup and validation (the 5 ms control cycle encodes and
decodes ten frames).

Same bits, same rejections as cantools' strict raw encoding (``encode(..., scaling=False,
strict=True)``): every value is range-checked against raw bounds derived from the DBC minimum
/ maximum with cantools' own tolerance (a raw value of the signal's value table is accepted
outside the range, as cantools does), and a value outside the signal's bit width is rejected
too (cantools lets bitstruct raise there).  Decoding equals cantools' ``decode(scaling=False,
decode_choices=False)``.  test/test_hw_layout.py checks both over random values and every edge
of the three frames, and for a big-endian layout.

Only what the joint-board DBC uses is compiled: integer signals of plain (not multiplexed, not
container) messages, either byte order; anything else is rejected when the layout is built.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
import math
from typing import Any

from cantools.database import EncodeError

RANGE_TOLERANCE = 1e-6   # cantools' slack on the DBC range, in units of the signal's scale


@dataclass(frozen=True)
class SignalLayout:
    """Where one raw signal sits in its frame and which raw values it accepts."""

    name: str
    shift: int                  # position of the signal's lowest bit in the frame integer
    length: int                 # [bit]
    signed: bool                # two's complement
    big_endian: bool            # Motorola: the frame integer is read big-endian
    raw_min: int                # smallest raw value strict cantools accepts
    raw_max: int                # largest raw value strict cantools accepts
    choices: frozenset[int]     # value-table entries accepted outside the range

    @property
    def mask(self) -> int:
        """Return the mask of the signal's bits (before shifting)."""
        return (1 << self.length) - 1

    @property
    def width_range(self) -> tuple[int, int]:
        """Smallest and largest raw value the signal's bits hold."""
        if self.signed:
            return -(1 << (self.length - 1)), (1 << (self.length - 1)) - 1
        return 0, (1 << self.length) - 1

    @classmethod
    def from_signal(cls, signal: Any, frame_length: int) -> SignalLayout:
        """Compile a cantools signal of a frame of ``frame_length`` bytes."""
        if signal.is_float:
            raise ValueError(f'signal {signal.name}: float signals are not compiled')
        if signal.is_multiplexer or signal.multiplexer_ids:
            raise ValueError(f'signal {signal.name}: multiplexed signals are not compiled')
        big = signal.byte_order == 'big_endian'
        if big:   # cantools' start_bit(): network bit number of the signal's first bit
            first = 8 * (signal.start // 8) + (7 - signal.start % 8)
            shift = 8 * frame_length - first - signal.length
        else:
            shift = signal.start
        if shift < 0 or shift + signal.length > 8 * frame_length:
            raise ValueError(f'signal {signal.name} does not fit its {frame_length}-byte frame')
        choices = frozenset(int(k) for k in (signal.conversion.choices or {}))
        layout = cls(name=signal.name, shift=shift, length=signal.length,
                     signed=bool(signal.is_signed), big_endian=big, raw_min=0, raw_max=0,
                     choices=frozenset())
        lo, hi = _raw_bounds(signal, layout.width_range)
        width_lo, width_hi = layout.width_range
        return cls(name=layout.name, shift=shift, length=signal.length, signed=layout.signed,
                   big_endian=big, raw_min=lo, raw_max=hi,
                   choices=frozenset(c for c in choices if width_lo <= c <= width_hi))


def _in_range(signal: Any, raw: int) -> bool:
    """Tell whether cantools' strict range check passes ``raw`` (its exact expression)."""
    scaled = signal.conversion.raw_to_scaled(raw_value=raw, decode_choices=False)
    slack = abs(signal.conversion.scale) * RANGE_TOLERANCE
    if signal.minimum is not None and scaled < signal.minimum - slack:
        return False
    return not (signal.maximum is not None and scaled > signal.maximum + slack)


def _raw_bounds(signal: Any, width: tuple[int, int]) -> tuple[int, int]:
    """
    Raw interval accepted by cantools' strict range check, within the bit width.

    The range is linear in the raw value, so the accepted raw integers are one interval: its
    ends are estimated from the DBC range and then settled with cantools' own expression.
    """
    scale, offset = float(signal.conversion.scale), float(signal.conversion.offset)
    if scale == 0.0:
        raise ValueError(f'signal {signal.name}: zero scale')
    ends = []
    for bound, fallback in ((signal.minimum, width[0] if scale > 0 else width[1]),
                            (signal.maximum, width[1] if scale > 0 else width[0])):
        ends.append(fallback if bound is None else (bound - offset) / scale)
    lo = max(width[0], min(width[1], math.ceil(min(ends))))
    hi = min(width[1], max(width[0], math.floor(max(ends))))
    while lo > width[0] and _in_range(signal, lo - 1):
        lo -= 1
    while lo <= hi and not _in_range(signal, lo):
        lo += 1
    while hi < width[1] and _in_range(signal, hi + 1):
        hi += 1
    while hi >= lo and not _in_range(signal, hi):
        hi -= 1
    if lo > hi:
        raise ValueError(f'signal {signal.name}: no raw value is within its range')
    return lo, hi


@dataclass(frozen=True)
class FrameLayout:
    """One DBC message compiled: its signals in a fixed order, packed into ``length`` bytes."""

    name: str
    frame_id: int
    length: int                          # [byte]
    signals: tuple[SignalLayout, ...]    # in the order of :meth:`encode`'s values
    # what the hot loops run over, precomputed from ``signals``
    _encode_plan: tuple[tuple[int, int, int, int, bool, frozenset[int], str], ...] = field(
        init=False, repr=False, compare=False)
    _decode_plan: tuple[tuple[int, int, int, int, bool], ...] = field(
        init=False, repr=False, compare=False)
    _has_big: bool = field(init=False, repr=False, compare=False)
    # :meth:`encode` / :meth:`decode` without their length checks, for callers that pass
    # exactly ``len(signals)`` values / ``length`` bytes (the control cycle's frames): for
    # little-endian signals the functions compiled from the plans (:func:`_compile_pack`,
    # which falls back on :meth:`_encode` out of range, and :func:`_compile_unpack`), else
    # the plans' own methods
    pack: Callable[[Sequence[int]], bytes] = field(init=False, repr=False, compare=False)
    unpack: Callable[[bytes | bytearray], tuple[int, ...]] = field(
        init=False, repr=False, compare=False)

    @classmethod
    def from_message(cls, message: Any, order: Sequence[str]) -> FrameLayout:
        """
        Compile a cantools message; ``order`` names every signal once (the value order).

        Rejected: a container or multiplexed message, a name not in the message, or a signal
        of the message left out (the DBC and the code must name the same signals).
        """
        if message.is_container or message.is_multiplexed():
            raise ValueError(f'message {message.name}: containers and multiplexed messages '
                             'are not compiled')
        by_name = {s.name: s for s in message.signals}
        if sorted(order) != sorted(by_name) or len(set(order)) != len(order):
            raise ValueError(f'message {message.name} has signals {sorted(by_name)}, '
                             f'the code names {sorted(order)}')
        return cls(name=message.name, frame_id=message.frame_id, length=message.length,
                   signals=tuple(SignalLayout.from_signal(by_name[n], message.length)
                                 for n in order))

    def __post_init__(self) -> None:
        """Precompute the per-signal tuples of the hot loops (frozen: set once, here)."""
        object.__setattr__(self, '_encode_plan', tuple(
            (s.raw_min, s.raw_max, s.mask, s.shift, s.big_endian, s.choices, s.name)
            for s in self.signals))
        object.__setattr__(self, '_decode_plan', tuple(
            (s.shift, s.mask, (1 << (s.length - 1)) if s.signed else 0, 1 << s.length,
             s.big_endian) for s in self.signals))
        has_big = any(s.big_endian for s in self.signals)
        object.__setattr__(self, '_has_big', has_big)
        object.__setattr__(self, 'pack', self._encode if has_big else
                           _compile_pack(self.signals, self.length, self._encode))
        object.__setattr__(self, 'unpack', self._decode if has_big else
                           _compile_unpack(self.signals))

    def encode(self, values: Sequence[int]) -> bytes:
        """
        Pack raw integer ``values`` (the layout's signal order) into the frame's bytes.

        Raises cantools' ``EncodeError`` for a value that strict cantools would reject.
        """
        if len(values) != len(self.signals):
            raise EncodeError(f'{self.name}: {len(values)} values for '
                              f'{len(self.signals)} signals')
        return self.pack(values)

    def _encode(self, values: Sequence[int]) -> bytes:
        """Pack every signal with its range and value-table checks (:meth:`encode`)."""
        little = 0
        big = 0
        for (lo, hi, mask, shift, is_big, choices, name), value in zip(
                self._encode_plan, values, strict=True):
            if not lo <= value <= hi and value not in choices:
                raise EncodeError(f'signal "{name}" of message "{self.name}": raw value '
                                  f'{value} outside {lo}..{hi}')
            if is_big:
                big |= (value & mask) << shift
            else:
                little |= (value & mask) << shift
        if self._has_big:
            little |= int.from_bytes(big.to_bytes(self.length, 'big'), 'little')
        return little.to_bytes(self.length, 'little')

    def decode(self, data: bytes | bytearray) -> tuple[int, ...]:
        """Unpack the raw signal values (the layout's order) of a frame of ``length`` bytes."""
        if len(data) != self.length:
            raise ValueError(f'{self.name}: {len(data)} bytes instead of {self.length}')
        return self.unpack(data)

    def _decode(self, data: bytes | bytearray) -> tuple[int, ...]:
        """Unpack every signal by its plan, either byte order (:meth:`decode`)."""
        little = int.from_bytes(data, 'little')
        big = int.from_bytes(data, 'big')
        out = []
        for shift, mask, sign, span, is_big in self._decode_plan:
            value = ((big if is_big else little) >> shift) & mask
            if value & sign:
                value -= span
            out.append(value)
        return tuple(out)


def _compile(source: str, name: str, **names: Any) -> Callable[..., Any]:
    """Compile the generated ``source`` of function ``name`` (integer literals, ``names``)."""
    namespace: dict[str, Any] = dict(names)
    exec(compile(source, f'<frame layout: {name}>', 'exec'), namespace)
    function: Callable[..., Any] = namespace[name]
    return function


def _compile_pack(signals: Sequence[SignalLayout], length: int,
                  fallback: Callable[[Sequence[int]], bytes]) -> Callable[..., bytes]:
    """
    Compile :meth:`FrameLayout._encode` for little-endian signals, every value in its range.

    One function, as ``dataclasses`` makes its ``__init__``: the values unpacked, one chained
    range check, the fields OR-ed into one integer (``(value & mask) << shift`` per signal,
    the plan's arithmetic) and its bytes; when a value is outside its raw range,
    ``fallback(values)`` (the plan's path, which accepts a value-table entry or raises).
    Generated from the layout's integers alone.
    """
    names = [f'v{i}' for i in range(len(signals))]
    pairs = list(zip(signals, names, strict=True))
    checks = ' and '.join(f'{s.raw_min} <= {v} <= {s.raw_max}' for s, v in pairs)
    fields = ' | '.join(f'(({v} & {s.mask}) << {s.shift})' for s, v in pairs)
    source = (f'def pack(values):\n'
              f'    {", ".join(names)}, = values\n'
              f'    if {checks}:\n'
              f'        return ({fields}).to_bytes({length}, "little")\n'
              f'    return fallback(values)\n')
    return _compile(source, 'pack', fallback=fallback)


def _compile_unpack(signals: Sequence[SignalLayout],
                    ) -> Callable[[bytes | bytearray], tuple[int, ...]]:
    """
    Compile :meth:`FrameLayout._decode` for little-endian signals, on the frame's bytes.

    One tuple expression: ``(little >> shift) & mask`` per signal, and for a signed one of
    sign bit ``b`` that value ``^ b`` then ``- b`` (the value less ``2 b`` when its sign bit is
    set, as the plan subtracts the span; test/test_hw_layout.py checks the two agree).
    """
    fields = []
    for s in signals:
        value = f'((little >> {s.shift}) & {s.mask})'
        if s.signed:
            sign = 1 << (s.length - 1)
            value = f'(({value} ^ {sign}) - {sign})'
        fields.append(value)
    source = (f'def unpack(data):\n'
              f'    little = int.from_bytes(data, "little")\n'
              f'    return ({", ".join(fields)},)\n')
    return _compile(source, 'unpack')
