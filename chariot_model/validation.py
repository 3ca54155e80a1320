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
Validation helpers shared by every ROS-free configuration object of Chariot.

:class:`ConfigError` is the one error type for a bad configuration value, whatever layer
reads it; the small helpers check numbers and look values up in nested parameter mappings.
Imports nothing of Chariot (the bottom of :mod:`chariot_model`).
"""

from __future__ import annotations

from collections.abc import Mapping
import math
from typing import Any


class ConfigError(ValueError):
    """A configuration value is missing, malformed or out of range."""


def require(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


def finite(name: str, value: float) -> float:
    require(isinstance(value, (int, float)) and not isinstance(value, bool),
            f'{name} must be a number, got {value!r}')
    require(math.isfinite(value), f'{name} must be finite, got {value!r}')
    return float(value)


def positive(name: str, value: float) -> float:
    value = finite(name, value)
    require(value > 0.0, f'{name} must be > 0, got {value!r}')
    return value


def get(params: Mapping[str, Any], dotted: str, default: Any = None) -> Any:
    node: Any = params
    for part in dotted.split('.'):
        if not isinstance(node, Mapping) or part not in node:
            if default is None:
                raise ConfigError(f'missing parameter {dotted!r}')
            return default
        node = node[part]
    return node
