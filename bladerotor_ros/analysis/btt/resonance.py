# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""BTT resonance crossings: the single-degree-of-freedom fit and the search of a sweep.

Step 3 of :mod:`bladerotor_ros.analysis.btt` through a speed sweep: :func:`fit_resonance`
fits one blade's crossing (natural frequency, damping, amplitude, phase, resonance speed,
engine order, with clustered standard errors), :func:`find_resonances` finds and fits every
blade's crossings.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Iterable
import warnings

import numpy as np
from scipy.ndimage import median_filter
from scipy.optimize import least_squares
from scipy.signal import find_peaks, peak_widths

from .deflections import _fail, engine_orders_arg, TipDeflections, TWO_PI

__all__ = ['CLUSTER_REVOLUTIONS', 'find_resonances', 'fit_resonance', 'MAX_DAMPING_RATIO',
           'MIN_BAND_REVOLUTIONS', 'PEAK_FLOOR_SIGMAS', 'RECENTRE_HALF_WIDTHS', 'ResonanceFit']

#: Revolutions per cluster of the resonance fit's robust standard errors: the not-a-knot
#: spline's weight of an OPR decays by ~3.7 per node, so errors further apart are independent.
CLUSTER_REVOLUTIONS = 4
#: A fitted crossing with more damping than this is taken for no resonance (find_resonances).
MAX_DAMPING_RATIO = 0.3
#: find_resonances refits a crossing closer than half this many half-power half-widths
#: (zeta Omega_r) to an end of its stretch on +- this many around it.
RECENTRE_HALF_WIDTHS = 6.0
#: find_resonances' default prominence floor, in units of the deflection noise.
PEAK_FLOOR_SIGMAS = 3.0
#: A crossing's half-power band must hold this many revolutions of the sweep.
MIN_BAND_REVOLUTIONS = 3
#: A crossing must be passed: the sweep holds MIN_BAND_REVOLUTIONS revolutions below and above
#: the resonance by at least this fraction of its speed (and 1.5 half-power half-widths).
#: 0.5 % is 15 rpm at 3000 rpm, 10 times the drive's 1.5 rpm rms wander.  Without it, the
#: steady end of a set-point step 3000 -> 2900 rpm at 100 rpm/s was fitted as an EO 7
#: crossing at 3001 rpm, 12 % below the true crossing's frequency (~3430 rpm), and named a
#: healthy blade (bench_transients.py, 25 Dec).
CROSSING_EDGE_FRACTION = 0.005


@dataclasses.dataclass(frozen=True)
class ResonanceFit:
    """One blade's resonance crossing: the SDOF fit of its deflections through it.

    Model of the deflection at probe ``p``, shaft speed ``Omega`` and shaft angle ``theta``::

        s = c_p + d_p x + e x^2 + Re(A wn0^2 / (wn^2 - w^2 + 2 i zeta wn w) e^{i EO theta})

    with ``w = EO Omega``, ``x = Omega / Omega_0 - 1`` (the static deflection's speed
    dependence; ``c_p`` also takes each probe's installation error) and ``wn0`` the initial
    guess (scaling only).

    Attributes
    ----------
    blade, engine_order : int
    natural_frequency_hz, natural_frequency_se_hz : float
        ``wn / 2 pi`` and its standard error (least-squares sandwich covariance clustered
        by :data:`CLUSTER_REVOLUTIONS` revolutions, from the residuals).
    damping_ratio, damping_ratio_se : float
    resonance_speed_rad_s, resonance_speed_rpm : float
        ``wn / EO``.
    amplitude_m, phase_rad : float
        The response at ``w = wn``: ``|A wn0^2 / (2 i zeta wn^2)|`` and its phase to
        ``e^{i EO theta}`` (the deflection is ``amplitude cos(EO theta + phase)``).
    static_deflection_m : float
        Mean over the probes of ``c_p`` (at ``Omega_0``, the crossing's speed).
    residual_rms_m : float
    arrivals : int
        Deflections used.
    speed_range_rad_s : tuple of float
        The fitted stretch of speed.
    engine_order_cost_ratio : float
        The best fit's residual sum of squares over the next-best engine order's (1 if only
        one was tried); well below 1: the order is clear.  Every candidate order is
        screened on a coarse (wn, zeta) grid; the two best are refined.
    """

    blade: int
    engine_order: int
    natural_frequency_hz: float
    natural_frequency_se_hz: float
    damping_ratio: float
    damping_ratio_se: float
    resonance_speed_rad_s: float
    resonance_speed_rpm: float
    amplitude_m: float
    phase_rad: float
    static_deflection_m: float
    residual_rms_m: float
    arrivals: int
    speed_range_rad_s: tuple[float, float]
    engine_order_cost_ratio: float


class _Sdof:
    """Variable projection: for given (wn, zeta) the rest of the model is linear."""

    def __init__(self, fixed, basis, s, omega, theta, eo, wn0):
        self.s, self.omega, self.eo, self.wn0 = s, omega, eo, wn0
        self.phasor = np.exp(1j * eo * theta)
        self.fixed, self.basis = fixed, basis
        self.s_perp = s - basis @ (basis.T @ s)

    @staticmethod
    def fixed_part(omega, probe, omega0):
        """Return the speed-dependent static columns and an orthonormal basis of them."""
        x = omega / omega0 - 1.0
        present = np.unique(probe)
        onehot = (probe[:, None] == present[None, :]).astype(float)
        fixed = np.hstack([onehot, onehot * x[:, None], (x * x)[:, None]])
        u, sv, _ = np.linalg.svd(fixed, full_matrices=False)
        return fixed, u[:, sv > sv[0] * 1e-10]

    def response(self, wn, zeta):
        w = self.eo * self.omega
        return self.wn0 ** 2 / (wn ** 2 - w ** 2 + 2j * zeta * wn * w) * self.phasor

    def design(self, wn, zeta):
        g = self.response(wn, zeta)
        return np.hstack([self.fixed, g.real[:, None], -g.imag[:, None]])

    def linear(self, wn, zeta):
        design = self.design(wn, zeta)
        coef, *_ = np.linalg.lstsq(design, self.s, rcond=None)
        return coef, self.s - design @ coef

    def projected(self, p):
        g = self.response(p[0] * self.wn0, p[1])
        cols = np.stack([g.real, -g.imag], axis=1)
        cols -= self.basis @ (self.basis.T @ cols)
        normal = cols.T @ cols
        rhs = cols.T @ self.s_perp
        try:
            coef = np.linalg.solve(normal, rhs)
        except np.linalg.LinAlgError:
            coef = np.linalg.lstsq(cols, self.s_perp, rcond=None)[0]
        return self.s_perp - cols @ coef

    def full(self, p):
        wn, zeta = p[0] * self.wn0, p[1]
        return self.design(wn, zeta) @ p[2:] - self.s

    def full_jacobian(self, p):
        """Return the analytic Jacobian of :meth:`full`."""
        wn, zeta = p[0] * self.wn0, p[1]
        w = self.eo * self.omega
        d = wn ** 2 - w ** 2 + 2j * zeta * wn * w
        g = self.wn0 ** 2 / d * self.phasor
        a = p[-2] + 1j * p[-1]
        d_ratio = -g * (2 * wn + 2j * zeta * w) / d * self.wn0
        d_zeta = -g * (2j * wn * w) / d
        return np.hstack([(a * d_ratio).real[:, None], (a * d_zeta).real[:, None],
                          self.fixed, g.real[:, None], -g.imag[:, None]])


def _grid_search(model: _Sdof, zeta_guess: float) -> tuple[float, float, float]:
    """Return ``(cost, wn / wn0, zeta)`` of the best point of a coarse grid (+-4 zeta)."""
    best = (math.inf, 1.0, zeta_guess)
    span = max(4.0 * zeta_guess, 0.003)
    for ratio in 1.0 + np.linspace(-span, span, 13):
        for zeta in zeta_guess * np.array([0.6, 1.5]):
            r = model.projected((ratio, zeta))
            cost = float(r @ r)
            if cost < best[0]:
                best = (cost, ratio, zeta)
    return best


def _refine(model: _Sdof, ratio: float, zeta: float):
    """Gauss-Newton on (wn, zeta) of the projected problem (variable projection).

    Returns the full parameter vector ``[wn / wn0, zeta, linear...]``, its residual and the
    full problem's Jacobian there (the projected problem's minimum is the full one's).
    """
    vp = least_squares(model.projected, x0=[ratio, zeta], jac='3-point',
                       bounds=([0.5, 1e-5], [2.0, 0.5]), x_scale=[1e-3, 1e-3],
                       ftol=1e-12, xtol=1e-12, gtol=1e-12)
    coef, _ = model.linear(vp.x[0] * model.wn0, vp.x[1])
    x = np.concatenate([vp.x, coef])
    return x, model.full(x), model.full_jacobian(x)


def fit_resonance(defl: TipDeflections, blade: int, engine_orders: int | Iterable[int],
                  speed_range_rad_s: tuple[float, float], *,
                  initial_damping_ratio: float = 0.01) -> ResonanceFit:
    """Fit the SDOF crossing of one blade in a speed range; choose the best engine order.

    Parameters
    ----------
    defl : TipDeflections
    blade : int
    engine_orders : int or iterable of int
        Candidate engine orders; the one with the smallest residual is reported.
    speed_range_rad_s : (float, float)
        Stretch of shaft speed (rad/s) holding the crossing and a few half-power widths
        (``zeta Omega_r``) on either side.
    initial_damping_ratio : float
        Starting guess of the damping ratio.
    """
    B = defl.config.blade_count
    if int(blade) != blade or not 0 <= blade < B:
        raise _fail('blade', blade, f'0 to {B - 1}')
    eos = engine_orders_arg(engine_orders)
    lo, hi = (float(v) for v in speed_range_rad_s)
    if not 0 < lo < hi:
        raise _fail('speed_range_rad_s', (lo, hi), '0 < low < high rad/s')
    if not 1e-5 <= initial_damping_ratio <= 0.5:
        raise _fail('initial_damping_ratio', initial_damping_ratio, '1e-5 to 0.5')
    s = defl.deflection_m[:, blade]
    omega = defl.speed_rad_s[:, blade]
    ok = np.isfinite(s) & (omega >= lo) & (omega <= hi)
    probe = np.broadcast_to(np.arange(s.shape[1]), s.shape)[ok]
    cluster = np.broadcast_to(np.arange(s.shape[0])[:, None] // CLUSTER_REVOLUTIONS,
                              s.shape)[ok]
    s, omega, theta = s[ok], omega[ok], defl.aoa_rad[:, blade][ok]
    n_par = 2 * np.unique(probe).size + 5
    if s.size < 3 * n_par:
        raise _fail('speed_range_rad_s', (lo, hi),
                    f'a stretch with at least {3 * n_par} deflections of blade {blade}')
    omega_peak = _peak_speed(s, omega, probe)
    fixed, basis = _Sdof.fixed_part(omega, probe, 0.5 * (lo + hi))
    # every candidate order on the coarse grid; the best two refined
    screened = []
    for eo in eos:
        model = _Sdof(fixed, basis, s, omega, theta, eo, eo * omega_peak)
        screened.append((_grid_search(model, initial_damping_ratio), model))
    screened.sort(key=lambda c: c[0][0])
    results = []
    for (_, ratio, zeta), model in screened[:2]:
        x, residual, jac = _refine(model, ratio, zeta)
        results.append((float(residual @ residual), model.eo, model, (x, residual, jac)))
    results.sort(key=lambda r: r[0])
    cost, eo, model, (x, residual, jac) = results[0]
    ratio = cost / results[1][0] if len(results) > 1 and results[1][0] > 0 else \
        (0.0 if len(results) > 1 else 1.0)
    se = _clustered_standard_errors(jac, residual, cluster)
    wn, zeta = x[0] * model.wn0, x[1]
    a = x[-2] + 1j * x[-1]
    peak = a * model.wn0 ** 2 / (2j * zeta * wn ** 2)
    n_probe = np.unique(probe).size
    return ResonanceFit(blade=int(blade), engine_order=eo,
                        natural_frequency_hz=wn / TWO_PI,
                        natural_frequency_se_hz=se[0] * model.wn0 / TWO_PI,
                        damping_ratio=float(zeta), damping_ratio_se=float(se[1]),
                        resonance_speed_rad_s=wn / eo, resonance_speed_rpm=wn / eo * 60 / TWO_PI,
                        amplitude_m=float(abs(peak)), phase_rad=float(np.angle(peak)),
                        static_deflection_m=float(np.mean(x[2:2 + n_probe])),
                        residual_rms_m=math.sqrt(cost / s.size), arrivals=int(s.size),
                        speed_range_rad_s=(lo, hi), engine_order_cost_ratio=float(ratio))


def _clustered_standard_errors(jac: np.ndarray, residual: np.ndarray,
                               cluster: np.ndarray) -> np.ndarray:
    """Return the parameters' standard errors, robust to errors correlated within a cluster.

    The sandwich ``(J'J)^-1 (sum_c J_c' r_c r_c' J_c) (J'J)^-1`` with the small-sample factor
    ``C/(C-1) (n-1)/(n-k)`` (``C`` clusters, ``n`` residuals, ``k`` parameters), and never
    below the classical ``s^2 (J'J)^-1``: an OPR timing error moves every arrival of its
    revolution (and, through the spline, of the neighbouring ones) alike, which independent
    residuals would not count.
    """
    n, k = jac.shape
    try:
        bread = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return np.full(k, np.nan)
    classical = np.diag(bread) * float(residual @ residual) / max(n - k, 1)
    _, index = np.unique(cluster, return_inverse=True)
    scores = np.zeros((index.max() + 1, k))
    np.add.at(scores, index, jac * residual[:, None])
    c = scores.shape[0]
    meat = scores.T @ scores
    robust = np.diag(bread @ meat @ bread) * (c / max(c - 1, 1)) * ((n - 1) / max(n - k, 1))
    return np.sqrt(np.clip(np.fmax(robust, classical), 0.0, None))


def _detrended(s: np.ndarray, omega: np.ndarray, probe: np.ndarray) -> np.ndarray:
    """Return ``s`` less each probe's quadratic in speed (the static deflection's trend)."""
    out = np.full(s.shape, np.nan)
    for p in np.unique(probe):
        on = probe == p
        x = omega[on] / np.mean(omega[on]) - 1.0
        span = np.ptp(x) if x.size else 0.0
        cols = [np.ones_like(x)] + ([x, x * x] if span > 1e-6 and x.size > 10 else [])
        design = np.stack(cols, axis=1)
        coef, *_ = np.linalg.lstsq(design, s[on], rcond=None)
        out[on] = s[on] - design @ coef
    return out


def _peak_speed(s, omega, probe) -> float:
    """Return the speed of the largest dynamic deflection (about each probe's trend)."""
    dev = np.abs(_detrended(s, omega, probe))
    order = np.argsort(omega)
    smooth = median_filter(dev[order], size=min(9, dev.size), mode='nearest')
    return float(omega[order][np.argmax(smooth)])


def _is_crossing(fit: ResonanceFit, floor: float, speed: np.ndarray) -> bool:
    """Return whether a fit is a resolved resonance crossing inside its stretch.

    Dropped: an overdamped fit of a shoulder (``zeta >`` :data:`MAX_DAMPING_RATIO`), an
    amplitude below the floor, a resonance closer than 1.5 half-power half-widths
    (``zeta Omega_r``) to an end of the stretch (at constant speed any order "resonates"
    there), one the sweep does not pass (fewer than :data:`MIN_BAND_REVOLUTIONS`
    revolutions below or above it by :data:`CROSSING_EDGE_FRACTION` of its speed), and one
    whose half-power band ``2 zeta Omega_r`` spans fewer than :data:`MIN_BAND_REVOLUTIONS`
    revolutions of the sweep (too sharp for the data).
    """
    lo, hi = fit.speed_range_rad_s
    w_r, half = fit.resonance_speed_rad_s, fit.damping_ratio * fit.resonance_speed_rad_s
    if not (fit.damping_ratio < MAX_DAMPING_RATIO and fit.amplitude_m > floor
            and lo + 1.5 * half <= w_r <= hi - 1.5 * half):
        return False
    margin = max(1.5 * half, CROSSING_EDGE_FRACTION * w_r)
    if min(np.count_nonzero(speed <= w_r - margin),
           np.count_nonzero(speed >= w_r + margin)) < MIN_BAND_REVOLUTIONS:
        return False    # not passed: at an end of the sweep
    inside = np.abs(speed - w_r) <= half
    return int(np.count_nonzero(inside)) >= MIN_BAND_REVOLUTIONS


def find_resonances(defl: TipDeflections, engine_orders: Iterable[int], *,
                    min_amplitude_m: float | None = None,
                    widths: float = 3.0) -> list[ResonanceFit]:
    """Find every blade's resonance crossings in a speed sweep and fit each (SDOF).

    Per blade and revolution the dynamic deflection is the rms over the probes of the
    deflection about each probe's quadratic trend in speed (the static deflection),
    median-filtered over 5 revolutions.  Its peaks (``scipy.signal.find_peaks``) more
    prominent than ``min_amplitude_m`` are crossings.  The default is
    :data:`PEAK_FLOOR_SIGMAS` times the record's noise ``sigma`` (the robust standard
    deviation of the revolution-to-revolution differences over sqrt 2): without a response
    the indicator is ``sigma`` times a chi over sqrt(P), fluctuating by ``sigma /
    sqrt(2 P)`` (0.35 sigma at 4 probes) before the median filter, so the floor is ~10 of
    its standard deviations.  Each crossing is fitted by
    :func:`fit_resonance` over its half-maximum width times ``widths`` on either side,
    starting from the damping ratio of that width (``|H|`` is half its peak at ``w = wn (1
    +- sqrt(3) zeta)``); a fit closer than 3 half-power half-widths to an end of its stretch
    is refitted on +- :data:`RECENTRE_HALF_WIDTHS` of them around its resonance.  Peaks
    within a stronger one's half-maximum width, fits that are
    no resolved crossing inside their stretch (:func:`_is_crossing`), and fits that land on
    a crossing already found, are dropped.

    Returns
    -------
    list of ResonanceFit
        Sorted by blade, then speed.
    """
    eos = engine_orders_arg(engine_orders)
    speed_rev = defl.revolution_speed_rad_s()
    fits = []
    for b in range(defl.config.blade_count):
        s = defl.deflection_m[:, b]
        ok = np.isfinite(s)
        if np.count_nonzero(np.any(ok, axis=1)) < 20:
            continue
        probe = np.broadcast_to(np.arange(s.shape[1]), s.shape)
        dev = np.full(s.shape, np.nan)
        dev[ok] = _detrended(s[ok], defl.speed_rad_s[:, b][ok], probe[ok])
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', RuntimeWarning)
            dyn = np.sqrt(np.nanmean(dev ** 2, axis=1))
            noise = 1.4826 * np.nanmedian(np.abs(np.diff(s, axis=0))) / math.sqrt(2)
        good = np.isfinite(dyn) & np.isfinite(speed_rev)
        dyn = median_filter(dyn[good], size=5, mode='nearest')
        speed = speed_rev[good]
        floor = min_amplitude_m if min_amplitude_m is not None else PEAK_FLOOR_SIGMAS * noise
        peaks, _ = find_peaks(dyn, prominence=floor)
        if peaks.size == 0:
            continue
        half = peak_widths(dyn, peaks, rel_height=0.5)
        taken: list[tuple[float, float]] = []
        blade_fits: list[ResonanceFit] = []
        for k in np.argsort(-dyn[peaks]):
            i = peaks[k]
            if any(a <= i <= b for a, b in taken):
                continue        # a shoulder of a stronger peak
            taken.append((half[2][k], half[3][k]))
            lo_i = max(int(i - widths * (i - half[2][k])), 0)
            hi_i = min(int(math.ceil(i + widths * (half[3][k] - i))), speed.size - 1)
            rng = (float(np.min(speed[lo_i:hi_i + 1])), float(np.max(speed[lo_i:hi_i + 1])))
            width = abs(np.interp(half[3][k], np.arange(speed.size), speed)
                        - np.interp(half[2][k], np.arange(speed.size), speed))
            zeta0 = float(np.clip(width / (2 * math.sqrt(3) * speed[i]), 1e-4, 0.3))
            try:
                fit = fit_resonance(defl, b, eos, rng, initial_damping_ratio=zeta0)
                # the indicator's peak need not sit on the resonance: a fit near an end of
                # its stretch is refitted once on a stretch centred on it
                w_r, half_w = fit.resonance_speed_rad_s, fit.damping_ratio * \
                    fit.resonance_speed_rad_s
                if (fit.damping_ratio < MAX_DAMPING_RATIO and min(w_r - rng[0], rng[1] - w_r)
                        < RECENTRE_HALF_WIDTHS / 2 * half_w):
                    centred = (max(w_r - RECENTRE_HALF_WIDTHS * half_w, float(speed.min())),
                               min(w_r + RECENTRE_HALF_WIDTHS * half_w, float(speed.max())))
                    if centred[1] > centred[0]:
                        fit = fit_resonance(defl, b, eos, centred,
                                            initial_damping_ratio=fit.damping_ratio)
            except ValueError:
                continue
            if not _is_crossing(fit, floor, speed):
                continue
            # the same crossing found twice (another peak of its probe pattern): keep one
            if not any(f.engine_order == fit.engine_order and abs(
                    f.resonance_speed_rad_s - fit.resonance_speed_rad_s)
                    < 2 * f.damping_ratio * f.resonance_speed_rad_s for f in blade_fits):
                blade_fits.append(fit)
        fits += blade_fits
    return sorted(fits, key=lambda f: (f.blade, f.resonance_speed_rad_s))
