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
ROS-side fuzzing of ``hw_bridge``: random inputs on its topics and services, its outputs checked.

:class:`RosFuzzer` is a node (in the caller's context) that publishes seeded random
``foot_targets`` (trajectory_msgs/MultiDOFJointTrajectory: random joint names, counts and
frame ids, NaN / Inf / huge values, empty points, a share of plausible stances) and
``cmd_vel_limited`` (geometry_msgs/TwistStamped: NaN, Inf, huge), calls the bridge's services
at random (``~/reset``; the lifecycle's ``get_state`` and ``change_state`` with any
transition but ``shutdown``, which ends a lifecycle node for good; ``set_parameters`` and
``get_parameters`` with random names and values) and watches what the bridge publishes:
every ``joint_states`` finite with every effort within its joint's ``tau_max``
(:class:`OutputWatch`), and ``/diagnostics``.  Used by bench/bench_ros_fuzz.py (100,000
messages against chariot-hil) and test/test_ros_fuzz.py (a few hundred).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
import math
import random
import string
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Quaternion, Transform, Twist, TwistStamped, Vector3
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.executors import Executor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from chariot_model.geometry import RobotGeometry

SPECIAL = (math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 5e-324, 0.0, -0.0, 1e6,
           -1e6, 1e18)
FRAME_IDS = ('base_link', '', 'odom', 'map', 'world', 'base_link ', 'r1/base_link')
# the lifecycle transitions change_state may ask for (ids of lifecycle_msgs/Transition);
# shutdown (unconfigured / inactive / active) is left out: a finalized node never comes back
TRANSITIONS = (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_CLEANUP,
               Transition.TRANSITION_ACTIVATE, Transition.TRANSITION_DEACTIVATE, 0, 8, 9, 10,
               11, 12, 13, 14, 15, 16, 42, 255)
PARAMETER_NAMES = ('kp', 'kd', 'damping', 'tau_max', 'target_timeout', 'control_period',
                   'autostart', 'use_sim_time', 'robot.joint_speed_max', 'max_joint_speed',
                   'board_names', 'no_such_parameter', '', 'kp.x')
# the bridge's counters of the foot_targets it took (they restart with a cleanup)
TARGET_COUNTERS = ('targets_accepted', 'targets_clamped', 'targets_rejected')
BRING_UP = {'unconfigured': Transition.TRANSITION_CONFIGURE,
            'inactive': Transition.TRANSITION_ACTIVATE}
KINDS = ('foot_targets', 'cmd_vel_limited', 'reset', 'get_state', 'change_state',
         'set_parameters', 'get_parameters')
SERVICE_WEIGHTS = (4, 2, 1, 2, 1)       # of the services of KINDS[2:]


def joint_kind(name: str) -> int:
    """Return the joint kind index (yaw, hip, knee, wheel) of a joint name."""
    if name.startswith('wheel'):
        return 3
    return ('yaw', 'hip', 'knee').index(name.rsplit('_', 1)[1])


@dataclass
class OutputWatch:
    """What the bridge published: joint states checked, diagnostics counted."""

    tau_max: Sequence[float]           # [N m] per joint kind
    joint_states: int = 0
    nonfinite: int = 0                 # joint_states with a non-finite value
    over_tau: int = 0                  # joint_states with an effort over tau_max
    peak_effort_ratio: float = 0.0     # largest |effort| / tau_max seen
    diagnostics: int = 0               # /diagnostics with the bridge's status
    bridge_levels: Counter[int] = field(default_factory=Counter)
    last_bridge: dict[str, str] = field(default_factory=dict)   # its last key/values
    last_message: str = ''
    targets_seen: int = 0              # most foot_targets the bridge counted (any verdict)
    targets_total: int = 0             # the sum over its restarts (at least: a cleanup
    _targets_last: int = 0             # loses what it counted since the last status)

    def on_joints(self, msg: JointState) -> None:
        """Check one joint_states message."""
        self.joint_states += 1
        if not all(math.isfinite(v) for v in (*msg.position, *msg.velocity, *msg.effort)):
            self.nonfinite += 1
        ratio = max((abs(e) / self.tau_max[joint_kind(n)]
                     for n, e in zip(msg.name, msg.effort, strict=False)), default=0.0)
        if not ratio <= 1.0:           # NaN counts too
            self.over_tau += 1
        if math.isfinite(ratio):
            self.peak_effort_ratio = max(self.peak_effort_ratio, ratio)

    def on_diagnostics(self, msg: DiagnosticArray) -> None:
        """Count the bridge's statuses, keep the last one."""
        for status in msg.status:
            if status.name == 'hw_bridge: bridge':
                self.diagnostics += 1
                self.bridge_levels[status.level[0] if isinstance(status.level, bytes)
                                   else int(status.level)] += 1
                values = self.last_bridge = {kv.key: kv.value for kv in status.values}
                self.last_message = status.message
                seen = sum(int(values.get(k, '0')) for k in TARGET_COUNTERS)
                self.targets_seen = max(self.targets_seen, seen)
                self.targets_total += seen - self._targets_last if seen >= self._targets_last \
                    else seen               # the counters restarted (cleanup, configure)
                self._targets_last = seen

    def bounded(self) -> bool:
        """Tell whether every joint state was finite and every effort within tau_max."""
        return self.nonfinite == 0 and self.over_tau == 0


class RosFuzzer:
    """Random messages and service calls at ``bridge`` (its node name); seeded."""

    def __init__(self, node: Node, robot: RobotGeometry, seed: int,
                 bridge: str = '/hw_bridge') -> None:
        """Create the publishers and clients on ``node``."""
        self.node = node
        self.robot = robot
        self.rng = random.Random(seed)
        self.legs = list(robot.leg_names)
        self.sent: Counter[str] = Counter()
        self.answered: Counter[str] = Counter()
        self.pub_targets = node.create_publisher(MultiDOFJointTrajectory, 'foot_targets', 10)
        self.pub_cmd = node.create_publisher(TwistStamped, 'cmd_vel_limited', 10)
        self.clients = {
            'reset': node.create_client(Trigger, f'{bridge}/reset'),
            'get_state': node.create_client(GetState, f'{bridge}/get_state'),
            'change_state': node.create_client(ChangeState, f'{bridge}/change_state'),
            'set_parameters': node.create_client(SetParameters, f'{bridge}/set_parameters'),
            'get_parameters': node.create_client(GetParameters, f'{bridge}/get_parameters')}
        self._pending: list[tuple[str, Any]] = []

    # -- values ----------------------------------------------------------------------------

    def number(self) -> float:
        """Return a random float: special, small, huge or plausible."""
        rng = self.rng
        pick = rng.random()
        if pick < 0.3:
            return rng.choice(SPECIAL)
        if pick < 0.6:
            return rng.uniform(-1.0, 1.0)
        return rng.uniform(-1e3, 1e3) * 10.0 ** rng.randint(-3, 300) * rng.choice((1, -1))

    def name(self) -> str:
        """Return a joint name: a leg, a joint of the robot or a random string."""
        rng = self.rng
        pick = rng.random()
        if pick < 0.7:
            return rng.choice(self.legs)
        if pick < 0.8:
            return rng.choice(self.legs) + rng.choice(('_yaw', '_knee', ' ', 'x'))
        return ''.join(rng.choices(string.printable, k=rng.randint(0, 12)))

    # -- messages --------------------------------------------------------------------------

    def foot_targets(self) -> MultiDOFJointTrajectory:
        """Return a random foot_targets message (a fifth a plausible stance, jittered)."""
        rng = self.rng
        msg = MultiDOFJointTrajectory()
        msg.header.frame_id = rng.choice(FRAME_IDS)
        msg.header.stamp.sec = rng.randint(0, 2**31 - 1) if rng.random() < 0.2 else 0
        plausible = rng.random() < 0.2
        if plausible:
            names = list(self.legs)
            rng.shuffle(names)
        else:
            names = [self.name() for _ in range(rng.choice((0, 1, 3, 4, 4, 4, 5, 8)))]
        msg.joint_names = names
        points = []
        for _ in range(rng.choice((0, 1, 1, 1, 2, 3))):
            point = MultiDOFJointTrajectoryPoint()
            count = len(names) if plausible or rng.random() < 0.5 else rng.randint(0, 8)
            point.transforms = [Transform(translation=self.translation(name, plausible),
                                          rotation=Quaternion(w=1.0))
                                for name in (names + self.legs)[:count]]
            velocities = count if rng.random() < 0.7 else rng.randint(0, 8)
            point.velocities = [Twist(linear=self.vector(plausible))
                                for _ in range(velocities)]
            points.append(point)
        msg.points = points
        return msg

    def translation(self, name: str, plausible: bool) -> Vector3:
        """Return a foot target: near the leg's workspace centre when ``plausible``."""
        rng = self.rng
        if plausible and name in self.legs:
            leg = self.robot.leg(name)
            cx, cy = leg.workspace.centre
            jitter = 0.05 if rng.random() < 0.9 else 0.5
            return Vector3(x=cx + rng.uniform(-jitter, jitter),
                           y=cy + rng.uniform(-jitter, jitter),
                           z=-self.robot.wheel_radius + rng.uniform(0.0, jitter))
        return Vector3(x=self.number(), y=self.number(), z=self.number())

    def vector(self, plausible: bool) -> Vector3:
        """Return a foot velocity: small when ``plausible``, else any number."""
        rng = self.rng
        if plausible and rng.random() < 0.9:
            return Vector3(x=rng.uniform(-0.5, 0.5), y=rng.uniform(-0.5, 0.5),
                           z=rng.uniform(-0.5, 0.5))
        return Vector3(x=self.number(), y=self.number(), z=self.number())

    def twist(self) -> TwistStamped:
        """Return a random cmd_vel_limited (a third plausible)."""
        rng = self.rng
        msg = TwistStamped()
        msg.header.frame_id = rng.choice(FRAME_IDS)
        if rng.random() < 0.3:
            msg.twist.linear.x, msg.twist.angular.z = rng.uniform(-0.3, 0.3), rng.uniform(-0.5,
                                                                                          0.5)
        else:
            for part in (msg.twist.linear, msg.twist.angular):
                part.x, part.y, part.z = self.number(), self.number(), self.number()
        return msg

    # -- services --------------------------------------------------------------------------

    def request(self, kind: str) -> Any:
        """Return a random request of service ``kind``."""
        rng = self.rng
        if kind == 'reset':
            return Trigger.Request()
        if kind == 'get_state':
            return GetState.Request()
        if kind == 'change_state':
            req = ChangeState.Request()
            req.transition.id = rng.choice(TRANSITIONS)
            req.transition.label = rng.choice(('', 'configure', 'activate', 'deactivate',
                                               'cleanup', 'bogus'))
            return req
        if kind == 'get_parameters':
            req = GetParameters.Request()
            req.names = [rng.choice(PARAMETER_NAMES) for _ in range(rng.randint(0, 4))]
            return req
        req = SetParameters.Request()
        req.parameters = [self.parameter() for _ in range(rng.randint(0, 3))]
        return req

    def parameter(self) -> Parameter:
        """Return a parameter message of a random name, type and value (types consistent)."""
        rng = self.rng
        value = ParameterValue()
        value.type = rng.choice((ParameterType.PARAMETER_BOOL, ParameterType.PARAMETER_INTEGER,
                                 ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_STRING,
                                 ParameterType.PARAMETER_DOUBLE_ARRAY))
        if value.type == ParameterType.PARAMETER_BOOL:
            value.bool_value = rng.random() < 0.5
        elif value.type == ParameterType.PARAMETER_INTEGER:
            value.integer_value = rng.randint(-2**63, 2**63 - 1)
        elif value.type == ParameterType.PARAMETER_DOUBLE:
            value.double_value = self.number()
        elif value.type == ParameterType.PARAMETER_STRING:
            value.string_value = self.name()
        else:
            value.double_array_value = [self.number() for _ in range(rng.randint(0, 5))]
        return Parameter(name=rng.choice(PARAMETER_NAMES), value=value)

    # -- sending ---------------------------------------------------------------------------

    def send(self, service_share: float = 0.02) -> str:
        """Publish one message or call one service (``service_share`` of them); its kind."""
        rng = self.rng
        pick = rng.random()
        if pick < service_share:
            kind = rng.choices(KINDS[2:], SERVICE_WEIGHTS)[0]
            client = self.clients[kind]
            if client.service_is_ready():
                self._pending.append((kind, client.call_async(self.request(kind))))
            else:
                kind = f'{kind} (not ready)'
        elif pick < service_share + (1.0 - service_share) * 0.65:
            kind = 'foot_targets'
            self.pub_targets.publish(self.foot_targets())
        else:
            kind = 'cmd_vel_limited'
            self.pub_cmd.publish(self.twist())
        self.sent[kind] += 1
        self._collect()
        return kind

    def _collect(self) -> None:
        """Count the service calls answered so far (and forget them)."""
        pending = []
        for kind, future in self._pending:
            if future.done():
                self.answered[kind] += 1
            else:
                pending.append((kind, future))
        self._pending = pending

    def call(self, executor: Executor, kind: str, request: Any,
             timeout: float = 5.0) -> Any:
        """Call service ``kind`` and wait for its answer (None without one within ``timeout``)."""
        client = self.clients[kind]
        if not client.wait_for_service(timeout_sec=timeout):
            return None
        future = client.call_async(request)
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        return future.result() if future.done() else None

    def bring_up(self, executor: Executor) -> str:
        """
        Take the bridge back to active through the lifecycle, then ``~/reset`` it.

        Returns the lifecycle state found first (``no answer`` if get_state did not answer).
        """
        first = ''
        for _ in range(4):
            state = self.call(executor, 'get_state', GetState.Request())
            label = state.current_state.label if state is not None else 'no answer'
            first = first or label
            if label not in BRING_UP:
                break
            req = ChangeState.Request()
            req.transition.id = BRING_UP[label]
            self.call(executor, 'change_state', req)
        self.call(executor, 'reset', Trigger.Request())
        return first

    @property
    def pending(self) -> int:
        """Return the service calls not answered yet."""
        self._collect()
        return len(self._pending)
