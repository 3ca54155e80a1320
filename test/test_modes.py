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


"""The mode machine and the kickstand (chariot_model/modes.py), ROS-free, as a table."""

from __future__ import annotations

import math

import pytest

from chariot_model.modes import (KickstandInputs, KickstandMonitor, Mode, ModeInputs,
                                 ModeMachine, ModeParams, Phase, PHASE_MODE, phase_times,
                                 TRANSITION_TIME, TRANSITIONS, TransitionTiming)

DT = 0.005
P = ModeParams()


def run(machine: ModeMachine, inputs: ModeInputs, seconds: float) -> list:  # noqa: ANN001
    records = []
    for _ in range(round(seconds / DT)):
        records += machine.step(inputs, DT)
    return records


def test_the_table_covers_every_phase_and_reaches_every_phase() -> None:
    sources = {row.source for row in TRANSITIONS}
    targets = {row.target for row in TRANSITIONS}
    assert sources == set(Phase) and targets == set(Phase)
    assert set(PHASE_MODE.values()) == set(Mode)
    assert [m.value for m in Mode] == ['leg_wheel', 'to_wheel', 'wheel', 'to_leg_wheel']


def test_the_whole_cycle_leg_wheel_to_wheel_and_back() -> None:
    m = ModeMachine(P)
    assert m.mode is Mode.LEG_WHEEL and m.phase is Phase.WALK
    assert m.request('wheel', ModeInputs()).accepted
    records = run(m, ModeInputs(swinging=True), 0.05)      # a leg still swings: settle waits
    assert m.phase is Phase.SETTLE and [r.target for r in records] == ['to_wheel']
    run(m, ModeInputs(), P.settle_time + 2 * DT)
    assert m.phase is Phase.UNLOAD
    run(m, ModeInputs(), P.unload_time + 2 * DT)
    assert m.phase is Phase.LIFT
    run(m, ModeInputs(legs_tucked=False), 0.1)
    assert m.phase is Phase.LIFT
    records = run(m, ModeInputs(legs_tucked=True), DT)
    assert m.mode is Mode.WHEEL and records[0].source == 'to_wheel'
    assert records[0].duration == pytest.approx(P.settle_time + P.unload_time + 0.2, abs=0.03)
    assert m.request('leg_wheel', ModeInputs(speed=1.0)).accepted     # slows first
    run(m, ModeInputs(speed=1.0), 0.1)
    assert m.phase is Phase.SLOW
    run(m, ModeInputs(speed=0.0, feet_down=False), DT)
    assert m.phase is Phase.LOWER
    run(m, ModeInputs(feet_down=False), 0.1)
    assert m.phase is Phase.LOWER
    run(m, ModeInputs(feet_down=True), DT)
    assert m.phase is Phase.SHARE
    records = run(m, ModeInputs(), P.share_time + 2 * DT)
    assert m.phase is Phase.WALK and records[-1].target == 'leg_wheel'
    assert [r.target for r in m.history] == ['to_wheel', 'wheel', 'to_leg_wheel', 'leg_wheel']


@pytest.mark.parametrize('inputs, words', [
    (ModeInputs(active=False), 'bridge not active'),
    (ModeInputs(speed=3.0), 'too fast'),
])
def test_requests_that_cannot_be_served_are_refused(inputs: ModeInputs, words: str) -> None:
    m = ModeMachine(P)
    decision = m.request('wheel', inputs)
    assert not decision.accepted and words in decision.reason
    run(m, ModeInputs(), 0.1)
    assert m.phase is Phase.WALK


def test_unknown_busy_and_latched_requests() -> None:
    m = ModeMachine(P)
    assert not m.request('flying', ModeInputs()).accepted
    assert not m.request('to_wheel', ModeInputs()).accepted
    assert m.request('leg_wheel', ModeInputs()).reason == 'already in leg_wheel'
    m.request('wheel', ModeInputs())
    run(m, ModeInputs(), DT)
    busy = m.request('leg_wheel', ModeInputs())
    assert not busy.accepted and busy.reason.startswith('busy')
    run(m, ModeInputs(), P.settle_time + P.unload_time + 0.1)
    run(m, ModeInputs(fault='IMU stale (0.100 s > 0.05 s)'), DT)
    assert m.phase is Phase.KICKSTAND and m.fault is not None
    run(m, ModeInputs(feet_down=True), DT)
    assert m.phase is Phase.HOLD and m.mode is Mode.LEG_WHEEL
    refused = m.request('wheel', ModeInputs())
    assert not refused.accepted and 'fault latched: IMU stale' in refused.reason
    assert not m.request('leg_wheel', ModeInputs()).accepted     # the hold stays
    m.clear_fault()
    assert m.request('leg_wheel', ModeInputs()).accepted
    run(m, ModeInputs(), DT)
    assert m.phase is Phase.WALK


def test_every_balancing_phase_calls_the_kickstand_on_a_fault() -> None:
    for phase in (Phase.UNLOAD, Phase.LIFT, Phase.BALANCE, Phase.SLOW, Phase.LOWER):
        m = ModeMachine(P)
        m.phase = phase
        run(m, ModeInputs(fault='wheel board lost', feet_down=False), DT)
        assert m.phase is Phase.KICKSTAND, phase
        assert m.fault == 'wheel board lost'


def test_a_lift_that_never_ends_times_out_into_the_kickstand() -> None:
    m = ModeMachine(P)
    m.phase = Phase.LIFT
    run(m, ModeInputs(legs_tucked=False, feet_down=False), P.transition_timeout + 0.1)
    assert m.phase is Phase.KICKSTAND and m.fault == 'lift timed out'


def test_a_settle_that_never_ends_gives_up_without_latching() -> None:
    m = ModeMachine(P)
    m.request('wheel', ModeInputs())
    run(m, ModeInputs(swinging=True), P.transition_timeout + 0.1)
    assert m.phase is Phase.WALK and m.fault is None


@pytest.mark.parametrize('inputs, words', [
    (KickstandInputs(imu_age=0.2), 'IMU stale'),
    (KickstandInputs(imu_age=math.nan), 'IMU stale'),
    (KickstandInputs(imu_finite=False), 'not finite'),
    (KickstandInputs(imu_publishers=2), '2 publishers'),
    (KickstandInputs(pitch_error=math.radians(20.0)), 'pitch +20.0 deg'),
    (KickstandInputs(wheel_board_ok=False), 'wheel board lost'),
    (KickstandInputs(command_age=1.0), 'commands stale'),
])
def test_the_fault_table(inputs: KickstandInputs, words: str) -> None:
    cause = KickstandMonitor(P).check(inputs, DT)
    assert cause is not None and words in cause


def test_saturation_must_last() -> None:
    monitor = KickstandMonitor(P)
    steps = round(P.saturation_time / DT)
    for _ in range(steps):
        assert monitor.check(KickstandInputs(saturated=True), DT) is None
    assert 'saturated' in (monitor.check(KickstandInputs(saturated=True), DT) or '')
    assert monitor.check(KickstandInputs(), DT) is None
    assert monitor.check(KickstandInputs(saturated=True), DT) is None     # the clock restarts


def test_asking_for_the_current_mode_cancels_a_pending_request() -> None:
    """A request of the mode the robot is in, while another waits for the next step."""
    m = ModeMachine(P)
    assert m.request('wheel', ModeInputs()).accepted and m.pending is Mode.WHEEL
    stay = m.request('leg_wheel', ModeInputs())
    assert stay.accepted and 'pending wheel request is cancelled' in stay.reason
    assert m.pending is None
    run(m, ModeInputs(), 0.1)
    assert m.phase is Phase.WALK                  # served: it stayed on its legs
    assert m.request('leg_wheel', ModeInputs()).reason == 'already in leg_wheel'
    m.phase = Phase.BALANCE                       # and the same in wheel mode
    assert m.request('leg_wheel', ModeInputs()).accepted
    assert 'cancelled' in m.request('wheel', ModeInputs()).reason
    run(m, ModeInputs(), 0.1)
    assert m.phase is Phase.BALANCE


def test_a_fault_in_settle_gives_up_without_latching() -> None:
    """Still on its legs: nothing to catch, so the fault is the cause, not a latch."""
    m = ModeMachine(P)
    m.request('wheel', ModeInputs())
    run(m, ModeInputs(swinging=True), 0.05)
    assert m.phase is Phase.SETTLE
    run(m, ModeInputs(fault='wheel board lost'), DT)
    assert m.phase is Phase.WALK and m.fault is None
    assert m.history[-1].cause == 'fault: wheel board lost'
    refused = m.request('wheel', ModeInputs(fault='wheel board lost'))
    assert not refused.accepted and refused.reason == 'fault: wheel board lost'
    assert m.request('wheel', ModeInputs()).accepted      # the fault gone: served again


def test_settle_counts_its_own_feet_down_time_only() -> None:
    """Feet down while walking do not count: settle waits settle_time from its own start."""
    m = ModeMachine(P)
    run(m, ModeInputs(), 2.0)                     # walking, every foot down
    m.request('wheel', ModeInputs())
    run(m, ModeInputs(), DT)
    assert m.phase is Phase.SETTLE
    run(m, ModeInputs(), P.settle_time - 3 * DT)
    assert m.phase is Phase.SETTLE
    run(m, ModeInputs(), 4 * DT)
    assert m.phase is Phase.UNLOAD


def test_the_hold_refuses_wheel_and_clears_only_there() -> None:
    """In the hold: wheel is refused with its reason; clear_fault answers why not elsewhere."""
    m = ModeMachine(P)
    assert m.clear_fault() == m.clear_fault() and m.clear_fault().reason == 'no fault latched'
    m.phase = Phase.BALANCE
    run(m, ModeInputs(fault='commands stale (0.60 s)', feet_down=False), DT)
    assert m.phase is Phase.KICKSTAND
    early = m.clear_fault()
    assert not early.accepted and 'not in the hold (kickstand)' in early.reason
    assert m.fault == 'commands stale (0.60 s)'
    run(m, ModeInputs(feet_down=True), DT)
    assert m.phase is Phase.HOLD
    cleared = m.clear_fault()
    assert cleared.accepted and cleared.reason == 'cleared: commands stale (0.60 s)'
    assert m.fault is None and m.phase is Phase.HOLD          # the hold stays
    refused = m.request('wheel', ModeInputs())
    assert not refused.accepted and 'request leg_wheel first' in refused.reason
    assert m.request('leg_wheel', ModeInputs()).accepted
    run(m, ModeInputs(), DT)
    assert m.phase is Phase.WALK


def test_unload_ends_when_a_foot_leaves_the_ground() -> None:
    """From then on only the wheels hold the pitch: the balance law takes it at once."""
    m = ModeMachine(P)
    m.request('wheel', ModeInputs())
    run(m, ModeInputs(), P.settle_time + 2 * DT)
    assert m.phase is Phase.UNLOAD
    run(m, ModeInputs(), DT)
    assert m.phase is Phase.UNLOAD               # every foot still down: it unloads
    run(m, ModeInputs(feet_down=False), DT)
    assert m.phase is Phase.LIFT


def test_a_foot_that_never_touches_unloads_after_the_grace() -> None:
    """No swing, a foot out of its leg's reach: the legs unload after settle_grace."""
    m = ModeMachine(P)
    m.request('wheel', ModeInputs())
    run(m, ModeInputs(feet_down=False), DT)
    assert m.phase is Phase.SETTLE
    run(m, ModeInputs(feet_down=False), P.settle_grace - 2 * DT)
    assert m.phase is Phase.SETTLE
    run(m, ModeInputs(feet_down=False), 2 * DT)
    assert m.phase is Phase.UNLOAD
    assert P.settle_grace < P.transition_timeout


def to_wheel(m: ModeMachine, settle: float, speed: float = 0.0) -> list:  # noqa: ANN001
    """Ask for wheel mode (at ``speed``), settle ``settle`` s with a leg swinging, then lift."""
    assert m.request('wheel', ModeInputs(speed=speed)).accepted
    records = run(m, ModeInputs(swinging=True, speed=speed), settle)
    records += run(m, ModeInputs(), P.settle_time + P.unload_time + 4 * DT)
    records += run(m, ModeInputs(legs_tucked=True), DT)
    assert m.mode is Mode.WHEEL
    return records


def test_a_requested_transition_records_its_request_and_its_time() -> None:
    m = ModeMachine(P, t=3.0)
    start, done = to_wheel(m, 0.5, speed=-0.2)
    assert start.requested_t == done.requested_t == pytest.approx(3.0)
    assert done.request_speed == start.request_speed == pytest.approx(0.2)
    assert done.completes and not start.completes
    # from the request: the step the request waits for, settle, unload, the tuck
    assert done.since_request == pytest.approx(done.duration + DT)
    assert done.since_request == pytest.approx(0.5 + P.settle_time + P.unload_time + 5 * DT,
                                               abs=2 * DT)
    times = phase_times(m.phase_log, done.requested_t, done.t)
    assert list(times) == ['request', 'settle', 'unload', 'lift']
    assert times['request'] == pytest.approx(DT)       # the step the request waits for
    assert times['settle'] == pytest.approx(0.5 + P.settle_time, abs=2 * DT)
    assert times['unload'] == pytest.approx(P.unload_time, abs=2 * DT)
    assert sum(times.values()) == pytest.approx(done.since_request)


def test_a_transition_over_its_budget_is_late() -> None:
    """From standstill 2.0 s; the slow-down the robot computes adds to it."""
    slow = ModeMachine(P)
    done = to_wheel(slow, 2.0)[-1]          # a settle of 2 s: 2.4 s in all
    assert done.since_request > TRANSITION_TIME
    timing = TransitionTiming.of(done, 0.0, 0.0)
    assert timing is not None and timing.budget == TRANSITION_TIME and not timing.within
    moving = TransitionTiming.of(done, 0.5, 0.3)     # a slowing of 0.5 s was commanded
    assert moving is not None and moving.budget == pytest.approx(2.5) and moving.within
    quick = to_wheel(ModeMachine(P), 0.2)[-1]
    timing = TransitionTiming.of(quick, 0.0, 0.0)
    assert timing is not None and timing.within and timing.kind == 'to_wheel'
    assert TransitionTiming.of(to_wheel(ModeMachine(P), 0.2)[0], 0.0, 0.0) is None  # a start


def test_a_transition_that_gives_up_or_was_not_asked_is_not_within() -> None:
    m = ModeMachine(P)
    assert m.request('wheel', ModeInputs()).accepted
    run(m, ModeInputs(swinging=True), 0.1)
    gave_up = run(m, ModeInputs(swinging=True, fault='IMU stale'), DT)[-1]
    assert (gave_up.source, gave_up.target) == ('to_wheel', 'leg_wheel')
    timing = TransitionTiming.of(gave_up, 0.0, 0.0)
    assert timing is not None and timing.since_request < 1.0 and not timing.within
    # the kickstand: no request, so no budget (the fault table's bounds judge it)
    to_wheel(m, 0.1)
    kicked = run(m, ModeInputs(fault='IMU stale'), DT)
    assert kicked[-1].target == 'to_leg_wheel' and kicked[-1].requested_t is None
    caught = run(m, ModeInputs(feet_down=True), DT)[-1]
    assert caught.requested_t is None and TransitionTiming.of(caught, 0.0, 0.0) is None
