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
The locomotion mode machine and the kickstand (ROS-free: gait node, chariot-scenario, bridge).

The paper's two modes (Sec. 1): ``leg_wheel`` (the free gait) and ``wheel`` (legs lifted, the
body balanced on its wheels by :mod:`chariot_model.balance`), and the two transitions between
them, ``to_wheel`` and ``to_leg_wheel``: the four names of the ``locomotion_mode`` topic
(:class:`Mode`).  Inside a mode the machine is in one :class:`Phase`; :data:`TRANSITIONS` is
the whole machine as an explicit table (phase, condition, next phase), which
:meth:`ModeMachine.step` runs and docs/wheel-mode.md draws:

- to wheel: the gait brings every foot down (``settle``: zero command until no leg swings and
  every foot touches), the legs unload (``unload``: the feet rise slowly, the wheels hold
  still: while the feet grip the ground a wheel torque would only spin the wheels), the
  balance law takes the pitch as the legs lift to the tucked pose (``lift``: after
  ``unload_time``, or as soon as a foot leaves the ground, since from then on nothing but
  the wheels holds the pitch), then ``wheel`` (``balance``);
- to leg-wheel: the robot slows to a stop (``slow``), the legs come down to the stance until
  every foot touches (``lower``, landing on contact), the weight is shared with the wheels back
  in their velocity loop (``share``), and the gait restarts from the measured stance
  (``walk``);
- the kickstand: in ``unload``, ``lift``, ``balance``, ``slow`` or ``lower`` a fault
  (:class:`KickstandMonitor`: IMU stale, a non-finite IMU sample, IMU data from a second
  publisher, pitch beyond its bound, wheel torque saturated too long, wheel board lost,
  commands stale) brings the legs down at once to catch the body instead of cutting torque
  (``kickstand``) and ends in the leg-wheel hold (``hold``); the fault stays latched until
  :meth:`ModeMachine.clear_fault` (served in the hold only).  A fault in ``settle`` (the
  feet still down) gives up the transition without latching: it is the record's cause.

A request that cannot be served is refused with its reason (:meth:`ModeMachine.request`):
unknown mode, a fault latched or present, the bridge not active, too fast, a transition
under way, or wheel from the hold (leg_wheel first).  An accepted request waits for the next
:meth:`ModeMachine.step` (:attr:`ModeMachine.pending`); asking meanwhile for the mode the
robot is in cancels it.
Imports the standard library and :mod:`chariot_model`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
import enum
import math
from typing import Any, NamedTuple

from chariot_model.schema import check_values, default_of, flatten, ParamSpec
from chariot_model.validation import require


class Mode(str, enum.Enum):
    """The locomotion mode (the ``locomotion_mode`` topic's values)."""

    LEG_WHEEL = 'leg_wheel'
    TO_WHEEL = 'to_wheel'
    WHEEL = 'wheel'
    TO_LEG_WHEEL = 'to_leg_wheel'


class Phase(str, enum.Enum):
    """What the legs and the wheels do; each phase belongs to one :class:`Mode`."""

    WALK = 'walk'              # leg_wheel: the gait runs, wheels in their velocity loop
    HOLD = 'hold'              # leg_wheel after the kickstand: legs hold, wheels stopped
    SETTLE = 'settle'          # to_wheel: zero command until every foot is down
    UNLOAD = 'unload'          # to_wheel: wheels hold still, the feet rise slowly (unload)
    LIFT = 'lift'              # to_wheel: the balance law takes the pitch, legs to the tuck
    BALANCE = 'balance'        # wheel: balancing, following (v, omega)
    SLOW = 'slow'              # to_leg_wheel: balancing, the law's stop brakes to rest
    LOWER = 'lower'            # to_leg_wheel: legs to the stance until every foot touches
    SHARE = 'share'            # to_leg_wheel: feet hold, wheels back to their velocity loop
    KICKSTAND = 'kickstand'    # to_leg_wheel after a fault: legs down at once

    @property
    def mode(self) -> Mode:
        """Return the mode this phase belongs to."""
        return PHASE_MODE[self]

    @property
    def balancing(self) -> bool:
        """Tell whether the balance law drives the wheels in this phase."""
        return self in (Phase.LIFT, Phase.BALANCE, Phase.SLOW, Phase.LOWER, Phase.KICKSTAND)


# The phases in which the gait drives the legs (foot targets of the free gait); in the others
# the wheel-mode driver moves them in joint space (chariot_model.wheel_driver).
GAIT_PHASES = (Phase.WALK, Phase.SETTLE)

PHASE_MODE: dict[Phase, Mode] = {
    Phase.WALK: Mode.LEG_WHEEL, Phase.HOLD: Mode.LEG_WHEEL,
    Phase.SETTLE: Mode.TO_WHEEL, Phase.UNLOAD: Mode.TO_WHEEL, Phase.LIFT: Mode.TO_WHEEL,
    Phase.BALANCE: Mode.WHEEL,
    Phase.SLOW: Mode.TO_LEG_WHEEL, Phase.LOWER: Mode.TO_LEG_WHEEL,
    Phase.SHARE: Mode.TO_LEG_WHEEL, Phase.KICKSTAND: Mode.TO_LEG_WHEEL,
}


class Transition(NamedTuple):
    """One row of the machine: in ``source``, when ``condition`` holds, go to ``target``."""

    source: Phase
    condition: str
    target: Phase


# The machine (first matching row wins; conditions: :meth:`ModeMachine._holds`).
TRANSITIONS: tuple[Transition, ...] = (
    Transition(Phase.WALK, 'wheel requested', Phase.SETTLE),
    Transition(Phase.SETTLE, 'fault', Phase.WALK),
    Transition(Phase.SETTLE, 'timeout', Phase.WALK),
    Transition(Phase.SETTLE, 'feet down for settle_time', Phase.UNLOAD),
    Transition(Phase.SETTLE, 'no swing for settle_grace', Phase.UNLOAD),
    Transition(Phase.UNLOAD, 'fault', Phase.KICKSTAND),
    Transition(Phase.UNLOAD, 'a foot left the ground', Phase.LIFT),
    Transition(Phase.UNLOAD, 'unload_time elapsed', Phase.LIFT),
    Transition(Phase.LIFT, 'fault', Phase.KICKSTAND),
    Transition(Phase.LIFT, 'timeout', Phase.KICKSTAND),
    Transition(Phase.LIFT, 'legs tucked', Phase.BALANCE),
    Transition(Phase.BALANCE, 'fault', Phase.KICKSTAND),
    Transition(Phase.BALANCE, 'leg_wheel requested', Phase.SLOW),
    Transition(Phase.SLOW, 'fault', Phase.KICKSTAND),
    Transition(Phase.SLOW, 'stopped', Phase.LOWER),
    Transition(Phase.LOWER, 'fault', Phase.KICKSTAND),
    Transition(Phase.LOWER, 'timeout', Phase.KICKSTAND),
    Transition(Phase.LOWER, 'feet touch', Phase.SHARE),
    Transition(Phase.SHARE, 'share_time elapsed', Phase.WALK),
    Transition(Phase.KICKSTAND, 'feet touch', Phase.HOLD),
    Transition(Phase.HOLD, 'leg_wheel requested', Phase.WALK),
)

MODE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('wheel_mode.tuck_hip', -1.4, '[rad] hip angle of the tucked pose (thigh up; '
              'every leg keeps its stance yaw)', -1.5708, 1.5708, True),
    ParamSpec('wheel_mode.tuck_knee', 0.3, '[rad] knee angle of the tucked pose (shank '
              'relative to the thigh)', 0.001, 3.14, True),
    ParamSpec('wheel_mode.tuck_tolerance', 0.03, '[rad] every leg joint this near the tucked '
              'pose: tucked', 0.001, 0.5, True),
    ParamSpec('wheel_mode.unload_speed', 0.5, '[rad/s] leg joint rate while the legs unload',
              0.01, 10.0, True),
    ParamSpec('wheel_mode.lift_speed', 3.0, '[rad/s] leg joint rate lifting to the tuck',
              0.01, 10.0, True),
    ParamSpec('wheel_mode.lower_speed', 3.0, '[rad/s] leg joint rate lowering to the stance',
              0.01, 10.0, True),
    ParamSpec('wheel_mode.kickstand_speed', 8.0, '[rad/s] leg joint rate of the kickstand',
              0.01, 10.0, True),
    ParamSpec('wheel_mode.lower_depth', 0.03, '[m] the lowering aims this far below the '
              'ground; each foot stops where it touches', 0.0, 0.2, True),
    ParamSpec('wheel_mode.settle_time', 0.1, '[s] every foot down this long before unloading',
              0.0, 5.0, True),
    ParamSpec('wheel_mode.settle_press', 0.03, '[m] in settle a support foot that does not '
              'touch goes down until it does, at most this far below the ground', 0.0, 0.1,
              True),
    ParamSpec('wheel_mode.settle_press_speed', 0.05, '[m/s] how fast such a foot goes down',
              0.001, 1.0, True),
    ParamSpec('wheel_mode.settle_grace', 1.0, '[s] settle this long with no leg swinging: the '
              'legs unload even if a foot never touched (out of the leg reach)', 0.0, 10.0,
              True),
    ParamSpec('wheel_mode.unload_time', 0.3, '[s] the legs unload this long before lifting',
              0.0, 5.0, True),
    ParamSpec('wheel_mode.share_time', 0.2, '[s] feet hold, wheels in their velocity loop, '
              'before the gait restarts', 0.0, 5.0, True),
    ParamSpec('wheel_mode.stop_speed', 0.05, '[m/s] slowing ends below this speed',
              0.001, 1.0, True),
    ParamSpec('wheel_mode.switch_speed_max', 2.5, '[m/s] a request while faster than this is '
              'refused (too fast); below it the robot slows first', 0.0, 20.0, True),
    ParamSpec('wheel_mode.transition_timeout', 5.0, '[s] settle, lift or lower longer than '
              'this: settle gives up, lift and lower end in the kickstand', 0.1, 120.0, True),
    ParamSpec('wheel_mode.pitch_limit_deg', 12.0, '[deg] kickstand: pitch this far from the '
              'balance pitch', 1.0, 45.0, True),
    ParamSpec('wheel_mode.saturation_time', 0.3, '[s] kickstand: wheel torque saturated this '
              'long', 0.001, 10.0, True),
    ParamSpec('wheel_mode.imu_timeout', 0.05, '[s] kickstand: no IMU sample this long',
              0.001, 5.0, True),
    ParamSpec('wheel_mode.command_timeout', 0.5, '[s] kickstand: no command this long',
              0.01, 60.0, True),
)


def _default(name: str) -> Any:
    return default_of(MODE_PARAMETERS, name)


@dataclass(frozen=True)
class ModeParams:
    """The mode machine's and the kickstand's settings (``wheel_mode.*``)."""

    tuck_hip: float = _default('wheel_mode.tuck_hip')                      # [rad]
    tuck_knee: float = _default('wheel_mode.tuck_knee')                    # [rad]
    tuck_tolerance: float = _default('wheel_mode.tuck_tolerance')          # [rad]
    unload_speed: float = _default('wheel_mode.unload_speed')              # [rad/s]
    lift_speed: float = _default('wheel_mode.lift_speed')                  # [rad/s]
    lower_speed: float = _default('wheel_mode.lower_speed')                # [rad/s]
    kickstand_speed: float = _default('wheel_mode.kickstand_speed')        # [rad/s]
    lower_depth: float = _default('wheel_mode.lower_depth')                # [m]
    settle_time: float = _default('wheel_mode.settle_time')                # [s]
    settle_press: float = _default('wheel_mode.settle_press')              # [m]
    settle_press_speed: float = _default('wheel_mode.settle_press_speed')  # [m/s]
    settle_grace: float = _default('wheel_mode.settle_grace')              # [s]
    unload_time: float = _default('wheel_mode.unload_time')                # [s]
    share_time: float = _default('wheel_mode.share_time')                  # [s]
    stop_speed: float = _default('wheel_mode.stop_speed')                  # [m/s]
    switch_speed_max: float = _default('wheel_mode.switch_speed_max')      # [m/s]
    transition_timeout: float = _default('wheel_mode.transition_timeout')  # [s]
    pitch_limit_deg: float = _default('wheel_mode.pitch_limit_deg')        # [deg]
    saturation_time: float = _default('wheel_mode.saturation_time')        # [s]
    imu_timeout: float = _default('wheel_mode.imu_timeout')                # [s]
    command_timeout: float = _default('wheel_mode.command_timeout')        # [s]

    def __post_init__(self) -> None:
        """Validate: every value finite, speeds and timeouts > 0."""
        for f in fields(self):
            value = getattr(self, f.name)
            require(math.isfinite(value), f'wheel_mode.{f.name} must be finite, got {value!r}')
        for key in ('unload_speed', 'lift_speed', 'lower_speed', 'kickstand_speed',
                    'stop_speed', 'transition_timeout', 'saturation_time', 'imu_timeout',
                    'command_timeout', 'tuck_tolerance'):
            require(getattr(self, key) > 0.0, f'wheel_mode.{key} must be > 0')


def modes_from_params(params: Mapping[str, Any]) -> ModeParams:
    """Build :class:`ModeParams` from a nested ``/**`` section (its ``wheel_mode`` block)."""
    block = params.get('wheel_mode', {})
    require(isinstance(block, Mapping), f'wheel_mode must be a mapping, got {block!r}')
    names = {spec.name for spec in MODE_PARAMETERS}
    mine = {k: v for k, v in flatten(block, 'wheel_mode.').items() if k in names}
    checked = check_values(MODE_PARAMETERS, mine, 'wheel_mode')
    return ModeParams(**{f.name: checked[f'wheel_mode.{f.name}'] for f in fields(ModeParams)})


@dataclass(frozen=True)
class KickstandInputs:
    """What the kickstand watches, once per control period."""

    imu_age: float = 0.0               # [s] since the newest IMU sample
    imu_finite: bool = True            # the newest IMU sample is finite
    imu_publishers: int = 1            # publishers seen on imu/data
    pitch_error: float = 0.0           # [rad] measured pitch minus the balance pitch
    saturated: bool = False            # a wheel torque was clipped this period
    wheel_board_ok: bool = True        # the wheel board answers
    command_age: float = 0.0           # [s] since the newest command


class KickstandMonitor:
    """The faults that call the kickstand (the fault table of docs/wheel-mode.md)."""

    def __init__(self, params: ModeParams) -> None:
        """Watch with the bounds of ``params``."""
        self.params = params
        self._saturated_for = 0.0

    def reset(self) -> None:
        """Forget the saturation time (entering wheel mode)."""
        self._saturated_for = 0.0

    def check(self, inputs: KickstandInputs, dt: float) -> str | None:
        """Return the first fault's cause, or None; ``dt`` [s] since the last check."""
        p = self.params
        self._saturated_for = self._saturated_for + dt if inputs.saturated else 0.0
        if not inputs.imu_finite:
            return 'IMU sample not finite'
        if not inputs.imu_age <= p.imu_timeout:          # NaN age: stale
            return f'IMU stale ({inputs.imu_age:.3f} s > {p.imu_timeout:g} s)'
        if inputs.imu_publishers > 1:
            return f'imu/data from {inputs.imu_publishers} publishers'
        if not abs(inputs.pitch_error) <= math.radians(p.pitch_limit_deg):
            return (f'pitch {math.degrees(inputs.pitch_error):+.1f} deg beyond '
                    f'{p.pitch_limit_deg:g} deg')
        if self._saturated_for > p.saturation_time + 1e-9:
            return f'wheel torque saturated for {self._saturated_for:.2f} s'
        if not inputs.wheel_board_ok:
            return 'wheel board lost'
        if not inputs.command_age <= p.command_timeout:
            return f'commands stale ({inputs.command_age:.2f} s)'
        return None


@dataclass(frozen=True)
class ModeInputs:
    """What the machine's conditions read, once per step."""

    speed: float = 0.0             # [m/s] measured forward speed
    feet_down: bool = True         # every foot touches the ground
    swinging: bool = False         # the gait has a leg off the ground (leg-wheel mode)
    legs_tucked: bool = False      # every leg joint within tuck_tolerance of the tuck
    active: bool = True            # the bridge is active (the sim: always)
    still: bool = True             # the balance law's reference is at rest (no lean asked)
    fault: str | None = None       # the kickstand's cause this step (KickstandMonitor)


@dataclass(frozen=True)
class Decision:
    """The answer to a mode request."""

    accepted: bool
    reason: str


@dataclass(frozen=True)
class TransitionRecord:
    """A mode change that happened: from, to, when, and how long the source mode lasted."""

    source: str
    target: str
    t: float          # [s] when it happened
    duration: float   # [s] spent in ``source``
    cause: str        # the condition (or the fault)
    # the accepted request this change belongs to (None: none, e.g. the kickstand's):
    # when it was accepted [s] (the machine's time then) and the speed it was asked at [m/s]
    requested_t: float | None = None
    request_speed: float = 0.0

    @property
    def completes(self) -> bool:
        """Tell whether this change ends a transition (``to_wheel`` or ``to_leg_wheel``)."""
        return self.source in TRANSITION_MODES

    @property
    def since_request(self) -> float | None:
        """Return the time [s] from the accepted request to this change (None: no request)."""
        return None if self.requested_t is None else self.t - self.requested_t


TRANSITION_MODES = (Mode.TO_WHEEL.value, Mode.TO_LEG_WHEEL.value)
TRANSITION_TIME = 2.0   # [s] a transition from standstill, request to mode (issue 19's bound)


@dataclass(frozen=True)
class TransitionTiming:
    """
    A requested transition against its time (docs/wheel-mode.md, "Each transition's time").

    From standstill its budget is :data:`TRANSITION_TIME`; asked while moving, the machine
    first slows the robot (``slow_down`` [s]: what that slowing takes, as the caller's robot
    computes it from the speed at the request), so the budget is ``slow_down`` plus
    :data:`TRANSITION_TIME`.  ``slow_down_floor`` [s] is the least any slowing could take
    (the speed over the acceleration limit), for comparison.
    """

    kind: str                 # the transition: to_wheel or to_leg_wheel
    reached: str              # the mode it ended in (to_wheel giving up: leg_wheel)
    since_request: float      # [s] from the accepted request to the new mode
    slow_down: float          # [s]
    slow_down_floor: float    # [s]

    @classmethod
    def of(cls, record: TransitionRecord, slow_down: float,
           slow_down_floor: float) -> TransitionTiming | None:
        """Time ``record`` if it ends a requested transition (None: it does not)."""
        since = record.since_request
        if not record.completes or since is None:
            return None
        return cls(kind=record.source, reached=record.target, since_request=since,
                   slow_down=slow_down, slow_down_floor=slow_down_floor)

    @property
    def budget(self) -> float:
        """Return the transition's time [s]: its slow-down plus :data:`TRANSITION_TIME`."""
        return self.slow_down + TRANSITION_TIME

    @property
    def within(self) -> bool:
        """Tell whether the transition reached its mode, within its budget."""
        goal = Mode.WHEEL.value if self.kind == Mode.TO_WHEEL.value else Mode.LEG_WHEEL.value
        return self.reached == goal and math.isfinite(self.budget) and \
            self.since_request <= self.budget + 1e-9


def phase_times(log: Sequence[tuple[float, Phase]], start: float,
                end: float) -> dict[str, float]:
    """
    Return where a transition's time went: seconds per phase from ``start`` to ``end`` [s].

    ``log`` is :attr:`ModeMachine.phase_log`; ``start`` the request (``request``: the wait for
    the step that acts on it), ``end`` the new mode.  A phase entered twice adds up.
    """
    times: dict[str, float] = {}
    entered = [(t, phase) for t, phase in log if start < t <= end + 1e-12]
    marks = [start] + [t for t, _ in entered]          # each phase's start, then the end
    names = ['request'] + [phase.value for _, phase in entered[:-1]]
    for name, t0, t1 in zip(names[:len(entered)], marks[:-1], marks[1:], strict=True):
        times[name] = times.get(name, 0.0) + (t1 - t0)
    return times


class ModeMachine:
    """Run :data:`TRANSITIONS`: :meth:`request` a mode, :meth:`step` every control period."""

    def __init__(self, params: ModeParams, t: float = 0.0,
                 walking_since: float | None = None) -> None:
        """Start in leg-wheel mode, walking, at time ``t`` [s] (walking since then, or before)."""
        self.params = params
        self.phase = Phase.WALK
        self.t = t
        self._phase_since = t
        self._mode_since = t if walking_since is None else walking_since
        self._feet_down_for = 0.0
        self._still_for = 0.0           # [s] in settle with no leg swinging
        self._requested: Mode | None = None
        # (machine time, |speed|) of the accepted request, then of the transition under way
        self._asked: tuple[float, float] | None = None
        self._serving: tuple[float, float] | None = None
        self.fault: str | None = None          # latched until clear_fault()
        self.history: list[TransitionRecord] = []
        self.phase_log: list[tuple[float, Phase]] = []   # (when [s], the phase entered)

    @property
    def mode(self) -> Mode:
        """Return the current mode."""
        return self.phase.mode

    def request(self, mode: str, inputs: ModeInputs) -> Decision:
        """
        Ask for ``mode`` (``leg_wheel`` or ``wheel``); accepted or refused with the reason.

        Accepted requests act at the next :meth:`step`.
        """
        try:
            wanted = Mode(mode)
        except ValueError:
            return Decision(False, f'unknown mode {mode!r} (leg_wheel or wheel)')
        if wanted not in (Mode.LEG_WHEEL, Mode.WHEEL):
            return Decision(False, f'{mode} is a transition, not a mode to request')
        if self.phase is Phase.HOLD:
            if self.fault is not None:
                return Decision(False, f'fault latched: {self.fault}')
            if wanted is Mode.WHEEL:
                return Decision(False, 'in the kickstand hold: request leg_wheel first')
            self._requested = wanted
            return Decision(True, 'leaving the hold: the gait restarts')
        if self.mode is wanted:
            if self._requested is not None and self._requested is not wanted:
                cancelled, self._requested, self._asked = self._requested, None, None
                return Decision(True, f'already in {wanted.value}: the pending '
                                f'{cancelled.value} request is cancelled')
            return Decision(True, f'already in {wanted.value}')
        if self.mode in (Mode.TO_WHEEL, Mode.TO_LEG_WHEEL):
            return Decision(False, f'busy: {self.mode.value} under way')
        if self.fault is not None:
            return Decision(False, f'fault latched: {self.fault}')
        if inputs.fault is not None:
            return Decision(False, f'fault: {inputs.fault}')
        if not inputs.active:
            return Decision(False, 'bridge not active')
        if not abs(inputs.speed) <= self.params.switch_speed_max:
            return Decision(False, f'too fast: {abs(inputs.speed):.2f} m/s > '
                            f'{self.params.switch_speed_max:g} m/s')
        self._requested = wanted
        self._asked = (self.t, abs(inputs.speed))
        if self.mode is Mode.WHEEL:
            return Decision(True, 'slowing, then the legs come down')
        return Decision(True, 'feet down, then the legs lift')

    @property
    def pending(self) -> Mode | None:
        """Return the accepted request the next :meth:`step` acts on (None: none)."""
        return self._requested

    def clear_fault(self) -> Decision:
        """
        Unlatch the fault (an operator's reset), in the hold only; the answer says why not.

        The hold stays until leg_wheel is asked.  Elsewhere a latched fault is the cause of a
        transition still under way (the kickstand), or there is none to clear.
        """
        if self.fault is None:
            return Decision(True, 'no fault latched')
        if self.phase is not Phase.HOLD:
            return Decision(False, f'not in the hold ({self.phase.value}): the kickstand '
                            f'is still catching the body ({self.fault})')
        cleared, self.fault = self.fault, None
        return Decision(True, f'cleared: {cleared}')

    def _holds(self, condition: str, inputs: ModeInputs) -> bool:
        p = self.params
        in_phase = self.t - self._phase_since
        if condition == 'wheel requested':
            return self._requested is Mode.WHEEL
        if condition == 'leg_wheel requested':
            return self._requested is Mode.LEG_WHEEL
        if condition == 'fault':
            return inputs.fault is not None
        if condition == 'timeout':
            return in_phase > p.transition_timeout
        if condition == 'feet down for settle_time':
            return self._feet_down_for >= p.settle_time
        if condition == 'a foot left the ground':
            return not inputs.feet_down
        if condition == 'no swing for settle_grace':
            return self._still_for >= p.settle_grace
        if condition == 'unload_time elapsed':
            return in_phase >= p.unload_time
        if condition == 'legs tucked':
            return inputs.legs_tucked
        if condition == 'stopped':
            return abs(inputs.speed) < p.stop_speed and inputs.still
        if condition == 'feet touch':
            return inputs.feet_down
        if condition == 'share_time elapsed':
            return in_phase >= p.share_time
        raise KeyError(condition)

    def step(self, inputs: ModeInputs, dt: float) -> list[TransitionRecord]:
        """Advance ``dt`` [s]; take the first row that holds; return the mode changes."""
        self.t += dt
        # settle's own count: feet down (and no swing) since this step within settle
        settling = self.phase is Phase.SETTLE and not inputs.swinging
        down = settling and inputs.feet_down
        self._feet_down_for = self._feet_down_for + dt if down else 0.0
        self._still_for = self._still_for + dt if settling else 0.0
        for row in TRANSITIONS:
            if row.source is self.phase and self._holds(row.condition, inputs):
                return self._enter(row, inputs)
        return []

    def _enter(self, row: Transition, inputs: ModeInputs) -> list[TransitionRecord]:
        cause = row.condition
        if row.condition == 'fault':
            assert inputs.fault is not None
            cause = f'fault: {inputs.fault}'
            if row.target is Phase.KICKSTAND:     # latched; settle gives up without latching
                self.fault = inputs.fault
        elif row.condition == 'timeout':
            cause = f'{row.source.value} timed out'
            if row.target is Phase.KICKSTAND:
                self.fault = cause
        if row.condition.endswith('requested'):
            self._requested = None
            self._serving, self._asked = self._asked, None
        old_mode = self.phase.mode
        self.phase = row.target
        self._phase_since = self.t
        self.phase_log.append((self.t, row.target))
        if row.target.mode is old_mode:
            return []
        serving = self._serving if row.target.mode.value in TRANSITION_MODES or \
            old_mode.value in TRANSITION_MODES else None
        record = TransitionRecord(source=old_mode.value, target=row.target.mode.value,
                                  t=self.t, duration=self.t - self._mode_since, cause=cause,
                                  requested_t=None if serving is None else serving[0],
                                  request_speed=0.0 if serving is None else serving[1])
        if row.target.mode.value not in TRANSITION_MODES:    # a mode reached: served
            self._serving = None
        elif not row.condition.endswith('requested'):        # e.g. the kickstand: no request
            self._serving = None
            record = replace(record, requested_t=None, request_speed=0.0)
        self._mode_since = self.t
        self.history.append(record)
        return [record]
