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

"""Process entry points of the Chariot nodes: rclpy start-up and shutdown, exit codes."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException

from chariot_model.validation import ConfigError


@dataclass
class ExitStatus:
    """Exit code of a node process (0: shut down normally)."""

    code: int = 0


@contextmanager
def ros_process(logger_name: str, args: list[str] | None = None) -> Iterator[ExitStatus]:
    """
    Run the body of a node process between ``rclpy.init`` and ``rclpy.try_shutdown``.

    Ctrl-C and an external shutdown end it normally; invalid parameters (``ConfigError`` from
    Chariot's validation, ``ParameterException`` from rclpy) are logged in one line on
    ``logger_name`` and give exit code 1.  The body destroys its nodes in a ``finally`` of its
    own, so that they are gone before rclpy shuts down.
    """
    rclpy.init(args=args)
    status = ExitStatus()
    try:
        yield status
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ConfigError, ParameterException) as exc:
        rclpy.logging.get_logger(logger_name).error(f'invalid parameters: {exc}')
        status.code = 1
    finally:
        rclpy.try_shutdown()
