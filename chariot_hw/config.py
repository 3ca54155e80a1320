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

The ``hw_bridge:`` section of ``config/chariot3.yaml`` holds them; :data:`HW_PARAMETERS` is
their one schema: the node declares it as ROS parameters, :func:`hw_from_params` checks values
against it, :class:`HwConfig` takes its defaults from it; the emulator, ``chariot-hil`` and
the bench read the file directly (:func:`load_hw_config`).  Per-joint-kind lists are in the
order of :data:`JOINT_KINDS`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from chariot_hw.codec import counts_per_radian, ENCODER_MODULUS, TORQUE_RAW_MAX
from chariot_model.frames import ODOM_COVARIANCE_PARAMETERS, ODOM_FRAME_PARAMETERS
from chariot_model.geometry import ROBOT_PARAMETERS, RobotGeometry
from chariot_model.params_file import node_section, read_parameter_file
from chariot_model.schema import check_values, default_of, ParamSpec
from chariot_model.validation import ConfigError
from chariot_model.wheels import WHEEL_NAMES

JOINT_KINDS = ('yaw', 'hip', 'knee', 'wheel')
LEG_JOINTS = ('yaw', 'hip', 'knee')
WHEEL_BOARD = 'wheels'
SECTION = 'hw_bridge'
WATCHDOG_MODES = ('zero_torque', 'damping', 'hold')    # BOARD_CFG WatchdogMode 0, 1, 2

RO = True
# The bridge's parameters (the ``hw_bridge:`` section); every one is set at start-up.
HW_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('can_interface', 'socketcan',
              'python-can interface: socketcan on the robot, virtual in tests and chariot-hil',
              read_only=RO),
    ParamSpec('can_channel', 'can0',
              'CAN channel (socketcan: the network interface)', read_only=RO),
    ParamSpec('can_bitrate', 1000000,
              '[bit/s] bus bit rate (for the bus-load figure)', 10000, 1000000, RO),
    ParamSpec('dbc_file', '',
              'DBC file of the protocol; empty: the installed config/chariot3_can.dbc',
              read_only=RO),
    ParamSpec('autostart', False,
              'configure and activate at start-up (no lifecycle tools needed)', read_only=RO),
    ParamSpec('control_period', 0.005, '[s] period of the control loop', 0.001, 0.05, RO),
    ParamSpec('sched_priority', 80,
              'SCHED_FIFO priority of the control thread (0: do not ask)', 0, 99, RO),
    ParamSpec('loop_process', True,
              'run the control loop in a process of its own (shared memory with the node, '
              'away from the rclpy GIL) that opens the bus; false: a thread of the node '
              '(chariot-hil, tests with a virtual bus in the node process)', read_only=RO),
    ParamSpec('board_names', ['fl', 'fr', 'hl', 'hr', WHEEL_BOARD],
              'one board per leg (named like the leg) and one named "wheels"', read_only=RO),
    ParamSpec('board_ids', [1, 2, 3, 4, 5],
              'board IDs (frame ID = DBC ID + board ID), as board_names', read_only=RO),
    ParamSpec('board_timeout', 0.02,
              '[s] boards zero their torques without valid commands this long (firmware '
              'setting; the emulator uses it)', 0.005, 1.0, RO),
    ParamSpec('heartbeat_period', 0.1,
              '[s] board heartbeat period (firmware; the emulator uses it)', 0.01, 10.0, RO),
    ParamSpec('configure_timeout', 0.5,
              '[s] configure fails unless every board sends a heartbeat within this',
              0.01, 60.0, RO),
    ParamSpec('torque_lsb', 0.001, '[N m] motor torque per command count', 1e-06, 1.0, RO),
    ParamSpec('encoder_cpr', [4096.0, 4096.0, 4096.0, 4096.0],
              '[counts/rev] motor encoder resolution: yaw, hip, knee, wheel', 1.0, 1e7, RO),
    ParamSpec('gear_ratio', [50.0, 100.0, 100.0, 30.0],
              '[-] motor to joint: yaw, hip, knee, wheel', 1e-3, 1e4, RO),
    ParamSpec('kp', [200.0, 300.0, 200.0],
              '[N m/rad] leg PD: yaw, hip, knee (for the 5 ms cycle; the 1 kHz gains of the sim '
              'are unstable here)', 0.0, 1e5, RO),
    ParamSpec('kd', [4.0, 4.0, 2.0],
              '[N m s/rad] leg PD: yaw, hip, knee (kd T / I well below 1)', 0.0, 1e4, RO),
    ParamSpec('tuck_kp', [100.0, 150.0, 60.0],
              '[N m/rad] leg PD in joint space (wheel mode: tuck, lowering, kickstand): yaw, '
              'hip, knee (a tucked leg has a fraction of the inertia: kp gives its 5 ms loop '
              'the margin; the walking kp oscillates there; a knee kp of 100 made the 13 Hz '
              'hip-knee mode of a tucked leg unstable with the one-cycle-old feedback)',
              0.0, 1e5, RO),
    ParamSpec('tuck_kd', [2.0, 4.0, 1.0],
              '[N m s/rad] leg PD in joint space (wheel mode): yaw, hip, knee (the hip kd '
              'damps the 2.3 Hz mode of a tucked leg; a knee kd above 1 destabilises its 13 Hz '
              'mode in the 5 ms loop)', 0.0, 1e4, RO),
    ParamSpec('damping', [8.0, 8.0, 4.0, 10.0],
              '[N m s/rad] safe-state damping: yaw, hip, knee, wheel', 0.0, 1e4, RO),
    ParamSpec('tuck_speed_max', 3.5,
              '[rad/s] fastest joint reference of the legs in joint space (wheel mode: tuck, '
              'lowering, kickstand; the wheel_mode speeds above it are cut to it): what '
              'tuck_kp / tuck_kd follow within robot.joint_speed_max in the 5 ms cycle',
              0.01, 100.0, RO),
    ParamSpec('tuck_accel_max', 60.0,
              '[rad/s^2] and the acceleration bound of those moves not on contact (unload, '
              'lift, the counterweight: a reference stopping at once sets the tucked legs '
              'ringing); the descents on contact keep robot.joint_accel_max', 0.01, 1e5, RO),
    ParamSpec('lift_accel_max', 5.0,
              '[rad/s^2] and that of the tuck itself (unload, lift; at most tuck_accel_max): '
              'a lift from a walked stance at 60 set the tucked legs and the body on its '
              'wheels ringing (2.3 Hz) beyond tuck_tolerance for 1.6 s to 5 s', 0.01, 1e5, RO),
    ParamSpec('wheel_kp', 20.0, '[N m s/rad] wheel velocity gain', 0.0, 100000.0, RO),
    ParamSpec('target_timeout', 0.2,
              '[s] foot targets older than this: latched posture hold', 0.01, 10.0, RO),
    ParamSpec('clamp_timeout', 0.5,
              '[s] foot targets clamped (outside the workspace or the reach) for longer: '
              'rejected, so they go stale and the posture hold latches', 0.0, 10.0, RO),
    ParamSpec('feedback_timeout_cycles', 3,
              'cycles without feedback before a board counts as lost', 1, 100, RO),
    ParamSpec('max_joint_speed', 20.0,
              '[rad/s] faster encoder changes are jumps (faults)', 0.1, 1000.0, RO),
    ParamSpec('hold_kp', [200.0, 300.0, 200.0],
              '[N m/rad] safe-state posture hold: yaw, hip, knee (stable at the 5 ms cycle)',
              0.0, 1e5, RO),
    ParamSpec('hold_kd', [4.0, 4.0, 2.0],
              '[N m s/rad] safe-state posture hold: yaw, hip, knee', 0.0, 1e4, RO),
    ParamSpec('hold_time', 1.0, '[s] the safe state holds the posture this long before '
              'lowering the lifted feet to the ground', 0.0, 60.0, RO),
    ParamSpec('lowering_speed', 0.05,
              '[m/s] foot speed of the safe state lowering to the rest pose', 0.001, 1.0, RO),
    ParamSpec('torque_ramp_time', 0.2, '[s] after a mode change into a hold, a reset or an '
              'activation the torques cross-fade from those sent at the change over this long',
              0.0, 10.0, RO),
    ParamSpec('speed_governor_onset', 0.4, '[-] fraction of robot.joint_speed_max from which '
              'the joint speed governor bounds the torque in the direction of motion',
              0.05, 1.0, RO),
    ParamSpec('speed_governor_gain', 5.0, '[N m s/rad] slope of the torque '
              'ceiling of the joint speed governor: gain x (limit - speed), braking beyond the '
              'limit', 0.0, 1e4, RO),
    ParamSpec('speed_governor_lookahead', 0.0125, '[s] the governor extrapolates the measured '
              'joint speed this far (feedback age + the cycle the torque acts)', 0.0, 0.1, RO),
    ParamSpec('recovery_speed', 0.4, '[-] after an activation or a reset the joint references '
              'move at this fraction of robot.joint_speed_max until they first reach the '
              'targets', 0.05, 1.0, RO),
    ParamSpec('recovery_governor_speed', 0.7, '[-] during that blend the joint speed governor '
              'holds the leg joints to this fraction of robot.joint_speed_max', 0.05, 1.0, RO),
    ParamSpec('isolate_boards', True, 'a fault confined to one board isolates that board (its '
              'joints off or damped), the healthy legs hold; false: the whole robot goes to '
              'the safe state of the fault (hold, or damping when feedback is untrusted)',
              read_only=RO),
    ParamSpec('frozen_cycles', 3, 'a board whose feedback frame (counts and counter echo) '
              'stays the same this many cycles while its drivers are enabled is frozen',
              2, 1000, RO),
    ParamSpec('drop_window_cycles', 40, '[cycles] time constant of the fraction of feedback '
              'frames missing or malformed, per board', 2, 100000, RO),
    ParamSpec('drop_limit', 0.2, '[-] a board whose fraction of missing or malformed '
              'feedback frames exceeds this is isolated', 0.01, 1.0, RO),
    ParamSpec('rejoin_cycles', 40, '[cycles] ~/reset brings an isolated board back only after '
              'its feedback was healthy this many cycles in a row', 1, 100000, RO),
    ParamSpec('board_watchdog_mode', 'hold', 'what a board does on its own watchdog (no valid '
              'command for board_timeout): zero_torque, damping (hw_bridge.damping) or hold '
              '(its last measured angles with hold_kp / hold_kd; the wheels braked with '
              'wheel_kp); sent in BOARD_CFG frames at every activation and reset',
              read_only=RO, choices=WATCHDOG_MODES),
    ParamSpec('send_error_limit', 3,
              'consecutive failed sends before the safe state', 1, 1000, RO),
    ParamSpec('publish_period', 0.01, '[s] between joint_states / odom', 0.001, 1.0, RO),
    ParamSpec('diagnostics_period', 1.0, '[s] between /diagnostics', 0.01, 60.0, RO),
    ParamSpec('imu_timeout', 0.05, '[s] no valid imu/data sample this long: the IMU is stale '
              '(leg-wheel mode: reported on /diagnostics only)', 0.001, 10.0, RO),
    ParamSpec('kickstand_roll_decel', 1.0,
              '[m/s^2] wheel mode, kickstand without the IMU or the command: the velocity '
              "loop of the wheels rolls out from the balance law's last speed reference this "
              'fast until a leg landed (a hard stop pitches the body onto legs still coming '
              'down)', 0.0, 100.0, RO),
    ParamSpec('kickstand_decel', 2.0,
              '[m/s^2] and from a landed leg on (the legs carry the pitch)', 0.0, 100.0, RO),
    ParamSpec('wheel_mode_watchdog_damping', 4.0,
              '[N m s/rad] wheel mode, while the wheels carry the pitch (lift to the '
              "kickstand): the wheel board's own watchdog damps the wheels with this instead of "
              'board_watchdog_mode (hold brakes them with wheel_kp: at 1.5 m/s a silent wheel '
              'board pitched the body 19.5 deg onto legs still coming down); sent in BOARD_CFG '
              'frames as the phases change', 0.0, 1e4, RO),
    ParamSpec('touch_error', 0.08, '[rad] wheel mode, legs lowering: a foot has touched when '
              'its hip or knee lags its reference by more than this while (nearly) still (no '
              'foot switches: the estimate of docs/wheel-mode.md)', 0.005, 1.0, RO),
) + ODOM_FRAME_PARAMETERS + ODOM_COVARIANCE_PARAMETERS
# the node's frames, /tf and odom's covariances (chariot_model.frames validates them)


def _default(name: str) -> Any:
    return default_of(HW_PARAMETERS, name)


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
    can_interface: str = _default('can_interface')
    can_channel: str = _default('can_channel')
    can_bitrate: int = _default('can_bitrate')
    dbc_file: str = _default('dbc_file')
    autostart: bool = _default('autostart')
    control_period: float = _default('control_period')
    sched_priority: int = _default('sched_priority')
    loop_process: bool = _default('loop_process')
    board_timeout: float = _default('board_timeout')
    heartbeat_period: float = _default('heartbeat_period')
    configure_timeout: float = _default('configure_timeout')
    torque_lsb: float = _default('torque_lsb')
    encoder_cpr: tuple[float, ...] = _default('encoder_cpr')
    gear_ratio: tuple[float, ...] = _default('gear_ratio')
    tau_max: tuple[float, ...] = default_of(ROBOT_PARAMETERS, 'robot.joint_torque_max')
    kp: tuple[float, ...] = _default('kp')
    kd: tuple[float, ...] = _default('kd')
    tuck_kp: tuple[float, ...] = _default('tuck_kp')
    tuck_kd: tuple[float, ...] = _default('tuck_kd')
    damping: tuple[float, ...] = _default('damping')
    hold_kp: tuple[float, ...] = _default('hold_kp')
    hold_kd: tuple[float, ...] = _default('hold_kd')
    hold_time: float = _default('hold_time')
    lowering_speed: float = _default('lowering_speed')
    torque_ramp_time: float = _default('torque_ramp_time')
    speed_governor_onset: float = _default('speed_governor_onset')
    speed_governor_gain: float = _default('speed_governor_gain')
    speed_governor_lookahead: float = _default('speed_governor_lookahead')
    recovery_speed: float = _default('recovery_speed')
    recovery_governor_speed: float = _default('recovery_governor_speed')
    tuck_speed_max: float = _default('tuck_speed_max')
    tuck_accel_max: float = _default('tuck_accel_max')
    lift_accel_max: float = _default('lift_accel_max')
    wheel_kp: float = _default('wheel_kp')
    target_timeout: float = _default('target_timeout')
    clamp_timeout: float = _default('clamp_timeout')
    feedback_timeout_cycles: int = _default('feedback_timeout_cycles')
    max_joint_speed: float = _default('max_joint_speed')
    isolate_boards: bool = _default('isolate_boards')
    frozen_cycles: int = _default('frozen_cycles')
    drop_window_cycles: int = _default('drop_window_cycles')
    drop_limit: float = _default('drop_limit')
    rejoin_cycles: int = _default('rejoin_cycles')
    board_watchdog_mode: str = _default('board_watchdog_mode')
    send_error_limit: int = _default('send_error_limit')
    publish_period: float = _default('publish_period')
    diagnostics_period: float = _default('diagnostics_period')
    imu_timeout: float = _default('imu_timeout')
    kickstand_roll_decel: float = _default('kickstand_roll_decel')    # [m/s^2]
    kickstand_decel: float = _default('kickstand_decel')          # [m/s^2]
    wheel_mode_watchdog_damping: float = _default('wheel_mode_watchdog_damping')
    touch_error: float = _default('touch_error')                  # [rad]

    def __post_init__(self) -> None:
        """Check the combinations a single value cannot (ranges, encodings)."""
        ids = [b.board_id for b in self.boards]
        if len(set(ids)) != len(ids) or not all(0 <= i <= 0x7F for i in ids):
            raise ConfigError(f'{SECTION}.board_ids must be unique, 0..127, got {ids}')
        if self.board_timeout <= self.control_period:
            raise ConfigError(f'{SECTION}.board_timeout ({self.board_timeout} s) must exceed '
                              f'control_period ({self.control_period} s)')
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
            boards.append(BoardSpec(name, int(board_id), WHEEL_NAMES, (3, 3)))
        else:
            boards.append(BoardSpec(name, int(board_id),
                                    tuple(f'{name}_{j}' for j in LEG_JOINTS), (0, 1, 2)))
    legs = [b for b in boards if b.name != WHEEL_BOARD]
    wheels = [b for b in boards if b.name == WHEEL_BOARD]
    order = {name: i for i, name in enumerate(robot.leg_names)}
    return tuple(sorted(legs, key=lambda b: order[b.name]) + wheels)


def hw_from_params(params: Mapping[str, Any], robot: RobotGeometry) -> HwConfig:
    """
    Build the :class:`HwConfig` from ``hw_bridge`` parameter values (defaults filled).

    The joint torque limits are the robot's (``robot.joint_torque_max``).
    """
    v = check_values(HW_PARAMETERS, params, SECTION)
    lengths = {'encoder_cpr': 4, 'gear_ratio': 4, 'kp': 3, 'kd': 3, 'tuck_kp': 3, 'tuck_kd': 3,
               'damping': 4,
               'hold_kp': 3, 'hold_kd': 3}
    for name, count in lengths.items():
        if len(v[name]) != count:
            raise ConfigError(f'{SECTION}.{name} must be a list of {count} numbers, '
                              f'got {v[name]!r}')
    if max(robot.joint_speed_max[:3]) >= v['max_joint_speed']:
        raise ConfigError(f'robot.joint_speed_max {list(robot.joint_speed_max[:3])} must stay '
                          f'below {SECTION}.max_joint_speed ({v["max_joint_speed"]} rad/s, the '
                          'encoder-jump threshold)')
    lists: dict[str, Any] = {name: tuple(v[name]) for name in lengths}
    own = {f.name for f in fields(HwConfig)}       # the frames are the node's (frames.py)
    scalars: dict[str, Any] = {name: v[name] for name in v
                               if name in own and name not in lengths}
    return HwConfig(boards=boards_from(v['board_names'], v['board_ids'], robot),
                    tau_max=robot.joint_torque_max, **lists, **scalars)


def load_hw_config(path: str | Path, robot: RobotGeometry) -> HwConfig:
    """Read the ``hw_bridge`` section of a parameter file (defaults where it is absent)."""
    try:
        return hw_from_params(node_section(read_parameter_file(path), SECTION), robot)
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from exc
