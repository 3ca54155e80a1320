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
The PyBullet simulation (headless, sim time) through the ROS-free pybullet engine.

Same physics, kinematics and joint control as the sim node; the gait library drives it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import json
import math
from pathlib import Path

import pytest

from chariot_gait.config import ChariotConfig
from chariot_model.feet import FootTarget, grounded
from chariot_sim.params import SimParams
from chariot_sim.physics import ChariotSim
from chariot_sim.pybullet_engine import PyBulletEngine
from chariot_sim.scenario import main as scenario_main
from chariot_sim.terrain import terrain_heights

DT = 0.03
TILT_BOUND = math.radians(5.0)     # [rad] the body never tilts more
SUPPORT_ERROR = 0.03               # [m] supporting feet stay this close to their targets
TRACK_TOLERANCE = 0.15             # odometry against the integral of cmd_vel_limited


@dataclass
class Run:
    """What a constant-command run did."""

    distance: float = 0.0          # [m] straight-line travel of the simulated base
    yaw: float = 0.0               # [rad] unwrapped heading change
    v_integral: float = 0.0        # [m] integral of the restricted v
    omega_integral: float = 0.0    # [rad]
    max_tilt: float = 0.0
    body_touched: bool = False
    max_support_error: float = 0.0
    errors: list[float] = field(default_factory=list)


def drive(cfg: ChariotConfig, v: float, omega: float, seconds: float,
          terrain: str = 'flat') -> Run:
    """Run the free gait + physics under a constant command for ``seconds``."""
    engine = PyBulletEngine(cfg, 'free', SimParams(terrain=terrain))
    run = Run()
    try:
        start = engine.base().position
        yaw_prev = engine.base().yaw
        for k in range(round(seconds / DT)):
            step = engine.step(v, omega, DT)
            out = engine.last_output
            assert out is not None
            run.v_integral += out.v * DT
            run.omega_integral += out.omega * DT
            run.yaw += math.remainder(step.yaw - yaw_prev, 2.0 * math.pi)
            yaw_prev = step.yaw
            if k * DT > 1.0:   # after settling
                for target, foot in zip(out.legs, step.gait.legs, strict=True):
                    if target.phase.value == 'support':
                        err = math.dist((target.x, target.y, target.z),
                                        (foot.x, foot.y, foot.z))
                        run.errors.append(err)
        end = engine.base().position
        run.distance = math.hypot(end[0] - start[0], end[1] - start[1])
        run.max_tilt = engine.max_tilt
        run.body_touched = engine.body_touched
        run.max_support_error = max(run.errors, default=0.0)
    finally:
        engine.close()
    return run


@pytest.fixture(scope='module')
def straight(cfg: ChariotConfig) -> Run:
    return drive(cfg, 0.2, 0.0, 10.0)


def test_straight_odometry_follows_cmd_vel_limited(straight: Run) -> None:
    assert straight.v_integral > 1.5     # the gait let the robot go (0.2 m/s for 10 s)
    assert straight.distance == pytest.approx(straight.v_integral, rel=TRACK_TOLERANCE)


def test_straight_body_stays_level_and_clear(straight: Run) -> None:
    assert straight.max_tilt < TILT_BOUND
    assert not straight.body_touched


def test_straight_support_feet_track_targets(straight: Run) -> None:
    assert straight.errors
    assert straight.max_support_error < SUPPORT_ERROR


def test_turn_in_place_yaw_as_commanded(cfg: ChariotConfig) -> None:
    run = drive(cfg, 0.0, 0.2, 8.0)
    assert run.omega_integral > 1.0
    assert run.yaw == pytest.approx(run.omega_integral, rel=TRACK_TOLERANCE)
    assert run.distance < 0.1
    assert run.max_tilt < TILT_BOUND and not run.body_touched


def test_rough_terrain_keeps_travelling(cfg: ChariotConfig) -> None:
    run = drive(cfg, 0.2, 0.0, 6.0, terrain='rough')
    assert run.v_integral > 0.8
    assert run.distance > 0.7 * run.v_integral
    assert run.max_tilt < 2.0 * TILT_BOUND and not run.body_touched


@pytest.mark.parametrize('seed', [0, 1])
def test_coarser_collision_cell_keeps_the_relief(seed: int) -> None:
    fine, fine_cell = terrain_heights(SimParams(terrain='rough', terrain_seed=seed,
                                                rough_cell=0.1))
    coarse, cell = terrain_heights(SimParams(terrain='rough', terrain_seed=seed))
    assert cell == pytest.approx(2.0 * fine_cell) and cell == pytest.approx(0.2, abs=0.01)
    assert (fine.shape[0] - 1) * fine_cell == pytest.approx(16.0)      # the same square
    assert (coarse.shape[0] - 1) * cell == pytest.approx(16.0)
    assert (fine[::2, ::2] == coarse).all()     # every coarse vertex is a fine one, exactly
    for grid in (fine, coarse):                 # the same height range (bump nodes kept)
        assert grid.min() == 0.0 and grid.max() == pytest.approx(0.03)


def test_solver_iterations_validated() -> None:
    with pytest.raises(ValueError, match='solver_iterations'):
        SimParams(solver_iterations=0)


def settle(sim: ChariotSim, seconds: float = 0.3) -> None:
    """Step while re-sending the current targets (no timeout)."""
    for _ in range(round(seconds / 0.03)):
        sim.set_targets(sim.targets())
        sim.set_wheels(0.0, 0.0)
        sim.run(0.03)


@pytest.fixture()
def sim(cfg: ChariotConfig):  # noqa: ANN201
    world = ChariotSim(cfg.robot, SimParams(target_timeout=0.2))
    yield world
    world.close()


def test_nan_targets_are_ignored(sim: ChariotSim) -> None:
    settle(sim)
    before = sim.targets()
    bad = [FootTarget(x=math.nan, y=t.y, z=t.z) for t in before]
    report = sim.set_targets(bad)
    assert set(report.ignored) == {'fl', 'fr', 'hl', 'hr'}
    assert sim.targets() == before
    sim.run(0.1)
    assert all(math.isfinite(v) for v in sim.joints().position)


def test_targets_just_outside_clamped_far_ones_rejected(
        sim: ChariotSim, cfg: ChariotConfig) -> None:
    """The bridge's bounds (chariot_model.motion_limits): clamp near, reject far or fast."""
    settle(sim)
    before = sim.targets()
    near = []
    for leg, t in zip(cfg.robot.legs, before, strict=True):
        ws = leg.workspace
        r = math.hypot(t.x - ws.base_x, t.y - ws.base_y)
        scale = (ws.r_max + 0.03) / r
        near.append(FootTarget(x=ws.base_x + (t.x - ws.base_x) * scale,
                               y=ws.base_y + (t.y - ws.base_y) * scale, z=t.z))
    report = sim.set_targets(near)
    assert set(report.clamped) == {'fl', 'fr', 'hl', 'hr'}
    assert all('outside the workspace: clamped' in c for c in report.causes)
    for leg, target in zip(cfg.robot.legs, sim.targets(), strict=True):
        assert leg.workspace.contains(target.x, target.y, tol=1e-6)
    held = sim.targets()
    far = [FootTarget(x=3.0 * t.x, y=3.0 * t.y, z=t.z) for t in before]
    fast = [FootTarget(x=t.x, y=t.y, z=t.z, vx=1e6) for t in before]
    for bad, cause in ((far, 'reject beyond'), (fast, 'foot speed')):
        report = sim.set_targets(bad)
        assert set(report.ignored) == {'fl', 'fr', 'hl', 'hr'}
        assert all(cause in c for c in report.causes), report.causes
        assert sim.targets() == held
    sim.run(0.3)
    assert sim.base().tilt < TILT_BOUND


def test_missing_inputs_hold_legs_and_stop_wheels(sim: ChariotSim) -> None:
    settle(sim)
    sim.set_targets(sim.targets())
    sim.set_wheels(0.3, 0.0)
    sim.run(0.1)
    assert not sim.holding and not sim.wheels_stopped()
    sim.run(0.5)     # past the 0.2 s timeout
    assert sim.holding and sim.wheels_stopped()
    x0 = sim.base().position[0]
    sim.run(0.5)
    assert abs(sim.base().position[0] - x0) < 0.02
    wheels = sim.joints().velocity[-2:]
    assert all(abs(w) < 0.1 for w in wheels)


def test_grounded_from_targets(cfg: ChariotConfig) -> None:
    robot = cfg.robot

    def at(height: float, vz: float) -> FootTarget:
        return FootTarget.from_height(0.5, 0.5, height, 0.0, 0.0, vz, robot)

    assert grounded(at(0.0, 0.0), robot)           # support
    assert grounded(at(0.1, -0.5), robot)          # place
    assert not grounded(at(0.05, 0.5), robot)      # lift
    assert not grounded(at(0.15, 0.0), robot)      # swing


def test_scenario_cli_pybullet_engine(tmp_path: Path) -> None:
    out = tmp_path / 'run'
    code = scenario_main(['--engine', 'pybullet', '--gait', 'free', '--profile', 'paper-fig7',
                          '--duration', '1.5', '--out', str(out)])
    assert code == 0
    for name in ('summary.json', 'trace.csv', 'velocity.png', 'foot_positions.png',
                 'cog_trace.png', 'robot.png'):
        assert (out / name).stat().st_size > 0, name
    summary = json.loads((out / 'summary.json').read_text(encoding='utf-8'))
    assert summary['engine'] == 'pybullet'
    assert summary['final_pose']['x'] > 0.1
    assert summary['workspace_tolerance_m'] == 0.01      # measured feet
    assert summary['workspace_violations'] == 0


def step_peak(sim: ChariotSim, cfg: ChariotConfig) -> float:
    """Step leg fl's target 20 cm out and 10 cm up; return the peak leg joint speed [rad/s]."""
    settle(sim)
    targets = list(sim.targets())
    ws = cfg.robot.legs[0].workspace
    t = targets[0]
    scale = ws.r_max / math.hypot(t.x - ws.base_x, t.y - ws.base_y)
    targets[0] = FootTarget(x=ws.base_x + (t.x - ws.base_x) * scale,
                            y=ws.base_y + (t.y - ws.base_y) * scale, z=t.z + 0.1)
    peak = 0.0
    for _ in range(20):
        sim.set_targets(targets)
        for _ in range(30):
            sim.step()
            joints = sim.joints()
            peak = max([peak] + [abs(v) for n, v in zip(joints.names, joints.velocity,
                                                        strict=True)
                                 if not n.startswith('wheel')])
    return peak


def test_a_target_step_is_speed_limited(sim: ChariotSim, cfg: ChariotConfig) -> None:
    """The shared joint-reference tracker (motion_limits.track) bounds the sim's legs too."""
    bounded = step_peak(sim, cfg)
    fast_robot = replace(cfg.robot, joint_speed_max=(1e3, 1e3, 1e3, 1e3),
                         joint_accel_max=(1e7, 1e7, 1e7))
    free = ChariotSim(fast_robot, SimParams(target_timeout=0.2))
    try:
        unbounded = step_peak(free, cfg)
    finally:
        free.close()
    limit = max(sim.limits.joint_speed)
    print(f'sim, 20 cm target step: peak leg joint speed {bounded:.2f} rad/s with the '
          f'{limit} rad/s limit, {unbounded:.2f} rad/s without')
    assert bounded < 0.75 * unbounded
    assert bounded <= 1.5 * limit
    assert sim.base().tilt < TILT_BOUND
