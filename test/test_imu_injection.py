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
IMU fault injection (issue 19): ``imu silent``, ``imu nan``, ``clear imu`` on /sim/inject_fault.

ROS-free: the commands parse (with the boards of chariot-hil, and with no boards as the sim
node parses them), malformed ones are rejected, an IMU command leaves the emulated boards
alone and ``clear all`` restores both; :class:`chariot_hw.injection.ImuFault` withholds or
corrupts the IMU model's samples and gives them back after a clear.  Over DDS:
test_imu_injection_dds.py.
"""

from __future__ import annotations

import math

from hw_rig import active_rig
import pytest

from chariot_hw.injection import ImuFault, inject, Injection, InjectionError, parse_injection
from chariot_model.imu import BodyState, ImuModel, ImuParams

BOARDS = [('fl', 3), ('fr', 3), ('hl', 3), ('hr', 3), ('wheels', 2)]


@pytest.mark.parametrize('boards', [BOARDS, None])
@pytest.mark.parametrize('text, want', [
    ('imu silent', Injection('imu', imu='silent')),
    (' imu  nan ', Injection('imu', imu='nan')),
    ('clear imu', Injection('clear', 'imu')),
    ('clear all', Injection('clear', 'all')),
])
def test_imu_commands_parse(text: str, want: Injection, boards: list | None) -> None:
    got = parse_injection(text, boards)
    assert got == want
    assert got.on_imu
    assert got.on_boards == (text.strip() == 'clear all')
    assert parse_injection(str(got), boards) == got


@pytest.mark.parametrize('text', ['imu', 'imu loud', 'imu silent nan', 'imu NaN',
                                  'clear imu now', 'silent imu'])
def test_malformed_imu_commands_are_rejected(text: str) -> None:
    for boards in (BOARDS, None):
        with pytest.raises(InjectionError):
            parse_injection(text, boards)


def test_without_boards_a_board_command_is_checked_for_its_form_only() -> None:
    got = parse_injection('silent fl', None)
    assert got == Injection('silent', 'fl') and got.on_boards and not got.on_imu
    assert parse_injection('encoder_jump anything knee', None).channel == 2
    for text in ('silent', 'drop fl 2', 'encoder_jump fl elbow', 'bus_off fl', 'explode'):
        with pytest.raises(InjectionError):
            parse_injection(text, None)


def samples(model: ImuModel, t0: float, seconds: float) -> list:
    """Run ``model`` on a body at rest every 1 ms from ``t0``; return what it released."""
    rest = BodyState((0.0, 0.0, 0.2), (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    out = []
    for k in range(round(seconds / 0.001)):
        out += model.update(t0 + k * 0.001, lambda: rest)
    return out


def test_imu_fault_withholds_corrupts_and_restores_the_samples() -> None:
    model, fault = ImuModel(ImuParams()), ImuFault()
    healthy = fault.filter(samples(model, 0.0, 0.1))
    assert len(healthy) >= 38 and all(s.is_finite() for s in healthy)
    assert fault.apply(parse_injection('imu silent', None))
    assert fault.filter(samples(model, 0.1, 0.1)) == []
    assert fault.dropped >= 38
    assert fault.apply(parse_injection('imu nan', None))
    corrupted = fault.filter(samples(model, 0.2, 0.1))
    assert len(corrupted) >= 38 and fault.corrupted == len(corrupted)
    for s in corrupted:
        assert not s.is_finite()
        assert math.isfinite(s.stamp) and 0.19 <= s.stamp < 0.3    # measured (less latency)
        assert all(math.isnan(v) for v in (*s.orientation, *s.angular_velocity,
                                           *s.linear_acceleration))
    assert not fault.apply(parse_injection('silent fl', BOARDS))    # not the IMU's
    assert fault.fault == 'nan'
    assert fault.apply(parse_injection('clear all', BOARDS))
    again = fault.filter(samples(model, 0.3, 0.1))
    assert fault.fault == '' and len(again) >= 38 and all(s.is_finite() for s in again)
    fault.apply(parse_injection('imu silent', BOARDS))
    fault.apply(parse_injection('clear imu', BOARDS))
    assert fault.fault == '' and fault.filter(samples(model, 0.4, 0.02))


def test_imu_commands_leave_the_boards_alone_and_clear_all_clears_both() -> None:
    for rig in active_rig():
        board = rig.emu.boards['wheels']
        inject(rig.emu, parse_injection('silent wheels', BOARDS))
        for text in ('imu silent', 'imu nan', 'clear imu'):
            inject(rig.emu, parse_injection(text, BOARDS))
            assert board.silent, text           # still silent: an IMU command
        assert not any(b.silent for name, b in rig.emu.boards.items() if name != 'wheels')
        fault = ImuFault()
        fault.apply(parse_injection('imu nan', BOARDS))
        clear = parse_injection('clear all', BOARDS)
        inject(rig.emu, clear)
        fault.apply(clear)
        assert not board.silent and fault.fault == ''
