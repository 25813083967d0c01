# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""1x vectors of a whole record (Bode and polar data) and their slow-roll compensation.

Item 1 of :mod:`bladerotor_ros.analysis.transient` offline: :func:`one_x_vectors`,
:func:`slow_roll_compensated`; the same vectors block by block are :mod:`.stream`'s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from ..spectral import AngleResampler
from .inputs import _channels_2d, _check_int, _check_positive, _runs, keyphasor_angle, TWO_PI

__all__ = ['OneXVectors', 'one_x_vectors', 'slow_roll_compensated']

@dataclasses.dataclass(frozen=True)
class OneXVectors:
    """The 1x vector per block of whole revolutions: Bode and polar data.

    Attributes
    ----------
    channels : tuple of str
        Channel names (rows).
    time_s : numpy.ndarray, shape (n,)
        Mid time of each block (s).
    speed_rpm : numpy.ndarray, shape (n,)
        Mean speed of each block from its pulses (rpm).
    amplitude_m : numpy.ndarray, shape (n_channels, n)
        1x amplitude, 0-peak (m).
    phase_lag_deg : numpy.ndarray, shape (n_channels, n)
        1x phase lag, keyphasor to the next positive peak, in ``[0, 360)`` (deg).
    revolutions : int
        Revolutions per block.
    slow_roll_m : numpy.ndarray of complex, shape (n_channels,), optional
        The slow-roll vector ``A exp(-i phi)`` (m) subtracted from every vector, or None
        (not compensated).
    """

    channels: tuple[str, ...]
    time_s: np.ndarray
    speed_rpm: np.ndarray
    amplitude_m: np.ndarray
    phase_lag_deg: np.ndarray
    revolutions: int
    slow_roll_m: np.ndarray | None = None

    def index(self, channel: str) -> int:
        """Return the row of ``channel``."""
        if channel not in self.channels:
            raise ValueError(f'channel={channel!r}: allowed {", ".join(self.channels)}')
        return self.channels.index(channel)

    @property
    def vector_m(self) -> np.ndarray:
        """The complex 1x vectors ``A exp(-i phi)`` (m), shape (n_channels, n)."""
        return self.amplitude_m * np.exp(-1j * np.radians(self.phase_lag_deg))

    def unwrapped_phase_lag_deg(self) -> np.ndarray:
        """Phase lag made continuous along the run (deg), shape (n_channels, n).

        Anchored at each channel's largest amplitude, where it equals ``phase_lag_deg``
        (an unwrap started at a slow-roll point near zero amplitude would carry its noise).
        """
        lag = np.degrees(np.unwrap(np.radians(self.phase_lag_deg), axis=-1))
        if lag.shape[-1] == 0:
            return lag
        top = np.argmax(self.amplitude_m, axis=-1)
        rows = np.arange(lag.shape[0])
        shift = 360.0 * np.round((lag[rows, top] - self.phase_lag_deg[rows, top]) / 360.0)
        return lag - shift[:, None]


def one_x_vectors(data: np.ndarray, fs_hz: float, keyphasor_times_s: np.ndarray, *,
                  channels: Sequence[str] | None = None, start_index: int = 0,
                  revolutions: int = 1, samples_per_revolution: int = 64) -> OneXVectors:
    """Return the keyphasor-referred 1x vector of every block of ``revolutions``.

    Parameters
    ----------
    data : numpy.ndarray, shape (n,) or (n, n_channels)
        Probe samples (m).  Non-finite samples split the record (no block spans them).
    fs_hz : float
        Sample rate (Hz).
    keyphasor_times_s : numpy.ndarray
        Keyphasor pulse times (s) on the clock of ``(start_index + i) / fs_hz``.
    channels : sequence of str, optional
        Names of the columns.
    start_index : int
        Running sample index of ``data[0]``.
    revolutions : int
        Whole revolutions per block (>= 1; 1 is the per-revolution sampling of a Bode plot).
    samples_per_revolution : int
        Angle samples per revolution of the resampling (even, >= 8).

    Returns
    -------
    OneXVectors
        Empty (n = 0) if the pulses cover less than one block.

    Examples
    --------
    >>> import numpy as np
    >>> fs, f = 5000.0, 40.0
    >>> t = np.arange(10000) / fs
    >>> pulses = np.arange(0, 2.0, 1 / f) + 0.003
    >>> x = 2e-5 * np.cos(2 * np.pi * f * (t - 0.003) - np.radians(30))
    >>> v = one_x_vectors(x, fs, pulses)
    >>> round(float(v.amplitude_m[0, 5]) * 1e6, 3), round(float(v.phase_lag_deg[0, 5]), 2)
    (20.0, 30.0)
    """
    a, names = _channels_2d(data, channels)
    fs = _check_positive('fs_hz', fs_hz)
    n_rev = _check_int('revolutions', revolutions, 1)
    spr = _check_int('samples_per_revolution', samples_per_revolution, 8)
    t = (start_index + np.arange(a.shape[0])) / fs
    covered, theta = keyphasor_angle(t, keyphasor_times_s)
    ok = covered & np.isfinite(a).all(axis=1)
    block = n_rev * spr
    times, speeds, vectors = [], [], []
    for lo, hi in _runs(ok):
        if hi - lo < 8:
            continue
        resampler = AngleResampler(spr, a.shape[1])
        _, angle_data, pos = resampler.push(start_index + lo, a[lo:hi],
                                                np.mod(theta[lo:hi], TWO_PI))
        # the grid starts on a whole revolution (a pulse); keep whole blocks
        count = angle_data.shape[0] // block
        if count == 0:
            continue
        rows = angle_data[:count * block].reshape(count, block, a.shape[1])
        spec = np.fft.rfft(rows, axis=1)[:, n_rev, :] * (2.0 / block)   # (count, channels)
        edges = np.append(pos[:count * block:block],
                          _end_position(pos, count * block))
        t_edges = edges / fs
        times.append(0.5 * (t_edges[:-1] + t_edges[1:]))
        speeds.append(60.0 * n_rev / np.diff(t_edges))
        vectors.append(spec)
    if vectors:
        vec = np.concatenate(vectors).T
        time_s, speed = np.concatenate(times), np.concatenate(speeds)
    else:
        vec = np.empty((a.shape[1], 0), dtype=complex)
        time_s = speed = np.empty(0)
    lag = np.mod(-np.degrees(np.angle(vec)), 360.0)
    return OneXVectors(names, time_s, speed, np.abs(vec), lag, n_rev)

def slow_roll_compensated(vectors: OneXVectors, low_rpm: float, high_rpm: float
                          ) -> OneXVectors:
    """Return the vectors minus their mean over the slow-roll speeds ``[low_rpm, high_rpm]``.

    At slow roll the rotor barely responds to its unbalance, so the 1x vector there is the
    probe's runout (mechanical and electrical, locked to the shaft angle), which is in every
    vector; subtracting it leaves the rotor's response (API 684).  Choose a range well below
    the first critical speed (e.g. 10-20 % of it).

    Raises
    ------
    ValueError
        If the range is not ``0 <= low_rpm < high_rpm`` or holds no block of the run.
    """
    if vectors.slow_roll_m is not None:
        raise ValueError('slow_roll: the vectors are already compensated')
    low, high = float(low_rpm), float(high_rpm)
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low < high):
        raise ValueError(f'slow_roll_rpm={low_rpm!r}:{high_rpm!r}: allowed 0 <= low < high '
                         '(rpm)')
    inside = (vectors.speed_rpm >= low) & (vectors.speed_rpm <= high)
    if not inside.any():
        span = (f'{vectors.speed_rpm.min():.0f}-{vectors.speed_rpm.max():.0f} rpm'
                if vectors.speed_rpm.size else 'no revolution')
        raise ValueError(f'slow_roll_rpm={low:g}:{high:g}: no revolution of the run in that '
                         f'range (it covers {span}): allowed a range the run passes through')
    reference = vectors.vector_m[:, inside].mean(axis=1)
    compensated = vectors.vector_m - reference[:, None]
    return dataclasses.replace(
        vectors, amplitude_m=np.abs(compensated),
        phase_lag_deg=np.mod(-np.degrees(np.angle(compensated)), 360.0),
        slow_roll_m=reference)


def _end_position(pos: np.ndarray, stop: int) -> float:
    """Sample position one angle step past the last kept sample ``pos[stop - 1]``."""
    if stop < pos.size:
        return float(pos[stop])
    return float(2 * pos[stop - 1] - pos[stop - 2])
