# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The detectors a scorecard runs: the plug-in interface and one scenario's run.

Detector interface (a user's detector plugs in as ``--detector mypkg.mod:MyDetector``)::

    class MyDetector:
        def __init__(self, info: ScenarioInfo, **params): ...
        def update(self, times_s, data):
            '''times_s (n,) in s; data (n, len(info.channels)) in info.units.
            Return the alarm state after this block (bool), or a list of
            (time_s, alarm) state changes inside it, or None (no change).'''

Any callable ``factory(info, **params)`` returning such an object works.  Blocks arrive in
time order, contiguous, from t = 0 of the scenario; ``--param NAME=VALUE`` options reach
``params``.  An alarm state change is scored at the time the detector gives (a bool is
taken at the block's last sample).

:func:`run_detector` runs one over one scenario's store (on a Dask worker) and returns its
:class:`~.traces.DetectorTrace`; :mod:`.scorecard` scores the traces.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from bladerotor_ros.model.parameters import ConfigError

from .traces import DetectorTrace

__all__ = ['BuiltinDetector', 'load_detector', 'run_detector', 'ScenarioInfo']

_CHANNEL_ORDER = ('x', 'y', 'torsion_angle', 'torsion_rate', 'shaft_angle', 'speed')


@dataclasses.dataclass(frozen=True)
class ScenarioInfo:
    """What a detector is told about a scenario (never the ground truth)."""

    scenario_id: str
    sample_rate_hz: float
    channels: tuple[str, ...]
    units: tuple[str, ...]
    vane_count: int | None
    blade_count: int | None
    duration_s: float


class BuiltinDetector:
    """The monitor's crack detector (order tracking + crack orders), as a plug-in.

    Runs :class:`bladerotor_ros.analysis.detector.CrackDetector` on x, y, torsion angle and rate,
    with the shaft angle as keyphasor; ``params`` are monitor settings
    (:data:`bladerotor_ros.analysis.monitor_config.MONITOR_PARAMETERS`).
    """

    def __init__(self, info: ScenarioInfo, **params: Any) -> None:
        from bladerotor_ros.analysis.detector import CrackDetector
        from bladerotor_ros.analysis.monitor_config import make_tracker, MonitorConfig

        law = {k: v for k, v in (('vane_count', info.vane_count),
                                 ('blade_count', info.blade_count)) if v is not None}
        self._config = MonitorConfig({**law, **params})
        self._channels = ('x', 'y', 'torsion_angle', 'torsion_rate')
        missing = [c for c in (*self._channels, 'shaft_angle') if c not in info.channels]
        if missing:
            raise ConfigError(f'detector=builtin needs the channels {", ".join(missing)}')
        self._cols = [info.channels.index(c) for c in self._channels]
        self._angle = info.channels.index('shaft_angle')
        self._tracker = make_tracker(self._config, len(self._channels), info.sample_rate_hz)
        self._detector = CrackDetector(self._config, self._channels)
        self._fs = info.sample_rate_hz
        self._state = False

    def update(self, times_s: np.ndarray, data: np.ndarray) -> list[tuple[float, bool]]:
        """Feed a block; return the alarm state changes (time_s, alarm)."""
        start = int(round(times_s[0] * self._fs))
        angle = np.mod(data[:, self._angle], 2.0 * math.pi)
        changes = []
        for spectrum in self._tracker.push(start, data[:, self._cols], angle):
            assessment = self._detector.update(spectrum, self._channels)
            if assessment.crack_detected != self._state:
                self._state = assessment.crack_detected
                changes.append((float(assessment.time_s), self._state))
        return changes


def load_detector(spec: str) -> Callable[..., Any]:
    """Return the detector factory named by ``spec`` (``builtin`` or ``module:Name``).

    Raises
    ------
    ConfigError
        If the module or the name cannot be imported, or is not callable.
    """
    if spec == 'builtin':
        return BuiltinDetector
    if ':' not in spec:
        raise ConfigError(f"detector={spec!r} must be 'builtin' or 'module:Name'")
    module_name, _, attr = spec.partition(':')
    try:
        obj: Any = importlib.import_module(module_name)
        for part in attr.split('.'):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f'detector={spec!r} cannot be imported: {exc}') from None
    if not callable(obj):
        raise ConfigError(f'detector={spec!r} is not a callable or class')
    return obj


def _open_store(path: Path):
    import zarr
    return zarr.open_group(str(path), mode='r')


def run_detector(spec: str, params: Mapping[str, Any], store: str, label: Mapping[str, Any],
                 chunk_s: float = 5.0) -> DetectorTrace:
    """Run the detector ``spec`` over one scenario's store (runs on a Dask worker)."""
    group = _open_store(Path(store))
    names = [c for c in _CHANNEL_ORDER if c in group] + sorted(
        c for c in group.array_keys() if c not in _CHANNEL_ORDER and c != 'time')
    arrays = [group[c] for c in names]
    time_arr = group['time']
    n = time_arr.shape[0]
    fs = float(group.attrs.get('sample_rate') or 0.0)
    if not fs > 0:
        t01 = time_arr[:2]
        fs = 1.0 / float(t01[1] - t01[0])
    info = ScenarioInfo(str(label['scenario_id']), fs, tuple(names),
                        tuple(str(a.attrs.get('units', '')) for a in arrays),
                        _opt_int(label.get('vane_count')), _opt_int(label.get('blade_count')),
                        float(label['duration_s']))
    detector = load_detector(spec)(info, **params)
    step = max(1, int(round(chunk_s * fs)))
    changes: list[tuple[float, bool]] = []
    state = False
    for lo in range(0, n, step):
        hi = min(n, lo + step)
        times = np.asarray(time_arr[lo:hi], dtype=float)
        data = np.stack([np.asarray(a[lo:hi], dtype=float) for a in arrays], axis=1)
        out = detector.update(times, data)
        if out is None:
            continue
        if isinstance(out, (bool, np.bool_)):
            out = [(float(times[-1]), bool(out))] if bool(out) != state else []
        for t, on in out:
            if bool(on) != state:
                state = bool(on)
                changes.append((float(t), state))
    return DetectorTrace(info.scenario_id, info.duration_s, tuple(changes))


def _opt_int(value: Any) -> int | None:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    return int(value)
