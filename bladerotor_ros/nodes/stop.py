# Copyright 2026 The bladerotor_ros authors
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
"""Stop handling of the node processes from their first instant (standard library only).

A node process (``rig_node``, ``monitor_node``, ``recorder_node``, ``python -m`` of their
modules, or the launcher's child wrapper running one) imports :mod:`bladerotor_ros.nodes`
before anything slow (rclpy, numpy, numba, scipy); the package calls
:func:`install_if_node_process`, which puts handlers on SIGINT and SIGTERM at once.

* Until :func:`run_node <.params.run_node>` starts ROS (:func:`enter_ros`) nothing has been
  built that needs releasing, so a signal ends the process at once with status 0.
* From then on a signal only counts (:func:`requested`): rclpy is started without its own
  handlers, ``run_node`` sees the count, ends the spinning, stops the node, the executor
  and the context in that order, and exits 0.  No KeyboardInterrupt is raised in the middle
  of whatever was running, and no other thread shuts the context down under the executor.
* Once ``run_node`` stops the node (:func:`ignore_from_now`) both signals are ignored: a
  second one while the node stops, or while the interpreter ends (which would put the
  default handlers back and die of the signal), changes nothing.

So neither signal, at any time, gives a traceback or a status other than 0.  In any other
process (tests, the CLI) nothing is installed.
"""

from __future__ import annotations

import os
import signal
import sys
from typing import Any

__all__ = ['NODE_MODULES', 'NODE_SCRIPTS', 'enter_ros', 'exit_now', 'ignore_from_now',
           'install', 'install_if_node_process', 'installed', 'requested', 'started_as_node']

#: The console scripts and modules of the nodes (as ``apps/launcher.NODES``, which this
#: layer cannot import; test_process_handling checks that the two agree).
NODE_SCRIPTS = frozenset({'rig_node', 'monitor_node', 'recorder_node'})
NODE_MODULES = frozenset({'bladerotor_ros.nodes.rig', 'bladerotor_ros.nodes.monitor',
                          'bladerotor_ros.nodes.recorder'})
_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _State:
    installed = False
    ros = False      # run_node has started ROS: a signal is rclpy's to act on
    count = 0        # signals received


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):
            pass


def _handler(signum: int, frame: Any) -> None:
    _State.count += 1
    if not _State.ros:  # importing or reading arguments: nothing to release
        _flush()
        os._exit(0)


def started_as_node(argv: list[str] | None = None, orig_argv: list[str] | None = None) -> bool:
    """Return True if this process runs a node's console script or module.

    ``argv`` and ``orig_argv`` default to ``sys.argv`` and ``sys.orig_argv``: ``argv[0]`` is
    the script (or, under the launcher's wrapper, the module name); while ``python -m``
    imports the package it is ``'-m'``, and ``orig_argv`` names the module.
    """
    argv = sys.argv if argv is None else argv
    orig_argv = getattr(sys, 'orig_argv', []) if orig_argv is None else orig_argv
    first = argv[0] if argv else ''
    if os.path.basename(first) in NODE_SCRIPTS or first in NODE_MODULES:
        return True
    return any(flag == '-m' and module in NODE_MODULES
               for flag, module in zip(orig_argv, orig_argv[1:]))


def install() -> None:
    """Put the handlers on SIGINT and SIGTERM (main thread only; idempotent)."""
    for signum in _SIGNALS:
        signal.signal(signum, _handler)
    _State.installed = True


def install_if_node_process() -> None:
    """Call :func:`install` if :func:`started_as_node` and this is the main thread."""
    if not _State.installed and started_as_node():
        try:
            install()
        except ValueError:  # not the main thread: leave the defaults
            pass


def installed() -> bool:
    """Return True if the handlers are installed in this process."""
    return _State.installed


def enter_ros() -> None:
    """From now on a signal only counts: ROS is being started and has things to release."""
    _State.ros = True


def requested() -> bool:
    """Return True if a stop signal has arrived (since :func:`enter_ros`: before, it exits)."""
    return _State.count > 0


def ignore_from_now() -> None:
    """Ignore SIGINT and SIGTERM from now on if the handlers are installed (the node stops).

    ``SIG_IGN`` outlives the interpreter's own finalisation, which resets Python handlers to
    the default action.
    """
    if _State.installed:
        for signum in _SIGNALS:
            try:
                signal.signal(signum, signal.SIG_IGN)
            except ValueError:  # not the main thread
                pass


def exit_now(status: int) -> None:
    """End a node process now with ``status``, its streams flushed, if the handlers are in.

    For a node whose ``shutdown()`` left a thread running that cannot be stopped (numba
    compiling the crack kernel in the rig's warm-up thread): the interpreter's finalisation
    with such a daemon thread running can abort the process (``Fatal Python error``, status
    -6).  In any other process (tests) it returns and the caller goes on.
    """
    if _State.installed:
        _flush()
        os._exit(status)
