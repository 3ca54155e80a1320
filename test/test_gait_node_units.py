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
ROS-free parts of the gait node: parameters vs. the YAML, command filter, markers, scripts.

No node process here: these run in the pytest process and need only the message packages.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticStatus
import pytest
import yaml

from chariot_gait.config import load_config
from chariot_gait.gait import FreeGait
from chariot_model.schema import flatten
from chariot_model.validation import ConfigError
from chariot_ros.command import CommandFilter, CommandLimits, Verdict
from chariot_ros.diagnostics import gait_state, Summary, summary_status
from chariot_ros.markers import MarkerBuilder
from chariot_ros.params import build_config, descriptor, NODE_SETTING_KEYS, param_specs
from chariot_ros.run import overrides

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'
NODE_KEYS = NODE_SETTING_KEYS


def yaml_values() -> dict[str, object]:
    """Return the gait node's parameters in config/chariot3.yaml (shared + gait sections)."""
    doc = yaml.safe_load(CONFIG.read_text(encoding='utf-8'))
    values = flatten(doc['/**']['ros__parameters'])
    values.update(flatten(doc['/**/gait']['ros__parameters']))   # any namespace
    return values


def defaults() -> dict[str, object]:
    """Return the declared defaults by name."""
    return {spec.name: spec.default for spec in param_specs()}


def test_yaml_has_exactly_the_declared_parameters() -> None:
    """Every YAML key is declared (so the file applies) and the defaults equal the file."""
    declared, values = defaults(), yaml_values()
    assert set(values) == set(declared), set(values) ^ set(declared)
    for name, value in values.items():
        assert type(value) is type(declared[name]), name       # ROS parameter types
        assert value == declared[name], name
    for key in NODE_KEYS:
        assert key in values


def test_descriptors_have_descriptions_and_ranges() -> None:
    """Each parameter is described; every number has a range containing its default."""
    for spec in param_specs():
        desc = descriptor(spec)
        assert desc.description, spec.name
        if isinstance(spec.default, float):
            (rng,) = desc.floating_point_range
            assert rng.from_value <= spec.default <= rng.to_value, spec.name


def test_build_config_matches_the_library_loader() -> None:
    """The node's validation builds the same objects as chariot_gait.config.load_config."""
    cfg = build_config(defaults())
    lib = load_config(CONFIG)
    assert cfg.robot == lib.robot and cfg.swing == lib.swing and cfg.gait == lib.gait()
    assert cfg.settings.cmd_vel_timeout == 0.5


def test_gait_type_free_va() -> None:
    """gait_type: free_va runs the velocity-aware rule and blended swing of the file."""
    values = defaults()
    values['gait_type'] = 'free_va'
    cfg = build_config(values)
    assert cfg.gait == load_config(CONFIG).gait('free_va')
    assert (cfg.gait.lift_rule, cfg.gait.swing_path) == ('velocity_aware', 'blended')
    values['free_va.lift_rule'] = 'fastest'
    with pytest.raises(ConfigError, match='lift_rule'):
        build_config(values)


@pytest.mark.parametrize(('name', 'value', 'needle'), [
    ('cmd_vel_timeout', 0.0, 'cmd_vel_timeout'),
    ('max_linear_speed', 0.0, 'max_linear_speed'),
    ('timeout_ramp_time', -1.0, 'timeout_ramp_time'),
    ('swing.v_r', -0.5, 'swing.v_r'),
    ('gait_type', 'trot', 'gait_type'),
    ('t_cr', 0.01, 't_cr'),
    ('robot.leg_base_x', [0.46, 0.46, -0.46], 'robot.leg_base_x'),
])
def test_build_config_rejects(name: str, value: object, needle: str) -> None:
    """Bad values raise ConfigError naming the parameter."""
    values = defaults()
    values[name] = value
    with pytest.raises(ConfigError, match=needle.replace('.', r'\.')):
        build_config(values)


def test_command_filter_rejects_clamps_and_times_out() -> None:
    """NaN/Inf rejected without refreshing; clamping keeps the curvature; ramp to zero."""
    f = CommandFilter(CommandLimits(max_linear=1.0, max_angular=1.0, timeout=0.5,
                                    ramp_time=0.5))
    assert f.target(0.0) == (0.0, 0.0)
    assert f.offer(0.0, (0.4, 0.0, 0.0), (0.0, 0.0, 0.2)).verdict is Verdict.ACCEPTED
    assert f.offer(0.4, (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0)).verdict is Verdict.REJECTED
    assert f.offer(0.45, (0.1, 0.0, 0.0), (0.0, math.inf, 0.0)).verdict is Verdict.REJECTED
    assert f.target(0.5) == (0.4, 0.2)
    assert f.target(0.75) == pytest.approx((0.2, 0.1))          # half-way down the ramp
    assert f.target(1.0) == (0.0, 0.0)
    assert f.target(-1.0) == (0.0, 0.0)                          # clock went back
    got = f.offer(2.0, (4.0, 0.0, 0.0), (0.0, 0.0, 2.0))
    assert got.verdict is Verdict.CLAMPED
    assert (got.v, got.omega) == pytest.approx((1.0, 0.5))
    assert f.offer(2.1, (0.1, 0.3, 0.0), (0.0, 0.0, 0.0)).ignored_axes
    assert f.offer(3.0, (0.1, 0.0, 0.0), (0.0, 0.0, 0.0), stamp=2.0).verdict is Verdict.STALE
    assert f.offer(3.0, (0.1, 0.0, 0.0), (0.0, 0.0, 0.0), stamp=0.0).verdict is Verdict.ACCEPTED
    assert (f.stats.rejected, f.stats.stale, f.stats.clamped) == (2, 1, 1)


def test_markers_and_gait_state_of_a_walk() -> None:
    """Markers and gait_state built from real gait outputs have the contract's shape."""
    lib = load_config(CONFIG)
    gait = FreeGait(lib.robot, lib.swing, lib.gait())
    builder = MarkerBuilder(lib.robot)
    for _ in range(100):
        out = gait.step(0.25, 0.0, 0.03)
    markers = builder.build(out, gait_state(out, None).header.stamp).markers
    assert [m.ns for m in markers].count('feet') == 4
    polygon = markers[-1]
    assert polygon.ns == 'support_polygon' and len(polygon.points) >= 4
    assert all(p.z == pytest.approx(-0.30) for p in polygon.points)
    names = [s.name for s in gait_state(out, None).status]
    assert names[:4] == ['leg fl', 'leg fr', 'leg hl', 'leg hr']
    assert names[4:6] == ['group fl fr', 'group hl hr']


def test_summary_says_how_old_the_robots_state_is() -> None:
    """``robot_state_age``: ``none`` before the first locomotion_state, then its age."""
    base = dict(command_age=math.inf, timed_out=False, commanded=False, received=0, rejected=0,
                stale=0, clamped=0, restriction_active=False, overruns=0, errors=0,
                new_rejected=0, new_overruns=0, new_errors=0, gait_type='free', cycles=0)

    def age(**kw: float) -> str:
        values = {v.key: v.value for v in summary_status('gait', Summary(**base, **kw)).values}
        return values['robot_state_age']
    assert age() == 'none'
    assert age(report_age=0.25) == '0.25'
    assert age(report_age=math.inf) == 'none'


def test_summary_says_a_timed_out_command_in_wheel_mode_stops_balanced() -> None:
    """cmd_vel timed out: standing on the legs; in wheel mode stopping on the wheels, no fault."""
    base = dict(command_age=1.0, timed_out=True, commanded=True, received=10, rejected=0,
                stale=0, clamped=0, restriction_active=False, overruns=0, errors=0,
                new_rejected=0, new_overruns=0, new_errors=0, gait_type='free', cycles=100)
    legs = summary_status('gait', Summary(**base, mode='leg_wheel', phase='walk'))
    wheels = summary_status('gait', Summary(**base, mode='wheel', phase='balance'))
    assert legs.message == 'command timed out, standing'
    assert wheels.message == ('command timed out: stopping, balanced on the wheels (wheel '
                              'mode; not a fault)')
    for status in (legs, wheels):
        assert status.level == DiagnosticStatus.WARN
        assert {v.key: v.value for v in status.values}['command_timed_out'] == 'true'


def test_chariot_run_overrides_from_the_file() -> None:
    """chariot-run passes the shared and the node's own section as overrides."""
    params = {p.name: p.value for p in overrides(CONFIG, 'gait')}
    assert list(params['robot.leg_names']) == ['fl', 'fr', 'hl', 'hr']
    assert params['swing.h_lift'] == 0.15 and params['cmd_vel_timeout'] == 0.5
    assert params['tf_prefix'] == '' and 'physics_dt' not in params    # not the sim's


def test_chariot_run_overrides_narrower_section_wins(tmp_path: Path) -> None:
    """``/**``, ``/**/gait``, ``/gait``, ``gait``: each narrower key overrides the wider."""
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters: {t_cr: 0.1, gait_period: 0.02, swing: {v_up: 1.0}}\n'
                    '/**/gait:\n  ros__parameters: {t_cr: 0.2, markers_period: 0.3}\n'
                    'gait:\n  ros__parameters: {t_cr: 0.3}\n'
                    '/**/sim:\n  ros__parameters: {physics_dt: 0.002}\n', encoding='utf-8')
    params = {p.name: p.value for p in overrides(path, 'gait')}
    assert params == {'t_cr': 0.3, 'gait_period': 0.02, 'swing.v_up': 1.0,
                      'markers_period': 0.3}
    assert {p.name: p.value for p in overrides(path, 'hw_bridge')} == {
        't_cr': 0.1, 'gait_period': 0.02, 'swing.v_up': 1.0}
    path.write_text('gait:\n  ros__parameters: {t_cr: 0.1}\ngait:\n  ros__parameters: {}\n',
                    encoding='utf-8')
    with pytest.raises(ConfigError, match='twice'):
        overrides(path, 'gait')


def setup_scripts() -> dict[str, str]:
    """Return setup.py's CONSOLE_SCRIPTS as name -> target."""
    tree = ast.parse((ROOT / 'setup.py').read_text(encoding='utf-8'))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == 'CONSOLE_SCRIPTS' for t in node.targets):
            entries = ast.literal_eval(node.value)
            return dict((part.strip() for part in e.split('=')) for e in entries)
    raise AssertionError('no CONSOLE_SCRIPTS in setup.py')


def test_console_scripts() -> None:
    """gait_node and chariot-run are console scripts of the package."""
    scripts = setup_scripts()
    assert scripts['gait_node'] == 'chariot_ros.gait_node:main'
    assert scripts['chariot-run'] == 'chariot_ros.run:main'
    assert scripts['chariot-sweep'] == 'chariot_sim.sweep:main'
