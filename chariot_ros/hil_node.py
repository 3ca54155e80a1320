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
``chariot-hil``: the PyBullet robot behind emulated boards and ``hw_bridge``, in one process.

The whole chain of the robot runs here: gait node -> ``hw_bridge`` -> CAN (a python-can
``virtual`` bus) -> emulated boards (:mod:`chariot_hw.emulator`) -> PyBullet
(:meth:`chariot_sim.physics.ChariotSim.step_torques`).  Two nodes, together exposing the
topics of :mod:`chariot_ros.sim_node`:

- ``hw_bridge`` (:class:`chariot_ros.bridge_node.BridgeNode`, as on the robot): subscribes
  ``foot_targets`` and ``cmd_vel_limited``, publishes ``joint_states`` (from the encoder
  counts on the bus) and its ``/diagnostics``; its wheel odometry goes to ``wheel_odom``
  (remapped), so that ``odom`` means what it means with the sim node;
- ``sim`` (:class:`HilNode`, the physics and the boards): publishes ``odom`` (ground truth,
  ``odom`` -> ``base_link``, also on ``/tf`` as the sim node; the bridge's TF is off here),
  ``robot_description`` (transient local), ``/diagnostics``, ``imu/data`` (the IMU model of
  the sim node, :mod:`chariot_model.imu`, on the HIL clock: the bridge subscribes it over DDS
  as on the robot; released and published in the HIL thread, so no executor stall delays it)
  ``~/ground_truth`` (:mod:`chariot_ros.sim_outputs`: the physics' tilt and body contact)
  and, with ``use_sim_time``, ``/clock`` (HIL time); sampled in the HIL thread, published
  from the executor (woken by a guard condition); subscribes ``~/inject_fault``
  (std_msgs/String, ``/sim/inject_fault``: the commands of :mod:`chariot_hw.injection`, e.g.
  ``silent fl``, ``clear all``, and the IMU's ``imu silent``, ``imu nan``, ``clear imu``,
  applied to the samples published on ``imu/data`` (:class:`chariot_hw.injection.ImuFault`);
  a malformed one is logged and ignored).

Physics and boards step in lockstep in a thread of their own (:class:`Hil`): every
``physics_dt`` of the HIL clock the physics advances one step under the torques the boards
apply, then the boards answer the commands received (feedback with the encoder counts of the
simulated joints), run their watchdog and send their heartbeats, all on the HIL clock.  The
thread is paced to ``real_time_factor`` (at most 1) times the wall clock; when it falls behind
by more than a control period it drops the lag instead of catching up in a burst
(``lag_resets`` on /diagnostics).  With ``lockstep`` (default) the bridge's controller and
control loop run on the HIL clock as well (:meth:`Hil.loop_sleep`): the physics waits at each
control deadline until the loop has run that cycle, so every ``control_period`` of physics
gets one cycle, as on the robot's real-time computer, whatever this machine's scheduling.

The robot powers up in the home pose (the boards count from zero there, docs/hardware.md):
the physics is held in that pose until the bridge first enables a driver.  All nodes exist
before the bridge is configured and activated (``autostart``, true by default here), since
creating a node stalls the other threads of the interpreter.  ``wheel_mode_physics`` (the sim
node's: round wheels, no default damping) gives the physics wheel mode, which ``hw_bridge``
balances from the ``imu/data`` it receives over DDS (test/test_wheel_mode_hil.py).
Parameters: the ``sim:`` and
``hw_bridge:`` sections of ``config/chariot3.yaml`` and the shared ``robot.*`` geometry;
``can_interface`` / ``can_channel`` are forced to the virtual bus.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
import sys
from typing import Any

import can
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

from chariot_hil.lockstep import Hil
from chariot_hw.injection import ImuFault, InjectionError
from chariot_model.feet import home_pose
from chariot_model.frames import (frames_from_params, ODOM_COVARIANCE_PARAMETERS,
                                  ODOM_FRAME_PARAMETERS)
from chariot_model.geometry import robot_from_params, ROBOT_PARAMETERS
from chariot_model.imu import (check_rate, imu_from_params, IMU_PARAMETERS, ImuModel,
                               ImuSample)
from chariot_model.schema import nest, ParamSpec
from chariot_ros.bridge_node import BridgeNode
from chariot_ros.params import declare_all
from chariot_ros.process import ros_process
from chariot_ros.sim_outputs import SimOutputs
from chariot_sim.params import sim_from_params, SIM_PARAMETERS
from chariot_sim.physics import BaseState, ChariotSim

NODE_NAME = 'sim'
CAN_CHANNEL = 'chariot-hil'
WHEEL_ODOM = 'wheel_odom'        # the bridge's wheel odometry; odom is the ground truth
HOME_TOLERANCE = 1e-3            # [rad] power-up pose against the bridge's home pose

# The sim node's parameters that mean the same here (the others are its own joint control).
SHARED_SIM_PARAMETERS = ('physics_dt', 'terrain', 'terrain_seed', 'rough_height', 'rough_cell',
                         'solver_iterations', 'friction', 'publish_period',
                         'diagnostics_period', 'wheel_mode_physics') + tuple(
                             spec.name for spec in IMU_PARAMETERS + ODOM_FRAME_PARAMETERS
                             + ODOM_COVARIANCE_PARAMETERS)
HIL_PARAMETERS: tuple[ParamSpec, ...] = tuple(
    s for s in SIM_PARAMETERS if s.name in SHARED_SIM_PARAMETERS) + (
    ParamSpec('real_time_factor', 1.0, '[-] HIL time over the wall clock, at most 1',
              0.05, 1.0, True),
    ParamSpec('lockstep', True, "run the bridge's controller and control loop on the HIL "
              'clock, one cycle per control_period of physics (false: on the wall clock, as '
              "on the robot, exposed to this machine's scheduling)", read_only=True),
    ParamSpec('autostart', True, 'configure and activate hw_bridge at start-up', read_only=True),
    ParamSpec('board_timeout', 0.1, '[s] watchdog of the emulated boards on the HIL clock '
              '(firmware: hw_bridge.board_timeout, 0.02; more here because physics, boards, '
              'bridge and executor share one interpreter)', 0.005, 1.0, True),
)


@dataclass(frozen=True)
class HilSample:
    """What the node publishes, read in the HIL thread (PyBullet is not thread-safe)."""

    t: float                          # [s] HIL time
    physics_t: float                  # [s] physics time (held before the first enable)
    base: BaseState
    feet_in_contact: int
    enabled: tuple[str, ...]
    faulted: tuple[str, ...]
    released: bool
    commands: int
    measured_rtf: float
    lag_resets: int
    lockstep_timeouts: int
    body_contacts: int                # physics steps with the body on the ground


class HilNode(Node):
    """The node ``sim`` of chariot-hil: physics and boards (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        """Declare and validate the parameters, build the world, create the topics."""
        super().__init__(NODE_NAME, **kwargs)
        shared = declare_all(self, ROBOT_PARAMETERS)   # the shared geometry, as the other nodes
        values = declare_all(self, HIL_PARAMETERS)
        self.robot = robot_from_params(nest(shared))
        self.params = sim_from_params({k: values[k] for k in SHARED_SIM_PARAMETERS})
        self.rtf = float(values['real_time_factor'])
        self.lockstep = bool(values['lockstep'])
        self.autostart = bool(values['autostart'])
        self.board_timeout = float(values['board_timeout'])
        self.publish_every = max(1, round(float(values['publish_period'])
                                          / self.params.physics_dt))
        self.diagnostics_every = max(1, round(float(values['diagnostics_period'])
                                              / self.params.physics_dt))
        imu = imu_from_params(values)
        check_rate(imu, self.params.physics_dt)
        self.imu = ImuModel(imu, self.robot.imu_offset)
        self.sim = ChariotSim(self.robot, self.params)
        self.hil: Hil | None = None
        self._bus: can.BusABC | None = None
        self.outputs = SimOutputs(self, self.sim.urdf, self.sim.base().position,
                                  frames_from_params(values))
        self._sample: HilSample | None = None       # the latest, swapped in by the HIL thread
        self._diagnostics_due = False
        self._wake = self.create_guard_condition(self._publish_sample)
        self.imu_fault = ImuFault()       # the injected IMU fault (read by the HIL thread)
        self.body_contacts = 0            # physics steps with the body on the ground
        self.create_subscription(String, '~/inject_fault', self._on_inject, 10)
        self.injected = 0                 # fault commands applied

    def _on_inject(self, msg: String) -> None:
        """Apply a fault-injection command to the emulated boards (malformed: logged)."""
        if self.hil is None:
            self.get_logger().warning(f'inject_fault {msg.data!r} ignored: no boards yet')
            return
        try:
            injection = self.hil.inject(msg.data)
        except InjectionError as exc:
            self.get_logger().error(f'inject_fault {msg.data!r} ignored: {exc}')
            return
        self.imu_fault.apply(injection)   # the IMU's part (the boards': Hil.inject)
        self.injected += 1
        self.get_logger().warning(f'inject_fault: {injection} at HIL time '
                                  f'{self.hil.clock.t:.3f} s')

    def attach(self, bridge: BridgeNode) -> Hil:
        """Put the emulated boards of the bridge's configuration on its (virtual) bus."""
        cfg = replace(bridge.config, board_timeout=self.board_timeout)
        self._bus = can.Bus(interface='virtual', channel=cfg.can_channel)
        self.hil = Hil(self.sim, cfg, self._bus, self.rtf, self._after_step)
        if self.lockstep:
            bridge.set_timebase(self.hil.clock, self.hil.loop_sleep)
        expected = home_pose(bridge.robot)
        worst = max(abs(self.hil.home[name] - q) for name, q in expected.items())
        if worst > HOME_TOLERANCE:
            self.get_logger().warning(f'the power-up pose differs from the bridge home pose by '
                                      f'{worst:.4f} rad (robot.foot_radius?): encoders offset')
        self.get_logger().info(
            f'chariot-hil: {len(cfg.boards)} emulated boards on virtual:{cfg.can_channel}, '
            f'physics {self.params.physics_dt * 1e3:g} ms, board_timeout '
            f'{cfg.board_timeout * 1e3:g} ms, real_time_factor {self.rtf:g}, '
            f'lockstep {self.lockstep}, use_sim_time {self.outputs.sim_time}')
        return self.hil

    # -- outputs: sampled in the HIL thread, published by the executor --------------------

    def _after_step(self, steps: int) -> None:
        """
        Release the IMU samples and the sample to publish (the HIL thread, every step).

        Once the context is shut down (Ctrl-C or SIGTERM: rclpy's signal handler shuts it down
        before ``main``'s ``finally`` stops this thread) the physics steps on, so that the
        boards still take the bridge's last commands, and nothing is published: an rcl call on
        a shut-down context raises.  The shutdown can also come between the check and the call
        (another thread): its RCLError is dropped only when the context is no longer ok.
        """
        hil = self.hil
        assert hil is not None
        released = self.imu_fault.filter(self.imu.update(hil.clock.t, self.sim.body_state))
        self.body_contacts += self.sim.body_ground_contact()
        if not self.context.ok():
            return
        try:
            self._release(steps, hil.clock.t, released)
        except RCLError:
            if self.context.ok():
                raise

    def _release(self, steps: int, t: float, released: list[ImuSample]) -> None:
        if released:      # published from this thread: no wait for the executor (rcl_publish
            self.outputs.publish_imu(t, released)    # is thread-safe)
        diagnostics = steps % self.diagnostics_every == 0
        if steps % self.publish_every == 0 or diagnostics:
            self._sample = self.take_sample()
            self._diagnostics_due = self._diagnostics_due or diagnostics
            self._wake.trigger()

    def take_sample(self) -> HilSample:
        """Read what is published from the physics and the boards (the HIL thread)."""
        hil = self.hil
        assert hil is not None
        enabled, faulted = hil.board_summary()
        return HilSample(t=hil.clock.t, physics_t=self.sim.t, base=self.sim.base(),
                         feet_in_contact=sum(self.sim.foot_contacts()),
                         enabled=tuple(enabled), faulted=tuple(faulted),
                         released=hil.plant.released,
                         commands=sum(b.commands for b in hil.emulator.boards.values()),
                         measured_rtf=hil.measured_rtf, lag_resets=hil.lag_resets,
                         lockstep_timeouts=hil.lockstep_timeouts,
                         body_contacts=self.body_contacts)

    def _publish_sample(self) -> None:
        sample = self._sample
        if sample is None:
            return
        self.outputs.publish_state(sample.t, sample.base)
        self.outputs.publish_ground_truth(sample.t, sample.base, sample.body_contacts)
        if self._diagnostics_due:
            self._diagnostics_due = False
            self.publish_diagnostics(sample)

    def publish_diagnostics(self, sample: HilSample) -> None:
        """Publish the physics' and the emulated boards' status on /diagnostics."""
        status = DiagnosticStatus(name=f'{NODE_NAME}: physics',
                                  hardware_id='pybullet + emulated boards (chariot-hil)')
        if sample.faulted:
            status.level = DiagnosticStatus.WARN
            status.message = 'boards in fault: ' + ', '.join(sample.faulted)
        elif not sample.released:
            status.level = DiagnosticStatus.WARN
            status.message = 'held in the power-up pose until the drivers are enabled'
        else:
            status.level = DiagnosticStatus.OK
            status.message = 'running'
        values = {'hil_time': f'{sample.t:.3f}', 'physics_time': f'{sample.physics_t:.3f}',
                  'real_time_factor': f'{self.rtf:g}',
                  'measured_real_time_factor': f'{sample.measured_rtf:.2f}',
                  'lag_resets': str(sample.lag_resets), 'lockstep': str(self.lockstep),
                  'lockstep_timeouts': str(sample.lockstep_timeouts),
                  'terrain': self.params.terrain,
                  'tilt_deg': f'{math.degrees(sample.base.tilt):.2f}',
                  'feet_in_contact': str(sample.feet_in_contact),
                  'boards_enabled': ' '.join(sample.enabled) or 'none',
                  'board_timeout_ms': f'{self.board_timeout * 1e3:g}',
                  'board_commands': str(sample.commands),
                  'imu_rate_hz': f'{self.imu.params.rate_hz:g}',
                  'imu_published': str(self.outputs.imu_published),
                  'imu_fault': self.imu_fault.fault or 'none',
                  'faults_injected': str(self.injected)}
        self.outputs.publish_status(sample.t, status, values)

    def stop(self) -> None:
        """Stop the HIL thread (the bridge first: it leaves the boards disabled)."""
        if self.hil is not None:
            self.hil.stop()

    def destroy_node(self) -> None:
        """Stop the thread, close the bus and the physics, then destroy the node."""
        self.stop()
        if self._bus is not None:
            self._bus.shutdown()
            self._bus = None
        self.sim.close()
        super().destroy_node()


def bridge_overrides(channel: str = CAN_CHANNEL) -> list[Parameter]:
    """
    Return the bridge parameters chariot-hil forces: the virtual bus, no autostart yet.

    The bridge's TF is off: its wheel odometry goes to ``wheel_odom``, and ``sim`` broadcasts
    the ground truth as ``odom`` -> ``base_link`` (one parent per frame on /tf).  The control
    loop is a thread of this process (``loop_process`` off): the emulated boards' virtual bus
    is this process's.
    """
    return [Parameter('can_interface', value='virtual'), Parameter('can_channel', value=channel),
            Parameter('autostart', value=False), Parameter('enable_odom_tf', value=False),
            Parameter('loop_process', value=False)]


def start_bridge(bridge: BridgeNode) -> bool:
    """Configure and activate the bridge; tell whether it is active."""
    if bridge.trigger_configure() != TransitionCallbackReturn.SUCCESS:
        return False
    return bridge.trigger_activate() == TransitionCallbackReturn.SUCCESS


def main(args: list[str] | None = None) -> int:
    """Run chariot-hil until shut down; exit code 1 for invalid parameters or no bridge."""
    with ros_process(NODE_NAME, args) as status:
        hil_node: HilNode | None = None
        bridge: BridgeNode | None = None
        executor = SingleThreadedExecutor()
        try:
            hil_node = HilNode()
            bridge = BridgeNode(parameter_overrides=bridge_overrides(),
                                cli_args=['--ros-args', '-r', f'odom:={WHEEL_ODOM}'])
            hil = hil_node.attach(bridge)
            executor.add_node(hil_node)
            executor.add_node(bridge)
            hil.start()             # every node exists: nothing stalls the boards from here
            if hil_node.autostart and not start_bridge(bridge):
                status.code = 1
            else:
                executor.spin()
        finally:
            if bridge is not None:
                bridge.shutdown_bridge()
            if hil_node is not None:
                hil_node.stop()
            if bridge is not None:
                bridge.destroy_node()
            if hil_node is not None:
                hil_node.destroy_node()
            executor.shutdown()
    return status.code


if __name__ == '__main__':
    sys.exit(main())
