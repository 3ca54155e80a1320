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
One bad board is one bad leg (issue 21): board isolation, rejoining, the boards' watchdog.

On the virtual bus against the emulated boards, stepped by hand on a fake clock
(:mod:`hw_rig`): a fault confined to one board isolates that board (its joints off, or damped
while its feedback is trusted), the healthy legs hold and the wheels brake; ~/reset takes the
board back only after ``rejoin_cycles`` of healthy feedback; the boards do what their
``BOARD_CFG`` says on their own watchdog.  The injection commands of ``/sim/inject_fault``
are parsed by :mod:`chariot_hw.injection`.
"""

from __future__ import annotations

from collections.abc import Iterator

import can
from hw_rig import active_rig, Rig
import pytest

from chariot_hw.board_config import channel_config, DAMPING, HOLD
from chariot_hw.boards import ERROR
from chariot_hw.faults import CAN_ERR_BUSOFF
from chariot_hw.injection import inject, Injection, InjectionError, parse_injection
from chariot_hw.safe_state import BoardAction, SafeKind, supported
from chariot_hw.snapshot import Mode

BOARDS = [('fl', 3), ('fr', 3), ('hl', 3), ('hr', 3), ('wheels', 2)]


@pytest.fixture
def rig(request: pytest.FixtureRequest) -> Iterator[Rig]:
    """Yield an active rig standing on fresh targets (HwConfig overrides: indirect param)."""
    yield from active_rig(**getattr(request, 'param', {}))


def commands_of(rig: Rig, name: str) -> list:  # noqa: ANN401 (Command)
    """Return the commands sent to board ``name`` since the last clear of ``rig.sent``."""
    board_id = rig.hw.board(name).board_id
    return [c for b, c in rig.sent if b == board_id]


def apply(rig: Rig, text: str) -> None:
    """Inject a fault into the rig's emulated boards by its command text."""
    inject(rig.emu, parse_injection(text, BOARDS))


def isolate(rig: Rig, text: str, cycles: int = 12) -> None:
    """Inject ``text``, feed standing targets for ``cycles`` and check the board is out."""
    apply(rig, text)
    board = text.split()[1]
    snap = rig.feed(cycles)
    assert snap.mode is Mode.SAFE and snap.safe_kind is SafeKind.ISOLATE, snap.reason
    assert [name for name, _ in snap.isolated] == [board], snap.reason
    assert snap.bridge_mode == f'safe (out: {board})'
    assert snap.reason.startswith(f'{board}: ')


@pytest.mark.parametrize('text, why, action', [
    ('silent hl', 'no feedback', BoardAction.OFF),
    ('frozen fr', 'frozen', BoardAction.OFF),
    ('encoder_jump fl knee', 'encoder jump', BoardAction.OFF),
    ('encoder_fault hr', 'encoder', BoardAction.OFF),
    ('checksum fl', 'malformed', BoardAction.OFF),
    ('driver_fault hl', 'driver', BoardAction.DAMP),
])
def test_a_board_fault_isolates_its_board_the_rest_holds(rig: Rig, text: str, why: str,
                                                         action: BoardAction) -> None:
    board = text.split()[1]
    isolate(rig, text)
    snap = rig.ctrl.snapshot
    assert why in snap.reason and snap.level == ERROR
    b = [spec.name for spec in rig.hw.boards].index(board)
    assert rig.ctrl.actions[b] is action
    assert all(a is BoardAction.HOLD for k, a in enumerate(rig.ctrl.actions) if k != b)
    rig.sent.clear()
    rig.cycle(3)
    mine = commands_of(rig, board)
    if action is BoardAction.OFF:
        assert mine and all(c.enable == 0 and c.torques == (0, 0, 0) for c in mine)
    else:
        assert mine and all(c.enable == 7 for c in mine)
    for spec in rig.hw.boards:
        if spec.name != board:          # the others hold: enabled, pushing
            assert all(c.enable for c in commands_of(rig, spec.name)), spec.name


def test_the_healthy_legs_hold_their_measured_pose_and_the_wheels_brake(rig: Rig) -> None:
    isolate(rig, 'silent fl')
    held = dict(zip(rig.ctrl.snapshot.names, rig.ctrl.snapshot.position, strict=True))
    rig.cycle(round(rig.hw.torque_ramp_time / rig.hw.control_period))
    rig.plant.qd['hr_hip'] = 1.0            # pushed: the hold brings it back
    rig.plant.qd['wheel_left'] = 2.0        # rolling: the brake stops it
    snap = rig.cycle(3)
    effort = dict(zip(snap.names, snap.effort, strict=True))
    assert effort['hr_hip'] < -1.0 and effort['wheel_left'] < -1.0
    assert all(effort[f'fl_{j}'] == 0.0 for j in ('yaw', 'hip', 'knee'))
    snap = rig.cycle(100)
    now = dict(zip(snap.names, snap.position, strict=True))
    assert abs(now['hr_hip'] - held['hr_hip']) < 0.02


def test_the_wheel_board_out_the_four_legs_hold(rig: Rig) -> None:
    isolate(rig, 'silent wheels')
    actions = rig.ctrl.actions
    assert actions[-1] is BoardAction.OFF and all(a is BoardAction.HOLD for a in actions[:-1])


def test_feedback_dropped_beyond_the_limit_isolates_below_it_not(rig: Rig) -> None:
    rig.emu.rng.seed(3)
    apply(rig, 'drop hr 0.08')
    snap = rig.feed(400)
    assert snap.mode is Mode.ACTIVE, snap.reason
    apply(rig, 'drop hr 0.6')
    snap = rig.feed(60)
    assert [name for name, _ in snap.isolated] == ['hr'], snap.reason
    assert 'missing or malformed' in snap.reason or 'no feedback' in snap.reason


def test_a_second_board_joins_the_isolation_unsupported_is_damping(rig: Rig) -> None:
    isolate(rig, 'silent fl')
    apply(rig, 'silent hr')               # fr and hl with the wheels still carry the body
    snap = rig.feed(6)
    assert snap.safe_kind is SafeKind.ISOLATE
    assert [n for n, _ in snap.isolated] == ['fl', 'hr'] and 'hr: no feedback' in snap.reason
    assert snap.bridge_mode == 'safe (out: fl, hr)'
    apply(rig, 'silent fr')               # no front leg left: the whole robot damps
    snap = rig.feed(6)
    assert snap.safe_kind is SafeKind.DAMP and snap.isolated == ()
    assert 'fr: no feedback' in snap.reason and snap.bridge_mode == 'safe'


def test_support_rule() -> None:
    roles = ('front', 'front', 'hind', 'hind', 'wheels')
    assert supported([0], roles) and supported([0, 3], roles) and supported([4], roles)
    assert not supported([0, 1], roles) and not supported([2, 3], roles)
    assert not supported([0, 4], roles)


def test_bus_wide_faults_keep_damping_everywhere(rig: Rig) -> None:
    rig.sniffer.send(can.Message(arbitration_id=CAN_ERR_BUSOFF, is_error_frame=True, dlc=8))
    snap = rig.feed(2)
    assert snap.safe_kind is SafeKind.DAMP and 'bus off' in snap.reason
    assert snap.isolated == ()


def test_an_isolation_escalates_to_damping_on_a_bus_fault(rig: Rig) -> None:
    isolate(rig, 'driver_fault fl')
    rig.sniffer.send(can.Message(arbitration_id=CAN_ERR_BUSOFF, is_error_frame=True, dlc=8))
    snap = rig.feed(2)
    assert snap.safe_kind is SafeKind.DAMP and 'bus off' in snap.reason
    assert snap.reason.startswith('fl: ')


def test_a_hold_takes_an_isolation_on(rig: Rig) -> None:
    rig.cycle(round(rig.hw.target_timeout / rig.hw.control_period) + 2)
    assert rig.ctrl.snapshot.safe_kind is SafeKind.HOLD
    apply(rig, 'silent hr')
    snap = rig.cycle(rig.hw.feedback_timeout_cycles + 2)
    assert snap.safe_kind is SafeKind.ISOLATE and [n for n, _ in snap.isolated] == ['hr']
    assert 'stale' in snap.reason and 'no feedback' in snap.reason


@pytest.mark.parametrize('rig', [{'isolate_boards': False}], indirect=True)
def test_without_isolation_the_whole_robot_damps(rig: Rig) -> None:
    apply(rig, 'silent hl')
    snap = rig.feed(6)
    assert snap.safe_kind is SafeKind.DAMP and snap.isolated == ()


def test_reset_takes_a_board_back_only_after_healthy_feedback(rig: Rig) -> None:
    isolate(rig, 'silent fl')
    apply(rig, 'clear fl')
    rig.feed(5)
    assert rig.ctrl.request_reset()
    snap = rig.feed(1)
    assert snap.mode is Mode.SAFE and 'fl (healthy for' in rig.ctrl.reset_refusal
    snap = rig.feed(rig.hw.rejoin_cycles)
    assert rig.ctrl.request_reset()
    snap = rig.feed(1)
    assert rig.ctrl.reset_refusal == '' and snap.mode is Mode.ACTIVE, snap.reason
    assert snap.bridge_mode == 'active'
    snap = rig.feed(20)
    assert snap.mode is Mode.ACTIVE and snap.level != ERROR, snap.reason


def test_a_refused_reset_clears_the_isolated_boards_latched_fault_bits(rig: Rig) -> None:
    """
    A refused reset sends ClearFaults to the isolated boards with a driver or encoder bit.

    Not to a board whose watchdog tripped (it was silent: on its own watchdog it holds its
    leg until the reset that takes it back), nor to the healthy boards.
    """
    isolate(rig, 'driver_fault hl')
    apply(rig, 'silent fr')
    rig.feed(6)
    assert [name for name, _ in rig.ctrl.snapshot.isolated] == ['fr', 'hl']
    apply(rig, 'clear fr')                # back, its watchdog tripped meanwhile (latched)
    rig.feed(2)
    assert rig.emu.boards['fr'].watchdog_tripped
    rig.sent.clear()
    rig.ctrl.request_reset()
    rig.feed(3)
    assert rig.ctrl.reset_refusal and rig.emu.boards['fr'].watchdog_tripped
    assert any(c.clear_faults for c in commands_of(rig, 'hl'))
    assert not any(c.clear_faults for c in commands_of(rig, 'fr'))
    assert not any(c.clear_faults for c in commands_of(rig, 'fl'))


def test_the_rejoined_board_starts_from_its_measured_angles(rig: Rig) -> None:
    isolate(rig, 'silent fl')
    rig.cycle(40)                          # the leg sags meanwhile (its own hold or not)
    rig.plant.q['fl_knee'] += 0.2
    apply(rig, 'clear fl')
    rig.feed(3 * rig.hw.rejoin_cycles)     # healthy, and its missed fraction decayed
    assert rig.ctrl.request_reset()
    snap = rig.feed(1)
    assert rig.ctrl.mode is Mode.ACTIVE
    i = rig.ctrl.names.index('fl_knee')
    assert rig.ctrl.law.ref is not None
    speed = rig.robot.joint_speed_max[2] * rig.hw.recovery_speed     # the blend's
    assert abs(rig.ctrl.law.ref[i] - snap.position[i]) <= speed * rig.hw.control_period + 1e-9
    assert abs(snap.position[i] - rig.plant.q['fl_knee']) < 0.01     # measured, not held
    assert abs(rig.ctrl.law.ref_rate[i]) <= speed + 1e-9


# -- the boards' own watchdog (BOARD_CFG) ---------------------------------------------------

def test_enable_sends_every_board_its_watchdog_setting(rig: Rig) -> None:
    seen = []
    rig.ctrl.disable()
    rig.ctrl.enable()
    while (msg := rig.sniffer.recv(timeout=0.0)) is not None:
        kind = rig.protocol.classify(msg.arbitration_id)
        if kind is not None and kind[0] == 'cfg':
            seen.append((kind[1], rig.protocol.decode_config(msg)))
    assert len(seen) == sum(len(b.joints) for b in rig.hw.boards)
    assert all(cfg is not None and cfg.mode == HOLD for _, cfg in seen)
    rig.cycle(1)
    assert all(b.watchdog_config[c] is not None for b in rig.emu.boards.values()
               for c in range(len(b.spec.joints)))


@pytest.mark.parametrize('rig', [{'board_watchdog_mode': 'hold'},
                                 {'board_watchdog_mode': 'damping'}], indirect=True)
def test_stopped_host_boards_hold_or_damp_on_their_own(rig: Rig) -> None:
    rig.feed(20)
    t_stop = rig.clock.t
    while rig.clock.t - t_stop < rig.hw.board_timeout + 0.01:
        rig.clock.t += 0.001
        rig.emu.step()
    assert all(b.watchdog_tripped for b in rig.emu.boards.values())
    before = rig.plant.q['fr_hip']
    rig.plant.qd['fr_hip'] = 1.0          # pushed
    rig.plant.qd['wheel_left'] = 2.0
    for _ in range(3):
        rig.clock.t += 0.001
        rig.emu.step()
    torques = rig.emu.joint_torques()
    assert torques['fr_hip'] < -1.0 and torques['wheel_left'] < -1.0
    for _ in range(1500):
        rig.clock.t += 0.001
        rig.emu.step()
    if rig.hw.board_watchdog_mode == 'hold':
        assert abs(rig.plant.q['fr_hip'] - before) < 0.02
    assert abs(rig.plant.qd['fr_hip']) < 0.05


def test_watchdog_gains_in_board_units() -> None:
    from chariot_gait.config import load_config
    from hw_rig import CONFIG

    from chariot_hw.config import load_hw_config
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    hip = channel_config(hw, 1, 1)
    per_rad = hw.encoder_cpr[1] * hw.gear_ratio[1] / (2 * 3.141592653589793)
    kp = hip.kp / 2 ** 14 * hw.torque_lsb * hw.gear_ratio[1] * per_rad
    kd = hip.kd / 2 ** 20 * hw.torque_lsb * hw.gear_ratio[1] * per_rad
    assert kp == pytest.approx(hw.hold_kp[1], rel=0.01)
    assert kd == pytest.approx(hw.hold_kd[1], rel=0.01)
    assert hip.torque_limit * hw.torque_lsb * hw.gear_ratio[1] <= hw.tau_max[1]


def test_wheel_mode_watchdog_damps_the_wheels_only() -> None:
    """Balancing, the wheel channels damp at wheel_mode_watchdog_damping; the legs as ever."""
    from chariot_gait.config import load_config
    from hw_rig import CONFIG

    from chariot_hw.config import load_hw_config
    hw = load_hw_config(CONFIG, load_config(CONFIG).robot)
    wheel, braked = channel_config(hw, 3, 0, wheel_mode=True), channel_config(hw, 3, 0)
    per_rad = hw.encoder_cpr[3] * hw.gear_ratio[3] / (2 * 3.141592653589793)
    assert wheel.mode == DAMPING and wheel.kp == 0
    kd = wheel.kd / 2 ** 20 * hw.torque_lsb * hw.gear_ratio[3] * per_rad
    assert kd == pytest.approx(hw.wheel_mode_watchdog_damping, rel=0.01)
    assert braked.mode == HOLD and braked.kd > wheel.kd       # hold brakes with wheel_kp
    assert wheel.torque_limit == braked.torque_limit
    assert channel_config(hw, 1, 1, wheel_mode=True) == channel_config(hw, 1, 1)


# -- the injection commands (/sim/inject_fault) ---------------------------------------------

@pytest.mark.parametrize('text, want', [
    ('silent fl', Injection('silent', 'fl')),
    ('frozen hl', Injection('frozen', 'hl')),
    ('encoder_jump fr knee', Injection('encoder_jump', 'fr', channel=2)),
    ('encoder_jump wheels right', Injection('encoder_jump', 'wheels', channel=1)),
    ('encoder_fault hr', Injection('encoder_fault', 'hr')),
    ('driver_fault hr', Injection('driver_fault', 'hr')),
    ('drop wheels 0.25', Injection('drop', 'wheels', fraction=0.25)),
    ('checksum fl', Injection('checksum', 'fl')),
    ('  bus_off ', Injection('bus_off')),
    ('clear fl', Injection('clear', 'fl')),
    ('clear all', Injection('clear', 'all')),
])
def test_injection_commands_parse(text: str, want: Injection) -> None:
    got = parse_injection(text, BOARDS)
    assert got == want
    assert parse_injection(str(got), BOARDS) == got


@pytest.mark.parametrize('text', ['', 'explode fl', 'silent', 'silent xx', 'silent fl fr',
                                  'encoder_jump fl', 'encoder_jump fl elbow',
                                  'encoder_jump wheels knee', 'drop fl', 'drop fl 1.5',
                                  'drop fl nan', 'drop fl -0.1', 'drop fl x', 'bus_off fl',
                                  'clear', 'clear everything'])
def test_malformed_injection_commands_are_rejected(text: str) -> None:
    with pytest.raises(InjectionError):
        parse_injection(text, BOARDS)


def test_clear_takes_every_injected_fault_off(rig: Rig) -> None:
    offset = list(rig.emu.boards['fr'].count_offset)
    for text in ('silent fr', 'frozen fr', 'encoder_jump fr hip', 'encoder_fault fr',
                 'driver_fault fr', 'drop fr 0.5', 'checksum fr'):
        apply(rig, text)
    apply(rig, 'clear all')
    board = rig.emu.boards['fr']
    assert not (board.silent or board.frozen or board.encoder_fault or board.driver_fault
                or board.bad_checksum or board.drop)
    assert board.count_offset == offset
