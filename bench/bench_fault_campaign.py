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
Fault-injection campaign: every board x every board fault x {standing, walking, turning}.

Hand-stepped and ROS-free, as ``bench_faults.py`` (the bridge's controller, emulated boards on
a virtual CAN bus and the PyBullet robot on the HIL clock, the free gait's targets): per
injection the robot stands or walks (0.2 m/s straight, or 0.1 m/s turning at 0.3 rad/s), the
fault is injected (the commands of ``/sim/inject_fault``, :mod:`chariot_hw.injection`) at a
random phase of the stride, then the chain runs on for ``--after`` seconds, the gait still
commanding.  Seeded: injection ``k`` of seed ``S`` uses ``random.Random(S * 100000 + k)`` for
its phase, its joint (``encoder_jump``) and fraction (``drop``) and the emulator's drops;
``--only K`` reruns one.

An injection passes when the body never tilts beyond 20 deg, never touches the ground, no
joint of a healthy board (not the injected one) exceeds its ``robot.joint_speed_max`` (the
physics' own speed, every 1 ms step) and nothing raises.  Prints one line per failure with
the seed and index that reproduce it, then a table per board x fault: detected (SAFE), the
longest time to SAFE, whether the injected board was the one isolated, peak tilt, peak
healthy joint speed.  The default is a short run (``make bench``); ``--full`` runs 3 phases
of every combination (315 injections).  It runs on one core (PyBullet's direct mode).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import math
import random
import sys
import time

from bench_faults import make_chain, run

from chariot_hw.injection import BOARD_KINDS, inject, parse_injection
from chariot_hw.snapshot import Mode

TILT_LIMIT = 20.0                # [deg]
SCENARIOS = {'standing': (0.0, 0.0), 'walking': (0.2, 0.0), 'turning': (0.1, 0.3)}
BOARD_NAMES = ('fl', 'fr', 'hl', 'hr', 'wheels')
STRIDE = 1.0                     # [s] the injection phase is uniform over this much walking
JOINT_WORDS = ('yaw', 'hip', 'knee')


@dataclass
class Outcome:
    """What one injection did."""

    index: int
    seed: int
    board: str
    fault: str
    scenario: str
    command: str
    phase: float                 # [s] of walking before the injection
    to_safe: float = math.nan    # [s] after the injection (NaN: never)
    isolated: str = ''           # the boards isolated at the end
    kind: str = ''
    peak_tilt: float = 0.0       # [deg]
    peak_speed: float = 0.0      # [rad/s] fastest joint of a healthy board
    speed_ratio: float = 0.0     # its speed over its limit (worst)
    peak_joint: str = ''         # which joint
    peak_t: float = 0.0          # [s] after the injection
    touched: bool = False
    error: str = ''

    def failures(self) -> list[str]:
        """Return why the injection failed (empty: passed)."""
        out = []
        if self.error:
            out.append(f'raised {self.error}')
        if self.peak_tilt > TILT_LIMIT:
            out.append(f'tilt {self.peak_tilt:.1f} deg')
        if self.touched:
            out.append('body touched the ground')
        if self.speed_ratio > 1.0:
            out.append(f'healthy joint {self.peak_joint} at {self.peak_speed:.2f} rad/s '
                       f'({self.speed_ratio:.2f} x its limit, {self.peak_t:.3f} s after)')
        return out


def plan(seed: int, phases: int, boards: tuple[str, ...], faults: tuple[str, ...],
         scenarios: tuple[str, ...]) -> list[tuple[int, str, str, str]]:
    """Return (index, board, fault, scenario) of every injection, in a fixed order."""
    combos = [(b, f, s) for b in boards for f in faults for s in scenarios]
    return [(k, *combo) for k, combo in enumerate(
        [c for c in combos for _ in range(phases)])]


def command_of(fault: str, board: str, rng: random.Random) -> str:
    """Return the injection command of ``fault`` on ``board`` (random joint / fraction)."""
    if fault == 'encoder_jump':
        channels = 2 if board == 'wheels' else 3
        return f'{fault} {board} {JOINT_WORDS[rng.randrange(channels)]}'
    if fault == 'drop':
        return f'{fault} {board} {rng.uniform(0.3, 0.9):.2f}'
    return f'{fault} {board}'


def measure(index: int, seed: int, board: str, fault: str, scenario: str,
            after: float) -> Outcome:
    """Run one injection (see the module docstring)."""
    rng = random.Random(seed * 100000 + index)
    command = command_of(fault, board, rng)
    phase = rng.uniform(0.0, STRIDE)
    out = Outcome(index, seed, board, fault, scenario, command, phase)
    chain = make_chain()
    try:
        chain.hil.emulator.rng.seed(rng.randrange(2 ** 32))
        v, omega = SCENARIOS[scenario]
        walk = scenario != 'standing'
        run(chain, 0.5, walk=False)                         # stand up on the hold
        run(chain, 1.0 + phase, walk=True, v=v, omega=omega)
        if chain.ctrl.mode is not Mode.ACTIVE:
            out.error = f'not active before the injection: {chain.ctrl.reason}'
            return out
        sim, ctrl = chain.sim, chain.ctrl
        names = sim.joints().names
        healthy = [i for i, n in enumerate(names)
                   if n not in chain.ctrl.config.board(board).joints]
        kinds = {j: k for spec in ctrl.config.boards
                 for j, k in zip(spec.joints, spec.kinds, strict=True)}
        limits = [ctrl.robot.joint_speed_max[kinds[n]] for n in names]
        t0 = chain.hil.clock.t
        inject(chain.hil.emulator, parse_injection(command, [
            (b.name, len(b.joints)) for b in ctrl.config.boards]))

        def probe() -> None:
            out.peak_tilt = max(out.peak_tilt, math.degrees(sim.base().tilt))
            out.touched = out.touched or sim.body_ground_contact()
            qd = sim.joints().velocity
            for i in healthy:
                ratio = abs(qd[i]) / limits[i]
                if ratio > out.speed_ratio:
                    out.speed_ratio, out.peak_speed = ratio, abs(qd[i])
                    out.peak_joint, out.peak_t = names[i], chain.hil.clock.t - t0
            if math.isnan(out.to_safe) and ctrl.mode is Mode.SAFE:
                out.to_safe = chain.hil.clock.t - t0
        run(chain, after, walk=walk, probe=probe, v=v, omega=omega)
        snap = ctrl.snapshot
        out.isolated = ' '.join(name for name, _ in snap.isolated)
        out.kind = snap.safe_kind.name.lower() if snap.safe_kind is not None else \
            snap.mode.value
    except Exception as exc:     # noqa: BLE001 (the campaign reports whatever raised)
        out.error = f'{type(exc).__name__}: {exc}'
    finally:
        for bus in chain.buses:
            bus.shutdown()
        chain.sim.close()
    return out


def watchdog_row(mode: str, case: str, after: float) -> str:
    """
    One row of the boards' own watchdog comparison (``--watchdog``): ``board_watchdog_mode``.

    ``case`` ``silent fl``: board fl silent mid-stride (the bridge isolates it, the board's
    own watchdog drives its leg); ``host stopped``: no command frame at all from mid-stride on
    (the bridge died), every board on its watchdog.
    """
    chain = make_chain(board_watchdog_mode=mode)
    try:
        run(chain, 0.5, walk=False)
        run(chain, 1.65, walk=True)
        sim = chain.sim
        peak = {'tilt': 0.0, 'touched': 0.0}

        def probe() -> None:
            peak['tilt'] = max(peak['tilt'], math.degrees(sim.base().tilt))
            if sim.body_ground_contact():
                peak['touched'] = 1.0
        if case == 'silent fl':
            inject(chain.hil.emulator, parse_injection('silent fl', [('fl', 3)]))
            run(chain, after, walk=True, probe=probe)
        else:
            for _ in range(round(after / sim.params.physics_dt)):
                chain.hil.step()
                probe()
        return (f'| {mode} | {case} | {peak["tilt"]:.2f} deg | '
                f'{math.degrees(sim.base().tilt):.2f} deg | '
                f'{"yes" if peak["touched"] else "no"} |')
    finally:
        for bus in chain.buses:
            bus.shutdown()
        chain.sim.close()


def table(outcomes: list[Outcome]) -> list[str]:
    """Return the table per board and fault (markdown), over scenarios and phases."""
    lines = ['| board | fault | runs | to SAFE (max) | isolated as injected | peak tilt | '
             'peak healthy joint speed | failures |',
             '|---|---|---|---|---|---|---|---|']
    keys = sorted({(o.board, o.fault) for o in outcomes},
                  key=lambda k: (BOARD_NAMES.index(k[0]), BOARD_KINDS.index(k[1])))
    for board, fault in keys:
        rows = [o for o in outcomes if (o.board, o.fault) == (board, fault)]
        safe = [o.to_safe for o in rows if math.isfinite(o.to_safe)]
        to_safe = f'{max(safe):.3f} s' if safe else '-'
        detected = f'{len(safe)}/{len(rows)}'
        named = sum(o.isolated == board for o in rows)
        lines.append(f'| {board} | {fault} | {len(rows)} | {to_safe} ({detected}) | '
                     f'{named}/{len(rows)} | {max(o.peak_tilt for o in rows):.2f} deg | '
                     f'{max(o.peak_speed for o in rows):.2f} rad/s | '
                     f'{sum(bool(o.failures()) for o in rows)} |')
    return lines


def main() -> int:
    """Run the campaign; exit code 1 on any failure."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--full', action='store_true',
                        help='every board x fault x scenario, --phases each (315 injections)')
    parser.add_argument('--phases', type=int, default=3,
                        help='random injection phases per combination (with --full)')
    parser.add_argument('--after', type=float, default=None,
                        help='[s] run after the injection (default 4 with --full, else 2)')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--only', type=int, nargs='*', default=None,
                        help='run only these injection indices of the plan (reproduce)')
    parser.add_argument('--watchdog', action='store_true',
                        help="compare the boards' own watchdog modes (10 s after) instead")
    args = parser.parse_args()
    if args.watchdog:
        print('| board_watchdog_mode | case | peak tilt | final tilt | body on the ground |\n'
              '|---|---|---|---|---|')
        for mode in ('zero_torque', 'damping', 'hold'):
            for case in ('silent fl', 'host stopped'):
                print(watchdog_row(mode, case, 10.0 if args.after is None else args.after),
                      flush=True)
        return 0
    if args.full:
        injections = plan(args.seed, args.phases, BOARD_NAMES, BOARD_KINDS, tuple(SCENARIOS))
        after = 4.0 if args.after is None else args.after
    else:       # make bench: one of each fault, boards and scenarios in turn
        injections = [(k, BOARD_NAMES[k % 5], fault, tuple(SCENARIOS)[k % 3])
                      for k, fault in enumerate(BOARD_KINDS)]
        after = 2.0 if args.after is None else args.after
    if args.only is not None:
        injections = [i for i in injections if i[0] in args.only]
    print(f'fault campaign: {len(injections)} injections, seed {args.seed}, {after:g} s after '
          'each; pass: tilt <= 20 deg, no body contact, healthy joints within their limits, '
          'nothing raises', flush=True)
    start = time.monotonic()
    outcomes = []
    for k, board, fault, scenario in injections:
        o = measure(k, args.seed, board, fault, scenario, after)
        outcomes.append(o)
        why = o.failures()
        if why:
            print(f'FAIL --seed {o.seed} --only {o.index}: {o.command} ({o.scenario}, phase '
                  f'{o.phase:.3f} s): {"; ".join(why)}', flush=True)
    failed = [o for o in outcomes if o.failures()]
    print('\n'.join(table(outcomes)))
    print(f'{len(outcomes)} injections, {len(failed)} failures, '
          f'{sum(math.isfinite(o.to_safe) for o in outcomes)} detected, peak tilt '
          f'{max(o.peak_tilt for o in outcomes):.2f} deg, wall {time.monotonic() - start:.0f} s')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
