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
Pure fixed-point codec of the joint-board protocol: no I/O, no CAN library, no state.

The DBC file (``config/chariot3_can.dbc``) fixes where the bits go; this module fixes what the
raw integers mean (like cantools' ``conversion.py``, for the scalings that are configuration
here: torque LSB, encoder resolution, gear ratio).  It also holds the frame checksum, the
rolling counter, the wrap-around arithmetic of the 16-bit encoder counts and the worst-case
frame length used for the bus-load figure.

Saturation, not wrap-around: a torque beyond the signed 16-bit range encodes as the range's
end, and a non-finite torque encodes as zero.
"""

from __future__ import annotations

import math

TORQUE_RAW_MAX = 32767           # symmetric: -32767..32767 (never -32768)
ENCODER_MODULUS = 1 << 16        # 16-bit wrapping encoder counts
COUNTER_MODULUS = 16             # 4-bit rolling counter


def torque_to_raw(torque: float, lsb: float, limit: int = TORQUE_RAW_MAX) -> int:
    """
    Encode a motor torque [N m] as a raw command with ``lsb`` [N m] per count.

    Saturates at +-``limit`` (at most TORQUE_RAW_MAX); NaN encodes as 0 (never a NaN or a
    wrapped value).
    """
    if limit > TORQUE_RAW_MAX:
        limit = TORQUE_RAW_MAX
    raw = torque / lsb
    if -limit < raw < limit:            # the common case first (False for NaN)
        return round(raw)
    if not math.isfinite(torque):
        if math.isnan(torque):
            return 0
        return limit if torque > 0.0 else -limit
    return limit if raw >= limit else -limit


def raw_limit(torque_limit: float, lsb: float) -> int:
    """Return the largest raw command whose torque stays within ``torque_limit`` [N m]."""
    return min(int(math.floor(torque_limit / lsb + 1e-9)), TORQUE_RAW_MAX)


def raw_to_torque(raw: int, lsb: float) -> float:
    """Decode a raw torque command to the motor torque [N m]."""
    return raw * lsb


def joint_to_motor_torque(torque: float, gear_ratio: float) -> float:
    """Motor torque [N m] for a joint torque [N m] through a gear of ``gear_ratio``."""
    return torque / gear_ratio


def motor_to_joint_torque(torque: float, gear_ratio: float) -> float:
    """Joint torque [N m] for a motor torque [N m] through a gear of ``gear_ratio``."""
    return torque * gear_ratio


def counts_per_radian(counts_per_rev: float, gear_ratio: float) -> float:
    """Return the encoder counts per joint radian (encoder on the motor shaft)."""
    return counts_per_rev * gear_ratio / (2.0 * math.pi)


def angle_to_counts(angle: float, counts_per_rev: float, gear_ratio: float) -> int:
    """16-bit wrapping encoder count of a joint angle [rad] from the power-up pose."""
    return int(round(angle * counts_per_radian(counts_per_rev, gear_ratio))) % ENCODER_MODULUS


def counts_delta(new: int, old: int) -> int:
    """Signed change between two 16-bit counts, the shortest way round (wrap is no jump)."""
    return (new - old + ENCODER_MODULUS // 2) % ENCODER_MODULUS - ENCODER_MODULUS // 2


def counts_signed(count: int) -> int:
    """Read a 16-bit count as a signed value (the first reading after power-up)."""
    return counts_delta(count, 0)


def next_counter(counter: int) -> int:
    """Advance the 4-bit rolling counter."""
    return (counter + 1) % COUNTER_MODULUS


def checksum(frame_id: int, payload: bytes | bytearray) -> int:
    """Checksum byte of a frame: 0xFF - ((sum of ``payload`` + ID bytes) mod 256)."""
    total = sum(payload) + (frame_id & 0xFF) + ((frame_id >> 8) & 0xFF)
    return 0xFF - (total & 0xFF)


def frame_bits_worst_case(dlc: int, extended: bool = False) -> int:
    """
    Longest on-wire length [bit] of a classic CAN data frame with ``dlc`` data bytes.

    Includes the worst-case stuff bits and the 3-bit interframe space (Davis, Burns, Bril,
    Lukkien 2007, Eq. 1: ``g + 8 s + 13 + floor((g + 8 s - 1) / 4)``, g = 34 standard / 54
    extended identifiers).
    """
    if not 0 <= dlc <= 8:
        raise ValueError(f'dlc must be 0..8, got {dlc}')
    g = 54 if extended else 34
    return g + 8 * dlc + 13 + (g + 8 * dlc - 1) // 4


def bus_load(frames_per_second: list[tuple[float, int]], bitrate: float,
             extended: bool = False) -> float:
    """Worst-case bus load [0..1] of ``(rate [1/s], dlc)`` frame streams at ``bitrate``."""
    bits = sum(rate * frame_bits_worst_case(dlc, extended) for rate, dlc in frames_per_second)
    return bits / bitrate
