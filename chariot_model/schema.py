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
The one parameter schema type of Chariot: name, type, default, range, description, read-only.

Each node's parameters are one tuple of :class:`ParamSpec` defined next to the code that uses
them (the robot's in :mod:`chariot_model.geometry`, the gait's in :mod:`chariot_gait.config`,
the sim's in :mod:`chariot_sim.params`, the bridge's in :mod:`chariot_hw.config`, the gait
node's own in :mod:`chariot_ros.params`).  From that tuple come the ROS declarations
(descriptors with ranges, :mod:`chariot_ros.params`), the validation of values from any source
(:func:`check_values`: a YAML file read without ROS, or the values rclpy declared) and the
defaults of the settings dataclasses (:func:`default_of`).  ``config/chariot3.yaml`` holds the
same defaults; ``test/test_param_schema.py`` fails when the two disagree.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
import math
from typing import Any

from chariot_model.validation import ConfigError


@dataclass(frozen=True)
class ParamSpec:
    """
    One parameter: name (dotted), default, description and admissible values.

    The type is the default's: bool, int, float, str, or a list of one of those (a float
    parameter also takes an int).  ``low``/``high`` bound numbers (each element of a list),
    ``choices`` bound strings.
    """

    name: str
    default: Any
    description: str
    low: float | None = None        # inclusive range of a number parameter
    high: float | None = None
    read_only: bool = False         # needs a restart (geometry, topic types, timer periods)
    choices: tuple[str, ...] = ()

    @property
    def kind(self) -> type:
        """Return the element type: bool, int, float or str."""
        if isinstance(self.default, list):
            return type(self.default[0]) if self.default else float
        return type(self.default)

    @property
    def is_list(self) -> bool:
        """Tell whether the parameter is a list."""
        return isinstance(self.default, list)

    def check(self, value: Any) -> Any:
        """Return ``value`` as this parameter's type, or raise :class:`ConfigError`."""
        if self.is_list:
            if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
                raise ConfigError(f'{self.name} must be a list of {self.kind.__name__}, '
                                  f'got {value!r}')
            return [self._element(v) for v in value]
        return self._element(value)

    def _element(self, value: Any) -> Any:
        kind = self.kind
        if kind is bool:
            if not isinstance(value, bool):
                raise ConfigError(f'{self.name} must be true or false, got {value!r}')
            return value
        if kind is str:
            if not isinstance(value, str):
                raise ConfigError(f'{self.name} must be a string, got {value!r}')
            if self.choices and value not in self.choices:
                raise ConfigError(f'{self.name} must be one of {", ".join(self.choices)}, '
                                  f'got {value!r}')
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'{self.name} must be a number, got {value!r}')
        if kind is int and not isinstance(value, int):
            raise ConfigError(f'{self.name} must be an integer, got {value!r}')
        if not math.isfinite(value):
            raise ConfigError(f'{self.name} must be finite, got {value!r}')
        if (self.low is not None and value < self.low) or \
                (self.high is not None and value > self.high):
            raise ConfigError(f'{self.name} must be in [{self.low:g}, {self.high:g}], '
                              f'got {value!r}')
        return int(value) if kind is int else float(value)


def default_of(specs: Iterable[ParamSpec], name: str) -> Any:
    """Return the default of parameter ``name`` (a list default as a tuple, for dataclasses)."""
    for spec in specs:
        if spec.name == name:
            return tuple(spec.default) if spec.is_list else spec.default
    raise KeyError(name)


def check_values(specs: Iterable[ParamSpec], given: Mapping[str, Any],
                 section: str = '') -> dict[str, Any]:
    """
    Return every parameter of ``specs``: the checked value of ``given``, else its default.

    ``given`` maps dotted names to values (:func:`flatten` a YAML section first); a name not
    in ``specs`` is an error, as a typo would otherwise be silently ignored.
    """
    specs = tuple(specs)
    known = {spec.name for spec in specs}
    unknown = sorted(set(given) - known)
    where = f'{section}: ' if section else ''
    if unknown:
        raise ConfigError(f'{where}unknown parameter(s) {", ".join(unknown)}')
    try:
        return {spec.name: spec.check(given[spec.name]) if spec.name in given
                else spec.check(spec.default) for spec in specs}
    except ConfigError as exc:
        raise ConfigError(f'{where}{exc}') from None


def nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Turn dotted names ``{'a.b': 1}`` into nested mappings ``{'a': {'b': 1}}``."""
    tree: dict[str, Any] = {}
    for name, value in flat.items():
        node = tree
        parts = name.split('.')
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return tree


def flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Inverse of :func:`nest`: nested mappings (a YAML section) to dotted names."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat
