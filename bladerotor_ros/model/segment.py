# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""One segment of the stepper: the LTI system, its loads and the crack kernel's operands.

A :class:`Segment` is everything that is constant while the parameters are (doc/model.md):
the modal decomposition of Eq. 12 at the segment's speed, the harmonic (periodic) response
to the loads (Eq. 13, unbalance), and for a cracked rotor the rank-one crack force operands
(Eqs. 14-15) split into real and imaginary parts for :mod:`.crack_kernel`.  The stepper
(:mod:`.simulation`) builds a new one at each parameter change or scenario tick.
"""

from __future__ import annotations

import dataclasses
import weakref

import numpy as np

from bladerotor_ros.common.units import rpm_to_rad_s

from .config import RigConfig
from .excitation import AeroLoad
from .faults import BreathingCrack
from .parameters import ConfigError
from .rotor import Rotor

__all__ = ['CRACK_SUBSTEPS', 'Segment', 'split_ri']

#: Sub-steps per sample of the crack integration (doc/model.md: halving the step then
#: changes the crack lines by < 0.5 %, test_convergence).
CRACK_SUBSTEPS = 2
#: Width (rpm) of the speed bands of a ramp: one eigen-analysis per band (_SpeedBand); the
#: run-up figures of doc/model.md section 6 are the same from 50 to 800 rpm.  At 200 rpm an
#: eigen-analysis (~2 ms with the band's products) every 4 s of a 50 rpm/s ramp instead of
#: every 2 s, for 1 more iteration of the periodic response per update (~35 us); the band's
#: own error (against an eigen-analysis per update: a cracked run-up's BTT deflections within
#: 1.5e-5 of their peak at 100 rpm, 3.8e-5 at 200, 7.3e-5 at 400) stays far below the ramp
#: model's (~1e-3).
RAMP_BAND_RPM = 200.0
#: Relative error bound at which a band's periodic response is converged: far below the
#: expansion's own error (third order in ``s R D``, ~1e-3 at the blades' EO 7 crossing over its
#: 16-17 rpm update, doc/model.md section 6); 1e-9 took 9.1 iterations per update, 1e-7 6.3 (100
#: rpm bands; 7.4 in 200 rpm bands), with the same run-up figures to 4 digits.
RAMP_PERIODIC_TOL = 1e-7
#: Most iterations of a band's periodic response (typically 1-4 converge).
RAMP_PERIODIC_ITERATIONS = 12


def _phi_functions(lam: np.ndarray, h: float):
    """Return ``e = exp(lam h)``, ``(e - 1) / lam`` and ``(e - 1 - lam h) / (lam^2 h)``."""
    x = lam * h
    e = np.exp(x)
    small = np.abs(x) < 1e-4
    if not small.any():
        # the usual case (no mode that slow): the same values, one expm1 and no selection
        # (~40 us fewer per segment, a 50 rpm/s ramp builds ~1.5 a second)
        em1 = np.expm1(x)
        return e, em1 / x * h, (em1 - x) / (x * x) * h
    xs = np.where(small, 1.0, x)
    phi1 = np.where(small, h * (1 + x / 2 + x * x / 6), np.expm1(xs) / xs * h)
    phi2 = np.where(small, h * (0.5 + x / 6 + x * x / 24), (np.expm1(xs) - xs) / (xs * xs) * h)
    return e, phi1, phi2


class Segment:
    """Everything that is constant while the parameters are: one LTI system and its loads."""

    def __init__(self, rotor: Rotor, cfg: RigConfig, h: float, alpha: float = 0.0,
                 span_s: float = 0.0) -> None:
        # kinematics: the speed starts at cfg.omega and changes by alpha (rad/s^2) over the
        # segment's span_s; the dynamics are taken at the mid-segment speed
        self.omega0, self.alpha = cfg.omega, float(alpha)
        self.t_mid = 0.5 * span_s     # s from the segment's start: where the dynamics are
        try:
            try:
                self._setup(rotor, cfg, h, cfg.omega + 0.5 * self.alpha * span_s, True)
            except _NotConverged:
                self._setup(rotor, cfg, h, cfg.omega + 0.5 * self.alpha * span_s, False)
        except ConfigError:
            raise
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            raise ConfigError(f'speed_rpm={cfg.speed_rpm!r}, crack_depth_ratio='
                              f'{cfg.crack_depth_ratio!r}: the system at this speed cannot be '
                              f'computed ({type(exc).__name__}: '
                              f'{str(exc).splitlines()[0][:120]})') from None
        if not (np.all(np.isfinite(self.vec_inv)) and np.all(np.isfinite(self.e))
                and np.all(np.isfinite(self.modal_particular))):
            raise ConfigError(f'speed_rpm={cfg.speed_rpm!r}: the system at this speed is '
                              'numerically degenerate (non-finite modal transformation)')

    def _setup(self, rotor: Rotor, cfg: RigConfig, h: float, omega: float,
               banded: bool) -> None:
        self.omega = omega
        cache = _cache_of(rotor)
        cracks = [BreathingCrack(b, cfg.crack_depth_ratio, cfg.crack_position)
                  for b in cfg.crack_blades] if cfg.crack_depth_ratio > 0 else []
        # a ramp's segment: the band's modes (one eigen-analysis per RAMP_BAND_RPM); at a
        # constant speed, or if the band's periodic response does not converge, its own
        band = cache.band(self.omega) if self.alpha and banded else None
        self.band = band
        if band is None:
            lam, vec, vec_inv, m_inv = cache.modes(self.omega)
        else:
            lam, vec, vec_inv, m_inv = (band.eigenvalues(self.omega), band.vec,
                                        band.vec_inv, band.m_inv)
        self._vec_full = vec                         # all modes: the periodic solution
        # The deviation from the periodic solution is real, so its modal coordinates come in
        # conjugate pairs: keep one of each pair (weight 2) and the real modes (weight 1).
        keep = lam.imag >= 0.0
        lam_kept = lam[keep]
        self.lam_h = lam_kept * h
        self.e = np.exp(self.lam_h)                  # one sample, exact (no crack)
        self.e_sub, phi1, phi2 = _phi_functions(lam_kept, h / CRACK_SUBSTEPS)
        proj = cache.projected(vec, vec_inv, m_inv, cfg, cracks)
        # output rows on the state [q, q']: probe x, y (rotating), disk torsion, its rate
        self.c_out_modal = proj.c_out_modal
        # loads: modal phasors of the generalised force, harmonic k of k*N_s*theta, with
        # the unbalance (~ Omega^2) and the angular acceleration's loads (inertial torque,
        # tangential loads and the unbalance's tangential force, constant in the rotating
        # frame over the segment) in the 0th
        modal_f = proj.aero.copy()                                            # (K+1, 2n)
        modal_f[0] += (cfg.eccentricity * self.omega ** 2 * proj.unbalance
                       - self.alpha * (proj.inertial + cfg.eccentricity * proj.tangential))
        self.vane_count = cfg.vane_count
        self.orders = np.arange(modal_f.shape[0]) * cfg.vane_count           # rotating frame
        if band is None:
            resolvent = 1.0 / (1j * self.orders[:, None] * self.omega - lam[None, :])
            self.modal_particular = modal_f * resolvent                       # (K+1, 2n)
        else:
            self.modal_particular = band.periodic(self.omega, self.orders, modal_f)
            if self.modal_particular is None:
                raise _NotConverged
        # During a ramp the periodic response is (P0 + s P1 + s^2 P2) exp(i k N_s theta), s
        # the time from the segment's middle: the harmonics chirp (their phase k N_s theta(t)
        # runs at k N_s (Omega + alpha s)), the system A(Omega(t)) and the loads (unbalance
        # ~ Omega^2, a stage's power ~ 1/Omega) change with the speed.  With R = (i k N_s
        # Omega - A)^-1 at mid-segment and D = alpha dA/dOmega - i k N_s alpha, the terms of
        # the expansion are P2 = R D P1, P1 = R (D X + b') - 2 R P2, P0 = X - R P1, X = R b
        # (doc/model.md section 6).  Without P1 a ramp's error was first order in the model
        # update; without P2 and the system's and loads' change, second order.
        self.modal_slope = self.modal_curvature = None                      # P1, P2 (K+1, 2n)
        self.modal_terms = None                                  # a ramp's P0, P1, P2 (3, ...)
        if self.alpha:
            if band is None:
                def solve(f, scale=0.0):
                    return f * resolvent
                rate = vec_inv @ cache.speed_derivative(self.omega, m_inv) @ vec
            else:
                def solve(f, scale=0.0):
                    out = band.periodic(self.omega, self.orders, f, scale)
                    if out is None:
                        raise _NotConverged
                    return out
                rate = band.speed_derivative(self.omega)
            system_rate_t = (self.alpha * rate).T
            chirp = -1j * self.alpha * self.orders[:, None]

            def drive(p):
                return p @ system_rate_t + chirp * p

            load_rate = np.zeros_like(modal_f)
            load_rate[0] = 2.0 * cfg.eccentricity * self.omega * self.alpha * proj.unbalance
            if cfg.stage_power > 0:   # the steady load of a stage's power: torque P / Omega
                load_rate -= (self.alpha / self.omega) * proj.aero
            # each term resolved to what it adds over the half segment (RAMP_PERIODIC_TOL of
            # X): the corrections then take 2-3 iterations instead of 4-5
            x = self.modal_particular
            size, half = np.abs(x).max(), max(self.t_mid, 1e-3)
            first = solve(drive(x) + load_rate, size / half)
            # P0, P1, P2 in one array (K+1, 2n each): their rows are one product each
            self.modal_terms = terms = np.empty((3,) + x.shape, dtype=complex)
            terms[2] = solve(drive(first), size / half ** 2)
            terms[1] = first - 2.0 * solve(terms[2], size / half)
            terms[0] = x - solve(terms[1], size)
            self.modal_particular, self.modal_slope, self.modal_curvature = terms
        # the breathing crack(s): feedback on the linear system through the curvature
        self.cracks = cracks
        nc = len(cracks)
        self.w_a = np.zeros((len(lam_kept), nc), dtype=complex)
        self.w_b = np.zeros((len(lam_kept), nc), dtype=complex)
        self.kc_inv = np.zeros(nc)
        self.gain = np.zeros(nc)
        self.sigma_d = np.zeros(nc)
        self.e_mod = np.zeros(nc)
        self.top = np.zeros(nc)
        self.tip = np.zeros(nc)
        for j, crack in enumerate(cracks):
            blade = rotor.blades[crack.blade]
            kc = proj.crack_stiffness[j]
            w = proj.crack_input[j][keep]
            # linear interpolation of the crack force over a sub-step, u_n -> u_{n+1}
            self.w_a[:, j], self.w_b[:, j] = w * (phi1 - phi2), w * phi2
            self.kc_inv[j] = 1.0 / kc
            self.sigma_d[j] = crack.centrifugal_stress(self.omega, blade.density,
                                                       blade.root_radius, blade.length)
            self.e_mod[j] = blade.stiffness_factor * blade.youngs_modulus
            self.top[j] = 0.5 * blade.thickness
            self.tip[j] = 0.5 * blade.thickness - crack.depth_ratio * blade.thickness
        # the kept modes, weighted, on the band's or speed's modes (the same for every
        # segment of a band: made once per band and crack set)
        kept = cache.kept(vec, vec_inv, keep, np.where(lam_kept.imag > 0.0, 2.0, 1.0), proj)
        (self.kept_modes, self.kept_weights, self.vec_inv, self.vec, self.c_out_modal,
         self.c_kappa_modal, self.c_out_ri, self.c_kappa_ri, rows) = kept
        # phasors of the sampled rows (sensor outputs, then crack curvatures) per harmonic
        outs = len(self.c_out_modal)
        if self.modal_slope is None:
            self.row_phasors = rows @ self.modal_particular.T                 # (4+nc, K+1)
            zeros = split_ri(np.zeros_like(self.row_phasors))
            p_ri = (split_ri(self.row_phasors), zeros, zeros)
        else:
            # and their change per second (and per second squared) from the segment's
            # middle: the three terms in one product and one split (~20 array operations
            # fewer per ramp update)
            terms = self.modal_terms
            k_count = terms.shape[1]
            prod = rows @ terms.reshape(-1, terms.shape[2]).T                  # (R, 3 (K+1))
            self.row_phasors = prod[:, :k_count]
            p_ri = split_ri(prod.reshape(len(rows), 3, k_count).transpose(1, 0, 2))
        self.beta = np.real(self.c_kappa_modal @ self.w_b)                  # (nc, nc)
        self.gamma = np.real(self.c_kappa_modal @ self.w_a)                 # (nc, nc)
        # the crack kernel's operands as [real, imag] rows (it vectorises real arithmetic)
        self.e_sub_ri = split_ri(self.e_sub)
        self.e_ri = split_ri(self.e)
        self.w_a_ri, self.w_b_ri = split_ri(self.w_a.T), split_ri(self.w_b.T)
        self.c_kappa_e_ri = split_ri(self.c_kappa_modal * self.e_sub)
        self.p_out_ri, self.p_kappa_ri = p_ri[0][:outs], p_ri[0][outs:]
        self.p_out_slope_ri, self.p_kappa_slope_ri = p_ri[1][:outs], p_ri[1][outs:]
        self.p_out_curv_ri, self.p_kappa_curv_ri = p_ri[2][:outs], p_ri[2][outs:]

    def modal_states(self, z0: np.ndarray, samples: np.ndarray) -> np.ndarray:
        """Return the free modal state ``z0`` advanced by each of ``samples`` (samples, modes).

        Exact powers, ``z0 exp(lam_h k)``: a healthy segment's state at sample ``k`` from the
        one of ``z0`` is a function of ``k`` alone, however the stretch is cut into blocks.
        """
        return z0[None, :] * np.exp(np.outer(samples, self.lam_h))

    def particular_state(self, theta: float, s: float = 0.0) -> np.ndarray:
        """Return the healthy periodic state ``[q, q']`` at rotor angle ``theta`` (real).

        ``s`` is the time (s) from the segment's middle (it matters during a ramp only).
        """
        ph = np.exp(1j * self.orders * theta)
        # einsum, not BLAS: OpenBLAS threads these small products, which is 100x slower on a
        # loaded machine (36 ms per snapshot with 64 states, measured)
        modal = np.einsum('k,kn->n', ph, self.modal_particular)
        if self.modal_slope is not None:
            modal = modal + s * np.einsum('k,kn->n', ph, self.modal_slope) + s * s * np.einsum(
                'k,kn->n', ph, self.modal_curvature)
        return np.real(np.einsum('mn,n->m', self._vec_full, modal))

    def periodic_modal(self, theta: float, s: float) -> np.ndarray:
        """Return a ramp's modal periodic phasor sum at angle ``theta`` and ``s`` from the middle.

        ``(P0 + s P1 + s^2 P2)`` summed over the harmonics ``exp(i k N_s theta)``, on all the
        modes (complex, 2n): the three terms in one product.  For a ramp's segment only
        (:meth:`RigSimulator._switch` re-expresses the state between two segments of one
        band on their shared modes with it).
        """
        ph = np.exp(1j * self.orders * theta)
        weights = np.concatenate([ph, s * ph, (s * s) * ph])
        return weights @ self.modal_terms.reshape(-1, self.modal_terms.shape[2])

    def particular_rows(self, theta: np.ndarray) -> np.ndarray:
        """Return the healthy periodic outputs then curvatures at angles ``theta``, (rows, N).

        At a constant speed only: a ramp's segments are stepped by the crack kernel, which
        sums the slope and curvature terms itself.
        """
        if self.modal_slope is not None:
            raise ValueError('particular_rows is for a constant speed (a ramp is stepped)')
        return _real_rows(self.row_phasors, _harmonic_phasors(self.vane_count, theta,
                                                              len(self.orders)))


def _real_rows(row_phasors: np.ndarray, ph: np.ndarray) -> np.ndarray:
    """Return ``Re(row_phasors @ ph)``: rows (R, K) of harmonic phasors at angles (K, N)."""
    # two real products: much faster than one complex one here; einsum, not BLAS: the sum
    # over harmonics is then done in one order whatever the number of columns, so the
    # stream does not depend on how it is cut into blocks (BLAS kernels change their
    # summation order with the matrix shape)
    return (np.einsum('rk,kn->rn', row_phasors.real, ph.real)
            - np.einsum('rk,kn->rn', row_phasors.imag, ph.imag))


def split_ri(a: np.ndarray) -> np.ndarray:
    """Return complex ``a`` (..., n) as float rows ``[real, imag]``, shape (..., 2, n)."""
    # two copies into one buffer: 4x faster than np.stack, which a ramp's segment calls 8 times
    out = np.empty(a.shape[:-1] + (2, a.shape[-1]))
    out[..., 0, :] = a.real
    out[..., 1, :] = a.imag
    return out


def _harmonic_phasors(vane_count: int, theta: np.ndarray, count: int) -> np.ndarray:
    """Return ``exp(1j k N_s theta)`` for ``k = 0 .. count-1``, shape (count, N).

    Powers of one exponential: several times faster than ``count`` complex exponentials.
    """
    base = np.exp(1j * vane_count * np.asarray(theta))
    ph = np.empty((count, base.size), dtype=complex)
    ph[0] = 1.0
    for k in range(1, count):
        np.multiply(ph[k - 1], base, out=ph[k])
    return ph


@dataclasses.dataclass(frozen=True)
class _Projected:
    """Output rows, loads and crack operands on one set of modes (:meth:`_RotorCache.projected`).

    ``aero`` (K+1, 2n) are the aerodynamic load phasors; ``unbalance``, ``inertial`` and
    ``tangential`` (2n) the unit unbalance, the inertial load per unit angular acceleration
    and the unbalance's tangential load; ``c_kappa_modal`` (nc, 2n) and ``crack_input``
    (nc of 2n) the cracks' curvature rows and force inputs, ``crack_stiffness`` their k_c.
    """

    c_out_modal: np.ndarray
    aero: np.ndarray
    unbalance: np.ndarray
    inertial: np.ndarray
    tangential: np.ndarray
    c_kappa_modal: np.ndarray
    crack_input: list
    crack_stiffness: list


class _NotConverged(Exception):
    """A band's periodic response did not converge: the segment takes its own modes."""


class _RotorCache:
    """What a segment needs that does not depend on the speed, once per rotor.

    The crack's open stiffness (a Gauss-Legendre integral), the open-crack check (an
    eigenvalue problem), the output and crack rows, ``M^-1`` and the load phasors are the
    same at every speed; a speed ramp builds a segment per tick, so they are computed once
    per structural config (one :class:`~.rotor.Rotor`) and reused.  The modal decomposition
    of the last speeds is kept too (the same speed recurs at a scenario's step and back).
    """

    _MODES_KEPT = 4

    def __init__(self, rotor: Rotor) -> None:
        self._rotor = rotor
        n = rotor.n_dof
        self.c_out = np.zeros((4, 2 * n))
        self.c_out[0:2, :n] = rotor.probe_rows
        self.c_out[2, :n] = rotor.torsion_row
        self.c_out[3, n:] = rotor.torsion_row
        self._modes: dict[float, tuple] = {}
        self._bands: dict[float, _SpeedBand] = {}
        self._aero: dict[tuple, np.ndarray] = {}
        self._cracks: dict[tuple, tuple] = {}
        self._projected: tuple | None = None    # modes, key, _Projected of the last segment
        self._kept: tuple | None = None         # modes, _Projected, keep, weights, result
        self._speed_matrices: tuple | None = None
        self.interval_maps: dict = {}   # ramp_interval's bounds, per load set

    def modes(self, omega: float):
        """Return ``lam, vec, vec^-1, M^-1`` of Eq. 12's state matrix at ``omega`` (rad/s)."""
        hit = self._modes.get(omega)
        if hit is None:
            a, m_inv = self._rotor.state_matrix(omega)
            lam, vec = np.linalg.eig(a)
            hit = (lam, vec, np.linalg.inv(vec), m_inv)
            if len(self._modes) >= self._MODES_KEPT:
                self._modes.pop(next(iter(self._modes)))
            self._modes[omega] = hit
        return hit

    def speed_derivative(self, omega: float, m_inv: np.ndarray) -> np.ndarray:
        """Return ``dA/dOmega = A_1 + 2 Omega A_2`` of the state matrix at ``omega`` (rad/s)."""
        if self._speed_matrices is None:
            self._speed_matrices = _speed_matrices(self._rotor, m_inv)
        a1, a2 = self._speed_matrices
        return a1 + 2.0 * omega * a2

    def band(self, omega: float):
        """Return the :class:`_SpeedBand` that holds ``omega`` (rad/s), or None."""
        width = rpm_to_rad_s(RAMP_BAND_RPM)
        if width <= 0:
            return None
        centre = width * round(omega / width)
        band = self._bands.get(centre)
        if band is None:
            band = _SpeedBand(self._rotor, centre, *self.modes(centre))
            if len(self._bands) >= self._MODES_KEPT:
                self._bands.pop(next(iter(self._bands)))
            self._bands[centre] = band
        return band

    def projected(self, vec: np.ndarray, vec_inv: np.ndarray, m_inv: np.ndarray,
                  cfg: RigConfig, cracks: list, remember: bool = True) -> '_Projected':
        """Return the rows and loads of ``cfg`` on the modes ``vec`` (kept for the last modes).

        A ramp's segments share their band's modes, so these products are made once per
        band instead of once per segment.  ``remember`` False leaves the kept ones alone
        (:mod:`.ramp_interval` looks a band ahead of the segments).
        """
        key = (self.aero_key(cfg), tuple(cracks), cfg.poisson_ratio)
        hit = self._projected
        if hit is not None and hit[0] is vec and hit[1] == key:
            return hit[2]
        n = self._rotor.n_dof
        rotor = self._rotor

        def modal(force: np.ndarray) -> np.ndarray:     # generalised force(s) (..., n)
            b_f = np.zeros(force.shape[:-1] + (2 * n,), dtype=complex)
            b_f[..., n:] = force @ m_inv.T
            return b_f @ vec_inv.T

        crack_rows = [self.crack(crack, cfg) for crack in cracks]
        proj = _Projected(
            c_out_modal=self.c_out @ vec, aero=modal(self.aero_forces(cfg)),
            unbalance=modal(rotor.unbalance_shape), inertial=modal(rotor.inertial_shape),
            tangential=modal(rotor.unbalance_tangential_shape),
            c_kappa_modal=np.array([c_state @ vec for c_state, _, _ in crack_rows],
                                   dtype=complex).reshape(len(cracks), 2 * n),
            crack_input=[vec_inv @ b_u for _, b_u, _ in crack_rows],
            crack_stiffness=[kc for _, _, kc in crack_rows])
        if remember:
            self._projected = (vec, key, proj)
        return proj

    def kept(self, vec: np.ndarray, vec_inv: np.ndarray, keep: np.ndarray,
             weight: np.ndarray, proj: '_Projected') -> tuple:
        """Return the kept modes' columns and rows (kept for the last modes and weights).

        ``keep`` (2n) marks one mode of each conjugate pair and the real modes, ``weight``
        their weights (2 and 1).  Returns the kept columns, the weights, ``vec^-1`` on them,
        ``vec`` on them weighted, the output and crack curvature rows weighted, the two as
        ``[re, im]``, and the rows on all modes (outputs, then curvatures).  A ramp's
        segments share their band's modes: ~15 array operations fewer per update.
        """
        hit = self._kept
        if (hit is not None and hit[0] is vec and hit[1] is proj
                and np.array_equal(hit[2], keep) and np.array_equal(hit[3], weight)):
            return hit[4]
        c_out = proj.c_out_modal[:, keep] * weight
        c_kappa = proj.c_kappa_modal[:, keep] * weight
        result = (np.flatnonzero(keep), weight, vec_inv[keep], vec[:, keep] * weight, c_out,
                  c_kappa, split_ri(c_out), split_ri(c_kappa),
                  np.vstack([proj.c_out_modal, proj.c_kappa_modal]))
        self._kept = (vec, proj, keep, weight, result)
        return result

    def aero_key(self, cfg: RigConfig) -> tuple:
        """Return what the aerodynamic load phasors of ``cfg`` depend on."""
        return (cfg.vane_count, cfg.steady_aero_load if cfg.aero_enabled else 0.0,
                cfg.aero_pulse_width, cfg.aero_harmonics, cfg.aero_wake_depth,
                cfg.aero_paper_pulse)

    def aero_forces(self, cfg: RigConfig) -> np.ndarray:
        """Return a fresh copy of the aerodynamic load phasors ``F_k`` (K+1, n) of ``cfg``."""
        key = self.aero_key(cfg)
        forces = self._aero.get(key)
        if forces is None:
            blade_angles = np.array([b.angle for b in self._rotor.blades])
            forces = AeroLoad(*key).complex_amplitudes(blade_angles, self._rotor.aero_shapes)
            self._aero[key] = forces
        return forces.copy()

    def crack(self, crack: BreathingCrack, cfg: RigConfig):
        """Return the crack's curvature row on the state, its force input and ``k_c``.

        Raises ConfigError (once per crack) if the open crack takes too much stiffness.
        """
        key = (crack, cfg.poisson_ratio)
        hit = self._cracks.get(key)
        if hit is None:
            rotor = self._rotor
            n = rotor.n_dof
            blade = rotor.blades[crack.blade]
            row = rotor.curvature_row(crack.blade, crack.position * blade.length)
            ei = blade.bending_rigidity
            kc = crack.open_stiffness(ei, blade.thickness, cfg.poisson_ratio)
            _check_open_crack(rotor, crack, row, ei ** 2 / kc, cfg)
            _, m_inv = rotor.state_matrix(0.0)
            hit = (np.concatenate([row, np.zeros(n)]),
                   np.concatenate([np.zeros(n), m_inv @ (ei ** 2 * row)]), kc)
            self._cracks[key] = hit
        return hit


class _SpeedBand:
    """Eq. 12 near a speed ``Omega_r`` as an exact function of ``delta = Omega - Omega_r``.

    ``A(Omega) = A_0 + Omega A_1 + Omega^2 A_2`` (:meth:`~.rotor.Rotor.matrices`: ``K_c``
    and spin softening ~ Omega^2, Coriolis/gyroscopic and the circulatory term ~ Omega), so
    on the modes ``V, W = V^-1`` of ``A(Omega_r)`` it is exactly ``Lambda + N(delta)``,
    ``N = delta P_1 + delta^2 P_2``, ``P_1 = W (A_1 + 2 Omega_r A_2) V``, ``P_2 = W A_2 V``
    (one eigen-analysis per band, doc/model.md section 6):

    * the periodic response ``(i k N_s Omega - Lambda - N)^-1 W B F_k`` is solved on that
      full matrix by a fixed-point iteration on its diagonal (converged to
      :data:`RAMP_PERIODIC_TOL`, else the caller takes the speed's own modes);
    * the free modes keep ``V, W``; their eigenvalues move to second order,
      ``lambda_i + delta P1_ii + delta^2 (P2_ii + sum_j P1_ij P1_ji / (lambda_i - lambda_j))``.
    """

    def __init__(self, rotor: Rotor, omega_r: float, lam: np.ndarray, vec: np.ndarray,
                 vec_inv: np.ndarray, m_inv: np.ndarray) -> None:
        a1, a2 = _speed_matrices(rotor, m_inv)
        p1 = vec_inv @ (a1 + 2.0 * omega_r * a2) @ vec
        p2 = vec_inv @ a2 @ vec
        self._p1, self._p2 = p1, p2
        self.omega_r, self.vec, self.vec_inv, self.m_inv = omega_r, vec, vec_inv, m_inv
        self._lam, self._d1, self._d2 = lam, np.diag(p1).copy(), np.diag(p2).copy()
        self._off1 = p1 - np.diag(self._d1)
        self._off2 = p2 - np.diag(self._d2)
        # the coupling's row sums |N_ij| <= |delta| |P1_ij| + delta^2 |P2_ij| off the
        # diagonal: a bound of the iteration's contraction without a 2n x 2n pass per update
        self._off1_sum = np.abs(self._off1).sum(axis=1)
        self._off2_sum = np.abs(self._off2).sum(axis=1)
        gap = lam[:, None] - lam[None, :]
        # degenerate pairs (identical blades): no second-order term between them
        gap[np.abs(gap) <= 1e-9 * np.abs(lam).max()] = np.inf
        self._shift2 = np.sum(self._off1 * self._off1.T / gap, axis=1)
        # the conjugate partner of each mode (LAPACK returns a complex pair as consecutive
        # columns, the one with the positive imaginary part first, exactly conjugate
        # vectors), or None if the modes are not in that form: a real state's modal
        # coordinates are then conjugate pairs, W x = (a + conj(a[partner])) / 2 for
        # x = Re(V a), without forming x (RigSimulator._switch)
        self.partner = _conjugate_partners(lam, vec)
        self._operator: tuple | None = None   # (speed, orders), coupling^T, resolvent, bound

    def speed_derivative(self, omega: float) -> np.ndarray:
        """Return ``W dA/dOmega V`` at ``omega`` (rad/s): ``P_1 + 2 delta P_2``, exactly."""
        return self._p1 + 2.0 * (omega - self.omega_r) * self._p2

    def eigenvalues(self, omega: float) -> np.ndarray:
        """Return the eigenvalues (1/s) at ``omega`` (rad/s), to second order in delta."""
        d = omega - self.omega_r
        return self._lam + d * self._d1 + d * d * (self._d2 + self._shift2)

    def eigenvalue_rates(self, omega: float) -> np.ndarray:
        """Return ``d lambda / d Omega`` (1) at ``omega`` (rad/s), of :meth:`eigenvalues`."""
        return self._d1 + 2.0 * (omega - self.omega_r) * (self._d2 + self._shift2)

    def periodic(self, omega: float, orders: np.ndarray, modal_f: np.ndarray,
                 scale: float = 0.0):
        """Return the modal periodic response to the loads ``modal_f`` (K+1, 2n), or None.

        Converged when the error left is at most :data:`RAMP_PERIODIC_TOL` times the largest
        value of the first iterate or ``scale`` (whichever is larger: a small correction need
        not be resolved beyond what it adds to the response); None if not converged.  The
        error is bounded by the last change times ``rho / (1 - rho)``, ``rho`` a bound of the
        iteration's contraction (its max-norm, typically 0.03): this saves the iteration
        that only confirmed convergence (12 -> 7 per ramp update).
        """
        key = (omega, orders.tobytes())
        if self._operator is None or self._operator[0] != key:
            # a ramp's segment solves five times at one speed (doc/model.md section 6)
            d = omega - self.omega_r
            coupling = self._off1 * d
            coupling += self._off2 * (d * d)
            coupling_t = coupling.T
            resolvent = 1.0 / (1j * omega * orders[:, None]
                               - (self._lam + d * self._d1 + d * d * self._d2)[None, :])
            # |(x C^T) r|_max <= rho |x|_max per harmonic (C's row sums bounded by the
            # band's, the triangle inequality: at most a few 1e-3 above the exact sums)
            rho = float((np.abs(resolvent) * (abs(d) * self._off1_sum
                                              + d * d * self._off2_sum)).max())
            self._operator = (key, coupling_t, resolvent,
                              rho / (1.0 - rho) if rho < 0.5 else 1.0)
        _, coupling_t, resolvent, bound = self._operator
        out = modal_f * resolvent
        limit = RAMP_PERIODIC_TOL * max(np.abs(out).max(), scale)
        for _ in range(RAMP_PERIODIC_ITERATIONS):
            new = out @ coupling_t
            new += modal_f
            new *= resolvent
            out -= new
            change = np.abs(out).max()
            out = new
            if change * bound <= limit:
                return out
        return None


def _conjugate_partners(lam: np.ndarray, vec: np.ndarray) -> np.ndarray | None:
    """Return the index of each mode's conjugate partner, or None (see _SpeedBand)."""
    partner = np.arange(len(lam))
    i = 0
    while i < len(lam):
        if lam[i].imag == 0.0:
            if np.any(vec[:, i].imag != 0.0):
                return None
            i += 1
            continue
        if (i + 1 >= len(lam) or lam[i].imag < 0.0 or lam[i + 1] != np.conj(lam[i])
                or not np.array_equal(vec[:, i + 1], np.conj(vec[:, i]))):
            return None
        partner[i], partner[i + 1] = i + 1, i
        i += 2
    return partner


def _speed_matrices(rotor: Rotor, m_inv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``A_1, A_2`` of Eq. 12's ``A(Omega) = A_0 + Omega A_1 + Omega^2 A_2``."""
    n = rotor.n_dof
    a1 = np.zeros((2 * n, 2 * n))
    a1[n:, :n] = -m_inv @ (rotor.C_stationary @ rotor.J)
    a1[n:, n:] = -m_inv @ rotor.G
    a2 = np.zeros((2 * n, 2 * n))
    a2[n:, :n] = -m_inv @ rotor.Kc
    return a1, a2


_CACHES: 'weakref.WeakKeyDictionary[Rotor, _RotorCache]' = weakref.WeakKeyDictionary()


def _cache_of(rotor: Rotor) -> _RotorCache:
    cache = _CACHES.get(rotor)
    if cache is None:
        cache = _CACHES[rotor] = _RotorCache(rotor)
    return cache


def _check_open_crack(rotor: Rotor, crack: BreathingCrack, row: np.ndarray, drop: float,
                      cfg: RigConfig) -> None:
    sl = rotor.blade_slices[crack.blade]
    k_open = rotor.Ke[sl, sl] - drop * np.outer(row[sl], row[sl])
    if np.linalg.eigvalsh(k_open).min() <= 0.05 * np.linalg.eigvalsh(rotor.Ke[sl, sl]).min():
        raise ConfigError(
            f'crack_depth_ratio={cfg.crack_depth_ratio!r} is out of range for '
            f'crack_position={cfg.crack_position!r}: the open crack would take more than 95 % '
            'of the blade stiffness (Eq. 14 is a small-compliance model); use a shallower or '
            'more outboard crack')
