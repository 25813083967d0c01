# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The monitor's blade tip timing status words, from :class:`~.btt_monitor.BttMonitor`.

What the monitor node publishes of the BTT judgement: the ``<node>: btt`` status
(:func:`btt_status`: level, message, key values), the crack status with the BTT verdict
(:func:`with_btt_crack`) and the crack alarm (:func:`crack_alarm`).  Pure numpy: no rclpy.
"""

from __future__ import annotations

import math

import numpy as np

from bladerotor_ros.common import diagnostic_keys as keys

from .btt_monitor import BttMonitor

__all__ = ['btt_status', 'crack_alarm', 'SILENT_BLOCKS', 'with_btt_crack']

#: Shaft-sensor blocks (10 ms each at the rig's defaults) received since the last BTT block
#: that mean the BTT topics are not arriving (1 s: the BTT blocks come with every sensor
#: block).
SILENT_BLOCKS = 100


def _rpm(speed_rad_s: float) -> str:
    return f'{speed_rad_s * 30.0 / math.pi:.1f}' if math.isfinite(speed_rad_s) else ''


def btt_status(monitor: BttMonitor | None, *, blocks_without_btt: int = 0
               ) -> tuple[str, str, list[tuple[str, str]]]:
    """Return ``(level, message, key values)`` of the ``<node>: btt`` status.

    ``monitor`` None: no BTT configuration received yet (a rig without BTT): level OK, phase
    ``waiting``.  Level ERROR while blades are named (:attr:`BttMonitor.cracked_blades`: the
    latest steady window's static deflection, else the latest judged sweep of each engine
    order and direction: its natural frequencies), else WARN while the tip-timing part is not
    working (:attr:`BttMonitor.fault`, or ``blocks_without_btt``: the shaft sensors' blocks
    received since the last BTT block, :data:`SILENT_BLOCKS` or more), else OK.  Keys
    :data:`~bladerotor_ros.common.diagnostic_keys.BTT_KEYS` and per blade
    ``blade.<b>.<field>`` (:data:`~bladerotor_ros.common.diagnostic_keys.BTT_BLADE_FIELDS`;
    the frequency fields from the latest judged sweep).
    """
    if monitor is None:
        return 'OK', 'no blade tip timing stream (sensors/btt_config not received)', [
            ('btt_phase', 'waiting')]
    r = monitor.latest
    phase = monitor.phase
    cracked = monitor.cracked_blades
    against = monitor.current_baseline
    base = '' if against is None else _rpm(against.static_speed_rad_s)
    shown = r if r is not None else monitor.latest_sweep
    values = [('btt_phase', phase),
              ('btt_cracked_blades', ','.join(map(str, cracked))),
              ('btt_time_s', '' if shown is None else f'{shown.time_s:.3f}'),
              ('btt_speed_rpm', '' if shown is None else _rpm(shown.speed_rad_s)),
              ('btt_baseline_speed_rpm', base), ('btt_progress', monitor.progress())]
    assert tuple(k for k, _ in values) == keys.BTT_KEYS
    fault = monitor.fault
    if fault is None and blocks_without_btt >= SILENT_BLOCKS:
        fault = (f'no blade tip timing block while the shaft sensors delivered '
                 f'{blocks_without_btt} blocks (sensors/btt_arrivals or sensors/btt_opr '
                 'not received)')
    sweeps = [s for s in monitor.sweep_results.values()]
    latest_sweep = max(sweeps, key=lambda s: s.time_s) if sweeps else None
    B = monitor.config.blade_count
    if r is None and latest_sweep is None:
        message = ('learning the healthy baseline: ' if phase == 'learning'
                   else 'waiting for blade tip timing revolutions: ') + monitor.progress()
    else:
        nan = np.full(B, np.nan)
        static = r if r is not None else None
        columns = (nan if static is None else static.static_deflection_m,
                   nan if static is None else static.static_change_m,
                   nan if static is None else static.static_z,
                   nan if latest_sweep is None else latest_sweep.frequency_change_rel,
                   nan if latest_sweep is None else latest_sweep.frequency_z)
        for b in range(B):
            for field, column in zip(keys.BTT_BLADE_FIELDS, columns):
                fmt = '.4g' if field.endswith('_m') else '.3g'
                values.append((f'blade.{b}.{field}', format(float(column[b]), fmt)))
            values.append((f'blade.{b}.cracked', 'true' if b in cracked else 'false'))
        if cracked:
            message = monitor.crack_words()
        else:
            message = r.message if r is not None else ''
            if phase == 'learning' or (r is not None and r.phase == 'learning'
                                       and monitor.baseline is not None):
                message += '; judging from the next window: ' + monitor.progress()
            if latest_sweep is not None:
                message += ('; ' if message else '') + latest_sweep.message
    if monitor.latest_sweep is not None and monitor.latest_sweep.phase != 'judging':
        message += '; ' + monitor.latest_sweep.message
    if cracked:
        return 'ERROR', message + (f'; blade tip timing not working: {fault}' if fault else ''), \
            values
    if fault is not None:
        return 'WARN', f'blade tip timing not working: {fault}; ' + message, values
    return 'OK', message, values


def with_btt_crack(level: str, message: str, values: list[tuple[str, str]],
                   monitor: BttMonitor | None) -> tuple[str, str, list[tuple[str, str]]]:
    """Return the monitor's crack status ``(level, message, key values)`` with the BTT verdict.

    The shaft detector's status (``level``, ``message``, ``values`` with
    :data:`~bladerotor_ros.common.diagnostic_keys.CRACK_DETECTED_KEY`) is kept; when the
    blade tip timing names a blade (:attr:`BttMonitor.cracked_blades`) the level is ERROR,
    ``crack_detected`` is ``'true'`` and the message gains ``blade tip timing: ...`` naming
    the blade and the mechanism (:meth:`BttMonitor.crack_words`).
    """
    if monitor is None or not monitor.cracked_blades:
        return level, message, values
    words = f'blade tip timing: {monitor.crack_words()}'
    values = [(k, 'true' if k == keys.CRACK_DETECTED_KEY else v) for k, v in values]
    if not any(k == keys.CRACK_DETECTED_KEY for k, _ in values):
        values.insert(0, (keys.CRACK_DETECTED_KEY, 'true'))
    return 'ERROR', f'{words}; shaft: {message}', values


def crack_alarm(shaft_detected: bool, monitor: BttMonitor | None) -> bool:
    """Return the monitor's crack alarm: the shaft detector's or a blade named by BTT."""
    return bool(shaft_detected) or bool(monitor is not None and monitor.cracked_blades)
