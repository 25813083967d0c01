# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Messages of the blade tip timing (BTT) topics: standard messages, plain arrays in SI units.

Every stream is a ``std_msgs/Float64MultiArray`` in the sensor-block layout (doc/topics.md,
"Blocks"): the block header (``start_index`` of the sensor block it goes with, ``t0_s``,
``sample_period_s``, ``contract_version``), then one row per event:

* ``sensors/btt_arrivals``: ``arrival_time[s],probe[1]``, one row per arrival, sorted by
  time (no blade index: a BTT system does not know which blade arrived);
* ``sensors/btt_opr``: ``opr_time[s]``, the BTT's once-per-revolution reference;
* ``ground_truth/btt``: one row per physical arrival, :data:`TRUTH_CHANNELS` (the blade,
  the seen tangential tip deflection and its parts, missed 1/0), for scoring only.

The configuration (``sensors/btt_config``, latched) is a ``diagnostic_msgs/DiagnosticArray``
with one status :data:`BTT_CONFIG_STATUS_NAME` whose values are JSON: ``contract_version``,
``probe_angles_rad`` (the nominal angles from the OPR in the direction of rotation),
``tip_radius_m``, ``blade_count``, ``clock_hz``.  No rclpy import.
"""

from __future__ import annotations

import json
import math
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from std_msgs.msg import Float64MultiArray

from .blocks import (
    block_to_msg,
    BlockMessage,
    channel_label,
    CONTRACT_VERSION,
    MessageError,
    msg_to_block,
)

__all__ = ['ARRIVAL_CHANNELS', 'ARRIVALS_LABEL', 'BTT_CONFIG_STATUS_NAME', 'OPR_LABEL',
           'TRUTH_CHANNELS', 'TRUTH_LABEL', 'arrivals_to_msg', 'config_to_msg',
           'msg_to_arrivals', 'msg_to_config', 'msg_to_opr', 'msg_to_truth', 'opr_to_msg',
           'truth_to_msg']

ARRIVAL_CHANNELS = ('arrival_time', 'probe')
ARRIVALS_LABEL = channel_label(ARRIVAL_CHANNELS, ('s', '1'))
OPR_LABEL = channel_label(('opr_time',), ('s',))
#: The truth's columns, as :class:`bladerotor_ros.model.btt.BttTruth` (``missed`` 1 or 0).
TRUTH_CHANNELS = ('time', 'probe', 'blade', 'deflection', 'bending', 'axial', 'torsion',
                  'lateral', 'missed')
TRUTH_LABEL = channel_label(TRUTH_CHANNELS, ('s', '1', '1', 'm', 'm', 'm', 'm', 'm', '1'))
BTT_CONFIG_STATUS_NAME = 'rig btt configuration'
_TRUTH_FIELDS = ('time_s', 'probe', 'blade', 'deflection_m', 'bending_m', 'axial_m',
                 'torsion_m', 'lateral_m', 'missed')


def arrivals_to_msg(times_s: np.ndarray, probes: np.ndarray, start_index: int,
                    sample_period_s: float, t0_s: float | None = None) -> Float64MultiArray:
    """Return the arrivals message of the sensor block at ``start_index``."""
    rows = np.column_stack((np.asarray(times_s, dtype=np.float64),
                            np.asarray(probes, dtype=np.float64))).reshape(-1, 2)
    return block_to_msg(rows, start_index, sample_period_s, ARRIVALS_LABEL, t0_s=t0_s)


def msg_to_arrivals(msg: BlockMessage) -> tuple[int, np.ndarray, np.ndarray]:
    """Return ``(start_index, times_s, probes)`` of an arrivals message.

    Raises
    ------
    MessageError
        As :func:`~.blocks.msg_to_block`, ``wrong_layout`` for another label and
        ``bad_value`` for a probe that is not an integer >= 0.
    """
    block = _checked(msg, ARRIVALS_LABEL)
    probes = block.samples[:, 1]
    if not np.all((probes >= 0) & (probes == np.floor(probes))):
        raise MessageError('bad_value', 'the probe column must hold integers >= 0')
    return block.start_index, block.samples[:, 0], probes.astype(np.int64)


def opr_to_msg(times_s: np.ndarray, start_index: int, sample_period_s: float,
               t0_s: float | None = None) -> Float64MultiArray:
    """Return the BTT OPR message of the sensor block at ``start_index``."""
    times = np.asarray(times_s, dtype=np.float64).reshape(-1, 1)
    return block_to_msg(times, start_index, sample_period_s, OPR_LABEL, t0_s=t0_s)


def msg_to_opr(msg: BlockMessage) -> tuple[int, np.ndarray]:
    """Return ``(start_index, times_s)`` of a BTT OPR message (MessageError as above)."""
    block = _checked(msg, OPR_LABEL)
    return block.start_index, block.samples[:, 0]


def truth_to_msg(truth: Any, start_index: int, sample_period_s: float,
                 t0_s: float | None = None) -> Float64MultiArray:
    """Return the BTT truth message (a :class:`~bladerotor_ros.model.btt.BttTruth`)."""
    rows = np.column_stack([np.asarray(getattr(truth, name), dtype=np.float64)
                            for name in _TRUTH_FIELDS]).reshape(-1, len(_TRUTH_FIELDS))
    return block_to_msg(rows, start_index, sample_period_s, TRUTH_LABEL, t0_s=t0_s)


def msg_to_truth(msg: BlockMessage) -> tuple[int, dict[str, np.ndarray]]:
    """Return ``(start_index, {field: array})`` of a BTT truth message (fields as BttTruth)."""
    block = _checked(msg, TRUTH_LABEL)
    out = {name: block.samples[:, i] for i, name in enumerate(_TRUTH_FIELDS)}
    for name in ('probe', 'blade'):
        out[name] = out[name].astype(np.int64)
    out['missed'] = out['missed'] != 0
    return block.start_index, out


def config_to_msg(probe_angles_rad: Any, tip_radius_m: float, blade_count: int,
                  clock_hz: float, stamp: Any = None, hardware_id: str = '') -> DiagnosticArray:
    """Return the latched BTT configuration message."""
    values = {'contract_version': CONTRACT_VERSION,
              'probe_angles_rad': [float(a) for a in probe_angles_rad],
              'tip_radius_m': float(tip_radius_m), 'blade_count': int(blade_count),
              'clock_hz': float(clock_hz)}
    msg = DiagnosticArray()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.status = [DiagnosticStatus(
        level=DiagnosticStatus.OK, name=BTT_CONFIG_STATUS_NAME, hardware_id=hardware_id,
        message='blade tip timing probes', values=[KeyValue(key=k, value=json.dumps(v))
                                                   for k, v in values.items()])]
    return msg


def msg_to_config(msg: DiagnosticArray) -> dict[str, Any]:
    """Return the values of a BTT configuration message, checked.

    Raises
    ------
    MessageError
        ``no_status`` without the status, ``bad_json`` for a value that is not JSON,
        ``bad_value`` for a value out of its range.
    """
    status = [s for s in msg.status if s.name == BTT_CONFIG_STATUS_NAME]
    if len(status) != 1:
        raise MessageError('no_status', f'no status named {BTT_CONFIG_STATUS_NAME!r}')
    try:
        values = {kv.key: json.loads(kv.value) for kv in status[0].values}
    except ValueError as exc:
        raise MessageError('bad_json', f'a value is not JSON: {exc}') from None
    angles, radius = values.get('probe_angles_rad'), values.get('tip_radius_m')
    count, clock = values.get('blade_count'), values.get('clock_hz')
    if not (isinstance(angles, list) and 1 <= len(angles) <= 16 and all(
            isinstance(a, (int, float)) and 0 <= a < 2 * math.pi for a in angles)):
        raise MessageError('bad_value', f'probe_angles_rad={angles!r} must be 1 to 16 angles '
                           'in [0, 2 pi) (rad)')
    if not (isinstance(radius, (int, float)) and 0 < radius < 100):
        raise MessageError('bad_value', f'tip_radius_m={radius!r} must be in (0, 100) m')
    if not (isinstance(count, int) and count >= 1):
        raise MessageError('bad_value', f'blade_count={count!r} must be an integer >= 1')
    if not (isinstance(clock, (int, float)) and clock >= 0):
        raise MessageError('bad_value', f'clock_hz={clock!r} must be >= 0 (Hz)')
    return values


def _checked(msg: BlockMessage, label: str) -> Any:
    block = msg_to_block(msg)
    if block.label != label:
        raise MessageError('wrong_layout', f'layout.dim[1].label={block.label!r}, '
                           f'expected {label!r}')
    return block
