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
The one reader of Chariot parameter files (ROS 2 ``--params-file`` layout), ROS-free.

A parameter file maps node names to ``{ros__parameters: {...}}``.  :func:`read_parameter_file`
reads one strictly: UTF-8 only, valid YAML, a mapping at the top, and no key given twice in
any mapping (PyYAML would silently keep the last one).  :func:`node_section` finds a node's
parameters under any of the keys ROS 2 matches for it (``gait``, ``/gait``, ``/**/gait``,
``/**``), so one file serves a node whatever namespace it runs in.
Every failure is a :class:`chariot_model.validation.ConfigError` naming the file.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from chariot_model.validation import ConfigError

SHARED = '/**'     # the section every node reads: the robot geometry


class _StrictLoader(yaml.SafeLoader):
    """A safe YAML loader that rejects a key repeated in one mapping."""


def _mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> Any:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        line = key_node.start_mark.line + 1
        if key in seen:
            raise ConfigError(f'key {key!r} given twice (lines {seen[key]} and {line})')
        seen[key] = line
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)


def parse_parameter_text(text: str, origin: str = '<text>') -> dict[str, Any]:
    """Parse the text of a parameter file; raise :class:`ConfigError` naming ``origin``."""
    try:
        doc = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except ConfigError as exc:
        raise ConfigError(f'{origin}: {exc}') from None
    except yaml.YAMLError as exc:
        raise ConfigError(f'{origin} is not valid YAML: {" ".join(str(exc).split())}') from None
    if doc is None:
        doc = {}
    if not isinstance(doc, Mapping):
        raise ConfigError(f'{origin} is not a parameter file (its top level is not a mapping)')
    return dict(doc)


def read_parameter_file(path: str | Path) -> dict[str, Any]:
    """Read a parameter file strictly (see the module docstring)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f'cannot read configuration {path}: {exc.strerror}') from None
    try:
        text = raw.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ConfigError(f'{path} is not UTF-8 text (byte {exc.start}: '
                          f'{raw[exc.start:exc.start + 1]!r})') from None
    return parse_parameter_text(text, str(path))


def section_keys(node: str) -> tuple[str, ...]:
    """Return the keys of a file that address node ``node`` in any namespace, widest first."""
    return (SHARED, f'/**/{node}', f'/{node}', node)


def node_section(doc: Mapping[str, Any], node: str) -> dict[str, Any]:
    """
    Return the ``ros__parameters`` of ``node`` in ``doc`` (``{}`` if absent).

    ``node`` is a node name or :data:`SHARED`; the node's own keys are merged in the order
    of :func:`section_keys` (a narrower key wins), as ROS 2 applies them.
    """
    keys = (SHARED,) if node == SHARED else section_keys(node)[1:]
    merged: dict[str, Any] = {}
    for key in keys:
        block = doc.get(key)
        if block is None:
            continue
        if not isinstance(block, Mapping):
            raise ConfigError(f'section {key!r} must be a mapping')
        params = block.get('ros__parameters', {}) or {}
        if not isinstance(params, Mapping):
            raise ConfigError(f'section {key!r}.ros__parameters must be a mapping')
        merged.update(params)
    return merged
