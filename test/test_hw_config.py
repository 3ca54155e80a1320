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


"""The hw_bridge section of config/chariot3.yaml, its validation, and agreement with the sim."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from chariot_gait.config import load_config
from chariot_hw.config import hw_from_params, HW_PARAMETERS, HwConfig, load_hw_config
from chariot_model.validation import ConfigError
from chariot_sim.params import SimParams

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'chariot3.yaml'


def section() -> dict[str, object]:
    """Return the hw_bridge parameters of the YAML file."""
    doc = yaml.safe_load(CONFIG.read_text(encoding='utf-8'))
    return doc['/**/hw_bridge']['ros__parameters']


def test_yaml_lists_exactly_the_declared_parameters_with_their_defaults() -> None:
    values = section()
    declared = {spec.name: spec.default for spec in HW_PARAMETERS}
    assert set(values) == set(declared)
    for name, default in declared.items():
        assert values[name] == default, name


def test_yaml_section_is_valid() -> None:
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    assert [b.name for b in hw.boards] == ['fl', 'fr', 'hl', 'hr', 'wheels']
    assert hw.joint_names[:3] == ('fl_yaw', 'fl_hip', 'fl_knee')
    assert len(hw.joint_names) == 14


def test_same_limits_as_the_sim_own_gains_for_5_ms() -> None:
    robot = load_config(CONFIG).robot
    hw = load_hw_config(CONFIG, robot)
    sim = SimParams()                    # the sim's gains, for its 1 kHz loop
    assert hw.tau_max == robot.joint_torque_max
    # the bridge's 5 ms loop needs softer gains (docs/hardware.md, "Gains")
    assert all(h < s for h, s in zip(hw.kp + hw.kd, sim.kp + sim.kd, strict=True))


@pytest.mark.parametrize('change, words', [
    ({'board_ids': [1, 1, 3, 4, 5]}, 'unique'),
    ({'board_names': ['fl', 'fr', 'hl', 'wheels', 'wheels']}, 'every leg'),
    ({'board_ids': [1, 2, 3]}, 'integers'),
    ({'torque_lsb': 0.00001}, '16-bit range'),
    ({'max_joint_speed': 500.0}, 'wrap ambiguous'),
    ({'board_timeout': 0.005}, 'must exceed'),
    ({'gear_ratio': [50.0, 0.0, 100.0, 30.0]}, 'gear_ratio must be in'),
    ({'control_period': 0.5}, 'control_period'),
    ({'sched_priority': 1.5}, 'integer'),
])
def test_bad_values_rejected_with_the_key(change: dict[str, object], words: str) -> None:
    robot = load_config(CONFIG).robot
    with pytest.raises(ConfigError, match=words):
        hw_from_params({**section(), **change}, robot)


def test_defaults_without_the_section(tmp_path: Path) -> None:
    robot = load_config(CONFIG).robot
    empty = tmp_path / 'empty.yaml'
    empty.write_text('{}\n', encoding='utf-8')
    assert isinstance(load_hw_config(empty, robot), HwConfig)
