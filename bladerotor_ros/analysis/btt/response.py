# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""BTT response per blade: static deflection, steady stretches, synchronous response.

Step 3 of :mod:`bladerotor_ros.analysis.btt` at constant speed: the static deflection over
chosen revolutions (:func:`static_deflection`), the stretches of steady speed
(:func:`steady_stretches`), and the circumferential Fourier fit per engine order
(:func:`synchronous_response`, its conditioning :func:`engine_order_condition`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Iterable, Sequence
import warnings

import numpy as np

from .deflections import _fail, engine_orders_arg, TipDeflections

__all__ = ['engine_order_condition', 'MAX_CONDITION', 'static_deflection', 'StaticDeflection',
           'steady_stretches', 'synchronous_response', 'SynchronousResponse']

#: A Fourier design across the probes more ill-conditioned than this is no fit (NaN).
MAX_CONDITION = 1e6


@dataclasses.dataclass(frozen=True)
class StaticDeflection:
    """Per blade: the mean tip deflection over the chosen revolutions and the probes.

    Attributes
    ----------
    static_deflection_m : numpy.ndarray
        ``(B,)`` mean deflection (m).
    standard_error_m : numpy.ndarray
        ``(B,)`` its standard error (m), from the scatter of the per-revolution means
        (so the OPR's errors, common to a revolution, and any vibration are included).
    per_probe_m : numpy.ndarray
        ``(B, P)`` mean per probe (m): a probe's installation error ``d psi`` is ``R d psi``
        on every blade.
    revolutions : int
        Revolutions used.
    speed_rad_s : float
        Mean shaft speed over them.
    """

    static_deflection_m: np.ndarray
    standard_error_m: np.ndarray
    per_probe_m: np.ndarray
    revolutions: int
    speed_rad_s: float


def _rows(defl: TipDeflections, revolutions) -> np.ndarray:
    if revolutions is None:
        return np.ones(defl.revolution.size, dtype=bool)
    mask = np.zeros(defl.revolution.size, dtype=bool)
    mask[np.asarray(np.arange(defl.revolution.size)[revolutions])] = True
    return mask


def static_deflection(defl: TipDeflections, revolutions=None,
                      engine_orders: Sequence[int] = ()) -> StaticDeflection:
    """Return each blade's static deflection over ``revolutions`` (row index/slice/mask).

    Use revolutions at one speed (the static deflection grows with the centrifugal and gas
    loads); the speed is reported with the result.

    Without ``engine_orders``, or with fewer probes than ``1 + 2 E``, the static deflection
    is the mean over the probes of each probe's mean.  A synchronous vibration does not
    average out over unequally spaced probes, though: ``engine_orders`` (those of the
    forcing, e.g. the vane count) are fitted with the constant across the probes,
    ``c + sum_e (a_e cos(e theta) + b_e sin(e theta))`` at each probe's mean arrival angle,
    and ``c`` is the static deflection (NaN for a blade that too few probes saw, or whose
    design is worse conditioned than :data:`MAX_CONDITION`).  Measured on the rig at
    3200 rpm, 7 vanes, crack 0.4 on blade 2: the probe means change by -5.6 um on blade 2
    and -3.0 um on its neighbour (the crack changes the EO 7 vibration of both), ``c`` with
    EO 7 by +10.7 um on blade 2 and at most 0.13 um on the others.
    """
    eos = engine_orders_arg(engine_orders, required=False)
    rows = _rows(defl, revolutions)
    s = defl.deflection_m[rows]
    if 1 + 2 * len(eos) > s.shape[2]:
        eos = ()
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        per_probe = np.nanmean(s, axis=0)
        # each revolution's static deflection about the per-probe means, so that its scatter
        # includes the OPR's errors and any vibration
        about = s - per_probe[None]
        if eos:
            weights = _constant_weights(np.nanmean(defl.aoa_rad[rows], axis=0), eos)
            static = np.sum(np.where(weights != 0, per_probe, 0.0) * weights, axis=1)
            per_rev = np.sum(np.where(weights[None] != 0, about, 0.0) * weights[None], axis=2)
        else:   # a missed pulse: the mean over the probes that saw the blade
            static = np.nanmean(per_probe, axis=1)
            per_rev = np.nanmean(about, axis=2)
        n = np.sum(np.isfinite(per_rev), axis=0)
        sd = np.nanstd(per_rev, axis=0, ddof=1)
        speed = float(np.nanmean(defl.speed_rad_s[rows]))
    return StaticDeflection(static_deflection_m=static,
                            standard_error_m=sd / np.sqrt(np.maximum(n, 1)),
                            per_probe_m=per_probe, revolutions=int(np.count_nonzero(rows)),
                            speed_rad_s=speed)


def _constant_weights(aoa_rad: np.ndarray, engine_orders: tuple[int, ...]) -> np.ndarray:
    """Return ``(B, P)`` weights giving the constant of the Fourier fit at ``aoa_rad``.

    The first row of the design's pseudo-inverse, 0 at a probe that never saw the blade, NaN
    for a blade that has too few probes or too poor a design.
    """
    weights = np.full(aoa_rad.shape, np.nan)
    for b, angles in enumerate(aoa_rad):
        ok = np.isfinite(angles)
        design = _fourier_design(angles[ok], engine_orders)
        if design.shape[0] >= design.shape[1] and np.linalg.cond(design) <= MAX_CONDITION:
            weights[b] = 0.0
            weights[b, ok] = np.linalg.pinv(design)[0]
    return weights


def steady_stretches(defl: TipDeflections, tolerance_rad_s: float,
                     min_revolutions: int = 50, margin_revolutions: int = 0) -> list[slice]:
    """Return the row slices where the shaft speed stays within ``tolerance_rad_s``.

    A stretch starts at a revolution and grows while every revolution's mean speed stays
    within the tolerance of the first one's; ``margin_revolutions`` are then taken off
    each end, and stretches shorter than ``min_revolutions`` are left out.  Use them for
    :func:`static_deflection` (the static deflection depends on the speed).  A margin of 8
    keeps the shaft-angle spline's rounding of a step in acceleration (a scheduled ramp's
    start or end: up to 8 um at 3150 rpm and 50 rpm/s, decaying by ~3.7 per revolution)
    out of the mean: it is below 0.003 um 8 revolutions away.
    """
    if not (math.isfinite(tolerance_rad_s) and tolerance_rad_s > 0):
        raise _fail('tolerance_rad_s', tolerance_rad_s, '> 0 rad/s')
    if int(min_revolutions) != min_revolutions or min_revolutions < 2:
        raise _fail('min_revolutions', min_revolutions, 'an integer >= 2')
    if int(margin_revolutions) != margin_revolutions or margin_revolutions < 0:
        raise _fail('margin_revolutions', margin_revolutions, 'an integer >= 0')
    margin = int(margin_revolutions)
    speed = defl.revolution_speed_rad_s()
    out, start = [], 0
    n = speed.size
    while start < n:
        if not math.isfinite(speed[start]):
            start += 1
            continue
        stop = start + 1
        while stop < n and (not math.isfinite(speed[stop])
                            or abs(speed[stop] - speed[start]) <= tolerance_rad_s):
            stop += 1
        if stop - start - 2 * margin >= min_revolutions:
            out.append(slice(start + margin, stop - margin))
        start = stop
    return out


def _fourier_design(aoa: np.ndarray, engine_orders: Sequence[int]) -> np.ndarray:
    cols = [np.ones_like(aoa)]
    for eo in engine_orders:
        cols += [np.cos(eo * aoa), np.sin(eo * aoa)]
    return np.stack(cols, axis=-1)


def engine_order_condition(probe_angles_rad: Sequence[float],
                           engine_orders: Sequence[int]) -> float:
    """Return the condition number of the circumferential Fourier fit ``[1, cos, sin ...]``.

    Evaluated at the undeflected arrival angles of one blade, ``theta = psi_p`` (the blade
    at ``alpha = 0``; another blade shifts every angle alike, which does not change it).
    Equally spaced probes give an infinite value for the orders they alias onto 0.
    """
    design = _fourier_design(np.asarray(probe_angles_rad, dtype=float), list(engine_orders))
    if design.shape[0] < design.shape[1]:
        return math.inf
    return float(np.linalg.cond(design))


@dataclasses.dataclass(frozen=True)
class SynchronousResponse:
    """Per fit block and blade: ``s = c + sum_e Re(X_e e^{i e theta})`` across the probes.

    ``theta`` is the shaft angle at arrival; ``X_e = amplitude e^{i phase}``, so the blade
    deflects ``amplitude cos(e theta + phase)``: the phase is the response's relative to the
    shaft angle (OPR), as the excitation ``e^{i e theta}`` of a stationary pattern.

    Attributes
    ----------
    revolution : numpy.ndarray
        ``(n,)`` first revolution of each block.
    speed_rad_s : numpy.ndarray
        ``(n,)`` mean speed of each block.
    engine_orders : tuple of int
    static_m : numpy.ndarray
        ``(n, B)`` the constant ``c`` (m).
    amplitude_m, phase_rad : numpy.ndarray
        ``(n, B, E)`` per engine order.
    residual_rms_m : numpy.ndarray
        ``(n, B)`` rms of the fit's residual (m).
    condition_number : numpy.ndarray
        ``(n, B)`` of the design; above :data:`MAX_CONDITION` the block is NaN.
    """

    revolution: np.ndarray
    speed_rad_s: np.ndarray
    engine_orders: tuple[int, ...]
    static_m: np.ndarray
    amplitude_m: np.ndarray
    phase_rad: np.ndarray
    residual_rms_m: np.ndarray
    condition_number: np.ndarray


def synchronous_response(defl: TipDeflections, engine_orders: Iterable[int],
                         revolutions_per_fit: int = 1,
                         offsets_m: np.ndarray | None = None) -> SynchronousResponse:
    """Fit ``c + sum_e (a_e cos(e theta) + b_e sin(e theta))`` per blade and block.

    Each block of ``revolutions_per_fit`` revolutions (at one speed the arrival angles repeat,
    so more revolutions average the noise but add no rank) is one least-squares fit over its
    arrivals; at least ``1 + 2 E`` probes are needed, with distinct patterns
    (:func:`engine_order_condition`).

    ``offsets_m`` (``(P,)`` or ``(B, P)``, m) is subtracted first: a probe's installation
    error ``d psi`` reads ``R d psi`` on every blade and would otherwise be fitted as a
    response.  Take it from :attr:`StaticDeflection.per_probe_m` at a speed without
    resonance, less its mean over the probes (so that ``c`` keeps the static deflection).
    """
    eos = engine_orders_arg(engine_orders)
    if int(revolutions_per_fit) != revolutions_per_fit or revolutions_per_fit < 1:
        raise _fail('revolutions_per_fit', revolutions_per_fit, 'an integer >= 1')
    n_rev, B, P = defl.deflection_m.shape
    deflection = defl.deflection_m
    if offsets_m is not None:
        offsets = np.asarray(offsets_m, dtype=float)
        if offsets.shape not in ((P,), (B, P)) or not np.all(np.isfinite(offsets)):
            raise _fail('offsets_m', f'shape {offsets.shape}', f'finite, ({P},) or ({B}, {P})')
        deflection = deflection - np.broadcast_to(offsets, (B, P))[None]
    blocks = n_rev // revolutions_per_fit
    shape = (blocks, revolutions_per_fit, B, P)
    s = deflection[:blocks * revolutions_per_fit].reshape(shape).transpose(0, 2, 1, 3)
    aoa = defl.aoa_rad[:blocks * revolutions_per_fit].reshape(shape).transpose(0, 2, 1, 3)
    s = s.reshape(blocks, B, -1)
    aoa = aoa.reshape(blocks, B, -1)
    n_par = 1 + 2 * len(eos)
    static = np.full((blocks, B), np.nan)
    amp = np.full((blocks, B, len(eos)), np.nan)
    phase = np.full((blocks, B, len(eos)), np.nan)
    resid = np.full((blocks, B), np.nan)
    cond = np.full((blocks, B), np.inf)
    for i in range(blocks):
        for b in range(B):
            ok = np.isfinite(s[i, b])
            if np.count_nonzero(ok) < n_par:
                continue
            design = _fourier_design(aoa[i, b, ok], eos)
            c = np.linalg.cond(design)
            cond[i, b] = c
            if not c < MAX_CONDITION:
                continue
            coef, *_ = np.linalg.lstsq(design, s[i, b, ok], rcond=None)
            static[i, b] = coef[0]
            x = coef[1::2] - 1j * coef[2::2]          # a cos + b sin = Re((a - i b) e^{i t})
            amp[i, b] = np.abs(x)
            phase[i, b] = np.angle(x)
            resid[i, b] = math.sqrt(np.mean((s[i, b, ok] - design @ coef) ** 2))
    speed = defl.revolution_speed_rad_s()[:blocks * revolutions_per_fit]
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        speed = np.nanmean(speed.reshape(blocks, revolutions_per_fit), axis=1)
    return SynchronousResponse(revolution=defl.revolution[:blocks * revolutions_per_fit:
                                                          revolutions_per_fit],
                               speed_rad_s=speed, engine_orders=eos, static_m=static,
                               amplitude_m=amp, phase_rad=phase, residual_rms_m=resid,
                               condition_number=cond)
