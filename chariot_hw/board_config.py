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
What a board does on its own watchdog: the ``BOARD_CFG`` frames, both sides (ROS-free).

A board whose commands stop (no valid ``BOARD_CMD`` for its ``board_timeout``: the host died
or hangs, the bus went off, its own receiver failed) trips its watchdog and then, per the
``WatchdogMode`` the host last sent it (``hw_bridge.board_watchdog_mode``; power-up: zero
torque):

- ``zero_torque`` (0): zero torque, drivers off;
- ``damping`` (1): ``-kd x`` its own count rate, ``kd`` = ``hw_bridge.damping``;
- ``hold`` (2): holds the counts it measured at the trip, ``kp x error - kd x rate`` with
  ``hold_kp`` / ``hold_kd`` (the wheels: braked, ``kp`` 0 and ``kd`` = ``wheel_kp``).

In wheel mode, while the wheels carry the pitch (``lift`` to the ``kickstand``:
:attr:`chariot_model.modes.Phase.balancing`), the wheel board's channels are sent
``damping`` with ``hw_bridge.wheel_mode_watchdog_damping`` instead (:func:`board_frames`,
the controller sends them as the phases change): hold's brake (``wheel_kp``, the full wheel
torque at speed) stopped the wheels of a body balanced at 1.5 m/s within 0.2 s and pitched
it 19.5 deg forward onto legs still coming down (docs/wheel-mode.md, "silent wheels").

The gains travel in the board's own units (motor torque LSB per encoder count, fixed point:
``kp`` in 2^-14, ``kd`` in 2^-20 LSB per count/s) with the channel's torque limit; the host
sends one frame per channel at every activation and reset (:func:`config_frames`), the
emulator applies them (:func:`watchdog_torque`).  A board whose encoder reports a fault
falls back to zero torque.  May import: :mod:`chariot_hw.codec`, ``config``, ``protocol``.
"""

from __future__ import annotations

import can

from chariot_hw import codec
from chariot_hw.config import BoardSpec, HwConfig, WATCHDOG_MODES
from chariot_hw.protocol import BoardConfig, Protocol

KP_SCALE = 2.0 ** 14             # HoldKp units per (torque LSB per count)
KD_SCALE = 2.0 ** 20             # HoldKd units per (torque LSB per count/s)
GAIN_RAW_MAX = 0xFFFF
ZERO_TORQUE, DAMPING, HOLD = 0, 1, 2


def _raw_gain(gain: float, gear: float, per_rad: float, lsb: float, scale: float) -> int:
    """Joint-side gain [N m/rad or N m s/rad] in the board's fixed point (saturated)."""
    return max(0, min(GAIN_RAW_MAX, round(gain / gear / per_rad / lsb * scale)))


def channel_config(config: HwConfig, kind: int, channel: int,
                   wheel_mode: bool = False) -> BoardConfig:
    """
    Return the BOARD_CFG content of one channel of joint kind ``kind``.

    ``wheel_mode``: the wheels carry the pitch; a wheel channel then damps with
    ``wheel_mode_watchdog_damping`` (module docstring), a leg channel is as ever.
    """
    gear, lsb = config.gear_ratio[kind], config.torque_lsb
    per_rad = codec.counts_per_radian(config.encoder_cpr[kind], gear)
    wheel = kind == 3
    if wheel and wheel_mode:
        return BoardConfig(mode=DAMPING, channel=channel, kp=0,
                           kd=_raw_gain(config.wheel_mode_watchdog_damping, gear, per_rad,
                                        lsb, KD_SCALE),
                           torque_limit=codec.raw_limit(config.tau_max[kind] / gear, lsb))
    mode = WATCHDOG_MODES.index(config.board_watchdog_mode)
    kp = 0.0 if mode != HOLD or wheel else config.hold_kp[kind]
    if mode == HOLD:
        kd = config.wheel_kp if wheel else config.hold_kd[kind]
    else:
        kd = config.damping[kind] if mode == DAMPING else 0.0
    return BoardConfig(mode=mode, channel=channel,
                       kp=_raw_gain(kp, gear, per_rad, lsb, KP_SCALE),
                       kd=_raw_gain(kd, gear, per_rad, lsb, KD_SCALE),
                       torque_limit=codec.raw_limit(config.tau_max[kind] / gear, lsb))


def config_frames(protocol: Protocol, config: HwConfig) -> tuple[can.Message, ...]:
    """Return the BOARD_CFG frames of every board's channels (the host sends them as such)."""
    return tuple(msg for spec in config.boards for msg in board_frames(protocol, config, spec))


def board_frames(protocol: Protocol, config: HwConfig, spec: BoardSpec,
                 wheel_mode: bool = False) -> tuple[can.Message, ...]:
    """Return the BOARD_CFG frames of one board's channels (``wheel_mode``: as above)."""
    return tuple(protocol.encode_config(spec.board_id,
                                        channel_config(config, kind, c, wheel_mode))
                 for c, kind in enumerate(spec.kinds))


def watchdog_torque(cfg: BoardConfig | None, hold: int, count: int, rate: float) -> int:
    """
    Raw motor torque of one channel on the board's watchdog (the firmware's law).

    ``hold`` is the unwrapped count measured at the trip, ``count`` the unwrapped count now
    and ``rate`` its rate [counts/s]; None (never configured) is zero torque.
    """
    if cfg is None or cfg.mode == ZERO_TORQUE:
        return 0
    tau = -cfg.kd / KD_SCALE * rate
    if cfg.mode == HOLD:
        tau += cfg.kp / KP_SCALE * (hold - count)
    limit = cfg.torque_limit
    return max(-limit, min(limit, round(tau)))
