# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Resonances read from the Bode data: peak, half-power band, amplification factor (API 684).

Item 2 of :mod:`bladerotor_ros.analysis.transient`: :func:`bode_resonances`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from scipy.signal import find_peaks

from .one_x import OneXVectors

__all__ = ['BodeResonance', 'bode_resonances', 'HALF_POWER']

#: Half-power level of a resonance peak (amplitude ratio).
HALF_POWER = 1.0 / math.sqrt(2.0)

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
