# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""BTT deflections: configuration, shaft angle, per-revolution tip deflections, stream, noise.

Steps 1 and 2 of :mod:`bladerotor_ros.analysis.btt` (the package's docstring has the whole
method): the shaft angle from the OPR times (:class:`ShaftAngle`), each pulse's blade and
revolution and its tip deflection (:func:`tip_deflections`, :class:`BttStream` in blocks),
and the deflection's rms error predicted from the timing noise model
(:func:`predicted_deflection_noise_m`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Sequence
import warnings

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.interpolate import CubicSpline
from scipy.ndimage import median_filter

from bladerotor_ros.model.parameters import ConfigError

__all__ = ['BttConfig', 'BttStream', 'concatenate', 'DEFAULT_PROBE_ANGLES_RAD', 'GATE_FLOOR_M',
           'GATE_SIGMAS', 'MAX_PROBES', 'opr_spline_noise_gain', 'predicted_deflection_noise_m',
           'REFERENCE_HALF_WINDOW', 'SCATTER_HALF_WINDOW', 'ShaftAngle', 'STREAM_LEAD_REVOLUTIONS',
           'tip_deflections', 'TipDeflections', 'TWO_PI']

TWO_PI = 2.0 * math.pi
#: The default casing probes (rad from the OPR in the direction of rotation), non-uniform so
#: that every engine order 1-12 is separable from the others and from the static part
#: (:func:`engine_order_condition` below 10 for each).
DEFAULT_PROBE_ANGLES_RAD = (0.3491, 0.6458, 1.4137, 2.3213)
#: Most probes.
MAX_PROBES = 16
#: Smallest acceptance gate (m) of a pulse around its blade's running median: larger than any
#: change of a tip's deflection at one probe between neighbouring revolutions at the rig's
#: levels (a synchronous response of 1 mm changes by < 0.1 mm per revolution through a
#: crossing at zeta = 0.02 and 50 rpm/s), 0.4 % of the blade pitch at R = 0.18 m and 5
#: blades, so a spurious pulse (uniform in angle) falls into an empty slot's gate with
#: probability 2 gate / (pitch R) = 0.4 %.
GATE_FLOOR_M = 0.5e-3
#: The gate is also at least this many robust standard deviations (1.4826 MAD) of the local
#: scatter of the blade's deflection at the probe about its running median.
GATE_SIGMAS = 8.0
#: Half-widths (revolutions) of the running median (the reference) and of the scatter window.
REFERENCE_HALF_WINDOW = 4
SCATTER_HALF_WINDOW = 16
#: OPR pulses that must follow a revolution's closing OPR before BttStream returns it.
STREAM_LEAD_REVOLUTIONS = 2


def _fail(name: str, value, allowed: str) -> ConfigError:
    """Return the one-line error (a ValueError) naming the parameter, value and range."""
    return ConfigError(f'{name}={value!r} is out of range: allowed {allowed}')


def engine_orders_arg(engine_orders, *, required: bool = True) -> tuple[int, ...]:
    """Return ``engine_orders`` (an int or an iterable of ints) as a tuple of ints >= 1.

    Raises :class:`ConfigError` naming the value unless every item is a whole number >= 1,
    and when it is empty while ``required``.
    """
    items = np.atleast_1d(np.asarray(engine_orders, dtype=object)).tolist()
    try:
        orders = tuple(int(e) for e in items)
        whole = all(float(e) == o for e, o in zip(items, orders))
    except (TypeError, ValueError):
        whole = False
    if not whole or (required and not orders) or (orders and min(orders) < 1):
        raise _fail('engine_orders', engine_orders,
                    'one or more integers >= 1' if required else 'integers >= 1')
    return orders


@dataclasses.dataclass(frozen=True)
class BttConfig:
    """The BTT system's layout: what the analysis needs besides the stream.

    Attributes
    ----------
    probe_angles_rad : tuple of float
        Probe angles ``psi_p`` (rad, 0 <= psi < 2 pi), from the OPR in the direction of
        rotation, like the shaft angle; 1 to 16 distinct probes.
    tip_radius_m : float
        Blade tip radius ``R`` (m).
    blade_count : int
        Blades ``B``; blade ``b`` sits at ``alpha_b = 2 pi b / B``.
    """

    probe_angles_rad: tuple[float, ...] = DEFAULT_PROBE_ANGLES_RAD
    tip_radius_m: float = 0.18
    blade_count: int = 5

    def __post_init__(self):
        angles = tuple(float(a) for a in np.atleast_1d(self.probe_angles_rad))
        object.__setattr__(self, 'probe_angles_rad', angles)
        if not 1 <= len(angles) <= MAX_PROBES or not all(
                math.isfinite(a) and 0.0 <= a < TWO_PI for a in angles) \
                or len(set(angles)) != len(angles):
            raise _fail('probe_angles_rad', angles,
                        f'1 to {MAX_PROBES} distinct angles in [0, 2 pi) rad')
        if not (math.isfinite(self.tip_radius_m) and 1e-3 <= self.tip_radius_m <= 10.0):
            raise _fail('tip_radius_m', self.tip_radius_m, '1e-3 to 10 m')
        if int(self.blade_count) != self.blade_count or not 1 <= self.blade_count <= 1024:
            raise _fail('blade_count', self.blade_count, '1 to 1024')

    @property
    def probe_count(self) -> int:
        """Return the number of probes ``P``."""
        return len(self.probe_angles_rad)

    @property
    def pitch_rad(self) -> float:
        """Return the blade pitch ``2 pi / B`` (rad)."""
        return TWO_PI / self.blade_count


class ShaftAngle:
    """The shaft angle ``theta(t)`` (rad) and speed (rad/s) from the OPR times.

    OPR ``k`` (counted from the first kept pulse) is ``theta = 2 pi k``.  Pulse cleaning: the
    interval to the next pulse is compared with the running median interval ``T`` of its
    neighbours (9 intervals); a pulse whose two intervals are both shorter than ``0.75 T``
    and add up to ``T`` within 25 % is spurious and removed; an interval of ``m T`` (``m``
    rounded, >= 2) counts ``m`` revolutions (``m - 1`` missed pulses).  The median is
    centred with the edge intervals repeated, so over a monotone run of intervals (a run-up,
    even from rest, where the first interval is 2.4 times the second) it is the middle one
    and follows the trend.  A stop (the shaft at rest between two pulses) would be read as
    missed pulses: analyse the turning stretches separately.

    Parameters
    ----------
    opr_times_s : array_like
        OPR times (s), increasing; at least 4.
    method : {'cubic', 'linear'}
        ``'cubic'``: not-a-knot cubic spline of ``theta`` through the OPR times (exact for
        ``theta`` cubic in time); ``'linear'``: constant speed within each revolution (the
        usual simplification, kept for comparison).
    """

    def __init__(self, opr_times_s, method: str = 'cubic'):
        t = np.asarray(opr_times_s, dtype=float).ravel()
        if t.size < 4:
            raise _fail('opr_times_s', f'{t.size} pulses', 'at least 4 pulses')
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise _fail('opr_times_s', 'not increasing', 'finite, strictly increasing times')
        if method not in ('cubic', 'linear'):
            raise _fail('shaft_angle_method', method, "'cubic' or 'linear'")
        t = self._drop_spurious(t)
        dt = np.diff(t)
        local = median_filter(dt, size=9, mode='nearest')
        counts = np.maximum(np.rint(dt / local), 1.0)
        self.revolution = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self.times_s = t
        self.method = method
        self.missed_pulses = int(np.sum(counts - 1))
        angle = TWO_PI * self.revolution
        if method == 'cubic':
            self._spline = CubicSpline(t, angle)
            self._speed = self._spline.derivative()
        else:
            self._spline = None
            self._rate = np.diff(angle) / dt

    def _drop_spurious(self, t: np.ndarray) -> np.ndarray:
        self.spurious_pulses = 0
        for _ in range(t.size):
            dt = np.diff(t)
            if dt.size < 3:
                break
            local = median_filter(dt, size=9, mode='nearest')
            a, b, ref = dt[:-1], dt[1:], local[1:]
            bad = np.flatnonzero((a < 0.75 * ref) & (b < 0.75 * ref)
                                 & (np.abs(a + b - ref) < 0.25 * ref))
            if bad.size == 0:
                break
            t = np.delete(t, bad[0] + 1)
            self.spurious_pulses += 1
        return t

    def covers(self, t) -> np.ndarray:
        """Return where ``t`` lies between the first and the last OPR."""
        t = np.asarray(t, dtype=float)
        return (t >= self.times_s[0]) & (t <= self.times_s[-1])

    def angle_rad(self, t) -> np.ndarray:
        """Return ``theta(t)`` (rad, 0 at the first OPR), for ``t`` inside the OPR span."""
        t = np.asarray(t, dtype=float)
        if self._spline is not None:
            return self._spline(t)
        return np.interp(t, self.times_s, TWO_PI * self.revolution)

    def speed_rad_s(self, t) -> np.ndarray:
        """Return the shaft speed ``theta'(t)`` (rad/s)."""
        t = np.asarray(t, dtype=float)
        if self._spline is not None:
            return self._speed(t)
        i = np.clip(np.searchsorted(self.times_s, t, side='right') - 1, 0, self._rate.size - 1)
        return self._rate[i]


@dataclasses.dataclass(frozen=True)
class TipDeflections:
    """Per revolution, blade and probe: arrival, angle of arrival and tip deflection.

    Arrays are ``(revolutions, blades, probes)``, NaN where no pulse was accepted.

    Attributes
    ----------
    config : BttConfig
    revolution : numpy.ndarray
        ``(N,)`` revolution numbers (0 = the one starting at the first OPR): in revolution
        ``n`` every blade passes every probe at ``2 pi n <= theta < 2 pi (n + 1)``.
    time_s : numpy.ndarray
        Arrival times (s).
    aoa_rad : numpy.ndarray
        Angle of arrival: the shaft angle at the arrival within its revolution,
        ``theta(t) - 2 pi n`` (rad); undeflected it is ``(psi_p - alpha_b) mod 2 pi``.
    deflection_m : numpy.ndarray
        Tangential tip deflection ``s`` (m), positive in the direction of rotation (early).
    speed_rad_s : numpy.ndarray
        Shaft speed at the arrival (rad/s).
    arrivals_accepted, arrivals_rejected, arrivals_outside : int
        Pulses placed, rejected as spurious (gate or a better pulse in the slot), and
        outside the OPR span (no shaft angle).
    rejected_per_revolution : numpy.ndarray
        ``(N,)`` rejected pulses by the revolution they fell in (those beyond the first or
        last row are counted in that row).
    opr_missed, opr_spurious : int
        OPR pulses found missing and removed as spurious.
    """

    config: BttConfig
    revolution: np.ndarray
    time_s: np.ndarray
    aoa_rad: np.ndarray
    deflection_m: np.ndarray
    speed_rad_s: np.ndarray
    arrivals_accepted: int
    arrivals_rejected: int
    arrivals_outside: int
    opr_missed: int
    opr_spurious: int
    rejected_per_revolution: np.ndarray

    def revolution_speed_rad_s(self) -> np.ndarray:
        """Return the mean over blades and probes of the speed at arrival, per revolution."""
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', RuntimeWarning)
            return np.nanmean(self.speed_rad_s, axis=(1, 2))


def _nan_running(values: np.ndarray, half: int, func) -> np.ndarray:
    """Apply ``func`` (nan-aware, axis -1) over a running window of axis 0."""
    pad = np.full((half,) + values.shape[1:], np.nan)
    padded = np.concatenate([pad, values, pad], axis=0)
    windows = sliding_window_view(padded, 2 * half + 1, axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        return func(windows, axis=-1)


def tip_deflections(arrival_times_s, arrival_probes, opr_times_s, config: BttConfig, *,
                    shaft_angle_method: str = 'cubic',
                    gate_floor_m: float = GATE_FLOOR_M) -> TipDeflections:
    """Identify each pulse's blade and revolution; return every tip deflection.

    Parameters
    ----------
    arrival_times_s : array_like
        Arrival times (s), sorted.
    arrival_probes : array_like of int
        Probe of each arrival, 0 .. P-1.
    opr_times_s : array_like
        BTT OPR times (s), the shaft angle passing 0.
    config : BttConfig
    shaft_angle_method : {'cubic', 'linear'}
        See :class:`ShaftAngle`.
    gate_floor_m : float
        Smallest acceptance gate (m) about the blade's running median (:data:`GATE_FLOOR_M`).

    Returns
    -------
    TipDeflections
    """
    t = np.asarray(arrival_times_s, dtype=float).ravel()
    probe = np.asarray(arrival_probes).ravel()
    P, B, R = config.probe_count, config.blade_count, config.tip_radius_m
    if probe.shape != t.shape:
        raise _fail('arrival_probes', f'{probe.size} values',
                    f'one per arrival time ({t.size})')
    if probe.size and (not np.issubdtype(probe.dtype, np.integer)
                       or probe.min() < 0 or probe.max() >= P):
        raise _fail('arrival_probes', f'{probe.min()}..{probe.max()}', f'0 to {P - 1}')
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise _fail('arrival_times_s', 'not sorted', 'finite times sorted increasing')
    if not (math.isfinite(gate_floor_m) and 0.0 < gate_floor_m < 1.0):
        raise _fail('gate_floor_m', gate_floor_m, '0 to 1 m')
    shaft = ShaftAngle(opr_times_s, shaft_angle_method)
    inside = shaft.covers(t)
    outside = int(np.count_nonzero(~inside))
    t, probe = t[inside], probe[inside].astype(np.int64)
    theta = shaft.angle_rad(t)
    psi = np.asarray(config.probe_angles_rad)[probe]
    pitch = config.pitch_rad
    x = np.mod(psi - theta, TWO_PI)
    blade = np.rint(x / pitch).astype(np.int64) % B
    remainder = np.mod(x - blade * pitch + math.pi, TWO_PI) - math.pi   # = s / R
    s = R * remainder
    nominal = np.mod(psi - blade * pitch, TWO_PI)
    rev = np.rint((theta - nominal) / TWO_PI).astype(np.int64)
    keep = _select(rev, blade, probe, s, B, P, gate_floor_m)
    rejected = int(t.size - np.count_nonzero(keep))
    rejected_rev = rev[~keep]
    rev, blade, probe, s, t, theta = (a[keep] for a in (rev, blade, probe, s, t, theta))
    first = int(rev.min()) if rev.size else 0
    rows = (int(rev.max()) - first + 1) if rev.size else 0
    shape = (rows, B, P)
    grids = {name: np.full(shape, np.nan) for name in ('time', 'aoa', 's', 'w')}
    index = (rev - first, blade, probe)
    grids['time'][index] = t
    grids['aoa'][index] = theta - TWO_PI * rev
    grids['s'][index] = s
    grids['w'][index] = shaft.speed_rad_s(t)
    per_rev = np.bincount(np.clip(rejected_rev - first, 0, max(rows - 1, 0)),
                          minlength=rows)[:rows] if rows else np.zeros(0, dtype=np.int64)
    return TipDeflections(config=config, revolution=np.arange(first, first + rows),
                          time_s=grids['time'], aoa_rad=grids['aoa'], deflection_m=grids['s'],
                          speed_rad_s=grids['w'], arrivals_accepted=int(t.size),
                          arrivals_rejected=rejected, arrivals_outside=outside,
                          opr_missed=shaft.missed_pulses, opr_spurious=shaft.spurious_pulses,
                          rejected_per_revolution=per_rev)


def concatenate(parts: Sequence[TipDeflections]) -> TipDeflections:
    """Join results of consecutive stretches (e.g. :class:`BttStream`'s) into one.

    The parts must have the same configuration and increasing revolutions; missing
    revolutions between them become NaN rows.
    """
    parts = [p for p in parts if p.revolution.size]
    if not parts:
        raise _fail('parts', 0, 'at least one TipDeflections with revolutions')
    config = parts[0].config
    if any(p.config is not config and p.config != config for p in parts):
        raise _fail('parts', 'different configurations', 'one BttConfig')
    # checked and joined with one operation per field, not per part: a speed sweep joins
    # thousands of one-revolution parts (2700 in 5 ms instead of 40 ms)
    revolutions = np.concatenate([p.revolution for p in parts])
    back = np.flatnonzero(np.diff(revolutions) <= 0)
    if back.size:
        raise _fail('parts', f'revolution {revolutions[back[0] + 1]} after '
                    f'{revolutions[back[0]]}', 'increasing revolutions')
    first, last = int(revolutions[0]), int(revolutions[-1])
    rows = last - first + 1
    shape = (rows, config.blade_count, config.probe_count)
    grids = {name: np.full(shape, np.nan)
             for name in ('time_s', 'aoa_rad', 'deflection_m', 'speed_rad_s')}
    per_rev = np.zeros(rows, dtype=np.int64)
    at = revolutions - first
    for name, grid in grids.items():
        grid[at] = np.concatenate([getattr(part, name) for part in parts])
    per_rev[at] = np.concatenate([part.rejected_per_revolution for part in parts])
    return TipDeflections(config=config, revolution=np.arange(first, last + 1), **grids,
                          arrivals_accepted=sum(p.arrivals_accepted for p in parts),
                          arrivals_rejected=sum(p.arrivals_rejected for p in parts),
                          arrivals_outside=sum(p.arrivals_outside for p in parts),
                          opr_missed=sum(p.opr_missed for p in parts),
                          opr_spurious=sum(p.opr_spurious for p in parts),
                          rejected_per_revolution=per_rev)


class BttStream:
    """Tip deflections from a stream in blocks: each revolution once, when it is complete.

    :meth:`push` appends a block of arrivals and OPR times and returns the revolutions
    completed since the last call (:class:`TipDeflections`, revolution numbers counted from
    the stream's first OPR), or ``None``.  A revolution is complete when its closing OPR is
    followed by :data:`STREAM_LEAD_REVOLUTIONS` more, so the shaft-angle spline is not at
    its end there; each call re-analyses the unfinished part with
    ``history_revolutions`` already-emitted revolutions before it (context of the spline
    and of the spurious-pulse gate) and then forgets the rest.

    Parameters
    ----------
    config : BttConfig
    history_revolutions : int
        Revolutions of context kept before the first unfinished one (>= 4).
    **options
        Passed to :func:`tip_deflections` (``shaft_angle_method``, ``gate_floor_m``).
    """

    def __init__(self, config: BttConfig, history_revolutions: int = 16, **options):
        if int(history_revolutions) != history_revolutions or history_revolutions < 4:
            raise _fail('history_revolutions', history_revolutions, 'an integer >= 4')
        self.config = config
        self.history = int(history_revolutions)
        self.options = options
        self._t = np.zeros(0)
        self._p = np.zeros(0, dtype=np.int64)
        self._opr = np.zeros(0)
        self._offset = 0          # stream revolution of the buffer's first OPR
        self._next = 0            # first revolution not yet returned
        self._outside = 0

    def push(self, arrival_times_s, arrival_probes, opr_times_s) -> TipDeflections | None:
        """Append one block; return the revolutions it completes (or ``None``)."""
        t = np.asarray(arrival_times_s, dtype=float).ravel()
        p = np.asarray(arrival_probes).ravel()
        o = np.asarray(opr_times_s, dtype=float).ravel()
        if p.shape != t.shape:
            raise _fail('arrival_probes', f'{p.size} values',
                        f'one per arrival time ({t.size})')
        if t.size and self._t.size and t[0] < self._t[-1]:
            raise _fail('arrival_times_s', 'earlier than the previous block',
                        'blocks in time order')
        if o.size and self._opr.size and o[0] <= self._opr[-1]:
            raise _fail('opr_times_s', 'earlier than the previous block',
                        'blocks in time order')
        if not self._opr.size and o.size:
            before = t < o[0]
            self._outside += int(np.count_nonzero(before))
            t, p = t[~before], p[~before]
        elif not self._opr.size:
            self._outside += t.size
            t, p = t[:0], p[:0]
        self._t = np.concatenate([self._t, t])
        self._p = np.concatenate([self._p, p.astype(np.int64)])
        self._opr = np.concatenate([self._opr, o])
        if self._opr.size < STREAM_LEAD_REVOLUTIONS + 4:
            return None
        shaft = ShaftAngle(self._opr, self.options.get('shaft_angle_method', 'cubic'))
        last = int(shaft.revolution[-1]) - STREAM_LEAD_REVOLUTIONS - 1 + self._offset
        if last < self._next:
            return None
        defl = tip_deflections(self._t, self._p, shaft.times_s, self.config, **self.options)
        rows = (defl.revolution + self._offset >= self._next) & \
            (defl.revolution + self._offset <= last)
        out = _rows_of(defl, rows, self._offset, self._outside)
        self._outside = 0
        self._next = last + 1
        # forget all but the history before the first unfinished revolution
        keep_from = np.searchsorted(shaft.revolution, self._next - self._offset - self.history)
        keep_from = int(np.clip(keep_from, 0, shaft.times_s.size - 1))
        self._offset += int(shaft.revolution[keep_from])
        self._opr = shaft.times_s[keep_from:]
        start = np.searchsorted(self._t, self._opr[0])
        self._t, self._p = self._t[start:], self._p[start:]
        return out


def _rows_of(defl: TipDeflections, rows: np.ndarray, offset: int,
             outside: int) -> TipDeflections:
    """Return the chosen rows of ``defl``, revolutions shifted by ``offset``."""
    part = {name: getattr(defl, name)[rows]
            for name in ('time_s', 'aoa_rad', 'deflection_m', 'speed_rad_s')}
    return TipDeflections(config=defl.config, revolution=defl.revolution[rows] + offset,
                          **part, arrivals_accepted=int(np.count_nonzero(
                              np.isfinite(part['deflection_m']))),
                          arrivals_rejected=int(np.sum(defl.rejected_per_revolution[rows])),
                          arrivals_outside=outside, opr_missed=0, opr_spurious=0,
                          rejected_per_revolution=defl.rejected_per_revolution[rows])


def _select(rev, blade, probe, s, B, P, gate_floor_m) -> np.ndarray:
    """Return which pulses to keep: one per slot, within the gate of the running median."""
    if rev.size == 0:
        return np.zeros(0, dtype=bool)
    first = rev.min()
    rows = int(rev.max() - first + 1)
    slot = ((rev - first) * B + blade) * P + probe
    counts = np.bincount(slot, minlength=rows * B * P)
    single = counts[slot] == 1
    grid = np.full(rows * B * P, np.nan)
    grid[slot[single]] = s[single]
    grid = grid.reshape(rows, B, P)
    reference = _nan_running(grid, REFERENCE_HALF_WINDOW, np.nanmedian)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        overall = np.nanmedian(grid, axis=0)
    reference = np.where(np.isnan(reference), overall[None], reference)
    scatter = 1.4826 * _nan_running(np.abs(grid - reference), SCATTER_HALF_WINDOW,
                                    np.nanmedian)
    gate = np.fmax(gate_floor_m, GATE_SIGMAS * np.nan_to_num(scatter, nan=0.0)).ravel()
    ref = reference.ravel()[slot]
    # no reference at all (the blade never seen alone at this probe): nominal place
    deviation = np.abs(s - np.where(np.isnan(ref), 0.0, ref))
    ok = deviation <= gate[slot]
    # the best pulse per slot: sort by (slot, deviation), keep the first of each slot
    order = np.lexsort((deviation, slot))
    first_of_slot = np.ones(order.size, dtype=bool)
    first_of_slot[1:] = slot[order][1:] != slot[order][:-1]
    keep = np.zeros(rev.size, dtype=bool)
    keep[order[first_of_slot]] = True
    return keep & ok


@functools.lru_cache(maxsize=4)
def opr_spline_noise_gain(method: str = 'cubic') -> float:
    """Return the mean over a revolution of ``sum_k w_k(t)^2`` for the shaft-angle interpolant.

    ``theta(t) = sum_k w_k(t) theta_k`` is linear in the OPR values; an independent timing
    error ``e_k`` of each OPR (rms ``sigma``) is an angle error ``Omega e_k`` at its node,
    so the interpolated angle's error variance is ``(Omega sigma)^2 sum_k w_k(t)^2``.  Its
    average over a revolution far from the record's ends is computed here from the
    interpolant's weights on uniform nodes: 2/3 for linear interpolation
    (``(1-u)^2 + u^2``); the not-a-knot cubic spline's is returned for ``'cubic'``.
    """
    nodes = np.arange(64.0)
    u = 31.0 + (np.arange(400) + 0.5) / 400
    if method == 'linear':
        return float(np.mean((1 - (u - 31)) ** 2 + (u - 31) ** 2))
    weights = CubicSpline(nodes, np.eye(nodes.size))(u)
    return float(np.mean(np.sum(weights ** 2, axis=1)))


def predicted_deflection_noise_m(speed_rad_s: float, tip_radius_m: float,
                                 arrival_noise_s: float, clock_hz: float, *,
                                 opr_jitter_s: float = 0.0, opr_quantised: bool | None = None,
                                 shaft_angle_method: str = 'cubic') -> float:
    """Return the rms error (m) of one tip deflection from the timing noise model.

    ``s_err = R Omega sigma_t`` with ``sigma_t^2 = sigma_a^2 + q^2/12 + g (sigma_o^2 +
    q^2/12)``: arrival noise ``sigma_a``, the clock's quantisation (step ``q = 1/clock``,
    uniform), and the OPR's jitter ``sigma_o`` and quantisation seen through the shaft-angle
    interpolant's noise gain ``g`` (:func:`opr_spline_noise_gain`).  The OPR terms are
    correlated over the blades and probes of a revolution (the mean over one revolution does
    not average them away).

    Parameters
    ----------
    speed_rad_s, tip_radius_m, arrival_noise_s, clock_hz : float
        Shaft speed, tip radius, arrival-time noise (rms), counter clock (0: not quantised).
    opr_jitter_s : float
        OPR timing jitter (rms).
    opr_quantised : bool, optional
        Whether the OPR times are quantised to the same clock: by default when they jitter
        or when the clock is set (``clock_hz > 0``).
    shaft_angle_method : {'cubic', 'linear'}
    """
    q2 = (1.0 / clock_hz) ** 2 / 12.0 if clock_hz > 0 else 0.0
    if opr_quantised is None:
        opr_quantised = clock_hz > 0
    opr = opr_jitter_s ** 2 + (q2 if opr_quantised else 0.0)
    var = arrival_noise_s ** 2 + q2 + opr_spline_noise_gain(shaft_angle_method) * opr
    return float(tip_radius_m * speed_rad_s * math.sqrt(var))
