# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The monitor's BTT judgement (analysis/btt_monitor.py) on streams synthesised here, no ROS.

A constant-speed rotor: blade ``b`` at probe ``p`` in revolution ``n`` arrives when
``w t + alpha_b + s_b / R = psi_p + 2 pi n`` (doc/btt.md), so ``t = (psi_p - alpha_b + 2 pi n
- s_b / R) / w`` in closed form; the OPR is at ``t = 2 pi k / w``.  The static deflections are
mistuned by a few um around the rig's 259 um; the crack is the rig's measured change of blade
0's static deflection at crack depth 0.3, +8.67 um (doc/btt.md, the rig crack table at 3150
rpm), from a stated revolution on.  Sensor noise as the rig's realistic defaults: 20 ns per
arrival, 30 ns OPR jitter.
"""

import dataclasses
import math
import types

import numpy as np
import pytest

from bladerotor_ros.analysis.btt import BttConfig, resonance, ResonanceFit
from bladerotor_ros.analysis.btt_monitor import BttMonitor, SweepFit
from bladerotor_ros.model.parameters import ConfigError

TWO_PI = 2.0 * math.pi
PROBES = (0.3491, 0.6458, 1.4137, 2.3213)
R, B = 0.18, 5
W = 2900 * TWO_PI / 60.0
STATIC_M = 259e-6 + np.array([3.0, -2.0, 1.0, -4.0, 2.0]) * 1e-6
CRACK_CHANGE_M = 8.67e-6


def synthesise(revolutions, crack_from=None, seed=0, w=W, crack_change_m=CRACK_CHANGE_M):
    """Return (arrival times, probes, OPR times) of ``revolutions`` turns at ``w`` (rad/s).

    The static deflections scale with the square of the speed (centrifugal and aerodynamic
    loads), ``STATIC_M`` at 2900 rpm.
    """
    rng = np.random.default_rng(seed)
    n = np.arange(revolutions)
    times, probes = [], []
    for b in range(B):
        s = np.full(n.size, STATIC_M[b] * (w / W) ** 2)
        if b == 0 and crack_from is not None:
            s[n >= crack_from] += crack_change_m
        for p, psi in enumerate(PROBES):
            target = np.mod(psi - TWO_PI * b / B, TWO_PI) + TWO_PI * n
            times.append((target - s / R) / w)
            probes.append(np.full(n.size, p))
    t, p = np.concatenate(times), np.concatenate(probes)
    t = t + rng.normal(0.0, 20e-9, t.size)
    order = np.argsort(t)
    opr = TWO_PI * np.arange(revolutions + 3) / w + rng.normal(0.0, 30e-9, revolutions + 3)
    return t[order], p[order], opr


def joined(*streams):
    """Return the streams one after the other (each shifted to start at the previous end)."""
    out, t_end = [], 0.0
    for t, p, opr in streams:
        out.append((t + t_end, p, opr + t_end))
        t_end += opr[-1] + 1e-3
    return tuple(np.concatenate(parts) for parts in zip(*out))


def run(monitor, stream, block_s=0.1, lost=0.0):
    """Feed the stream in blocks of ``block_s``; return every window's result.

    A fraction ``lost`` of the blocks is left out, as best-effort messages are lost.
    """
    t, p, opr = stream
    out = []
    rng = np.random.default_rng(5)
    for k in range(int(opr[-1] / block_s) + 1):
        if rng.random() < lost:
            continue
        lo, hi = k * block_s, (k + 1) * block_s
        a = (t >= lo) & (t < hi)
        o = (opr >= lo) & (opr < hi)
        out += monitor.push(t[a], p[a], opr[o])
    return out


def monitor():
    return BttMonitor(BttConfig(PROBES, R, B), baseline_revolutions=200,
                      speed_tolerance_rad_s=1.0)


def test_a_healthy_rotor_names_no_blade():
    results = run(monitor(), synthesise(900, seed=1))
    assert [r.phase for r in results][:1] == ['learning']
    judged = [r for r in results if r.phase == 'judging']
    assert len(judged) >= 2
    for r in judged:
        assert r.cracked_blades == ()
        assert 'no blade changed' in r.message
        assert np.all(np.abs(r.static_change_m) < 1e-6)   # well below the 8.67 um of a crack
    np.testing.assert_allclose(results[0].static_deflection_m, STATIC_M, atol=0.5e-6)
    assert np.all(np.isnan(judged[-1].frequency_z))       # no resonance crossed


def test_blade_0_cracked_after_the_baseline_is_named_with_its_mechanism():
    m = monitor()
    results = run(m, synthesise(900, crack_from=300, seed=2))
    assert results[0].phase == 'learning' and results[0].cracked_blades == ()
    last = results[-1]
    assert last.phase == 'judging' and m.phase == 'judging'
    assert last.cracked_blades == (0,)
    assert 'blade 0' in last.message and 'static deflection' in last.message
    assert last.static_change_m[0] == pytest.approx(CRACK_CHANGE_M, abs=0.5e-6)
    assert last.static_z[0] > 20
    assert np.all(last.static_z[1:] < last.decision.threshold_z)


def test_each_speed_has_its_own_baseline_and_a_crack_after_a_run_up_is_named_there():
    """A crack that appears after a run-up is judged at the new speed against its own baseline.

    2900 rpm, then 3500 rpm (static deflections 46 % larger): the first window at 3500 rpm
    is that speed's baseline, a crack appearing at 3500 rpm is judged against it and named,
    and back at 2900 rpm against the 2900 rpm one.
    """
    fast = 3500 * TWO_PI / 60.0
    m = monitor()
    results = run(m, joined(synthesise(450, seed=6), synthesise(450, seed=7, w=fast),
                            synthesise(450, crack_from=0, seed=8, w=fast),
                            synthesise(450, crack_from=0, seed=9),
                            synthesise(450, crack_from=0, seed=10, w=3200 * TWO_PI / 60.0)))
    results = [r for r in results if r.source == 'static']   # the speed jumps: sweeps too
    results, held = results[:8], results[8:]
    rpm = [round(r.speed_rad_s * 30 / math.pi, -2) for r in results]
    phases = [(p, r.phase) for p, r in zip(rpm, results)]
    assert phases[:4] == [(2900, 'learning'), (2900, 'judging'), (3500, 'learning'),
                          (3500, 'judging')], phases
    assert [r.cracked_blades for r in results[:4]] == [()] * 4
    assert len(m.static_baselines) == 2
    cracked = results[4:]
    assert [(p, r.phase) for p, r in zip(rpm[4:], cracked)] == [
        (3500, 'judging'), (3500, 'judging'), (2900, 'judging'), (2900, 'judging')]
    for r in cracked:
        assert r.cracked_blades == (0,), r.message
    # the change at each speed is the synthesised one, not the 46 % load difference
    for r in cracked:
        assert r.static_change_m[0] == pytest.approx(CRACK_CHANGE_M, abs=0.5e-6)
    assert m.current_baseline.static_speed_rad_s == pytest.approx(W, abs=1.0)
    # named, the monitor does not learn a new speed (3200 rpm) as healthy: verdict held
    assert held and all(r.phase == 'paused' for r in held), [r.message for r in held]
    assert 'a cracked machine is not learned as healthy' in held[0].message
    assert len(m.static_baselines) == 2 and m.cracked_blades == (0,)


def test_a_change_too_small_for_the_short_window_is_named_by_the_long_one():
    """Two time scales: 250-revolution windows and the 2000-revolution one ending with each.

    A 0.5 um change of blade 0 (a 0.1 crack's is ~0.6 um on the rig) is z ~4 over 250
    revolutions against a 2000-revolution baseline (measured 3.1-4.3 here), under the
    threshold (5.45: each scale at half of 1e-6); over 2000 it is z ~8.
    """
    m = BttMonitor(BttConfig(PROBES, R, B), baseline_revolutions=2000, window_revolutions=250,
                   speed_tolerance_rad_s=1.0)
    results = run(m, synthesise(5000, crack_from=2100, seed=11, crack_change_m=0.5e-6))
    assert [(r.phase, r.revolutions) for r in results[:2]] == [('learning', 2000),
                                                                ('judging', 250)]
    short = [r for r in results[1:] if r.revolutions == 250]
    long = [r for r in results[1:] if r.revolutions == 2000]
    assert len(short) >= 6 and len(long) >= 3
    assert all(r.cracked_blades == () for r in short)
    assert all(r.cracked_blades == (0,) for r in long)
    assert long[-1].static_change_m[0] == pytest.approx(0.5e-6, abs=0.15e-6)
    assert long[-1].decision.threshold_z == pytest.approx(5.45, abs=0.01)
    assert 'the last 250 and 2000 are each judged' in long[-1].message
    assert m.cracked_blades == (0,)


def test_lost_blocks_skip_revolutions_but_do_not_restart_the_window():
    # 5 % of the 10 ms blocks lost: 200 + 2 x 8 margin revolutions make the baseline, 200
    # more the first judged window; single revolutions whose speed the stream gets wrong
    # at a lost OPR (0.55 % off) must not throw the window collected so far away
    m = monitor()
    results = run(m, synthesise(600, seed=4), block_s=0.01, lost=0.05)
    assert [r.phase for r in results] == ['learning', 'judging'], m.progress()
    assert results[1].cracked_blades == ()
    assert all(r.revolutions == 200 for r in results)


def test_inputs_are_validated_with_one_line_errors():
    with pytest.raises(ConfigError, match='btt_baseline_revolutions=5 is out of range'):
        BttMonitor(BttConfig(PROBES, R, B), baseline_revolutions=5)
    with pytest.raises(ConfigError, match='speed_tolerance_rad_s=0'):
        BttMonitor(BttConfig(PROBES, R, B), speed_tolerance_rad_s=0)


def _fit(blade, rpm, fn_hz, zeta=0.01, eo=7):
    w = rpm * math.pi / 30
    return ResonanceFit(blade=blade, engine_order=eo, natural_frequency_hz=fn_hz,
                        natural_frequency_se_hz=0.05, damping_ratio=zeta,
                        damping_ratio_se=1e-4, resonance_speed_rad_s=w,
                        resonance_speed_rpm=rpm, amplitude_m=20e-6, phase_rad=0.0,
                        static_deflection_m=259e-6, residual_rms_m=0.5e-6, arrivals=4000,
                        speed_range_rad_s=(w * 0.97, w * 1.03), engine_order_cost_ratio=0.1)


def test_a_crossing_the_sweep_does_not_pass_is_no_crossing():
    """A peak on the steady end of a set-point step 3000 -> 2900 rpm is not a resonance.

    Seen on the rig (bench_transients.py, 25 Dec): fitted as an EO 7 crossing at 3001 rpm,
    its 'natural frequency' 7 x 3001 / 60 = 350 Hz was 12 % below the true crossing's and
    named a healthy blade.  The same fit inside a 3200 -> 3700 rpm run-up is a crossing.
    """
    rad = math.pi / 30
    wander = np.random.default_rng(0).normal(0.0, 1.0, 40)     # the drive's wander, rpm
    step = np.concatenate([3001.0 + wander, np.linspace(3001, 2902, 60),
                           2902.0 + wander]) * rad
    # the rig's fit (seed 0, blade 1): 3000.9 rpm, zeta 1e-4, fitted over 2992.5-3001.8 rpm
    at_end = dataclasses.replace(_fit(1, 3000.9, 350.10, zeta=0.0001),
                                 speed_range_rad_s=(2992.5 * rad, 3001.8 * rad))
    assert not resonance._is_crossing(at_end, 1e-6, step)
    run_up = np.concatenate([np.full(40, 3200.0), np.linspace(3200, 3700, 600),
                             np.full(40, 3700.0)]) * rad
    inside = _fit(0, 3430.0, 7 * 3430 / 60)
    assert resonance._is_crossing(inside, 1e-6, run_up)


def test_a_sweep_is_judged_only_against_a_baseline_of_the_same_crossing():
    """A crossing fitted 12 % from a baseline's has its own; one 2 % lower in frequency is judged.

    The rig's EO 7 crosses 280 Hz modes near 2400 rpm and 400 Hz ones near 3430 rpm: the
    3000 rpm crossing here is learned as another one and names nobody; the 3430 rpm crossing
    with blade 2 2 % lower names blade 2, and the 3000 rpm one with blade 4 2 % lower blade 4.
    """
    m = monitor()
    rad = math.pi / 30
    defl = types.SimpleNamespace(time_s=np.array([1.0]))

    def sweep(fits, lo=3200.0, hi=3700.0):
        job = SweepFit((), np.linspace(lo, hi, 600) * rad, (7,))
        return m.apply_sweep(job, (defl, fits))

    def fits(rpm, fn, blade=None):
        return [_fit(b, rpm + b, (fn + b) * (0.98 if b == blade else 1.0)) for b in range(B)]

    assert sweep(fits(3430.0, 400.0)).phase == 'learning'
    result = sweep(fits(3001.0, 350.0))
    assert result.phase == 'learning' and result.cracked_blades == ()
    assert 'crossing near 3003 rpm learned' in result.message
    assert m.cracked_blades == ()
    result = sweep(fits(3430.0, 400.0, blade=2))
    assert result.phase == 'judging' and result.cracked_blades == (2,), result.message
    result = sweep(fits(3001.0, 350.0, blade=4))
    assert result.phase == 'judging' and result.cracked_blades == (4,), result.message
    assert m.cracked_blades == (2, 4)


def test_a_sweeps_frequency_drop_on_a_neighbour_is_attributed_to_the_static_blade():
    """The verdict names the blade whose static deflection changed, not a frequency neighbour.

    The rig at depth 0.4 on blade 0 (doc/btt.md, "Detection table"): the sweep's fitted
    frequency dropped most on blade 2 (blade 0's crossing left the sweep), while the static
    deflection named blade 0 alone.  Here the static stream carries blade 0's crack and a
    sweep drops blade 2 by 2 %: the verdict is blade 0, and the words say why blade 2 is not
    named; without the static change the same sweep names blade 2.
    """
    rad = math.pi / 30
    defl = types.SimpleNamespace(time_s=np.array([1.0]))

    def sweep(m, blade=None):
        fits = [_fit(b, 3430.0 + b, (400.0 + b) * (0.98 if b == blade else 1.0))
                for b in range(B)]
        return m.apply_sweep(SweepFit((), np.linspace(3200, 3700, 600) * rad, (7,)),
                             (defl, fits))

    cracked, healthy = monitor(), monitor()
    run(cracked, synthesise(900, crack_from=300, seed=2))
    run(healthy, synthesise(900, seed=2))
    assert cracked.cracked_blades == (0,) and healthy.cracked_blades == ()
    for m in (cracked, healthy):
        assert sweep(m).phase == 'learning'
        result = sweep(m, blade=2)
        assert result.phase == 'judging' and result.cracked_blades == (2,), result.message
    assert cracked.cracked_blades == (0,)
    words = cracked.crack_words()
    assert 'blade 0: static deflection' in words
    assert 'blade 2 not named: the static deflection names blade 0' in words, words
    assert healthy.cracked_blades == (2,)
    assert 'not named' not in healthy.crack_words()


def test_a_stretch_shorter_than_the_baseline_is_its_speeds_baseline_when_the_speed_leaves():
    """Set points held for less than a baseline each: the stretch is learned as it ends.

    The transient suite's steps hold the drive 48-78 s at each set point, less than the
    3000-revolution baseline at 2920 rpm (62 s): a crack appearing at a set point visited
    before was learned as healthy.  Here 450 revolutions at 2900 rpm (two 200-revolution
    windows of a 600-revolution baseline), 450 at 3500, and back at 2900 with blade 0
    cracked: 2900's baseline is learned from its 400 steady revolutions when the speed
    leaves, and the cracked return is judged against it and named.
    """
    m = BttMonitor(BttConfig(PROBES, R, B), baseline_revolutions=600, window_revolutions=200,
                   speed_tolerance_rad_s=1.0)
    fast = 3500 * TWO_PI / 60.0
    results = run(m, joined(synthesise(450, seed=11), synthesise(450, seed=12, w=fast),
                            synthesise(450, crack_from=0, seed=13)))
    static = [r for r in results if r.source == 'static']
    learned = [r for r in static if r.phase == 'learning']
    assert [round(r.speed_rad_s * 30 / math.pi, -2) for r in learned] == [2900, 3500], \
        [r.message for r in static]
    assert learned[0].revolutions == 400 and 'the stretch ended before 600' in learned[0].message
    np.testing.assert_allclose(learned[0].static_deflection_m, STATIC_M, atol=0.5e-6)
    judged = [r for r in static if r.phase == 'judging']
    assert judged and all(r.cracked_blades == (0,) for r in judged), [r.message for r in static]
    assert judged[0].static_change_m[0] == pytest.approx(CRACK_CHANGE_M, abs=0.5e-6)


def synthesise_speeds(w_rev, seed=0):
    """Return a stream like :func:`synthesise` with revolution ``n`` at ``w_rev[n]`` (rad/s).

    The shaft angle is continuous: revolution n starts at ``sum(2 pi / w_rev[:n])``.
    """
    rng = np.random.default_rng(seed)
    w_rev = np.asarray(w_rev, dtype=float)
    n = w_rev.size
    starts = np.concatenate([[0.0], np.cumsum(TWO_PI / w_rev)])
    opr = np.concatenate([starts, starts[-1] + TWO_PI / w_rev[-1] * np.arange(1, 3)])
    times, probes = [], []
    for b in range(B):
        s = STATIC_M[b] * (w_rev / W) ** 2
        for p, psi in enumerate(PROBES):
            times.append(starts[:n] + (np.mod(psi - TWO_PI * b / B, TWO_PI) - s / R) / w_rev)
            probes.append(np.full(n, p))
    t, p = np.concatenate(times), np.concatenate(probes)
    t = t + rng.normal(0.0, 20e-9, t.size)
    order = np.argsort(t)
    return t[order], p[order], opr + rng.normal(0.0, 30e-9, opr.size)


def test_a_stretch_broken_by_drift_within_the_tolerance_of_its_mean_goes_on_learning():
    """The tail of a ramp and the wander: the speed leaves the stretch's first revolution only.

    100 revolutions at +0.8 rad/s, 150 at +0.1 (one stretch: within 1 rad/s of its first),
    then 700 at -0.3 (1.1 from the first, 0.7 from the stretch's mean): the first stretch's
    window is carried on, and the baseline is learned from 600 revolutions, not from 200 when
    the first stretch ended (on the transient suite's coast-downs that short baseline missed
    a 0.1 crack the full one names).
    """
    m = BttMonitor(BttConfig(PROBES, R, B), baseline_revolutions=600, window_revolutions=200,
                   speed_tolerance_rad_s=1.0)
    speeds = np.concatenate([np.full(100, W + 0.8), np.full(150, W + 0.1), np.full(700, W - 0.3)])
    results = run(m, synthesise_speeds(speeds, seed=14))
    learned = [r for r in results if r.source == 'static' and r.phase == 'learning']
    assert [r.revolutions for r in learned] == [600], [r.message for r in learned]
    assert 'stretch ended' not in learned[0].message
