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
Locate the package's installed data files (config, launch, URDF) without ROS imports.

Search order: ``$CHARIOT_SHARE_DIR``; ``share/chariot`` under each prefix of
``$AMENT_PREFIX_PATH`` (a sourced ROS 2 install or colcon workspace); ``share/chariot`` under
``sys.prefix`` (a pip install into a venv); the source tree (running from a checkout).
"""

from __future__ import annotations

import os
from pathlib import Path
import sys


def share_dirs() -> list[Path]:
    """Candidate ``share/chariot`` directories, most specific first."""
    dirs = []
    override = os.environ.get('CHARIOT_SHARE_DIR')
    if override:
        dirs.append(Path(override))
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / 'share' / 'chariot')
    dirs.append(Path(sys.prefix) / 'share' / 'chariot')
    dirs.append(Path(__file__).resolve().parent.parent)
    return dirs


def share_file(relative: str) -> Path:
    """Return the first existing ``share/chariot/<relative>``; FileNotFoundError if none."""
    tried = []
    for base in share_dirs():
        candidate = base / relative
        if candidate.is_file():
            return candidate
        tried.append(str(candidate))
    raise FileNotFoundError(f'{relative} not found; looked in: {", ".join(tried)}')


def default_config_path() -> Path:
    """Path of the installed (or source-tree) ``config/chariot3.yaml``."""
    return share_file('config/chariot3.yaml')
