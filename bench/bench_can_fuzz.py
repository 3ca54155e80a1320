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
CAN fuzzing: random and mutated frames on the virtual bus while the HIL chain walks.

Hand-stepped and ROS-free (:mod:`chariot_hil.can_fuzz`: the bridge's controller, the emulated
boards and PyBullet on the HIL clock, the free gait walking at ``--v`` feeding the foot
targets): ``--frames`` frames (22,000 in ``make bench``, a burst of each kind; the full run
``--frames 1000000``) in
bursts of ``--burst`` cycles of one kind with ``--per-cycle`` frames per 5 ms control cycle,
then ``~/reset``'s path and a restarted gait after every burst that latched the safe state.
Prints the frames per kind, exceptions, non-finite values, limits crossed, the faults latched
per kind and the frames per second; ``--out`` writes the figures as JSON.  Exit status 1 when
the run did not pass (an exception, a non-finite value, a torque, joint range or joint speed
over its limit).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
from pathlib import Path

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_hil.can_fuzz import FuzzFigures, FuzzRun, GaitStep, KINDS, REACH

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'


def new_gait(v: float, omega: float) -> GaitStep:
    """Return a new free gait walking at (v, omega), stepped by its period."""
    cfg = load_config(CONFIG)
    return functools.partial(FreeGait(cfg.robot, cfg.swing, cfg.gait('free')).step, v, omega)


def report(fig: FuzzFigures) -> str:
    """Return the printed figures."""
    rate = fig.total_frames / fig.wall_time if fig.wall_time > 0.0 else 0.0
    lines = [f'frames injected (reaching {fig.reach}): {fig.total_frames} in '
             f'{fig.fuzz_cycles} fuzz cycles ({fig.frames_per_cycle} per 5 ms cycle, bursts of '
             f'{fig.burst_cycles} cycles), '
             f'{fig.cycles} cycles in all, {fig.sim_time:.1f} s of HIL time, '
             f'{fig.wall_time:.1f} s wall, {rate:.0f} frames/s',
             f'walked {fig.walked:.2f} m, resets {fig.resets}, peak tilt {fig.peak_tilt:.2f} deg',
             f'exceptions {fig.exceptions}, non-finite {fig.nonfinite}, bridge torque over '
             f'tau_max {fig.torque_over_limit}, joint range crossed {fig.position_over_limit} '
             f'(worst {fig.worst_position_excess:.4f} rad), joint speed over limit '
             f'{fig.speed_over_limit} (peak leg {fig.peak_leg_speed:.2f} rad/s, wheel '
             f'{fig.peak_wheel_speed:.2f} rad/s), board applying over tau_max '
             f'{fig.board_torque_over_limit} physics steps',
             f'{"kind":<20} {"frames":>8} {"bursts":>6}  faults latched (bursts); checks failed '
             '(cycles / physics steps, the burst and its recovery)']
    for kind in KINDS:
        faults = fig.faults.get(kind, {})
        text = ', '.join(f'{name} {n}' for name, n in sorted(faults.items())) or '-'
        failed = fig.violations.get(kind, {})
        if failed:
            text += '; ' + ', '.join(f'{name} {n}' for name, n in sorted(failed.items()))
        lines.append(f'{kind:<20} {fig.frames[kind]:>8} {fig.bursts[kind]:>6}  {text}')
    if 'warmup' in fig.violations:
        lines.append(f'warmup (no fuzz): {dict(fig.violations["warmup"])}')
    lines += [f'  e.g. {name}: {example}' for name, example in sorted(fig.examples.items())]
    lines += ['exception:\n' + text for text in fig.exception_texts]
    lines.append('PASS' if fig.passed() else 'FAIL')
    return '\n'.join(lines)


def main() -> int:
    """Run the fuzz, print the figures, write them with --out; 1 if it did not pass."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--frames', type=int, default=22000,
                        help='frames to inject (the full run: 1000000)')
    parser.add_argument('--per-cycle', type=int, default=100,
                        help='frames injected per 5 ms control cycle of a burst')
    parser.add_argument('--burst', type=int, default=20, help='cycles per burst')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--v', type=float, default=0.2, help='[m/s] walking speed')
    parser.add_argument('--omega', type=float, default=0.0, help='[rad/s] turning rate')
    parser.add_argument('--reach', choices=REACH, default='bridge',
                        help='who hears the fuzz: the bridge only (its robustness), or the '
                        'boards too (what a shared bus lets a spoofed command do)')
    parser.add_argument('--out', type=Path, help='write the figures as JSON here')
    args = parser.parse_args()
    print(f'machine: {os.uname().machine}, {os.cpu_count()} cpus; seed {args.seed}', flush=True)
    run = FuzzRun(CONFIG, lambda: new_gait(args.v, args.omega), args.seed,
                  frames_per_cycle=args.per_cycle, burst_cycles=args.burst, reach=args.reach)
    try:
        fig = run.run(args.frames)
    finally:
        run.close()
    print(report(fig))
    if args.out is not None:
        args.out.write_text(json.dumps(fig.as_dict(), indent=1) + '\n', encoding='utf-8')
    return 0 if fig.passed() else 1


if __name__ == '__main__':
    raise SystemExit(main())
