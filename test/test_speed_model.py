# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The speed-parametric ramp model against an independent fine-step reference (doc/model.md 6).

A 50 rpm/s run-up through the first critical speed (~2418 rpm) of the default rotor
(healthy, unbalance only): the stepper (a model update where ramp_interval's bound puts it,
11-14 rpm there, one eigen-analysis per RAMP_BAND_RPM band) against an exponential-midpoint
integration of Eq. 12 with the rotor's matrices at every 2 ms (``scipy.linalg.expm`` of the
system at the step's mid speed with its constant load; nothing of the stepper's segment,
schedule or modes).  In
the rotating frame the 1x response is the probe's (xi, eta) itself, so the 1x phasor is the
demodulated probe signal, sample by sample, in both.
"""

import math

import numpy as np
import pytest
import scipy.linalg

from bladerotor_ros.model import schedule, segment
from bladerotor_ros.model.config import IDEALISED, RigConfig
from bladerotor_ros.model.rotor import Rotor
from bladerotor_ros.model.simulation import RigSimulator, simulate

FS = 2000.0
RPM0, RPM1, SPAN_S = 2200.0, 2600.0, 8.0            # 50 rpm/s through the critical
SETTINGS = {**IDEALISED, 'aero_enabled': False, 'eccentricity': 1e-5, 'sample_rate': FS,
            'speed_rpm': RPM0}
RAMP = f'0: speed_rpm={RPM0}; {SPAN_S}: speed_rpm={RPM1}'
H_REF = 2e-3


def _rpm(omega):
    return omega * 60.0 / (2.0 * math.pi)


def _reference(cfg):
    """Return times (s) and the probe's rotating-frame phasor xi + i eta (m), fine steps."""
    rotor = Rotor.from_config(cfg)
    n = rotor.n_dof
    omega0 = RPM0 * 2.0 * math.pi / 60.0
    alpha = (RPM1 - RPM0) * 2.0 * math.pi / 60.0 / SPAN_S

    def system(omega, acc):
        mat = rotor.matrices(omega)
        m_inv = np.linalg.inv(mat.M)
        a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ mat.K, -m_inv @ mat.C]])
        load = (cfg.eccentricity * omega ** 2 * rotor.unbalance_shape
                - acc * (rotor.inertial_shape + cfg.eccentricity
                         * rotor.unbalance_tangential_shape))
        return a, np.concatenate([np.zeros(n), m_inv @ load])

    a, b = system(omega0, 0.0)
    x = -np.linalg.solve(a, b)                       # steady state at the start speed
    steps = int(round(SPAN_S / H_REF))
    out = np.empty(steps + 1, dtype=complex)
    out[0] = complex(*(rotor.probe_rows @ x[:n]))
    aug = np.zeros((2 * n + 1, 2 * n + 1))
    for i in range(steps):
        a, b = system(omega0 + alpha * (i + 0.5) * H_REF, alpha)
        aug[:2 * n, :2 * n], aug[:2 * n, -1] = a, b
        prop = scipy.linalg.expm(aug * H_REF)
        x = prop[:2 * n, :2 * n] @ x + prop[:2 * n, -1]
        out[i + 1] = complex(*(rotor.probe_rows @ x[:n]))
    return np.arange(steps + 1) * H_REF, out


@pytest.fixture(scope='module')
def run_up():
    cfg = RigConfig({**SETTINGS, 'scenario': RAMP})
    t_ref, ref = _reference(cfg)
    rec = simulate(cfg, SPAN_S)
    one_x = (rec['x'] + 1j * rec['y']) * np.exp(-1j * np.unwrap(rec['shaft_angle']))
    keep = rec['t'] <= t_ref[-1]
    ref_at = np.interp(rec['t'][keep], t_ref, ref.real) + 1j * np.interp(
        rec['t'][keep], t_ref, ref.imag)
    return rec['speed'][keep], one_x[keep], ref_at


def test_run_up_1x_matches_the_fine_reference_within_1_percent(run_up):
    speed, one_x, ref = run_up
    peak_ref = np.abs(ref).max()
    assert 1.2e-4 < peak_ref < 1.0e-3  # a resonance: ~18x the 1e-5 m eccentricity at 50 rpm/s
    # amplitude and phase, at every sample of the sweep (measured: 0.38 % and 0.012 rad; at
    # a fixed 15 rpm update 0.71 %, 20 rpm 1.2 %)
    assert np.abs(np.abs(one_x) - np.abs(ref)).max() < 0.01 * peak_ref
    assert np.abs(np.angle(one_x / ref)).max() < 0.01 * math.pi     # < 0.031 rad
    # the complex 1x (amplitude and phase together): 0.39 % of the peak (1.75 % at a 10 rpm
    # update before the periodic response had the system's and the unbalance's change
    # with the speed: it was exact for frozen dynamics only)
    assert np.abs(one_x - ref).max() < 0.01 * peak_ref
    # the peak: its height and the speed where it is
    assert np.abs(one_x).max() == pytest.approx(peak_ref, rel=0.01)
    rpm_peak, rpm_peak_ref = _rpm(speed[np.argmax(np.abs(one_x))]), _rpm(
        speed[np.argmax(np.abs(ref))])
    assert 2380.0 < rpm_peak_ref < 2460.0
    assert abs(rpm_peak - rpm_peak_ref) < 0.01 * rpm_peak_ref
    assert abs(rpm_peak - rpm_peak_ref) < 5.0      # and in absolute terms, 5 rpm


def test_ramp_takes_one_eigen_analysis_per_band(monkeypatch):
    # 8 s of 50 rpm/s = 400 rpm: 9 bands of 50 rpm at most, not one per 10 ms tick (800)
    calls = []
    real = np.linalg.eig
    monkeypatch.setattr(segment.np.linalg, 'eig', lambda a: calls.append(1) or real(a))
    sim = RigSimulator(RigConfig({**SETTINGS, 'scenario': RAMP}))
    sim.step(int(SPAN_S * FS))
    assert 1 <= len(calls) <= 400 / segment.RAMP_BAND_RPM + 3


def test_constant_speed_is_unchanged_by_the_band_model():
    # a constant speed never uses a band: the same samples with bands switched off
    cfg = RigConfig({'crack_depth_ratio': 0.3, 'sample_rate': FS})
    with_bands = RigSimulator(cfg).step(3000).data
    old = segment.RAMP_BAND_RPM
    try:
        segment.RAMP_BAND_RPM = 0.0
        segment._CACHES.clear()
        without = RigSimulator(cfg).step(3000).data
    finally:
        segment.RAMP_BAND_RPM = old
    np.testing.assert_array_equal(with_bands, without)



def _blade_run_up(update_rpm, band_rpm):
    """Return speed (rpm), shaft angle (rad) and blade tip deflections (N, N_d) of a run-up.

    3300 -> 3600 rpm at 50 rpm/s through the blades' first-bending crossings with the
    vane-passing order 7 (~403 Hz = 7 x 3460 rpm; `bladerotor modes`), idealised (aero load
    only); the tips every 5th sample (4 kHz), from the state (RotorSnapshot).
    """
    old = schedule.RAMP_UPDATE_RPM, segment.RAMP_BAND_RPM
    try:
        schedule.RAMP_UPDATE_RPM, segment.RAMP_BAND_RPM = update_rpm, band_rpm
        segment._CACHES.clear()
        cfg = RigConfig({**IDEALISED, 'sample_rate': 10000.0, 'speed_rpm': 3300.0,
                         'scenario': '0: speed_rpm=3300; 6: speed_rpm=3600'})
        sim = RigSimulator(cfg)
        rpm, theta, tips = [], [], []
        for _ in range(6 * 2000):
            block = sim.step(5)
            snap = sim.snapshot()
            rpm.append(block.speed[-1] * 30 / math.pi)
            theta.append(snap.shaft_angle_rad)
            tips.append(snap.blade_tip_deflection_m)
    finally:
        schedule.RAMP_UPDATE_RPM, segment.RAMP_BAND_RPM = old
        segment._CACHES.clear()
    return np.array(rpm), np.unwrap(theta), np.array(tips)


def _order_7(theta, tips):
    """Return the 7x phasor of each blade's tip deflection, averaged over one revolution."""
    demodulated = tips * np.exp(-7j * theta)[:, None]
    window = int(round(2000 * 60 / 3450))                 # samples of one revolution
    kernel = np.ones(window) / window
    return 2 * np.stack([np.convolve(c, kernel, 'valid') for c in demodulated.T], axis=1)


def test_blade_engine_order_crossing_matches_a_fine_model_update():
    # the reference: the model updated at every 10 ms grid point (0.5 rpm), each with its own
    # eigen-analysis; the stepper: where ramp_interval's bound puts it (15-17 rpm there) in
    # RAMP_BAND_RPM bands.  Measured: the 7x amplitude within 0.12 % of its peak (the same at
    # a fixed 15 rpm, 0.20 % at 20, 0.60 % at 30; 0.9 % with the periodic response
    # to first order in the time from the segment's middle, 5.6 % without the chirp terms),
    # the phase within 0.0024 rad; the peak a few rpm off: the resonance is flat-topped, so
    # that much of its height moves the maximum that far
    rpm, theta, tips_ref = _blade_run_up(1e-3, 0.0)
    _, _, tips = _blade_run_up(schedule.RAMP_UPDATE_RPM, segment.RAMP_BAND_RPM)
    ref, new = _order_7(theta, tips_ref), _order_7(theta, tips)
    speed = rpm[len(rpm) - len(ref):]
    peak = np.abs(ref).max(axis=0)
    assert np.all(peak > 10e-6)                              # m: a resonance (~36 um)
    assert np.all(np.abs(np.abs(new) - np.abs(ref)).max(axis=0) < 0.01 * peak)
    # and the second-order term of the periodic response is there (without it 0.9 %)
    assert np.all(np.abs(np.abs(new) - np.abs(ref)).max(axis=0) < 0.003 * peak)
    big = np.abs(ref) > 0.1 * peak
    assert np.abs(np.angle(new / ref)[big]).max() < 0.01 * math.pi
    peak_rpm = speed[np.argmax(np.abs(ref), axis=0)]
    assert np.all((3400 < peak_rpm) & (peak_rpm < 3550))
    assert np.abs(speed[np.argmax(np.abs(new), axis=0)] - peak_rpm).max() < 0.01 * 3450


def _updates(settings, rpm0, rpm1, rate_rpm_s=50.0):
    """Return the start speed (rpm) and speed change (rpm) of each model update of a ramp."""
    cfg = RigConfig({**settings, 'speed_rpm': rpm0, 'scenario': (
        f'0: speed_rpm={rpm0}; {abs(rpm1 - rpm0) / rate_rpm_s}: speed_rpm={rpm1}')})
    plan = schedule.ScenarioSchedule()
    plan.configure(cfg, cfg.sample_rate, rotor=Rotor.from_config(cfg))
    fs, index, end = cfg.sample_rate, 0, int(abs(rpm1 - rpm0) / rate_rpm_s * cfg.sample_rate)
    starts, changes = [], []
    while index < end - int(fs * schedule.SCENARIO_TICK_S):
        nxt = plan.next_tick(index)
        starts.append(rpm0 + rate_rpm_s * index / fs)
        changes.append(rate_rpm_s * (nxt - index) / fs)
        index = nxt
    return np.array(starts), np.array(changes)


def test_ramp_updates_are_short_at_the_resonances_and_long_between():
    # the realistic defaults with a crack, 50 rpm/s from below the first critical (~2418
    # rpm, test above) past the blades' EO 7 crossings (3400-3550 rpm, test above)
    starts, changes = _updates({'crack_depth_ratio': 0.3}, 2200.0, 4900.0)
    ends = starts + changes
    assert np.all(changes[(ends > 2390) & (starts < 2450)] <= 15.0)
    assert np.all(changes[(ends > 3400) & (starts < 3460)] <= 20.0)
    far = ((starts > 2900) & (ends < 3150)) | ((starts > 3800) & (ends < 4800))
    assert far.sum() > 10 and np.median(changes[far]) >= 50.0
    # the bench's run-up (2900 -> ~3650 rpm in its 15 s): fewer than half of the updates of
    # a fixed 15 rpm (the ramp's cost over a constant speed is ~1.6 ms per update)
    bench = (starts >= 2900) & (starts < 3650)
    assert bench.sum() < 0.5 * 750 / 15


def test_cracked_run_up_blade_deflection_matches_a_fine_model_update():
    # off the resonances a cracked blade's tip deflection (BTT truth) over the long updates
    # (60 rpm at 2900-3150 rpm) against a model update every 10 ms grid point (0.5 rpm).
    # Measured: within 42 nm (12-42 nm per 50 rpm); with the crack's centrifugal stress
    # held at each segment's mid speed it was a sawtooth of +-250 nm over each update
    # (the stress ~ Omega^2 moves the crack's opening, 0.23 um per 2 % at 3100 rpm), and
    # 125-155 nm at a fixed 15 rpm update
    cfg = RigConfig({'crack_depth_ratio': 0.3,
                     'scenario': '0: speed_rpm=2900; 40: speed_rpm=4900'})

    def deflections(update_rpm):
        old = schedule.RAMP_UPDATE_RPM
        try:
            schedule.RAMP_UPDATE_RPM = update_rpm
            segment._CACHES.clear()
            sim = RigSimulator(cfg)
            truth = [sim.step(2500).btt.truth for _ in range(20)]         # 5 s, 250 rpm
        finally:
            schedule.RAMP_UPDATE_RPM = old
            segment._CACHES.clear()
        return (np.concatenate([t.deflection_m for t in truth]),
                np.concatenate([t.blade for t in truth]))

    ref, blades = deflections(1e-3)
    new, blades_new = deflections(None)
    np.testing.assert_array_equal(blades, blades_new)
    cracked = blades == 0
    assert np.ptp(ref[cracked]) > 5e-6                          # m: the blade vibrates
    assert np.abs(new - ref).max() < 0.1e-6
