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
ROS-side fuzzing of hw_bridge in chariot-hil (:mod:`chariot_ros.ros_fuzz`, bench_ros_fuzz.py).

chariot-hil in a process of its own (ROS_DOMAIN_ID ``shifted_domain(171)``), a few hundred
random foot_targets, cmd_vel_limited and service calls from a probe: the process stays up, its
joint_states stay finite and within tau_max, and it publishes again after the fuzz.  First the
two requests the fuzz found fatal: a lifecycle transition the state does not have and
use_sim_time at run time.  The output checks are tried on bad messages first, so the test
would notice a broken bound.
"""

from __future__ import annotations

import math
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_helpers import CONFIG, Probe, shifted_domain, spawn_node
from sensor_msgs.msg import JointState

from chariot_model.geometry import load_robot
from chariot_ros.ros_fuzz import OutputWatch, RosFuzzer

DOMAIN_ID = shifted_domain(171)
MESSAGES = 400
RATE = 200.0             # [1/s]


def joint_state(effort: float, position: float = 0.0) -> JointState:
    """Return a joint_states message of one knee and one wheel."""
    msg = JointState()
    msg.name = ['fl_knee', 'wheel_left']
    msg.position = [position, 0.0]
    msg.velocity = [0.0, 0.0]
    msg.effort = [effort, 0.0]
    return msg


def test_output_watch_catches_unbounded_joint_states() -> None:
    robot = load_robot(CONFIG)
    watch = OutputWatch(robot.joint_torque_max)
    watch.on_joints(joint_state(robot.joint_torque_max[2]))       # at the limit: fine
    assert watch.bounded()
    watch.on_joints(joint_state(robot.joint_torque_max[2] + 0.01))
    assert watch.over_tau == 1 and not watch.bounded()
    watch.on_joints(joint_state(0.0, position=math.nan))
    watch.on_joints(joint_state(math.inf))
    assert watch.nonfinite == 2 and watch.over_tau == 2


def test_fuzzed_bridge_stays_up_and_bounded(tmp_path: Path) -> None:
    robot = load_robot(CONFIG)
    hil = spawn_node(DOMAIN_ID, tmp_path / 'hil.log', module='chariot_ros.hil_node')
    probe = Probe(DOMAIN_ID)
    try:
        watch = OutputWatch(robot.joint_torque_max)
        probe.node.create_subscription(JointState, 'joint_states', watch.on_joints, 100)
        probe.node.create_subscription(DiagnosticArray, '/diagnostics', watch.on_diagnostics,
                                       100)
        fuzzer = RosFuzzer(probe.node, robot, seed=2)
        assert probe.wait_for(lambda: watch.joint_states > 0 or not hil.alive(), 60.0), \
            hil.output()
        # regressions found by the fuzz: a transition the state does not have ended the
        # process (rclpy raised out of the executor); use_sim_time stopped every output
        bad = ChangeState.Request()
        bad.transition.id = Transition.TRANSITION_ON_CONFIGURE_SUCCESS
        assert fuzzer.call(probe.executor, 'change_state', bad).success is False
        sim_time = SetParameters.Request()
        sim_time.parameters = [Parameter(name='use_sim_time', value=ParameterValue(
            type=ParameterType.PARAMETER_BOOL, bool_value=True))]
        result = fuzzer.call(probe.executor, 'set_parameters', sim_time)
        assert result.results[0].successful is False
        before = watch.joint_states
        assert probe.wait_for(lambda: watch.joint_states > before + 20, 10.0), hil.output()
        for _ in range(MESSAGES):
            fuzzer.send(service_share=0.05)
            probe.spin(1.0 / RATE)
        assert hil.alive(), hil.output()
        assert sum(fuzzer.sent.values()) == MESSAGES
        assert fuzzer.sent['foot_targets'] > 100 and fuzzer.sent['cmd_vel_limited'] > 50
        fuzzer.bring_up(probe.executor)
        before, diagnostics = watch.joint_states, watch.diagnostics
        assert probe.wait_for(lambda: watch.joint_states > before + 20
                              and watch.diagnostics > diagnostics, 20.0), hil.output()
        assert hil.alive(), hil.output()
        assert watch.bounded(), (watch.nonfinite, watch.over_tau)
        assert sum(fuzzer.answered.values()) > 0                   # the services answered
        assert watch.targets_seen > 50, watch.last_bridge          # the fuzz reached it
    finally:
        probe.close()
        hil.stop()
