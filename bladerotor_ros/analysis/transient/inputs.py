# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""What every transient view starts from: the checked inputs and the keyphasor's shaft angle.

Item 0 of :mod:`bladerotor_ros.analysis.transient`: :func:`keyphasor_angle` rebuilds the
shaft angle from the keyphasor pulses alone (:class:`~bladerotor_ros.analysis.btt.ShaftAngle`),
and the one-line checks of the views' arguments.
"""

from __future__ import annotations

import math
from typing import Any, Iterator, Sequence

import numpy as np

from ..btt import ShaftAngle

__all__ = ['keyphasor_angle', 'TWO_PI']

TWO_PI = 2.0 * math.pi

def _check_int(name: str, value: Any, low: int, high: int | None = None) -> int:
    if (isinstance(value, bool) or not isinstance(value, (int, np.integer))
            or value < low or (high is not None and value > high)):
        allowed = f'an integer >= {low}' if high is None else f'an integer in [{low}, {high}]'
        raise ValueError(f'{name}={value!r}: allowed {allowed}')
    return int(value)


def _check_positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f'{name}={value!r}: allowed a finite number > 0')
    return v


def _channels_2d(data: Any, channels: Sequence[str] | None) -> tuple[np.ndarray, tuple[str, ...]]:
    a = np.asarray(data, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] == 0:
        raise ValueError(f'data.shape={np.shape(data)}: allowed (n,) or (n, n_channels), n > 0')
    names = tuple(channels) if channels is not None else tuple(
        f'ch{i}' for i in range(a.shape[1]))
    if len(names) != a.shape[1]:
        raise ValueError(f'channels={names!r}: allowed {a.shape[1]} names, one per column')
    return a, names


def keyphasor_angle(time_s: np.ndarray, keyphasor_times_s: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Return where the pulses cover ``time_s`` and the shaft angle there.

    Parameters
    ----------
    time_s : numpy.ndarray, shape (n,)
        Sample times (s).
    keyphasor_times_s : numpy.ndarray
        Keyphasor pulse times (s), increasing, at least 4.

    Returns
    -------
    covered : numpy.ndarray of bool, shape (n,)
        Samples between the first and the last pulse.
    angle_rad : numpy.ndarray, shape (n,)
        Shaft angle (rad, ``2 pi k`` at pulse ``k`` counted from the first; NaN outside).
    """
    shaft = ShaftAngle(keyphasor_times_s)
    t = np.asarray(time_s, dtype=float)
    covered = shaft.covers(t)
    angle = np.full(t.shape, np.nan)
    angle[covered] = shaft.angle_rad(t[covered])
    return covered, angle


def _runs(ok: np.ndarray) -> Iterator[tuple[int, int]]:
    """Yield ``(lo, hi)`` of the runs of True in ``ok``."""
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return
    breaks = np.flatnonzero(np.diff(idx) != 1) + 1
    for run in np.split(idx, breaks):
        yield int(run[0]), int(run[-1]) + 1
