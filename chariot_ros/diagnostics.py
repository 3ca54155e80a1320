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


"""DiagnosticArray messages of the gait node: per-cycle ``gait_state`` and the summary."""

from __future__ import annotations

from dataclasses import dataclass
import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from chariot_gait.gait import GaitOutput

HARDWARE_ID = 'chariot'


def fmt(value: float) -> str:
    """Format a number for a KeyValue (``inf`` and ``nan`` spelled out)."""
    return '%.6g' % value


def _kv(key: str, value: str) -> KeyValue:
    return KeyValue(key=key, value=value)


def mode_status(mode: str, phase: str, fault: str | None) -> DiagnosticStatus:
    """Build the ``locomotion`` status of ``gait_state``: the mode machine's mode, phase, fault."""
    return DiagnosticStatus(
        level=DiagnosticStatus.OK if fault is None else DiagnosticStatus.WARN,
        name='locomotion', hardware_id=HARDWARE_ID, message=mode,
        values=[_kv('mode', mode), _kv('phase', phase), _kv('fault', fault or '')])


def gait_state(out: GaitOutput, stamp: Time,
               mode: DiagnosticStatus | None = None) -> DiagnosticArray:
    """
    Build the ``gait_state`` message: one status per leg, one per group and one for the body.

    ``mode`` (:func:`mode_status`) comes last, when given.
    """
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    statuses = []
    for leg in out.legs:
        statuses.append(DiagnosticStatus(
            level=DiagnosticStatus.OK, name=f'leg {leg.name}', hardware_id=HARDWARE_ID,
            message=leg.phase.value,
            values=[_kv('phase', leg.phase.value), _kv('l_norm', fmt(leg.l_norm)),
                    _kv('t_m', fmt(leg.t_m)), _kv('t_r', fmt(leg.t_r)),
                    _kv('x', fmt(leg.x)), _kv('y', fmt(leg.y)), _kv('z', fmt(leg.z))]))
    for group in out.groups:
        statuses.append(DiagnosticStatus(
            level=DiagnosticStatus.OK, name=f'group {group.name}', hardware_id=HARDWARE_ID,
            message='restricting' if group.restricting else 'not restricting',
            values=[_kv('restricting', 'true' if group.restricting else 'false'),
                    _kv('legs', ' '.join(group.legs)),
                    _kv('swing_leg', group.swing_leg or ''),
                    _kv('speed_limit', fmt(group.speed_limit))]))
    statuses.append(DiagnosticStatus(
        level=DiagnosticStatus.OK, name='body', hardware_id=HARDWARE_ID,
        message='restricted' if out.scale < 1.0 and (out.cmd_v or out.cmd_omega) else 'free',
        values=[_kv('cmd_v', fmt(out.cmd_v)), _kv('cmd_omega', fmt(out.cmd_omega)),
                _kv('v', fmt(out.v)), _kv('omega', fmt(out.omega)),
                _kv('scale', fmt(out.scale)),
                _kv('stability_margin', fmt(out.stability_margin)),
                _kv('swing_count', str(out.swing_count)),
                _kv('guard_active', 'true' if out.guard_active else 'false')]))
    if mode is not None:
        statuses.append(mode)
    msg.status = statuses
    return msg


@dataclass(frozen=True)
class Summary:
    """Inputs of the ``/diagnostics`` summary of one reporting period."""

    command_age: float          # [s] since the last valid command (inf: none yet)
    timed_out: bool             # the target is ramping or at zero for lack of commands
    commanded: bool             # a valid command was ever received
    received: int               # totals since start-up
    rejected: int
    stale: int
    clamped: int
    restriction_active: bool    # the last cycle ran below the command
    overruns: int               # total cycles that started late (> 1.5 periods)
    errors: int                 # total failed gait steps
    new_rejected: int           # since the previous report
    new_overruns: int
    new_errors: int
    gait_type: str
    cycles: int
    clock_stalled: float = 0.0  # [s] of wall time the node clock stood while commands came
    time_jumps: int = 0         # backward clock jumps (sim restarts): command and gait reset
    target_publishers: int = 1  # publishers on foot_targets (more: another gait source)
    robot_publishers: int = 1   # publishers on locomotion_state (more: another robot)
    resyncs: int = 0            # gait restarts because the bridge left its safe state
    mode: str = 'leg_wheel'     # the locomotion mode (chariot_model.modes.Mode)
    phase: str = 'walk'         # the mode machine's phase
    mode_fault: str | None = None   # latched by the kickstand (the robot's fault)
    mode_refused: int = 0       # mode requests refused
    report_age: float = math.inf    # [s] since the robot's last locomotion_state (inf: none)


def summary_status(node_name: str, s: Summary) -> DiagnosticStatus:
    """Build the summary status: ERROR on failed steps, WARN on rejections/overruns/timeout."""
    level, message = DiagnosticStatus.OK, 'running'
    if s.target_publishers > 1:
        level, message = DiagnosticStatus.ERROR, (
            f'{s.target_publishers} publishers on foot_targets: another gait source')
    elif s.robot_publishers > 1:
        level, message = DiagnosticStatus.ERROR, (
            f'{s.robot_publishers} publishers on locomotion_state: another robot (wheel-mode '
            'requests refused)')
    elif s.clock_stalled > 0.0:
        level, message = DiagnosticStatus.WARN, (
            f'clock stopped for {s.clock_stalled:.1f} s while commands arrive (/clock '
            'not advancing?)')
    elif s.mode_fault is not None:
        level, message = DiagnosticStatus.WARN, (
            f'kickstand: {s.mode_fault}; the legs caught the body (leg-wheel hold)')
    elif s.new_errors:
        level, message = DiagnosticStatus.ERROR, f'{s.new_errors} gait steps failed'
    elif s.new_rejected:
        level, message = DiagnosticStatus.WARN, f'{s.new_rejected} commands rejected (NaN/Inf)'
    elif s.new_overruns:
        level, message = DiagnosticStatus.WARN, f'{s.new_overruns} cycle overruns'
    elif s.commanded and s.timed_out and s.mode == 'wheel':
        level, message = DiagnosticStatus.WARN, (
            'command timed out: stopping, balanced on the wheels (wheel mode; not a fault)')
    elif s.commanded and s.timed_out:
        level, message = DiagnosticStatus.WARN, 'command timed out, standing'
    elif not s.commanded:
        message = 'waiting for cmd_vel'
    age = s.command_age
    return DiagnosticStatus(
        level=level, name=f'{node_name}: gait', hardware_id=HARDWARE_ID, message=message,
        values=[_kv('command_age', fmt(age) if math.isfinite(age) else 'none'),
                _kv('command_timed_out', 'true' if s.timed_out else 'false'),
                _kv('inputs_received', str(s.received)),
                _kv('inputs_rejected', str(s.rejected)),
                _kv('inputs_stale', str(s.stale)),
                _kv('inputs_clamped', str(s.clamped)),
                _kv('restriction_active', 'true' if s.restriction_active else 'false'),
                _kv('cycle_overruns', str(s.overruns)),
                _kv('step_errors', str(s.errors)),
                _kv('cycles', str(s.cycles)),
                _kv('gait_type', s.gait_type),
                _kv('clock_stalled', fmt(s.clock_stalled)),
                _kv('time_jumps', str(s.time_jumps)),
                _kv('foot_targets_publishers', str(s.target_publishers)),
                _kv('bridge_resyncs', str(s.resyncs)),
                _kv('locomotion_mode', s.mode),
                _kv('locomotion_phase', s.phase),
                _kv('mode_fault', s.mode_fault or ''),
                _kv('mode_requests_refused', str(s.mode_refused)),
                _kv('robot_state_age', fmt(s.report_age) if math.isfinite(s.report_age)
                    else 'none'),
                _kv('robot_state_publishers', str(s.robot_publishers))])


def summary_array(status: DiagnosticStatus, stamp: Time) -> DiagnosticArray:
    """Wrap the summary status for ``/diagnostics``."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [status]
    return msg
