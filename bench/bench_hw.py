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
Hardware-bridge benchmark: control-loop jitter, codec cost per cycle, worst-case bus load.

Jitter: the real control cycle (controller + emulated boards on a virtual bus) run by the
control thread for ``--cycles`` cycles (>= 10,000) at 5 ms, without and with SCHED_FIFO;
lateness of each wake-up after its absolute deadline, p50 / p99 / max.
Targets: p99 <= 1 ms without, <= 0.2 ms with SCHED_FIFO.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import statistics
import sys
import time

import can

from chariot_gait.config import load_config
from chariot_hw import codec
from chariot_hw.config import load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.emulator import BoardEmulator, SimplePlant
from chariot_hw.loop import ControlLoop
from chariot_hw.protocol import Command, Feedback, Protocol

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'


def percentile(values: list[float], q: float) -> float:
    """Return the q-quantile (0..1) of ``values`` (nearest rank)."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def jitter(cycles: int, priority: int, channel: str) -> None:
    """Run the loop and print its lateness figures."""
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    bus = can.Bus(interface='virtual', channel=channel)
    board_bus = can.Bus(interface='virtual', channel=channel)
    ctrl = Controller(bus, time.monotonic, hw, robot)
    home = ctrl.home_pose()
    emu = BoardEmulator(board_bus, time.monotonic, hw, SimplePlant(dict(home)), home)
    emu.step()
    ctrl.wait_for_boards(1.0, time.sleep)
    ctrl.enable()
    names = list(robot.leg_names)
    stance = [(*leg.workspace.centre, -robot.wheel_radius) for leg in robot.legs]
    step_times: list[float] = []

    def step() -> None:
        t0 = time.perf_counter()
        ctrl.offer_targets(names, stance, [(0.0, 0.0, 0.0)] * len(names))
        ctrl.step()
        step_times.append(time.perf_counter() - t0)
        emu.step()

    lines: list[str] = []
    loop = ControlLoop(step, hw.control_period, priority, log=lines.append, record=True)
    stats = loop.run(cycles)
    if stats.realtime:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    late = [v * 1e3 for v in stats.lateness]
    label = 'SCHED_FIFO %d' % priority if stats.realtime else 'default scheduler'
    target = 0.2 if stats.realtime else 1.0
    p99 = percentile(late, 0.99)
    print(f'  {lines[0]}')
    print(f'  jitter ({label}, {stats.cycles} cycles of {hw.control_period * 1e3:g} ms): '
          f'p50 {percentile(late, 0.5):.3f} ms, p99 {p99:.3f} ms, max {max(late):.3f} ms, '
          f'overruns {stats.overruns}; target p99 <= {target} ms: '
          f'{"met" if p99 <= target else "NOT met"}')
    print(f'  controller.step (read + control + encode + send): median '
          f'{statistics.median(step_times) * 1e6:.0f} us, p99 '
          f'{percentile(step_times, 0.99) * 1e6:.0f} us; final mode {ctrl.mode.value}')
    bus.shutdown()
    board_bus.shutdown()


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
    print(f'  encode {boards} commands + decode {boards} feedback frames: '
          f'{per_cycle * 1e6:.0f} us per cycle')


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
    args = parser.parse_args()
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    bus_load(len(hw.boards), hw.control_period, hw.heartbeat_period, hw.can_bitrate)
    codec_cost(len(hw.boards))
    jitter(args.cycles, 0, 'bench-hw-0')
    jitter(args.cycles, args.priority, 'bench-hw-1')
    return 0


if __name__ == '__main__':
    sys.exit(main())
