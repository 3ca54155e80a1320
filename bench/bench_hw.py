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
Hardware-bridge benchmark: control-loop jitter, control-step cost, codec cost, bus load.

Jitter: the real control cycle (controller + emulated boards on a virtual bus) run by the
control thread for ``--cycles`` cycles (>= 10,000) at 5 ms, without and with SCHED_FIFO;
lateness of each wake-up after its absolute deadline, p50 / p99 / max.
Targets: p99 <= 1 ms without, <= 0.2 ms with SCHED_FIFO.

Step cost (target median <= 150 us, p99 <= 300 us): ``controller.step`` timed in those cycles,
split into the time spent inside python-can's virtual bus (its ``send`` deep-copies every
frame; SocketCAN on the robot does not) and the rest, and timed again on an in-process bus that
hands the frame objects over without copying, with targets standing still (re-offered every
cycle, as the bench always did) and moving (new targets with a velocity every 30 ms, as the gait
node sends them), each on the default scheduler and on SCHED_FIFO (``--priority``, the
bridge's ``sched_priority``, which it asks for by default).  ``offer_targets`` (the ROS
thread's work, once per foot_targets message) is timed apart; ``offer + step`` is the figure
this bench printed as ``controller.step`` before.  Every figure is printed beside a reference
workload (fixed Python arithmetic, bench_gait's) timed in the same cycles, so the ratio travels
to other machines; each step line is judged in us and in references (:func:`step_verdict`:
the targets over the reference's median on the quiet runs they were met against), since this
VM's own speed in the cycle moves from run to run.

Balance-law cost (issue 19, target <= 10 us added to the control step): the same cycle on the
non-copying bus, moving targets, with one :meth:`chariot_model.balance.BalanceLaw.step` per
cycle after ``controller.step`` (its :class:`~chariot_model.balance.BalanceInput` built in the
timed part, from a pitch, pitch rate and wheel rates that change every cycle, the command
0.5 m/s and 0.2 rad/s, the law of config/chariot3.yaml): ``controller.step`` alone, the law
alone (the cost it adds) and the two together, each in us and in references; the added cost
is judged in us and against 10 us over ``QUIET_CYCLE_REFERENCE`` in references.  Then the law
warm (stepped back to back beside the reference, as on a core nothing else runs on between two
cycles): on this shared VM the 5 ms sleep of the cycle lets other jobs evict the law's code and
data, which the short straight-line law pays for far more than the reference's loop.
"""

from __future__ import annotations

import argparse
from collections import deque
import math
import os
from pathlib import Path
import statistics
import sys
import time
from typing import Any

from bench_gait import reference_work, time_reference
import can

from chariot_gait.config import load_config
from chariot_hw import codec
from chariot_hw.config import load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.emulator import BoardEmulator, SimplePlant
from chariot_hw.loop import ControlLoop
from chariot_hw.protocol import Command, Feedback, Protocol
from chariot_model.balance import BalanceInput, BalanceLaw, pendulum_model, tucked_positions
from chariot_model.urdf import build_urdf

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'
GAIT_PERIOD = 6                  # [cycles] new moving targets every 30 ms
STEP_MEDIAN, STEP_P99 = 150e-6, 300e-6    # [s] the step-cost targets, set on this machine
# [s] the reference workload's median in these cycles (not bench_gait's tight loop, 33 us) on
# the quiet runs the targets were met against (2026-12-15, load 0.1-0.3: 35-37 us): the
# targets in references are STEP_MEDIAN and STEP_P99 over it, so a slower or more stalled
# machine (the same run's reference slower) is judged by the same ratio
QUIET_CYCLE_REFERENCE = 35e-6
BALANCE_ADDED = 10e-6            # [s] what the balance law may add to the step (issue 19)


def percentile(values: list[float], q: float) -> float:
    """Return the q-quantile (0..1) of ``values`` (nearest rank)."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


class TimedBus:
    """The controller's end of a bus, adding the time spent in its send / recv to ``spent``."""

    def __init__(self, bus: can.BusABC) -> None:
        """Wrap ``bus``."""
        self.bus = bus
        self.spent = 0.0

    @property
    def state(self) -> can.BusState:
        """Return the wrapped bus' state."""
        return self.bus.state

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Send through the wrapped bus, timed."""
        t0 = time.perf_counter()
        try:
            self.bus.send(msg, timeout)
        finally:
            self.spent += time.perf_counter() - t0

    def recv(self, timeout: float | None = None) -> can.Message | None:
        """Receive from the wrapped bus, timed."""
        t0 = time.perf_counter()
        try:
            return self.bus.recv(timeout)
        finally:
            self.spent += time.perf_counter() - t0


class DirectBus(can.BusABC):
    """One end of an in-process bus: ``send`` hands the frame object itself to the peer."""

    def __init__(self) -> None:
        """Open an end; :func:`direct_pair` connects two."""
        super().__init__(channel='direct')
        self.inbox: deque[can.Message] = deque()
        self.peer: DirectBus | None = None

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Queue ``msg`` (not a copy) at the peer."""
        assert self.peer is not None
        self.peer.inbox.append(msg)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return (self.inbox.popleft() if self.inbox else None), False


def direct_pair() -> tuple[DirectBus, DirectBus]:
    """Return two connected ends of an in-process bus."""
    a, b = DirectBus(), DirectBus()
    a.peer, b.peer = b, a
    return a, b


def virtual_pair(channel: str) -> tuple[can.BusABC, can.BusABC]:
    """Return two ends of python-can's virtual bus on ``channel``."""
    return (can.Bus(interface='virtual', channel=channel),
            can.Bus(interface='virtual', channel=channel))


def moving_targets(robot: Any, k: int) -> tuple[list, list]:
    """Foot targets swaying around the stance with a velocity, as a walking gait's."""
    t = k * 0.005
    positions, velocities = [], []
    for i, leg in enumerate(robot.legs):
        x, y = leg.workspace.centre
        phase = 2.0 * math.pi * 0.5 * t + i
        positions.append((x + 0.05 * math.sin(phase), y, -robot.wheel_radius
                          + 0.02 * max(0.0, math.sin(phase))))
        velocities.append((0.05 * math.pi * math.cos(phase), 0.0,
                           0.02 * math.pi * math.cos(phase) if math.sin(phase) > 0 else 0.0))
    return positions, velocities


def describe(label: str, samples: list[float], reference: list[float]) -> str:
    """Return ``label: median / p99`` [us] and their ratio to the reference's median."""
    med, p99 = statistics.median(samples), percentile(samples, 0.99)
    ref = statistics.median(reference)
    return (f'{label}: median {med * 1e6:.0f} us, p99 {p99 * 1e6:.0f} us '
            f'({med / ref:.1f} / {p99 / ref:.1f} references)')


def step_verdict(samples: list[float], reference: list[float]) -> str:
    """
    Judge the step-cost ``samples`` against the targets, in us and in references.

    In us: median <= ``STEP_MEDIAN``, p99 <= ``STEP_P99``.  In references: the same two
    figures over the median of the ``reference`` workload timed in the same cycles, against
    the targets over ``QUIET_CYCLE_REFERENCE`` (what this machine's absolute figures are worth
    when its own floor moves: the brief's rule for timing targets on a pausing VM).
    """
    med, p99 = statistics.median(samples), percentile(samples, 0.99)
    ref = statistics.median(reference)
    in_us = med <= STEP_MEDIAN and p99 <= STEP_P99
    ratio_med, ratio_p99 = STEP_MEDIAN / QUIET_CYCLE_REFERENCE, STEP_P99 / QUIET_CYCLE_REFERENCE
    in_refs = med / ref <= ratio_med and p99 / ref <= ratio_p99
    return (f'target median <= {STEP_MEDIAN * 1e6:.0f} / p99 <= {STEP_P99 * 1e6:.0f} us: '
            f'{"met" if in_us else "NOT met"}; in references (reference here '
            f'{ref * 1e6:.0f} us, quiet {QUIET_CYCLE_REFERENCE * 1e6:.0f} us) <= '
            f'{ratio_med:.1f} / {ratio_p99:.1f}: {"met" if in_refs else "NOT met"}')


def balance_law() -> BalanceLaw:
    """Return the balance law of config/chariot3.yaml (gains solved here, once)."""
    cfg = load_config(CONFIG)
    robot, modes = cfg.robot, cfg.modes
    positions = tucked_positions(robot, modes.tuck_hip, modes.tuck_knee)
    return BalanceLaw(robot, pendulum_model(robot, build_urdf(robot), positions), cfg.balance)


def run_cycles(pair: tuple[can.BusABC, can.BusABC], cycles: int, priority: int,
               moving: bool, time_bus: bool = True, law: BalanceLaw | None = None,
               ) -> tuple[list[str], Any, dict[str, list[float]], Controller]:
    """
    Run the control cycle with the emulated boards in the control thread for ``cycles``.

    Returns the loop's log lines, its stats, the per-cycle samples [s] (``step``; ``step_cpu``:
    the step's own CPU time, which other load on a shared machine inflates much less;
    ``offer``: offer_targets, where one was made; ``bus``: the step's time inside the bus,
    zero without ``time_bus``, which hands the controller the bus itself instead of a
    :class:`TimedBus` and so leaves its two clock reads per frame out of ``step``;
    ``balance``: with ``law``, its input built and one ``law.step`` after the controller's;
    ``reference``) and the controller.
    """
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    bus, board_bus = pair
    timed = TimedBus(bus)
    ctrl = Controller(timed if time_bus else bus, time.monotonic, hw,  # type: ignore[arg-type]
                      robot)
    home = ctrl.home_pose()
    emu = BoardEmulator(board_bus, time.monotonic, hw, SimplePlant(dict(home)), home)
    emu.step()
    ctrl.wait_for_boards(1.0, time.sleep)
    ctrl.enable()
    names = list(robot.leg_names)
    stance = [(*leg.workspace.centre, -robot.wheel_radius) for leg in robot.legs]
    still = [(0.0, 0.0, 0.0)] * len(names)
    samples: dict[str, list[float]] = {'step': [], 'step_cpu': [], 'offer': [], 'bus': [],
                                       'balance': [], 'balance_cpu': [], 'reference': []}
    count = [0]

    def step() -> None:
        k = count[0]
        count[0] += 1
        offer: tuple[list, list] | None = (stance, still)
        if moving:   # the gait's work, not timed
            offer = moving_targets(robot, k) if k % GAIT_PERIOD == 0 else None
        t0 = time.perf_counter()
        if offer is not None:
            ctrl.offer_targets(names, *offer)
        spent = timed.spent
        c1 = time.thread_time()
        t1 = time.perf_counter()
        ctrl.step()
        t2 = time.perf_counter()
        samples['step_cpu'].append(time.thread_time() - c1)
        if offer is not None:
            samples['offer'].append(t1 - t0)
        samples['step'].append(t2 - t1)
        samples['bus'].append(timed.spent - spent)
        if law is not None:       # what the balance law's measurements are, not timed
            phase = 2.0 * math.pi * 0.7 * k * 0.005
            pitch, rate = 0.02 * math.sin(phase), 0.1 * math.cos(phase)
            wheels = (5.0 + math.sin(phase), 5.2 + math.cos(phase))
            c4 = time.thread_time()
            t4 = time.perf_counter()
            law.step(BalanceInput(pitch, rate, wheels, 0.0), 0.5, 0.2)
            samples['balance'].append(time.perf_counter() - t4)
            samples['balance_cpu'].append(time.thread_time() - c4)
        emu.step()
        t3 = time.perf_counter()
        reference_work()
        samples['reference'].append(time.perf_counter() - t3)

    lines: list[str] = []
    loop = ControlLoop(step, hw.control_period, priority, log=lines.append, record=True)
    stats = loop.run(cycles)
    if stats.realtime:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    bus.shutdown()
    board_bus.shutdown()
    return lines, stats, samples, ctrl


def jitter(cycles: int, priority: int, channel: str) -> None:
    """Run the loop on the virtual bus and print its lateness and step-cost figures."""
    lines, stats, samples, ctrl = run_cycles(virtual_pair(channel), cycles, priority, False)
    late = [v * 1e3 for v in stats.lateness]
    label = 'SCHED_FIFO %d' % priority if stats.realtime else 'default scheduler'
    target = 0.2 if stats.realtime else 1.0
    p99 = percentile(late, 0.99)
    ref = samples['reference']
    print(f'  {lines[0]}')
    print(f'  jitter ({label}, {stats.cycles} cycles of {ctrl.config.control_period * 1e3:g} ms):'
          f' p50 {percentile(late, 0.5):.3f} ms, p99 {p99:.3f} ms, max {max(late):.3f} ms, '
          f'overruns {stats.overruns}; target p99 <= {target} ms: '
          f'{"met" if p99 <= target else "NOT met"}')
    step, offer = samples['step'], samples['offer']
    print('  ' + describe('controller.step (read + control + encode + send)', step, ref)
          + f'; {step_verdict(step, ref)}; final mode {ctrl.mode.value}')
    print('    ' + describe("on the control thread's CPU time", samples['step_cpu'], ref))
    print('    ' + describe('of it inside the virtual bus (send + recv, deep copies)',
                            samples['bus'], ref))
    rest = [s - b for s, b in zip(step, samples['bus'], strict=True)]
    print('    ' + describe('of it outside the bus (control + codec)', rest, ref)
          + f'; {step_verdict(rest, ref)}')
    print('    ' + describe('offer_targets (ROS thread, per foot_targets message)', offer, ref))
    print('    ' + describe('offer + step (what this line timed before)',
                            [s + o for s, o in zip(step, offer, strict=True)], ref))
    print('    ' + describe('reference workload (fixed arithmetic, same cycles)', ref, ref))


def step_cost(cycles: int, moving: bool, priority: int) -> None:
    """Run the loop on the non-copying in-process bus; print the step-cost figures."""
    _, stats, samples, ctrl = run_cycles(direct_pair(), cycles, priority, moving,
                                         time_bus=False)
    what = ('standing targets, offered every cycle' if not moving else
            'moving targets, new every 30 ms')
    what += ', SCHED_FIFO %d' % priority if stats.realtime else ', default scheduler'

    step = samples['step']
    print('  ' + describe(f'controller.step on a non-copying bus ({what})', step,
                          samples['reference'])
          + f'; {step_verdict(step, samples["reference"])}; final mode {ctrl.mode.value}')
    print('    ' + describe("on the control thread's CPU time", samples['step_cpu'],
                            samples['reference']))
    print('    ' + describe('offer_targets', samples['offer'], samples['reference']))
    print('    ' + describe('reference workload (fixed arithmetic, same cycles)',
                            samples['reference'], samples['reference']))


def balance_cost(cycles: int, priority: int) -> None:
    """Run the loop with one balance-law step per cycle; print what the law adds."""
    _, stats, samples, ctrl = run_cycles(direct_pair(), cycles, priority, True,
                                         time_bus=False, law=balance_law())
    what = 'SCHED_FIFO %d' % priority if stats.realtime else 'default scheduler'
    step, law, ref = samples['step'], samples['balance'], samples['reference']
    both = [a + b for a, b in zip(step, law, strict=True)]
    added, added_p99 = statistics.median(law), percentile(law, 0.99)
    reference = statistics.median(ref)
    in_us = added <= BALANCE_ADDED
    ratio = BALANCE_ADDED / QUIET_CYCLE_REFERENCE
    in_refs = added / reference <= ratio
    print(f'  balance law in the cycle (non-copying bus, moving targets, {what}, '
          f'{len(step)} cycles):')
    print('    ' + describe('controller.step without the law', step, ref)
          + f'; final mode {ctrl.mode.value}')
    print('    ' + describe('BalanceInput + BalanceLaw.step (what the law adds)', law, ref)
          + f'; target added median <= {BALANCE_ADDED * 1e6:.0f} us: '
          f'{"met" if in_us else "NOT met"}; in references (here {reference * 1e6:.0f} us, '
          f'quiet {QUIET_CYCLE_REFERENCE * 1e6:.0f} us) <= {ratio:.2f}: '
          f'{"met" if in_refs else "NOT met"} (p99 {added_p99 * 1e6:.0f} us)')
    print('      ' + describe("of it on the control thread's CPU time", samples['balance_cpu'],
                              ref))
    print('    ' + describe('controller.step with the law', both, ref))
    print('    ' + describe('reference workload (fixed arithmetic, same cycles)', ref, ref))
    warm, warm_ref = warm_balance(cycles)
    added = statistics.median(warm)
    reference = statistics.median(warm_ref)
    print('    ' + describe('the law warm: stepped back to back, each beside the reference '
                            '(no sleep between: its code and data stay in the caches)',
                            warm, warm_ref)
          + f'; added median <= {BALANCE_ADDED * 1e6:.0f} us: '
          f'{"met" if added <= BALANCE_ADDED else "NOT met"}; in references (here '
          f'{reference * 1e6:.0f} us) <= {ratio:.2f}: '
          f'{"met" if added / reference <= ratio else "NOT met"}')


def warm_balance(steps: int) -> tuple[list[float], list[float]]:
    """Time ``steps`` balance-law steps back to back, each followed by the reference."""
    law = balance_law()
    times, reference = [], []
    for k in range(steps):
        phase = 2.0 * math.pi * 0.7 * k * 0.005
        pitch, rate = 0.02 * math.sin(phase), 0.1 * math.cos(phase)
        wheels = (5.0 + math.sin(phase), 5.2 + math.cos(phase))
        t0 = time.perf_counter()
        law.step(BalanceInput(pitch, rate, wheels, 0.0), 0.5, 0.2)
        t1 = time.perf_counter()
        reference_work()
        reference.append(time.perf_counter() - t1)
        times.append(t1 - t0)
    return times, reference


def codec_cost(boards: int, repeat: int = 2000) -> None:
    """Print the cost of encoding the commands and decoding the feedback of one cycle."""
    protocol = Protocol()
    cmd = Command(torques=(1234, -2345, 3456), enable=7, clear_faults=False, counter=5)
    fb = Feedback(counts=(100, 40000, 65000), enabled=True, watchdog_tripped=False,
                  driver_fault=False, encoder_fault=False, counter_echo=5)
    frames = [protocol.encode_feedback(b, fb) for b in range(1, boards + 1)]
    t0 = time.perf_counter()
    for _ in range(repeat):
        for b in range(1, boards + 1):
            codec.torque_to_raw(1.234, 0.001)
            protocol.encode_command(b, cmd)
        for msg in frames:
            protocol.decode_feedback(msg)
    per_cycle = (time.perf_counter() - t0) / repeat
    ref = statistics.median(time_reference(repeat))
    print(f'  encode {boards} commands + decode {boards} feedback frames: '
          f'{per_cycle * 1e6:.0f} us per cycle ({per_cycle / ref:.2f} references of '
          f'{ref * 1e6:.0f} us, timed next)')


def bus_load(boards: int, period: float, heartbeat: float, bitrate: float) -> None:
    """Print the worst-case bus load."""
    protocol = Protocol()
    n = protocol.lengths
    rate = 1.0 / period
    streams = [(rate * boards, n['cmd']), (rate * boards, n['fb']),
               (boards / heartbeat, n['hb'])]
    load = codec.bus_load(streams, bitrate)
    bits = codec.frame_bits_worst_case(8)
    print(f'  worst-case bus load at {rate:.0f} Hz, {boards} boards, {bitrate / 1e6:g} Mbit/s: '
          f'{load * 100:.1f} % ({2 * boards} x {bits}-bit frames per cycle + heartbeats; '
          'limit 50 %)')


def main() -> int:
    """Run the benchmark."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--cycles', type=int, default=10000)
    parser.add_argument('--priority', type=int, default=80)
    parser.add_argument('--step-cycles', type=int, default=4000,
                        help='cycles of each non-copying-bus step-cost run')
    parser.add_argument('--only-balance', action='store_true',
                        help='run the balance-law cost alone')
    args = parser.parse_args()
    if args.only_balance:
        for priority in (0, args.priority):
            balance_cost(args.step_cycles, priority)
        return 0
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    bus_load(len(hw.boards), hw.control_period, hw.heartbeat_period, hw.can_bitrate)
    codec_cost(len(hw.boards))
    jitter(args.cycles, 0, 'bench-hw-0')
    jitter(args.cycles, args.priority, 'bench-hw-1')
    for priority in (0, args.priority):     # the bridge asks for SCHED_FIFO (sched_priority)
        step_cost(args.step_cycles, moving=False, priority=priority)
        step_cost(args.step_cycles, moving=True, priority=priority)
    for priority in (0, args.priority):
        balance_cost(args.step_cycles, priority)
    return 0


if __name__ == '__main__':
    sys.exit(main())
