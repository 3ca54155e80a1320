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
One parameter schema per node, one place for each default: the schema and the YAML agree.

Every section of config/chariot3.yaml holds exactly the parameters of its schema with the
schema's defaults; every spec has a description, every number a range; the schema's checks
turn a wrong type or range into a ConfigError naming the parameter.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from chariot_gait.config import config_from_document, GAIT_PARAMETERS
from chariot_hw.config import HW_PARAMETERS
from chariot_model.balance import WHEEL_MODE_PARAMETERS
from chariot_model.geometry import ROBOT_PARAMETERS
from chariot_model.modes import MODE_PARAMETERS
from chariot_model.params_file import node_section, read_parameter_file, SHARED
from chariot_model.schema import check_values, flatten, ParamSpec
from chariot_model.validation import ConfigError
from chariot_ros.params import build_config, NODE_PARAMETERS
from chariot_sim.params import SIM_PARAMETERS

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'
SECTIONS = {
    SHARED: ROBOT_PARAMETERS + WHEEL_MODE_PARAMETERS + MODE_PARAMETERS,
    'gait': GAIT_PARAMETERS + NODE_PARAMETERS,
    'sim': SIM_PARAMETERS,
    'hw_bridge': HW_PARAMETERS,
}


@pytest.mark.parametrize('section', sorted(SECTIONS))
def test_yaml_section_is_the_schema_with_its_defaults(section: str) -> None:
    values = flatten(node_section(read_parameter_file(CONFIG), section))
    specs = SECTIONS[section]
    defaults = {spec.name: spec.default for spec in specs}
    assert sorted(values) == sorted(defaults), 'YAML and schema name different parameters'
    differ = {name: (values[name], defaults[name]) for name in defaults
              if values[name] != defaults[name]}
    assert not differ, f'{section}: YAML value vs schema default: {differ}'
    assert check_values(specs, values, section) == defaults


@pytest.mark.parametrize('section', sorted(SECTIONS))
def test_every_spec_is_described_and_bounded(section: str) -> None:
    names = [spec.name for spec in SECTIONS[section]]
    assert len(names) == len(set(names)), 'a parameter defined twice'
    for spec in SECTIONS[section]:
        assert len(spec.description) > 10, spec.name
        if spec.kind in (int, float) and not spec.name.endswith('ids'):
            assert spec.low is not None and spec.high is not None, f'{spec.name}: no range'
            assert all(spec.low <= v <= spec.high for v in (
                spec.default if spec.is_list else [spec.default])), spec.name
        spec.check(spec.default)


@pytest.mark.parametrize('value, words', [
    ('abc', 'must be a number'), ([0.5], 'must be a number'), (True, 'must be a number'),
    (-1.0, 'must be in'), (float('nan'), 'must be finite'),
])
def test_a_wrong_value_names_the_parameter(value: object, words: str) -> None:
    spec = ParamSpec('cmd_vel_timeout', 0.5, 'a timeout of the test', 0.0, 60.0)
    with pytest.raises(ConfigError, match=f'cmd_vel_timeout {words}'):
        spec.check(value)


def test_unknown_and_mistyped_names_are_rejected() -> None:
    with pytest.raises(ConfigError, match='sim: unknown parameter.*physics_dtt'):
        check_values(SIM_PARAMETERS, {'physics_dtt': 0.001}, 'sim')
    with pytest.raises(ConfigError, match='terrain must be one of flat, rough'):
        check_values(SIM_PARAMETERS, {'terrain': 'lava'}, 'sim')
    assert check_values(SIM_PARAMETERS, {'rough_size': 16})['rough_size'] == 16.0


@pytest.mark.parametrize('gait', ['free', 'creep', 'free_va'])
def test_a_partial_gait_block_loads_as_the_node_declares_it(gait: str) -> None:
    """
    A file whose gait block names only its groups gives the gait the node would declare.

    One rule for every per-gait key: what the file leaves out takes the schema's default for
    that gait, in the ROS-free loader as in the gait node (its declared parameters).
    """
    doc = read_parameter_file(CONFIG)
    section = dict(node_section(doc, 'gait'))
    section[gait] = {'groups': section[gait]['groups']}
    section['gait_type'] = gait
    loaded = config_from_document({SHARED: {'ros__parameters': node_section(doc, SHARED)},
                                   'gait': {'ros__parameters': section}}).gait(gait)
    declared = {s.name: s.default for s in (*ROBOT_PARAMETERS, *GAIT_PARAMETERS,
                                            *NODE_PARAMETERS)}
    declared['gait_type'] = gait
    assert loaded == build_config(declared).gait
    if gait == 'creep':
        assert loaded.restrict_always and loaded.halt_remedy == 'none'
