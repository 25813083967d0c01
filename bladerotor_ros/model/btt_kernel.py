# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The compiled loops of the blade tip timing (:mod:`.btt`): search windows and arrivals.

Hand-written (numba, like :mod:`.crack_kernel`) because the work per arrival is a few small
dot products: as numpy calls the BTT cost 3-8x the stepper's own time (1 s and 10 ms blocks,
benchmarks/bench_physics.py, measured while writing this), compiled it is a fraction of it.
Without numba the same functions run as plain Python (same results, slower).

Layout: complex rows are stored as real arrays with a ``[real, imag]`` axis, ``(blade, row,
re/im, k)``; a blade's rows are the values of the P parts of :data:`.btt.PARTS`, then the
rate of their sum, then the rates of the parts, then their sum (``R = 2 P + 2``).  The
search for a crossing evaluates the sum and its rate only; the parts are interpolated at the
crossing from the two samples around it (cubic Hermite, like the total), the four of
:data:`.btt.PARTS` in one pass over the harmonics and one over the modes.
"""

import math

import numpy as np

from .jit import njit

__all__ = ['angle_crossings', 'measure_events', 'periodic_arrivals', 'plan_windows',
           'rows_of_all', 'solve_arrivals', 'solve_ready', 'split_crossings',
           'window_scratch']

TWO_PI = 2.0 * math.pi


@njit(cache=True, inline='always')
def _seek(a, x, strict, p):  # pragma: no cover - compiled
    """Return the first index i with ``a[i] > x`` (strict) or ``a[i] >= x`` (sorted a).

    Walked from index ``p`` (the previous answer), not bisected: the windows come in
    increasing angle, so each search moves a sample or two.
    """
    n = a.shape[0]
    i = min(max(p, 0), n)
    while i > 0 and (a[i - 1] > x or (not strict and a[i - 1] == x)):
        i -= 1
    while i < n and not (a[i] > x or (not strict and a[i] == x)):
        i += 1
    return i


@njit(cache=True, nogil=True)
def plan_windows(theta_e, targets, window, has, count):  # pragma: no cover - compiled
    """Return the search windows and the sample offsets whose state is needed.

    ``theta_e`` (n_e,) is the continuous shaft angle of the extended samples (the carried
    previous sample first when ``has`` is 1, then the ``count`` samples of the stretch),
    ``targets`` (B*P,) the angles ``psi_p - alpha_b`` in [0, 2 pi) at which an undeflected
    blade b passes probe p, ``window`` the half-width (rad) around each crossing.

    Returns ``(target, pair, lo, hi, offsets, row_of, span)``: per window (in increasing
    crossing angle) its crossing angle (rad, continuous), its pair index ``b * P + p`` and its
    first and last extended sample; the sorted offsets (into the stretch) to evaluate, last
    sample included, and for each offset its row in that list (-1 where not needed); the
    most samples a window needs (``hi + 2 - lo``, at least 2).
    """
    n_e = theta_e.shape[0]
    n_t = targets.shape[0]
    need = np.zeros(count, np.bool_)
    need[count - 1] = True
    start, end = theta_e[0], theta_e[n_e - 1]
    revs = int((end - start + 2.0 * window) / TWO_PI) + 2
    cap = n_t * revs
    w_target = np.empty(cap)
    w_pair = np.empty(cap, np.int64)
    w_lo = np.empty(cap, np.int64)
    w_hi = np.empty(cap, np.int64)
    order = np.argsort(targets, kind='mergesort')
    m_first = np.empty(n_t, np.int64)
    m = 0
    for i in range(n_t):
        m_first[i] = math.ceil((start - window - targets[i]) / TWO_PI)
        m = m_first[i] if i == 0 else min(m, m_first[i])
    nw = 0
    span = 2
    p_lo, p_hi = 0, 0
    left = n_t > 0
    while left:
        left = False
        for r in range(n_t):
            i = order[r]
            if m < m_first[i]:
                left = True
                continue
            t = targets[i] + TWO_PI * m
            if t - window > end:
                continue
            left = True
            if t + window < start:
                continue
            p_lo = _seek(theta_e, t - window, False, p_lo)
            p_hi = _seek(theta_e, t + window, True, max(p_hi, p_lo))
            lo = min(max(p_lo - 1, 0), n_e - 2)
            hi = min(max(p_hi - 1, 0), n_e - 2)
            w_target[nw], w_pair[nw], w_lo[nw], w_hi[nw] = t, i, lo, hi
            nw += 1
            span = max(span, hi + 2 - lo)
            for e in range(max(lo, has), hi + 2):
                need[e - has] = True
        m += 1
    row_of = np.full(count, -1, np.int64)
    offsets = np.empty(count, np.int64)
    k = 0
    for j in range(count):
        if need[j]:
            row_of[j] = k
            offsets[k] = j
            k += 1
    return w_target[:nw], w_pair[:nw], w_lo[:nw], w_hi[:nw], offsets[:k], row_of, span


@njit(cache=True, nogil=True)
def periodic_arrivals(theta_e, speed_e, h, angles, n_pairs, p_count, total, parts, first,
                      fs):  # pragma: no cover - compiled
    """Return :func:`split_crossings` of :func:`angle_crossings` (one compiled call)."""
    position, which = angle_crossings(theta_e, speed_e, h, angles)
    return split_crossings(position, which, n_pairs, p_count, total, parts, first, fs)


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
    row = row_of[e - has] % z.shape[0]          # z may be a ring (solve_ready)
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
def _harmonics(angle, ph):  # pragma: no cover - compiled
    """Set ``ph[:, k]`` to ``[Re, Im] exp(i k angle)``, k = 0 .. K-1 (one cos, one sin)."""
    c, s = math.cos(angle), math.sin(angle)
    ph[0, 0], ph[1, 0] = 1.0, 0.0
    for k in range(1, ph.shape[1]):
        ph[0, k] = ph[0, k - 1] * c - ph[1, k - 1] * s
        ph[1, k] = ph[0, k - 1] * s + ph[1, k - 1] * c


@njit(cache=True, inline='always')
def _total_at(b, e, target, theta_e, speed_e, has, carry, p_rows, s_rows, c_rows, s0, h_s,
              m_rows, vane_count, z, row_of, use_z, ph, radius,
              h):  # pragma: no cover - compiled
    """Return ``f``, ``h df/dt`` and the seen displacement (m) of blade ``b`` at ``e``.

    Two rows only, the parts' sum and its rate (the last row and row P); the harmonic
    phasors of the sample are left in ``ph`` (not at the carried sample, ``e < has``).
    """
    n_rows = p_rows.shape[1]
    tv, tr = n_rows - 1, (n_rows - 2) // 2
    if e < has:
        value, rate = carry[b, tv], carry[b, tr]
    else:
        _harmonics(vane_count * theta_e[e], ph)
        value, rate = 0.0, 0.0
        for k in range(ph.shape[1]):
            value += p_rows[b, tv, 0, k] * ph[0, k] - p_rows[b, tv, 1, k] * ph[1, k]
            rate += p_rows[b, tr, 0, k] * ph[0, k] - p_rows[b, tr, 1, k] * ph[1, k]
        if s_rows.shape[0] > 0:            # a ramp: (P0 + s P1 + s^2 P2), see _rows_at
            s_e = s0 + (e - has) * h_s
            for k in range(ph.shape[1]):
                value += s_e * (s_rows[b, tv, 0, k] * ph[0, k] - s_rows[b, tv, 1, k] * ph[1, k]
                                + s_e * (c_rows[b, tv, 0, k] * ph[0, k]
                                         - c_rows[b, tv, 1, k] * ph[1, k]))
                rate += s_e * (s_rows[b, tr, 0, k] * ph[0, k] - s_rows[b, tr, 1, k] * ph[1, k]
                               + s_e * (c_rows[b, tr, 0, k] * ph[0, k]
                                        - c_rows[b, tr, 1, k] * ph[1, k]))
        if use_z:
            row = row_of[e - has] % z.shape[0]
            for k in range(z.shape[2]):
                value += m_rows[b, tv, 0, k] * z[row, 0, k] - m_rows[b, tv, 1, k] * z[row, 1, k]
                rate += m_rows[b, tr, 0, k] * z[row, 0, k] - m_rows[b, tr, 1, k] * z[row, 1, k]
    return (theta_e[e] + value / radius - target, h * (speed_e[e] + rate / radius), value)


@njit(cache=True, inline='always')
def _four_sums(rows, b, k, vr, vi, rr, ri):  # pragma: no cover - compiled
    """Return the four parts' terms of column ``k``: value rows on ``v``, rate rows on ``r``.

    ``rows[b, q]`` (q < 4) are part q's value rows, ``rows[b, q + 5]`` its rate rows, each
    split into real and imaginary parts (:data:`PARTS`).
    """
    return ((rows[b, 0, 0, k] * vr - rows[b, 0, 1, k] * vi
             + rows[b, 5, 0, k] * rr - rows[b, 5, 1, k] * ri),
            (rows[b, 1, 0, k] * vr - rows[b, 1, 1, k] * vi
             + rows[b, 6, 0, k] * rr - rows[b, 6, 1, k] * ri),
            (rows[b, 2, 0, k] * vr - rows[b, 2, 1, k] * vi
             + rows[b, 7, 0, k] * rr - rows[b, 7, 1, k] * ri),
            (rows[b, 3, 0, k] * vr - rows[b, 3, 1, k] * vi
             + rows[b, 8, 0, k] * rr - rows[b, 8, 1, k] * ri))


@njit(cache=True, inline='always')
def _solve_window(w, n, j, theta_e, speed_e, has, carry, w_target, w_pair, w_lo, w_hi,
                  predicted, p_count, radius, h, p_rows, s_rows, c_rows, s0, h_s, m_rows,
                  vane_count, z, row_of, use_z, outs, scratch):  # pragma: no cover - compiled
    """Solve window ``w`` into row ``n`` of the outputs; return ``(n', j, max_abs_m)``.

    ``n'`` is ``n + 1`` if the window held a crossing, ``j`` the interval it ended at (the
    next window's search starts there); ``outs`` is ``(position, pair, total, parts)``,
    ``scratch`` :func:`window_scratch`'s arrays.  See :func:`solve_arrivals`.  (Fewer than
    30 arguments: CPython passes more as one tuple, which numba cannot inline.)
    """
    position, pair, total, parts = outs
    ph, _, _, rows2 = scratch
    n_rows = p_rows.shape[1]
    n_parts = (n_rows - 2) // 2
    use_s = s_rows.shape[0] > 0
    ph0, ph1 = ph[0], ph[1]
    lo_rows, hi_rows = rows2[0], rows2[1]
    biggest = 0.0
    b = w_pair[w] // p_count
    t = w_target[w]
    lo, hi = w_lo[w], w_hi[w]
    guess = t - predicted[w_pair[w]] / radius
    j = min(max(_seek(theta_e, guess, False, max(j, lo)) - 1, lo), hi)
    f0, d0, v0 = _total_at(b, j, t, theta_e, speed_e, has, carry, p_rows, s_rows, c_rows,
                           s0, h_s, m_rows, vane_count, z, row_of, use_z, ph0, radius, h)
    f1, d1, v1 = _total_at(b, j + 1, t, theta_e, speed_e, has, carry, p_rows, s_rows,
                           c_rows, s0, h_s, m_rows, vane_count, z, row_of, use_z, ph1,
                           radius, h)
    biggest = max(biggest, abs(v0), abs(v1))
    found = True
    while (f0 < 0.0) == (f1 < 0.0):
        later = f1 < 0.0 and j < hi          # not there yet: one interval later
        if later:
            j += 1
            f0, d0 = f1, d1
            ph0[:] = ph1
        elif f0 >= 0.0 and j > lo:           # already past: one interval earlier
            j -= 1
            f1, d1 = f0, d0
            ph1[:] = ph0
        else:
            found = False
            break
        # the new end, evaluated at one place (each inlined copy costs compile time)
        f, d, v = _total_at(b, j + 1 if later else j, t, theta_e, speed_e, has, carry, p_rows,
                            s_rows, c_rows, s0, h_s, m_rows, vane_count, z, row_of, use_z,
                            ph1 if later else ph0, radius, h)
        if later:
            f1, d1 = f, d
        else:
            f0, d0 = f, d
        biggest = max(biggest, abs(v))
    if not found:
        return n, j, biggest
    tau = _hermite_root(f0, f1, d0, d1)
    t2 = tau * tau
    t3 = t2 * tau
    h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + tau, 3 * t2 - 2 * t3, t3 - t2
    # the Hermite interpolant of theta + s / R is target at tau: s follows exactly
    theta_tau = (h00 * theta_e[j] + h10 * h * speed_e[j]
                 + h01 * theta_e[j + 1] + h11 * h * speed_e[j + 1])
    total[n] = radius * (t - theta_tau)
    if j < has:
        # the carried sample has rows, not a state: each part from both samples' rows
        lo_rows[:] = carry[b]
        _rows_at(b, j + 1, theta_e, has, carry, p_rows, s_rows, c_rows, s0, h_s, m_rows,
                 vane_count, z, row_of, use_z, ph1, hi_rows, 0, n_rows)
        for q in range(n_parts):
            r = n_parts + 1 + q
            parts[n, q] = (h00 * lo_rows[q] + h10 * h * lo_rows[r]
                           + h01 * hi_rows[q] + h11 * h * hi_rows[r])
    else:
        # value rows on h00 x_j + h01 x_j+1, rate rows on h (h10 x_j + h11 x_j+1), x the
        # harmonic phasors (times s, s^2 during a ramp) and the modal states: the four parts
        # (PARTS) at once, one pass over the harmonics and one over the modes with four sums
        # each, the mixes formed on the fly (before: 8-24 row products on mixed arrays)
        hh10, hh11 = h * h10, h * h11
        sa = s0 + (j - has) * h_s
        sb = s0 + (j + 1 - has) * h_s
        a0 = a1 = a2 = a3 = 0.0
        for k in range(ph0.shape[1]):
            p0r, p0i, p1r, p1i = ph0[0, k], ph0[1, k], ph1[0, k], ph1[1, k]
            vr, vi = h00 * p0r + h01 * p1r, h00 * p0i + h01 * p1i
            rr, ri = hh10 * p0r + hh11 * p1r, hh10 * p0i + hh11 * p1i
            d0, d1, d2, d3 = _four_sums(p_rows, b, k, vr, vi, rr, ri)
            a0 += d0
            a1 += d1
            a2 += d2
            a3 += d3
            if use_s:   # a ramp: (P0 + s P1 + s^2 P2), see _rows_at
                for order in range(1, 3):
                    ta, tb = sa ** order, sb ** order
                    vr, vi = h00 * ta * p0r + h01 * tb * p1r, h00 * ta * p0i + h01 * tb * p1i
                    rr = hh10 * ta * p0r + hh11 * tb * p1r
                    ri = hh10 * ta * p0i + hh11 * tb * p1i
                    d0, d1, d2, d3 = _four_sums(s_rows if order == 1 else c_rows, b, k,
                                                vr, vi, rr, ri)
                    a0 += d0
                    a1 += d1
                    a2 += d2
                    a3 += d3
        if use_z:
            ring = z.shape[0]
            ra, rb = row_of[j - has] % ring, row_of[j + 1 - has] % ring
            for k in range(z.shape[2]):
                zar, zai, zbr, zbi = z[ra, 0, k], z[ra, 1, k], z[rb, 0, k], z[rb, 1, k]
                vr, vi = h00 * zar + h01 * zbr, h00 * zai + h01 * zbi
                rr, ri = hh10 * zar + hh11 * zbr, hh10 * zai + hh11 * zbi
                d0, d1, d2, d3 = _four_sums(m_rows, b, k, vr, vi, rr, ri)
                a0 += d0
                a1 += d1
                a2 += d2
                a3 += d3
        parts[n, 0], parts[n, 1], parts[n, 2], parts[n, 3] = a0, a1, a2, a3
    for q in range(n_parts):
        biggest = max(biggest, abs(parts[n, q]))
    position[n] = j + tau
    pair[n] = w_pair[w]
    return n + 1, j, biggest


# the row sums in SIMD lanes (helpers are inlined)
@njit(cache=True, nogil=True, fastmath={'reassoc'})
def solve_arrivals(theta_e, speed_e, has, carry, w_target, w_pair, w_lo, w_hi, predicted,
                   p_count, radius, h, p_rows, s_rows, c_rows,
                   s0, h_s, m_rows, vane_count, z, row_of,
                   use_z
                   ):  # pragma: no cover - compiled
    """Return the crossings of the windows: ``(position, pair, total, parts, max_abs_m)``.

    A window holds one crossing of ``f = theta + s_b / R - target`` (one arrival per blade,
    probe and revolution).  The walk starts at the interval where the blade crosses if its
    displacement is ``predicted[pair]`` (m, its last one) and moves towards the sign change,
    so it usually evaluates two samples, each on two rows (the seen displacement and its
    rate).  ``position`` is the extended sample index plus the fraction ``tau`` of the
    interval (cubic Hermite root), ``total`` (m) the seen displacement there, ``parts`` (N, P)
    its parts, each the cubic Hermite interpolant of its values and rates at the two samples
    (so they add up to ``total`` to the root's tolerance).  The interpolant is linear in the
    two samples' states, so each part is one row product with the states (and harmonic
    phasors) mixed by the Hermite weights, not two.  ``max_abs_m`` is the largest
    displacement evaluated (the walk's seen displacements, the parts at the roots).
    """
    nw = w_target.shape[0]
    position = np.empty(nw)
    pair = np.empty(nw, np.int64)
    total = np.empty(nw)
    parts = np.empty((nw, (p_rows.shape[1] - 2) // 2))
    state = np.zeros(4, np.int64)
    biggest = np.zeros(1)
    solve_ready(theta_e.shape[0], z, (theta_e, speed_e, has, carry, w_target, w_pair, w_lo,
                                      w_hi, predicted, p_count, radius, h, p_rows, s_rows,
                                      c_rows, s0, h_s, m_rows, vane_count, row_of,
                                      (position, pair, total, parts), state, biggest,
                                      window_scratch(p_rows, z), use_z))
    n = state[1]
    return position[:n], pair[:n], total[:n], parts[:n], biggest[0]


@njit(cache=True, nogil=True)
def window_scratch(p_rows, z):  # pragma: no cover - compiled
    """Return the scratch arrays of :func:`_solve_window` for rows ``p_rows``, states ``z``."""
    n_k = p_rows.shape[3]
    return (np.empty((2, 2, n_k)), np.empty((6, 2, n_k)), np.empty((2, 2, z.shape[2])),
            np.empty((2, p_rows.shape[1])))


@njit(cache=True, nogil=True, fastmath={'reassoc'})
def solve_ready(e, z, btt):  # pragma: no cover - compiled
    """Solve, in order, the windows of ``btt`` whose samples are all in ``z`` by sample ``e``.

    For the crack kernel (:func:`.crack_kernel.crack_kernel`), which keeps the states of the
    last samples the BTT needs in a ring ``z`` and calls this every few of them, so that the
    arrivals are solved from states still in the cache (a whole stretch's states were 6 MB
    for 12 blades x 8 probes, written and read back from memory).  ``btt`` is
    :func:`solve_arrivals`'s arguments but ``z`` and ``use_z``, its outputs ``(position,
    pair, total, parts)`` (full length), ``state`` (int64: next window, arrivals so far,
    last interval, the call's batch of samples), ``biggest`` (1,), the scratch of
    :func:`window_scratch` and ``use_z``; ``e`` the extended
    index of the last sample recorded.  A window is ready when its last sample ``hi + 1`` is.
    """
    (theta_e, speed_e, has, carry, w_target, w_pair, w_lo, w_hi, predicted, p_count, radius,
     h, p_rows, s_rows, c_rows, s0, h_s, m_rows, vane_count, row_of, outs, state, biggest,
     scratch, use_z) = btt
    w, n, j = state[0], state[1], state[2]
    big = biggest[0]
    while w < w_target.shape[0] and w_hi[w] + 1 <= e:
        n, j, b = _solve_window(w, n, j, theta_e, speed_e, has, carry, w_target, w_pair, w_lo,
                                w_hi, predicted, p_count, radius, h, p_rows, s_rows, c_rows,
                                s0, h_s, m_rows, vane_count, z, row_of, use_z, outs,
                                scratch)
        big = max(big, b)
        w += 1
    state[0], state[1], state[2] = w, n, j
    biggest[0] = big


@njit(cache=True, nogil=True, fastmath={'reassoc'})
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


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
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
