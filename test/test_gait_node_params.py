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
The gait node's TwistStamped mode and its parameter validation (real rclpy + Fast DDS).

One node process with ``cmd_vel_stamped: true`` serves the stamped and set-parameter tests;
the start-up tests run the node to its (failing) end.  ``-p`` overrides name the node
(``gait:name:=value``): the params file's ``gait:`` section beats un-prefixed ones.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
import time

import pytest
from ros_helpers import (CONFIG, NodeProcess, Probe, run_node, shifted_domain, spawn_node,
                         wait_until_up)

DOMAIN_ID = shifted_domain(72)


@pytest.fixture(scope='module')
def node(tmp_path_factory: pytest.TempPathFactory) -> Iterator[NodeProcess]:
    """Run the gait node with cmd_vel as TwistStamped."""
    proc = spawn_node(DOMAIN_ID, tmp_path_factory.mktemp('gait') / 'gait.log',
                      '-p', 'gait:cmd_vel_stamped:=true')
    yield proc
    proc.stop()


@pytest.fixture(scope='module')
def probe(node: NodeProcess) -> Iterator[Probe]:
    """Start a probe publishing TwistStamped commands."""
    p = Probe(DOMAIN_ID, stamped=True)
    wait_until_up(p, node)
    yield p
    p.close()


def moving(probe: Probe, start: float) -> bool:
    """Tell whether some cmd_vel_limited since ``start`` moves the body."""
    return any(m.twist.linear.x > 0.0 for m in probe.since('cmd_vel_limited', start))


def test_stamped_commands_drive(probe: Probe) -> None:
    """Drive with TwistStamped commands: a fresh stamp or none moves the robot."""
    topics = dict(probe.node.get_topic_names_and_types())
    assert 'geometry_msgs/msg/TwistStamped' in topics.get('/cmd_vel', [])
    start = time.monotonic()
    probe.drive(0.2, 0.0, 0.5)
    assert moving(probe, start)
    time.sleep(0.01)
    start = time.monotonic()
    probe.drive(0.2, 0.0, 0.3, stamp_age=None)     # zero stamp: taken as unstamped
    assert moving(probe, start)


def test_stale_stamped_commands_are_dropped(node: NodeProcess, probe: Probe) -> None:
    """Commands stamped older than cmd_vel_timeout do not move the robot."""
    probe.drive(0.0, 0.0, 2.5)                     # stand, feet down
    start = time.monotonic()
    probe.drive(0.2, 0.0, 1.0, stamp_age=2.0)
    limited = [m.twist.linear.x for m in probe.since('cmd_vel_limited', start)]
    assert limited and max(limited) == 0.0
    assert 'older than cmd_vel_timeout dropped' in node.output()


def test_set_parameters_rejects_bad_values(probe: Probe) -> None:
    """The on-set-parameters callback rejects bad values with the parameter's name."""
    cases = {'cmd_vel_timeout': 0.0, 'max_linear_speed': -1.0, 'swing.v_r': 0.0,
             'halt_remedy': 'fly', 't_cr': 0.01}
    for name, value in cases.items():
        (result,) = probe.set_parameters(**{name: value})
        assert not result.successful, name
        assert name in result.reason, (name, result.reason)
    (result,) = probe.set_parameters(gait_period=0.05)
    assert not result.successful and 'read-only' in result.reason


def test_set_parameters_accepts_and_applies(probe: Probe) -> None:
    """A valid max_linear_speed is taken into use at once."""
    (result,) = probe.set_parameters(max_linear_speed=0.1)
    assert result.successful, result.reason
    start = time.monotonic()
    probe.drive(0.5, 0.0, 0.5)
    limited = [m.twist.linear.x for m in probe.since('cmd_vel_limited', start)]
    assert limited and max(limited) <= 0.1 + 1e-12
    (result,) = probe.set_parameters(max_linear_speed=1.0)
    assert result.successful


@pytest.mark.parametrize(('args', 'needle'), [
    (['-p', 'gait:cmd_vel_timeout:=0.0'], 'cmd_vel_timeout'),
    (['-p', 'gait:cmd_vel_timeout:=-1.0'], 'cmd_vel_timeout'),
    (['-p', 'gait:swing.v_up:=0.0'], 'swing.v_up'),
    (['-p', 'gait:gait_type:=trot'], 'gait_type'),
    (['-p', 'gait:max_angular_speed:=1'], 'max_angular_speed'),
])
def test_bad_start_up_parameters_exit_non_zero(args: list[str], needle: str) -> None:
    """Bad values at start-up: a clear error naming the parameter, exit code 1."""
    result = run_node(DOMAIN_ID, *args)
    output = result.stdout + result.stderr
    assert result.returncode == 1, output
    assert 'invalid parameters' in output and needle in output, output
    assert 'Traceback' not in output


def test_bad_parameter_file_exits_non_zero(tmp_path: Path) -> None:
    """A parameter file with a bad shared value is rejected the same way."""
    bad = tmp_path / 'bad.yaml'
    bad.write_text(CONFIG.read_text(encoding='utf-8').replace(
        'workspace_r_max: 0.60', 'workspace_r_max: 0.20'), encoding='utf-8')
    result = run_node(DOMAIN_ID, params_file=bad)
    output = result.stdout + result.stderr
    assert result.returncode == 1, output
    assert 'r_min < r_max' in output, output
