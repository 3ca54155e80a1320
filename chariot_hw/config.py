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
Settings of the hardware bridge and of the board emulator (ROS-free, validated).

The ``hw_bridge:`` section of ``config/chariot3.yaml`` holds them; the node declares the same
names as ROS parameters (:data:`HW_PARAMETERS`), the emulator, ``chariot-hil`` and the bench
read the file directly (:func:`load_hw_config`).  Per-joint-kind lists are in the order of
:data:`JOINT_KINDS`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

from chariot_hw.codec import counts_per_radian, ENCODER_MODULUS, TORQUE_RAW_MAX
from chariot_model.geometry import RobotGeometry
from chariot_model.motion_limits import MotionLimits
from chariot_model.params_file import node_section, read_parameter_file
from chariot_model.validation import ConfigError

JOINT_KINDS = ('yaw', 'hip', 'knee', 'wheel')
LEG_JOINTS = ('yaw', 'hip', 'knee')
WHEEL_JOINTS = ('wheel_left', 'wheel_right')
WHEEL_BOARD = 'wheels'
SECTION = 'hw_bridge'
WORKSPACE_TOLERANCE = 0.02       # [m] a target moved further by the clamp counts as clamped

# name, default, description, (low, high) for numbers; the yaml section lists the same.
HW_PARAMETERS: tuple[tuple[str, Any, str, tuple[float, float] | None], ...] = (
    ('can_interface', 'socketcan', 'python-can interface: socketcan on the robot, virtual in '
     'tests and chariot-hil', None),
    ('can_channel', 'can0', 'CAN channel (socketcan: the network interface)', None),
    ('can_bitrate', 1000000, '[bit/s] bus bit rate (for the bus-load figure)', (10000, 1000000)),
    ('dbc_file', '', 'DBC file of the protocol; empty: the installed config/chariot3_can.dbc',
     None),
    ('autostart', False, 'configure and activate at start-up (no lifecycle tools needed)', None),
    ('control_period', 0.005, '[s] period of the control loop', (0.001, 0.05)),
    ('sched_priority', 80, 'SCHED_FIFO priority of the control thread (0: do not ask)',
     (0, 99)),
    ('board_names', ['fl', 'fr', 'hl', 'hr', WHEEL_BOARD],
     'one board per leg (named like the leg) and one named "wheels"', None),
    ('board_ids', [1, 2, 3, 4, 5], 'board IDs (frame ID = DBC ID + board ID), as board_names',
     None),
    ('board_timeout', 0.02, '[s] boards zero their torques without valid commands this long '
     '(firmware setting; the emulator uses it)', (0.005, 1.0)),
    ('heartbeat_period', 0.1, '[s] board heartbeat period (firmware; the emulator uses it)',
     (0.01, 10.0)),
    ('configure_timeout', 0.5, '[s] configure fails unless every board sends a heartbeat '
     'within this', (0.01, 60.0)),
    ('torque_lsb', 0.001, '[N m] motor torque per command count', (1e-6, 1.0)),
    ('encoder_cpr', [4096.0, 4096.0, 4096.0, 4096.0],
     '[counts/rev] motor encoder resolution: yaw, hip, knee, wheel', None),
    ('gear_ratio', [50.0, 100.0, 100.0, 30.0], '[-] motor to joint: yaw, hip, knee, wheel',
     None),
    ('tau_max', [150.0, 300.0, 300.0, 200.0],
     '[N m] joint torque limits: yaw, hip, knee, wheel', None),
    ('kp', [200.0, 300.0, 200.0], '[N m/rad] leg PD: yaw, hip, knee (for the 5 ms cycle; '
     'the 1 kHz gains of the sim are unstable here)', None),
    ('kd', [4.0, 4.0, 2.0], '[N m s/rad] leg PD: yaw, hip, knee (kd T / I well below 1)',
     None),
    ('damping', [8.0, 8.0, 4.0, 10.0],
     '[N m s/rad] safe-state damping: yaw, hip, knee, wheel', None),
    ('wheel_kp', 20.0, '[N m s/rad] wheel velocity gain', (0.0, 1e5)),
    ('foot_radius', 0.025, '[m] foot sphere; the IK reaches its centre', (0.0, 0.2)),
    ('target_timeout', 0.2, '[s] foot targets older than this: latched damping', (0.01, 10.0)),
    ('feedback_timeout_cycles', 3, 'cycles without feedback before a board counts as lost',
     (1, 100)),
    ('max_joint_speed', 20.0, '[rad/s] faster encoder changes are jumps (faults)',
     (0.1, 1000.0)),
    ('joint_speed_limit', [10.0, 10.0, 10.0], '[rad/s] leg joint references move no faster: '
     'yaw, hip, knee (below max_joint_speed)', None),
    ('joint_accel_limit', [2000.0, 2000.0, 2000.0], '[rad/s^2] leg joint references change '
     'their rate no faster: yaw, hip, knee', None),
    ('max_foot_speed', 3.0, '[m/s] foot targets with a faster velocity are rejected',
     (0.01, 100.0)),
    ('target_reject_distance', 0.05, '[m] foot targets further than this from the reachable '
     'set (workspace, then reach) are rejected, nearer ones clamped', (0.021, 1.0)),
    ('hold_kp', [200.0, 300.0, 200.0], '[N m/rad] safe-state posture hold: yaw, hip, knee '
     '(stable at the 5 ms cycle)', None),
    ('hold_kd', [4.0, 4.0, 2.0], '[N m s/rad] safe-state posture hold: yaw, hip, knee', None),
    ('hold_time', 1.0, '[s] the safe state holds the posture this long before lowering the '
     'lifted feet to the ground', (0.0, 60.0)),
    ('lowering_speed', 0.05, '[m/s] foot speed of the safe state lowering to the rest pose',
     (0.001, 1.0)),
    ('torque_ramp_time', 0.2, '[s] after a mode change into a hold, a reset or an activation '
     'the torques cross-fade from those sent at the change over this long', (0.0, 10.0)),
    ('send_error_limit', 3, 'consecutive failed sends before the safe state', (1, 1000)),
    ('publish_period', 0.01, '[s] between joint_states / odom', (0.001, 1.0)),
    ('diagnostics_period', 1.0, '[s] between /diagnostics', (0.01, 60.0)),
)


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        raise ConfigError(f'{SECTION}.{name} must be a finite number, got {value!r}')
    return float(value)


def _numbers(name: str, value: Any, count: int, positive: bool) -> tuple[float, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != count:
        raise ConfigError(f'{SECTION}.{name} must be a list of {count} numbers, got {value!r}')
    out = tuple(_number(f'{name}[{i}]', v) for i, v in enumerate(value))
    if any(v < 0.0 or (positive and v == 0.0) for v in out):
        raise ConfigError(f'{SECTION}.{name} must be {"> 0" if positive else ">= 0"}, '
                          f'got {list(value)}')
    return out


@dataclass(frozen=True)
class BoardSpec:
    """One joint board: its name, ID and the joints of its channels 0, 1, 2."""

    name: str
    board_id: int
    joints: tuple[str, ...]          # joint names, channel order
    kinds: tuple[int, ...]           # index into JOINT_KINDS per channel


@dataclass(frozen=True)
class HwConfig:
    """Everything the bridge and the emulator need besides the robot geometry."""

    boards: tuple[BoardSpec, ...]
    can_interface: str = 'socketcan'
    can_channel: str = 'can0'
    can_bitrate: int = 1000000
    dbc_file: str = ''
    autostart: bool = False
    control_period: float = 0.005
    sched_priority: int = 80
    board_timeout: float = 0.02
    heartbeat_period: float = 0.1
    configure_timeout: float = 0.5
    torque_lsb: float = 0.001
    encoder_cpr: tuple[float, ...] = (4096.0, 4096.0, 4096.0, 4096.0)
    gear_ratio: tuple[float, ...] = (50.0, 100.0, 100.0, 30.0)
    tau_max: tuple[float, ...] = (150.0, 300.0, 300.0, 200.0)
    kp: tuple[float, ...] = (200.0, 300.0, 200.0)
    kd: tuple[float, ...] = (4.0, 4.0, 2.0)
    damping: tuple[float, ...] = (8.0, 8.0, 4.0, 10.0)
    wheel_kp: float = 20.0
    foot_radius: float = 0.025
    target_timeout: float = 0.2
    feedback_timeout_cycles: int = 3
    max_joint_speed: float = 20.0
    joint_speed_limit: tuple[float, ...] = (10.0, 10.0, 10.0)
    joint_accel_limit: tuple[float, ...] = (2000.0, 2000.0, 2000.0)
    max_foot_speed: float = 3.0
    target_reject_distance: float = 0.05
    hold_kp: tuple[float, ...] = (200.0, 300.0, 200.0)
    hold_kd: tuple[float, ...] = (4.0, 4.0, 2.0)
    hold_time: float = 1.0
    lowering_speed: float = 0.05
    torque_ramp_time: float = 0.2
    send_error_limit: int = 3
    publish_period: float = 0.01
    diagnostics_period: float = 1.0

    def __post_init__(self) -> None:
        """Check the combinations a single value cannot (ranges, encodings)."""
        ids = [b.board_id for b in self.boards]
        if len(set(ids)) != len(ids) or not all(0 <= i <= 0x7F for i in ids):
            raise ConfigError(f'{SECTION}.board_ids must be unique, 0..127, got {ids}')
        if self.board_timeout <= self.control_period:
            raise ConfigError(f'{SECTION}.board_timeout ({self.board_timeout} s) must exceed '
                              f'control_period ({self.control_period} s)')
        if max(self.joint_speed_limit) >= self.max_joint_speed:
            raise ConfigError(f'{SECTION}.joint_speed_limit {list(self.joint_speed_limit)} '
                              f'must stay below max_joint_speed ({self.max_joint_speed} '
                              'rad/s, the encoder-jump threshold)')
        for k, kind in enumerate(JOINT_KINDS):
            per_rad = counts_per_radian(self.encoder_cpr[k], self.gear_ratio[k])
            horizon = self.feedback_timeout_cycles * self.control_period
            step = self.max_joint_speed * horizon * per_rad
            if step >= ENCODER_MODULUS // 2:
                raise ConfigError(
                    f'{SECTION}: a {kind} joint at max_joint_speed moves {step:.0f} counts in '
                    f'feedback_timeout_cycles * control_period, beyond half the 16-bit encoder '
                    'range (wrap ambiguous)')
            motor = self.tau_max[k] / self.gear_ratio[k]
            if motor / self.torque_lsb > TORQUE_RAW_MAX:
                raise ConfigError(
                    f'{SECTION}: {kind} tau_max {self.tau_max[k]} N m needs '
                    f'{motor / self.torque_lsb:.0f} counts at torque_lsb {self.torque_lsb}, '
                    f'more than the 16-bit range {TORQUE_RAW_MAX}')

    @property
    def motion_limits(self) -> MotionLimits:
        """Bounds of the leg motion (:mod:`chariot_model.motion_limits`)."""
        speed, accel = self.joint_speed_limit, self.joint_accel_limit
        return MotionLimits(joint_speed=(speed[0], speed[1], speed[2]),
                            joint_accel=(accel[0], accel[1], accel[2]),
                            foot_speed=self.max_foot_speed,
                            reject_distance=self.target_reject_distance,
                            clamp_tolerance=WORKSPACE_TOLERANCE)

    def board(self, name: str) -> BoardSpec:
        """Look a board up by name."""
        for board in self.boards:
            if board.name == name:
                return board
        raise KeyError(name)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Every joint, board by board (legs first as configured, then the wheels)."""
        return tuple(j for b in self.boards for j in b.joints)


def boards_from(names: Any, ids: Any, robot: RobotGeometry) -> tuple[BoardSpec, ...]:
    """Build the board table: one board per leg of ``robot`` and one for the wheels."""
    if isinstance(names, str) or not isinstance(names, Sequence) or \
            not all(isinstance(n, str) for n in names):
        raise ConfigError(f'{SECTION}.board_names must be a list of names, got {names!r}')
    if isinstance(ids, str) or not isinstance(ids, Sequence) or len(ids) != len(names) or \
            not all(isinstance(i, int) and not isinstance(i, bool) for i in ids):
        raise ConfigError(f'{SECTION}.board_ids must be {len(names)} integers, got {ids!r}')
    expected = sorted(list(robot.leg_names) + [WHEEL_BOARD])
    if sorted(names) != expected:
        raise ConfigError(f'{SECTION}.board_names must name every leg once and '
                          f'"{WHEEL_BOARD}", got {list(names)}')
    boards = []
    for name, board_id in zip(names, ids, strict=True):
        if name == WHEEL_BOARD:
            boards.append(BoardSpec(name, int(board_id), WHEEL_JOINTS, (3, 3)))
        else:
            boards.append(BoardSpec(name, int(board_id),
                                    tuple(f'{name}_{j}' for j in LEG_JOINTS), (0, 1, 2)))
    legs = [b for b in boards if b.name != WHEEL_BOARD]
    wheels = [b for b in boards if b.name == WHEEL_BOARD]
    order = {name: i for i, name in enumerate(robot.leg_names)}
    return tuple(sorted(legs, key=lambda b: order[b.name]) + wheels)


def hw_from_params(params: Mapping[str, Any], robot: RobotGeometry) -> HwConfig:
    """Build the :class:`HwConfig` from ``hw_bridge`` parameter values (defaults filled)."""
    values = {name: params.get(name, default) for name, default, _, _ in HW_PARAMETERS}
    for name, default, _, bounds in HW_PARAMETERS:
        value = values[name]
        if bounds is None:
            continue
        if isinstance(default, int) and not isinstance(default, bool):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f'{SECTION}.{name} must be an integer, got {value!r}')
        number = _number(name, value)
        if not bounds[0] <= number <= bounds[1]:
            raise ConfigError(f'{SECTION}.{name} must be in [{bounds[0]}, {bounds[1]}], '
                              f'got {value!r}')
    for name in ('can_interface', 'can_channel', 'dbc_file'):
        if not isinstance(values[name], str):
            raise ConfigError(f'{SECTION}.{name} must be a string, got {values[name]!r}')
    if not isinstance(values['autostart'], bool):
        raise ConfigError(f'{SECTION}.autostart must be true or false')
    return HwConfig(
        boards=boards_from(values['board_names'], values['board_ids'], robot),
        can_interface=values['can_interface'], can_channel=values['can_channel'],
        can_bitrate=int(values['can_bitrate']), dbc_file=values['dbc_file'],
        autostart=values['autostart'],
        control_period=float(values['control_period']),
        sched_priority=int(values['sched_priority']),
        board_timeout=float(values['board_timeout']),
        heartbeat_period=float(values['heartbeat_period']),
        configure_timeout=float(values['configure_timeout']),
        torque_lsb=float(values['torque_lsb']),
        encoder_cpr=_numbers('encoder_cpr', values['encoder_cpr'], 4, True),
        gear_ratio=_numbers('gear_ratio', values['gear_ratio'], 4, True),
        tau_max=_numbers('tau_max', values['tau_max'], 4, True),
        kp=_numbers('kp', values['kp'], 3, False),
        kd=_numbers('kd', values['kd'], 3, False),
        damping=_numbers('damping', values['damping'], 4, False),
        wheel_kp=float(values['wheel_kp']), foot_radius=float(values['foot_radius']),
        target_timeout=float(values['target_timeout']),
        feedback_timeout_cycles=int(values['feedback_timeout_cycles']),
        max_joint_speed=float(values['max_joint_speed']),
        joint_speed_limit=_numbers('joint_speed_limit', values['joint_speed_limit'], 3, True),
        joint_accel_limit=_numbers('joint_accel_limit', values['joint_accel_limit'], 3, True),
        max_foot_speed=float(values['max_foot_speed']),
        target_reject_distance=float(values['target_reject_distance']),
        hold_kp=_numbers('hold_kp', values['hold_kp'], 3, False),
        hold_kd=_numbers('hold_kd', values['hold_kd'], 3, False),
        hold_time=float(values['hold_time']),
        lowering_speed=float(values['lowering_speed']),
        torque_ramp_time=float(values['torque_ramp_time']),
        send_error_limit=int(values['send_error_limit']),
        publish_period=float(values['publish_period']),
        diagnostics_period=float(values['diagnostics_period']))


def load_hw_config(path: str | Path, robot: RobotGeometry) -> HwConfig:
    """Read the ``hw_bridge`` section of a parameter file (defaults where it is absent)."""
    try:
        return hw_from_params(node_section(read_parameter_file(path), SECTION), robot)
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from exc
