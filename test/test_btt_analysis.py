# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""BTT analysis (analysis/btt/) on tip-timing streams synthesised by hand in this file.

The streams are built here from the definition of an arrival (doc/btt.md): blade ``b`` at
probe ``p`` arrives when ``theta(t) + alpha_b + s_b(t) / R = psi_p + 2 pi n``, with
``alpha_b = 2 pi b / B``, the shaft angle ``theta`` of a constant speed or a constant
acceleration (closed form) and the OPR at ``theta = 2 pi k``.  The blade deflections are a
static part, a known sinusoid, or the steady-state single-degree-of-freedom response written
out from its formula ``F / (wn^2 - w^2 + 2 i zeta wn w)``.  Nothing here comes from the module
under test except what it is asked to recover.
"""

import dataclasses
import math

import numpy as np
import pytest

from bladerotor_ros.analysis import btt
from bladerotor_ros.analysis.btt import BttConfig, detection
from bladerotor_ros.analysis.btt_monitor import BttMonitor

TWO_PI = 2.0 * math.pi
PROBES = (0.3491, 0.6458, 1.4137, 2.3213)
R = 0.18           # tip radius (m): the rig's disk_outer_radius + blade_length
B = 5              # blades
RPM = TWO_PI / 60.0
CLOCK_HZ = 50e6
NOISE_S = 20e-9


class Profile:
    """Shaft angle theta(t) = w0 t + a t^2 / 2 (theta = 0 at t = 0) and its inverse."""

    def __init__(self, rpm0, rpm_per_s=0.0):
        self.w0 = rpm0 * RPM
        self.a = rpm_per_s * RPM

    def theta(self, t):
        return self.w0 * t + 0.5 * self.a * t * t

    def omega(self, t):
        return self.w0 + self.a * t

    def time_of(self, angle):
        if self.a == 0.0:
            return angle / self.w0
        return (np.sqrt(self.w0 ** 2 + 2 * self.a * angle) - self.w0) / self.a


def synthesise(profile, revolutions, deflection, probes=PROBES, blades=B):
    """Return the stream and its truth for ``revolutions`` turns.

    ``deflection(b, t)`` is blade b's tangential tip deflection (m).  Each crossing is solved
    by a fixed-point iteration on ``theta(t) = target - s_b(t) / R`` (``s_b`` changes the
    crossing by ~1e-3 of a revolution and its slope is 1 % of the shaft's, so 30 steps
    converge to round-off); the residual is checked.
    """
    times, probe_ix, blade_ix, rev_ix, truth = [], [], [], [], []
    n = np.arange(revolutions)
    for b in range(blades):
        alpha = TWO_PI * b / blades
        for p, psi in enumerate(probes):
            target = np.mod(psi - alpha, TWO_PI) + TWO_PI * n
            t = profile.time_of(target)
            for _ in range(30):
                t = profile.time_of(target - deflection(b, t) / R)
            residual = profile.theta(t) + deflection(b, t) / R - target
            assert np.max(np.abs(residual)) < 1e-10
            times.append(t)
            probe_ix.append(np.full(n.size, p))
            blade_ix.append(np.full(n.size, b))
            rev_ix.append(n)
            truth.append(deflection(b, t))
    order = np.argsort(np.concatenate(times), kind='stable')
    cat = [np.concatenate(x)[order] for x in (times, probe_ix, blade_ix, rev_ix, truth)]
    opr = profile.time_of(TWO_PI * np.arange(revolutions + 2))
    return {'arrival_times_s': cat[0], 'arrival_probes': cat[1], 'blade': cat[2],
            'revolution': cat[3], 'deflection_m': cat[4], 'opr_times_s': opr}


def truth_grid(stream, result):
    """Place the truth into the result's (revolution, blade, probe) grid (NaN elsewhere)."""
    grid = np.full(result.deflection_m.shape, np.nan)
    row = stream['revolution'] - result.revolution[0]
    keep = (row >= 0) & (row < grid.shape[0])
    grid[row[keep], stream['blade'][keep], stream['arrival_probes'][keep]] = \
        stream['deflection_m'][keep]
    return grid


def config(probes=PROBES, blades=B):
    return BttConfig(probe_angles_rad=probes, tip_radius_m=R, blade_count=blades)


def analyse(stream, **kw):
    return btt.tip_deflections(stream['arrival_times_s'], stream['arrival_probes'],
                               stream['opr_times_s'], config(), **kw)


def quantise(t):
    return np.round(t * CLOCK_HZ) / CLOCK_HZ


STATIC = np.array([120e-6, -80e-6, 300e-6, 0.0, 50e-6])


def test_arrival_times_of_a_rigid_rotor_by_hand_and_their_deflections():
    """Constant speed, static deflection only: t = (psi_p - alpha_b - s_b/R + 2 pi n) / Omega."""
    profile = Profile(2900.0)
    stream = synthesise(profile, 40, lambda b, t: STATIC[b] + 0 * t)
    w = 2900 * RPM
    for i in (0, 7, 101, 555):
        b, p, n = stream['blade'][i], stream['arrival_probes'][i], stream['revolution'][i]
        hand = (np.mod(PROBES[p] - TWO_PI * b / B, TWO_PI) - STATIC[b] / R + TWO_PI * n) / w
        assert stream['arrival_times_s'][i] == pytest.approx(hand, abs=1e-15)
    result = analyse(stream)
    truth = truth_grid(stream, result)
    assert np.array_equal(np.isnan(result.deflection_m), np.isnan(truth))
    assert np.nanmax(np.abs(result.deflection_m - truth)) < 1e-8       # < 0.01 um
    # every arrival is accepted and the revolution count starts at the first OPR
    assert result.arrivals_accepted == stream['arrival_times_s'].size
    assert result.revolution[0] == 0
    # angle of arrival = the shaft angle at arrival = psi_p - alpha_b - s_b / R (mod 2 pi)
    aoa = np.mod(np.array(PROBES)[None, :] - TWO_PI * np.arange(B)[:, None] / B, TWO_PI) \
        - STATIC[:, None] / R
    np.testing.assert_allclose(result.aoa_rad[5], aoa, atol=1e-12)
    np.testing.assert_allclose(result.speed_rad_s[np.isfinite(result.speed_rad_s)], w,
                               rtol=1e-12)


def sinusoid(eo, amp, phase):
    return lambda b, t, p=None: STATIC[b] + amp[b] * np.cos(eo * Profile(2900.0).theta(t)
                                                           + phase[b])


AMP = np.array([40e-6, 25e-6, 60e-6, 10e-6, 33e-6])
PHASE = np.array([0.3, -1.2, 2.5, 0.0, 1.0])


def test_a_known_sinusoidal_deflection_is_recovered_and_fitted():
    eo = 3
    stream = synthesise(Profile(2900.0), 60, sinusoid(eo, AMP, PHASE))
    result = analyse(stream)
    truth = truth_grid(stream, result)
    assert np.nanmax(np.abs(result.deflection_m - truth)) < 1e-8
    # the circumferential Fourier fit: s = c + Re(X e^{i EO theta}), X = A e^{i phase}
    sync = btt.synchronous_response(result, engine_orders=[eo])
    rows = slice(2, -2)
    np.testing.assert_allclose(sync.static_m[rows], np.broadcast_to(STATIC, (56, B)),
                               atol=1e-10)
    np.testing.assert_allclose(sync.amplitude_m[rows, :, 0], np.broadcast_to(AMP, (56, B)),
                               atol=1e-10)
    wrapped = np.angle(np.exp(1j * (sync.phase_rad[rows, :, 0] - PHASE)))
    assert np.max(np.abs(wrapped)) < 1e-5
    assert np.nanmax(sync.residual_rms_m[rows]) < 1e-10
    # the static deflection per blade: mean over the revolutions and the probes; here the
    # sinusoid averages out only approximately over 4 probes, so take a no-vibration stream
    static = btt.static_deflection(analyse(synthesise(Profile(2900.0), 30,
                                                      lambda b, t: STATIC[b] + 0 * t)))
    np.testing.assert_allclose(static.static_deflection_m, STATIC, atol=1e-11)


def test_equally_spaced_probes_cannot_separate_an_engine_order_and_say_so():
    """Four probes 90 degrees apart see EO 4 as a constant: the fit reports NaN, not a value."""
    probes = (0.0, math.pi / 2, math.pi, 1.5 * math.pi)
    stream = synthesise(Profile(2900.0), 10, sinusoid(4, AMP, PHASE), probes=probes)
    result = btt.tip_deflections(stream['arrival_times_s'], stream['arrival_probes'],
                                 stream['opr_times_s'], config(probes=probes))
    sync = btt.synchronous_response(result, engine_orders=[4])
    assert np.all(np.isnan(sync.amplitude_m))
    assert np.all(sync.condition_number > 1e8)
    # the default probes separate EO 1-12 from each other and from the static part
    for eo in range(1, 13):
        assert btt.engine_order_condition(PROBES, [eo]) < 10, eo


def test_speed_variation_inside_a_revolution_during_a_50_rpm_per_s_ramp():
    """Cubic shaft angle through the OPRs: exact; constant speed per revolution: tens of um.

    Linear interpolation of theta between two OPRs ``T`` apart at an acceleration ``a`` is
    wrong by ``a (t - t_k)(t_k+1 - t) / 2``, largest ``a T^2 / 8`` mid-revolution; at 3000 rpm
    and 50 rpm/s that is R a T^2 / 8 = 0.18 * 5.236 * 0.02^2 / 8 = 47 um of tip.
    """
    profile = Profile(2990.0, 50.0)
    stream = synthesise(profile, 80, lambda b, t: STATIC[b] + 0 * t)
    cubic = analyse(stream)
    truth = truth_grid(stream, cubic)
    assert np.nanmax(np.abs(cubic.deflection_m - truth)) < 1e-8
    linear = analyse(stream, shaft_angle_method='linear')
    err = np.abs(linear.deflection_m - truth_grid(stream, linear))
    a = 50 * RPM
    worst = R * a * (60 / 3000) ** 2 / 8
    assert 20e-6 < worst < 50e-6
    assert 0.7 * worst < np.nanmax(err) < 1.05 * worst


def test_clock_and_arrival_noise_give_the_rms_error_of_the_noise_model():
    """s_err = R Omega sigma_t with sigma_t^2 = sigma_noise^2 + q^2 / 12, q = 1 / clock.

    Arrivals get 20 ns Gaussian noise and are quantised to the 50 MHz clock; the OPR is exact
    here, so the prediction is the arrivals' alone.  12000 errors: the rms is known to 0.7 %.
    """
    profile = Profile(2900.0)
    stream = synthesise(profile, 600, sinusoid(3, AMP, PHASE))
    rng = np.random.default_rng(7)
    noisy = dict(stream)
    noisy['arrival_times_s'] = quantise(stream['arrival_times_s']
                                        + rng.normal(0, NOISE_S, stream['deflection_m'].size))
    result = analyse(noisy)
    err = result.deflection_m - truth_grid(stream, result)
    rms = math.sqrt(np.nanmean(err ** 2))
    sigma_t = math.sqrt(NOISE_S ** 2 + (1 / CLOCK_HZ) ** 2 / 12)
    predicted = R * 2900 * RPM * sigma_t
    assert predicted == pytest.approx(1.14e-6, rel=0.01)
    assert rms == pytest.approx(predicted, rel=0.03)
    assert btt.predicted_deflection_noise_m(2900 * RPM, R, NOISE_S, CLOCK_HZ,
                                            opr_quantised=False) == \
        pytest.approx(predicted, rel=1e-12)


def test_the_predicted_noise_includes_the_opr_and_matches_a_jittered_opr():
    profile = Profile(2900.0)
    stream = synthesise(profile, 600, sinusoid(3, AMP, PHASE))
    rng = np.random.default_rng(8)
    noisy = dict(stream)
    noisy['arrival_times_s'] = quantise(stream['arrival_times_s']
                                        + rng.normal(0, NOISE_S, stream['deflection_m'].size))
    jitter = 30e-9
    noisy['opr_times_s'] = quantise(stream['opr_times_s']
                                    + rng.normal(0, jitter, stream['opr_times_s'].size))
    result = analyse(noisy)
    err = result.deflection_m - truth_grid(stream, result)
    rms = math.sqrt(np.nanmean(err ** 2))
    arrivals_only = R * 2900 * RPM * math.sqrt(NOISE_S ** 2 + (1 / CLOCK_HZ) ** 2 / 12)
    assert rms > 1.2 * arrivals_only          # the OPR's share is visible ...
    predicted = btt.predicted_deflection_noise_m(2900 * RPM, R, NOISE_S, CLOCK_HZ,
                                                 opr_jitter_s=jitter)
    assert rms == pytest.approx(predicted, rel=0.05)   # ... and predicted


def test_identification_survives_mistuning_missed_and_spurious_pulses_and_a_run_up():
    """Every kept value is the truth despite mistuning, lost and extra pulses, a run-up.

    Blades 3 mm off their nominal place, 5 % missed pulses, 2 % spurious, a missed and a
    spurious OPR, during a 50 rpm/s run-up from 1000 rpm.
    """
    profile = Profile(1000.0, 50.0)
    offsets = np.array([3e-3, -2.5e-3, 0.5e-3, -3e-3, 1.5e-3])
    stream = synthesise(profile, 700, lambda b, t: offsets[b] + 80e-6 * np.sin(
        7 * profile.theta(t) + b))
    rng = np.random.default_rng(3)
    n = stream['arrival_times_s'].size
    kept = rng.random(n) > 0.05
    spurious_t = rng.uniform(stream['opr_times_s'][0], stream['opr_times_s'][-1], n // 50)
    times = np.concatenate([stream['arrival_times_s'][kept], spurious_t])
    probes = np.concatenate([stream['arrival_probes'][kept],
                             rng.integers(0, len(PROBES), spurious_t.size)])
    order = np.argsort(times)
    opr = np.delete(stream['opr_times_s'], [100, 400])
    opr = np.sort(np.append(opr, 0.5 * (opr[250] + opr[251]) + 0.001))
    result = btt.tip_deflections(times[order], probes[order], opr, config())
    truth = truth_grid({**stream, 'arrival_times_s': None}, result)
    missed = truth_grid({**stream, 'deflection_m': np.where(kept, 1.0, np.nan)}, result)
    got = np.isfinite(result.deflection_m)
    # all kept arrivals are found where they belong, the missed ones are empty ...
    assert np.array_equal(got, np.isfinite(missed) & np.isfinite(truth))
    assert np.nanmax(np.abs(result.deflection_m - truth)) < 1e-8
    # ... and the spurious pulses are rejected
    assert result.arrivals_rejected == spurious_t.size
    assert result.revolution[0] == 0 and result.revolution[-1] == 699


def sdof(wn, zeta, force, eo):
    """Steady-state SDOF response Re(F H(EO Omega) e^{i EO theta}), H = 1/(wn^2-w^2+2i z wn w)."""
    def h(omega):
        w = eo * omega
        return force / (wn ** 2 - w ** 2 + 2j * zeta * wn * w)
    return h


EO = 8
ZETA = 0.02
FN_HZ = np.array([400.0, 396.0, 404.0, 399.0, 408.0])   # mistuned blades
PEAK_M = np.array([200e-6, 150e-6, 180e-6, 220e-6, 120e-6])
SWEEP_START_RPM = 2600.0
SWEEP_REVS = 800     # 2600 -> ~3380 rpm at 50 rpm/s


def sweep(fn_hz=FN_HZ, static_scale=1.0, seed=None):
    """Return a 50 rpm/s run-up through blade b's EO 8 crossing (fn_hz / 8 * 60 rpm)."""
    profile = Profile(SWEEP_START_RPM, 50.0)
    wn = TWO_PI * np.asarray(fn_hz)
    force = PEAK_M * 2 * ZETA * wn ** 2 * np.exp(1j * np.arange(B))
    responses = [sdof(wn[b], ZETA, force[b], EO) for b in range(B)]
    static = STATIC * static_scale

    def deflection(b, t):
        omega = profile.omega(t)
        vib = responses[b](omega) * np.exp(1j * EO * profile.theta(t))
        return static[b] * (omega / (3000 * RPM)) ** 2 + vib.real

    stream = synthesise(profile, SWEEP_REVS, deflection)
    if seed is not None:
        rng = np.random.default_rng(seed)
        stream['arrival_times_s'] = quantise(
            stream['arrival_times_s'] + rng.normal(0, NOISE_S, stream['deflection_m'].size))
        stream['opr_times_s'] = quantise(stream['opr_times_s'])
    return stream


@pytest.fixture(scope='module')
def ideal_sweep():
    return sweep()


def test_resonance_fit_of_an_ideal_sweep(ideal_sweep):
    result = analyse(ideal_sweep)
    truth = truth_grid(ideal_sweep, result)
    assert np.nanmax(np.abs(result.deflection_m - truth)) < 1e-8
    fits = btt.find_resonances(result, engine_orders=range(1, 13))
    assert sorted(f.blade for f in fits) == list(range(B))
    for fit in fits:
        b = fit.blade
        assert fit.engine_order == EO
        assert fit.natural_frequency_hz == pytest.approx(FN_HZ[b], rel=1e-5)
        assert fit.damping_ratio == pytest.approx(ZETA, rel=1e-3)
        assert fit.amplitude_m == pytest.approx(PEAK_M[b], rel=1e-3)
        assert fit.resonance_speed_rpm == pytest.approx(FN_HZ[b] * 60 / EO, rel=1e-5)
        # the phase at resonance: Re(F/(2 i zeta wn^2) e^{i EO theta}): arg F - pi/2
        assert np.angle(np.exp(1j * (fit.phase_rad - b + math.pi / 2))) == \
            pytest.approx(0, abs=1e-3)
        assert fit.engine_order_cost_ratio < 0.1


@pytest.fixture(scope='module')
def baseline_runs():
    """Two healthy noisy sweeps: the baseline of every blade."""
    states = []
    for seed in (11, 12):
        result = analyse(sweep(seed=seed))
        states.append(btt.blade_state(btt.find_resonances(result, engine_orders=[EO]),
                                      blade_count=B))
    return states


def test_resonance_fit_of_a_noisy_sweep_and_its_standard_error(baseline_runs):
    for state in baseline_runs:
        rel = state.natural_frequency_hz / FN_HZ - 1
        assert np.max(np.abs(rel)) < 0.005          # the brief's 0.5 %
        # the fit's standard error: fn is measured to ~1e-5 and the error is of that size
        assert np.all(state.natural_frequency_se_hz / FN_HZ < 1e-4)
        assert np.all(np.abs(rel) < 6 * state.natural_frequency_se_hz / FN_HZ)
        assert np.all(np.abs(state.damping_ratio / ZETA - 1) < 0.02)


def test_the_blade_whose_natural_frequency_drops_1_percent_is_named(baseline_runs):
    baseline = btt.combine_states(baseline_runs)
    cracked_fn = FN_HZ.copy()
    cracked_fn[3] *= 0.99
    # through the disk's coupling other blades' fitted frequencies move too: the frequency
    # indicator names only the blade that moved most
    spread_fn = cracked_fn.copy()
    spread_fn[1] *= 1.004
    for seed, fn, named in ((21, FN_HZ, ()), (22, cracked_fn, (3,)), (23, spread_fn, (3,))):
        result = analyse(sweep(fn_hz=fn, seed=seed))
        state = btt.blade_state(btt.find_resonances(result, engine_orders=[EO]),
                                blade_count=B)
        decision = btt.detect_cracks(baseline, state)
        assert decision.cracked_blades == named
        # the damping is reported (not an alarm by default): unchanged here, |z| small
        assert np.all(np.abs(decision.damping_z) < decision.threshold_z)
        assert np.all(np.abs(decision.damping_change_rel) < 0.02)
        if named:
            assert decision.frequency_z[3] < -50
            assert abs(decision.frequency_z[1]) > (decision.threshold_z if fn is spread_fn
                                                    else -1.0)
            assert 'blade 3' in decision.explanation
            assert 'natural frequency' in decision.explanation
            assert decision.frequency_change_rel[3] == pytest.approx(-0.01, abs=5e-4)
        else:
            assert 'no blade' in decision.explanation


def constant_speed_state(static_scale, seed, revolutions=300):
    stream = synthesise(Profile(3000.0), revolutions,
                        lambda b, t: STATIC[b] * static_scale[b] + 0 * t)
    rng = np.random.default_rng(seed)
    stream['arrival_times_s'] = quantise(
        stream['arrival_times_s'] + rng.normal(0, NOISE_S, stream['deflection_m'].size))
    stream['opr_times_s'] = quantise(stream['opr_times_s'])
    return btt.blade_state(static=btt.static_deflection(analyse(stream)), blade_count=B)


def test_a_static_deflection_change_names_the_blade_and_a_common_change_does_not():
    """A crack softens its blade: the same load deflects it more (2 % for a 1 % fn drop).

    The noise model of the mean: 1.2 um per arrival, 1200 arrivals per blade: 0.035 um; a
    2 % change of blade 2's 300 um is 6 um; blade 4 (50 um) gains 1 um: z ~ 20.
    """
    ones = np.ones(B)
    baseline = constant_speed_state(ones, 31)
    assert np.all(baseline.static_deflection_se_m < 0.06e-6)
    assert np.all(baseline.static_deflection_se_m > 0.02e-6)
    healthy = btt.detect_cracks(baseline, constant_speed_state(ones, 32))
    assert healthy.cracked_blades == ()
    scaled = ones.copy()
    scaled[2] = 1.02
    cracked = btt.detect_cracks(baseline, constant_speed_state(scaled, 33))
    assert cracked.cracked_blades == (2,)
    assert 'static deflection' in cracked.explanation and 'blade 2' in cracked.explanation
    # a load change moves every blade alike: each against the others' median, nobody alarms
    common = btt.detect_cracks(baseline, constant_speed_state(1.03 * ones, 34))
    assert common.cracked_blades == ()


def test_one_cracked_blade_of_five_does_not_tilt_the_common_line_onto_a_healthy_one():
    """The rig's 5 blades (levels spread 21 % by mistuning): only the cracked one is named.

    Measured on the rig (1000 -> 2900 rpm run-up, crack 0.3 on blade 0, seed 0): blade 0's
    static deflection +5.36 um, the others within 0.2 um of their baselines (the truth:
    within 0.04 um), standard errors ~0.19 um.  Left out for blade 3, the others' robust
    line must not pass through blade 0: a line through the three healthy others predicts
    ~0 at blade 3, one through blade 0 too ~+2 um (what Siegel's repeated median gave).
    """
    level = np.array([198.45, 222.47, 216.81, 190.89, 179.66]) * 1e-6
    change = np.array([5.36, -0.2, 0.19, 0.0, 0.08]) * 1e-6
    var = np.full(5, 0.19e-6) ** 2
    out, out_var = detection._common_removed(change, var, True, level)
    z = out / np.sqrt(out_var)
    assert z[0] > 20
    assert np.all(np.abs(z[1:]) < 3), z
    # a load change (1 %: every deflection scaled, plus 0.5 um seen by all) still cancels
    # on every blade, the cracked one's change on top of it
    loaded = change + 0.01 * level + 0.5e-6
    out, out_var = detection._common_removed(loaded, var, True, level)
    z = out / np.sqrt(out_var)
    assert z[0] > 20 and np.all(np.abs(z[1:]) < 3), z


def test_a_named_blade_is_left_out_of_the_other_blades_common_line():
    """Measured on the transient suite's coast-down (depth 0.1 on blade 0, seed 2, 2900 rpm).

    The 3000-revolution windows against the baseline: blade 0 +0.60 um, the others within
    0.11 um (their own changes, the same noise realisation with and without the crack).  Left
    out for blade 4 (the smallest deflection, 32 um), the line through the other four passed
    through blade 0 and, extrapolated, gave blades 3 and 4 -0.81 and -1.05 um at z = 6.5 and
    6.7 (the monitor named blades 0, 3 and 4).  Named one at a time, blade 0 leaves the
    others' lines: blade 0 alone.
    """
    level = np.array([52.10, 76.79, 68.67, 41.88, 32.25]) * 1e-6
    change = np.array([0.60, -0.01, 0.11, 0.03, 0.04]) * 1e-6
    se = np.full(5, 0.05e-6)

    def state(static_m):
        static = btt.StaticDeflection(static_deflection_m=static_m, standard_error_m=se,
                                      per_probe_m=np.repeat(static_m[:, None], 4, axis=1),
                                      revolutions=3000, speed_rad_s=2900 * math.pi / 30)
        return btt.blade_state(static=static, blade_count=5)

    decision = btt.detect_cracks(state(level), state(level + change))
    assert decision.cracked_blades == (0,), decision.explanation
    assert decision.static_z[0] > decision.threshold_z
    assert np.all(np.abs(decision.static_change_m[1:]) < 0.2e-6), decision.static_change_m
    # the single pass (each blade's line through all four others) named 3 and 4 too
    out, out_var = detection._common_removed(change, 2 * se ** 2, True, level)
    assert np.all(np.abs(out[3:] / np.sqrt(out_var[3:])) > decision.threshold_z)
    # a healthy machine: nothing named, whatever the pass
    healthy = btt.detect_cracks(state(level), state(level + np.array(
        [-0.05, 0.04, 0.02, -0.03, 0.01]) * 1e-6))
    assert healthy.cracked_blades == ()


def test_inputs_are_validated_with_one_line_errors():
    with pytest.raises(ValueError, match=r'tip_radius_m=-1.0 .*allowed'):
        BttConfig(probe_angles_rad=PROBES, tip_radius_m=-1.0, blade_count=B)
    with pytest.raises(ValueError, match=r'probe_angles_rad=.*allowed'):
        BttConfig(probe_angles_rad=(), tip_radius_m=R, blade_count=B)
    with pytest.raises(ValueError, match=r'blade_count=0 .*allowed'):
        BttConfig(probe_angles_rad=PROBES, tip_radius_m=R, blade_count=0)
    with pytest.raises(ValueError, match=r'arrival_probes=.*allowed 0 to 3'):
        btt.tip_deflections([0.1, 0.2], [0, 4], np.arange(10) * 0.02, config())
    with pytest.raises(ValueError, match=r'arrival_times_s.*sorted'):
        btt.tip_deflections([0.2, 0.1], [0, 1], np.arange(10) * 0.02, config())
    with pytest.raises(ValueError, match=r'opr_times_s.*at least 4'):
        btt.tip_deflections([0.2], [0], [0.0, 0.02], config())


def test_the_static_deflection_fits_the_forcings_engine_order_out_of_the_probe_means():
    """A 40 um EO 7 vibration does not average out over the 4 unequal probes; fitted, it does.

    Blade ``b`` at probe ``p`` arrives at the shaft angle ``psi_p - alpha_b`` (to 1e-3 rad),
    so the probe means are biased by ``mean_p 40 um cos(7 (psi_p - alpha_b) + b)``.
    """
    profile = Profile(3000.0)
    amplitude = 40e-6
    stream = synthesise(profile, 60, lambda b, t: STATIC[b] + amplitude * np.cos(
        7 * profile.theta(t) + b))
    defl = analyse(stream)
    alpha = TWO_PI * np.arange(B) / B
    bias = np.array([np.mean(amplitude * np.cos(7 * (np.array(PROBES) - alpha[b]) + b))
                     for b in range(B)])
    assert np.max(np.abs(bias)) > 10e-6
    plain = btt.static_deflection(defl)
    np.testing.assert_allclose(plain.static_deflection_m, STATIC + bias, atol=0.5e-6)
    fitted = btt.static_deflection(defl, engine_orders=(7,))
    np.testing.assert_allclose(fitted.static_deflection_m, STATIC, atol=0.01e-6)
    # missed pulses: a revolution without a probe's pulse drops out of the scatter only
    keep = np.ones(stream['arrival_times_s'].size, dtype=bool)
    keep[::37] = False
    sparse = btt.tip_deflections(stream['arrival_times_s'][keep], stream['arrival_probes'][keep],
                                 stream['opr_times_s'], config())
    missed = btt.static_deflection(sparse, engine_orders=(7,))
    np.testing.assert_allclose(missed.static_deflection_m, STATIC, atol=0.01e-6)
    # two orders need 5 probes: with 4, the mean over the probes
    np.testing.assert_array_equal(
        btt.static_deflection(defl, engine_orders=(7, 14)).static_deflection_m,
        plain.static_deflection_m)
    with pytest.raises(ValueError, match='engine_orders'):
        btt.static_deflection(defl, engine_orders=(0,))


@pytest.mark.parametrize('orders', [(0,), (7.5,), ('seven',), (7, -1)])
def test_every_btt_entry_point_refuses_a_bad_engine_order_in_the_same_words(orders):
    """One validator: static, synchronous, resonance fits and the monitor name the value."""
    profile = Profile(3000.0)
    defl = analyse(synthesise(profile, 20, lambda b, t: STATIC[b] + 0 * t))
    calls = [lambda: btt.static_deflection(defl, engine_orders=orders),
             lambda: btt.synchronous_response(defl, engine_orders=orders),
             lambda: btt.find_resonances(defl, engine_orders=orders),
             lambda: btt.fit_resonance(defl, 0, orders, (300.0, 320.0)),
             lambda: BttMonitor(config(), engine_orders=orders)]
    for call in calls:
        with pytest.raises(ValueError) as info:
            call()
        message = str(info.value)
        assert message.startswith(f'engine_orders={orders!r} is out of range: allowed ')
        assert 'integers >= 1' in message and '\n' not in message
    # empty: no forcing order is fine for the static deflection only
    btt.static_deflection(defl, engine_orders=())
    for call in (lambda: btt.synchronous_response(defl, engine_orders=()),
                 lambda: BttMonitor(config(), engine_orders=())):
        with pytest.raises(ValueError, match=r'engine_orders=\(\) is out of range: allowed one '
                                             r'or more integers >= 1'):
            call()


def test_the_static_indicator_of_healthy_blades_is_standard_normal(seed0=100):
    """The stated noise model holds: 40 healthy pairs, 200 blades, ``E z^2 = 1``.

    A fresh baseline per pair, so the values are independent; their rms has a standard
    deviation of 1/sqrt(2 * 200) = 5 % (the standard errors estimated from 50 revolutions add
    ~2 %): the bounds are 4 of it.  Measured over 150 pairs: 0.99.
    """
    z = []
    ones = np.ones(B)
    for k in range(40):
        baseline = constant_speed_state(ones, seed0 + 2 * k, revolutions=50)
        current = constant_speed_state(ones, seed0 + 1 + 2 * k, revolutions=50)
        z.append(btt.detect_cracks(baseline, current).static_z)
    rms = math.sqrt(np.mean(np.square(z)))
    assert 0.8 < rms < 1.25


def test_a_stream_in_blocks_gives_the_deflections_of_the_whole_record():
    """BttStream: every revolution once, as when the record is analysed at once."""
    profile = Profile(1000.0, 50.0)
    stream = synthesise(profile, 300, lambda b, t: STATIC[b] + 80e-6 * np.sin(
        7 * profile.theta(t) + b))
    rng = np.random.default_rng(5)
    n = stream['arrival_times_s'].size
    kept = rng.random(n) > 0.05
    spurious_t = rng.uniform(0.0, stream['opr_times_s'][-1], n // 50)
    times = np.concatenate([stream['arrival_times_s'][kept], spurious_t])
    probes = np.concatenate([stream['arrival_probes'][kept],
                             rng.integers(0, len(PROBES), spurious_t.size)])
    order = np.argsort(times)
    times, probes = times[order], probes[order]
    opr = np.delete(stream['opr_times_s'], [40, 150])
    whole = btt.tip_deflections(times, probes, opr, config())
    feed = btt.BttStream(config())
    cuts = np.sort(rng.uniform(0.0, opr[-1], 40))
    parts = []
    for lo, hi in zip(np.concatenate([[-1.0], cuts]), np.concatenate([cuts, [np.inf]])):
        part = feed.push(times[(times > lo) & (times <= hi)], probes[(times > lo) & (times <= hi)],
                         opr[(opr > lo) & (opr <= hi)])
        if part is not None:
            parts.append(part)
    joined = btt.concatenate(parts)
    assert joined.revolution[0] == 0
    assert np.array_equal(joined.revolution, np.arange(joined.revolution.size))
    assert joined.revolution[-1] >= 290         # all but the last few (no lead yet)
    rows = joined.revolution.size
    assert np.array_equal(np.isfinite(joined.deflection_m),
                          np.isfinite(whole.deflection_m[:rows]))
    assert np.nanmax(np.abs(joined.deflection_m - whole.deflection_m[:rows])) < 1e-10
    np.testing.assert_array_equal(joined.rejected_per_revolution,
                                  whole.rejected_per_revolution[:rows])


def test_steady_stretches_and_a_baseline_file(tmp_path):
    """Constant speed, then a ramp: one steady stretch; a BladeState survives its file."""
    steady = synthesise(Profile(3000.0), 120, lambda b, t: STATIC[b] + 0 * t)
    result = analyse(steady)
    stretches = btt.steady_stretches(result, tolerance_rad_s=0.1)
    assert stretches == [slice(0, 120)]
    assert btt.steady_stretches(result, 0.1, margin_revolutions=8) == [slice(8, 112)]
    assert btt.steady_stretches(result, 0.1, min_revolutions=110, margin_revolutions=8) == []
    ramp = analyse(synthesise(Profile(1000.0, 50.0), 200, lambda b, t: STATIC[b] + 0 * t))
    # 50 rpm/s = 5.2 rad/s^2: 0.31 rad/s per revolution at 1000 rpm, 0.21 at 1500 rpm, so a
    # 1 rad/s tolerance holds 4-5 revolutions, never 20
    assert btt.steady_stretches(ramp, tolerance_rad_s=1.0, min_revolutions=20) == []
    short = btt.steady_stretches(ramp, tolerance_rad_s=1.0, min_revolutions=2)
    speed = ramp.revolution_speed_rad_s()
    assert sum(s.stop - s.start for s in short) == 200
    assert all(4 <= s.stop - s.start <= 5 and np.ptp(speed[s]) <= 1.0 for s in short[:-1])
    state = btt.blade_state(static=btt.static_deflection(result, stretches[0]), blade_count=B)
    assert np.all(np.isnan(state.natural_frequency_hz))
    path = tmp_path / 'btt_baseline.json'
    state.save(path)
    back = btt.BladeState.load(path)
    for name in btt.BladeState.ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(state, name))
    assert back.static_speed_rad_s == state.static_speed_rad_s and back.runs == 1
    path.write_text('{"engine_order": 8}')
    with pytest.raises(ValueError, match=r"btt_baseline_file=.* is not a BTT baseline: "
                                         r"KeyError"):
        btt.BladeState.load(path)


def test_probe_installation_errors_are_removed_by_the_offsets():
    """A probe at psi_p + d_p reads s - R d_p on every blade: given as offsets, it goes."""
    errors = np.array([1e-3, -2e-3, 0.5e-3, 0.0])       # rad: 0.18-0.36 mm at the tip
    eo = 3
    stream = synthesise(Profile(2900.0), 20, sinusoid(eo, AMP, PHASE),
                        probes=tuple(np.array(PROBES) + errors))
    result = analyse(stream)            # told the nominal angles
    plain = btt.synchronous_response(result, engine_orders=[eo])
    assert np.nanmax(np.abs(plain.amplitude_m[:, :, 0] - AMP)) > 20e-6
    fixed = btt.synchronous_response(result, engine_orders=[eo], offsets_m=-R * errors)
    np.testing.assert_allclose(fixed.amplitude_m[2:-2, :, 0], np.broadcast_to(AMP, (16, B)),
                               atol=1e-10)
    np.testing.assert_allclose(fixed.static_m[2:-2], np.broadcast_to(STATIC, (16, B)),
                               atol=1e-10)
    with pytest.raises(ValueError, match=r'offsets_m=.*allowed finite, \(4,\) or \(5, 4\)'):
        btt.synchronous_response(result, engine_orders=[eo], offsets_m=np.zeros(3))


def test_a_run_up_from_rest_is_counted_right():
    """From 0 rpm the first OPR interval is 2.4 times the next, more than a missed pulse's 2.

    The reference interval is the centred running median (edges repeated): over a monotone
    run of intervals it is the middle one, so it follows the run-up and only a real gap
    stands out.
    """
    profile = Profile(0.0, 50.0)
    stream = synthesise(profile, 120, lambda b, t: STATIC[b] + 0 * t)
    rng = np.random.default_rng(9)
    kept = rng.random(stream['arrival_times_s'].size) > 0.05
    opr = np.delete(stream['opr_times_s'], [60, 90, 91])       # and three missed OPRs
    result = btt.tip_deflections(stream['arrival_times_s'][kept],
                                 stream['arrival_probes'][kept], opr, config())
    assert result.opr_missed == 3
    truth = truth_grid({**stream, 'deflection_m': np.where(kept, stream['deflection_m'],
                                                           np.nan)}, result)
    assert result.revolution[0] == 0 and result.revolution[-1] == 119
    assert np.array_equal(np.isfinite(result.deflection_m), np.isfinite(truth))
    assert np.nanmax(np.abs(result.deflection_m - truth)) < 1e-8


def test_a_frequency_drop_beside_a_static_change_is_attributed_to_the_static_blade():
    """One decision with both indicators names the static blade; the frequency's is reported.

    The mistuned disk's blades share modes: at depth 0.4 on the rig's blade 0 the fitted
    frequency dropped most on blade 2 while the static deflection named blade 0 alone
    (doc/btt.md, "Detection table").  Hand-made states: blade 0's static deflection +8.6 um
    (z ~ 60 against 0.1 um standard errors), blade 2's frequency -2 % (z ~ 110).
    """
    n = np.arange(B)
    baseline = detection.BladeState(
        engine_order=7, natural_frequency_hz=400.0 + n, natural_frequency_se_hz=np.full(B, 0.05),
        damping_ratio=np.full(B, 0.01), static_deflection_m=(259.0 + n) * 1e-6,
        static_deflection_se_m=np.full(B, 0.1e-6), static_speed_rad_s=3200 * math.pi / 30,
        damping_ratio_se=np.full(B, 1e-4), resonance_speed_rpm=np.full(B, 3430.0))
    dropped = baseline.natural_frequency_hz * np.where(n == 2, 0.98, 1.0)
    softened = baseline.static_deflection_m + np.where(n == 0, 8.6e-6, 0.0)
    both = dataclasses.replace(baseline, natural_frequency_hz=dropped,
                               static_deflection_m=softened)
    decision = btt.detect_cracks(baseline, both)
    assert decision.cracked_blades == (0,), decision.explanation
    assert decision.frequency_z[2] < -decision.threshold_z      # measured, not named
    assert 'blade 2: first-bending natural frequency 2.' in decision.explanation
    assert 'not attributed to it' in decision.explanation
    alone = btt.detect_cracks(baseline, dataclasses.replace(baseline,
                                                            natural_frequency_hz=dropped))
    assert alone.cracked_blades == (2,) and 'not attributed' not in alone.explanation
    assert btt.attributed_blades((0,), (2,)) == (0,)
    assert btt.attributed_blades((), (2,)) == (2,)
    assert btt.attributed_blades((3, 1), (1,)) == (1, 3)
