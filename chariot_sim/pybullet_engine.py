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
from chariot_gait.gait import FreeGait, GaitOutput
from chariot_model.feet import FootTarget
from chariot_model.geometry import RobotGeometry
from chariot_sim.engine import EngineStep
from chariot_sim.params import SimParams
from chariot_sim.physics import BaseState, ChariotSim


def foot_targets(out: GaitOutput, robot: RobotGeometry) -> list[FootTarget]:
    """Turn a gait output into foot targets: exactly what the gait node's foot_targets carry."""
    return [FootTarget.from_height(leg.x, leg.y, leg.z, leg.vx, leg.vy, leg.vz, robot)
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
        robot = self.config.robot
        self.sim.set_targets(foot_targets(out, robot))
        self.sim.set_wheels(out.v, out.omega)
        for _ in range(max(1, round(dt / self.sim.params.physics_dt))):
            self.sim.step()
            self.body_touched = self.body_touched or self.sim.body_ground_contact()
        base = self.sim.base()
        self.max_tilt = max(self.max_tilt, base.tilt)
        feet = self.sim.foot_positions()
        legs = tuple(leg._replace(x=fx, y=fy, z=fz - robot.ground_z)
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
