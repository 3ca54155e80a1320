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
Wheel mode in hw_bridge's control cycle, ROS-free: the bridge's Controller, hand-stepped.

The chain of chariot-hil without DDS: a :class:`chariot_hw.controller.Controller` with wheel
mode on a python-can virtual bus, the emulated boards and the PyBullet robot
(``wheel_mode_physics``) of :class:`chariot_hil.lockstep.Hil`, the IMU model's samples
offered to the bridge's IMU intake, stance foot targets and the wheel command offered as the
gait node would; every physics step checked (body contact, leg joint speeds).  Checked: both
transitions from standstill within 2 s, tilt within 5 deg, the legs never beyond
``robot.joint_speed_max``, 1.5 m/s within 10 %; the transition to leg_wheel asked at 1.5 m/s
(the braking counterweight legs within 0.8 of their limit); a push at rest, after which the
tucked legs' ringing dies out; the kickstand on a silent IMU and on a silent
wheel board (the legs catch the body, which never touches the ground), on NaN samples
interleaved by a second ``imu/data`` publisher and on ``cmd_vel_limited`` stopping (the gait
node gone: ``commands stale`` after ``wheel_mode.command_timeout``), each while driving, at
0.5 and at 1.5 m/s, the legs within ``robot.joint_speed_max`` throughout the kickstand; a
leg board isolated in wheel mode; the report says not available outside the active mode; the
cycle's clear of a latched fault (``locomotion_clear_fault``): refused in the kickstand and
while the safe state is latched, taken in the hold, after which wheel mode comes again.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
import itertools
import math

import can
import pytest
from ros_helpers import CONFIG

from chariot_hil.lockstep import Hil
from chariot_hw.board_config import channel_config
from chariot_hw.config import load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.snapshot import Mode
from chariot_model.balance import balance_from_params
from chariot_model.feet import FootTarget, stance
from chariot_model.geometry import load_robot
from chariot_model.imu import ImuModel, ImuParams, pitch_of
from chariot_model.kinematics import robot_kinematics
from chariot_model.modes import modes_from_params, Phase
from chariot_model.params_file import node_section, read_parameter_file, SHARED
from chariot_sim.params import SimParams
from chariot_sim.physics import ChariotSim

GAIT_EVERY = 4               # control cycles between foot_targets / cmd_vel_limited (20 ms)
SWITCH_TIME = 2.0            # [s] from a request at standstill to the mode (issue 19)
TILT_MAX = 5.0               # [deg] through a transition from standstill
KICKSTAND_TILT = 15.0        # [deg] while the kickstand catches the body
KICKSTAND_TIME = 0.35        # [s] from the detection to the kickstand
_CHANNELS = itertools.count()


class Rig:
    """The bridge's controller, the boards and the physics, stepped by hand."""

    def __init__(self) -> None:
        """Build the chain on a channel of its own, enabled, standing."""
        self.robot = load_robot(CONFIG)
        self.hw = load_hw_config(CONFIG, self.robot)
        shared = node_section(read_parameter_file(CONFIG), SHARED)
        self.modes = modes_from_params(shared)
        channel = f'wheel-bridge-{next(_CHANNELS)}'
        self.buses = [can.Bus(interface='virtual', channel=channel) for _ in range(2)]
        self.sim = ChariotSim(self.robot, SimParams(wheel_mode_physics=True))
        self.hil = Hil(self.sim, self.hw, self.buses[1])
        self.ctrl = Controller(self.buses[0], self.hil.clock, self.hw, self.robot,
                               wheel_mode=(balance_from_params(shared), self.modes))
        self.imu = ImuModel(ImuParams(), self.robot.imu_offset)
        self.imu_on = True
        self.imu_sequence = 0           # the robot's IMU numbers its publications
        self.intruder: int | None = None    # a second publisher's numbering (None: none)
        self.commands_on = True         # cmd_vel_limited offered (False: the gait node gone)
        self.steps = round(self.hw.control_period / self.sim.params.physics_dt)
        self.names = list(self.robot.leg_names)
        self.feet = stance(self.robot)
        self.cycles = 0
        self.sequence = 0
        self.v = 0.0
        self.max_tilt = 0.0             # [deg] since the last reset_figures
        self.body_contact = False
        self.joint_speed = 0.0          # [-] largest leg joint speed over its limit
        self.fastest_at = (0.0, '')     # when, in which phase
        limits = self.robot.joint_speed_max
        names = self.sim.joints().names
        self._legs = [(names.index(name), limits[k]) for kin in robot_kinematics(self.robot)
                      for k, name in enumerate(kin.joint_names)]
        self.hil.step()
        assert self.ctrl.wait_for_boards(0.0) == []
        self.ctrl.enable()

    @property
    def phase(self) -> Phase:
        """Return the phase of the bridge's mode machine."""
        assert self.ctrl.wheel is not None
        return self.ctrl.wheel.driver.phase

    @property
    def t(self) -> float:
        """Return the HIL time [s]."""
        return self.hil.clock.t

    def cycle(self) -> None:
        """One control cycle, then its physics steps (the IMU sampled every step)."""
        if self.cycles % GAIT_EVERY == 0:
            self.sequence += 1
            self.ctrl.offer_targets(self.names, [f.position for f in self.feet],
                                    [(0.0, 0.0, 0.0)] * len(self.feet), self.sequence)
            if self.commands_on:
                self.ctrl.offer_wheels(self.v, 0.0)
        self.cycles += 1
        self.ctrl.step()
        for _ in range(self.steps):
            self.hil.step()
            samples = self.imu.update(self.t, self.sim.body_state)
            if self.imu_on:
                for sample in samples:
                    self.imu_sequence += 1
                    self.ctrl.offer_imu(sample, self.imu_sequence)
                    if self.intruder is not None:   # its NaN sample interleaved
                        self.intruder += 1
                        self.ctrl.offer_imu(replace(sample, orientation=(math.nan,) * 4,
                                                    angular_velocity=(math.nan,) * 3),
                                            self.intruder)
            self.max_tilt = max(self.max_tilt, abs(math.degrees(pitch_of(
                self.sim.body_state().orientation))))
            self.body_contact = self.body_contact or self.sim.body_ground_contact()
            velocity = self.sim.joints().velocity
            fastest = max(abs(velocity[i]) / limit for i, limit in self._legs)
            if fastest > self.joint_speed:
                self.joint_speed, self.fastest_at = fastest, (self.t, self.phase.value)

    def run(self, seconds: float) -> None:
        """Run ``seconds`` of HIL time."""
        for _ in range(round(seconds / self.hw.control_period)):
            self.cycle()

    def until(self, phase: Phase, within: float) -> float:
        """Run until the machine is in ``phase``; return when (fail after ``within`` [s])."""
        end = self.t + within
        while self.phase is not phase:
            assert self.t < end, f'{phase.value} not within {within} s: {self.phase.value}'
            self.cycle()
        return self.t

    def to_wheel(self) -> float:
        """Ask for wheel mode at standstill; return how long it took."""
        t0 = self.t
        assert self.ctrl.offer_locomotion('wheel')
        return self.until(Phase.BALANCE, SWITCH_TIME) - t0

    def wheel_watchdog(self) -> list[object]:
        """Return the wheel board's watchdog setting per channel, as the board last took it."""
        board = self.hil.emulator.boards['wheels']
        return board.watchdog_config[:len(board.spec.joints)]

    def reset_figures(self) -> None:
        """Restart the tilt, contact and joint-speed figures."""
        self.max_tilt, self.body_contact, self.joint_speed = 0.0, False, 0.0

    def close(self) -> None:
        """Shut the buses and the physics down."""
        for bus in self.buses:
            bus.shutdown()
        self.sim.close()


@pytest.fixture
def rig() -> Iterator[Rig]:
    """Yield a fresh chain, standing on its legs (walk)."""
    r = Rig()
    r.run(0.5)
    yield r
    r.close()


def test_transitions_and_speed(rig: Rig) -> None:
    up = rig.to_wheel()
    print(f'leg_wheel -> wheel {up:.3f} s, max |pitch| {rig.max_tilt:.2f} deg, leg joints '
          f'at most {100 * rig.joint_speed:.0f} % of their speed limit {rig.fastest_at}')
    assert rig.max_tilt <= TILT_MAX and not rig.body_contact
    assert rig.joint_speed <= 1.0
    assert rig.ctrl.snapshot.locomotion is not None
    assert rig.ctrl.snapshot.locomotion.legs_tucked
    # balancing, the wheel board's own watchdog damps (hold's full brake tips the body)
    assert rig.wheel_watchdog() == [channel_config(rig.hw, 3, c, wheel_mode=True)
                                    for c in range(2)]
    rig.reset_figures()
    rig.run(0.5)                       # the tuck's end: the tucked legs must not ring
    print(f'tucked, balancing: leg joints at most {100 * rig.joint_speed:.0f} % of their '
          f'speed limit {rig.fastest_at}')
    assert rig.joint_speed <= 1.0
    rig.v = 1.5
    rig.run(4.0)
    speed = rig.sim.base().linear[0]
    print(f'wheel mode at 1.5 m/s commanded: {speed:.3f} m/s (ground truth)')
    assert speed == pytest.approx(1.5, rel=0.1)
    rig.v = 0.0
    rig.run(5.0)
    print(f'stopped: {rig.sim.base().linear[0]:+.3f} m/s')
    rig.reset_figures()
    t0 = rig.t
    assert rig.ctrl.offer_locomotion('leg_wheel')
    lowered = rig.until(Phase.LOWER, SWITCH_TIME) - t0
    down = rig.until(Phase.WALK, SWITCH_TIME) - t0
    print(f'slowing took {lowered:.3f} s')
    rig.run(0.5)
    print(f'wheel -> leg_wheel {down:.3f} s, max |pitch| {rig.max_tilt:.2f} deg, leg joints '
          f'at most {100 * rig.joint_speed:.0f} % of their speed limit {rig.fastest_at}')
    assert rig.max_tilt <= TILT_MAX and not rig.body_contact
    assert rig.joint_speed <= 1.0
    assert rig.ctrl.mode is Mode.ACTIVE
    assert rig.ctrl.wheel is not None and rig.ctrl.wheel.driver.machine.fault is None
    assert rig.wheel_watchdog() == [channel_config(rig.hw, 3, c) for c in range(2)]  # as ever


BRAKING_SPEED = 1.5          # [m/s] a to_leg_wheel asked at this speed (test_wheel_mode_hil)
BRAKING_JOINT_SPEED = 0.8    # [-] of the leg joint speed limit: the limit with a margin
SLOW_TIME = 8.0              # [s] a bound on the slowing from BRAKING_SPEED (4.7 s measured)


def test_braking_transition_at_speed(rig: Rig) -> None:
    """
    The transition to leg_wheel asked at 1.5 m/s: the counterweight legs, the body braking.

    The law brakes at its acceleration bound and the counterweight shifts the legs' centre of
    mass back (Eq. B-5) while the body decelerates; the legs then come down and land.  With
    the knee's ``tuck_kp`` at 100 the tucked leg's 13 Hz hip-knee mode was unstable in the
    5 ms loop: a front knee 0.2 s into ``slow`` reached 0.80-1.01 of its limit here (0.88
    after these 4 s; 0.71-1.11 over DDS).  Every physics step's joint speeds are checked (not
    10 ms samples): from the request to ``walk`` within BRAKING_JOINT_SPEED, the body within
    TILT_MAX (wheel mode's bound braking at its limit); then walking within the limit.
    """
    rig.to_wheel()
    rig.v = BRAKING_SPEED
    rig.run(4.0)
    assert rig.sim.base().linear[0] == pytest.approx(BRAKING_SPEED, rel=0.1)
    rig.reset_figures()
    t0 = rig.t
    assert rig.ctrl.offer_locomotion('leg_wheel')
    slowed = rig.until(Phase.LOWER, SLOW_TIME) - t0
    slowing = rig.joint_speed, rig.fastest_at
    down = rig.until(Phase.WALK, SWITCH_TIME) - t0
    braking = rig.joint_speed, rig.fastest_at, rig.max_tilt      # the request to walk
    rig.run(0.5)
    print(f'wheel -> leg_wheel asked at {BRAKING_SPEED} m/s: slowing {slowed:.3f} s (leg '
          f'joints at most {100 * slowing[0]:.0f} % of their speed limit {slowing[1]}), walk '
          f'{down:.3f} s after the request (leg joints at most {100 * braking[0]:.0f} % '
          f'{braking[1]}, max |pitch| {braking[2]:.2f} deg); with 0.5 s of walk: max |pitch| '
          f'{rig.max_tilt:.2f} deg, leg joints at most {100 * rig.joint_speed:.0f} % of their '
          f'speed limit {rig.fastest_at}')
    assert braking[0] <= BRAKING_JOINT_SPEED
    assert braking[2] <= TILT_MAX
    # walking on (the rig's fixed stance targets, not a gait restarted from the measured
    # stance): within the limit itself
    assert rig.joint_speed <= 1.0
    assert not rig.body_contact
    assert rig.ctrl.mode is Mode.ACTIVE, rig.ctrl.reason
    assert rig.ctrl.wheel is not None and rig.ctrl.wheel.driver.machine.fault is None


PUSH = (150.0, 0.1)          # [N], [s]: issue 19's 15 N s push at the body
RUNG_OUT = 0.1               # [-] of the speed limit: the tucked legs 1 s after the push


def test_tucked_legs_after_a_push(rig: Rig) -> None:
    """
    A 15 N s push balancing at rest: the tucked legs' ringing dies out, it does not grow.

    With the knee's ``tuck_kp`` at 100 (hip ``tuck_kd`` 2) the tucked legs' 13 Hz mode grew
    by itself (the knees at 65 % of their speed limit after 2 s balancing at rest) and a push
    set them at 66-69 % from 1 s after it on; now they are below ``RUNG_OUT`` by then.
    """
    rig.to_wheel()
    rig.run(0.5)
    rig.reset_figures()
    rig.sim.push((PUSH[0], 0.0, 0.0), PUSH[1])
    rig.run(1.0)
    pushed = rig.joint_speed, rig.fastest_at, rig.max_tilt
    rig.reset_figures()
    rig.run(0.5)
    print(f'push {PUSH[0] * PUSH[1]:g} N s at rest: the first 1 s max |pitch| {pushed[2]:.2f} '
          f'deg, leg joints at most {100 * pushed[0]:.0f} % of their speed limit {pushed[1]}; '
          f'1-1.5 s after it {100 * rig.joint_speed:.1f} % {rig.fastest_at}')
    assert pushed[2] > 1.0               # the push reached the body (it pitched)
    assert pushed[0] <= 1.0 and not rig.body_contact
    assert rig.joint_speed <= RUNG_OUT
    assert rig.phase is Phase.BALANCE


# the feet (x, y) [m] where chariot-hil's gait node left them after walking 3 s at 0.3 m/s
# and standing 1.5 s (test_wheel_mode_hil, 2026-12-22: the joints at the bridge's unload):
# left feet behind, right feet ahead of the home stance, yaws 0.29 / 0.79 / 0.72 / 0.33 rad
WALKED_FEET = ((0.336, 0.623), (0.890, -0.624), (-0.827, 0.617), (-0.319, -0.618))
WALKED_LIFT_TIME = 1.0       # [s] of lift from that stance (hip kd 2: 1.65 s, chariot-hil 5 s)


def test_to_wheel_from_a_walked_stance(rig: Rig) -> None:
    """
    A to_wheel from where walking left the feet: the tucked legs settle in lift.

    From the home stance every leg moves alike and the lift takes 0.5 s; from a walked
    stance the legs move unlike (the yaws 0.4-0.7 rad to the tuck's) and set the tucked legs
    and the body on its wheels ringing at about 2.3 Hz: with the hip's ``tuck_kd`` at 2 it
    rang 1.65 s here (and on chariot-hil up to ``transition_timeout``: the kickstand).
    """
    rig.feet = [FootTarget(x, y, rig.robot.ground_z) for x, y in WALKED_FEET]
    rig.run(1.5)
    rig.reset_figures()
    t0 = rig.t
    assert rig.ctrl.offer_locomotion('wheel')
    lifting = rig.until(Phase.LIFT, SWITCH_TIME) - t0
    balancing = rig.until(Phase.BALANCE, SWITCH_TIME) - t0
    print(f'walked stance -> wheel {balancing:.3f} s (lift {balancing - lifting:.3f} s), max '
          f'|pitch| {rig.max_tilt:.2f} deg, leg joints at most {100 * rig.joint_speed:.0f} % '
          f'of their speed limit {rig.fastest_at}')
    assert balancing - lifting <= WALKED_LIFT_TIME
    assert rig.max_tilt <= TILT_MAX and not rig.body_contact
    assert rig.joint_speed <= 1.0
    assert rig.ctrl.mode is Mode.ACTIVE, rig.ctrl.reason


@pytest.mark.parametrize('fault', ['imu', 'silent wheels'])
def test_kickstand(rig: Rig, fault: str) -> None:
    rig.to_wheel()
    rig.run(1.0)
    rig.reset_figures()
    t0 = rig.t
    if fault == 'imu':
        rig.imu_on = False
    else:
        rig.hil.inject(fault)
    kick = rig.until(Phase.KICKSTAND, 1.0) - t0
    rig.until(Phase.HOLD, 2.0)
    rig.run(1.0)
    assert rig.ctrl.wheel is not None
    cause = rig.ctrl.wheel.driver.machine.fault
    report = rig.ctrl.snapshot.locomotion
    print(f'{fault}: kickstand {kick:.3f} s after the fault ({cause}), max |pitch| '
          f'{rig.max_tilt:.2f} deg, body contact {rig.body_contact}, bridge '
          f'{rig.ctrl.mode.value}, leg joints at most {100 * rig.joint_speed:.0f} % of their '
          f'speed limit {rig.fastest_at}')
    assert cause is not None and report is not None and report.fault == cause
    assert rig.max_tilt <= KICKSTAND_TILT and not rig.body_contact
    assert rig.joint_speed <= 1.0      # the kickstand's descent (8 rad/s asked: 3.5x before)
    if fault == 'imu':        # detected after imu_timeout; the bridge stays active
        assert 'IMU stale' in cause
        assert kick <= rig.modes.imu_timeout + KICKSTAND_TIME
        assert rig.ctrl.mode is Mode.ACTIVE, rig.ctrl.reason
        rig.imu_on = True              # ~/reset leaves the hold: the gait restarts
        assert rig.ctrl.request_reset()
        rig.run(0.1)
        assert rig.phase is Phase.WALK and rig.ctrl.wheel.driver.machine.fault is None
    else:                     # the board's fault latches the safe state: the legs catch
        assert rig.ctrl.mode is Mode.SAFE and 'wheels' in rig.ctrl.reason
        assert kick <= KICKSTAND_TIME + rig.hw.feedback_timeout_cycles * rig.hw.control_period
        assert report is not None and not report.available
        rig.ctrl.disable()             # the drivers off: the machine starts again on the legs
        rig.ctrl.enable()
        assert rig.phase is Phase.WALK and rig.ctrl.wheel is not None
        assert rig.ctrl.wheel.driver.machine.fault is None


def test_leg_board_isolated_in_wheel_mode(rig: Rig) -> None:
    rig.to_wheel()
    rig.run(0.5)
    rig.reset_figures()
    rig.hil.inject('silent fl')
    rig.until(Phase.HOLD, 3.0)
    rig.run(1.0)
    print(f'fl silent in wheel mode: {rig.ctrl.reason}; max |pitch| {rig.max_tilt:.2f} deg, '
          f'body contact {rig.body_contact}; board actions '
          f'{[a.value for a in rig.ctrl.actions]}')
    assert rig.ctrl.mode is Mode.SAFE and 'fl' in rig.ctrl.reason
    assert rig.ctrl.snapshot.isolated and rig.ctrl.snapshot.isolated[0][0] == 'fl'
    assert not rig.body_contact and rig.max_tilt <= KICKSTAND_TILT


@pytest.mark.parametrize('fault', ['second imu publisher', 'commands stopped'])
def test_kickstand_while_driving(rig: Rig, fault: str) -> None:
    """
    A second publisher's NaN samples, or no more commands, at 0.5 m/s: caught, in hold.

    Either way the balance law lets go at the kickstand (no IMU to trust; no command to drive
    by): the wheels' velocity loop rolls out from the speed at the fault
    (``hw_bridge.kickstand_roll_decel``, then ``kickstand_decel``) and is at rest in the hold.
    """
    rig.to_wheel()
    rig.v = 0.5
    rig.run(2.0)
    rig.reset_figures()
    t0 = rig.t
    if fault == 'second imu publisher':
        rig.intruder = 0
    else:
        rig.commands_on = False
    kick = rig.until(Phase.KICKSTAND, 1.0) - t0
    wheel = rig.ctrl.wheel
    assert wheel is not None and wheel.rolling is not None    # no law: the wheels roll out
    assert 0.0 < wheel.rolling <= wheel.body_speed() + 0.05     # from the speed at the fault
    down = rig.until(Phase.HOLD, 2.0) - t0
    rig.run(1.0)
    assert rig.ctrl.wheel is not None and rig.ctrl.wheel.rolling is None    # at rest
    cause = rig.ctrl.wheel.driver.machine.fault
    print(f'{fault} at 0.5 m/s: kickstand {kick:.3f} s after it ({cause}), legs down '
          f'{down:.3f} s, max |pitch| {rig.max_tilt:.2f} deg, body contact '
          f'{rig.body_contact}, bridge {rig.ctrl.mode.value} ({rig.ctrl.reason}), leg joints '
          f'at most {100 * rig.joint_speed:.0f} % of their speed limit {rig.fastest_at}')
    assert cause is not None
    assert rig.max_tilt <= KICKSTAND_TILT and not rig.body_contact
    assert rig.joint_speed <= 1.0
    assert rig.phase is Phase.HOLD
    if fault == 'second imu publisher':     # caught at its first sample
        assert cause.startswith('imu/data from 2 publishers')
        assert kick <= KICKSTAND_TIME
        assert rig.ctrl.imu_intake.rejected_second_source > 0
    else:                                   # its own timeout, not the bridge's target_timeout
        assert cause.startswith('commands stale')
        timeout = rig.modes.command_timeout
        assert float(cause.split('(')[1].split()[0]) >= timeout
        offered = GAIT_EVERY * rig.hw.control_period    # the last command: this much before
        assert timeout - offered <= kick <= timeout + offered + 0.01


def clear(rig: Rig) -> tuple[bool, str]:
    """Ask the cycle to clear wheel mode's fault (``locomotion_clear_fault``); its answer."""
    phase = rig.phase
    assert rig.ctrl.request_clear_fault()
    rig.cycle()                        # taken by the next cycle
    answer = rig.ctrl.clear_answer
    print(f'clear_fault in {phase.value}: {answer.accepted} {answer.reason!r}')
    return answer.accepted, answer.reason


def test_clear_fault_in_the_hold_then_wheel_mode_again(rig: Rig) -> None:
    """
    The IMU silent in wheel mode: refused in the kickstand, cleared in the hold, wheel again.

    Cleared, the machine leaves the hold onto the legs (it follows leg_wheel, as the gait
    node's hold publishes); wheel mode is then accepted and reached again.
    """
    assert clear(rig) == (True, 'no fault latched')
    rig.to_wheel()
    rig.run(0.5)
    rig.imu_on = False
    rig.until(Phase.KICKSTAND, 1.0)
    accepted, reason = clear(rig)
    assert not accepted and reason.startswith('not in the hold (kickstand)')
    assert rig.ctrl.wheel is not None and rig.ctrl.wheel.driver.machine.fault is not None
    rig.until(Phase.HOLD, 2.0)
    rig.imu_on = True
    rig.run(0.5)
    assert rig.phase is Phase.HOLD            # the hold stays until cleared
    accepted, reason = clear(rig)
    assert accepted and reason.startswith('cleared: IMU stale')
    rig.run(0.5)
    assert rig.phase is Phase.WALK and rig.ctrl.wheel.driver.machine.fault is None
    assert rig.ctrl.mode is Mode.ACTIVE
    report = rig.ctrl.snapshot.locomotion
    assert report is not None and report.fault is None and report.available
    rig.reset_figures()
    up = rig.to_wheel()
    print(f'wheel mode again {up:.3f} s after the clear, max |pitch| {rig.max_tilt:.2f} deg')
    assert rig.max_tilt <= TILT_MAX and not rig.body_contact


def test_clear_fault_refused_while_the_safe_state_is_latched(rig: Rig) -> None:
    """The wheel board lost: the bridge's safe state; only ~/reset clears both."""
    rig.to_wheel()
    rig.run(0.5)
    rig.hil.inject('silent wheels')
    rig.until(Phase.HOLD, 2.0)
    accepted, reason = clear(rig)
    assert not accepted
    assert reason.startswith('hw_bridge safe (latched: ') and 'wheels' in reason
    assert reason.endswith('~/reset clears it and the kickstand fault')
    assert rig.ctrl.wheel is not None and rig.ctrl.wheel.driver.machine.fault is not None
    assert rig.phase is Phase.HOLD


@pytest.mark.parametrize('fault', ['imu', 'second imu publisher', 'commands stopped',
                                   'silent wheels'])
def test_kickstand_at_speed(rig: Rig, fault: str) -> None:
    """
    The kickstand at 1.5 m/s (issue 19's chariot-hil case, hand-stepped): caught, in hold.

    The balance law lets go (no IMU to trust, no command), the wheels roll out
    (``hw_bridge.kickstand_roll_decel`` / ``kickstand_decel``: a hard stop pitched the body
    onto legs still coming down, 16-30 deg over DDS) while the legs come down at
    ``tuck_speed_max``, within their joint speed limit.  Without the wheel board the bridge
    drives no wheel: its own watchdog does, after ``board_timeout``, as the bridge last set it
    while balancing (damping at ``hw_bridge.wheel_mode_watchdog_damping``); with
    ``board_watchdog_mode``'s hold, which brakes the wheels at full torque, the body pitched
    19.5 deg forward onto the front legs (the target: 15 deg).
    """
    rig.to_wheel()
    rig.v = 1.5
    rig.run(2.0)
    if fault == 'commands stopped':       # the law brakes to zero from target_timeout on
        rig.reset_figures()
        rig.commands_on = False
        rig.until(Phase.KICKSTAND, 1.0)   # (the kickstand's figures from then on)
        print(f'the balance law braking to the zero command: leg joints at most '
              f'{100 * rig.joint_speed:.0f} % of their speed limit {rig.fastest_at}')
        assert rig.joint_speed <= 1.0     # the tucked legs under the body's deceleration
    rig.reset_figures()
    t0 = rig.t
    if fault == 'imu':
        rig.imu_on = False
    elif fault == 'second imu publisher':
        rig.intruder = 0
    elif fault == 'silent wheels':
        rig.hil.inject(fault)
    kick = rig.until(Phase.KICKSTAND, 1.0) - t0
    end, down = t0 + 3.0, None
    while rig.t < end:
        rig.cycle()
        if down is None and rig.phase is Phase.HOLD:
            down = rig.t - t0
    assert rig.ctrl.wheel is not None
    cause = rig.ctrl.wheel.driver.machine.fault
    print(f'{fault} at 1.5 m/s: kickstand {kick:.3f} s after it ({cause}), legs down '
          f'{down} s, max |pitch| {rig.max_tilt:.2f} deg, body contact {rig.body_contact}, '
          f'speed {rig.sim.base().linear[0]:+.3f} m/s, bridge {rig.ctrl.mode.value} '
          f'({rig.ctrl.reason}), leg joints at most {100 * rig.joint_speed:.0f} % of their '
          f'speed limit {rig.fastest_at}, landed {rig.ctrl.wheel.landed}')
    assert cause is not None and not rig.body_contact and down is not None
    assert abs(rig.sim.base().linear[0]) < 0.1          # stopped
    assert rig.joint_speed <= 1.0
    assert 'encoder jump' not in rig.ctrl.reason       # no board isolated by the impact
    assert rig.max_tilt <= KICKSTAND_TILT
    report = rig.ctrl.snapshot.locomotion
    assert report is not None
    if fault == 'silent wheels':     # no wheel counts: the speed unknown, not the last one held
        assert not rig.ctrl.snapshot.odom.known and report.speed == 0.0
    else:
        assert rig.ctrl.snapshot.odom.known and abs(report.speed) < 0.1


@pytest.mark.parametrize('speed', [1.0, 1.5])
def test_to_leg_wheel_asked_at_speed_brakes_to_rest(rig: Rig, speed: float) -> None:
    """
    ``leg_wheel`` asked driving: the bridge's ``slow`` brakes to rest in finite time.

    The stop (``BalanceStep.step(stop=True)``, docs/wheel-mode.md "The stop to rest"): back
    in the gait's walk within 2.0 s plus the least slowing (speed / acceleration limit) and
    the stop's jerk ramps, the body's tilt within wheel mode's 5 deg bound for braking at its
    limit, the counterweight legs within their speed limit (at ``stop_jerk`` 1.0 m/s^3 a knee
    rang up to an encoder jump and the kickstand), no fault, no body contact.  Before the
    stop the first-order reference took 4.2-4.7 s of slowing alone.
    """
    assert rig.to_wheel() <= SWITCH_TIME
    rig.v = speed
    rig.run(speed + 3.0)
    assert rig.ctrl.wheel is not None
    driver = rig.ctrl.wheel.driver
    law = driver.law
    rig.reset_figures()
    t0 = rig.t
    assert rig.ctrl.offer_locomotion('leg_wheel')
    down = rig.until(Phase.WALK, 6.0) - t0
    within = SWITCH_TIME + speed / law.accel_limit + law.accel_limit / law.params.stop_jerk
    print(f'wheel -> leg_wheel asked at {speed} m/s: {down:.3f} s (within {within:.2f} s), '
          f'max |pitch| {rig.max_tilt:.2f} deg, leg joints at most '
          f'{100 * rig.joint_speed:.0f} % of their speed limit {rig.fastest_at}')
    assert down <= within
    assert rig.max_tilt <= TILT_MAX and not rig.body_contact
    assert rig.joint_speed <= 1.0
    assert driver.machine.fault is None and rig.ctrl.mode is Mode.ACTIVE
