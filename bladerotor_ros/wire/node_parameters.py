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
"""The parameter tables of the ROS nodes and params-file checks (plain: no rclpy).

The nodes declare their ROS parameters from these tables, and ``bladerotor_launch`` and
``bladerotor simulate --config`` read the same tables to tell a node setting from a model
setting and a misspelt key from a real one, without importing rclpy or the nodes:

* the rig: the model settings :data:`bladerotor_ros.model.config.PARAMETERS` plus
  :data:`RIG_NODE_PARAMETERS` (pacing, publication: the fields of :class:`RigNodeSettings`);
* the monitor: :data:`bladerotor_ros.analysis.monitor_config.MONITOR_PARAMETERS`;
* the recorder: :data:`RECORDER_PARAMETERS` (the fields of :class:`RecorderSettings`).

The node settings are :class:`~bladerotor_ros.model.parameters.ParameterSet` tables, as the
rig's and the monitor's configurations are: typed attributes, validated by their specs.

:data:`NODE_ONLY_PARAMETERS` (every node setting that is not a model setting, plus the
parameters rclpy declares on every node) is derived from them.  A params file is read as ROS
reads it: a node gets the ``/**`` section and its own section (``rig:``, ``/rig:``,
``/ns/rig:``), later sections overriding earlier ones (:func:`check_params_file`,
:func:`load_rig_yaml`).
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, Mapping

from bladerotor_ros.analysis.monitor_config import MONITOR_PARAMETERS
from bladerotor_ros.model.config import PARAMETERS
from bladerotor_ros.model.parameters import (
    ConfigError,
    parameter,
    parameter_table,
    ParameterSet,
    ParameterSpec,
    unknown_parameter_message,
)
from bladerotor_ros.model.params_file import load_yaml, ROS_BUILTIN_PARAMETERS, ros_param_sections

__all__ = [
    'MAX_RAW_DECIMATION', 'NODE_ONLY_PARAMETERS', 'NODE_PARAMETERS', 'NODE_PARAMETERS_BY_NAME',
    'RECORDER_PARAMETERS', 'RIG_NODE_PARAMETERS', 'RecorderSettings', 'RigNodeSettings',
    'ROS_BUILTIN_PARAMETERS', 'check_params_file', 'load_rig_yaml',
]

#: Largest raw_decimation of the recorder (the recording's min/max envelope; the recording
#: module checks the same bound, test_config pins the two together).
MAX_RAW_DECIMATION = 1000


@parameter_table
class RigNodeSettings(ParameterSet):
    """Node-level settings of the rig (pacing, publication; not model settings)."""

    real_time_factor: float = parameter(
        default=1.0, minimum=1e-3, maximum=1000.0, zero_means='as fast as possible',
        group='node',
        description='Pacing: simulated seconds per wall-clock second (1 = real time, 5 = five '
                    'times faster, 0 = as fast as possible; else >= 0.001)')
    block_rate: float = parameter(
        default=100.0, minimum=1.0, maximum=10000.0, unit='Hz', group='node',
        description='Sensor blocks per simulated second; a block holds round(sample_rate / '
                    'block_rate) samples')
    publish_clock: bool = parameter(
        default=True, group='node',
        description='Publish /clock with the simulated time (false for a second rig in one ROS '
                    'graph)')
    diagnostics_period: float = parameter(
        default=1.0, minimum=0.1, maximum=60.0, unit='s', group='node',
        description='Wall-clock period of /diagnostics and of the ground-truth heartbeat')
    snapshot_rate: float = parameter(
        default=25.0, minimum=1e-3, maximum=1000.0, zero_means='off', unit='Hz', group='node',
        description='Rotor snapshots (true blade tip deflections, disk centre, angles) on '
                    'ground_truth/rotor per simulated second, at most; 0 = off, else >= 0.001')
    wait_for_subscribers: int = parameter(
        default=0, minimum=0, maximum=1000, group='node',
        description='Before stepping starts and after a reset, wait until every sensor topic has '
                    'at least this many matched subscriptions (0 = start at once)')
    wait_for_subscribers_timeout: float = parameter(
        default=0.0, minimum=0.0, maximum=86400.0, unit='s', group='node',
        description='Wall-clock time after which the rig starts without the subscribers of '
                    'wait_for_subscribers (0 = wait as long as it takes)')
    realtime_priority: int = parameter(
        default=1, minimum=0, maximum=99, group='node',
        description='SCHED_FIFO priority of the stepping thread while real_time_factor > 0, if '
                    'the system permits it (else nice -10, else normal); 0 = normal scheduling')



@parameter_table
class RecorderSettings(ParameterSet):
    """Settings of the recorder node (node-level, not model settings)."""

    rrd_path: str = parameter(
        default='session.rrd', group='node',
        description='Rerun recording file to write (empty: no file)')
    spawn_viewer: bool = parameter(
        default=False, group='node',
        description='Start a native rerun viewer and stream to it')
    connect_url: str = parameter(
        default='', group='node',
        description='Stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy')
    serve_web: bool = parameter(
        default=False, group='node',
        description='Serve the web viewer on localhost (web_port)')
    web_port: int = parameter(
        default=9090, minimum=1, maximum=65535, group='node',
        description='Port of the web viewer')
    grpc_port: int = parameter(
        default=9876, minimum=1, maximum=65535, group='node',
        description='gRPC port of a spawned or served viewer')
    recording_name: str = parameter(
        default='', group='node',
        description='Name of the recording shown in the viewer')
    raw_decimation: int = parameter(
        default=1, minimum=1, maximum=MAX_RAW_DECIMATION, group='node',
        description='Record the raw channels as a min/max envelope of this many samples (1: every'
                    ' sample)')
    bag_path: str = parameter(
        default='', group='node',
        description='rosbag2 MCAP bag directory to write with every topic of the session, as '
                    'received (empty: no bag; needs the bag extra)')
    rrd_split_s: float = parameter(
        default=120.0, minimum=0.0, maximum=86400.0, unit='s', group='node',
        description='Simulated time per part of the recording file: session.rrd, then '
                    'session.001.rrd, ... (0 = one file; an open file holds ~2.5 kB of memory per'
                    ' chunk until it is closed)')
    live_views: bool = parameter(
        default=True, group='node',
        description='Also record the live Bode/polar views (sensors/keyphasor_pulses) and the '
                    'BTT views (sensors/btt_arrivals, btt_opr, btt_config, monitor/btt_blades);'
                    ' false: not subscribed, about half the CPU')



#: Node-level settings of the rig (the fields of :class:`RigNodeSettings`).
RIG_NODE_PARAMETERS: tuple[ParameterSpec, ...] = RigNodeSettings.PARAMETERS
#: Settings of the recorder node (the fields of :class:`RecorderSettings`).
RECORDER_PARAMETERS: tuple[ParameterSpec, ...] = RecorderSettings.PARAMETERS

#: Node name -> the parameters it declares (besides :data:`ROS_BUILTIN_PARAMETERS`).
NODE_PARAMETERS: dict[str, tuple[ParameterSpec, ...]] = {
    'rig': PARAMETERS + RIG_NODE_PARAMETERS,
    'monitor': MONITOR_PARAMETERS,
    'recorder': RECORDER_PARAMETERS,
}
#: Node name -> parameter name -> spec, for the options that pass a value on to a node.
NODE_PARAMETERS_BY_NAME = {node: {p.name: p for p in specs}
                           for node, specs in NODE_PARAMETERS.items()}
_MODEL_NAMES = frozenset(p.name for p in PARAMETERS)
#: Names a params file may hold for the ROS nodes that are not model settings.
NODE_ONLY_PARAMETERS = frozenset(
    {p.name for table in NODE_PARAMETERS.values() for p in table} | ROS_BUILTIN_PARAMETERS
) - _MODEL_NAMES
_WILDCARDS = ('/**', '**')


def _allowed(node: str | None) -> set[str]:
    if node is None:  # a /** section: any node's parameter
        return set(_MODEL_NAMES | NODE_ONLY_PARAMETERS)
    return {p.name for p in NODE_PARAMETERS[node]} | set(ROS_BUILTIN_PARAMETERS)


def check_params_file(data: Any, source: str = 'config') -> None:
    """Refuse a key that no node it is meant for declares (ROS would ignore it silently).

    ``/**`` sections may hold any node's parameter; a section of a known node (``rig``,
    ``monitor``, ``recorder``, with any namespace) only that node's.  Sections of other
    nodes are left alone.

    Raises
    ------
    ConfigError
        One line naming the key, the section and the closest known name.
    """
    for key, params in ros_param_sections(data, source):
        node = key.rsplit('/', 1)[-1]
        if key in _WILDCARDS:
            node = None
        elif node not in NODE_PARAMETERS:
            continue
        allowed = _allowed(node)
        for name in params:
            if name in allowed:
                continue
            renamed = unknown_parameter_message(str(name), allowed)
            if renamed:
                raise ConfigError(f'config={source!r}: section {key!r}: {renamed}')
            close = difflib.get_close_matches(str(name), sorted(allowed), n=1)
            hint = f' (did you mean {close[0]!r}?)' if close else ''
            who = 'any node' if node is None else f'the {node} node'
            raise ConfigError(f'config={source!r}: unknown parameter {name!r} in section '
                              f'{key!r}: not a parameter of {who}{hint}')


def load_rig_yaml(path: str | Path, **overrides: Any) -> 'Any':
    """Return the rig's :class:`~bladerotor_ros.model.config.RigConfig` of a params file.

    The rig's view of the file (``/**`` and ``rig`` sections merged, node settings of
    every node left out) after :func:`check_params_file`; ``overrides`` are model settings.

    Raises
    ------
    ConfigError
        If the file cannot be read, holds a key no node declares, or a value is refused.
    """
    return load_yaml(path, node='rig', ignore=NODE_ONLY_PARAMETERS, check=check_params_file,
                     **overrides)


def model_overrides(values: Mapping[str, Any]) -> dict[str, Any]:
    """Return the model settings among ``values`` (node settings dropped)."""
    return {k: v for k, v in values.items() if k in _MODEL_NAMES}
