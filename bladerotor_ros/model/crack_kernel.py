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
"""The compiled loop of the stepper: the breathing crack on the modal system (doc/model.md 6).

:func:`crack_kernel` advances the modal coordinates of :mod:`.simulation` sample by sample
with the crack force of Eqs. 14-15 fed back through the curvature.  It is hand-written (numba)
because nothing in numpy/scipy does a nonlinear feedback per sub-step; benchmarks/bench_physics.py
measures what it earns (crack at the defaults, CPU time, interleaved runs on the loaded
machine, 17 Dec: 75x real time with the first kernel, 214x with this one; with numba blocked
0.33x).  Without numba the same functions run as plain Python.

Determinism: every sum runs in an order fixed by the code and the array sizes, never by the
data or by where a block starts, so the stream does not depend on how it is cut into blocks.

The loops called from Python release the interpreter lock (``nogil=True``, also those of
:mod:`.btt_kernel`): ``bladerotor simulate`` writes, measures and solves the blade tip timing
of one block in a second thread while the next block is stepped (:mod:`..apps.cli`).
"""

import math

import numpy as np

from . import btt_kernel
from .btt_kernel import solve_ready
from .jit import drop_stale_cache, HAVE_NUMBA, njit

__all__ = ['HAVE_NUMBA', 'PHASOR_ANCHOR_SUBSTEPS', 'crack_force', 'crack_kernel', 'modal_rows']


#: Gauss-Legendre nodes and weights on [0, 1] for :func:`_closing_integral`.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W


@njit(cache=True, nogil=True)
def _closing_integral(xi_end, m):  # pragma: no cover - compiled
    """Return ``int_{xi_end}^1 xi^3 / (xi + m)^2 d xi`` (``0 <= xi_end <= 1``, ``m > -xi_end``).

    The crack force over the curvatures where it closes, in the open fraction
    (``s = c / (d xi + y_tip)``, ``m = y_tip / d``).  Exact in closed form, whose terms cancel
    for a shallow crack (large ``m``: they grow as ``m^3``); there, 12-point Gauss-Legendre
    (the integrand's pole at ``-m`` is far from ``[0, 1]``: error < 1e-15 for ``m >= 1``).
    """
    if m >= 1.0:
        total = 0.0
        half = 1.0 - xi_end
        for k in range(_GL_X.size):
            x = xi_end + half * _GL_X[k]
            total += _GL_W[k] * x ** 3 / (x + m) ** 2
        return half * total
    # xi^3 = (xi + m)^2 (xi - 2 m) + 3 m^2 (xi + m) - m^3
    return (0.5 * (1.0 - xi_end * xi_end) - 2.0 * m * (1.0 - xi_end)
            + 3.0 * m * m * math.log((1.0 + m) / (xi_end + m))
            + m ** 3 * (1.0 / (1.0 + m) - 1.0 / (xi_end + m)))


@njit(cache=True, nogil=True)
def crack_force(kappa, kc_inv, sigma_d, e_mod, top, tip):  # pragma: no cover - compiled
    """Return the crack force factor ``F``, open fraction ``xi`` and ``dF/dkappa = xi^3 / k_c``.

    Eq. 15's ``K_crack = k_c / xi^3`` is the crack's incremental stiffness at the present
    opening, so ``F(kappa) = int_0^kappa xi(s)^3 ds / k_c`` (``xi`` of the curvature ``s``,
    doc/model.md section 5): exact, with ``xi = (c / s - tip) / depth`` between the curvatures
    at which the crack starts and ends closing (``c = sigma_d / E``), and its mirror for
    cracks deeper than mid-section bent the other way.  ``dF/dkappa`` (>= 0) is for the
    Newton iteration of :func:`crack_kernel`.
    """
    depth = top - tip
    if depth <= 0.0:      # shallower than the round-off of the thickness: no crack at all
        return 0.0, 0.0, 0.0
    c = sigma_d / e_mod   # the curvature c / y at which the stress at y is zero
    if kappa == 0.0:
        xi = 1.0 if c > 0.0 else 0.0
        return 0.0, xi, xi ** 3 * kc_inv
    if c <= 0.0:          # no centrifugal stress: open on one side of zero, closed on the other
        if kappa > 0.0:
            xi = min(max(-tip / depth, 0.0), 1.0)
        else:
            xi = min(max(top / depth, 0.0), 1.0)
        return xi ** 3 * kappa * kc_inv, xi, xi ** 3 * kc_inv
    b = c / depth
    if kappa > 0.0:
        k_open = c / top                      # fully open up to here
        if kappa <= k_open:
            return kappa * kc_inv, 1.0, kc_inv
        m = tip / depth
        xi = max(b / kappa - m, 0.0)          # 0 (closed) beyond c / tip
        return (k_open + b * _closing_integral(xi, m)) * kc_inv, xi, xi ** 3 * kc_inv
    if tip >= 0.0 or kappa >= c / tip:        # bent to open the cracked face: fully open
        return kappa * kc_inv, 1.0, kc_inv
    # a crack past mid-section bent to close it: open above y0 = c / kappa (< 0), so
    # xi = (top - c / kappa) / depth, and by s = c / (top - d xi) the force over
    # [c / tip, kappa] is -b int_{xi}^{1} xi^3 / (xi - top / d)^2 (no cancellation: m < 0)
    k_open = c / tip
    xi = top / depth - b / kappa
    return (k_open - b * _closing_integral(xi, -top / depth)) * kc_inv, xi, xi ** 3 * kc_inv


@njit(cache=True, nogil=True, fastmath={'reassoc'})
def _real_dot(a, z):  # pragma: no cover - compiled
    """Return ``Re(a . z)`` for complex vectors stored as rows ``[real, imag]``, shape (2, n).

    ``reassoc`` (only that fastmath flag: no ``nnan``/``ninf``, so non-finite states still
    propagate to the stepper's check) lets LLVM sum in SIMD lanes, several independent
    partial sums instead of one chain of dependent additions.  The order of the sum is then
    fixed by the compiled code and ``n``, not by the data or the block, so the stream stays
    deterministic and independent of block cuts on a machine; a CPU with other vector widths
    may round differently (numba's cache is per CPU).
    """
    acc = 0.0
    ar, ai, zr, zi = a[0], a[1], z[0], z[1]
    for s in range(zr.shape[0]):
        acc += ar[s] * zr[s] - ai[s] * zi[s]
    return acc


#: Sub-steps between exact evaluations of the shaft-angle phasors in the crack kernel (in
#: between they are advanced by one complex product, error ~ this many round-offs).
PHASOR_ANCHOR_SUBSTEPS = 32


@njit(cache=True, nogil=True)
def _angle_phasors(q, theta0, omega0, alpha, h, multiple):  # pragma: no cover - compiled
    """Return ``exp(i m theta_q)`` and ``exp(i m (theta_{q+1} - theta_q))`` as 4 floats.

    ``theta_q = theta0 + (omega0 + alpha tau / 2) tau`` at ``tau = q h`` (rad), ``m`` =
    ``multiple``.
    """
    tau = q * h
    theta = multiple * (theta0 + (omega0 + 0.5 * alpha * tau) * tau)
    delta = multiple * h * (omega0 + alpha * h * (q + 0.5))
    return math.cos(theta), math.sin(theta), math.cos(delta), math.sin(delta)


@njit(cache=True, inline='always')  # an inlined loop: no call per sub-step
def _powers(c, s, out):  # pragma: no cover - compiled
    """Set ``out[:, k]`` to ``[Re, Im] (c + i s)^k`` for ``k = 0 .. K-1`` (products)."""
    out[0, 0], out[1, 0] = 1.0, 0.0
    for k in range(1, out.shape[1]):
        out[0, k] = out[0, k - 1] * c - out[1, k - 1] * s
        out[1, k] = out[0, k - 1] * s + out[1, k - 1] * c


@njit(cache=True, inline='always')  # an inlined loop: no call per sub-step
def _advance(ph, ratio, chirp):  # pragma: no cover - compiled
    """One sub-step of phasors ``[Re, Im]`` (2, K): ``ph *= ratio``, ``ratio *= chirp``."""
    for k in range(ph.shape[1]):
        pr, pi, rr, ri = ph[0, k], ph[1, k], ratio[0, k], ratio[1, k]
        ph[0, k], ph[1, k] = pr * rr - pi * ri, pr * ri + pi * rr
        ratio[0, k] = rr * chirp[0, k] - ri * chirp[1, k]
        ratio[1, k] = rr * chirp[1, k] + ri * chirp[0, k]


@njit(cache=True, nogil=True)
def _phasors_at(q, theta0, omega0, alpha, h, vane_count, frame, harm):  # pragma: no cover
    """Set the phasors ``[Re, Im]`` at sub-step ``q`` (see :func:`_angle_phasors`).

    ``frame[0]`` (2, 1) is ``exp(i theta_q)``, ``harm[0]`` (2, K) holds the load harmonics
    ``exp(i k N_s theta_q)``; ``frame[1]``, ``harm[1]`` their change over the sub-step.
    """
    c, s, dc, ds = _angle_phasors(q, theta0, omega0, alpha, h, 1.0)
    frame[0, 0, 0], frame[0, 1, 0], frame[1, 0, 0], frame[1, 1, 0] = c, s, dc, ds
    c, s, dc, ds = _angle_phasors(q, theta0, omega0, alpha, h, float(vane_count))
    _powers(c, s, harm[0])
    _powers(dc, ds, harm[1])


@njit(cache=True, nogil=True)
def modal_rows(z0, lam_h, rows, k0, out):  # pragma: no cover - compiled
    """Set ``out[r, j] = Re(sum_m rows[r, m] z0[m] exp(lam_h[m] (k0 + j)))`` (free modes).

    The rows of the modal deviation of a healthy segment, ``z0`` at its start, sample
    ``k0 + j`` of it: ``exp`` exactly at every :data:`PHASOR_ANCHOR_SUBSTEPS`-th sample of
    the segment, one complex product per mode in between, so a value does not depend on
    where a block starts.  Hand-written because ``z0 * e ** k`` costs a complex power per
    mode and sample (24 ms per 1000 samples of a ramp, benchmarks/bench_physics.py).
    """
    n_modes = z0.shape[0]
    step = np.exp(lam_h)
    w = np.empty(n_modes, dtype=np.complex128)
    anchor = k0 - k0 % PHASOR_ANCHOR_SUBSTEPS
    for m in range(n_modes):
        w[m] = z0[m] * np.exp(lam_h[m] * anchor)
    for k in range(anchor, k0):
        for m in range(n_modes):
            w[m] *= step[m]
    for j in range(out.shape[1]):
        k = k0 + j
        if j > 0:
            if k % PHASOR_ANCHOR_SUBSTEPS == 0:
                for m in range(n_modes):
                    w[m] = z0[m] * np.exp(lam_h[m] * k)
            else:
                for m in range(n_modes):
                    w[m] *= step[m]
        for r in range(rows.shape[0]):
            acc = 0.0
            for m in range(n_modes):
                acc += rows[r, m].real * w[m].real - rows[r, m].imag * w[m].imag
            out[r, j] = acc


@njit(cache=True, nogil=True)
def crack_kernel(z, u, u_valid, e, w_a, w_b, gamma, beta, c_kappa, c_kappa_e, c_out,
                  p_kappa, p_out, p_kappa_slope, p_out_slope, p_kappa_curv, p_out_curv, angle,
                  q0, vane_count, kc_inv,
                  sigma_d, e_mod, top, tip, substeps, out, open_sum, record,
                  z_record, btt):  # pragma: no cover - compiled
    """Advance the modal state over ``len(out)`` samples with the breathing-crack feedback.

    Exponential integrator with the crack force interpolated linearly over each sub-step
    (implicit in the end value, solved by Newton's iteration on each crack's own force,
    Jacobi between cracks).  Complex vectors are stored as ``[real, imag]`` rows:
    ``z`` (2, n), ``e`` (2, n), ``w_a``, ``w_b``, ``c_kappa``, ``c_kappa_e`` (nc, 2, n),
    ``c_out`` (4, 2, n); ``c_kappa_e = c_kappa * e`` and ``gamma = Re(c_kappa . w_a)``
    give the predicted curvature ``Re(c_kappa . (e z + w_a u))`` without forming it.
    The periodic part of the curvatures and outputs is summed from the harmonic phasors
    ``p_kappa`` (nc, 2, K), ``p_out`` (4, 2, K) at the sub-step's angle, plus during a ramp
    ``s`` times ``p_kappa_slope``, ``p_out_slope`` and ``s^2`` times ``p_kappa_curv``,
    ``p_out_curv`` (the ramp's terms, :class:`.Segment`), ``s`` the time from the segment's
    middle; ``angle`` holds ``theta0, omega0, alpha, h``
    of :func:`_angle_phasors` and ``t_mid`` (s), ``q0`` the first sub-step's index from the
    segment start.  Fills ``out[:, :4]`` (x, y in the fixed frame, torsion,
    its rate), and ``z_record[i % len(z_record)]`` with ``z`` at sample ``record[i]`` (sorted
    offsets into ``out``): the blade tip timing's states (:mod:`.btt`), a ring that its
    arrivals are solved from as the samples come, every ``btt``'s batch of records
    (:func:`.btt_kernel.solve_ready`, ``btt`` its arguments: :meth:`.btt.BttSensor.kernel_args`).
    """
    n_states = z.shape[1]
    nc = kc_inv.shape[0]
    zr, zi, er, ei = z[0], z[1], e[0], e[1]
    theta0, omega0, alpha, h, t_mid = angle[0], angle[1], angle[2], angle[3], angle[4]
    ramp = alpha != 0.0
    # shaft-angle phasors [value, change per sub-step, change of the change]: the frame
    # rotation exp(i theta) and the load harmonics exp(i k N_s theta); exact at every
    # PHASOR_ANCHOR_SUBSTEPS-th sub-step of the segment and advanced by products in between:
    # the same values whatever sub-step a call starts at
    spacing = PHASOR_ANCHOR_SUBSTEPS
    frame = np.empty((3, 2, 1))
    harm_all = np.empty((3, 2, p_kappa.shape[2]))
    dd = alpha * h * h                     # the ratio's change per sub-step (speed ramp)
    frame[2, 0, 0], frame[2, 1, 0] = math.cos(dd), math.sin(dd)
    _powers(math.cos(vane_count * dd), math.sin(vane_count * dd), harm_all[2])
    q = q0 - q0 % spacing
    _phasors_at(q, theta0, omega0, alpha, h, vane_count, frame, harm_all)
    while q < q0:
        _advance(frame[0], frame[1], frame[2])
        _advance(harm_all[0], harm_all[1], harm_all[2])
        q += 1
    harm = harm_all[0]
    # during a ramp the centrifugal stress ~ Omega^2 at the sub-step's speed (the segment's
    # sigma_d is its mid speed's): held, it put a sawtooth into the cracked blade's static
    # deflection over each update (the stress moves the crack's opening: -0.23 um per +2 %
    # at 3100 rpm; +-250 nm over a 60 rpm update, +-45 nm over 15 rpm)
    sig = sigma_d.copy()
    omega_mid = omega0 + alpha * t_mid
    if not u_valid:
        for j in range(nc):
            kappa = _real_dot(p_kappa[j], harm) + _real_dot(c_kappa[j], z)
            if ramp:
                s_mid = q * h - t_mid
                kappa += s_mid * (_real_dot(p_kappa_slope[j], harm)
                                  + s_mid * _real_dot(p_kappa_curv[j], harm))
                ratio = (omega0 + alpha * (q * h)) / omega_mid
                sig[j] = sigma_d[j] * (ratio * ratio)
            u[j], _, _ = crack_force(kappa, kc_inv[j], sig[j], e_mod[j], top[j], tip[j])
    # the closing branch of crack 0's force (crack_force, kappa > 0): xi = b / kappa - m
    # between k_open and k_shut, where F is smooth (its Newton error bound holds)
    # (crack_force's closed form there if m < 1, _closing_integral; its constants here)
    smooth = closed_0 = False
    b_0 = m_0 = k_open_0 = k_shut_0 = m1_0 = m2_0 = m3_0 = inv_m1_0 = kc_0 = 0.0
    if nc == 1 and top[0] - tip[0] > 0.0 and sigma_d[0] / e_mod[0] > 0.0 and tip[0] > 0.0:
        c_0 = sigma_d[0] / e_mod[0]
        b_0, m_0 = c_0 / (top[0] - tip[0]), tip[0] / (top[0] - tip[0])
        k_open_0, k_shut_0 = c_0 / top[0], c_0 / tip[0]
        m1_0, m2_0, m3_0 = 1.0 + m_0, 3.0 * m_0 * m_0, m_0 ** 3
        inv_m1_0, kc_0 = 1.0 / (1.0 + m_0), kc_inv[0]
        smooth, closed_0 = True, m_0 < 1.0
    smooth_0 = smooth
    alpha_k = np.zeros(nc)
    u_new = np.zeros(nc)
    u_try = np.zeros(nc)
    xi_new = np.zeros(nc)
    r = 0
    ring = z_record.shape[0]
    btt_has, btt_batch = btt[2], btt[21][3]
    for t in range(out.shape[0]):
        while r < record.shape[0] and record[r] == t:
            slot = r % ring
            z_record[slot, 0, :] = zr
            z_record[slot, 1, :] = zi
            r += 1
            if r % btt_batch == 0 or r == record.shape[0]:
                solve_ready(t + btt_has, z_record, btt)
        c1, s1 = frame[0, 0, 0], frame[0, 1, 0]
        xi_rot = _real_dot(p_out[0], harm) + _real_dot(c_out[0], z)
        eta_rot = _real_dot(p_out[1], harm) + _real_dot(c_out[1], z)
        tors = _real_dot(p_out[2], harm) + _real_dot(c_out[2], z)
        rate = _real_dot(p_out[3], harm) + _real_dot(c_out[3], z)
        if ramp:
            s_mid = q * h - t_mid
            xi_rot += s_mid * (_real_dot(p_out_slope[0], harm)
                               + s_mid * _real_dot(p_out_curv[0], harm))
            eta_rot += s_mid * (_real_dot(p_out_slope[1], harm)
                                + s_mid * _real_dot(p_out_curv[1], harm))
            tors += s_mid * (_real_dot(p_out_slope[2], harm)
                             + s_mid * _real_dot(p_out_curv[2], harm))
            rate += s_mid * (_real_dot(p_out_slope[3], harm)
                             + s_mid * _real_dot(p_out_curv[3], harm))
        out[t, 0] = c1 * xi_rot - s1 * eta_rot      # rotating frame -> fixed frame
        out[t, 1] = s1 * xi_rot + c1 * eta_rot
        out[t, 2] = tors
        out[t, 3] = rate
        for _ in range(substeps):
            q += 1
            if q % spacing == 0:
                _phasors_at(q, theta0, omega0, alpha, h, vane_count, frame, harm_all)
            else:
                _advance(frame[0], frame[1], frame[2])
                _advance(harm_all[0], harm_all[1], harm_all[2])
            if ramp and nc:
                ratio = (omega0 + alpha * (q * h)) / omega_mid
                for j in range(nc):
                    sig[j] = sigma_d[j] * (ratio * ratio)
                if smooth_0:
                    # crack 0's closing-branch constants at this stress (as above)
                    c_0 = sig[0] / e_mod[0]
                    smooth = c_0 > 0.0
                    b_0 = c_0 / (top[0] - tip[0])
                    k_open_0, k_shut_0 = c_0 / top[0], c_0 / tip[0]
            for j in range(nc):
                acc = _real_dot(p_kappa[j], harm) + _real_dot(c_kappa_e[j], z)
                if ramp:
                    s_mid = q * h - t_mid
                    acc += s_mid * (_real_dot(p_kappa_slope[j], harm)
                                    + s_mid * _real_dot(p_kappa_curv[j], harm))
                for k in range(nc):
                    acc += gamma[j, k] * u[k]
                alpha_k[j] = acc
                u_new[j] = u[j]
            if nc == 1:   # the usual case, on scalars
                b11, un, a0 = beta[0, 0], u_new[0], alpha_k[0]
                for _ in range(50):
                    kappa = a0 + b11 * un
                    if closed_0 and smooth and k_open_0 < kappa < k_shut_0:
                        # crack_force's closing branch, its constants hoisted out of the loop
                        # (the same operations on the same values: the same doubles)
                        xi = max(b_0 / kappa - m_0, 0.0)
                        integral = (0.5 * (1.0 - xi * xi) - 2.0 * m_0 * (1.0 - xi)
                                    + m2_0 * math.log(m1_0 / (xi + m_0))
                                    + m3_0 * (inv_m1_0 - 1.0 / (xi + m_0)))
                        force = (k_open_0 + b_0 * integral) * kc_0
                        slope = xi ** 3 * kc_0
                    else:
                        force, xi, slope = crack_force(kappa, kc_inv[0], sig[0], e_mod[0],
                                                       top[0], tip[0])
                    xi_new[0] = xi
                    denom = 1.0 - b11 * slope
                    step = force - un
                    u_try[0] = un + (step / denom if denom > 0.0 else step)
                    change = abs(u_try[0] - un)
                    if smooth and denom > 0.0 and 0.0 < xi < 1.0:
                        # Newton's next change is ~ |g'' / 2 g'| change^2 (g = u - F(a0 +
                        # b u), g'' = -b^2 F'', F'' = -3 xi^2 (xi + m) / (kappa k_c) on the
                        # closing branch): below round-off if the new iterate is on that
                        # branch too, so the step that would only confirm it is not taken
                        # (3 -> 2 evaluations of the crack force per sub-step; the result
                        # within 1 ulp of the confirmed one)
                        k_try = a0 + b11 * u_try[0]
                        curv = 3.0 * xi * xi * (xi + m_0) * kc_0       # kappa F'' (kappa > 0)
                        if k_open_0 < k_try < k_shut_0 and \
                                b11 * b11 * curv * change * change <= \
                                2.2e-16 * denom * abs(u_try[0]) * kappa:
                            un = u_try[0]
                            xi_new[0] = max(b_0 / k_try - m_0, 0.0)   # as crack_force's
                            break
                    un = u_try[0]
                    if change <= 1e-14 * max(abs(un), 1e-300):
                        break
                u_new[0] = un
            for _ in range(50 if nc > 1 else 0):
                change = 0.0
                scale = 1e-300
                for j in range(nc):
                    kappa = alpha_k[j]
                    for k in range(nc):
                        kappa += beta[j, k] * u_new[k]
                    force, xi_new[j], slope = crack_force(kappa, kc_inv[j], sig[j],
                                                           e_mod[j], top[j], tip[j])
                    # Newton on u - F(alpha + beta u); a plain fixed-point step where the
                    # feedback would make it non-monotone
                    denom = 1.0 - beta[j, j] * slope
                    step = force - u_new[j]
                    u_try[j] = u_new[j] + (step / denom if denom > 0.0 else step)
                    change = max(change, abs(u_try[j] - u_new[j]))
                    scale = max(scale, abs(u_try[j]))
                for j in range(nc):
                    u_new[j] = u_try[j]
                if change <= 1e-14 * scale:
                    break
            # z <- e z + w_a u + w_b u_new, one crack at a time (each loop vectorises)
            if nc == 0:   # a healthy ramp's segment: the free response, one product
                for s in range(n_states):
                    a = er[s] * zr[s] - ei[s] * zi[s]
                    zi[s] = er[s] * zi[s] + ei[s] * zr[s]
                    zr[s] = a
                continue
            for s in range(n_states):
                a = er[s] * zr[s] - ei[s] * zi[s]
                b = er[s] * zi[s] + ei[s] * zr[s]
                zr[s] = a + w_a[0, 0, s] * u[0] + w_b[0, 0, s] * u_new[0]
                zi[s] = b + w_a[0, 1, s] * u[0] + w_b[0, 1, s] * u_new[0]
            for j in range(1, nc):
                for s in range(n_states):
                    zr[s] += w_a[j, 0, s] * u[j] + w_b[j, 0, s] * u_new[j]
                    zi[s] += w_a[j, 1, s] * u[j] + w_b[j, 1, s] * u_new[j]
            for j in range(nc):
                u[j] = u_new[j]
                open_sum[j] += xi_new[j] / substeps


# crack_kernel calls btt_kernel.solve_ready: numba's cache would keep its old code after an
# edit of btt_kernel.py alone (jit.drop_stale_cache)
drop_stale_cache(crack_kernel, btt_kernel.__file__)
