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
The bridge's output over a scripted run, pinned: every frame sent and every snapshot.

A scripted run of the controller against the emulated boards (:mod:`hw_rig`, fake clock, so it
is exact to the cycle) goes through every path of the cycle: holding before targets, standing,
walking targets with a velocity, the wheels driving (odometry) and wrapping their 16-bit
counts, clamped targets, torques beyond their limits, malformed / unknown / error frames, board
fault bits, stale targets (the safe state), reset, an encoder jump, a silent board, disable and
enable; since the boards are isolated (issue 21) a board fault isolates its board and the
board rejoins at a reset once its feedback was healthy for ``rejoin_cycles``.  The command
frames (ID and bytes) and the snapshots (every field, floats by ``repr``;
the board reports read every fifth cycle, as diagnostics read them) of each phase are hashed
and compared with ``test/data/hw_frames_golden.json``, recorded before the control step was
made cheaper (issue 13): a change meant to keep the behaviour must keep every hash.

A change that is meant to alter the frames or the snapshots (a new control law, a new safe
state) re-records the file: ``.venv/bin/python test/test_hw_frames.py --record``, and says so
in its commit.  The hashes include float results of libm (IK, odometry): recorded on x86_64
with glibc.
"""

from __future__ import annotations

from collections.abc import Callable
import hashlib
import json
import math
from pathlib import Path
import sys
from typing import Any

import can
from hw_rig import make_rig, Rig

from chariot_hw.snapshot import Snapshot

GOLDEN = Path(__file__).resolve().parent / 'data' / 'hw_frames_golden.json'
BOARDS_EVERY = 5                  # [cycles] the board reports are read this often

Offer = Callable[[Rig, int], None]


def stance(rig: Rig) -> list[tuple[float, float, float]]:
    """Standing targets a little off the power-up pose (so the PD law pushes)."""
    return [(leg.workspace.centre[0] + 0.03, leg.workspace.centre[1] - 0.02,
             -rig.robot.wheel_radius + 0.02) for leg in rig.robot.legs]


def offer_stance(rig: Rig, k: int) -> None:
    """Standing targets and a wheel command every cycle."""
    names = list(rig.robot.leg_names)
    rig.ctrl.offer_targets(names, stance(rig), [(0.0, 0.0, 0.0)] * len(names))
    rig.ctrl.offer_wheels(0.1, 0.0)


def offer_walk(rig: Rig, k: int) -> None:
    """Swaying targets with a velocity every 6 cycles (the gait's rate), wheels driving."""
    if k % 6 == 0:
        positions, velocities = [], []
        for i, leg in enumerate(rig.robot.legs):
            x, y = leg.workspace.centre
            phase = 0.05 * k + i
            positions.append((x + 0.04 * math.sin(phase), y + 0.01 * math.cos(phase),
                              -rig.robot.wheel_radius + 0.015 * max(0.0, math.sin(phase))))
            velocities.append((0.08 * math.cos(phase), -0.02 * math.sin(phase),
                               0.03 * math.cos(phase)))
        rig.ctrl.offer_targets(list(rig.robot.leg_names), positions, velocities)
    rig.ctrl.offer_wheels(1.0, 0.3)


def offer_far(rig: Rig, k: int) -> None:
    """Targets 3 cm outside the workspaces (clamped; further ones are rejected), every 6."""
    if k % 6 == 0:
        names = list(rig.robot.leg_names)
        outside = []
        for leg in rig.robot.legs:
            ws = leg.workspace
            cx, cy = ws.centre
            scale = (ws.r_max + 0.03) / math.hypot(cx - ws.base_x, cy - ws.base_y)
            outside.append((ws.base_x + (cx - ws.base_x) * scale,
                            ws.base_y + (cy - ws.base_y) * scale, rig.robot.ground_z))
        rig.ctrl.offer_targets(names, outside, [(0.1, 0.0, 0.0)] * len(names))
    rig.ctrl.offer_wheels(0.0, 0.5)


def offer_sprint(rig: Rig, k: int) -> None:
    """Standing targets and a wheel command far beyond the wheels' torque and speed (clamped)."""
    offer_stance(rig, k)
    rig.ctrl.offer_wheels(50.0, 0.0)


def offer_nothing(rig: Rig, k: int) -> None:
    """No input (the gait node is gone)."""


class Recorder:
    """Run phases of cycles, hashing the command frames and the snapshots of each."""

    def __init__(self, rig: Rig) -> None:
        """Record what ``rig`` sends."""
        self.rig = rig
        self.cycle = 0
        self.phases: dict[str, dict[str, Any]] = {}

    def phase(self, name: str, cycles: int, offer: Offer,
              before: Callable[[Rig], None] | None = None) -> None:
        """Run ``before`` (a fault, a life-cycle call) then ``cycles`` cycles offering inputs."""
        frames, snaps = hashlib.sha256(), hashlib.sha256()
        count = 0
        if before is not None:
            before(self.rig)
            count += self._sniff(frames)
            self._snap(snaps, self.rig.ctrl.snapshot, boards=True)
        for k in range(cycles):
            offer(self.rig, k)
            snap = self.rig.ctrl.step()
            self.rig.clock.t += self.rig.hw.control_period
            self.rig.emu.step()
            count += self._sniff(frames)
            self._snap(snaps, snap, boards=self.cycle % BOARDS_EVERY == 0)
            self.cycle += 1
        last = self.rig.ctrl.snapshot
        self.phases[name] = {'cycles': cycles, 'frames_sent': count,
                             'frames': frames.hexdigest(), 'snapshots': snaps.hexdigest(),
                             'mode': last.mode.value, 'reason': last.reason,
                             'counters': last.counters}

    def _sniff(self, digest: Any) -> int:
        count = 0
        while True:
            msg = self.rig.sniffer.recv(timeout=0.0)
            if msg is None:
                return count
            kind = self.rig.protocol.classify(msg.arbitration_id)
            if kind is not None and kind[0] == 'cmd':
                digest.update(f'{msg.arbitration_id:x}:{msg.is_extended_id}:'
                              f'{bytes(msg.data).hex()};'.encode())
                count += 1

    @staticmethod
    def _snap(digest: Any, snap: Snapshot, boards: bool) -> None:
        fields = (snap.t, snap.mode.value, snap.reason, snap.names, snap.position,
                  snap.velocity, snap.effort, snap.odom, sorted(snap.counters.items()),
                  snap.bus_state, snap.waiting_for_targets,
                  (snap.boards, snap.level) if boards else None)
        digest.update(repr(fields).encode())


def scripted_run() -> dict[str, dict[str, Any]]:
    """Run the script (see the module docstring); return each phase's hashes and summary."""
    rig = make_rig()
    try:
        rec = Recorder(rig)
        rig.emu.boards['wheels'].count_offset[:] = [65300, 200, 0]    # wheels wrap soon

        def configure(r: Rig) -> None:
            r.emu.step()
            assert r.ctrl.wait_for_boards(0.0) == []
            r.ctrl.enable()

        rec.phase('hold', 30, offer_nothing, configure)
        rec.phase('stand', 120, offer_stance)
        rec.phase('walk', 300, offer_walk)
        rec.phase('clamped', 60, offer_far)
        rec.phase('sprint', 10, offer_sprint)

        def bad_frames(r: Rig) -> None:
            fb_id = r.protocol.feedback_id(r.hw.board('fl').board_id)
            hb_id = r.protocol.heartbeat_id(r.hw.board('hr').board_id)
            for msg in (can.Message(arbitration_id=fb_id, data=bytes(8), is_extended_id=False),
                        can.Message(arbitration_id=fb_id, data=bytes(3), is_extended_id=False),
                        can.Message(arbitration_id=hb_id, data=b'\x09\x00\x00\x01',
                                    is_extended_id=False),
                        can.Message(arbitration_id=0x555, data=b'\x01', is_extended_id=False),
                        can.Message(arbitration_id=fb_id, data=bytes(8), is_extended_id=True),
                        can.Message(arbitration_id=0x004, is_error_frame=True, dlc=8)):
                r.sniffer.send(msg)

        rec.phase('bad frames', 20, offer_stance, bad_frames)

        def driver_fault(r: Rig) -> None:
            r.emu.boards['fl'].driver_fault = True

        rec.phase('driver fault', 10, offer_stance, driver_fault)

        def clear_driver_fault(r: Rig) -> None:
            r.emu.boards['fl'].driver_fault = False

        # the isolated board rejoins at a reset once healthy for rejoin_cycles
        rec.phase('fault cleared', rig.hw.rejoin_cycles + 2, offer_stance, clear_driver_fault)

        def clear_and_reset(r: Rig) -> None:
            r.emu.boards['fl'].driver_fault = False
            r.plant.qd['fr_hip'] = 1.5
            assert r.ctrl.request_reset()

        rec.phase('reset', 40, offer_walk, clear_and_reset)
        rec.phase('stale', 80, offer_nothing)
        rec.phase('reset again', 60, offer_walk, lambda r: r.ctrl.request_reset() and None)

        def jump(r: Rig) -> None:
            r.emu.boards['fr'].count_offset[1] += 20000

        rec.phase('encoder jump', rig.hw.rejoin_cycles + 10, offer_walk, jump)

        def silent(r: Rig) -> None:
            r.ctrl.request_reset()
            r.emu.boards['hl'].silent = True

        rec.phase('silent board', 20, offer_stance, silent)

        def disable(r: Rig) -> None:
            r.emu.boards['hl'].silent = False
            r.ctrl.disable()

        rec.phase('disabled', 20, offer_stance, disable)
        rec.phase('enabled again', 150, offer_walk, lambda r: r.ctrl.enable())
        return rec.phases
    finally:
        rig.close()


def test_frames_and_snapshots_as_recorded() -> None:
    recorded = json.loads(GOLDEN.read_text(encoding='utf-8'))
    phases = scripted_run()
    assert list(phases) == list(recorded)
    for name, got in phases.items():
        assert got == recorded[name], f'phase {name!r} differs from {GOLDEN.name}'


def test_script_reaches_every_path() -> None:
    """The script does what it says (so the hashes pin something)."""
    recorded = json.loads(GOLDEN.read_text(encoding='utf-8'))
    modes = {name: phase['mode'] for name, phase in recorded.items()}
    assert modes['walk'] == 'active' and modes['stale'] == 'safe'
    assert modes['driver fault'] == 'safe' and modes['encoder jump'] == 'safe'
    assert modes['silent board'] == 'safe' and modes['disabled'] == 'disabled'
    assert modes['enabled again'] == 'active'
    last = recorded['enabled again']['counters']
    assert last['malformed_frames'] >= 3 and last['unknown_frames'] >= 2
    assert last['error_frames'] == 1 and last['encoder_jumps'] == 1
    assert last['targets_clamped'] > 0 and last['torques_clamped'] > 0
    # the sprint's 50 m/s: every cycle's wheel command scaled to the wheel speed limit
    assert recorded['sprint']['counters']['wheel_clamped'] == recorded['sprint']['cycles']
    assert recorded['clamped']['counters']['wheel_clamped'] == 0
    assert recorded['disabled']['frames_sent'] == 5                # the zero frames, once
    assert all(p['frames_sent'] == 5 * p['cycles'] for n, p in recorded.items()
               if n in ('stand', 'walk', 'clamped'))


def test_board_reports_do_not_depend_on_how_often_they_are_read() -> None:
    """The reports read every cycle equal the reports read every fifth cycle."""
    reports: list[list[Any]] = []
    for every in (1, BOARDS_EVERY):
        rig = make_rig()
        try:
            rig.emu.step()
            rig.ctrl.enable()
            seen = []
            for k in range(300):
                offer_walk(rig, k)
                if k == 150:
                    rig.emu.boards['hr'].silent = True
                snap = rig.cycle()
                if k % every == 0:
                    boards = snap.boards
                    if k % BOARDS_EVERY == 0:
                        seen.append(boards)
            reports.append(seen)
        finally:
            rig.close()
    assert reports[0] == reports[1]
    assert any(r.lost for r in reports[0][-1]) and reports[0][-1][0].feedback_rate > 0.0


if __name__ == '__main__':
    if sys.argv[1:] != ['--record']:
        sys.exit(f'usage: {sys.argv[0]} --record (rewrites {GOLDEN})')
    GOLDEN.write_text(json.dumps(scripted_run(), indent=1) + '\n', encoding='utf-8')
    print(f'recorded {GOLDEN}')
