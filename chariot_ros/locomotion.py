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
The locomotion mode over ROS: the gait node's ``locomotion_mode`` and the robot's report.

Both sides run the one ROS-free mode machine (:class:`chariot_model.modes.ModeMachine`):

- the gait node's answers ``~/wheel_mode`` and the joystick button and publishes its mode on
  ``locomotion_mode`` (std_msgs/String: ``leg_wheel`` | ``to_wheel`` | ``wheel`` |
  ``to_leg_wheel``; reliable, transient local, depth 1: :data:`LOCOMOTION_QOS`);
- the robot's (the sim node's :class:`chariot_sim.wheel_mode.WheelModeDriver`; the bridge's
  on the robot) follows ``locomotion_mode`` as its requests (:func:`requested_mode`), does the
  work of each phase on what it measures, runs the kickstand locally (a fault never waits for
  the gait node), and reports on ``locomotion_state`` (diagnostic_msgs/DiagnosticStatus,
  :class:`RobotReport`): its mode, phase, latched fault and the machine's inputs it measured
  (speed, feet down, legs tucked);
- a latched fault is cleared by the gait node's ``~/clear_fault`` (std_srvs/Trigger): in the
  hold it asks the robot's ``locomotion_clear_fault`` (std_srvs/Trigger,
  :data:`CLEAR_FAULT_SERVICE`) first and clears its own fault only when the robot cleared
  its (:func:`clear_refusal`, :func:`cleared`), so the two never disagree on a fault.  A
  command with an answer is a service, not a message on the ``locomotion_mode`` state topic.

The gait node steps its machine on the robot's measured inputs (:func:`mirror_inputs`), so the
two advance on the same conditions; the robot's latched fault reaches the gait node's
machine as its fault (kickstand, then the leg-wheel hold).  Imports rclpy message types and
:mod:`chariot_model`.
"""

from __future__ import annotations

import math
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from chariot_model.balance import tucked_positions
from chariot_model.feet import FootTarget, stance
from chariot_model.geometry import RobotGeometry
from chariot_model.kinematics import robot_kinematics
from chariot_model.modes import Decision, Mode, ModeInputs, ModeMachine, ModeParams, Phase
from chariot_model.wheel_driver import RobotReport

LOCOMOTION_TOPIC = 'locomotion_mode'
STATE_TOPIC = 'locomotion_state'
# The robot's service (std_srvs/Trigger) that clears its machine's latched fault in the hold.
CLEAR_FAULT_SERVICE = 'locomotion_clear_fault'
STATE_NAME = 'locomotion'
LOCOMOTION_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
# The phases with the legs tucked (the rest of wheel mode's phases: legs at the stance).
TUCKED_PHASES = (Phase.UNLOAD, Phase.LIFT, Phase.BALANCE, Phase.SLOW)
# A transition's mode and the mode it ends in: the robot may be one ahead of the gait node.
AHEAD = {Mode.TO_WHEEL: Mode.WHEEL, Mode.TO_LEG_WHEEL: Mode.LEG_WHEEL}
# The machine's paths (chariot_model.modes.TRANSITIONS): a robot further along one than the
# gait node has met the condition that ends the gait node's phase (which may have held only
# for a moment: the feet leave the ground as soon as the robot unloads).
PATHS = ((Phase.SETTLE, Phase.UNLOAD, Phase.LIFT, Phase.BALANCE),
         (Phase.SLOW, Phase.LOWER, Phase.SHARE, Phase.WALK),
         (Phase.KICKSTAND, Phase.HOLD))


def robot_past(robot: Phase, own: Phase) -> bool:
    """Whether the robot's phase lies beyond ``own`` on one of the machine's paths."""
    for path in PATHS:
        if robot in path and own in path:
            return path.index(robot) > path.index(own)
    return False


def requested_mode(name: str) -> str | None:
    """Return the mode a robot asks its machine for when ``locomotion_mode`` says ``name``."""
    if name in (Mode.TO_WHEEL.value, Mode.WHEEL.value):
        return Mode.WHEEL.value
    if name in (Mode.TO_LEG_WHEEL.value, Mode.LEG_WHEEL.value):
        return Mode.LEG_WHEEL.value
    return None


def _flag(value: bool) -> str:
    return 'true' if value else 'false'


def report_status(report: RobotReport) -> DiagnosticStatus:
    """Build the ``locomotion_state`` message of ``report``."""
    level = DiagnosticStatus.OK
    if report.fault is not None:
        level = DiagnosticStatus.WARN
    elif not report.available:
        level = DiagnosticStatus.WARN
    values = {'mode': report.mode.value, 'phase': report.phase.value,
              'fault': report.fault or '', 'speed': '%.4f' % report.speed,
              'feet_down': _flag(report.feet_down), 'legs_tucked': _flag(report.legs_tucked),
              'still': _flag(report.still),
              'pitch_deg': '%.3f' % math.degrees(report.pitch),
              'available': _flag(report.available), 'note': report.note}
    message = report.fault or report.note or report.phase.value
    return DiagnosticStatus(level=level, name=STATE_NAME, message=message,
                            hardware_id='chariot',
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])


def report_of(msg: DiagnosticStatus) -> RobotReport | None:
    """Read a ``locomotion_state`` message; None when it is not one (malformed)."""
    values = {kv.key: kv.value for kv in msg.values}
    try:
        phase = Phase(values['phase'])
        speed = float(values['speed'])
        pitch = math.radians(float(values['pitch_deg']))
    except (KeyError, ValueError):
        return None
    if not (math.isfinite(speed) and math.isfinite(pitch)):
        return None
    return RobotReport(phase=phase, fault=values.get('fault') or None, speed=speed,
                       feet_down=values.get('feet_down') == 'true',
                       legs_tucked=values.get('legs_tucked') == 'true',
                       still=values.get('still', 'true') == 'true', pitch=pitch,
                       available=values.get('available', 'true') == 'true',
                       note=values.get('note', ''))


def mirror_inputs(report: RobotReport | None, own: Phase, swinging: bool, active: bool,
                  speed: float, silent: str | None) -> ModeInputs:
    """
    Return the gait node's machine inputs: the robot's measured ones.

    ``report`` None (none, or stale): nothing is down or tucked, the gait node's ``speed``,
    and in a balancing phase the fault ``silent`` (the robot no longer reports).  A robot that
    has not followed into the gait node's transition yet (its mode neither the gait node's
    nor the one the transition ends in) measures nothing for it: the transition waits (and
    times out as the machine says; both count as swinging, so that settle's grace, meant for
    a foot out of its leg's reach, never unloads a robot that is not there or not settling);
    a robot further along the path (:func:`robot_past`) has met the condition of the gait
    node's phase: feet down, legs tucked, stopped.

    ``settle`` is the robot's to end: the gait node leaves it only once the robot did.  Past
    settle the gait node's ``foot_targets`` carry the tucked pose, and a robot still settling
    follows them: ended on the robot's reported feet (which flicker as the feet land) ahead of
    the robot's own settle, the robot had its legs drawn to the tuck by the targets, took
    them for a swing and timed out in settle while the gait node, hearing those legs tucked,
    went on to ``wheel``.
    """
    if report is None:         # (swinging: settle's grace is for a foot out of reach only)
        return ModeInputs(speed=speed, feet_down=False, swinging=True, legs_tucked=False,
                          active=False, fault=silent if own.balancing else None)
    follows = report.mode is own.mode or report.mode is AHEAD.get(own.mode)
    past = robot_past(report.phase, own)
    if own is Phase.SETTLE and not past:      # the robot settles first (or does not follow)
        return ModeInputs(speed=report.speed, feet_down=False, swinging=True,
                          legs_tucked=False, still=report.still,
                          active=active and report.available, fault=report.fault)
    return ModeInputs(speed=0.0 if past else report.speed,
                      feet_down=(report.feet_down and follows) or past,
                      swinging=swinging or not (follows or past),
                      legs_tucked=(report.legs_tucked and follows) or past,
                      still=report.still or past, active=active and report.available,
                      fault=report.fault)


def clear_refusal(machine: ModeMachine) -> Decision | None:
    """Return why the gait node's machine cannot have its fault cleared now (None: it can)."""
    if machine.fault is not None and machine.phase is not Phase.HOLD:
        return Decision(False, f'not in the hold ({machine.phase.value}): the kickstand is '
                        f'still catching the body ({machine.fault})')
    return None


def cleared(machine: ModeMachine, robot_ok: bool, robot_message: str) -> Decision:
    """Clear the gait node's fault after the robot answered ``locomotion_clear_fault``."""
    if not robot_ok:
        return Decision(False, f'the robot refused: {robot_message}; nothing cleared')
    own = machine.clear_fault()
    return Decision(own.accepted, f'{own.reason}; robot: {robot_message}')


def log_decision(logger: Any, what: str, decision: Decision) -> None:
    """
    Log ``decision``'s reason: info when accepted, a warning when refused.

    Two call sites: rclpy's logger refuses one call site logging at two severities
    (``ValueError: Logger severity cannot be changed between calls``).
    """
    if decision.accepted:
        logger.info(f'{what}: {decision.reason}')
    else:
        logger.warning(f'{what}: {decision.reason}')


def answer_trigger(decision: Decision, response: Any) -> Any:
    """Fill a std_srvs/Trigger response from ``decision``."""
    response.success = decision.accepted
    response.message = decision.reason
    return response


def wheel_mode_feet(robot: RobotGeometry,
                    params: ModeParams) -> tuple[list[FootTarget], list[FootTarget]]:
    """
    Return the foot targets (base_link contact points) of the tucked pose and of the stance.

    The tucked pose is the joint pose the robot's driver moves the legs to (every leg at its
    stance yaw, ``tuck_hip``, ``tuck_knee``: :func:`chariot_model.balance.tucked_positions`)
    through the forward kinematics, less the foot radius (the kinematics reach the sphere's
    centre); the stance is :func:`chariot_model.feet.stance`, where the lowering lands.
    """
    positions = tucked_positions(robot, params.tuck_hip, params.tuck_knee)
    tucked = []
    for kin in robot_kinematics(robot):
        x, y, z = kin.forward([positions[name] for name in kin.joint_names])
        tucked.append(FootTarget(x, y, z - robot.foot_radius))
    return tucked, list(stance(robot))


class JoyToggle:
    """The press edge of one joystick button (sensor_msgs/Joy ``buttons``)."""

    def __init__(self, button: int) -> None:
        """Watch button index ``button`` (< 0: off)."""
        self.button = button
        self._down = False

    def pressed(self, buttons: list[int]) -> bool:
        """Whether this message presses the button (released before, pressed now)."""
        if self.button < 0 or self.button >= len(buttons):
            return False
        down = buttons[self.button] != 0
        edge = down and not self._down
        self._down = down
        return edge
