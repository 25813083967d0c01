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
"""Key names and status names of the ``/diagnostics`` contract (plain: no message types).

The monitor's crack status is a ``diagnostic_msgs/DiagnosticStatus`` named
``'<node fqn>: crack'`` whose ``values`` are the ``KeyValue`` pairs below (all values are
text).  :meth:`bladerotor_ros.analysis.indicators.CrackAssessment.key_values` writes them
(the analysis must not import message types, hence this module with no imports) and
:func:`bladerotor_ros.wire.monitor_outputs.parse_crack_status` reads them back; callers
import the keys from here, and ``doc/topics.md`` lists them.

Keys of the crack status::

    crack_detected      'true' / 'false'
    learning_baseline   'true' / 'false'
    time_s              end of the latest spectrum window (sim time, s), '%.3f'
    active_orders       'lateral:13,torsion:7' (kind:order of each active indicator)
    judgement           'judging', 'learning' or 'paused' (no decision: the verdict is held)
    judgement_reason    why, in words ('speed changing at +50.0 rpm/s, faster than ...')
    speed_rpm           mean measured speed of the latest window (rpm), '%.1f'
    speed_rate_rpm_s    its rate of change (rpm/s), '%.2f'; '' until known
    baseline_speed_rpm  speed of the baseline's band in use (rpm); '' without one
    baseline_bands_rpm  speeds of every band with a learned baseline, '2900.0,4900.0'
    <channel>.1x.amplitude                 1x amplitude of a channel (channel unit)
    <channel>.<order>x.amplitude           amplitude of an indicator order (channel unit)
    <channel>.<order>x.snr_db              over the local noise floor (dB)
    <channel>.<order>x.change_snr_db       change over the baseline, in noise units (dB)
    <channel>.<order>x.over_baseline_db    over the baseline (dB; '' while unknown)
    <channel>.<order>x.active              'true' / 'false'

The monitor's blade tip timing status is named ``'<node fqn>: btt'`` (level OK, or ERROR
while a blade is named; its message names the blade and the mechanism in words), keys::

    btt_phase           'waiting' (no BTT stream yet: a rig without BTT is not an error),
                        'learning', 'judging' or 'paused' (steady at another speed)
    btt_cracked_blades  '0' or '0,3' ('' for none)
    btt_time_s          last arrival of the latest window (s), '%.3f'
    btt_speed_rpm       mean speed of the latest window (rpm), '%.1f'
    btt_baseline_speed_rpm  speed of the baseline (rpm); '' while learning
    btt_progress        steady revolutions of the baseline or window so far, in words
    blade.<b>.static_deflection_m, blade.<b>.static_change_m   (m, '%.4g'; 'nan' unknown)
    blade.<b>.static_z, blade.<b>.frequency_change, blade.<b>.frequency_z   ('%.3g')
    blade.<b>.cracked   'true' / 'false'
"""

from __future__ import annotations

__all__ = [
    'ACTIVE_ORDERS_KEY', 'BASELINE_BANDS_KEY', 'BASELINE_SPEED_KEY', 'CRACK_DETECTED_KEY',
    'CRACK_STATUS_SUFFIX', 'INDICATOR_FIELDS', 'JUDGEMENT_KEY', 'JUDGEMENT_REASON_KEY',
    'SPEED_KEY', 'SPEED_RATE_KEY', 'LEARNING_BASELINE_KEY', 'LEVEL_NAMES',
    'SIMULATION_STATUS_SUFFIX', 'TIME_KEY', 'BTT_STATUS_SUFFIX', 'BTT_KEYS', 'BTT_BLADE_FIELDS',
    'BTT_PHASES', 'CRACK_KEYS', 'JUDGEMENT_MODES', 'TRANSIENT_KEYS',
    'channel_status_suffix', 'indicator_key', 'split_indicator_key',
]

#: Name of the monitor's crack status: ``f'{node_fqn}{CRACK_STATUS_SUFFIX}'``.
CRACK_STATUS_SUFFIX = ': crack'
#: Name of the rig's pacing/model status: ``f'{node_fqn}{SIMULATION_STATUS_SUFFIX}'``.
SIMULATION_STATUS_SUFFIX = ': simulation'

#: Name of the monitor's blade tip timing status: ``f'{node_fqn}{BTT_STATUS_SUFFIX}'``.
BTT_STATUS_SUFFIX = ': btt'
#: Keys of the BTT status besides the per-blade ones, in order.
BTT_KEYS = ('btt_phase', 'btt_cracked_blades', 'btt_time_s', 'btt_speed_rpm',
            'btt_baseline_speed_rpm', 'btt_progress')
#: Per-blade fields of the BTT status, keyed ``'blade.<b>.<field>'``.
BTT_BLADE_FIELDS = ('static_deflection_m', 'static_change_m', 'static_z', 'frequency_change',
                    'frequency_z', 'cracked')

CRACK_DETECTED_KEY = 'crack_detected'
LEARNING_BASELINE_KEY = 'learning_baseline'
TIME_KEY = 'time_s'
ACTIVE_ORDERS_KEY = 'active_orders'
JUDGEMENT_KEY = 'judgement'
JUDGEMENT_REASON_KEY = 'judgement_reason'
SPEED_KEY = 'speed_rpm'
SPEED_RATE_KEY = 'speed_rate_rpm_s'
BASELINE_SPEED_KEY = 'baseline_speed_rpm'
BASELINE_BANDS_KEY = 'baseline_bands_rpm'
#: Keys of the crack status that every monitor writes, in order.
CRACK_KEYS = (CRACK_DETECTED_KEY, LEARNING_BASELINE_KEY, TIME_KEY, ACTIVE_ORDERS_KEY)
#: Keys of the crack status through speed transients (the detector's judgement, its speed
#: and its speed bands), in the order the analysis writes them.
TRANSIENT_KEYS = (JUDGEMENT_KEY, JUDGEMENT_REASON_KEY, SPEED_KEY, SPEED_RATE_KEY,
                  BASELINE_SPEED_KEY, BASELINE_BANDS_KEY)
#: Values of :data:`JUDGEMENT_KEY` (``analysis.transients.JudgingMode``).
JUDGEMENT_MODES = ('judging', 'learning', 'paused')
#: Values of ``btt_phase`` (``analysis.btt_monitor.BttPhase``).
BTT_PHASES = ('waiting', 'learning', 'judging', 'paused')
#: Per-indicator fields, keyed ``'<channel>.<order>x.<field>'`` (see :func:`indicator_key`).
INDICATOR_FIELDS = ('amplitude', 'snr_db', 'change_snr_db', 'over_baseline_db', 'active')

#: ``DiagnosticStatus.level`` (a byte) -> level name.
LEVEL_NAMES = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


def channel_status_suffix(channel: str) -> str:
    """Return the name suffix of the monitor's status of one channel (``': channel x'``)."""
    return f': channel {channel}'


def indicator_key(channel: str, order: int, field: str) -> str:
    """Return the key of one indicator field, e.g. ``'x.13x.over_baseline_db'``.

    Raises
    ------
    ValueError
        If ``field`` is not one of :data:`INDICATOR_FIELDS`.
    """
    if field not in INDICATOR_FIELDS:
        raise ValueError(f'field={field!r} is not one of {", ".join(INDICATOR_FIELDS)}')
    return f'{channel}.{int(order)}x.{field}'


def split_indicator_key(key: str) -> tuple[str, int, str] | None:
    """Return ``(channel, order, field)`` of an indicator key, or None for another key."""
    head, _, field = key.rpartition('.')
    channel, _, order = head.rpartition('.')
    if field not in INDICATOR_FIELDS or not channel or not order.endswith('x'):
        return None
    try:
        return channel, int(order[:-1]), field
    except ValueError:
        return None
