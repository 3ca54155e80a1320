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
The ``pybullet`` scenario engine: the gait library and the physics in one process, no ROS.

Each engine step runs one gait cycle, hands its foot targets and restricted velocity to
:class:`chariot_sim.physics.ChariotSim` exactly as the ROS sim node would (same kinematics and
joint control), and steps the physics ``round(dt / physics_dt)`` times.  The recorded state
comes from the physics: the body pose from the simulated base, the feet from the simulated
foot links in the body frame (``z`` above the nominal ground plane ``-wheel_radius``).
"""

from __future__ import annotations

from pathlib import Path

from chariot_gait.config import ChariotConfig
from chariot_gait.gait import FreeGait, GaitOutput, Phase
from chariot_sim.engine import EngineStep
from chariot_sim.physics import BaseState, ChariotSim, FootTarget, SimParams

GROUNDED = (Phase.PLACE, Phase.SUPPORT)


def foot_targets(out: GaitOutput, wheel_radius: float) -> list[FootTarget]:
    """Turn a gait output into the sim's foot targets (what foot_targets carries)."""
    return [FootTarget(x=leg.x, y=leg.y, z=leg.z - wheel_radius, vx=leg.vx, vy=leg.vy,
                       vz=leg.vz, grounded=leg.phase in GROUNDED)
            for leg in out.legs]


class PyBulletEngine:
    """Gait + PyBullet physics; the scenario runner's ``pybullet`` engine."""

    name = 'pybullet'

    def __init__(self, config: ChariotConfig, gait_name: str,
                 params: SimParams | None = None) -> None:
        """Build the gait ``gait_name`` of ``config`` and the simulated robot."""
        self.config = config
        self.gait = FreeGait(config.robot, config.swing, config.gait(gait_name))
        self.sim = ChariotSim(config.robot, params or SimParams())
        self.max_tilt = 0.0            # [rad] largest body tilt seen
        self.body_touched = False      # the body box touched the ground
        self.last_output: GaitOutput | None = None   # the gait's own output (the targets)

    def step(self, cmd_v: float, cmd_omega: float, dt: float) -> EngineStep:
        """Run one gait cycle and ``dt`` of physics; report the simulated state."""
        out = self.gait.step(cmd_v, cmd_omega, dt)
        self.last_output = out
        radius = self.config.robot.wheel_radius
        self.sim.set_targets(foot_targets(out, radius))
        self.sim.set_wheels(out.v, out.omega)
        for _ in range(max(1, round(dt / self.sim.params.physics_dt))):
            self.sim.step()
            self.body_touched = self.body_touched or self.sim.body_ground_contact()
        base = self.sim.base()
        self.max_tilt = max(self.max_tilt, base.tilt)
        feet = self.sim.foot_positions()
        legs = tuple(leg._replace(x=fx, y=fy, z=fz + radius)
                     for leg, (fx, fy, fz) in zip(out.legs, feet, strict=True))
        return EngineStep(gait=out._replace(legs=legs), x=base.position[0],
                          y=base.position[1], yaw=base.yaw)

    def base(self) -> BaseState:
        """Ground-truth state of the simulated body."""
        return self.sim.base()

    def write_outputs(self, out: Path) -> list[Path]:
        """Write robot.png (PyBullet TinyRenderer image of the robot now) into ``out``."""
        import matplotlib
        matplotlib.use('Agg')
        from matplotlib import pyplot
        path = out / 'robot.png'
        pyplot.imsave(path, self.sim.render())
        return [path]

    def close(self) -> None:
        """Disconnect the physics."""
        self.sim.close()
