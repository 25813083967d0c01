# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The blade tip timing (BTT) detector of ``bladerotor score``, run offline on a stored stream.

A dataset store's ``btt`` group (:mod:`.dataset`: arrival times, probes, OPR times and the
configuration; never the ``btt_truth`` group) is cut into the rig's blocks (``block_rate``
of the rig node, by time) and fed block by block to the monitor's own BTT judgement,
:class:`~bladerotor_ros.analysis.btt_monitor.BttMonitor` made by
:func:`~bladerotor_ros.analysis.monitor_config.make_btt_monitor` from the monitor settings,
as ``monitor_node`` feeds it the ``sensors/btt_arrivals`` and ``sensors/btt_opr`` blocks: what
the node would decide on the same stream, with whatever indicators the monitor has.

The alarm is on while the monitor names a blade (:attr:`BttMonitor.cracked_blades`: the
latest steady window while judged, and the latest judged speed sweep of each engine order and
direction; what sets the node's crack alarm from BTT); it names those blades
(:class:`~.traces.DetectorTrace` ``named``), so the scorecard counts it as a detection only
while it names the cracked blade.  A scenario the
BTT detector cannot judge is listed with the reason: a store without BTT records, a
baseline never learned (not enough steady revolutions), or a crack that appears before the
baseline is learned (the baseline would hold it).

:func:`combine_traces` is the combination "either alarms" of the shaft detector and BTT.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .traces import DetectorTrace

__all__ = ['BTT_DETECTOR', 'COMBINED_DETECTOR', 'BttRun', 'btt_settings', 'btt_not_judged',
           'combine_traces', 'has_btt_records', 'run_btt_detector']

#: Names of the BTT detector and of the combination in a scorecard.
BTT_DETECTOR = 'btt'
COMBINED_DETECTOR = 'builtin or btt'


@dataclasses.dataclass(frozen=True)
class BttRun:
    """The BTT detector over one scenario: its trace and when it could judge.

    ``learned_s`` is the time (s) at which the healthy baseline was learned (None: never);
    ``reason`` says why the scenario cannot be judged at all (``trace`` None then).
    """

    scenario_id: str
    trace: DetectorTrace | None
    learned_s: float | None
    windows: int = 0
    revolutions: int = 0
    reason: str = ''


def has_btt_records(store: str | Path) -> bool:
    """Return True when the store holds a ``btt`` group (a dataset written with BTT)."""
    return (Path(store) / 'btt' / '.zgroup').is_file()


def btt_settings(params: Mapping[str, Any]) -> dict[str, Any]:
    """Return the BTT settings (``btt_*`` monitor parameters) in effect for ``params``."""
    from bladerotor_ros.analysis.monitor_config import MONITOR_PARAMETERS, MonitorConfig

    config = MonitorConfig(dict(params))
    return {p.name: getattr(config, p.name) for p in MONITOR_PARAMETERS
            if p.name.startswith('btt_')}


def _rig_block_length(fs_hz: float) -> int:
    from bladerotor_ros.wire.node_parameters import NODE_PARAMETERS_BY_NAME

    block_rate = float(NODE_PARAMETERS_BY_NAME['rig']['block_rate'].default)
    return max(1, int(round(fs_hz / block_rate)))


def run_btt_detector(params: Mapping[str, Any], store: str, label: Mapping[str, Any]) -> BttRun:
    """Run the monitor's BTT judgement over one scenario's stored stream (on a Dask worker).

    Parameters
    ----------
    params : mapping
        Monitor settings (:class:`~bladerotor_ros.analysis.monitor_config.MonitorConfig`).
    store : str
        The scenario's zarr store.
    label : mapping
        Its labels row: ``scenario_id`` and ``duration_s`` are used (never the truth).
    """
    import zarr

    from bladerotor_ros.analysis.btt import BttConfig
    from bladerotor_ros.analysis.monitor_config import make_btt_monitor, MonitorConfig

    sid, duration = str(label['scenario_id']), float(label['duration_s'])
    if not has_btt_records(store):
        return BttRun(sid, None, None, reason='the store holds no blade tip timing records '
                                              '(written before bladerotor dataset kept them)')
    root = zarr.open_group(str(store), mode='r')
    group = root['btt']
    attrs = dict(group.attrs)
    layout = BttConfig(probe_angles_rad=tuple(attrs['probe_angles_rad']),
                       tip_radius_m=float(attrs['tip_radius_m']),
                       blade_count=int(attrs['blade_count']))
    times = np.asarray(group['arrival_times_s'][:], dtype=float)
    probes = np.asarray(group['arrival_probes'][:], dtype=np.int64)
    opr = np.asarray(group['opr_times_s'][:], dtype=float)
    fs = float(root.attrs.get('sample_rate') or 0.0)
    if not fs > 0:
        raise ValueError(f'store {store!r} has no sample_rate attribute')
    monitor = make_btt_monitor(MonitorConfig(dict(params)), layout)
    length = _rig_block_length(fs)
    samples = int(round(duration * fs))
    starts = np.arange(0, max(samples, 1), length) / fs   # the rig's blocks' first samples
    a_cut = np.append(np.searchsorted(times, starts, side='left'), times.size)
    o_cut = np.append(np.searchsorted(opr, starts, side='left'), opr.size)
    a_cut[0] = o_cut[0] = 0   # whatever lies before the first block goes into it
    changes: list[tuple[float, bool]] = []
    named: list[tuple[int, ...]] = []
    learned = None
    state: tuple[bool, tuple[int, ...]] = (False, ())
    for k in range(len(a_cut) - 1):
        results = monitor.push(times[a_cut[k]:a_cut[k + 1]], probes[a_cut[k]:a_cut[k + 1]],
                               opr[o_cut[k]:o_cut[k + 1]])
        for result in results:
            if result.phase == 'learning' and learned is None and result.source == 'static':
                learned = float(result.time_s)
            # the monitor's verdict (its crack alarm): the latest steady window while judged,
            # and the latest judged sweep of each engine order and direction
            blades = monitor.cracked_blades
            now = (bool(blades), blades)
            if now != state:
                state = now
                changes.append((float(result.time_s), now[0]))
                named.append(blades)
    trace = DetectorTrace(sid, duration, tuple(changes), tuple(named), tuple(opr.tolist()))
    return BttRun(sid, trace, learned, monitor.windows, monitor.revolutions)


def btt_not_judged(runs: Mapping[str, BttRun], labels_rows: Mapping[str, Mapping[str, Any]],
                   baseline_revolutions: int) -> dict[str, str]:
    """Return scenario id -> reason for the runs the BTT detector could not judge."""
    out = {}
    for sid, run in runs.items():
        row = labels_rows[sid]
        onset = None if bool(row.get('healthy', False)) else float(row['crack_onset_s'])
        if run.trace is None:
            out[sid] = run.reason
        elif run.learned_s is None:
            out[sid] = (f'no BTT baseline learned: {baseline_revolutions} steady revolutions '
                        f'never came in a row ({run.revolutions} revolutions seen)')
        elif onset is not None and onset < run.learned_s:
            out[sid] = (f'the crack appears at {onset:g} s, while the BTT baseline is '
                        f'learned (until {run.learned_s:.1f} s)')
    return out


def combine_traces(shaft: DetectorTrace, btt: DetectorTrace) -> DetectorTrace:
    """Return the combination of two traces of a scenario: the alarm is on when either is.

    While the shaft detector's alarm is on, the combined alarm names no blade (a detection
    whatever BTT names); while only BTT's is on, it names BTT's blades.
    """
    events = sorted([(t, 0, on, None) for t, on in shaft.changes]
                    + [(t, 1, on, (btt.named[i] if btt.named is not None else None))
                       for i, (t, on) in enumerate(btt.changes)], key=lambda e: (e[0], e[1]))
    shaft_on = btt_on = False
    btt_named: tuple[int, ...] | None = ()
    state: tuple[bool, Any] = (False, ())
    changes, named = [], []
    for t, which, on, blades in events:
        if which == 0:
            shaft_on = bool(on)
        else:
            btt_on, btt_named = bool(on), blades
        now = (shaft_on or btt_on, None if shaft_on else (btt_named if btt_on else ()))
        if now != state:
            state = now
            changes.append((t, now[0]))
            named.append(now[1])
    return DetectorTrace(shaft.scenario_id, shaft.duration_s, tuple(changes), tuple(named),
                         btt.revolution_times_s or shaft.revolution_times_s)
