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


"""The bridge's event counters, one object shared by the units of the control cycle."""

from __future__ import annotations

from dataclasses import dataclass, fields
from operator import attrgetter


@dataclass
class Counters:
    """Events since start-up (published on /diagnostics under these names)."""

    cycles: int = 0
    targets_accepted: int = 0
    targets_clamped: int = 0
    targets_rejected: int = 0
    targets_rejected_speed: int = 0      # foot velocity over robot.foot_speed_max
    targets_rejected_distance: int = 0   # beyond robot.target_reject_distance of the reach
    targets_second_source: int = 0       # publication numbers not increasing: two sources
    joint_slew_limited: int = 0          # cycles with a leg joint reference speed-limited
    joint_speed_governed: int = 0        # cycles with a leg joint torque cut by the governor
    torques_ramped: int = 0              # cycles with torques cross-faded (transitions)
    wheel_rejected: int = 0
    wheel_clamped: int = 0               # wheel commands scaled to the wheel speed limit
    torques_clamped: int = 0
    torques_nonfinite: int = 0
    send_errors: int = 0
    error_frames: int = 0
    unknown_frames: int = 0
    malformed_frames: int = 0
    encoder_jumps: int = 0
    faults: int = 0

    def values(self) -> tuple[int, ...]:
        """Return every counter, in ``COUNTER_NAMES`` order (cheap: the cycle's snapshot)."""
        values: tuple[int, ...] = _VALUES(self)
        return values


COUNTER_NAMES = tuple(f.name for f in fields(Counters))
_VALUES = attrgetter(*COUNTER_NAMES)
