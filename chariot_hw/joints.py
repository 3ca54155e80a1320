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
Joint states from the boards' 16-bit encoder counts: unwrapping, rates, jumps (ROS-free).

A count is unwrapped the shortest way round (:func:`chariot_hw.codec.counts_delta`), so a
wrap is never a jump; a change faster than ``JUMP_MARGIN * max_joint_speed`` (plus two counts
of quantisation) since the previous reading is an encoder jump, whose rate is not used.
"""

from __future__ import annotations

from dataclasses import dataclass

from chariot_hw import codec

JUMP_MARGIN = 1.5                # allowed change = margin * max_joint_speed * elapsed + 2
_MODULUS, _HALF = codec.ENCODER_MODULUS, codec.ENCODER_MODULUS // 2


@dataclass(slots=True)
class Joint:
    """One joint as the bridge sees it: its scaling and the state from its encoder."""

    name: str
    kind: int                    # index into chariot_hw.config.JOINT_KINDS
    home: float                  # [rad] angle at count zero (the power-up pose)
    per_rad: float               # encoder counts per joint radian
    gear: float
    raw_limit: int               # largest raw torque within tau_max
    raw: int | None = None       # last 16-bit count (None: not read since power-up / rehome)
    unwrapped: int = 0
    q: float = 0.0
    qd: float = 0.0
    effort: float = 0.0
    t: float = 0.0

    def read(self, raw: int, now: float, min_elapsed: float, max_speed: float) -> int | None:
        """
        Take a new count read at ``now`` [s]; return the jump in counts, None if no jump.

        ``min_elapsed`` [s] (the control period) floors the time between readings, so two
        frames in one cycle do not make a jump out of a normal motion.
        """
        if self.raw is None:
            self.raw, self.unwrapped, self.t = raw, codec.counts_signed(raw), now
            self.q = self.home + self.unwrapped / self.per_rad
            return None
        per_rad, last = self.per_rad, self.t
        # codec.counts_delta(raw, self.raw), spelt out: the cycle reads every joint
        delta = (raw - self.raw + _HALF) % _MODULUS - _HALF
        elapsed = now - last
        if elapsed < min_elapsed:
            elapsed = min_elapsed
        self.raw = raw
        unwrapped = self.unwrapped = self.unwrapped + delta
        self.q = self.home + unwrapped / per_rad
        self.t = now
        if abs(delta) > JUMP_MARGIN * max_speed * elapsed * per_rad + 2:
            self.qd = 0.0
            return delta
        if now > last:
            self.qd = delta / per_rad / (now - last)
        return None
