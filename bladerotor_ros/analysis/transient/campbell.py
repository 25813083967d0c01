# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The measured Campbell (interference) diagram from the cascade, and its match to the model.

Item 4 of :mod:`bladerotor_ros.analysis.transient`: :func:`measured_campbell`,
:func:`compare_campbell` (the model's crossings: ``bladerotor campbell``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.signal import find_peaks

from ..spectral import noise_floor_bins
from .waterfall import OrderCascade

__all__ = ['ResonanceCrossing', 'CampbellMatch', 'measured_campbell', 'compare_campbell']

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
