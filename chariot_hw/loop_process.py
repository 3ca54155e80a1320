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
The control loop in a process of its own, away from the rclpy process's GIL (ROS-free).

:class:`ProcessController` is the node's side: it starts the control process (the
multiprocessing ``spawn`` context: a fresh interpreter, never a fork of an rclpy process), owns
the shared memory (:mod:`chariot_hw.shared_state`) and offers the node what it uses of a
:class:`chariot_hw.controller.Controller` (``offer_targets``, ``offer_wheels``,
``request_reset``, ``request_clear_fault``, ``enable``, ``disable``, ``snapshot``, ``mode``).
The control process (:func:`control_process_main`) opens the bus itself (the bus factory is
pickled: a module-level function of the :class:`HwConfig`), waits for the boards, and runs the
:class:`~chariot_hw.controller.Controller` in a :class:`~chariot_hw.loop.ControlLoop` in its
main thread until told to stop or its parent is gone.

Intake runs on the node's side: every foot_targets message is validated in the ROS callback
(:class:`chariot_hw.intake.Intake`: the motion limits, the publication numbers and the
second-source fault, the counters, the issue text) exactly as in-process, and the accepted
inputs (targets with their cached IK, wheel command, issue, source fault) are written to the
shared memory; each cycle takes the latest complete write.  The ``imu/data`` samples likewise:
checked by the node's :class:`chariot_hw.imu_intake.ImuIntake`, the newest accepted one and
its receive time written to the IMU block, which the cycle hands to the controller
(:attr:`Controller.imu`).  The node publishes the intake's
counters and issue itself, the rest of the snapshot comes from the control process.

Rare events go through a pipe: ``enable``, ``disable``, ``reset`` and ``clear_fault`` (wheel
mode's latched fault, :meth:`Controller.request_clear_fault`; both replied after the cycle
that took them, with the refusal or the machine's answer), ``record`` / ``stats`` (the
loop's lateness, for the bench), ``imu`` (what the controller holds of the IMU, for the
tests) and ``stop``;
the control process sends ``level`` (a level / mode change, after the snapshot that shows it
is written) and ``log`` lines on a second pipe.

Faults: the control process dying stops the command frames, so every board zeroes its torques
after its own ``board_timeout`` (docs/hardware.md), and the node reports ERROR on
/diagnostics at once (:attr:`ProcessController.failure`).  The node dying leaves no fresh
targets; the control process sees its parent gone (parent pid, pipe end-of-file) within a
cycle, sends zero torque with the drivers disabled and exits.  SIGTERM does the same; SIGINT
is ignored (a Ctrl-C reaches the whole process group: the node decides).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
import itertools
import math
import multiprocessing
from multiprocessing.connection import Connection, wait
import os
import signal
import sys
import threading
import time
from types import FrameType
from typing import Any

import can

from chariot_hw.config import HwConfig
from chariot_hw.controller import Controller
from chariot_hw.counters import COUNTER_NAMES, Counters
from chariot_hw.emulator import BoardEmulator, SimplePlant
from chariot_hw.imu_intake import ImuInput, ImuIntake
from chariot_hw.intake import Intake, Verdict
from chariot_hw.loop import ControlLoop, LoopStats
from chariot_hw.shared_state import Exchange, Inputs, Shape
from chariot_hw.snapshot import Mode, Snapshot
from chariot_model.balance import BalanceParams
from chariot_model.feet import home_pose
from chariot_model.geometry import robot_from_params, ROBOT_PARAMETERS, RobotGeometry
from chariot_model.imu import ImuSample
from chariot_model.kinematics import robot_kinematics
from chariot_model.modes import Decision, Mode as LocomotionMode, ModeParams
from chariot_model.schema import nest
from chariot_model.wheels import WheelOdometryState

BusFactory = Callable[[HwConfig], can.BusABC]
START_TIMEOUT = 30.0            # [s] for the spawned interpreter to import and open the bus
COMMAND_TIMEOUT = 2.0           # [s] for enable / disable / stop to be taken
SWITCH_INTERVAL = 0.0005        # [s] GIL switch interval in the control process
EMULATED_BOARD_TIMEOUT = 0.2    # [s] the emulated boards' watchdog (stepped by the reader)
EMULATOR_STEP = 0.001           # [s] the emulated boards step at most this often
# the counters the intake keeps (the node's side); the others come from the control process
INTAKE_COUNTERS = frozenset(('targets_accepted', 'targets_clamped', 'targets_rejected',
                             'targets_rejected_speed', 'targets_rejected_distance',
                             'targets_second_source', 'wheel_rejected', 'wheel_clamped'))


class ControlProcessError(RuntimeError):
    """The control process could not open the bus or did not start."""


def open_bus(config: HwConfig) -> can.BusABC:
    """Open the configured python-can bus (socketcan on the robot, virtual in tests)."""
    return can.Bus(interface=config.can_interface, channel=config.can_channel,
                   receive_own_messages=False)


def default_robot() -> RobotGeometry:
    """Return the robot of the parameter defaults (config/chariot3.yaml)."""
    return robot_from_params(nest({spec.name: spec.default for spec in ROBOT_PARAMETERS}))


class EmulatedBus(can.BusABC):
    """
    A virtual bus with emulated boards behind it that step in the reader's thread.

    The boards (:class:`chariot_hw.emulator.BoardEmulator` around a
    :class:`~chariot_hw.emulator.SimplePlant`) have no thread of their own: when a read finds
    nothing and a frame was sent since they last stepped (or that was :data:`EMULATOR_STEP`
    ago or more), they step (answer the commands, watchdog, heartbeats) and the read is tried
    again.  So each cycle's reads get the answers to the previous cycle's commands, and the
    boards add no thread to the process of the loop whose lateness a bench measures.
    """

    def __init__(self, config: HwConfig, **kwargs: Any) -> None:
        """Put the boards of ``config`` on its (virtual) channel, at the default robot's home."""
        super().__init__(channel=config.can_channel, **kwargs)
        robot = default_robot()
        home = home_pose(robot, robot_kinematics(robot))
        self._boards_bus = can.Bus(interface='virtual', channel=config.can_channel)
        self._bus = can.Bus(interface='virtual', channel=config.can_channel)
        self.emulator = BoardEmulator(self._boards_bus, time.monotonic,
                                      replace(config, board_timeout=EMULATED_BOARD_TIMEOUT),
                                      SimplePlant(dict(home)), home)
        self._stepped = -math.inf
        self._sent = False

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        msg = self._bus.recv(timeout=0.0)
        if msg is None:
            now = time.monotonic()
            if self._sent or now - self._stepped >= EMULATOR_STEP:
                self._stepped, self._sent = now, False
                self.emulator.step()
                msg = self._bus.recv(timeout=0.0)
        return msg, False

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Send a frame to the boards."""
        self._bus.send(msg, timeout=timeout)
        self._sent = True

    def shutdown(self) -> None:
        """Let the boards take the frames sent last, then close both ends."""
        self.emulator.step()
        self._bus.shutdown()
        self._boards_bus.shutdown()
        super().shutdown()


def emulated_bus(config: HwConfig) -> can.BusABC:
    """
    Open a virtual bus with emulated boards behind it, in this process (benches, tests).

    A python-can virtual bus only reaches the same process, so the boards run beside the
    loop (in the control process with ``loop_process``; :class:`EmulatedBus`); their watchdog
    gets :data:`EMULATED_BOARD_TIMEOUT`.
    """
    return EmulatedBus(config)


# -- the control process ---------------------------------------------------------------------

@dataclass(frozen=True)
class ProcessArgs:
    """What the control process is started with (pickled once)."""

    shm_name: str
    config: HwConfig
    robot: RobotGeometry
    bus_factory: BusFactory
    parent_pid: int
    wheel_mode: tuple[BalanceParams, ModeParams] | None = None


@dataclass
class ControlProcess:
    """The control process's side: the loop's step, the commands, the exchange."""

    controller: Controller
    exchange: Exchange
    commands: Connection
    events: Connection
    parent_pid: int
    loop: ControlLoop = field(init=False)
    _inputs_seen: int = 0
    _imu_seen: int = 0
    _level_changed: bool = False
    _replies: list[tuple[Any, ...]] = field(default_factory=list)
    stop_reason: str = ''

    def __post_init__(self) -> None:
        """Build the loop around :meth:`cycle`; hook the controller's level changes."""
        cfg = self.controller.config
        self.loop = ControlLoop(self.cycle, cfg.control_period, cfg.sched_priority,
                                log=self.log)
        self.controller.on_level_change = self._on_level_change

    def log(self, line: str) -> None:
        """Send a log line to the node."""
        self._event(('log', line))

    def _event(self, event: tuple[Any, ...]) -> None:
        try:
            self.events.send(event)
        except OSError:                   # the node is gone: the cycle notices and stops
            pass

    def _on_level_change(self) -> None:
        self._level_changed = True

    def stop(self, reason: str) -> None:
        """Stop the loop after this cycle (the caller then disables the drivers)."""
        self.stop_reason = self.stop_reason or reason
        self.loop.stop()

    def cycle(self) -> None:
        """Run one cycle: commands, parent check, inputs, the controller's step, snapshot."""
        if self.commands.poll():
            self._take_commands()
        if os.getppid() != self.parent_pid:
            self.stop('parent gone')
        ctrl = self.controller
        if self.exchange.inputs.version() != self._inputs_seen:
            got = self.exchange.read_inputs()
            if got is not None:
                self._inputs_seen, inputs = got
                intake = ctrl.intake
                intake.targets, intake.wheels = inputs.targets, inputs.wheels
                intake.issue, intake.source_fault = inputs.issue, inputs.source_fault
                if inputs.locomotion:
                    ctrl.offer_locomotion(inputs.locomotion)
        if self.exchange.imu.version() != self._imu_seen:
            imu = self.exchange.read_imu()
            if imu is not None:
                self._imu_seen, ctrl.imu_intake.latest, ctrl.imu_intake.source_fault = imu
        ctrl.step()
        self.exchange.write_snapshot(ctrl.snapshot, self.loop.stats)
        if self._replies:
            for reply in self._replies:
                if reply[0] == 'reset':     # taken by this cycle: refused or not
                    reply = (reply[0], reply[1], ctrl.reset_refusal or True)
                elif reply[0] == 'clear_fault':     # taken by this cycle: its answer
                    reply = (reply[0], reply[1], ctrl.clear_answer)
                self.commands.send(reply)
            self._replies.clear()
        if self._level_changed:
            self._level_changed = False
            self._event(('level',))

    def _take_commands(self) -> None:
        ctrl = self.controller
        while True:
            try:
                if not self.commands.poll():
                    return
                name, rid, *args = self.commands.recv()
            except (EOFError, OSError):
                self.stop('parent gone (command pipe closed)')
                return
            reply: tuple[Any, ...] = (name, rid, True)
            if name == 'enable':
                ctrl.enable()
                self.loop.stats.clear()
            elif name == 'disable':
                ctrl.disable()
            elif name == 'reset':
                ctrl.request_reset()        # taken by this cycle's step
            elif name == 'clear_fault':
                ctrl.request_clear_fault()  # taken by this cycle's step
            elif name == 'record':
                self.loop.record = bool(args[0])
                self.loop.stats.lateness.clear()
            elif name == 'stats':
                stats = self.loop.stats
                reply = (name, rid, replace(stats, lateness=list(stats.lateness)))
            elif name == 'imu':
                reply = (name, rid, (ctrl.imu, ctrl.imu_intake.source_fault))
            elif name == 'stop':
                self.stop('stopped by the node')
            else:
                reply = (name, rid, False)
            self._replies.append(reply)


def control_process_main(commands: Connection, events: Connection, args: ProcessArgs) -> None:
    """Entry point of the control process (see the module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.setswitchinterval(SWITCH_INTERVAL)
    run_control(commands, events, args, on_start=_stop_on_sigterm)


def _stop_on_sigterm(process: ControlProcess) -> None:
    def on_term(signum: int, frame: FrameType | None) -> None:
        process.stop('SIGTERM')
    signal.signal(signal.SIGTERM, on_term)


def run_control(commands: Connection, events: Connection, args: ProcessArgs,
                on_start: Callable[[ControlProcess], None] | None = None) -> None:
    """
    Open the bus, report the boards, run the loop until stopped; leave the drivers disabled.

    The body of :func:`control_process_main` (without its signal handlers), callable in a
    thread by tests.
    """
    cfg = args.config
    exchange = Exchange.attach(args.shm_name, Shape.of(cfg, len(args.robot.legs)))
    bus: can.BusABC | None = None
    try:
        try:
            bus = args.bus_factory(cfg)
            ctrl = Controller(bus, time.monotonic, cfg, args.robot, wheel_mode=args.wheel_mode)
        except (can.CanError, OSError, ValueError) as exc:
            commands.send(('configured', 0, str(exc), [], ''))
            return
        missing = ctrl.wait_for_boards(cfg.configure_timeout, time.sleep)
        commands.send(('configured', 0, '', missing, ctrl.protocol.path.name))
        if missing:
            return
        process = ControlProcess(ctrl, exchange, commands, events, args.parent_pid)
        if on_start is not None:
            on_start(process)
        process.loop.run()
        if ctrl.mode is not Mode.DISABLED:
            ctrl.disable()              # zero torque, drivers disabled
        process.log(f'control process: stopped ({process.stop_reason}), zero torque sent')
    except (BrokenPipeError, EOFError):
        pass                            # the node is gone; the finally leaves the bus safe
    finally:
        if bus is not None:
            bus.shutdown()
        exchange.close()


# -- the node's side -------------------------------------------------------------------------

class ProcessController:
    """The node's handle on the control process (see the module docstring)."""

    def __init__(self, config: HwConfig, robot: RobotGeometry,
                 bus_factory: BusFactory = open_bus,
                 clock: Callable[[], float] = time.monotonic,
                 log: Callable[[str], None] = print,
                 wheel_mode: tuple[BalanceParams, ModeParams] | None = None) -> None:
        """
        Prepare the intake and the shared memory; nothing runs before :meth:`start`.

        ``wheel_mode`` goes to the control process's :class:`Controller` (its wheel mode).
        """
        self.config = config
        self.wheel_mode = wheel_mode
        self._locomotion = ''             # the mode locomotion_mode asks for
        self.robot = robot
        self.log = log
        self.shape = Shape.of(config, len(robot.legs))
        self.names = self.shape.names
        self.counters = Counters()
        self.intake = Intake(robot, robot_kinematics(robot), clock, self.counters,
                             config.target_timeout, config.clamp_timeout)
        self.imu_intake = ImuIntake(clock, config.imu_timeout)
        self.on_level_change: Callable[[], None] | None = None
        self.protocol_name = ''
        self.failure = ''                 # why the control process is gone ('' : running)
        self.reset_refusal = ''           # why the last reset was refused ('' : taken)
        self.clear_answer = Decision(False, 'no clear asked yet')   # (request_clear_fault)
        self.stats = LoopStats()
        self._bus_factory = bus_factory
        self._exchange = Exchange.create(self.shape)
        self._context = multiprocessing.get_context('spawn')
        self._commands, self._child_commands = self._context.Pipe()
        self._events, self._child_events = self._context.Pipe(duplex=False)
        self._process: Any = None
        self._watcher: threading.Thread | None = None
        self._closing = False
        self._command_lock = threading.Lock()     # one command and its reply at a time
        self._inputs_lock = threading.Lock()      # one writer of the inputs block
        self._ids = itertools.count(1)
        n = len(self.names)
        self._snapshot = Snapshot(
            t=0.0, mode=Mode.DISABLED, reason='', names=self.names, position=(0.0,) * n,
            velocity=(0.0,) * n, effort=(0.0,) * n, odom=WheelOdometryState(), bus_state='',
            waiting_for_targets=True, board_names=(), board_states=(),
            heartbeat_period=config.heartbeat_period, counter_values=(0,) * len(COUNTER_NAMES))

    @property
    def pid(self) -> int | None:
        """Process id of the control process (None before :meth:`start`)."""
        return self._process.pid if self._process is not None else None

    def start(self) -> list[str]:
        """
        Start the control process, which opens the bus and waits for the boards.

        Return the boards that sent no heartbeat within ``configure_timeout`` (the process
        then exits); raise :class:`ControlProcessError` if the bus cannot be opened.
        """
        args = ProcessArgs(self._exchange.name, self.config, self.robot, self._bus_factory,
                           os.getpid(), self.wheel_mode)
        self._process = self._context.Process(
            target=control_process_main, args=(self._child_commands, self._child_events, args),
            name='chariot-control', daemon=True)
        self._process.start()
        self._child_commands.close()       # the child's ends: EOF here once it is gone
        self._child_events.close()
        reply = self._reply(0, START_TIMEOUT + self.config.configure_timeout)
        if reply is None:
            self.close()
            raise ControlProcessError(
                f'control process did not start (exit code {self._process.exitcode})')
        _, _, error, missing, protocol = reply
        if error:
            self.close()
            raise ControlProcessError(error)
        if missing:
            self.close()
            return list(missing)
        self.protocol_name = protocol
        self._watcher = threading.Thread(target=self._watch, daemon=True,
                                         name='control-process-watch')
        self._watcher.start()
        return []

    def _watch(self) -> None:
        """Relay the control process's events; notice its death (a thread of the node)."""
        sentinel = self._process.sentinel
        while True:
            ready = wait([self._events, sentinel])
            if self._events in ready:
                try:
                    event = self._events.recv()
                except (EOFError, OSError):
                    event = ('gone',)
                if event[0] == 'log':
                    self.log(event[1])
                    continue
                if event[0] == 'level':
                    self._level_changed()
                    continue
            self._process.join(timeout=1.0)
            if not self._closing:
                self.failure = (f'control process died (exit code {self._process.exitcode}); '
                                'boards zero their torques after their board_timeout')
                self._level_changed()
            return

    def _level_changed(self) -> None:
        if self.on_level_change is not None:
            self.on_level_change()

    def _request(self, name: str, *args: Any, timeout: float = COMMAND_TIMEOUT) -> Any:
        """Send a command, wait for its reply; return the reply's value (None: no reply)."""
        with self._command_lock:
            if self.failure or self._process is None or not self._process.is_alive():
                return None
            rid = next(self._ids)
            try:
                self._commands.send((name, rid, *args))
            except OSError:
                return None
            reply = self._reply(rid, timeout)
            return reply[2] if reply is not None else None

    def _reply(self, rid: int, timeout: float) -> tuple[Any, ...] | None:
        end = time.monotonic() + timeout
        while True:
            remaining = end - time.monotonic()
            try:
                if remaining <= 0.0 or not self._commands.poll(remaining):
                    return None
                reply: tuple[Any, ...] = self._commands.recv()
            except (EOFError, OSError):
                return None
            if reply[1] == rid:                # an older, timed-out reply is dropped
                return reply

    # -- inputs (ROS callbacks) ------------------------------------------------------------

    def _write_inputs(self) -> None:
        intake = self.intake
        self._exchange.write_inputs(Inputs(intake.targets, intake.wheels, intake.issue,
                                           intake.source_fault, self._locomotion))

    def offer_targets(self, names: Any, positions: Any, velocities: Any,
                      sequence: int | None = None) -> Verdict:
        """Validate foot targets here (:meth:`Intake.offer_targets`) and pass them on."""
        with self._inputs_lock:
            verdict = self.intake.offer_targets(names, positions, velocities, sequence)
            self._write_inputs()
        return verdict

    def reject(self, cause: str) -> None:
        """Count a message rejected before it reached :meth:`offer_targets`."""
        with self._inputs_lock:
            self.intake.reject(cause)
            self._write_inputs()

    def offer_wheels(self, v: float, omega: float) -> bool:
        """Hand the body velocity for the wheels on; False if not finite."""
        with self._inputs_lock:
            ok = self.intake.offer_wheels(v, omega)
            self._write_inputs()
        return ok

    @property
    def target_issue(self) -> str:
        """Cause of the last rejected or clamped foot target ('' if none yet)."""
        return self.intake.issue

    def offer_locomotion(self, mode: str) -> bool:
        """Pass the mode ``locomotion_mode`` asks for on (:meth:`Controller.offer_locomotion`)."""
        if self.wheel_mode is None or mode not in (LocomotionMode.LEG_WHEEL.value,
                                                   LocomotionMode.WHEEL.value):
            return False
        with self._inputs_lock:
            self._locomotion = mode
            self._write_inputs()
        return True

    def _write_imu(self) -> None:
        self._exchange.write_imu(self.imu_intake.latest, self.imu_intake.source_fault)

    def offer_imu(self, sample: ImuSample, sequence: int | None = None) -> bool:
        """Check an imu/data sample here (:meth:`ImuIntake.offer`) and pass it on if taken."""
        with self._inputs_lock:
            fault = self.imu_intake.source_fault
            accepted = self.imu_intake.offer(sample, sequence)
            if accepted or self.imu_intake.source_fault != fault:
                self._write_imu()
        return accepted

    @property
    def imu(self) -> ImuInput | None:
        """Return the newest accepted IMU sample and its receive time (None: none yet)."""
        return self.imu_intake.latest

    def imu_stale(self, now: float) -> bool:
        """Tell whether no IMU sample was accepted within ``imu_timeout`` of ``now`` [s]."""
        return self.imu_intake.stale(now)

    # -- rare events -----------------------------------------------------------------------

    def _restart_intake(self) -> None:
        with self._inputs_lock:
            self.intake.restart()
            self._write_inputs()
            self.imu_intake.restart()
            self._write_imu()

    def enable(self) -> None:
        """Start driving (as :meth:`Controller.enable`); the loop's figures restart."""
        self._restart_intake()
        self._request('enable')

    def disable(self) -> None:
        """Send zero torque with the drivers disabled and stop driving."""
        self._request('disable')

    def request_reset(self, timeout: float = 0.0) -> bool:
        """
        Ask the control process to leave the safe state; wait up to ``timeout`` [s].

        :attr:`reset_refusal` says afterwards why it stayed (as :class:`Controller`'s).
        """
        if self.snapshot.mode is not Mode.DISABLED:
            self._restart_intake()
        reply = self._request('reset', timeout=max(timeout, 0.0) or COMMAND_TIMEOUT)
        self.reset_refusal = reply if isinstance(reply, str) else ''
        return bool(reply)

    def request_clear_fault(self, timeout: float = 0.0) -> bool:
        """
        Ask the control process to clear wheel mode's latched fault; wait up to ``timeout``.

        True: the cycle took it, :attr:`clear_answer` holds its answer (as
        :meth:`Controller.request_clear_fault`'s); False: no answer in time (or no process).
        """
        reply = self._request('clear_fault', timeout=max(timeout, 0.0) or COMMAND_TIMEOUT)
        if not isinstance(reply, Decision):
            return False
        self.clear_answer = reply
        return True

    def record(self, on: bool) -> None:
        """Record (or not) the lateness of every cycle from now on (bench)."""
        self._request('record', on)

    def control_imu(self) -> tuple[ImuInput | None, str] | None:
        """Return the IMU input and source fault the control process holds (None: no answer)."""
        held: tuple[ImuInput | None, str] | None = self._request('imu')
        return held

    def loop_stats(self) -> LoopStats | None:
        """Return the loop's figures with the recorded lateness (None: no answer)."""
        stats: LoopStats | None = self._request('stats')
        return stats

    def close(self) -> None:
        """Stop the control process (zero torque, drivers disabled) and free the memory."""
        self._closing = True
        process = self._process
        if process is not None:
            self._request('stop')
            process.join(timeout=COMMAND_TIMEOUT)
            if process.is_alive():
                process.terminate()
                process.join(timeout=COMMAND_TIMEOUT)
        if self._watcher is not None:
            self._watcher.join(timeout=COMMAND_TIMEOUT)
            self._watcher = None
        if self._exchange is not None:
            for conn in (self._commands, self._events):
                conn.close()
            self._exchange.close()
            self._exchange = None  # type: ignore[assignment]

    # -- outputs ---------------------------------------------------------------------------

    @property
    def alive(self) -> bool:
        """Tell whether the control process runs."""
        return self._process is not None and self._process.is_alive() and not self.failure

    @property
    def snapshot(self) -> Snapshot:
        """
        Return the latest cycle's snapshot, with this side's intake counters and issue.

        Once the control process died: the last one, in the safe state, naming the failure.
        """
        got = self._exchange.read_snapshot() if self._exchange is not None else None
        if got is not None:
            _, snap, self.stats = got
            mine = self.counters.values()
            counters = tuple(m if name in INTAKE_COUNTERS else c for name, m, c in
                             zip(COUNTER_NAMES, mine, snap.counter_values, strict=True))
            self._snapshot = replace(snap, counter_values=counters,
                                     target_issue=self.intake.issue)
        if self.failure:
            return replace(self._snapshot, mode=Mode.SAFE, safe_kind=None, reason=self.failure)
        return self._snapshot

    @property
    def mode(self) -> Mode:
        """Mode of the latest snapshot."""
        return self.snapshot.mode

    @property
    def reason(self) -> str:
        """Reason of the latest snapshot's mode."""
        return self.snapshot.reason
