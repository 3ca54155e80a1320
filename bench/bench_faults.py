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
Fault-injection benchmark: the fault list of docs/hardware.md against the HIL chain.

Hand-stepped and ROS-free (the bridge's controller, emulated boards on a virtual CAN bus and
the PyBullet robot on the HIL clock, the free gait's targets, as ``test/test_hil.py``): the
robot walks at 0.2 m/s, the fault is injected mid-stride, then the chain runs on for
``--after`` seconds.  Per fault: time to the safe state, time to the ERROR level (the cycle
whose level change publishes /diagnostics at once in hw_bridge), which safe state, peak leg
joint speed (the physics' own, read every physics step) and peak body tilt after the
injection, and the final tilt.  Then ``~/reset`` from damped tilts (a board silent
mid-stride, damping for ``--damped`` seconds): the tilt at the reset and the peak leg joint
speed while the restarted gait walks on.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass, replace
import itertools
import math
from pathlib import Path
from typing import Any

import can

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_hil.lockstep import Hil
from chariot_hw.boards import ERROR
from chariot_hw.config import load_hw_config
from chariot_hw.controller import Controller
from chariot_hw.faults import CAN_ERR_BUSOFF
from chariot_hw.snapshot import Mode
from chariot_sim.params import SimParams
from chariot_sim.physics import ChariotSim

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'
GAIT_PERIOD = 0.03     # [s]
_CHANNELS = itertools.count()


@dataclass
class Chain:
    """Controller + HIL + gait, stepped by hand."""

    ctrl: Controller
    hil: Hil
    sim: ChariotSim
    gait: FreeGait
    buses: tuple[can.BusABC, ...]
    channel: str
    sequence: int = 0
    level_t: float | None = None          # HIL time of the first ERROR level change

    def leg_speed(self) -> float:
        """Fastest leg joint [rad/s] in the physics."""
        j = self.sim.joints()
        return max(abs(v) for n, v in zip(j.names, j.velocity, strict=True)
                   if not n.startswith('wheel'))


def make_chain(**overrides: Any) -> Chain:
    """Build an enabled chain (``overrides``: HwConfig fields)."""
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    if overrides:
        hw = replace(hw, **overrides)
    channel = f'bench-faults-{next(_CHANNELS)}'
    host, boards = (can.Bus(interface='virtual', channel=channel) for _ in range(2))
    sim = ChariotSim(robot, SimParams())
    hil = Hil(sim, hw, boards)
    ctrl = Controller(host, hil.clock, hw, robot)
    cfg = load_config(CONFIG)
    chain = Chain(ctrl, hil, sim, FreeGait(cfg.robot, cfg.swing, cfg.gait('free')),
                  (host, boards), channel)

    def on_level() -> None:
        if chain.level_t is None and ctrl.snapshot.level == ERROR:
            chain.level_t = hil.clock.t
    ctrl.on_level_change = on_level
    hil.step()
    assert ctrl.wait_for_boards(0.0) == []
    ctrl.enable()
    return chain


def run(chain: Chain, seconds: float, walk: bool, corrupt: Callable[[list], None] | None = None,
        second_source: bool = False, probe: Callable[[], None] | None = None,
        v: float = 0.2, omega: float = 0.0) -> None:
    """
    Run gait cycles (targets only if ``walk``), the bridge and the physics in between.

    The gait is commanded ``v`` [m/s] and ``omega`` [rad/s].  ``probe`` is called after
    every physics step (the physical joint speeds, not the encoders' 5 ms estimate).
    """
    ctrl, robot = chain.ctrl, chain.ctrl.robot
    names = list(robot.leg_names)
    per_cycle = round(GAIT_PERIOD / ctrl.config.control_period)
    steps = round(ctrl.config.control_period / chain.sim.params.physics_dt)
    for k in range(round(seconds / GAIT_PERIOD)):
        if walk:
            out = chain.gait.step(v, omega, GAIT_PERIOD)
            positions = [(leg.x, leg.y, leg.z - robot.wheel_radius) for leg in out.legs]
            velocities = [(leg.vx, leg.vy, leg.vz) for leg in out.legs]
            if corrupt is not None:
                corrupt(positions)
            chain.sequence += 1
            ctrl.offer_targets(names, positions, velocities, sequence=chain.sequence)
            if second_source:           # another gait node, its own publication numbers
                ctrl.offer_targets(names, positions, velocities, sequence=k + 1)
            ctrl.offer_wheels(out.v, out.omega)
        for _ in range(per_cycle):
            ctrl.step()
            for _ in range(steps):
                chain.hil.step()
                if probe is not None:
                    probe()


def inject(name: str, chain: Chain) -> dict[str, Callable[..., None]]:
    """Return the run() keyword arguments and side effects of fault ``name``."""
    emu = chain.hil.emulator
    if name == 'gait node killed':
        return {'walk': False}
    if name == 'second gait source':
        return {'walk': True, 'second_source': True}
    if name == 'bad targets (1e308)':
        def corrupt(positions: list) -> None:
            positions[0] = (1e308, 0.0, -0.3)
        return {'walk': True, 'corrupt': corrupt}
    if name == 'clamped target (4.5 cm out)':
        far = far_point(chain)

        def clamp(positions: list) -> None:
            positions[0] = far
        return {'walk': True, 'corrupt': clamp}
    if name == 'board silent (fl)':
        emu.boards['fl'].silent = True
    elif name == 'encoder jump (fr knee)':
        emu.boards['fr'].count_offset[2] += 20000
    elif name == 'driver fault (hl)':
        emu.boards['hl'].driver_fault = True
    elif name == 'bus-off':
        injector = can.Bus(interface='virtual', channel=chain.channel)   # its queue unread
        injector.send(can.Message(arbitration_id=CAN_ERR_BUSOFF, is_error_frame=True,
                                  is_extended_id=False, dlc=8))
        injector.shutdown()
    return {'walk': True}


def far_point(chain: Chain) -> tuple[float, float, float]:
    """Return a foot point of leg 0 on the ground 4.5 cm beyond its workspace (clamped)."""
    robot = chain.ctrl.robot
    ws = robot.legs[0].workspace
    cx, cy = ws.centre
    scale = (ws.r_max + 0.045) / math.hypot(cx - ws.base_x, cy - ws.base_y)
    return (ws.base_x + (cx - ws.base_x) * scale, ws.base_y + (cy - ws.base_y) * scale,
            robot.ground_z)


FAULTS = ('clamped target (4.5 cm out)', 'gait node killed', 'second gait source',
          'bad targets (1e308)', 'board silent (fl)',
          'encoder jump (fr knee)', 'driver fault (hl)', 'bus-off')


def seconds(t: float) -> str:
    """Format a time [s], '-' when it never happened (NaN)."""
    return f'{t:.3f}s' if math.isfinite(t) else '-'


def measure(name: str, after: float) -> str:
    """Walk, inject fault ``name`` mid-stride, run ``after`` seconds; return the table line."""
    chain = make_chain()
    try:
        run(chain, 0.5, walk=False)          # stand (the first targets arrive below)
        run(chain, 1.65, walk=True)          # mid-stride
        assert chain.ctrl.mode is Mode.ACTIVE, chain.ctrl.reason
        chain.level_t = None
        t0 = chain.hil.clock.t
        kwargs = inject(name, chain)
        peak = {'qd': 0.0, 'tilt': 0.0, 'safe': math.nan}

        def probe() -> None:
            peak['qd'] = max(peak['qd'], chain.leg_speed())
            peak['tilt'] = max(peak['tilt'], math.degrees(chain.sim.base().tilt))
            if math.isnan(peak['safe']) and chain.ctrl.mode is Mode.SAFE:
                peak['safe'] = chain.hil.clock.t - t0
        run(chain, after, probe=probe, **kwargs)
        snap = chain.ctrl.snapshot
        to_error = chain.level_t - t0 if chain.level_t is not None else math.nan
        kind = snap.safe_kind.value if snap.safe_kind is not None else snap.mode.value
        return (f'{name:<24} {seconds(peak["safe"]):>8} {seconds(to_error):>9} {kind:<26} '
                f'{peak["qd"]:>7.2f} {peak["tilt"]:>8.2f}d '
                f'{math.degrees(chain.sim.base().tilt):>5.2f}d  {snap.reason[:60]}')
    finally:
        for bus in chain.buses:
            bus.shutdown()
        chain.sim.close()


def measure_reset(damped: float, after: float) -> str:
    """Board fl silent mid-stride, ``damped`` s of damping, ~/reset, walk ``after`` s."""
    chain = make_chain()
    try:
        run(chain, 0.5, walk=False)
        run(chain, 1.65, walk=True)
        chain.hil.emulator.boards['fl'].silent = True
        run(chain, 0.05, walk=True)
        chain.hil.emulator.boards['fl'].silent = False
        run(chain, damped, walk=False)
        before = math.degrees(chain.sim.base().tilt)
        chain.ctrl.request_reset()
        cfg = load_config(CONFIG)
        chain.gait = FreeGait(cfg.robot, cfg.swing, cfg.gait('free'))   # restarted
        peak = {'qd': 0.0, 'tilt': 0.0}

        def probe() -> None:
            peak['qd'] = max(peak['qd'], chain.leg_speed())
            peak['tilt'] = max(peak['tilt'], math.degrees(chain.sim.base().tilt))
        run(chain, after, walk=True, probe=probe)
        snap = chain.ctrl.snapshot
        return (f'{damped:>6.1f}s {before:>7.2f}d {peak["qd"]:>8.2f} {peak["tilt"]:>8.2f}d '
                f'{math.degrees(chain.sim.base().tilt):>6.2f}d  {snap.mode.value:<7} '
                f'{snap.counters["faults"]} fault(s)')
    finally:
        for bus in chain.buses:
            bus.shutdown()
        chain.sim.close()


def main() -> None:
    """Run every fault and print one line each; then the resets from a damped tilt."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--after', type=float, default=10.0, help='[s] run after the fault')
    parser.add_argument('--damped', type=float, nargs='*', default=[1.0, 8.0, 15.0],
                        help='[s] of damping before each ~/reset')
    parser.add_argument('--reset-walk', type=float, default=3.0,
                        help='[s] walked after each ~/reset')
    args = parser.parse_args()
    print(f'{"fault":<24} {"to SAFE":>8} {"to ERROR":>9} {"state":<26} {"peak qd":>8} '
          f'{"peak tilt":>9} {"final":>6}')
    for name in FAULTS:
        print(measure(name, args.after), flush=True)
    print('\n~/reset from a damped tilt (board fl silent mid-stride), then the restarted gait '
          f'walks {args.reset_walk} s; peak leg joint speed over that walk (physics, every step)')
    print(f'{"damped":>7} {"tilt":>8} {"peak qd":>8} {"peak tilt":>9} {"final":>7}  mode')
    for damped in args.damped:
        print(measure_reset(damped, args.reset_walk), flush=True)


if __name__ == '__main__':
    main()
