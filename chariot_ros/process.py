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

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
import sys

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from chariot_model.params_file import read_parameter_file
from chariot_model.validation import ConfigError


@dataclass
class ExitStatus:
    """Exit code of a node process (0: shut down normally)."""

    code: int = 0


def params_files(argv: Sequence[str]) -> list[str]:
    """Return the ``--params-file`` paths of a ROS command line (inside ``--ros-args``)."""
    out = []
    for flag, value in zip(argv, argv[1:], strict=False):
        if flag == '--params-file':
            out.append(value)
    return out


def rcl_message(exc: Exception) -> str:
    """Return an rcl error without its C source locations (``, at file.c:line``)."""
    text = str(exc).removeprefix('failed to initialize rcl: ')
    return text.split(', at /')[0].split(', at ')[0]


def spin_and_destroy(node: Node) -> None:
    """Spin ``node`` until the context shuts down, then destroy it (in :func:`ros_process`)."""
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()


@contextmanager
def ros_process(logger_name: str, args: list[str] | None = None) -> Iterator[ExitStatus]:
    """
    Run the body of a node process between ``rclpy.init`` and ``rclpy.try_shutdown``.

    Ctrl-C and an external shutdown end it normally, and so does a ``RuntimeError`` raised
    once the context is shut down (rclpy's signal handler shuts it down at once, whatever the
    body is doing: a publish, a lifecycle transition or the executor's wait set then fail on
    the shut-down context with rcl's ``RCLError``, a message being taken with pybind11's
    ``RuntimeError: Unable to convert call argument``); invalid parameters (``ConfigError`` from
    Chariot's validation, ``ParameterException`` from rclpy) are logged in one line on
    ``logger_name`` and give exit code 1; so do invalid ROS arguments (a missing or malformed
    ``--params-file``, ``-p foo``: the ``RCLError`` of ``rclpy.init``) and parameter files
    that :func:`chariot_model.params_file.read_parameter_file` refuses (not UTF-8, duplicated
    keys, which rcl would silently resolve to the last), by ``SystemExit(1)``.  The body
    destroys its nodes in a ``finally`` of its own, so that they are gone before rclpy shuts
    down.
    """
    try:
        for path in params_files(sys.argv if args is None else args):
            read_parameter_file(path)       # strict: UTF-8, no duplicated keys
    except ConfigError as exc:
        rclpy.logging.get_logger(logger_name).error(f'invalid parameters: {exc}')
        raise SystemExit(1) from None
    try:
        rclpy.init(args=args)
    except RCLError as exc:        # a bad --params-file, -p or --ros-args: one line, exit 1
        rclpy.logging.get_logger(logger_name).error(f'invalid arguments: {rcl_message(exc)}')
        raise SystemExit(1) from None
    status = ExitStatus()
    try:
        yield status
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ConfigError, ParameterException) as exc:
        rclpy.logging.get_logger(logger_name).error(f'invalid parameters: {exc}')
        status.code = 1
    except RuntimeError:           # (RCLError is one)
        if rclpy.ok():
            raise                  # not the shutdown's
    finally:
        rclpy.try_shutdown()
