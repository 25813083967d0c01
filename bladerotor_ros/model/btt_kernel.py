# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The compiled loops of the blade tip timing (:mod:`.btt`): search windows and arrivals.

Hand-written (numba, like :mod:`.crack_kernel`) because the work per arrival is a few small
dot products: as numpy calls the BTT cost 3-8x the stepper's own time (1 s and 10 ms blocks,
benchmarks/bench_physics.py, measured while writing this), compiled it is a fraction of it.
Without numba the same functions run as plain Python (same results, slower).

Layout: complex rows are stored as real arrays with a ``[real, imag]`` axis, ``(blade, row,
re/im, k)``; a blade's rows are the values of the P parts of :data:`.btt.PARTS`, then the
rate of their sum, then the rates of the parts (``R = 2 P + 1``).  The search for a crossing
evaluates the first ``P + 1`` rows only; the parts' rates are evaluated at the two samples
around a crossing, to interpolate the parts there (cubic Hermite, like the total).
"""

import math

import numpy as np

from .crack_kernel import njit

__all__ = ['angle_crossings', 'measure_events', 'plan_windows', 'rows_of_all', 'solve_arrivals',
           'split_crossings']

TWO_PI = 2.0 * math.pi


@njit(cache=True, inline='always')
def _first_above(a, x, strict):  # pragma: no cover - compiled
    """Return the first index i with ``a[i] > x`` (strict) or ``a[i] >= x`` (sorted a)."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] > x or (not strict and a[mid] == x):
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True)
def plan_windows(theta_e, targets, window, has, count):  # pragma: no cover - compiled
    """Return the search windows and the sample offsets whose state is needed.

    ``theta_e`` (n_e,) is the continuous shaft angle of the extended samples (the carried
    previous sample first when ``has`` is 1, then the ``count`` samples of the stretch),
    ``targets`` (B*P,) the angles ``psi_p - alpha_b`` in [0, 2 pi) at which an undeflected
    blade b passes probe p, ``window`` the half-width (rad) around each crossing.

    Returns ``(target, pair, lo, hi, offsets, row_of)``: per window its crossing angle
    (rad, continuous), its pair index ``b * P + p`` and its first and last extended sample;
    the sorted offsets (into the stretch) to evaluate, last sample included, and for each
    offset its row in that list (-1 where not needed).
    """
    n_e = theta_e.shape[0]
    need = np.zeros(count, np.bool_)
    need[count - 1] = True
    revs = int((theta_e[n_e - 1] - theta_e[0] + 2.0 * window) / TWO_PI) + 2
    cap = targets.shape[0] * revs
    w_target = np.empty(cap)
    w_pair = np.empty(cap, np.int64)
    w_lo = np.empty(cap, np.int64)
    w_hi = np.empty(cap, np.int64)
    nw = 0
    for i in range(targets.shape[0]):
        m = math.ceil((theta_e[0] - window - targets[i]) / TWO_PI)
        while True:
            t = targets[i] + TWO_PI * m
            if t - window > theta_e[n_e - 1]:
                break
            m += 1
            if t + window < theta_e[0]:
                continue
            lo = min(max(_first_above(theta_e, t - window, False) - 1, 0), n_e - 2)
            hi = min(max(_first_above(theta_e, t + window, True) - 1, 0), n_e - 2)
            w_target[nw], w_pair[nw], w_lo[nw], w_hi[nw] = t, i, lo, hi
            nw += 1
            for e in range(max(lo, has), hi + 2):
                need[e - has] = True
    row_of = np.full(count, -1, np.int64)
    offsets = np.empty(count, np.int64)
    k = 0
    for j in range(count):
        if need[j]:
            row_of[j] = k
            offsets[k] = j
            k += 1
    return w_target[:nw], w_pair[:nw], w_lo[:nw], w_hi[:nw], offsets[:k], row_of


@njit(cache=True, inline='always')
def _rows_at(b, e, theta_e, has, carry, p_rows, s_rows, c_rows,
             s0, h_s, m_rows, vane_count, z, row_of,
             use_z, ph,
             out, q0, q1):  # pragma: no cover - compiled
    """Set ``out[q0:q1]`` to blade ``b``'s rows at extended sample ``e`` (the carry at 0)."""
    if e < has:
        for q in range(q0, q1):
            out[q] = carry[b, q]
        return
    theta = vane_count * theta_e[e]
    c, s = math.cos(theta), math.sin(theta)
    ph[0, 0], ph[1, 0] = 1.0, 0.0
    for k in range(1, ph.shape[1]):
        ph[0, k] = ph[0, k - 1] * c - ph[1, k - 1] * s
        ph[1, k] = ph[0, k - 1] * s + ph[1, k - 1] * c
    row = row_of[e - has]
    n_k = ph.shape[1]
    n_z = z.shape[2]
    # during a ramp the periodic part is (P0 + s P1 + s^2 P2) exp(i k N_s theta), s from the
    # segment's middle (segment.modal_slope, modal_curvature): s_rows, c_rows hold P1's and
    # P2's rows, empty at a constant speed
    use_s = s_rows.shape[0] > 0
    s_e = s0 + (e - has) * h_s
    for q in range(q0, q1):
        acc = 0.0
        for k in range(n_k):
            acc += p_rows[b, q, 0, k] * ph[0, k] - p_rows[b, q, 1, k] * ph[1, k]
        if use_s:
            for k in range(n_k):
                acc += s_e * (s_rows[b, q, 0, k] * ph[0, k] - s_rows[b, q, 1, k] * ph[1, k]
                              + s_e * (c_rows[b, q, 0, k] * ph[0, k]
                                       - c_rows[b, q, 1, k] * ph[1, k]))
        if use_z:
            for k in range(n_z):
                acc += m_rows[b, q, 0, k] * z[row, 0, k] - m_rows[b, q, 1, k] * z[row, 1, k]
        out[q] = acc


@njit(cache=True, inline='always')
def _hermite_root(f0, f1, d0, d1):  # pragma: no cover - compiled
    """Return the root in [0, 1] of the cubic Hermite interpolant of ``f`` on one interval.

    ``f0, f1`` are the values at its ends, ``d0, d1`` the derivatives times the interval;
    Newton's iteration from the linear root, kept inside the interval.
    """
    span = f0 - f1
    tau = f0 / span if span != 0.0 else 0.5
    tau = min(max(tau, 0.0), 1.0)
    for _ in range(8):
        t2 = tau * tau
        t3 = t2 * tau
        p = ((2 * t3 - 3 * t2 + 1) * f0 + (t3 - 2 * t2 + tau) * d0
             + (3 * t2 - 2 * t3) * f1 + (t3 - t2) * d1)
        dp = (6 * t2 - 6 * tau) * span + (3 * t2 - 4 * tau + 1) * d0 + (3 * t2 - 2 * tau) * d1
        if dp == 0.0:
            break
        step = p / dp
        tau = min(max(tau - step, 0.0), 1.0)
        if abs(step) < 1e-15:
            break
    return tau


@njit(cache=True, inline='always')
def _f_at(b, e, target, theta_e, speed_e, has, carry, p_rows, s_rows, c_rows, s0, h_s, m_rows,
          vane_count, z, row_of,
          use_z, ph, out, radius, h):  # pragma: no cover - compiled
    """Return ``f`` and ``h df/dt`` at ``e``, the parts and the total rate put in ``out``."""
    n_parts = (out.shape[0] - 1) // 2
    _rows_at(b, e, theta_e, has, carry, p_rows, s_rows, c_rows,
             s0, h_s, m_rows, vane_count, z, row_of,
             use_z, ph, out,
             0, n_parts + 1)
    value = 0.0
    for q in range(n_parts):
        value += out[q]
    return (theta_e[e] + value / radius - target,
            h * (speed_e[e] + out[n_parts] / radius))


@njit(cache=True, fastmath={'reassoc'})  # the row sums in SIMD lanes (_rows_at is inlined)
def solve_arrivals(theta_e, speed_e, has, carry, w_target, w_pair, w_lo, w_hi, predicted,
                   p_count, radius, h, p_rows, s_rows, c_rows,
                   s0, h_s, m_rows, vane_count, z, row_of,
                   use_z
                   ):  # pragma: no cover - compiled
    """Return the crossings of the windows: ``(position, pair, total, parts, max_abs_m)``.

    A window holds one crossing of ``f = theta + s_b / R - target`` (one arrival per blade,
    probe and revolution).  The walk starts at the interval where the blade crosses if its
    displacement is ``predicted[pair]`` (m, its last one) and moves towards the sign change,
    so it usually evaluates two samples.  ``position`` is the extended sample index plus the
    fraction ``tau`` of the interval (cubic Hermite root), ``total`` (m) the seen
    displacement there, ``parts`` (N, P) its parts, each the cubic Hermite interpolant of its
    values and rates at the two samples (so they add up to ``total`` to the root's tolerance);
    ``max_abs_m`` the largest displacement evaluated.
    """
    n_rows = p_rows.shape[1]
    n_parts = (n_rows - 1) // 2
    nw = w_target.shape[0]
    position = np.empty(nw)
    pair = np.empty(nw, np.int64)
    total = np.empty(nw)
    parts = np.empty((nw, n_parts))
    ph = np.empty((2, p_rows.shape[3]))
    lo_rows = np.empty(n_rows)
    hi_rows = np.empty(n_rows)
    n = 0
    biggest = 0.0
    for w in range(nw):
        b = w_pair[w] // p_count
        t = w_target[w]
        lo, hi = w_lo[w], w_hi[w]
        guess = t - predicted[w_pair[w]] / radius
        j = min(max(_first_above(theta_e, guess, False) - 1, lo), hi)
        f0, d0 = _f_at(b, j, t, theta_e, speed_e, has, carry, p_rows, s_rows, c_rows,
                       s0, h_s, m_rows,
                       vane_count, z,
                       row_of, use_z, ph, lo_rows, radius, h)
        f1, d1 = _f_at(b, j + 1, t, theta_e, speed_e, has, carry, p_rows, s_rows, c_rows, s0, h_s,
                       m_rows, vane_count,
                       z, row_of, use_z, ph, hi_rows, radius, h)
        found = True
        while (f0 < 0.0) == (f1 < 0.0):
            if f1 < 0.0 and j < hi:      # not there yet: one interval later
                j += 1
                f0, d0 = f1, d1
                lo_rows[:] = hi_rows
                f1, d1 = _f_at(b, j + 1, t, theta_e, speed_e, has, carry, p_rows, s_rows, c_rows,
                               s0,
                               h_s, m_rows,
                               vane_count, z, row_of, use_z, ph, hi_rows, radius, h)
            elif f0 >= 0.0 and j > lo:   # already past: one interval earlier
                j -= 1
                f1, d1 = f0, d0
                hi_rows[:] = lo_rows
                f0, d0 = _f_at(b, j, t, theta_e, speed_e, has, carry, p_rows, s_rows, c_rows,
                               s0, h_s,
                               m_rows,
                               vane_count, z, row_of, use_z, ph, lo_rows, radius, h)
            else:
                found = False
                break
        for q in range(n_parts):
            biggest = max(biggest, abs(lo_rows[q]), abs(hi_rows[q]))
        if not found:
            continue
        tau = _hermite_root(f0, f1, d0, d1)
        # the parts' rates at the two samples (the walk evaluated only values and total rate)
        _rows_at(b, j, theta_e, has, carry, p_rows, s_rows, c_rows, s0, h_s, m_rows, vane_count, z,
                 row_of, use_z, ph,
                 lo_rows, n_parts + 1, n_rows)
        _rows_at(b, j + 1, theta_e, has, carry, p_rows, s_rows, c_rows,
                 s0, h_s, m_rows, vane_count, z,
                 row_of, use_z,
                 ph, hi_rows, n_parts + 1, n_rows)
        t2 = tau * tau
        t3 = t2 * tau
        h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + tau, 3 * t2 - 2 * t3, t3 - t2
        # the Hermite interpolant of theta + s / R is target at tau: s follows exactly
        theta_tau = (h00 * theta_e[j] + h10 * h * speed_e[j]
                     + h01 * theta_e[j + 1] + h11 * h * speed_e[j + 1])
        total[n] = radius * (t - theta_tau)
        for q in range(n_parts):
            r = n_parts + 1 + q
            parts[n, q] = (h00 * lo_rows[q] + h10 * h * lo_rows[r]
                           + h01 * hi_rows[q] + h11 * h * hi_rows[r])
        position[n] = j + tau
        pair[n] = w_pair[w]
        n += 1
    return position[:n], pair[:n], total[:n], parts[:n], biggest


@njit(cache=True, fastmath={'reassoc'})
def rows_of_all(e, theta_e, has, carry, p_rows, s_rows, c_rows,
                s0, h_s, m_rows, vane_count, z, row_of,
                use_z
                ):  # pragma: no cover - compiled
    """Return every blade's rows (B, R) at extended sample ``e``."""
    out = np.empty((p_rows.shape[0], p_rows.shape[1]))
    ph = np.empty((2, p_rows.shape[3]))
    for b in range(p_rows.shape[0]):
        _rows_at(b, e, theta_e, has, carry, p_rows, s_rows, c_rows, s0, h_s, m_rows, vane_count, z,
                 row_of, use_z, ph,
                 out[b], 0, p_rows.shape[1])
    return out


@njit(cache=True)
def angle_crossings(theta_e, speed_e, h, angles):  # pragma: no cover - compiled
    """Return where ``theta`` passes ``angles[i] + 2 pi m``: ``(position, i)`` by position.

    ``theta_e`` is quadratic in time between samples (the stepper's segments): on each
    interval ``theta = theta_j + a tau + b tau^2`` with ``a = h Omega_j`` and ``b = h
    (Omega_j+1 - Omega_j) / 2``, so each root is exact (the stable form of the quadratic's
    root).  A crossing counts if ``theta_e[0] < angles[i] + 2 pi m <= theta_e[-1]`` (each
    once over stretches that share their end samples); ``position`` is the extended sample
    index plus the fraction of the interval.  The crossings are visited in order, so one
    forward walk over the samples finds every interval (no search, no sort).
    """
    n_e = theta_e.shape[0]
    n_a = angles.shape[0]
    if n_e < 2 or n_a == 0:
        return np.empty(0), np.empty(0, np.int64)
    start, end = theta_e[0], theta_e[n_e - 1]
    wrapped = np.empty(n_a)
    for i in range(n_a):
        wrapped[i] = angles[i] - TWO_PI * math.floor(angles[i] / TWO_PI)
    order = np.argsort(wrapped, kind='mergesort')
    cap = n_a * (int((end - start) / TWO_PI) + 2)
    position = np.empty(cap)
    index = np.empty(cap, np.int64)
    n = 0
    j = 0
    m = math.floor(start / TWO_PI) - 1
    done = False
    while not done:
        for r in range(n_a):
            t = wrapped[order[r]] + TWO_PI * m
            if t <= start:
                continue
            if t > end:
                done = True
                break
            while j < n_e - 2 and theta_e[j + 1] < t:
                j += 1
            a = h * speed_e[j]
            b = 0.5 * h * (speed_e[j + 1] - speed_e[j])
            c = t - theta_e[j]
            root = a * a + 4.0 * b * c
            tau = 2.0 * c / (a + math.sqrt(root)) if root > 0.0 and a > 0.0 else \
                _hermite_root(-c, theta_e[j + 1] - t, a, h * speed_e[j + 1])
            position[n] = j + min(max(tau, 0.0), 1.0)
            index[n] = order[r]
            n += 1
        m += 1
    return position[:n], index[:n]


@njit(cache=True)
def split_crossings(position, which, n_pairs, p_count, total, parts, first, fs
                    ):  # pragma: no cover - compiled
    """Return the arrivals and OPR pulses of :func:`angle_crossings` in the periodic state.

    ``which`` below ``n_pairs`` is a pair ``b * P + p`` (its displacement ``total`` and
    ``parts`` fixed in the periodic state), ``n_pairs`` the OPR.  Returns ``(time_s, probe,
    blade, total, parts, opr_s)``, times ``(first + position) / fs``.
    """
    n = position.shape[0]
    na = 0
    for i in range(n):
        if which[i] < n_pairs:
            na += 1
    time_s = np.empty(na)
    probe = np.empty(na, np.int64)
    blade = np.empty(na, np.int64)
    tot = np.empty(na)
    par = np.empty((na, parts.shape[1]))
    opr = np.empty(n - na)
    a = 0
    o = 0
    for i in range(n):
        w = which[i]
        t = (first + position[i]) / fs
        if w < n_pairs:
            time_s[a] = t
            probe[a] = w % p_count
            blade[a] = w // p_count
            tot[a] = total[w]
            for q in range(parts.shape[1]):
                par[a, q] = parts[w, q]
            a += 1
        else:
            opr[o] = t
            o += 1
    return time_s, probe, blade, tot, par, opr


@njit(cache=True)
def measure_events(time_s, probe, missed_u, noise, fraction, sigma, opr_true, opr_noise,
                   jitter, clock):  # pragma: no cover - compiled
    """Return ``(times, probes, opr, missed)``: the sensor model without spurious pulses.

    An arrival is missed if its uniform draw is below ``fraction``; the others get the
    noise ``sigma * noise``, the OPR the jitter; then the counter quantises down to its
    period (``clock`` > 0); the arrivals are sorted (stable) if the noise reordered them.
    The same arithmetic as :meth:`.btt.BttSensor._measure`'s numpy path.
    """
    n = time_s.shape[0]
    missed = np.empty(n, np.bool_)
    times = np.empty(n)
    probes = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        missed[i] = missed_u[i] < fraction
        if not missed[i]:
            times[k] = time_s[i] + sigma * noise[i]
            probes[k] = probe[i]
            k += 1
    opr = np.empty(opr_true.shape[0])
    for i in range(opr.shape[0]):
        opr[i] = opr_true[i] + jitter * opr_noise[i]
    if clock > 0:
        for i in range(k):
            times[i] = math.floor(times[i] * clock) / clock
        for i in range(opr.shape[0]):
            opr[i] = math.floor(opr[i] * clock) / clock
    times, probes = times[:k], probes[:k]
    for i in range(1, k):
        if times[i] < times[i - 1]:
            order = np.argsort(times, kind='mergesort')
            return times[order], probes[order], opr, missed
    return times, probes, opr, missed
