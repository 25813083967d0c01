# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""BTT crack detection: each blade against its own healthy baseline.

Step 4 of :mod:`bladerotor_ros.analysis.btt`: the per-blade indicators of one run
(:class:`BladeState`, :func:`blade_state`), a baseline of several healthy runs
(:func:`combine_states`) and the decision (:func:`detect_cracks`, :class:`BttCrackDecision`).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping, Sequence
import warnings

import numpy as np
from scipy.stats import norm

from bladerotor_ros.model.parameters import ConfigError

from ..files import read_json_file, write_json_file
from .deflections import _fail
from .resonance import ResonanceFit
from .response import StaticDeflection

__all__ = ['attributed_blades', 'blade_state', 'BladeState', 'BttCrackDecision', 'combine_states',
           'COMMON_SCREEN_Z', 'detect_cracks', 'frequency_words', 'LINE_MIN_SPREAD',
           'SHARED_MODES_WORDS']

#: Why a natural-frequency drop is attributed to the blades the static deflection names.
SHARED_MODES_WORDS = ('the mistuned disk\'s blades share modes, so a crack moves its '
                      'neighbours\' fitted frequencies too; the static deflection is each '
                      'blade\'s own')


def attributed_blades(static_blades: Sequence[int], frequency_blades: Sequence[int]
                      ) -> tuple[int, ...]:
    """Return the blades a crack is attributed to, from the two indicators' blades.

    The static deflection is each blade's own: the same load deflects a softened blade more,
    and its neighbours within 1 um (:func:`detect_cracks`).  The natural frequency fitted at
    a resonance crossing is that of the disk's modes the blade vibrates in: a mistuned disk's
    blades share them, so a crack moves the neighbours' fitted frequencies too, and the blade
    whose frequency dropped most is not always the cracked one (the rig at depth 0.4 on blade
    0: blade 0's crossing left the sweep, blade 2 dropped most, in 3 of 6 seeds; doc/btt.md,
    "Detection table").  So while the static indicator names blades, they are the ones named,
    and the frequency indicator adds none; without a static name the frequency's blade is.

    Parameters
    ----------
    static_blades, frequency_blades : sequence of int
        The blades each indicator names.

    Returns
    -------
    tuple of int
        Sorted blade indices.
    """
    return tuple(sorted(set(static_blades) if len(static_blades) else set(frequency_blades)))


@dataclasses.dataclass(frozen=True)
class BladeState:
    """Per blade (arrays of ``B``, NaN where unknown): what the crack detector compares.

    Attributes
    ----------
    engine_order : int
        The resonance crossing the frequencies belong to (0: none).
    natural_frequency_hz, natural_frequency_se_hz : numpy.ndarray
        Fitted at that crossing, and the standard error of one measurement.
    damping_ratio, damping_ratio_se : numpy.ndarray
    static_deflection_m, static_deflection_se_m : numpy.ndarray
    static_speed_rad_s : float
        Speed of the static deflection (NaN: none).
    runs : int
        Measurements averaged (a baseline from several healthy runs).
    resonance_speed_rpm : numpy.ndarray
        Shaft speed (rpm) of each blade's crossing (NaN: none), for the words of a decision.
    """

    engine_order: int
    natural_frequency_hz: np.ndarray
    natural_frequency_se_hz: np.ndarray
    damping_ratio: np.ndarray
    static_deflection_m: np.ndarray
    static_deflection_se_m: np.ndarray
    static_speed_rad_s: float
    runs: int = 1
    damping_ratio_se: np.ndarray | None = None
    resonance_speed_rpm: np.ndarray | None = None

    def __post_init__(self):
        for name in self.OPTIONAL:
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(np.shape(self.damping_ratio), np.nan))

    #: The per-blade array fields, in their file order.
    ARRAYS = ('natural_frequency_hz', 'natural_frequency_se_hz', 'damping_ratio',
              'damping_ratio_se', 'static_deflection_m', 'static_deflection_se_m',
              'resonance_speed_rpm')
    #: Array fields a file may lack (older files): NaN.
    OPTIONAL = ('damping_ratio_se', 'resonance_speed_rpm')

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict (NaN as ``None``)."""
        def plain(values):
            return [float(v) if math.isfinite(v) else None for v in np.asarray(values)]
        return {'engine_order': self.engine_order, 'runs': self.runs,
                'static_speed_rad_s': plain([self.static_speed_rad_s])[0],
                **{name: plain(getattr(self, name)) for name in self.ARRAYS}}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = 'btt baseline') -> 'BladeState':
        """Return the state written by :meth:`to_dict` (ConfigError if the layout is wrong)."""
        try:
            arrays = {name: np.array([np.nan if v is None else float(v) for v in data[name]])
                      for name in cls.ARRAYS if name in data or name not in cls.OPTIONAL}
            sizes = {a.size for a in arrays.values()}
            if len(sizes) != 1 or not sizes.pop():
                raise ValueError('the per-blade lists differ in length or are empty')
            speed = data.get('static_speed_rad_s')
            state = cls(engine_order=int(data['engine_order']), runs=int(data.get('runs', 1)),
                        static_speed_rad_s=math.nan if speed is None else float(speed),
                        **arrays)
            if state.runs < 1 or state.engine_order < 0:
                raise ValueError('runs must be >= 1 and engine_order >= 0')
            return state
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f'btt_baseline_file={source!r} is not a BTT baseline: '
                              f'{type(exc).__name__}: {exc}') from None

    def save(self, path: str | Path) -> None:
        """Write the state as JSON, atomically (OutputError if it cannot be written)."""
        write_json_file(path, self.to_dict(), 'btt_baseline_file')

    @classmethod
    def load(cls, path: str | Path) -> 'BladeState':
        """Read a state written by :meth:`save` (ConfigError if unreadable)."""
        return cls.from_dict(read_json_file(path, 'btt_baseline_file'), str(path))


def blade_state(resonances: Sequence[ResonanceFit] = (), static: StaticDeflection | None = None,
                *, blade_count: int, engine_order: int | None = None) -> BladeState:
    """Collect one run's per-blade indicators.

    ``engine_order``: the crossing to use (default: the engine order found for most blades);
    a blade with several crossings of it keeps the one with the largest amplitude.
    """
    nan = np.full(blade_count, np.nan)
    fn, fn_se, zeta, zeta_se, rpm = (nan.copy() for _ in range(5))
    if resonances and engine_order is None:
        orders = [f.engine_order for f in resonances]
        engine_order = max(set(orders), key=orders.count)
    best = {}
    for f in resonances:
        if f.engine_order == engine_order and 0 <= f.blade < blade_count and (
                f.blade not in best or f.amplitude_m > best[f.blade].amplitude_m):
            best[f.blade] = f
    for b, f in best.items():
        fn[b], fn_se[b], zeta[b], zeta_se[b], rpm[b] = (
            f.natural_frequency_hz, f.natural_frequency_se_hz, f.damping_ratio,
            f.damping_ratio_se, f.resonance_speed_rpm)
    if static is not None:
        st, st_se = static.static_deflection_m.copy(), static.standard_error_m.copy()
        speed = static.speed_rad_s
    else:
        st, st_se, speed = nan.copy(), nan.copy(), math.nan
    return BladeState(engine_order=int(engine_order or 0), natural_frequency_hz=fn,
                      natural_frequency_se_hz=fn_se, damping_ratio=zeta,
                      static_deflection_m=st, static_deflection_se_m=st_se,
                      static_speed_rad_s=speed, damping_ratio_se=zeta_se,
                      resonance_speed_rpm=rpm)


def combine_states(states: Sequence[BladeState]) -> BladeState:
    """Average several healthy runs into a baseline.

    Each ``*_se`` field of the result is the standard error of **one** run: the larger of the
    runs' own (the fits' standard errors, the static means') and, with two or more runs, the
    measured run-to-run scatter.  A repeatability worse than the fit's noise (temperature, a
    different sweep) thus raises the thresholds by itself.  ``runs`` is set, and
    :func:`detect_cracks` takes the baseline mean's variance as ``se^2 / runs``.
    """
    if not states:
        raise _fail('states', 0, 'at least one BladeState')
    n = len(states)

    def pooled(values, ses):
        values, ses = np.array(values), np.array(ses)
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', RuntimeWarning)
            mean = np.nanmean(values, axis=0)
            fit_var = np.nanmean(ses ** 2, axis=0)
            scatter = np.nanvar(values, axis=0, ddof=1) if n > 1 else np.zeros_like(mean)
        return mean, np.sqrt(np.fmax(fit_var, np.nan_to_num(scatter)))

    fn, fn_se = pooled([s.natural_frequency_hz for s in states],
                       [s.natural_frequency_se_hz for s in states])
    st, st_se = pooled([s.static_deflection_m for s in states],
                       [s.static_deflection_se_m for s in states])
    zeta, zeta_se = pooled([s.damping_ratio for s in states],
                           [s.damping_ratio_se for s in states])
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        speed = float(np.nanmean([s.static_speed_rad_s for s in states]))
        rpm = np.nanmean([s.resonance_speed_rpm for s in states], axis=0)
    return BladeState(engine_order=states[0].engine_order, natural_frequency_hz=fn,
                      natural_frequency_se_hz=fn_se, damping_ratio=zeta,
                      static_deflection_m=st, static_deflection_se_m=st_se,
                      static_speed_rad_s=speed, runs=n, damping_ratio_se=zeta_se,
                      resonance_speed_rpm=rpm)


@dataclasses.dataclass(frozen=True)
class BttCrackDecision:
    """The blade-by-blade decision.

    Attributes
    ----------
    cracked_blades : tuple of int
        The blades flagged (sorted).
    frequency_change_rel, frequency_z : numpy.ndarray
        ``(B,)`` relative natural-frequency change from the baseline (the part common to the
        other blades removed) and its normalised size (signed like the change).
    static_change_m, static_z : numpy.ndarray
        ``(B,)`` static-deflection change (m, common part removed) and its normalised size.
    damping_change_rel, damping_z : numpy.ndarray
        ``(B,)`` relative damping-ratio change at the crossing (common part removed) and its
        normalised rise: reported, an alarm only with ``damping_alarm`` (friction at the
        crack faces adds damping, but the fitted damping also follows the sweep rate and the
        aerodynamic damping).
    threshold_z : float
        The normal quantile both are compared with.
    explanation : str
        The decision in words: which blade, which mechanism.
    """

    cracked_blades: tuple[int, ...]
    frequency_change_rel: np.ndarray
    frequency_z: np.ndarray
    static_change_m: np.ndarray
    static_z: np.ndarray
    threshold_z: float
    explanation: str
    damping_change_rel: np.ndarray
    damping_z: np.ndarray


def _repeated_median_line(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Return Siegel's repeated-median line ``(offset, slope)`` through ``(x, y)``."""
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    with np.errstate(divide='ignore', invalid='ignore'):
        slopes = np.where(np.abs(dx) > 0, dy / dx, np.nan)
    np.fill_diagonal(slopes, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        slope = float(np.nanmedian(np.nanmedian(slopes, axis=1)))
    if not math.isfinite(slope):
        slope = 0.0
    return float(np.median(y - slope * x)), slope


def _trimmed_line(x: np.ndarray, y: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """Return the weighted line ``(offset, slope)`` through all points but the worst one.

    Least trimmed squares with one point trimmed: of the lines through every set of all
    points but one (weights ``1 / v``), the one with the least weighted residual sum.  For
    the few points of a small disk, where Siegel's repeated median breaks down with a single
    outlier: among 4 points each good point's median of its 3 slopes includes the outlier's
    (measured: a 5-blade rig, crack 0.3 on blade 0, +5.4 um; left out for blade 3, the
    repeated median line predicted +2.0 um there, and blade 3 was named at -1.7 um, z = 9).
    """
    best, line = math.inf, (float(np.median(y)), 0.0)
    for j in range(x.size):
        keep = np.arange(x.size) != j
        w = 1.0 / v[keep]
        design = np.stack([np.ones(np.count_nonzero(keep)), x[keep]], axis=1)
        try:
            coef = np.linalg.solve(design.T @ (design * w[:, None]), design.T @ (w * y[keep]))
        except np.linalg.LinAlgError:
            continue
        chi2 = float(np.sum(w * (y[keep] - design @ coef) ** 2))
        if chi2 < best:
            best, line = chi2, (float(coef[0]), float(coef[1]))
    return line


#: From 4 to this many points the common line is found by :func:`_trimmed_line`, beyond by
#: Siegel's repeated median (whose breakdown point is near 50 % for many points).
TRIMMED_LINE_MAX_POINTS = 8
#: The line ``mu + lambda level`` is fitted only when the other blades' levels spread by at
#: least this fraction of their mean size; closer together the slope is not determined (a
#: load change then moves them all alike, which the constant ``mu`` takes).
LINE_MIN_SPREAD = 0.2
#: The other blades' changes further than this many standard deviations from their robust
#: common part are left out of the weighted fit of the common part (a second cracked blade).
COMMON_SCREEN_Z = 4.0


def _common_removed(change: np.ndarray, var: np.ndarray, common_mode: bool,
                    level: np.ndarray | None = None, exclude: np.ndarray | None = None):
    """Return each blade's change less the part common to the *other* blades, and its variance.

    ``exclude`` (a mask) leaves those blades out of every other blade's common part (the
    blades already found changed: :func:`_static_named`).

    Leave-one-out, so that a healthy blade's normalised change is standard normal whether or
    not another blade is cracked.  The common part: without ``level``, a constant (a
    temperature moves every blade's frequency by the same fraction); with ``level`` (the
    blades' baseline static deflections, 5 or more blades, spread by at least
    :data:`LINE_MIN_SPREAD`) ``mu + lambda level_b``, a load change scaling every deflection
    by ``1 + lambda`` plus an offset ``mu`` seen alike by all (an OPR or probe shift).  It
    is first found robustly (median, or for the line :func:`_trimmed_line` for up to
    :data:`TRIMMED_LINE_MAX_POINTS` other blades and Siegel's repeated median line for more;
    when the blades all deflect alike, a line's slope is noise), the other blades further than
    :data:`COMMON_SCREEN_Z` standard
    deviations from it are left out, and the rest give the weighted least-squares fit
    (weights ``1 / var``), whose prediction variance at blade ``b`` is added to the
    blade's own: exact for healthy blades.
    """
    ok = np.isfinite(change) & np.isfinite(var) & (var > 0)
    if not common_mode or np.count_nonzero(ok) < 3:
        return change, var
    use_line = level is not None and np.count_nonzero(ok) >= 5 \
        and np.all(np.isfinite(level[ok]))
    out, out_var = np.full(change.shape, np.nan), np.full(change.shape, np.nan)
    for b in np.flatnonzero(ok):
        others = ok.copy() if exclude is None else ok & ~exclude
        others[b] = False
        if np.count_nonzero(others) < 2:
            others = ok.copy()
            others[b] = False
        y, v = change[others], var[others]
        x = level[others] if use_line else None
        if use_line and np.ptp(x) >= LINE_MIN_SPREAD * np.mean(np.abs(x)):
            offset, slope = (_trimmed_line(x, y, v) if 4 <= x.size <= TRIMMED_LINE_MAX_POINTS
                             else _repeated_median_line(x, y))
            near = np.abs(y - offset - slope * x) <= COMMON_SCREEN_Z * np.sqrt(v)
            if np.count_nonzero(near) < 3:
                near[:] = True
            design = np.stack([np.ones(x.size), x], axis=1)[near]
            point = np.array([1.0, level[b]])
        else:
            near = np.abs(y - np.median(y)) <= COMMON_SCREEN_Z * np.sqrt(v)
            if np.count_nonzero(near) < 2:
                near[:] = True
            design = np.ones((np.count_nonzero(near), 1))
            point = np.array([1.0])
        w = 1.0 / v[near]
        normal = design.T @ (design * w[:, None])
        try:
            cov = np.linalg.inv(normal)
        except np.linalg.LinAlgError:
            cov = np.linalg.pinv(normal)
        coef = cov @ (design.T @ (w * y[near]))
        out[b] = change[b] - point @ coef
        out_var[b] = var[b] + point @ cov @ point
    return out, out_var


def _static_named(ds: np.ndarray, var_s: np.ndarray, common_mode: bool, level: np.ndarray,
                  threshold: float):
    """Return ``(named, ds, var_s)``: the static deflection's blades, their common part removed.

    One blade at a time, the largest beyond ``threshold`` first, and the common part of the
    others found again without the blades named so far: with 5 blades a cracked blade among
    the 4 others can tilt the leave-one-out line (:func:`_common_removed`), most at the
    blades of the smallest and largest deflections, which the line extrapolates to (the
    transient suite's coast-down at depth 0.1, seed 2: blade 0 +0.55 um named at z = 7.1,
    and so blades 3 and 4 at -0.83 and -1.09 um, z = 6.6 and 6.7, whose own change was
    +0.06 um).  A healthy machine's first pass is the only one, so its false-alarm rate is
    the single pass's.
    """
    named = np.zeros(ds.shape, dtype=bool)
    while True:
        change, var = _common_removed(ds, var_s, common_mode, level, exclude=named)
        z = np.nan_to_num(np.abs(change) / np.sqrt(var), nan=-np.inf)
        z[named] = -np.inf
        if np.max(z, initial=-np.inf) <= threshold:
            break
        named[int(np.argmax(z))] = True
    return named, change, var


def frequency_words(change_rel: float, z: float, engine_order: int,
                    speed_rpm: float = math.nan) -> str:
    """Return a natural-frequency change in words.

    E.g. ``first-bending natural frequency 1.80 % below its own baseline at the EO 7
    crossing near 4150 rpm (4.6 sigma)``.
    """
    where = f'at the EO {engine_order} crossing' + (
        f' near {speed_rpm:.0f} rpm' if math.isfinite(speed_rpm) else '')
    return (f'first-bending natural frequency {abs(100 * change_rel):.2f} % '
            f'{"below" if change_rel < 0 else "above"} its own baseline {where} '
            f'({abs(z):.1f} sigma)')


def detect_cracks(baseline: BladeState, current: BladeState, *,
                  false_alarm_probability: float = 1e-6,
                  common_mode: bool = True, damping_alarm: bool = False) -> BttCrackDecision:
    """Compare each blade with its own baseline; name the blades whose change is significant.

    Indicators (each blade ``b``, the change common to the other blades removed when
    ``common_mode``: a temperature or a load moves every blade alike, a crack one):

    * natural frequency at the resonance crossing: ``z_f = (df_b - common) / sigma_f``,
      ``df_b = f_b / f0_b - 1``, ``sigma_f^2 = (se_b^2 + se0_b^2 / runs) / f0_b^2`` (+ the
      common part's variance), the common part a constant over the other blades (a
      temperature).  One-sided, a drop (a crack only ever softens its blade: doc/model.md
      section 5), and only the blade with the most negative ``z_f`` is named: through the
      disk's coupling a mistuned disk's blades share modes, so the fitted frequencies of
      the other blades move too, up and down (the rig's EO 7 run-up at crack depth 0.3:
      blade 0 -2.0 % at z = -40, the others -1.4 to +1.7 %, z -24 to +39;
      test/test_btt_monitor_sweeps.py), and only where the static deflection names no
      blade (:func:`attributed_blades`; else the explanation reports it, not attributed);
    * static deflection: ``z_s = |ds_b - mu - lambda s0_b| / sigma_s``, ``sigma_s^2 = se_b^2
      + se0_b^2`` (+ the common part's variance), ``mu + lambda s0_b`` the change common to
      the other blades (a load change scales them, :func:`_common_removed`): the same load
      deflects a softened blade more (two-sided, the load's sign is not assumed).  The
      static deflection is the blade's own (the rig at depth 0.3: +8.6 um on blade 0, the
      others within 1 um), so every blade beyond the threshold is named, one at a time,
      each named blade left out of the others' common part (:func:`_static_named`);
    * damping ratio at the crossing, ``z_d = (dzeta_b - common) / sigma_d`` (relative, like
      the frequency; one-sided, a rise): reported, part of the alarm only with
      ``damping_alarm``.

    The frequency and damping indicators need the same engine order in both states (else
    they are NaN and the explanation says so).

    ``se`` are the stated noise models: the fit's least-squares standard error, or the
    measured run-to-run scatter if larger (:func:`combine_states`), and the standard error of
    the static mean.  The threshold is the two-sided normal quantile ``1 - p / (2 n B)``
    (``p`` per decision shared by the ``n`` indicators that can alarm, 2 or 3 with
    ``damping_alarm``, of the ``B`` blades: a union bound; 5.33 at p = 1e-6 and 5 blades); the
    one-sided frequency and damping tests take it too, which halves their share.
    """
    if not 0 < false_alarm_probability < 0.5:
        raise _fail('false_alarm_probability', false_alarm_probability, '0 to 0.5')
    B = baseline.natural_frequency_hz.size
    if current.natural_frequency_hz.size != B:
        raise _fail('current', f'{current.natural_frequency_hz.size} blades',
                    f'{B} blades like the baseline')
    threshold = float(norm.isf(false_alarm_probability
                               / (2 * (3 if damping_alarm else 2) * B)))
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        f0 = baseline.natural_frequency_hz
        df = current.natural_frequency_hz / f0 - 1.0
        var_f = (current.natural_frequency_se_hz ** 2
                 + baseline.natural_frequency_se_hz ** 2 / baseline.runs) / f0 ** 2
        same_order = baseline.engine_order == current.engine_order
        if not same_order:
            df = np.full(B, np.nan)
        df, var_f = _common_removed(df, var_f, common_mode)
        z_f = df / np.sqrt(var_f)
        d0 = baseline.damping_ratio
        dd = current.damping_ratio / d0 - 1.0 if same_order else np.full(B, np.nan)
        var_d = (current.damping_ratio_se ** 2 + baseline.damping_ratio_se ** 2
                 / baseline.runs) / d0 ** 2
        dd, var_d = _common_removed(dd, var_d, common_mode)
        z_d = dd / np.sqrt(var_d)
        ds = current.static_deflection_m - baseline.static_deflection_m
        var_s = (current.static_deflection_se_m ** 2
                 + baseline.static_deflection_se_m ** 2 / baseline.runs)
        by_s, ds, var_s = _static_named(ds, var_s, common_mode, baseline.static_deflection_m,
                                        threshold)
        z_s = np.abs(ds) / np.sqrt(var_s)
    # the frequency: the blade that dropped most, if beyond the threshold (coupling through
    # the disk spreads a crack's change over the other blades' fitted frequencies)
    by_f = np.zeros(B, dtype=bool)
    size_f = np.nan_to_num(-z_f, nan=-np.inf)
    if np.max(size_f, initial=-np.inf) > threshold:
        by_f[int(np.argmax(size_f))] = True
    by_d = (np.nan_to_num(z_d, nan=-np.inf) > threshold) & damping_alarm
    # the frequency's blade counts only where the static deflection names none (attributed)
    named_f = np.zeros(B, dtype=bool)
    named_f[list(attributed_blades(np.flatnonzero(by_s), np.flatnonzero(by_f)))] = True
    unattributed = by_f & ~named_f
    by_f &= named_f
    cracked = tuple(int(b) for b in np.flatnonzero(by_f | by_s | by_d))
    words = []
    for b in cracked:
        why = []
        if by_f[b]:
            why.append(frequency_words(df[b], z_f[b], current.engine_order,
                                       current.resonance_speed_rpm[b]))
        if by_s[b]:
            why.append(f'static deflection {1e6 * ds[b]:+.2f} um (z = {z_s[b]:.1f})')
        if by_d[b]:
            why.append(f'damping {100 * dd[b]:+.1f} % (z = {z_d[b]:.1f})')
        words.append(f'blade {b}: ' + ', '.join(why))
    if words:
        explanation = ('crack suspected on ' + '; '.join(words)
                       + f', each blade against its own healthy baseline (threshold z = '
                       f'{threshold:.2f})')
        for b in np.flatnonzero(unattributed):
            explanation += (f'; blade {b}: ' + frequency_words(
                df[b], z_f[b], current.engine_order, current.resonance_speed_rpm[b])
                + ', not attributed to it: ' + SHARED_MODES_WORDS)
    else:
        explanation = (f'no blade changed beyond z = {threshold:.2f} from its healthy '
                       'baseline')
    if not same_order:
        explanation += (f' (natural frequency not compared: baseline at EO '
                        f'{baseline.engine_order}, this run at EO {current.engine_order})')
    return BttCrackDecision(cracked_blades=cracked, frequency_change_rel=df, frequency_z=z_f,
                            static_change_m=ds, static_z=z_s, threshold_z=threshold,
                            explanation=explanation, damping_change_rel=dd, damping_z=z_d)
