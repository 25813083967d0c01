# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The monitor's natural-frequency indicator (analysis/btt_monitor.py) on the rig's BTT stream.

The rig (realistic sensor defaults, 1.5 % mistuning, seed 0, 1.5 rpm speed wander) runs
3150 -> 3750 -> 3150 -> 3750 rpm at 50 rpm/s through the blades' EO 7 first-bending crossing
(near 3430 rpm), with 2 s steady between the ramps.  The monitor learns each blade's natural
frequency from the first run-up and the first coast-down and judges the second run-up:

* healthy: every blade's fitted frequency is within 0.5 % of the rotor's eigen-analysis
  (``bladerotor modes``: the blade modes of the nodal diameter EO 7 excites on 5 blades,
  ND 2, at the crossing's speed), and no blade is named;
* blade 0 cracked (depth 0.3) from 29 s, between the learning sweeps and the judged one:
  the sweep names blade 0 alone by its natural frequency, and the words say the direction.

Measured (seed 0): healthy |z_f| <= 1.4 in the judged run-up; cracked blade 0 -2.01 %
(z = -40), the other blades -1.38 to +1.71 % (z -24 to +39: the disk's coupling spreads the
change; the frequency test is one-sided and names the blade that dropped most).  The
eigen-analysis tests bound the change: the fully open crack lowers blade 0's first bending
(a mode localised on it, 3.3 % below the healthy ND 2 modes), the closed crack is the
healthy rotor, and Eq. 15's law as an incremental stiffness never stiffens the blade.
"""

import math

import numpy as np
import pytest

from bladerotor_ros.analysis.btt import BttConfig
from bladerotor_ros.analysis.btt_monitor import BttMonitor, SweepFit
from bladerotor_ros.analysis.btt_status import (
    btt_status,
    crack_alarm,
    SILENT_BLOCKS,
    with_btt_crack,
)
from bladerotor_ros.model.config import RigConfig
from bladerotor_ros.model.faults import BreathingCrack, open_fraction
from bladerotor_ros.model.modal import modal_analysis
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.model.rotor import Rotor
from bladerotor_ros.model.simulation import RigSimulator

SWEEPS = ('0: speed_rpm=3150; 2: speed_rpm=3150; 14: speed_rpm=3750; 16: speed_rpm=3750; '
          '28: speed_rpm=3150; 30: speed_rpm=3150; 42: speed_rpm=3750')
SECONDS = 43.5
RIG = dict(speed_rpm=3150.0, mistuning=0.015, seed=0, speed_wander_rpm=1.5,
           speed_wander_bandwidth_hz=0.05)
CRACK = '; 29: crack_depth_ratio=0; 29.1: crack_depth_ratio=0.3'


def layout(cfg):
    return BttConfig(probe_angles_rad=tuple(cfg.btt_probe_angles_rad),
                     tip_radius_m=cfg.disk_outer_radius + cfg.blade_length,
                     blade_count=cfg.blade_count)


def run(scenario):
    """Return (config, monitor, sweep results) of the rig's stream fed in 10 ms blocks.

    A second monitor with ``defer_sweep_fits`` (as the node runs it) is fed the same blocks,
    its sweeps fitted and applied in the order returned: its results must be the first's.
    """
    cfg = RigConfig(dict(RIG, scenario=scenario))
    sim = RigSimulator(cfg)
    monitor = BttMonitor(layout(cfg), engine_orders=(7,))
    deferred = BttMonitor(layout(cfg), engine_orders=(7,), defer_sweep_fits=True)
    sweeps, later = [], []
    for _ in range(int(SECONDS / 0.01)):
        b = sim.step(int(cfg.sample_rate * 0.01)).btt
        sweeps += [r for r in monitor.push(b.arrival_times_s, b.arrival_probes, b.opr_times_s)
                   if r.source == 'resonance']
        later += [deferred.apply_sweep(r, r.fit()) for r in deferred.push(
            b.arrival_times_s, b.arrival_probes, b.opr_times_s) if isinstance(r, SweepFit)]
    assert len(later) == len(sweeps) and deferred.sweeps == monitor.sweeps
    for a, b in zip(sweeps, later):
        assert (a.phase, a.message, a.time_s, a.sweep) == (b.phase, b.message, b.time_s, b.sweep)
        for name in ('natural_frequency_hz', 'natural_frequency_se_hz', 'frequency_z',
                     'cracked'):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert deferred.cracked_blades == monitor.cracked_blades
    return cfg, monitor, sweeps


@pytest.fixture(scope='module')
def healthy():
    return run(SWEEPS)


@pytest.fixture(scope='module')
def cracked():
    return run(SWEEPS + CRACK)


def nd2_modes_hz(cfg, speed_rpm):
    """Return the blade first-bending modes of nodal diameter 2 at ``speed_rpm`` (Hz)."""
    rig = RigConfig(dict(RIG, speed_rpm=speed_rpm))
    return [m.frequency_hz for m in modal_analysis(Rotor.from_config(rig), rig.omega)
            if m.kind == 'blade' and m.nodal_diameter == 2 and m.frequency_hz < 600]


def test_healthy_sweeps_learn_each_blade_at_the_eigen_analysis_and_name_none(healthy):
    cfg, monitor, sweeps = healthy
    assert [(r.phase, r.sweep.split()[0]) for r in sweeps] == [
        ('learning', 'run-up'), ('learning', 'coast-down'), ('judging', 'run-up')]
    for r in sweeps:
        assert r.engine_order == 7
        for b in range(cfg.blade_count):
            modes = nd2_modes_hz(cfg, r.resonance_speed_rpm[b])
            assert len(modes) == 2, modes
            near = min(modes, key=lambda f: abs(f - r.natural_frequency_hz[b]))
            assert r.natural_frequency_hz[b] == pytest.approx(near, rel=0.005), (b, modes)
            # the crossing: EO 7 times the shaft speed meets the blade's frequency
            assert r.resonance_speed_rpm[b] == pytest.approx(near / 7 * 60, rel=0.005)
    judged = sweeps[-1]
    assert judged.cracked_blades == ()
    assert np.all(np.abs(judged.frequency_z) < judged.decision.threshold_z)
    assert 'no blade changed' in judged.message
    level, message, values = btt_status(monitor)
    assert level == 'OK' and monitor.fault is None, message
    assert crack_alarm(False, monitor) is False


def test_a_cracked_blade_is_named_by_its_natural_frequency_and_its_direction(cracked):
    cfg, monitor, sweeps = cracked
    learned, judged = sweeps[:2], sweeps[2]
    assert [r.phase for r in learned] == ['learning', 'learning']
    assert judged.phase == 'judging' and judged.source == 'resonance'
    # the sweep's decision has no static part: blade 0 is named by its frequency
    assert np.all(np.isnan(judged.static_z))
    assert judged.cracked_blades == (0,)
    z = judged.frequency_z
    assert abs(z[0]) > judged.decision.threshold_z and abs(z[0]) == np.nanmax(np.abs(z))
    change = judged.frequency_change_rel[0]
    direction = 'below' if change < 0 else 'above'
    words = judged.message
    assert 'blade 0' in words and 'first-bending natural frequency' in words
    assert f'% {direction} its own baseline at the EO 7 crossing near' in words
    crossing = int(words.split('crossing near ')[1].split()[0])
    # the healthy EO 7 crossing of the eigen-analysis, moved by the crack (-1.5 % measured)
    assert crossing == pytest.approx(min(nd2_modes_hz(cfg, crossing)) / 7 * 60, rel=0.02)
    # a crack softens its blade: below the healthy frequency, above the fully open crack's
    # (the eigen-analysis tests below: -3.1 to -3.3 %)
    assert -0.033 < change < 0
    # the monitor's verdict: the BTT status, the crack status and the crack alarm
    level, message, values = btt_status(monitor)
    assert level == 'ERROR' and 'blade 0' in message
    assert dict(values)['btt_cracked_blades'].split(',')[0] == '0'
    level, message, values = with_btt_crack('OK', 'no crack indication', [
        ('crack_detected', 'false')], monitor)
    assert level == 'ERROR' and dict(values)['crack_detected'] == 'true'
    assert message.startswith('blade tip timing: ') and 'natural frequency' in message
    assert crack_alarm(False, monitor) is True


def _cracked_blade_modes(factor, rpm=3450.0):
    """Return [(f Hz, blade 0's share)] of the blade modes with ``factor`` of the open crack."""
    cfg = RigConfig(dict(RIG, speed_rpm=rpm, crack_depth_ratio=0.3, crack_blades=[0]))
    rotor = Rotor.from_config(cfg)
    blade = rotor.blades[0]
    crack = BreathingCrack(0, 0.3, cfg.crack_position)
    row = rotor.curvature_row(0, crack.position * blade.length)
    drop = blade.bending_rigidity ** 2 / crack.open_stiffness(
        blade.bending_rigidity, blade.thickness, cfg.poisson_ratio)
    a, _ = rotor.state_matrix(cfg.omega, -factor * drop * np.outer(row, row))
    lam, vec = np.linalg.eig(a)
    n, out = rotor.n_dof, []
    for k in np.flatnonzero(lam.imag > 0):
        energy = [np.linalg.norm(vec[:n, k][s]) ** 2 for s in rotor.blade_slices]
        f = lam[k].imag / (2 * math.pi)
        if 300 < f < 600 and sum(energy) > 0.5 * np.linalg.norm(vec[:n, k]) ** 2:
            out.append((f, energy[0] / sum(energy)))
    return sorted(out)


def test_eigen_analysis_the_open_crack_lowers_the_cracked_blades_first_bending():
    closed = [f for f, _ in _cracked_blade_modes(0.0)]
    rig = RigConfig(dict(RIG, speed_rpm=3450.0))
    modes = sorted(m.frequency_hz for m in modal_analysis(Rotor.from_config(rig), rig.omega)
                   if m.kind == 'blade' and m.frequency_hz < 600)
    np.testing.assert_allclose(closed, modes, rtol=1e-9)   # closed: the healthy rotor
    healthy = nd2_modes_hz(None, 3450.0)
    f_open, share = min(_cracked_blade_modes(1.0))
    assert share > 0.8                                    # localised on the cracked blade
    drop = f_open / min(healthy) - 1
    assert -0.045 < drop < -0.025, drop                   # measured -3.1 % (386.7 Hz)


@pytest.mark.parametrize('depth', [1e-6, 0.1, 0.3, 0.6, 0.9])
def test_eq15_law_never_stiffens_the_blade_and_integrates_the_open_fraction(depth):
    """The crack force ``F(kappa) = int_0^kappa xi(s)^3 ds / k_c`` (Eq. 15 as incremental law).

    Against a quadrature of the open fraction (``xi = (y0 - y_tip) / a``,
    ``y0 = sigma_d / (E kappa)``; :func:`open_fraction`): fully open ``F = kappa / k_c`` up to
    the curvature where the crack starts to close, constant once it is closed, and a slope
    ``xi^3 / k_c`` between 0 and ``1 / k_c``: a partly open crack never makes the blade stiffer
    than a healthy one (Eq. 15 read as a secant law, ``xi(kappa)^3 kappa``, did).
    """
    from scipy.integrate import quad

    from bladerotor_ros.model.crack_kernel import crack_force
    cfg = RigConfig(dict(RIG, speed_rpm=3450.0))
    crack = BreathingCrack(0, depth, cfg.crack_position)
    sigma_d = crack.centrifugal_stress(cfg.omega, cfg.density, cfg.disk_outer_radius,
                                       cfg.blade_length)
    youngs, h = cfg.youngs_modulus, cfg.blade_thickness
    top, tip = h / 2, h / 2 - depth * h
    kappa_closing = sigma_d / (youngs * top)          # the crack starts to close
    kc_inv = 1 / 7.0                                  # any open-crack compliance
    kappa_closed = sigma_d / (youngs * tip) if tip > 0 else 4 * kappa_closing
    kappa = np.concatenate([np.linspace(-4.0, 4.0, 801) * kappa_closing,   # and the closing:
                            np.linspace(kappa_closing, min(kappa_closed, 4 * kappa_closing), 40)])
    force, xi, slope = np.array([crack_force(k, kc_inv, sigma_d, youngs, top, tip)
                                 for k in kappa]).T
    np.testing.assert_allclose(xi, open_fraction(kappa, sigma_d, youngs, h, depth), atol=1e-12)
    kinks = [kappa_closing] + ([sigma_d / (youngs * tip)] if tip != 0 else [])

    def integral(k):
        inside = [p for p in kinks if min(0, k) < p < max(0, k)]
        return quad(lambda s: float(open_fraction(s, sigma_d, youngs, h, depth)) ** 3, 0.0, k,
                    points=inside or None, epsabs=0, epsrel=1e-11)[0] * kc_inv

    reference = np.array([integral(k) for k in kappa])
    np.testing.assert_allclose(force, reference, rtol=1e-8, atol=1e-12 * kappa_closing * kc_inv)
    np.testing.assert_allclose(slope, xi ** 3 * kc_inv, rtol=1e-12)
    assert np.all(slope >= 0) and np.all(slope <= kc_inv)
    opening = (kappa >= 0) & (kappa <= kappa_closing)
    np.testing.assert_allclose(force[opening], kappa[opening] * kc_inv, rtol=1e-12)
    partly = (xi > 0.01) & (xi < 0.99)
    assert np.count_nonzero(partly) > 20


def test_the_status_is_never_ok_while_tip_timing_is_not_working():
    cfg = RigConfig(RIG)
    config = layout(cfg)
    period = 60 / 3150
    fresh = BttMonitor(config)
    assert btt_status(fresh)[0] == 'OK'                  # nothing received yet: waiting
    level, message, _ = btt_status(fresh, blocks_without_btt=SILENT_BLOCKS)
    assert level == 'WARN' and 'not working' in message
    silent_probes = BttMonitor(config)
    for k in range(10):                                  # OPR pulses, no arrival
        silent_probes.push([], [], [k * period])
    level, message, _ = btt_status(silent_probes)
    assert level == 'WARN' and 'no blade arrival' in message, message
    silent_opr = BttMonitor(config)
    arrivals = np.arange(3 * config.blade_count * config.probe_count) * period / 20
    silent_opr.push(arrivals, np.arange(arrivals.size) % config.probe_count, [])
    level, message, _ = btt_status(silent_opr)
    assert level == 'WARN' and 'no OPR pulse' in message, message


def test_new_inputs_are_validated_with_one_line_errors():
    config = layout(RigConfig(RIG))
    with pytest.raises(ConfigError, match='engine_orders'):
        BttMonitor(config, engine_orders=(0,))
    with pytest.raises(ConfigError, match='frequency_baseline_sweeps'):
        BttMonitor(config, frequency_baseline_sweeps=0)
