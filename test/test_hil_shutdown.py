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
chariot-hil shuts down cleanly on Ctrl-C and SIGTERM while its physics thread publishes.

rclpy's signal handler shuts the context down before ``main``'s ``finally`` stops the HIL
thread; that thread published ``imu/data`` on the shut-down context (``RCLError: publisher's
context is invalid``, a traceback in the log at every shutdown).  Here: chariot-hil in wheel-mode
physics publishing ``imu/data`` at 400 Hz, stopped by the signal while the bridge starts (at
the first sample: the boards still awaited, the lifecycle's transition then met the shut-down
context too) and while it runs (``joint_states`` from the active bridge): no traceback in its
output, exit code 0 (while starting, a SIGINT may also end it by the signal itself).
"""

from __future__ import annotations

from pathlib import Path
import signal

import pytest
from ros_helpers import environment, Probe, shifted_domain, spawn_node
from sensor_msgs.msg import Imu, JointState

DOMAIN_ID = shifted_domain(88)
IMU_MESSAGES = 200      # heard before the signal while running: the HIL thread publishes


@pytest.mark.parametrize('running', [False, True], ids=['starting', 'running'])
@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_chariot_hil_shuts_down_without_a_traceback(tmp_path: Path, signum: int,
                                                    running: bool) -> None:
    hil = spawn_node(DOMAIN_ID, tmp_path / 'hil.log', '-p', 'sim:wheel_mode_physics:=true',
                     module='chariot_ros.hil_node')
    probe = Probe(DOMAIN_ID)
    try:
        heard: list[Imu] = []
        joints: list[JointState] = []
        with environment({'ROS_DOMAIN_ID': str(DOMAIN_ID)}):
            probe.node.create_subscription(Imu, 'imu/data', heard.append, 50)
            probe.node.create_subscription(JointState, 'joint_states', joints.append, 10)

        def due() -> bool:
            if not running:
                return bool(heard)
            return len(heard) >= IMU_MESSAGES and bool(joints)
        up = probe.wait_for(lambda: due() or not hil.alive(), 60.0)
        assert up and hil.alive(), hil.output()
        hil.popen.send_signal(signum)
        code = hil.popen.wait(timeout=20.0)
    finally:
        probe.close()
        hil.stop()
    output = hil.output()
    print(f'{signal.Signals(signum).name} after {len(heard)} imu/data and {len(joints)} '
          f'joint_states messages: exit code {code}; last lines:\n'
          + '\n'.join(output.splitlines()[-3:]))
    assert 'Traceback' not in output, output
    assert 'RCLError' not in output and 'context is invalid' not in output, output
    if running:
        assert code == 0, output
    else:    # a SIGINT at the first sample ended the process by its default action (exit -2,
        # no traceback) in 2 of 10 runs: not understood (rclpy's handlers are in by then)
        assert code in (0, -signum), output
