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
"""The topic contract: every topic and service of the rig and the monitor, in one table.

:data:`CONTRACT` lists name, interface type, QoS, publisher and content of each endpoint,
from the definitions in :mod:`.topics` and the codec modules; ``doc/topics.md``'s contract
table is checked against it (and against the QoS profiles the code builds) by
``test/test_wire_contract.py``.

The contract has a version, :data:`~.blocks.CONTRACT_VERSION`, that every sensor block
carries in its header and the ground truth as its ``contract_version`` value.
:func:`contract_description` writes out what a client depends on (this table, the block
layout and header, the ground-truth keys and the rules of their values, the monitor's
status keys); :func:`contract_fingerprint` is its hash, which ``doc/topics.md``'s changelog
records next to each version: ``test/test_wire_contract.py`` fails when the contract
changes and the version and the changelog do not.
"""

from __future__ import annotations

import dataclasses
import hashlib
from typing import Any

from bladerotor_ros.common import diagnostic_keys as status_keys

from .blocks import (
    BLOCK_HEADER_FIELDS,
    CONTRACT_VERSION,
    KEYPHASOR_PULSES_LABEL,
    MIN_DATA_OFFSET,
)
from .btt import ARRIVALS_LABEL, BTT_CONFIG_STATUS_NAME, OPR_LABEL, TRUTH_LABEL
from .ground_truth import GROUND_TRUTH_STATUS_NAME, snapshot_label, TRUTH_RULES
from .monitor_outputs import BTT_BLADES_HEADER_FIELDS, BTT_BLADES_LABEL, SPECTRUM_HEADER_FIELDS
from .topics import (
    BTT_ARRIVALS_TOPIC,
    BTT_BLADES_TOPIC,
    BTT_CONFIG_TOPIC,
    BTT_OPR_TOPIC,
    BTT_TRUTH_TOPIC,
    CLOCK_TOPIC,
    CRACK_ALARM_TOPIC,
    DIAGNOSTICS_TOPIC,
    GROUND_TRUTH_TOPIC,
    KEYPHASOR_PULSES_TOPIC,
    latched_qos,
    RESET_SERVICE,
    ROTOR_SNAPSHOT_TOPIC,
    sensor_qos,
    SENSOR_STREAMS,
    SPECTRUM_TOPICS,
)

__all__ = ['CONTRACT', 'Endpoint', 'QOS_PROFILES', 'contract_description',
           'contract_fingerprint', 'contract_rows', 'describe_qos']


@dataclasses.dataclass(frozen=True)
class Endpoint:
    """One topic or service of the contract (doc/topics.md, checked by test_wire_contract)."""

    name: str        # relative unless it starts with '/' ('~/' : private to the node)
    type: str        # ROS interface, e.g. 'std_msgs/msg/Float64MultiArray'
    qos: str         # key of QOS_PROFILES ('' for a service)
    publisher: str   # node that publishes or serves it
    content: str     # layout or status name


#: QoS profile name -> profile factory (``'default'``: reliable, volatile, keep last 10).
QOS_PROFILES = {'sensor': sensor_qos, 'latched': latched_qos, 'default': lambda: 10}

#: Every topic and service of the rig and the monitor.
CONTRACT: tuple[Endpoint, ...] = tuple(
    Endpoint(s.topic, 'std_msgs/msg/Float64MultiArray', 'sensor', 'rig',
             f'sensor block `{s.label}`') for s in SENSOR_STREAMS) + (
    Endpoint(KEYPHASOR_PULSES_TOPIC, 'std_msgs/msg/Float64MultiArray', 'sensor', 'rig',
             f'sensor-block layout, channel `{KEYPHASOR_PULSES_LABEL}`'),
    Endpoint(BTT_ARRIVALS_TOPIC, 'std_msgs/msg/Float64MultiArray', 'sensor', 'rig',
             f'sensor-block layout, one row per blade tip arrival `{ARRIVALS_LABEL}`'),
    Endpoint(BTT_OPR_TOPIC, 'std_msgs/msg/Float64MultiArray', 'sensor', 'rig',
             f'sensor-block layout, channel `{OPR_LABEL}`'),
    Endpoint(BTT_CONFIG_TOPIC, 'diagnostic_msgs/msg/DiagnosticArray', 'latched', 'rig',
             f'status `{BTT_CONFIG_STATUS_NAME}`, values JSON'),
    Endpoint(BTT_TRUTH_TOPIC, 'std_msgs/msg/Float64MultiArray', 'sensor', 'rig',
             f'sensor-block layout, one row per physical arrival `{TRUTH_LABEL}`'),
    Endpoint(ROTOR_SNAPSHOT_TOPIC, 'std_msgs/msg/Float64MultiArray', 'sensor', 'rig',
             'rotor snapshot, one row `' + snapshot_label(1).replace('tip_0[m]', 'tip_0[m],...')
             + '`'),
    Endpoint(GROUND_TRUTH_TOPIC, 'diagnostic_msgs/msg/DiagnosticArray', 'latched', 'rig',
             f'status `{GROUND_TRUTH_STATUS_NAME}`, values JSON'),
    Endpoint(CLOCK_TOPIC, 'rosgraph_msgs/msg/Clock', 'default', 'rig', 'simulated time'),
    Endpoint(DIAGNOSTICS_TOPIC, 'diagnostic_msgs/msg/DiagnosticArray', 'default', 'rig',
             f'status `<node>{status_keys.SIMULATION_STATUS_SUFFIX}`'),
    Endpoint(RESET_SERVICE, 'std_srvs/srv/Trigger', '', 'rig', 'restart from t = 0'),
) + tuple(
    Endpoint(topic, 'std_msgs/msg/Float64MultiArray', 'default', 'monitor',
             'order spectrum, header `' + ','.join(SPECTRUM_HEADER_FIELDS) + '`')
    for topic in SPECTRUM_TOPICS.values()) + (
    Endpoint(CRACK_ALARM_TOPIC, 'std_msgs/msg/Bool', 'latched', 'monitor',
             'true while a crack is suspected'),
    Endpoint(BTT_BLADES_TOPIC, 'std_msgs/msg/Float64MultiArray', 'default', 'monitor',
             'per-blade BTT results, header `' + ','.join(BTT_BLADES_HEADER_FIELDS)
             + f'`, one row per blade `{BTT_BLADES_LABEL}`'),
    Endpoint(DIAGNOSTICS_TOPIC, 'diagnostic_msgs/msg/DiagnosticArray', 'default', 'monitor',
             f'status `<node>{status_keys.CRACK_STATUS_SUFFIX}`, '
             f'`<node>{status_keys.BTT_STATUS_SUFFIX}` and '
             f'`<node>{status_keys.channel_status_suffix("<channel>")}`'),
)


def describe_qos(profile: Any) -> str:
    """Return a QoS profile as the contract writes it.

    For example ``'best effort, volatile, keep last 10'``; an int is rclpy's shorthand:
    reliable, volatile, keep last N.
    """
    if isinstance(profile, int):
        return f'reliable, volatile, keep last {profile}'
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
    reliability = {ReliabilityPolicy.RELIABLE: 'reliable',
                   ReliabilityPolicy.BEST_EFFORT: 'best effort'}[profile.reliability]
    durability = {DurabilityPolicy.VOLATILE: 'volatile',
                  DurabilityPolicy.TRANSIENT_LOCAL: 'transient local'}[profile.durability]
    history = (f'keep last {profile.depth}' if profile.history == HistoryPolicy.KEEP_LAST
               else 'keep all')
    return f'{reliability}, {durability}, {history}'


def contract_rows() -> list[str]:
    """Return the rows of ``doc/topics.md``'s contract table, one per :data:`CONTRACT` entry."""
    rows = []
    for e in CONTRACT:
        qos = describe_qos(QOS_PROFILES[e.qos]()) if e.qos else 'service'
        rows.append(f'| `{e.name}` | `{e.type}` | {e.publisher} | {qos} | {e.content} |')
    return rows


def contract_description(version: int = CONTRACT_VERSION) -> str:
    """Return the wire contract of ``version`` as text: what an outside client depends on.

    The version, the rows of the contract table (:func:`contract_rows`), the sensor-block
    layout and header, the ground-truth keys with the rules of their values
    (:data:`~.ground_truth.TRUTH_RULES`), the monitor's ``/diagnostics`` keys (crack status,
    its transient keys and judgement values, BTT status and phases), one line each.
    A change of any of them changes :func:`contract_fingerprint`.
    """
    lines = [f'contract version {version}', *contract_rows(),
             "block layout.dim = [('sample', n, n*c), ('name[unit],...', c, c)], samples "
             'row-major from data_offset',
             'block header ' + ','.join(BLOCK_HEADER_FIELDS)
             + f' (data_offset {len(BLOCK_HEADER_FIELDS)}; decoders take >= {MIN_DATA_OFFSET})']
    lines += [f'ground truth {key}: {rule}' for key, rule in TRUTH_RULES.items()]
    lines.append('crack status keys ' + ','.join(status_keys.CRACK_KEYS)
                 + '; per indicator <channel>.<order>x.'
                 + ','.join(status_keys.INDICATOR_FIELDS))
    lines.append('crack status transient keys ' + ','.join(status_keys.TRANSIENT_KEYS)
                 + f'; {status_keys.JUDGEMENT_KEY} one of '
                 + ','.join(status_keys.JUDGEMENT_MODES))
    lines.append('btt status keys ' + ','.join(status_keys.BTT_KEYS) + '; per blade blade.<b>.'
                 + ','.join(status_keys.BTT_BLADE_FIELDS) + '; btt_phase one of '
                 + ','.join(status_keys.BTT_PHASES))
    return '\n'.join(lines) + '\n'


def contract_fingerprint(version: int = CONTRACT_VERSION) -> str:
    """Return the first 12 hex digits of the SHA-256 of :func:`contract_description`.

    The version is part of the text, so a contract recorded under one version does not
    pass for another.
    """
    return hashlib.sha256(contract_description(version).encode()).hexdigest()[:12]
