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
Safety of the bridge around its faults, hand-stepped HIL (controller + PyBullet behind boards).

Bounded motion (chariot_model/motion_limits.py): out-of-reach, 1e308 and 1e6 m/s targets in
the middle of a walk are rejected with their cause and never drive a joint beyond the
configured joint speed limit; a clamped far target neither (the physical joint speed, read
from the physics every step, against the joint speed governor of the control law).  The
posture-holding safe state keeps the body level when the targets stop mid-walk (a gait-node
kill); a reset from it blends back within the limits.
"""

from __future__ import annotations

from collections.abc import Iterator
import math

import pytest
from test_hil import Bench, CONFIG, make_bench

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_hw.safe_state import SafeKind
from chariot_hw.snapshot import Mode

GAIT_PERIOD = 0.03   # [s]


@pytest.fixture
def bench(request: pytest.FixtureRequest) -> Iterator[Bench]:
    """Yield an enabled bench standing for 0.5 s (indirect parameter: HwConfig overrides)."""
    b = make_bench(**getattr(request, 'param', {}))
    try:
        b.hil.step()
        assert b.ctrl.wait_for_boards(0.0) == []
        b.ctrl.enable()
        b.run(0.5)
        yield b
    finally:
        b.close()


def physics(bench: Bench) -> float:
    """
    Step the physics for one control period; return the peak leg joint speed [rad/s].

    The speed is the physics' own (PyBullet's joint velocity), read every physics step: what
    the joints really do, not the bridge's encoder estimate.
    """
    speed = 0.0
    for _ in range(round(bench.hw.control_period / bench.sim.params.physics_dt)):
        bench.hil.step()
        speed = max(speed, bench.leg_speed())
    return speed


def idle(bench: Bench, seconds: float) -> tuple[float, float]:
    """Run control cycles without targets; return the peak tilt [deg] and leg speed [rad/s]."""
    tilt, speed = 0.0, 0.0
    for _ in range(round(seconds / bench.hw.control_period)):
        bench.ctrl.step()
        speed = max(speed, physics(bench))
        tilt = max(tilt, math.degrees(bench.sim.base().tilt))
    return tilt, speed


def walk_peak(bench: Bench, seconds: float, v: float, gait: FreeGait,
              corrupt: dict[int, tuple[int, tuple[float, float, float],
                                       tuple[float, float, float]]] | None = None,
              ) -> tuple[float, float]:
    """Walk gait cycle by gait cycle (message k replaced per ``corrupt``); peak speed, tilt."""
    names = list(bench.robot.leg_names)
    radius = bench.robot.wheel_radius
    per_cycle = round(GAIT_PERIOD / bench.hw.control_period)
    speed, tilt = 0.0, 0.0
    for k in range(round(seconds / GAIT_PERIOD)):
        out = gait.step(v, 0.0, GAIT_PERIOD)
        positions = [(leg.x, leg.y, leg.z - radius) for leg in out.legs]
        velocities = [(leg.vx, leg.vy, leg.vz) for leg in out.legs]
        if corrupt and k in corrupt:
            leg, pos, vel = corrupt[k]
            positions[leg], velocities[leg] = pos, vel
        bench.ctrl.offer_targets(names, positions, velocities)
        bench.ctrl.offer_wheels(out.v, out.omega)
        for _ in range(per_cycle):
            bench.ctrl.step()
            speed = max(speed, physics(bench))
        tilt = max(tilt, math.degrees(bench.sim.base().tilt))
    return speed, tilt


def new_gait() -> FreeGait:
    """Return a free gait on the committed configuration."""
    cfg = load_config(CONFIG)
    return FreeGait(cfg.robot, cfg.swing, cfg.gait('free'))


def test_bad_targets_mid_walk_rejected_and_bounded(bench: Bench) -> None:
    """1e308, out of reach by 0.5 m, 1e6 m/s: rejected, named, the walk goes on calmly."""
    limit = max(bench.robot.joint_speed_max[:3])
    x, y = bench.robot.legs[0].workspace.centre
    corrupt = {}
    for k in range(20, 120, 10):
        corrupt[k] = (0, (1e308, y, -0.3), (0.0, 0.0, 0.0))
        corrupt[k + 3] = (1, (x + 0.5, -y, -0.3), (0.0, 0.0, 0.0))
        corrupt[k + 6] = (2, (-x, y, -0.3), (1e6, 0.0, 0.0))
    speed, tilt = walk_peak(bench, 4.0, 0.2, new_gait(), corrupt)
    snap = bench.ctrl.snapshot
    c = snap.counters
    print(f'bad targets mid-walk: {c["targets_rejected"]} rejected '
          f'({c["targets_rejected_distance"]} distance, {c["targets_rejected_speed"]} speed), '
          f'peak leg joint speed {speed:.2f} rad/s (limit {limit}), peak tilt {tilt:.2f} deg')
    assert snap.mode is Mode.ACTIVE, snap.reason
    assert c['targets_rejected'] == 30
    assert c['targets_rejected_distance'] == 20 and c['targets_rejected_speed'] == 10
    assert 'foot speed' in snap.target_issue
    assert speed <= limit
    assert tilt < 3.0


def test_a_far_clamped_target_is_reached_within_the_joint_speed_limit(bench: Bench) -> None:
    """
    A target on the ground 4.5 cm outside the workspace: clamped, then held by the hold.

    Clamped, not rejected, for up to ``clamp_timeout``; then rejected (the leg cannot be
    where the gait thinks it is), so the targets go stale and the posture hold latches.

    The joint references move at most at the joint speed limit, and so do the physical
    joints: the unloaded leg used to ring above the references with the 5 ms gains (knee at
    18.8 rad/s); the joint speed governor cuts the drive as the measured speed nears the limit.
    """
    names = list(bench.robot.leg_names)
    ws = bench.robot.legs[0].workspace
    cx, cy = ws.centre
    scale = (ws.r_max + 0.045) / math.hypot(cx - ws.base_x, cy - ws.base_y)
    far = [(ws.base_x + (cx - ws.base_x) * scale, ws.base_y + (cy - ws.base_y) * scale,
            -bench.robot.wheel_radius)]          # on the ground: the workspace bounds it
    far += [(*leg.workspace.centre, -bench.robot.wheel_radius) for leg in bench.robot.legs[1:]]
    speed, reference = 0.0, 0.0
    clamp_cycles = round(bench.hw.clamp_timeout / bench.hw.control_period)
    for k in range(200):
        bench.ctrl.offer_targets(names, far, [(0.0, 0.0, 0.0)] * 4)
        snap = bench.ctrl.step()
        speed = max(speed, physics(bench))
        reference = max(reference, max(abs(r) for r in bench.ctrl.reference_rates))
        if k == clamp_cycles - 1:
            clamped = snap                   # within clamp_timeout: followed, clamped
    limit = max(bench.robot.joint_speed_max[:3])
    print(f'far target: {snap.target_issue}; peak joint reference rate {reference:.2f} rad/s '
          f'(limit {limit}), peak physical leg joint speed {speed:.2f} rad/s, '
          f'{snap.counters["joint_slew_limited"]} speed-limited cycles, '
          f'{snap.counters.get("joint_speed_governed")} governed')
    assert clamped.mode is Mode.ACTIVE, clamped.reason
    assert 'clamped' in clamped.target_issue and 'rejected' not in clamped.target_issue
    # clamped for longer than clamp_timeout: rejected, stale, the posture hold names it
    assert snap.mode is Mode.SAFE and snap.safe_kind is SafeKind.HOLD, snap.reason
    assert 'stale' in snap.reason and 'clamped for' in snap.reason, snap.reason
    assert snap.counters['joint_slew_limited'] > 0
    assert reference <= limit + 1e-9
    assert speed <= limit
    assert snap.counters['joint_speed_governed'] > 0


def test_targets_stop_mid_walk_body_stays_level(bench: Bench) -> None:
    """The gait node dies mid-stride: the hold keeps the body level for 20 s, then at rest."""
    snap, _, _ = bench.walk(1.65, 0.2)          # ends with legs lifting and swinging
    assert snap.mode is Mode.ACTIVE, snap.reason
    tilt, speed = idle(bench, 20.0)
    snap = bench.ctrl.snapshot
    final = math.degrees(bench.sim.base().tilt)
    _, rest_speed = idle(bench, 0.5)
    print(f'targets stopped mid-walk: {snap.safe_kind.value if snap.safe_kind else None}, '
          f'peak tilt over 20 s {tilt:.2f} deg, final {final:.2f} deg, peak leg joint speed '
          f'{speed:.2f} rad/s, at rest {rest_speed:.3f} rad/s')
    assert snap.mode is Mode.SAFE and 'stale' in snap.reason
    assert snap.safe_kind is SafeKind.HOLD
    assert bench.ctrl.counters.encoder_jumps == 0
    assert tilt < 3.0
    assert rest_speed < 0.05
    assert speed <= max(bench.robot.joint_speed_max[:3])


def test_reset_after_a_hold_blends_back_within_the_joint_speed_limit(bench: Bench) -> None:
    """Targets stop mid-walk, ~/reset, the gait restarts: bounded speeds, no re-latch."""
    bench.walk(1.65, 0.2)
    idle(bench, 3.0)
    assert bench.ctrl.mode is Mode.SAFE
    bench.ctrl.request_reset()
    speed, tilt = walk_peak(bench, 3.0, 0.2, new_gait())
    snap = bench.ctrl.snapshot
    print(f'reset after a hold: peak leg joint speed {speed:.2f} rad/s, peak tilt {tilt:.2f} '
          f'deg, {snap.counters["joint_slew_limited"]} slew-limited cycles, '
          f'{snap.counters["torques_ramped"]} torque-ramped cycles')
    assert snap.mode is Mode.ACTIVE, snap.reason
    assert speed <= max(bench.robot.joint_speed_max[:3])
    assert tilt < 3.0


# the whole-robot damping of a lost board (no isolation; the board's watchdog zero torque)
DAMPING = {'isolate_boards': False, 'board_watchdog_mode': 'zero_torque'}


@pytest.mark.parametrize('bench', [DAMPING], indirect=True)
@pytest.mark.parametrize('damped', [8.0, 15.0])
def test_reset_from_a_damped_tilt_does_not_relatch(bench: Bench, damped: float) -> None:
    """
    A board silent mid-walk (damping everywhere, as without isolation) lets the body tip.

    Then ~/reset.  (With isolation, the default, the other legs hold and the body stays up:
    test_hw_isolation.py, bench/bench_fault_campaign.py.)

    The legs blend back from the measured pose (at ``recovery_speed``, the governor holding
    the joints to ``recovery_governor_speed``, until on target) and the gait walks on: no new
    latch (before: 4 of 5 resets from 8 deg or more latched again on an encoder jump), the
    body level again, the physical joints within the speed limit (before the governor: 19.2
    rad/s from 9.4 deg, 30.4 rad/s from 24.5 deg, the body righting itself dragging a knee).
    """
    bench.walk(1.65, 0.2)
    bench.hil.emulator.boards['fl'].silent = True
    idle(bench, 0.05)
    bench.hil.emulator.boards['fl'].silent = False
    idle(bench, damped)
    assert bench.ctrl.snapshot.safe_kind is SafeKind.DAMP
    before = math.degrees(bench.sim.base().tilt)
    bench.ctrl.request_reset()
    speed, _ = walk_peak(bench, 3.0, 0.2, new_gait())
    snap = bench.ctrl.snapshot
    after = math.degrees(bench.sim.base().tilt)
    print(f'reset from a damped tilt of {before:.1f} deg: {snap.mode.value}, tilt 3 s later '
          f'{after:.2f} deg, peak leg joint speed {speed:.2f} rad/s (references within '
          f'{max(bench.robot.joint_speed_max[:3])} rad/s)')
    assert before > 8.0
    assert snap.mode is Mode.ACTIVE, snap.reason
    assert bench.ctrl.counters.faults == 1
    assert after < 3.0
    assert speed <= max(bench.robot.joint_speed_max[:3])
