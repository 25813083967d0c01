# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The cascade (waterfall): the monitor's rolling order spectra of the probes along a run.

Item 3 of :mod:`bladerotor_ros.analysis.transient`: :func:`order_cascade`,
:class:`OrderCascade`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from ..spectral import order_spectra
from .inputs import _channels_2d, _check_int, _check_positive, _runs, keyphasor_angle, TWO_PI

__all__ = ['OrderCascade', 'order_cascade']

@dataclasses.dataclass(frozen=True)
class OrderCascade:
    """Order spectra of the probe channels along a run: the cascade (waterfall) data.

    Attributes
    ----------
    channels : tuple of str
    time_s : numpy.ndarray, shape (n_spectra,)
        Mid time of each window (s); for a speed-binned cascade the mean of its windows.
    speed_rpm : numpy.ndarray, shape (n_spectra,)
        Mean speed of each window (rpm, from the pulses).
    orders : numpy.ndarray, shape (n_bins,)
        Order of each bin (step ``1 / revolutions``).
    amplitude_m : numpy.ndarray, shape (n_channels, n_spectra, n_bins)
        Amplitude per bin, 0-peak (m).
    revolutions : int
        Window length in revolutions.
    averages : numpy.ndarray of int, shape (n_spectra,)
        Windows power-averaged into each row (1 unless speed-binned).
    """

    channels: tuple[str, ...]
    time_s: np.ndarray
    speed_rpm: np.ndarray
    orders: np.ndarray
    amplitude_m: np.ndarray
    revolutions: int
    averages: np.ndarray

    def index(self, channel: str) -> int:
        """Return the row of ``channel``."""
        if channel not in self.channels:
            raise ValueError(f'channel={channel!r}: allowed {", ".join(self.channels)}')
        return self.channels.index(channel)

    def bin_of(self, order: float) -> int:
        """Return the bin of ``order``."""
        return int(round(order * self.revolutions))

    def order_track_m(self, channel: str, order: float) -> np.ndarray:
        """Return the amplitude of ``order`` along the run (m), shape (n_spectra,)."""
        return self.amplitude_m[self.index(channel), :, self.bin_of(order)]

    @property
    def frequency_hz(self) -> np.ndarray:
        """Frequency of every bin of every spectrum (Hz), shape (n_spectra, n_bins)."""
        return self.speed_rpm[:, None] / 60.0 * self.orders[None, :]

    def speed_binned(self, step_rpm: float) -> 'OrderCascade':
        """Return the cascade power-averaged in speed bins of ``step_rpm`` (empty bins left out).

        Bin ``k`` holds the windows with ``k*step <= speed < (k+1)*step``; its speed and time
        are the mean of its windows'.
        """
        step = _check_positive('step_rpm', step_rpm)
        if self.speed_rpm.size == 0:
            return self
        key = np.floor(self.speed_rpm / step).astype(np.int64)
        bins, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
        del bins
        power = np.zeros((len(self.channels), counts.size, self.orders.size))
        np.add.at(power, (slice(None), inverse), self.amplitude_m ** 2)
        weights = np.bincount(inverse, minlength=counts.size)
        return OrderCascade(
            self.channels, np.bincount(inverse, self.time_s) / weights,
            np.bincount(inverse, self.speed_rpm) / weights, self.orders,
            np.sqrt(power / counts[None, :, None]), self.revolutions,
            np.bincount(inverse, self.averages, minlength=counts.size).astype(int))


def order_cascade(data: np.ndarray, fs_hz: float, keyphasor_times_s: np.ndarray, *,
                  channels: Sequence[str] | None = None, start_index: int = 0,
                  max_order: float = 60.0, window_revolutions: int = 16,
                  hop_revolutions: int = 4, samples_per_revolution: int = 256) -> OrderCascade:
    """Return the rolling order spectra of a run, each with its speed (cascade data).

    Parameters
    ----------
    data : numpy.ndarray, shape (n,) or (n, n_channels)
        Probe samples (m); non-finite samples split the record.
    fs_hz : float
        Sample rate (Hz).
    keyphasor_times_s : numpy.ndarray
        Keyphasor pulse times (s), on the clock of ``(start_index + i) / fs_hz``.
    channels : sequence of str, optional
    start_index : int
        Running sample index of ``data[0]``.
    max_order : float
        Highest order kept (at most ``samples_per_revolution / 2``).
    window_revolutions, hop_revolutions, samples_per_revolution : int
        The rolling spectrum (:class:`~bladerotor_ros.analysis.spectral.OrderTracker`):
        Hann window of ``window_revolutions`` (order resolution ``1 / window_revolutions``),
        one spectrum every ``hop_revolutions``.  Content above order
        ``samples_per_revolution / 2`` folds back when the shaft is slower than
        ``fs_hz / samples_per_revolution``.

    Returns
    -------
    OrderCascade
    """
    a, names = _channels_2d(data, channels)
    fs = _check_positive('fs_hz', fs_hz)
    spr = _check_int('samples_per_revolution', samples_per_revolution, 8)
    top = float(max_order)
    if not (0 < top <= spr / 2):
        raise ValueError(f'max_order={max_order!r}: allowed 0 < max_order <= '
                         f'samples_per_revolution/2 = {spr // 2}')
    t = (start_index + np.arange(a.shape[0])) / fs
    covered, theta = keyphasor_angle(t, keyphasor_times_s)
    ok = covered & np.isfinite(a).all(axis=1)
    spectra = []
    for lo, hi in _runs(ok):
        if hi - lo < 8:
            continue
        spectra.extend(order_spectra(
            a[lo:hi], np.mod(theta[lo:hi], TWO_PI), fs,
            samples_per_revolution=spr, window_revolutions=window_revolutions,
            hop_revolutions=hop_revolutions, window='hann', start_index=start_index + lo))
    orders = np.arange(int(math.floor(top * window_revolutions)) + 1) / window_revolutions
    nb = orders.size
    if spectra:
        amp = np.stack([s.amplitudes[:, :nb] for s in spectra], axis=1)
        time_s = np.array([0.5 * (s.t_start_s + s.t_end_s) for s in spectra])
        speed = np.array([s.mean_speed_rad_s * 60.0 / TWO_PI for s in spectra])
    else:
        amp = np.empty((a.shape[1], 0, nb))
        time_s = speed = np.empty(0)
    return OrderCascade(names, time_s, speed, orders, amp, int(window_revolutions),
                        np.ones(time_s.size, dtype=int))
