# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The model update interval of a speed ramp, from a bound of the periodic response's error.

During a ramp of the speed alone a segment's periodic response is expanded to second order in
the time ``s`` from its middle, ``(P0 + s P1 + s^2 P2) exp(i k N_s theta)`` with ``P_{n+1} ~
R D P_n`` (doc/model.md section 6, :class:`.segment.Segment`): the error left at the segment's
ends is governed by ``|s R D|`` at ``s = T/2`` for each harmonic ``k`` and mode ``j``.  On the
band's modes (their diagonal) ``R_kj = 1 / (i k N_s Omega - lambda_j)`` and ``D_kj = alpha
G_kj``, ``G_kj = d lambda_j / d Omega - i k N_s``, so over an update of ``d Omega`` (rad/s)
``|s R D| = d Omega |R_kj G_kj| / 2``: a function of the speed, not of the ramp's rate.  Each
term is weighted by what it carries of the response, ``w_rkj = |C_rj X_kj| / S_r`` (``X = R F``
the harmonic response to the loads, ``C_r`` an output row: probe x and y, disk torsion, the
blades' tips, the cracks' curvatures; ``S_r`` the largest harmonic ``|sum_j C_r'j X_kj|`` of
its group: x and y together, the tips together, the curvatures together).  The bound at a
speed is ``B = max_r (sum_kj w_rkj |R_kj G_kj|^3)^(1/3)`` (per rad/s; the neglected terms are
third order in ``s R D``) and an update from ``Omega_0`` spans the ``d Omega`` for which
``d Omega max B / 2 <= RAMP_UPDATE_BOUND`` over the speeds it covers (``B`` on a grid of
:data:`RAMP_MAP_RPM`, the larger of two neighbours' between them), at most
:data:`RAMP_UPDATE_MAX_RPM`.  At the default rotor's first critical (``|R G|`` 0.19 s of the
forward whirl) that is 11.5-14 rpm, at the blades' EO 7 crossing 16-17 rpm, far from both 60
rpm.  ``B`` is a function of the speed, the rotor and its loads only, so the tick grid stays a
function of the sample index and the scenario (no dependence on block cuts).
"""

from __future__ import annotations

import math

import numpy as np

from bladerotor_ros.common.units import rpm_to_rad_s

from . import segment
from .config import RigConfig
from .faults import BreathingCrack
from .rotor import Rotor
from .segment import _cache_of

__all__ = ['RAMP_MAP_RPM', 'RAMP_UPDATE_BOUND', 'RAMP_UPDATE_MAX_RPM', 'ramp_update_rpm']

#: ``|s R D|`` (weighted, see the module docstring) allowed at the ends of an update.  At
#: 0.12 (the critical's 1x within 0.39 % of the peak, the blade crossing's 7x within 0.12 %,
#: test/test_speed_model.py); 0.14 gave 0.53 % and 0.16 %, a fixed 15 rpm update 0.71 % and
#: 0.12 %; the cost of the bench's run-up the same at 0.10-0.14 (within the noise).
RAMP_UPDATE_BOUND = 0.12
#: Longest update (rpm), far from every resonance (a cracked run-up 1.27-1.30x the constant
#: speed's step time at 60 rpm, 1.24x at 100: bench_physics, 25 Dec).
RAMP_UPDATE_MAX_RPM = 60.0
#: Speed grid (rpm) on which the bound is evaluated: far below a resonance's half-power width
#: (the default rotor's first critical ~100 rpm, its blades' EO 7 crossing ~130 rpm; ~35 rpm
#: at zeta 0.005); ~1.5 ms per 200 rpm band (2 rpm: ~4 ms).
RAMP_MAP_RPM = 5.0


class _IntervalMap:
    """The bound ``B`` (per rad/s) on the speed grid, for one rotor and load set."""

    def __init__(self, rotor: Rotor, cfg: RigConfig) -> None:
        self._rotor, self._cfg = rotor, cfg
        self._bound: dict[int, float] = {}
        self._cracks = [BreathingCrack(b, cfg.crack_depth_ratio, cfg.crack_position)
                        for b in cfg.crack_blades] if cfg.crack_depth_ratio > 0 else []

    def bound(self, i: int) -> float:
        """Return ``B`` at grid point ``i`` (speed ``i * RAMP_MAP_RPM`` rpm)."""
        hit = self._bound.get(i)
        if hit is None:
            self._fill(i)
            hit = self._bound[i]
        return hit

    def _fill(self, i: int) -> None:
        # every grid point of the band of speed i at once (one vectorised pass per band);
        # each point on the band that a segment at its speed takes (cache.band's rounding),
        # so that a value does not depend on which band was filled first
        cache = _cache_of(self._rotor)
        cfg, rotor = self._cfg, self._rotor
        n = rotor.n_dof
        omega_i = rpm_to_rad_s(i * RAMP_MAP_RPM)
        band = cache.band(omega_i)
        if band is None:
            grid = np.array([i])
            lam, vec, vec_inv, m_inv = cache.modes(omega_i)
            lams = lam[None, :]
            rates = np.diag(vec_inv @ cache.speed_derivative(omega_i, m_inv) @ vec)[None, :]
        else:
            half = 0.5 * segment.RAMP_BAND_RPM / RAMP_MAP_RPM
            grid = np.arange(max(math.floor(i - 2 * half), 0), math.ceil(i + 2 * half) + 1)
            width = rpm_to_rad_s(segment.RAMP_BAND_RPM)
            centre = width * np.round(rpm_to_rad_s(grid * RAMP_MAP_RPM) / width)
            grid = grid[centre == band.omega_r]
            vec, vec_inv, m_inv = band.vec, band.vec_inv, band.m_inv
            omegas = rpm_to_rad_s(grid * RAMP_MAP_RPM)[:, None]
            lams, rates = band.eigenvalues(omegas), band.eigenvalue_rates(omegas)   # (S, 2n)
        omega = rpm_to_rad_s(grid * RAMP_MAP_RPM)
        proj = cache.projected(vec, vec_inv, m_inv, cfg, self._cracks, remember=False)
        orders = np.arange(proj.aero.shape[0]) * cfg.vane_count
        rows = np.vstack([proj.c_out_modal[:3], np.einsum('bn,nm->bm', rotor.tip_rows, vec[:n]),
                          proj.c_kappa_modal])                                 # (r, 2n)
        loads = np.repeat(proj.aero[None], len(grid), axis=0)                  # (S, K+1, 2n)
        loads[:, 0] += cfg.eccentricity * omega[:, None] ** 2 * proj.unbalance[None, :]
        resolvent = 1.0 / (1j * orders[None, :, None] * omega[:, None, None]
                           - lams[:, None, :])                                 # (S, K+1, 2n)
        growth = np.abs(resolvent * (rates[:, None, :] - 1j * orders[None, :, None])) ** 3
        x = loads * resolvent
        # each row against its group's largest harmonic: the probe's x and y together (at
        # the critical the 1x turns by 90 degrees: one of them is near 0), the blades' tips
        # together, the cracks' curvatures together
        amplitude = np.abs(np.einsum('rj,skj->srk', rows, x)).max(axis=2)      # (S, r)
        nb, nc = len(rotor.tip_rows), len(self._cracks)
        groups = [slice(0, 2), slice(2, 3), slice(3, 3 + nb), slice(3 + nb, 3 + nb + nc)]
        scale = np.empty_like(amplitude)
        for group in groups:
            if group.stop > group.start:
                scale[:, group] = amplitude[:, group].max(axis=1, keepdims=True)
        # sum_kj |C_rj| |X_kj| |R G|^3 (einsum, not BLAS: the same sums at any thread count)
        weighted = np.einsum('rj,skj->sr', np.abs(rows), np.abs(x) * growth)
        with np.errstate(divide='ignore', invalid='ignore'):
            per_row = np.where(scale > 0, weighted / scale, 0.0)
        bound = np.cbrt(per_row.max(axis=1))
        for g, b in zip(grid, bound):
            self._bound[int(g)] = float(b)


def _map_of(rotor: Rotor, cfg: RigConfig) -> _IntervalMap:
    cache = _cache_of(rotor)
    key = (cache.aero_key(cfg), cfg.eccentricity, cfg.crack_depth_ratio, cfg.crack_position,
           tuple(cfg.crack_blades), cfg.poisson_ratio, segment.RAMP_BAND_RPM)
    maps = cache.interval_maps
    hit = maps.get(key)
    if hit is None:
        if len(maps) >= 4:
            maps.pop(next(iter(maps)))
        hit = maps[key] = _IntervalMap(rotor, cfg)
    return hit


def ramp_update_rpm(rotor: Rotor, cfg: RigConfig, rpm: float, direction: float,
                    longest_rpm: float = RAMP_UPDATE_MAX_RPM) -> float:
    """Return the speed change (rpm) of the next model update of a ramp from ``rpm``.

    The longest change up to ``longest_rpm`` (rpm) in ``direction`` (its sign) over whose
    speeds ``d Omega max B / 2 <= RAMP_UPDATE_BOUND`` (module docstring); ``cfg`` gives the
    loads (its speed is not used).
    """
    table = _map_of(rotor, cfg)
    step = 1 if direction >= 0 else -1
    limit = 2.0 * RAMP_UPDATE_BOUND / rpm_to_rad_s(1.0)    # rpm x B allowed
    i = math.floor(rpm / RAMP_MAP_RPM) if step > 0 else math.ceil(rpm / RAMP_MAP_RPM)
    worst = table.bound(max(i, 0))
    span = 0.0                       # rpm to the last grid point that is within the bound
    while True:
        i += step
        edge = abs(i * RAMP_MAP_RPM - rpm)
        # between two grid points the larger of their bounds
        here = max(worst, table.bound(max(i, 0)))
        allowed = limit / here if here > 0 else math.inf
        if edge >= longest_rpm or allowed < edge:
            return min(longest_rpm, max(span, allowed))
        worst, span = here, edge
