# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The 1x vectors of a live stream in blocks (the recorder's Bode views).

Item 1 of :mod:`bladerotor_ros.analysis.transient` live: :class:`OneXStream` gives each
revolution's vector once, when it is complete, equal to :func:`~.one_x.one_x_vectors` of the
whole record to 2e-6 relative (test/test_transient.py).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from .inputs import _channels_2d, _check_int, _check_positive
from .one_x import one_x_vectors, OneXVectors

__all__ = ['OneXStream']

class OneXStream:
    """The 1x vectors of a stream in blocks: each revolution once, when it is complete.

    :meth:`push` appends a block of probe samples and the keyphasor pulses within it and
    returns the vectors of the revolutions completed since the last call (an
    :class:`OneXVectors` of ``revolutions=1``, possibly empty), computed by
    :func:`one_x_vectors` over the unfinished part with ``history_revolutions`` emitted
    revolutions before it.  A revolution is complete when ``lead_revolutions`` more pulses
    follow its closing pulse (the shaft-angle spline is not at its end there), so a vector
    comes out ``lead_revolutions + 1`` revolutions late; the work is done every
    ``chunk_revolutions`` pulses (the cost of one call is one spline and one resampling of
    the buffer).  ``phase_lag_unwrapped_deg`` of each result continues the previous ones (an
    offline run anchors its unwrap at the largest amplitude instead,
    :meth:`OneXVectors.unwrapped_phase_lag_deg`).  A gap in ``start_index`` starts the
    buffer again.

    Parameters
    ----------
    channels : sequence of str
        Names of the columns of the pushed samples.
    samples_per_revolution : int
        As :func:`one_x_vectors`.
    history_revolutions, lead_revolutions, chunk_revolutions : int
        Context kept before the first unfinished revolution (>= 2), pulses after a
        revolution's end before it is emitted (>= 1), pulses between two analyses (>= 1).
    """

    def __init__(self, channels: Sequence[str] = ('x', 'y'), *, samples_per_revolution: int = 64,
                 history_revolutions: int = 4, lead_revolutions: int = 2,
                 chunk_revolutions: int = 8) -> None:
        self.channels = tuple(channels)
        self.spr = _check_int('samples_per_revolution', samples_per_revolution, 8)
        self.history = _check_int('history_revolutions', history_revolutions, 2)
        self.lead = _check_int('lead_revolutions', lead_revolutions, 1)
        self.chunk = _check_int('chunk_revolutions', chunk_revolutions, 1)
        self._parts: list[np.ndarray] = []
        self._start: int | None = None      # sample index of the buffer's first sample
        self._next: int | None = None       # sample index expected next
        self._pulses = np.empty(0)
        self._new_pulses = 0
        self._last_mid_s = -math.inf
        self._last_lag = np.full(len(self.channels), math.nan)

    def reset(self) -> None:
        """Forget the buffer (the unwrap goes on from the last phase)."""
        self._parts, self._start, self._next = [], None, None
        self._pulses, self._new_pulses = np.empty(0), 0

    def push(self, start_index: int, data: np.ndarray, fs_hz: float,
             pulses_s: np.ndarray) -> tuple[OneXVectors, np.ndarray]:
        """Append one block; return the new vectors and their unwrapped phase lag (deg).

        Parameters
        ----------
        start_index : int
            Running sample index of ``data[0]``.
        data : numpy.ndarray, shape (n, n_channels)
            Probe samples (m).
        fs_hz : float
            Sample rate (Hz).
        pulses_s : numpy.ndarray
            Keyphasor pulse times within the block (s, on the clock of ``index / fs_hz``).
        """
        a, _ = _channels_2d(data, self.channels)
        fs = _check_positive('fs_hz', fs_hz)
        if self._next is not None and int(start_index) != self._next:
            self.reset()
        if self._start is None:
            self._start = int(start_index)
        self._parts.append(a)
        self._next = int(start_index) + a.shape[0]
        p = np.asarray(pulses_s, dtype=float).ravel()
        p = p[np.isfinite(p)]
        if self._pulses.size and p.size:
            p = p[p > self._pulses[-1]]
        self._pulses = np.concatenate([self._pulses, p])
        self._new_pulses += p.size
        empty = self._empty()
        if self._new_pulses < self.chunk or self._pulses.size < self.lead + 4:
            return empty, np.empty((len(self.channels), 0))
        self._new_pulses = 0
        buffer = np.concatenate(self._parts) if len(self._parts) > 1 else self._parts[0]
        self._parts = [buffer]
        v = one_x_vectors(buffer, fs, self._pulses, channels=self.channels,
                          start_index=self._start, samples_per_revolution=self.spr)
        end_s = self._pulses[-1 - self.lead]
        period = np.diff(self._pulses).min() if self._pulses.size > 1 else 0.0
        keep = (v.time_s > self._last_mid_s + 0.25 * period) & \
            (v.time_s + 60.0 / (2.0 * v.speed_rpm) <= end_s + 1e-9)
        out = dataclasses.replace(v, time_s=v.time_s[keep], speed_rpm=v.speed_rpm[keep],
                                  amplitude_m=v.amplitude_m[:, keep],
                                  phase_lag_deg=v.phase_lag_deg[:, keep])
        lag = self._unwrapped(out.phase_lag_deg)
        if out.time_s.size:
            self._last_mid_s = float(out.time_s[-1])
        # forget all but the history before the first unfinished revolution
        first = max(0, self._pulses.size - 1 - self.lead - self.history)
        cut = int(math.ceil(self._pulses[first] * fs)) - self._start
        if cut > 0:
            self._parts = [buffer[cut:]]
            self._start += cut
            self._pulses = self._pulses[first:]
        return out, lag

    def _empty(self) -> OneXVectors:
        n = len(self.channels)
        return OneXVectors(self.channels, np.empty(0), np.empty(0), np.empty((n, 0)),
                           np.empty((n, 0)), 1)

    def _unwrapped(self, lag: np.ndarray) -> np.ndarray:
        """Continue the unwrap of the phase lag from the last value emitted (deg)."""
        if lag.shape[1] == 0:
            return lag.copy()
        prev = np.where(np.isfinite(self._last_lag), self._last_lag, lag[:, 0])
        joined = np.degrees(np.unwrap(np.radians(np.column_stack([prev, lag])), axis=1))
        out = joined[:, 1:] + (prev - joined[:, 0])[:, None]
        self._last_lag = out[:, -1].copy()
        return out
