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
Shared helpers of the ROS tests: the DDS environment, the node process, a probe node.

Every process that starts ROS nodes keeps DDS on this machine (shared memory, localhost
discovery) on its own domain: each test module passes a distinct ``domain_id``.  The node
under test runs in its own process, started with ``python -m chariot_ros.gait_node`` from
the source tree (the working directory is the repo, so the current code runs).  The probe
is an rclpy node in the pytest process with its own rclpy Context (the PyPI wheels re-exec
the interpreter once at start-up to set LD_LIBRARY_PATH, before pytest runs).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from chariot_model.schema import default_of
from chariot_ros.params import param_specs

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'
LEGS = ['fl', 'fr', 'hl', 'hr']
WHEEL_RADIUS = 0.30
TOPICS = {
    'foot_targets': MultiDOFJointTrajectory,
    'cmd_vel_limited': TwistStamped,
    'gait_state': DiagnosticArray,
    '/diagnostics': DiagnosticArray,
    'foot_markers': MarkerArray,
}


DOMAIN_OFFSET_VARIABLE = 'CHARIOT_TEST_DOMAIN_OFFSET'


def shifted_domain(domain_id: int) -> int:
    """
    Return the ROS_DOMAIN_ID a test module uses for its nominal ``domain_id``.

    ``$CHARIOT_TEST_DOMAIN_OFFSET`` shifts every test domain (wrapping within 1..232), so two
    checkouts can run the ROS tests side by side on one machine without hearing each other.
    """
    offset = int(os.environ.get(DOMAIN_OFFSET_VARIABLE, '0') or '0')
    return (domain_id + offset - 1) % 232 + 1


def stamp_s(msg: Any) -> float:
    """Return a message's header stamp in seconds."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def dds_env(domain_id: int) -> dict[str, str]:
    """Return the DDS variables of a test process on ``domain_id``."""
    return {'FASTDDS_BUILTIN_TRANSPORTS': 'SHM', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
            'ROS_DOMAIN_ID': str(domain_id)}


def node_env(domain_id: int) -> dict[str, str]:
    """Return the environment of a node process: ours plus the DDS variables."""
    env = dict(os.environ)
    env.update(dds_env(domain_id))
    env['PYTHONUNBUFFERED'] = '1'
    env['RCUTILS_LOGGING_BUFFERED_STREAM'] = '0'
    return env


GAIT_MODULE = 'chariot_ros.gait_node'


def node_command(*ros_args: str, params_file: Path | None = CONFIG,
                 module: str = GAIT_MODULE) -> list[str]:
    """Return the command line of a node (``python -m module``, default the gait node)."""
    args = [sys.executable, '-m', module, '--ros-args']
    if params_file is not None:
        args += ['--params-file', str(params_file)]
    return args + list(ros_args)


@dataclass
class NodeProcess:
    """The node under test, its output going to a log file."""

    popen: subprocess.Popen[bytes]
    log: Path

    def output(self) -> str:
        """Return what the node printed so far."""
        return self.log.read_text(encoding='utf-8', errors='replace')

    def alive(self) -> bool:
        """Tell whether the process still runs."""
        return self.popen.poll() is None

    def stop(self, timeout: float = 10.0) -> int:
        """Stop with SIGINT (Ctrl-C), kill if it hangs; return the exit code."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(timeout)
        return self.popen.returncode


def spawn_node(domain_id: int, log: Path, *ros_args: str,
               params_file: Path | None = CONFIG, module: str = GAIT_MODULE) -> NodeProcess:
    """Start a node (default: the gait node) in its own process on ``domain_id``."""
    with log.open('wb') as stream:
        popen = subprocess.Popen(node_command(*ros_args, params_file=params_file,
                                              module=module), cwd=ROOT,
                                 env=node_env(domain_id), stdout=stream,
                                 stderr=subprocess.STDOUT)
    return NodeProcess(popen=popen, log=log)


def run_node(domain_id: int, *ros_args: str, timeout: float = 20.0,
             params_file: Path | None = CONFIG) -> subprocess.CompletedProcess[str]:
    """Run the gait node to completion (for start-up failures); return its result."""
    return subprocess.run(node_command(*ros_args, params_file=params_file), cwd=ROOT,
                          env=node_env(domain_id), capture_output=True, text=True,
                          timeout=timeout, check=False)


@contextmanager
def environment(values: dict[str, str]) -> Iterator[None]:
    """Set environment variables for the duration of the block."""
    saved = {key: os.environ.get(key) for key in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, old in saved.items():
            if old is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = old


@dataclass
class Received:
    """One received message and its arrival time (time.monotonic)."""

    t: float
    msg: Any


class Probe:
    """A test-side node: publishes cmd_vel, records every output of the gait node."""

    def __init__(self, domain_id: int, stamped: bool = False) -> None:
        """Start an rclpy context of its own on ``domain_id`` with the DDS variables set."""
        self._env = environment(dds_env(domain_id))
        self._env.__enter__()
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(f'probe_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.msgs: dict[str, list[Received]] = defaultdict(list)
        for topic, kind in TOPICS.items():
            self.node.create_subscription(kind, topic, self._recorder(topic), 50)
        self.stamped = stamped
        self.cmd = self.node.create_publisher(TwistStamped if stamped else Twist, 'cmd_vel', 10)
        self.param_client = self.node.create_client(SetParameters, '/gait/set_parameters')

    def _recorder(self, topic: str) -> Callable[[Any], None]:
        def record(msg: Any) -> None:
            self.msgs[topic].append(Received(time.monotonic(), msg))
        return record

    def close(self) -> None:
        """Shut the probe down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self._env.__exit__(None, None, None)

    def clear(self) -> None:
        """Forget the messages received so far."""
        self.msgs.clear()

    def spin(self, seconds: float) -> None:
        """Process callbacks for ``seconds``."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.01, max(end - time.monotonic(), 0.0)))

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``predicate()`` holds; return whether it did within ``timeout``."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def twist(self, v: float, omega: float, stamp_age: float | None = 0.0,
              **extra: float) -> Any:
        """Build a command; ``stamp_age`` [s] before now for stamped mode; ``extra`` axes."""
        twist = Twist()
        twist.linear.x, twist.angular.z = v, omega
        for key, value in extra.items():
            part, axis = key.split('_')
            setattr(getattr(twist, part), axis, value)
        if not self.stamped:
            return twist
        msg = TwistStamped()
        msg.twist = twist
        if stamp_age is not None:
            now = self.node.get_clock().now().nanoseconds - int(stamp_age * 1e9)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 1_000_000_000)
        return msg

    def drive(self, v: float, omega: float, seconds: float, rate: float = 33.0,
              **kwargs: Any) -> None:
        """Publish a command at ``rate`` for ``seconds`` while spinning."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.cmd.publish(self.twist(v, omega, **kwargs))
            self.spin(1.0 / rate)

    def last(self, topic: str) -> Any:
        """Return the last message of ``topic`` (None if none yet)."""
        got = self.msgs.get(topic)
        return got[-1].msg if got else None

    def since(self, topic: str, t: float) -> list[Any]:
        """Return the messages of ``topic`` received after time.monotonic() ``t``."""
        return [r.msg for r in self.msgs.get(topic, []) if r.t >= t]

    def set_parameters(self, timeout: float = 5.0,
                       **values: Any) -> list[SetParametersResult]:
        """Set parameters of the gait node through its service; return the results."""
        assert self.param_client.wait_for_service(timeout_sec=timeout), 'no parameter service'
        request = SetParameters.Request()
        request.parameters = [Parameter(name, value=value).to_parameter_msg()
                              for name, value in values.items()]
        assert all(isinstance(p, ParameterMsg) for p in request.parameters)
        future = self.param_client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        assert future.done(), 'set_parameters timed out'
        return list(future.result().results)


@dataclass
class Chain:
    """
    A robot process (sim_node or chariot-hil) and the gait node on sim time, with a probe.

    ``got`` holds what the probe's extra subscriptions received (``odom`` always), in order.
    """

    robot: NodeProcess
    gait: NodeProcess
    probe: Probe
    got: dict[str, list[Any]]

    def alive(self) -> bool:
        """Tell whether both processes still run."""
        return self.robot.alive() and self.gait.alive()

    def output(self) -> str:
        """Return what both processes printed so far."""
        return self.robot.output() + self.gait.output()

    def sim_now(self) -> float:
        """Return the sim time [s] of the newest odometry."""
        return stamp_s(self.got['odom'][-1])

    def drive_for(self, seconds: float, v: float, omega: float = 0.0) -> None:
        """Publish (v, omega) until the odometry's sim time moved on by ``seconds``."""
        t0 = self.sim_now()
        while self.sim_now() - t0 < seconds:
            self.probe.drive(v, omega, 0.1)
            assert self.alive(), self.output()

    def limited_between(self, t0: float, t1: float) -> list[Any]:
        """Return the cmd_vel_limited messages stamped within [t0, t1] of sim time."""
        return [r.msg for r in self.probe.msgs['cmd_vel_limited'] if t0 <= stamp_s(r.msg) <= t1]


@contextmanager
def robot_chain(domain_id: int, logs: Path, robot_module: str, *robot_args: str,
                robot_params_file: Path | None = CONFIG,
                subscriptions: dict[str, tuple[Any, Any]] | None = None,
                timeout: float = 40.0) -> Iterator[Chain]:
    """
    Start ``robot_module`` and the gait node on sim time and a probe; yield once both are up.

    Up: odometry, foot_targets and a message on every extra subscription (topic -> (type,
    QoS)) arrived.  The processes are stopped and the probe closed on the way out.
    """
    robot = spawn_node(domain_id, logs / 'robot.log', '-p', 'use_sim_time:=true', *robot_args,
                       params_file=robot_params_file, module=robot_module)
    gait = spawn_node(domain_id, logs / 'gait.log', '-p', 'use_sim_time:=true')
    probe = Probe(domain_id)
    chain = Chain(robot, gait, probe, {'odom': []})
    try:
        wanted = {'odom': (Odometry, 100), **(subscriptions or {})}
        with environment({'ROS_DOMAIN_ID': str(domain_id)}):
            for topic, (kind, qos) in wanted.items():
                chain.got.setdefault(topic, [])
                probe.node.create_subscription(kind, topic, chain.got[topic].append, qos)
        up = probe.wait_for(lambda: all(chain.got[t] for t in wanted)
                            and bool(probe.msgs['foot_targets']) or not chain.alive(), timeout)
        assert up and chain.alive(), chain.output()
        yield chain
    finally:
        probe.close()
        gait.stop()
        robot.stop()


def integral_v(limited: list[Any]) -> float:
    """Return the integral [m] of cmd_vel_limited's linear.x over its stamps."""
    return sum(a.twist.linear.x * (stamp_s(b) - stamp_s(a))
               for a, b in zip(limited, limited[1:], strict=False))


def wait_until_up(probe: Probe, node: NodeProcess, timeout: float = 20.0) -> None:
    """Wait for the first foot_targets of the node; fail with its output if none come."""
    up = probe.wait_for(lambda: bool(probe.msgs.get('foot_targets')) or not node.alive(),
                        timeout)
    assert up and node.alive(), 'gait node did not come up:\n' + node.output()


def status_values(status: Any) -> dict[str, str]:
    """Return a DiagnosticStatus's key/values as a dict."""
    return {kv.key: kv.value for kv in status.values}


def gait_summary_status(probe: Probe) -> Any:
    """Return the gait node's newest /diagnostics summary (a DiagnosticStatus; None: none yet)."""
    for received in reversed(probe.msgs['/diagnostics']):
        for status in received.msg.status:
            if status.name == 'gait: gait':
                return status
    return None


def gait_summary(probe: Probe) -> dict[str, str] | None:
    """Return the key/values of the gait node's newest /diagnostics summary (None: none yet)."""
    status = gait_summary_status(probe)
    return None if status is None else status_values(status)


MODE_STATE_TIMEOUT = default_of(param_specs(), 'mode_state_timeout')


def gait_hears_robot(probe: Probe, timeout: float = MODE_STATE_TIMEOUT) -> bool:
    """
    Tell whether the gait node's newest summary has a locomotion_state younger than ``timeout``.

    ``timeout``: the gait node's ``mode_state_timeout`` (default: its declared default).

    The probe hearing the robot says nothing of the gait node: their discovery is their own,
    and a loaded machine can take seconds over it (mode requests are refused until then).
    """
    summary = gait_summary(probe)
    age = 'none' if summary is None else summary.get('robot_state_age', 'none')
    return age != 'none' and float(age) <= timeout


def leg_phases(state: DiagnosticArray) -> dict[str, str]:
    """Return the phase of every leg in a gait_state message."""
    return {s.name[4:]: status_values(s)['phase'] for s in state.status
            if s.name.startswith('leg ')}


def targets_finite(msg: MultiDOFJointTrajectory) -> bool:
    """Tell whether every foot target and velocity is finite."""
    point = msg.points[0]
    values = [c for t in point.transforms
              for c in (t.translation.x, t.translation.y, t.translation.z)]
    values += [c for w in point.velocities for c in (w.linear.x, w.linear.y, w.linear.z)]
    return all(math.isfinite(c) for c in values)
