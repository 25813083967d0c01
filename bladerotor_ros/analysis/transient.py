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
"""Transient views of a run-up or coast-down: Bode, polar, cascade and measured Campbell.

Input is the published stream only: the probe channels (x, y; m), their sample rate and
the keyphasor pulse times (s).  The shaft angle is rebuilt from the pulses
(:class:`~bladerotor_ros.analysis.btt.ShaftAngle`: ``theta = 2 pi k`` at pulse ``k``, a
cubic spline between), so every phase below is referred to the keyphasor and every speed is
the keyphasor's; neither the rig's ideal encoder channel nor its truth is read.

1. **1x vectors** (:func:`one_x_vectors`; block by block, live, :class:`OneXStream`): the
   channels are resampled onto the angle grid
   (:class:`~bladerotor_ros.analysis.spectral.AngleResampler`, the monitor's computed order
   tracking), cut into blocks of ``revolutions`` whole revolutions that start at a pulse, and
   the 1x component of each block is its DFT at order 1: ``X = (2/M) sum x_m exp(-i
   theta_m)`` over the block's ``M`` angle samples.  For ``x = A cos(theta - phi)`` this
   is ``A exp(-i phi)``: the amplitude ``A`` (0-peak) and the **phase lag** ``phi``, the
   angle from the keyphasor pulse to the next positive peak of the 1x signal, in degrees of
   shaft rotation, positive and growing as the response falls behind its excitation (the
   convention of API 670 and Bently Nevada instruments: 0 deg well below a critical speed,
   90 deg at it, 180 deg above it for an unbalance response).  Against the block's mean
   speed this is the **Bode** plot; the same vectors in polar form are the **polar** plot.
   :func:`slow_roll_compensated` subtracts the mean vector of a slow-roll speed range (the
   probe runout, which a shaft turning too slowly to respond still shows; API 684).
2. **Resonances from the Bode data** (:func:`bode_resonances`): peaks of the 1x amplitude
   (scipy.signal.find_peaks), the speed refined by a parabola through the top of the peak,
   the half-power speeds ``N1, N2`` and the amplification factor ``AF = Nc / (N2 - N1)``
   of API 684 (``1/(2 zeta)`` for a lightly damped mode), and the phase change across the
   half-power band (90 deg for one mode).
3. **Cascade** (:func:`order_cascade`): the monitor's rolling order spectra
   (:func:`~bladerotor_ros.analysis.spectral.order_spectra`, Hann window of
   ``window_revolutions``) of the probe channels, each with its mean speed, optionally
   power-averaged in speed bins (:meth:`OrderCascade.speed_binned`).  Plotted against
   speed, it is the waterfall.
4. **Measured Campbell / interference diagram** (:func:`measured_campbell`): for each
   integer order, the peaks of its amplitude along the run (an order meeting a natural
   frequency), each a point ``(speed, order * speed / 60)``; :func:`compare_campbell` pairs
   them with the model's crossings (``bladerotor campbell``,
   :func:`bladerotor_ros.model.modal.campbell`).

Plain numpy/scipy; the plots are drawn by ``bladerotor analyze --plots`` (apps).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterator, Mapping, Sequence

import numpy as np
from scipy.signal import find_peaks

from .btt import ShaftAngle
from .spectral import AngleResampler, noise_floor_bins, order_spectra

__all__ = ['OneXVectors', 'OneXStream', 'BodeResonance', 'OrderCascade', 'ResonanceCrossing',
           'CampbellMatch', 'keyphasor_angle', 'one_x_vectors', 'slow_roll_compensated',
           'bode_resonances', 'order_cascade', 'measured_campbell', 'compare_campbell']

TWO_PI = 2.0 * math.pi
#: Half-power level of a resonance peak (amplitude ratio).
HALF_POWER = 1.0 / math.sqrt(2.0)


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


@dataclasses.dataclass(frozen=True)
class BodeResonance:
    """A resonance read from the Bode plot of one channel.

    Attributes
    ----------
    channel : str
    speed_rpm : float
        Speed of the 1x amplitude peak (rpm): the measured critical speed.
    frequency_hz : float
        The same as a frequency, ``speed_rpm / 60`` (Hz).
    amplitude_m : float
        Peak 1x amplitude, 0-peak (m).
    phase_lag_deg : float
        Phase lag at the peak (deg, ``[0, 360)``).
    half_power_low_rpm, half_power_high_rpm : float
        Speeds where the amplitude is ``peak / sqrt(2)`` below and above the peak (rpm; NaN
        if the run does not reach that level on that side).
    amplification_factor : float
        ``speed_rpm / (half_power_high_rpm - half_power_low_rpm)`` (API 684; NaN if a
        half-power speed is missing).
    phase_change_deg : float
        Unwrapped phase lag at the upper half-power speed minus at the lower (deg; 90 for a
        single mode, NaN if a half-power speed is missing).
    """

    channel: str
    speed_rpm: float
    frequency_hz: float
    amplitude_m: float
    phase_lag_deg: float
    half_power_low_rpm: float
    half_power_high_rpm: float
    amplification_factor: float
    phase_change_deg: float

    def to_dict(self) -> dict[str, Any]:
        """Return the resonance as a JSON-ready dict."""
        return dataclasses.asdict(self)


def _crossing(speed: np.ndarray, amp: np.ndarray, level: float, i_peak: int,
              step: int) -> tuple[float, int] | None:
    """Return the speed (and the index beyond it) where ``amp`` falls below ``level``."""
    j = i_peak
    while 0 <= j + step < amp.size:
        if amp[j + step] < level:
            k = j + step
            s = (amp[j] - level) / (amp[j] - amp[k])
            return float(speed[j] + s * (speed[k] - speed[j])), k
        j += step
    return None


def bode_resonances(vectors: OneXVectors, channel: str, *, min_prominence: float = 0.5,
                    min_height_fraction: float = 0.1,
                    top_fraction: float = 0.9) -> list[BodeResonance]:
    """Return the resonances (peaks of the 1x amplitude) of one channel, by speed.

    Parameters
    ----------
    vectors : OneXVectors
        Bode data of a run whose speed changes monotonically (a run-up or a coast-down).
    channel : str
    min_prominence : float
        A peak must stand out by this fraction of its own height (scipy.signal.find_peaks
        ``prominence``; 0.5: it falls to at most half its height on both sides).
    min_height_fraction : float
        A peak must reach this fraction of the channel's largest 1x amplitude in the run (so
        that wiggles of a slow-roll compensated vector near zero are not resonances).
    top_fraction : float
        The critical speed is the vertex of a parabola fitted (amplitude against speed)
        through the points above this fraction of the peak (at least 3; else the highest
        point).

    Returns
    -------
    list of BodeResonance
    """
    row = vectors.index(channel)
    if not (0.0 < min_prominence < 1.0):
        raise ValueError(f'min_prominence={min_prominence!r}: allowed 0 < value < 1')
    if not (0.0 < top_fraction < 1.0):
        raise ValueError(f'top_fraction={top_fraction!r}: allowed 0 < value < 1')
    order = np.argsort(vectors.speed_rpm, kind='stable')
    speed = vectors.speed_rpm[order]
    amp = vectors.amplitude_m[row, order]
    lag_unwrapped = vectors.unwrapped_phase_lag_deg()[row, order]
    if amp.size < 5:
        return []
    if not (0.0 <= min_height_fraction < 1.0):
        raise ValueError(f'min_height_fraction={min_height_fraction!r}: allowed 0 <= value < 1')
    peaks, props = find_peaks(amp, prominence=0.0)
    keep = ((props['prominences'] >= min_prominence * amp[peaks])
            & (amp[peaks] >= min_height_fraction * amp.max()))
    out = []
    for i in peaks[keep]:
        top = amp[i]
        lo_side = _crossing(speed, amp, top * HALF_POWER, i, -1)
        hi_side = _crossing(speed, amp, top * HALF_POWER, i, +1)
        lo_i = _contiguous(amp, i, top * top_fraction, -1)
        hi_i = _contiguous(amp, i, top * top_fraction, +1)
        peak_rpm = float(speed[i])
        if hi_i - lo_i + 1 >= 3:
            c2, c1, _ = np.polyfit(speed[lo_i:hi_i + 1], amp[lo_i:hi_i + 1], 2)
            vertex = -c1 / (2.0 * c2) if c2 < 0 else peak_rpm
            if speed[lo_i] <= vertex <= speed[hi_i]:
                peak_rpm = float(vertex)
        n1 = lo_side[0] if lo_side else math.nan
        n2 = hi_side[0] if hi_side else math.nan
        af = peak_rpm / (n2 - n1) if lo_side and hi_side else math.nan
        if lo_side and hi_side:
            change = float(np.interp(n2, speed, lag_unwrapped)
                           - np.interp(n1, speed, lag_unwrapped))
        else:
            change = math.nan
        out.append(BodeResonance(
            channel=channel, speed_rpm=peak_rpm, frequency_hz=peak_rpm / 60.0,
            amplitude_m=float(top), phase_lag_deg=float(vectors.phase_lag_deg[row, order[i]]),
            half_power_low_rpm=n1, half_power_high_rpm=n2, amplification_factor=af,
            phase_change_deg=change))
    return out


def _contiguous(amp: np.ndarray, i: int, level: float, step: int) -> int:
    """Return the last index from ``i`` in direction ``step`` with ``amp >= level``."""
    j = i
    while 0 <= j + step < amp.size and amp[j + step] >= level:
        j += step
    return j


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


@dataclasses.dataclass(frozen=True)
class ResonanceCrossing:
    """An order meeting a natural frequency during the run: one point of the measured Campbell.

    Attributes
    ----------
    channel : str
    order : int
        Integer order whose amplitude peaks.
    speed_rpm : float
        Speed of the peak (rpm).
    frequency_hz : float
        ``order * speed_rpm / 60`` (Hz): the natural frequency met there.
    amplitude_m : float
        Peak amplitude of the order, 0-peak (m).
    snr_db : float
        Peak over the local noise floor of its spectrum (dB).
    """

    channel: str
    order: int
    speed_rpm: float
    frequency_hz: float
    amplitude_m: float
    snr_db: float

    def to_dict(self) -> dict[str, Any]:
        """Return the crossing as a JSON-ready dict."""
        return dataclasses.asdict(self)


def measured_campbell(cascade: OrderCascade, *, orders: Sequence[int] | None = None,
                      min_snr_db: float = 20.0, min_prominence: float = 0.5
                      ) -> list[ResonanceCrossing]:
    """Return the resonance crossings found in a run-up or coast-down cascade, by speed.

    For every integer order (all in the cascade but 0, or ``orders``) and every channel, the
    order's amplitude along the run (ordered by speed) is searched for peaks
    (scipy.signal.find_peaks) that stand out by ``min_prominence`` of their height and lie
    ``min_snr_db`` above the noise floor of their spectrum (the median of the bins between
    integer orders within 2 orders, :func:`~bladerotor_ros.analysis.spectral.noise_floor_bins`).
    The peak's speed is refined by a parabola through it and its two neighbours.

    Returns
    -------
    list of ResonanceCrossing
    """
    if not (0.0 < min_prominence < 1.0):
        raise ValueError(f'min_prominence={min_prominence!r}: allowed 0 < value < 1')
    n_spec = cascade.speed_rpm.size
    if n_spec < 3:
        return []
    top = int(math.floor(cascade.orders[-1]))
    wanted = list(range(1, top + 1)) if orders is None else [int(o) for o in orders]
    for o in wanted:
        if not 1 <= o <= top:
            raise ValueError(f'orders: {o!r}: allowed integers in [1, {top}]')
    rank = np.argsort(cascade.speed_rpm, kind='stable')
    speed = cascade.speed_rpm[rank]
    floor_idx = noise_floor_bins(cascade.revolutions, cascade.orders.size, wanted)
    out = []
    for ch in cascade.channels:
        spectra = cascade.amplitude_m[cascade.index(ch)][rank]        # (n_spec, n_bins)
        for k, o in enumerate(wanted):
            track = spectra[:, cascade.bin_of(o)]
            floor = np.median(spectra[:, floor_idx[k]], axis=1)
            peaks, props = find_peaks(track, prominence=0.0)
            for i, prom in zip(peaks, props['prominences']):
                snr = 20.0 * math.log10(max(track[i], 1e-300) / max(floor[i], 1e-300))
                if prom < min_prominence * track[i] or snr < min_snr_db:
                    continue
                rpm = float(speed[i])
                y0, y1, y2 = track[i - 1], track[i], track[i + 1]
                s0, s1, s2 = speed[i - 1], speed[i], speed[i + 1]
                if s0 < s1 < s2:
                    c2, c1, _ = np.polyfit([s0, s1, s2], [y0, y1, y2], 2)
                    if c2 < 0 and s0 <= -c1 / (2 * c2) <= s2:
                        rpm = float(-c1 / (2 * c2))
                out.append(ResonanceCrossing(ch, o, rpm, o * rpm / 60.0, float(y1), snr))
    out.sort(key=lambda c: (c.speed_rpm, c.order, c.channel))
    return out


@dataclasses.dataclass(frozen=True)
class CampbellMatch:
    """A measured crossing and the model's crossing of the same order nearest to it.

    Attributes
    ----------
    measured : ResonanceCrossing
    mode : str or None
        The model's mode label; None if the model has no crossing of this order within the
        tolerance (a resonance the model's Campbell diagram does not list).
    model_speed_rpm : float
        The model's crossing speed (rpm; NaN when unmatched).
    speed_error_ratio : float
        ``measured / model - 1`` (NaN when unmatched).
    """

    measured: ResonanceCrossing
    mode: str | None
    model_speed_rpm: float
    speed_error_ratio: float


def compare_campbell(measured: Sequence[ResonanceCrossing],
                     model_crossings: Sequence[Mapping[str, Any]], *,
                     max_error_ratio: float = 0.1) -> list[CampbellMatch]:
    """Pair each measured crossing with the model's nearest crossing of the same order.

    Parameters
    ----------
    measured : sequence of ResonanceCrossing
    model_crossings : sequence of mapping
        ``CampbellResult.crossings`` of :func:`bladerotor_ros.model.modal.campbell` (keys
        ``mode``, ``order``, ``rpm``; ``bladerotor campbell``'s table).
    max_error_ratio : float
        A model crossing further than this fraction of its speed is no match.

    Returns
    -------
    list of CampbellMatch
        One per measured crossing, in order; ``mode`` None where nothing matched.
    """
    if not (max_error_ratio > 0 and math.isfinite(max_error_ratio)):
        raise ValueError(f'max_error_ratio={max_error_ratio!r}: allowed a finite number > 0')
    by_order: dict[int, list[Mapping[str, Any]]] = {}
    for c in model_crossings:
        by_order.setdefault(int(c['order']), []).append(c)
    out = []
    for m in measured:
        candidates = [c for c in by_order.get(m.order, ())
                      if abs(m.speed_rpm / float(c['rpm']) - 1.0) <= max_error_ratio]
        if not candidates:
            out.append(CampbellMatch(m, None, math.nan, math.nan))
            continue
        best = min(candidates, key=lambda c: abs(float(c['rpm']) - m.speed_rpm))
        rpm = float(best['rpm'])
        out.append(CampbellMatch(m, str(best['mode']), rpm, m.speed_rpm / rpm - 1.0))
    return out
