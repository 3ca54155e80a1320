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
The bridge's fault list, each on the virtual bus against the emulated boards.

The controller and the boards are stepped by hand on a fake clock (:mod:`hw_rig`), so each
case is exact to the cycle; the threaded loop is tested in test_hw_loop.py.
"""

from __future__ import annotations

from collections.abc import Iterator
import math

import can
from hw_rig import active_rig, make_rig, Rig
import pytest

from chariot_hw import codec
from chariot_hw.boards import ERROR, OK, WARN
from chariot_hw.faults import CAN_ERR_BUSOFF
from chariot_hw.intake import Verdict
from chariot_hw.protocol import Feedback
from chariot_hw.safe_state import SafeKind
from chariot_hw.snapshot import Mode


@pytest.fixture
def rig(request: pytest.FixtureRequest) -> Iterator[Rig]:
    """Yield an active rig standing on fresh targets (HwConfig overrides: indirect param)."""
    yield from active_rig(**getattr(request, 'param', {}))


def board_report(rig: Rig, name: str):  # noqa: ANN201 (BoardReport)
    """Return the latest report of board ``name``."""
    return next(b for b in rig.ctrl.snapshot.boards if b.name == name)


def test_stands_and_drives(rig: Rig) -> None:
    snap = rig.feed(200, v=0.2)      # 1 s at 0.2 m/s
    assert snap.mode is Mode.ACTIVE and snap.level == OK, snap.reason
    assert 0.15 < snap.odom.x < 0.21
    assert all(b.level == OK for b in snap.boards)
    assert all(math.isfinite(v) for v in snap.position + snap.velocity + snap.effort)
    assert snap.names[:3] == ('fl_yaw', 'fl_hip', 'fl_knee')
    assert snap.names[-2:] == ('wheel_left', 'wheel_right')


def test_configure_names_silent_board() -> None:
    rig = make_rig()
    try:
        rig.emu.boards['hr'].silent = True
        rig.emu.step()
        assert rig.ctrl.wait_for_boards(0.0) == ['hr']
    finally:
        rig.close()


def test_stale_targets_latch_a_posture_hold_until_reset(rig: Rig) -> None:
    """Targets stale, sensors fine: the safe state holds the measured pose, wheels braked."""
    steps = round(rig.hw.target_timeout / rig.hw.control_period) + 2
    snap = rig.cycle(steps)
    assert snap.mode is Mode.SAFE and snap.level == ERROR
    assert 'stale' in snap.reason and snap.safe_kind is SafeKind.HOLD
    held = dict(zip(snap.names, snap.position, strict=True))
    rig.cycle(round(rig.hw.torque_ramp_time / rig.hw.control_period))   # the hold faded in
    rig.plant.qd['fl_hip'] = 1.0              # pushed: the hold brings it back
    rig.plant.qd['wheel_left'] = 2.0          # rolling: the brake stops it
    snap = rig.cycle(3)
    effort = dict(zip(snap.names, snap.effort, strict=True))
    assert effort['fl_hip'] < -1.0 and effort['wheel_left'] < -1.0
    snap = rig.cycle(100)
    now = dict(zip(snap.names, snap.position, strict=True))
    assert abs(now['fl_hip'] - held['fl_hip']) < 0.02
    assert abs(dict(zip(snap.names, snap.velocity, strict=True))['wheel_left']) < 0.05
    snap = rig.feed(5)                        # the gait node is back: still latched
    assert snap.mode is Mode.SAFE
    assert rig.ctrl.request_reset()
    snap = rig.feed(5)
    assert snap.mode is Mode.ACTIVE and snap.level == OK, snap.reason


@pytest.mark.parametrize('rig', [{'isolate_boards': False}], indirect=True)
def test_untrusted_feedback_latches_damping(rig: Rig) -> None:
    """
    An encoder jump without board isolation: the angles cannot be trusted, no position held.

    (With ``isolate_boards``, the default, only that board is taken out: test_hw_isolation.)
    """
    rig.plant.qd['fl_hip'] = 1.0
    rig.emu.boards['fl'].count_offset[1] += 20000
    snap = rig.feed(3)
    assert snap.mode is Mode.SAFE and 'encoder jump' in snap.reason
    assert snap.safe_kind is SafeKind.DAMP
    snap = rig.cycle(3)                       # at once: no torque ramp into damping
    kinds = [k for b in rig.hw.boards for k in b.kinds]
    for name, kind, qd, tau in zip(snap.names, kinds, snap.velocity, snap.effort, strict=True):
        lsb = rig.hw.torque_lsb * rig.hw.gear_ratio[kind]      # joint-side quantum
        assert tau == pytest.approx(-rig.hw.damping[kind] * qd, abs=0.5 * lsb + 1e-9), name


@pytest.mark.parametrize('rig', [{'isolate_boards': False}], indirect=True)
def test_hold_escalates_to_damping_on_a_sensor_fault(rig: Rig) -> None:
    rig.cycle(round(rig.hw.target_timeout / rig.hw.control_period) + 2)
    assert rig.ctrl.snapshot.safe_kind is SafeKind.HOLD
    rig.emu.boards['hr'].silent = True
    snap = rig.cycle(rig.hw.feedback_timeout_cycles + 2)
    assert snap.safe_kind is SafeKind.DAMP
    assert 'stale' in snap.reason and 'no feedback' in snap.reason


def test_reactivation_leaves_the_safe_state(rig: Rig) -> None:
    rig.cycle(round(rig.hw.target_timeout / rig.hw.control_period) + 2)
    assert rig.ctrl.mode is Mode.SAFE
    rig.ctrl.disable()
    rig.ctrl.enable()
    assert rig.feed(5).mode is Mode.ACTIVE


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_nonfinite_targets_rejected_never_refresh_the_watchdog(rig: Rig, bad: float) -> None:
    names = list(rig.robot.leg_names)
    good = [(*leg.workspace.centre, -0.3) for leg in rig.robot.legs]
    targets = [good[0], (good[1][0], bad, good[1][2]), good[2], good[3]]
    steps = round(rig.hw.target_timeout / rig.hw.control_period) + 2
    rig.sent.clear()
    for _ in range(steps):
        assert rig.ctrl.offer_targets(names, targets, [(0.0, 0.0, 0.0)] * 4) is Verdict.REJECTED
        snap = rig.cycle()
    assert snap.mode is Mode.SAFE and 'stale' in snap.reason
    assert rig.ctrl.counters.targets_rejected == steps
    assert rig.sent and all(abs(t) <= codec.TORQUE_RAW_MAX for _, c in rig.sent
                            for t in c.torques)
    assert all(math.isfinite(v) for v in snap.effort)


def test_bad_velocity_or_missing_leg_rejected(rig: Rig) -> None:
    names = list(rig.robot.leg_names)
    good = [(*leg.workspace.centre, -0.3) for leg in rig.robot.legs]
    vel = [(0.0, 0.0, 0.0)] * 3 + [(math.nan, 0.0, 0.0)]
    assert rig.ctrl.offer_targets(names, good, vel) is Verdict.REJECTED
    assert rig.ctrl.offer_targets(names[:3], good[:3], vel[:3]) is Verdict.REJECTED
    assert rig.ctrl.offer_targets(['fl', 'fl', 'hl', 'hr'], good, vel) is Verdict.REJECTED


def test_targets_just_outside_clamped_far_ones_rejected(rig: Rig) -> None:
    names = list(rig.robot.leg_names)
    zero = [(0.0, 0.0, 0.0)] * 4
    ws = rig.robot.legs[0].workspace
    cx, cy = ws.centre
    scale = (ws.r_max + 0.03) / math.hypot(cx - ws.base_x, cy - ws.base_y)
    near = [(ws.base_x + (cx - ws.base_x) * scale, ws.base_y + (cy - ws.base_y) * scale, -0.3)]
    near += [(*leg.workspace.centre, -0.3) for leg in rig.robot.legs[1:]]
    for _ in range(40):
        verdict = rig.ctrl.offer_targets(names, near, zero)
        snap = rig.cycle()
    assert verdict is Verdict.CLAMPED and 'fl: 0.03 m outside the workspace' in snap.target_issue
    assert snap.mode is Mode.ACTIVE, snap.reason        # clamped targets are valid targets
    for far in ((5.0, 5.0, -3.0), (1e308, 0.0, -0.3), (near[0][0] + 0.1, near[0][1], -0.3)):
        assert rig.ctrl.offer_targets(names, [far] + near[1:], zero) is Verdict.REJECTED
        assert 'reject beyond 0.05 m' in rig.ctrl.target_issue, rig.ctrl.target_issue
    assert rig.ctrl.counters.targets_rejected_distance == 3
    snap = rig.cycle(round(rig.hw.target_timeout / rig.hw.control_period) + 2)
    assert snap.mode is Mode.SAFE and 'last rejected: fl: ' in snap.reason, snap.reason


@pytest.mark.parametrize('speed', [10.0, 1e6, 1e300])
def test_fast_foot_velocity_rejected(rig: Rig, speed: float) -> None:
    names = list(rig.robot.leg_names)
    good = [(*leg.workspace.centre, -0.3) for leg in rig.robot.legs]
    vel = [(0.0, 0.0, 0.0)] * 3 + [(speed, 0.0, 0.0)]
    assert rig.ctrl.offer_targets(names, good, vel) is Verdict.REJECTED
    assert rig.ctrl.counters.targets_rejected_speed == 1
    assert 'hr: foot speed' in rig.ctrl.target_issue and 'over the 3.0 m/s limit' in \
        rig.ctrl.target_issue


@pytest.mark.parametrize('rig', [{'kp': (800.0, 2500.0, 2500.0)}], indirect=True)  # stiff
def test_torques_clamped_to_limits_before_encoding(rig: Rig) -> None:
    deep = [(*leg.workspace.centre, -0.45) for leg in rig.robot.legs]   # 0.15 m into the floor
    rig.feed(round(rig.hw.torque_ramp_time / rig.hw.control_period))   # past the ramp
    rig.sent.clear()
    snap = rig.feed(5, v=50.0, targets=deep)  # wheels: wheel_kp * 167 rad/s, beyond tau_max
    assert rig.ctrl.counters.torques_clamped > 0
    tau_max = rig.hw.tau_max
    for name, tau in zip(snap.names, snap.effort, strict=True):
        kind = 3 if name.startswith('wheel') else ('yaw', 'hip', 'knee').index(name[3:])
        assert abs(tau) <= tau_max[kind] + 1e-9
    hip = rig.hw.boards[0]
    limit = tau_max[1] / rig.hw.gear_ratio[1] / rig.hw.torque_lsb
    raws = [c.torques[1] for board_id, c in rig.sent if board_id == hip.board_id]
    assert max(abs(r) for r in raws) == pytest.approx(limit, abs=1)   # saturated, not wrapped


def test_missing_feedback_loses_the_board(rig: Rig) -> None:
    rig.emu.boards['hl'].silent = True
    snap = rig.feed(rig.hw.feedback_timeout_cycles + 1)
    assert snap.mode is Mode.SAFE and 'hl' in snap.reason and 'no feedback' in snap.reason
    report = board_report(rig, 'hl')
    assert report.lost and report.level == ERROR
    rig.sent.clear()
    rig.cycle()
    hl = rig.hw.board('hl').board_id
    assert all(c.enable == 0 and c.torques == (0, 0, 0) for b, c in rig.sent if b == hl)
    assert any(c.enable for b, c in rig.sent if b != hl)      # the others damp


def test_encoder_jump_is_a_fault(rig: Rig) -> None:
    rig.emu.boards['fr'].count_offset[2] += 20000      # 0.3 rad within 5 ms
    snap = rig.feed(2)
    assert snap.mode is Mode.SAFE and 'encoder jump' in snap.reason and 'fr_knee' in snap.reason
    assert rig.ctrl.counters.encoder_jumps == 1
    assert all(math.isfinite(v) and abs(v) < 1e3 for v in snap.effort)


@pytest.mark.parametrize('rig', [{'board_timeout': 0.5}], indirect=True)
def test_a_late_read_answer_is_not_a_jump(rig: Rig) -> None:
    """
    A feedback frame read late after a host stall is timed by its command, not its read.

    The host stalls after its commands went out: the boards answer at once and the wheels
    roll on; the bridge reads that answer late, then the fresh one a cycle after.  The two
    samples lie the stall apart (their commands' send times), not one cycle: no encoder
    jump, and the wheel rate is the wheel's, not the stall's motion over one cycle.  (Over
    DDS, test_hw_node saw 'encoder jump of 3972 counts on wheel_left' from a GIL stall; the
    boards' watchdog is lengthened here so that only the bridge stalls.)
    """
    rig.feed(400, v=1.0)
    assert rig.plant.qd['wheel_left'] > 2.5
    stall = 0.15            # 0.15 s at > 2.5 rad/s: > 0.37 rad, over 1.5 * 20 rad/s * 5 ms
    for _ in range(int(stall / 0.001)):
        rig.clock.t += 0.001
        rig.emu.step()
    moved = rig.plant.q['wheel_left']
    snap = rig.feed(3, v=1.0)
    assert rig.ctrl.counters.encoder_jumps == 0, snap.reason
    assert snap.mode is Mode.ACTIVE and snap.level == OK, snap.reason
    left = snap.names.index('wheel_left')
    assert snap.velocity[left] == pytest.approx(rig.plant.qd['wheel_left'], rel=0.2)
    assert snap.position[left] == pytest.approx(moved, abs=0.1)


def test_lost_wheel_board_leaves_the_twist_unknown(rig: Rig) -> None:
    """
    A silent wheel board: odom's pose stays where it was, its twist reads 0 and unknown.

    Before, the odometry held the last rates: the kickstand's hold after a lost wheel board at
    1.5 m/s went on reporting +1.5 m/s on odom and locomotion_state while the robot stood.
    Its frames back, the twist stays unknown while the board is not trusted (until ~/reset
    takes it back); then the integration starts anew from the fresh counts: no jump.
    """
    moving = rig.feed(200, v=0.5).odom
    assert moving.known and moving.v > 0.3
    rig.emu.boards['wheels'].silent = True
    snap = rig.feed(rig.hw.feedback_timeout_cycles + 3, v=0.5)
    assert 'wheels' in snap.reason, snap.reason
    odom = snap.odom
    assert not odom.known and odom.v == 0.0 and odom.omega == 0.0
    assert math.hypot(odom.x - moving.x, odom.y - moving.y) < 0.5 * 0.03   # 6 cycles at most
    rig.emu.boards['wheels'].silent = False
    assert not rig.feed(rig.hw.rejoin_cycles + 5, v=0.5).odom.known
    assert rig.ctrl.request_reset()
    left = rig.plant.q['wheel_left']
    back = rig.feed(20, v=0.5)
    assert back.mode is Mode.ACTIVE, back.reason
    back = back.odom
    assert back.known
    rolled = (rig.plant.q['wheel_left'] - left) * rig.robot.wheel_radius
    assert back.x - odom.x == pytest.approx(rolled, abs=0.02)


def test_counter_wrap_around_is_not_a_jump(rig: Rig) -> None:
    wheels = rig.hw.board('wheels')
    rig.emu.boards['wheels'].count_offset[:] = [65000, 65000, 0]   # near the top: wraps soon
    rig.ctrl.disable()
    rig.ctrl.enable()
    rig.ctrl.rehome(wheels.joints)        # the offset change is a board restart
    start = rig.feed(5).odom.x
    snap = rig.feed(600, v=1.0)           # 3 s at 1 m/s: the wheel counts wrap 2.5 times
    assert wheels.joints == ('wheel_left', 'wheel_right')
    per_rev = rig.hw.encoder_cpr[3] * rig.hw.gear_ratio[3]
    turns = (snap.odom.x - start) / (2 * math.pi * rig.robot.wheel_radius)
    assert turns * per_rev > 2 * codec.ENCODER_MODULUS
    assert snap.mode is Mode.ACTIVE, snap.reason
    assert rig.ctrl.counters.encoder_jumps == 0
    assert snap.odom.x - start == pytest.approx(rig.plant.q['wheel_left']
                                                * rig.robot.wheel_radius - start, rel=0.05)


def test_isolated_error_frame_warns_a_burst_is_a_fault(rig: Rig) -> None:
    err = can.Message(arbitration_id=0x004, is_error_frame=True, dlc=8)
    rig.sniffer.send(err)
    snap = rig.feed(3)
    assert snap.mode is Mode.ACTIVE and rig.ctrl.counters.error_frames == 1
    for _ in range(rig.hw.feedback_timeout_cycles):
        rig.sniffer.send(err)
        snap = rig.feed(1)
    assert snap.mode is Mode.SAFE and 'error frames' in snap.reason


def test_bus_off_error_frame_is_a_fault(rig: Rig) -> None:
    rig.sniffer.send(can.Message(arbitration_id=CAN_ERR_BUSOFF, is_error_frame=True, dlc=8))
    snap = rig.feed(2)
    assert snap.mode is Mode.SAFE and 'bus off' in snap.reason
    assert snap.bus_state == 'bus-off'


def test_bus_state_error_is_a_fault(rig: Rig) -> None:
    rig.bus.forced_state = can.BusState.ERROR
    snap = rig.feed(2)
    assert snap.mode is Mode.SAFE and 'bus off' in snap.reason


def test_send_errors_counted_then_safe(rig: Rig) -> None:
    rig.bus.fail = True
    snap = rig.feed(1)
    assert rig.ctrl.counters.send_errors == len(rig.hw.boards)
    assert snap.mode is Mode.ACTIVE or 'send failures' in snap.reason
    snap = rig.feed(2)
    assert snap.mode is Mode.SAFE and 'send failures' in snap.reason
    rig.bus.fail = False
    assert rig.feed(3).mode is Mode.SAFE      # latched


def test_malformed_and_unknown_frames_counted_and_dropped(rig: Rig) -> None:
    fb_id = rig.protocol.feedback_id(rig.hw.board('fl').board_id)
    rig.sniffer.send(can.Message(arbitration_id=fb_id, data=bytes(8), is_extended_id=False))
    rig.sniffer.send(can.Message(arbitration_id=fb_id, data=bytes(3), is_extended_id=False))
    rig.sniffer.send(can.Message(arbitration_id=0x555, data=b'\x01', is_extended_id=False))
    rig.sniffer.send(can.Message(arbitration_id=0x18FF0001, data=bytes(8)))
    snap = rig.feed(2)
    counters = rig.ctrl.counters
    assert counters.malformed_frames == 2 and counters.unknown_frames == 2
    assert snap.mode is Mode.ACTIVE, snap.reason      # dropped: the real feedback still came
    report = board_report(rig, 'fl')
    assert report.level == WARN and report.malformed == 2


def test_board_fault_bits_are_a_fault(rig: Rig) -> None:
    rig.emu.boards['fl'].driver_fault = True
    snap = rig.feed(2)
    assert snap.mode is Mode.SAFE and 'driver' in snap.reason


def test_feedback_decoding_ignores_counter_echo_lag(rig: Rig) -> None:
    board = rig.hw.board('fr')
    fb = Feedback(counts=rig.emu.counts(rig.emu.boards['fr']), enabled=True,
                  watchdog_tripped=False, driver_fault=False, encoder_fault=False,
                  counter_echo=0)
    rig.sniffer.send(rig.protocol.encode_feedback(board.board_id, fb))    # a duplicate
    assert rig.feed(3).mode is Mode.ACTIVE


@pytest.mark.parametrize('rig', [{'board_watchdog_mode': 'zero_torque'}], indirect=True)
def test_stopped_host_boards_zero_within_their_timeout(rig: Rig) -> None:
    """With ``board_watchdog_mode`` zero_torque (test_hw_isolation: hold, damping)."""
    rig.feed(100, v=0.5)                      # moving
    assert any(abs(t) > 1.0 for t in rig.emu.joint_torques().values())
    t_stop = rig.clock.t                      # the process dies: no more commands at all
    while rig.clock.t - t_stop < rig.hw.board_timeout + 0.002:
        rig.clock.t += 0.001
        rig.emu.step()
        if all(t == 0.0 for t in rig.emu.joint_torques().values()):
            break
    assert all(t == 0.0 for t in rig.emu.joint_torques().values())
    assert rig.clock.t - t_stop <= rig.hw.board_timeout + 0.002
    assert all(b.watchdog_tripped for b in rig.emu.boards.values())
    for _ in range(50):                       # and stay at zero
        rig.clock.t += 0.001
        rig.emu.step()
    assert all(t == 0.0 for t in rig.emu.joint_torques().values())


def test_deactivate_sends_zero_torque_once(rig: Rig) -> None:
    rig.sent.clear()
    rig.ctrl.disable()
    rig.sniff()
    assert len(rig.sent) == len(rig.hw.boards)
    assert all(c.enable == 0 and c.torques == (0, 0, 0) for _, c in rig.sent)
    rig.sent.clear()
    rig.cycle(5)
    assert rig.sent == []
    assert all(t == 0.0 for t in rig.emu.joint_torques().values())


def test_legs_hold_until_first_targets() -> None:
    rig = make_rig()
    try:
        rig.emu.step()
        rig.ctrl.enable()
        snap = rig.cycle(round(2 * rig.hw.target_timeout / rig.hw.control_period))
        assert snap.mode is Mode.ACTIVE and snap.waiting_for_targets
        assert snap.level == OK
    finally:
        rig.close()
