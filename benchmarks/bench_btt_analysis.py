# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""BTT analysis (analysis/btt/): CPU cost, and the resonance fit on a transient sweep.

Streams are synthesised here from the arrival condition (doc/btt.md): 5 blades, the default
4 probes, R = 0.18 m.

* ``cost``: CPU seconds of :func:`tip_deflections` per hour of data at 2900 rpm, of
  :class:`BttStream` per 0.1 s block, and of :func:`find_resonances` on a run-up.
* ``transient``: the fit is quasi-steady (the steady-state SDOF response at each speed); a
  real run-up is a transient.  Each blade's response here is integrated through the run-up
  (``z'' + 2 zeta wn z' + wn^2 z = F e^{i EO theta(t)}``, DOP853, rtol 1e-9), and the fitted
  natural frequency, damping and amplitude are compared with the true ones.  About 50 s per
  case.
* ``rig``: the rig's own BTT stream (model/btt.py) of a 16 s run-up 3150 -> 3750 rpm at 50
  rpm/s through EO 7 of the first blade bending, ideal and realistic sensor: blade
  identification and deflection error against the sensor's truth, and every crossing
  found with the nearest blade mode of ``bladerotor modes`` at its speed.
* ``crack``: blade 0 cracked (``--depths``) in that run-up; the rig's BTT sensor ideal and
  the sensor model applied here with independent seeds (the rig's seed also draws the
  mistuning, which must stay); each blade's fn at EO 7 against a baseline of two healthy
  runs: the change per blade, blade 0's z and the blades named.  ``--steady-s``: the
  constant speed before the run-up, over which the static deflection is averaged.

    python benchmarks/bench_btt_analysis.py [--sections cost transient rig]
        [--cases 50:0.02 50:0.005 200:0.02]
"""

import argparse
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from bladerotor_ros.analysis import btt

TWO_PI = 2 * math.pi
RPM = TWO_PI / 60
R = 0.18
B = 5
CONFIG = btt.BttConfig(tip_radius_m=R, blade_count=B)
STATIC = np.array([120e-6, -80e-6, 300e-6, 0.0, 50e-6])
FN_HZ = np.array([400.0, 396.0, 404.0, 399.0, 408.0])
PEAK_M = np.array([200e-6, 150e-6, 180e-6, 220e-6, 120e-6])
EO = 8


class Ramp:
    def __init__(self, rpm0, rpm_per_s):
        self.w0, self.a = rpm0 * RPM, rpm_per_s * RPM

    def theta(self, t):
        return self.w0 * t + 0.5 * self.a * t * t

    def omega(self, t):
        return self.w0 + self.a * t

    def time_of(self, angle):
        if self.a == 0:
            return angle / self.w0
        return (np.sqrt(self.w0 ** 2 + 2 * self.a * angle) - self.w0) / self.a


def synthesise(ramp, revolutions, deflection):
    times, probes = [], []
    n = np.arange(revolutions)
    for b in range(B):
        for p, psi in enumerate(CONFIG.probe_angles_rad):
            target = np.mod(psi - TWO_PI * b / B, TWO_PI) + TWO_PI * n
            t = ramp.time_of(target)
            for _ in range(30):
                t = ramp.time_of(target - deflection(b, t) / R)
            times.append(t)
            probes.append(np.full(n.size, p))
    times, probes = np.concatenate(times), np.concatenate(probes)
    order = np.argsort(times)
    return times[order], probes[order], ramp.time_of(TWO_PI * np.arange(revolutions + 2))


def cost():
    ramp = Ramp(2900.0, 0.0)
    revs = 2 * 2900
    t, p, opr = synthesise(ramp, revs, lambda b, t: STATIC[b] + 0 * t)
    start = time.process_time()
    btt.tip_deflections(t, p, opr, CONFIG)
    offline = time.process_time() - start
    print(f'tip_deflections: {t.size} arrivals (2 min at 2900 rpm) in {offline:.2f} CPU s '
          f'= {offline * 30:.1f} CPU s per hour of data')
    feed = btt.BttStream(CONFIG)
    blocks = int(t[-1] / 0.1) + 1
    start = time.process_time()
    for k in range(blocks):
        lo, hi = 0.1 * k, 0.1 * (k + 1)
        m = (t >= lo) & (t < hi)
        feed.push(t[m], p[m], opr[(opr >= lo) & (opr < hi)])
    stream = time.process_time() - start
    print(f'BttStream: {blocks} blocks of 0.1 s, {1e3 * stream / blocks:.1f} CPU ms per block '
          f'({100 * stream / (0.1 * blocks):.1f} % of real time)')
    defl = sweep(50.0, 0.02, transient=False)
    start = time.process_time()
    fits = btt.find_resonances(defl, engine_orders=range(1, 13))
    fit_cpu = time.process_time() - start
    print(f'find_resonances: {len(fits)} crossings, 12 candidate orders, {fit_cpu:.2f} CPU s')


def sweep(rate, zeta, transient):
    """Return the TipDeflections of a run-up 2600 rpm -> through EO 8 of every blade."""
    ramp = Ramp(2600.0, rate)
    end_rpm = 3400.0
    t_end = (end_rpm - 2600.0) / rate
    revs = int(ramp.theta(t_end) / TWO_PI)
    wn = TWO_PI * FN_HZ
    force = PEAK_M * 2 * zeta * wn ** 2 * np.exp(1j * np.arange(B))
    if transient:
        def rhs(t, y):
            z, v = y[:B] + 1j * y[B:2 * B], y[2 * B:3 * B] + 1j * y[3 * B:]
            acc = force * np.exp(1j * EO * ramp.theta(t)) - 2 * zeta * wn * v - wn ** 2 * z
            return np.concatenate([v.real, v.imag, acc.real, acc.imag])
        w0 = EO * ramp.omega(0.0)
        z0 = force / (wn ** 2 - w0 ** 2 + 2j * zeta * wn * w0)
        v0 = 1j * w0 * z0
        sol = solve_ivp(rhs, (0, ramp.time_of(TWO_PI * (revs + 2))),
                        np.concatenate([z0.real, z0.imag, v0.real, v0.imag]),
                        method='DOP853', rtol=1e-9, atol=1e-13, dense_output=True)

        def vib(b, t):
            return sol.sol(np.atleast_1d(t))[b].reshape(np.shape(t))
    else:
        def vib(b, t):
            w = EO * ramp.omega(t)
            h = force[b] / (wn[b] ** 2 - w ** 2 + 2j * zeta * wn[b] * w)
            return (h * np.exp(1j * EO * ramp.theta(t))).real

    def deflection(b, t):
        return STATIC[b] * (ramp.omega(t) / (3000 * RPM)) ** 2 + vib(b, t)

    t, p, opr = synthesise(ramp, revs, deflection)
    return btt.tip_deflections(t, p, opr, CONFIG)


def transient(cases):
    print('| sweep rpm/s | zeta | fn error % (5 blades) | zeta / true | amplitude / true |')
    print('| --- | --- | --- | --- | --- |')
    for case in cases:
        rate, zeta = (float(v) for v in case.split(':'))
        fits = btt.find_resonances(sweep(rate, zeta, transient=True), engine_orders=[EO])
        fn = [100 * (f.natural_frequency_hz / FN_HZ[f.blade] - 1) for f in fits]
        z = [f.damping_ratio / zeta for f in fits]
        amp = [f.amplitude_m / PEAK_M[f.blade] for f in fits]
        print(f'| {rate:g} | {zeta:g} | {min(fn):+.3f} to {max(fn):+.3f} | '
              f'{min(z):.3f}-{max(z):.3f} | {min(amp):.3f}-{max(amp):.3f} |', flush=True)


def rig(seconds=16.0):
    """Analyse the rig's own BTT stream of a run-up through EO 7; compare with the modes."""
    from bladerotor_ros.model.btt import concatenate
    from bladerotor_ros.model.config import IDEALISED, RigConfig
    from bladerotor_ros.model.modal import modal_analysis
    from bladerotor_ros.model.rotor import Rotor
    from bladerotor_ros.model.simulation import RigSimulator
    ramp = {'mistuning': 0.015, 'speed_rpm': 3150.0,
            'scenario': '2: speed_rpm=3150; 14: speed_rpm=3750'}
    for name, settings in (('ideal sensor', dict(IDEALISED, **ramp)),
                           ('realistic sensor', ramp)):
        cfg = RigConfig(settings)
        sim = RigSimulator(cfg)
        start = time.process_time()
        blocks = [sim.step(int(cfg.sample_rate)).btt for _ in range(int(seconds))]
        sim_cpu = time.process_time() - start
        stream = concatenate(blocks)
        config = btt.BttConfig(probe_angles_rad=tuple(cfg.btt_probe_angles_rad),
                               tip_radius_m=cfg.disk_outer_radius + cfg.blade_length,
                               blade_count=cfg.blade_count)
        defl = btt.tip_deflections(stream.arrival_times_s, stream.arrival_probes,
                                   stream.opr_times_s, config)
        truth = stream.truth
        inside = ~truth.missed & (truth.time_s > stream.opr_times_s[0]) & \
            (truth.time_s < stream.opr_times_s[-1])
        ok = np.isfinite(defl.time_s)
        found = defl.deflection_m[ok][np.argsort(defl.time_s[ok])]
        blade = np.broadcast_to(np.arange(B)[None, :, None], ok.shape)[ok][
            np.argsort(defl.time_s[ok])]
        err = found - truth.deflection_m[inside]
        probe = truth.probe[inside]
        offset = np.array([np.mean(err[probe == p]) for p in range(config.probe_count)])
        err = err - offset[probe]
        kink = np.zeros(err.size, dtype=bool)
        for t_kink in (2.0, 14.0):
            kink |= np.abs(truth.time_s[inside] - t_kink) < 0.5
        predicted = btt.predicted_deflection_noise_m(
            float(np.nanmean(defl.speed_rad_s)), config.tip_radius_m, cfg.btt_arrival_noise_s,
            cfg.btt_clock_hz, opr_jitter_s=cfg.btt_opr_jitter_s)
        print(f'{name}: simulated {seconds:g} s in {sim_cpu:.1f} CPU s; blades right '
              f'{np.mean(blade == truth.blade[inside]):.4f}; error rms (probe offsets '
              f'removed) {1e6 * math.sqrt(np.mean(err[~kink] ** 2)):.4g} um away from the '
              f'ramp ends, max {1e6 * np.max(np.abs(err[kink])):.3g} um within 0.5 s of them; '
              f'predicted {1e6 * predicted:.3g} um')
        for f in btt.find_resonances(defl, engine_orders=range(1, 16)):
            modes = [m.frequency_hz for m in modal_analysis(
                Rotor.from_config(RigConfig(dict(settings, speed_rpm=f.resonance_speed_rpm,
                                                 scenario=''))),
                f.resonance_speed_rad_s) if m.kind == 'blade' and m.frequency_hz < 600]
            near = min(modes, key=lambda m: abs(m - f.natural_frequency_hz))
            print(f'  blade {f.blade}: EO {f.engine_order} at {f.resonance_speed_rpm:.1f} rpm, '
                  f'fn {f.natural_frequency_hz:.2f} Hz (nearest mode {near:.2f} Hz, '
                  f'{100 * (f.natural_frequency_hz / near - 1):+.2f} %), zeta '
                  f'{f.damping_ratio:.4f}, amplitude {1e6 * f.amplitude_m:.1f} um')


def _rig_stream(settings, seconds):
    """Return (RigConfig, BttBlock) of a rig run with the ideal BTT sensor."""
    from bladerotor_ros.model.btt import concatenate
    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.model.simulation import RigSimulator
    cfg = RigConfig(settings)
    sim = RigSimulator(cfg)
    return cfg, concatenate([sim.step(int(cfg.sample_rate)).btt for _ in range(int(seconds))])


def _noisy(stream, seed, probe_offsets_rad, clock_hz=5e7, noise_s=2e-8, jitter_s=3e-8):
    """Return the stream with the sensor model applied here, from its own seed."""
    rng = np.random.default_rng(seed)
    psi = np.asarray(CONFIG.probe_angles_rad)
    omega = np.interp(stream.arrival_times_s, stream.opr_times_s[1:],
                      TWO_PI / np.diff(stream.opr_times_s))
    # a probe d psi late sees each blade d psi / Omega later
    t = stream.arrival_times_s + probe_offsets_rad[stream.arrival_probes] / omega \
        + rng.normal(0, noise_s, stream.arrival_times_s.size)
    opr = stream.opr_times_s + rng.normal(0, jitter_s, stream.opr_times_s.size)
    order = np.argsort(t)
    del psi
    return (np.floor(t[order] * clock_hz) / clock_hz, stream.arrival_probes[order],
            np.floor(opr * clock_hz) / clock_hz)


def crack(depths, steady_s=2.0):
    """Blade 0 cracked at each depth, run-up through EO 7; each blade against its baseline.

    The rig runs with the ideal BTT sensor (same machine, same mistuning: one rig seed) and
    the sensor model (50 MHz, 20 ns, 30 ns OPR jitter, fixed probe offsets) is applied here
    with a fresh seed per run, so that the baseline and the test runs have independent noise.
    """
    from bladerotor_ros.model.config import IDEALISED
    ramp = dict(IDEALISED, mistuning=0.015, speed_rpm=3150.0,
                scenario=f'{steady_s:g}: speed_rpm=3150; {steady_s + 12:g}: speed_rpm=3750')
    seconds = steady_s + 14.0
    offsets = np.random.default_rng(99).normal(0, 5e-4, CONFIG.probe_count)

    def state(settings, seed):
        _, stream = _rig_stream(settings, seconds)
        defl = btt.tip_deflections(*_noisy(stream, seed, offsets), CONFIG)
        steady = btt.steady_stretches(defl, tolerance_rad_s=0.05,     # the first steady_s
                                      min_revolutions=20, margin_revolutions=8)[0]
        return btt.blade_state(btt.find_resonances(defl, engine_orders=[7]),
                               btt.static_deflection(defl, steady, engine_orders=[7]),
                               blade_count=B)

    baseline = btt.combine_states([state(ramp, 1), state(ramp, 2)])
    print('| crack depth (blade 0) | fn change % per blade (common part removed) | '
          'z_f per blade | static change um per blade | z_s of blade 0 | named |')
    print('| --- | --- | --- | --- | --- | --- |')
    for k, depth in enumerate(depths):
        settings = dict(ramp, crack_depth_ratio=depth, crack_blades=[0])
        d = btt.detect_cracks(baseline, state(settings, 10 + k))
        print(f'| {depth:g} | ' + ', '.join(f'{100 * v:+.3f}' for v in d.frequency_change_rel)
              + ' | ' + ', '.join(f'{v:.1f}' for v in d.frequency_z)
              + ' | ' + ', '.join(f'{1e6 * v:+.2f}' for v in d.static_change_m)
              + f' | {d.static_z[0]:.1f} | {d.cracked_blades or "none"} |', flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--sections', nargs='+', default=['cost', 'transient', 'rig', 'crack'],
                        choices=['cost', 'transient', 'rig', 'crack'])
    parser.add_argument('--depths', nargs='+', type=float, default=[0.0, 0.1, 0.2, 0.3, 0.4])
    parser.add_argument('--steady-s', type=float, default=2.0,
                        help='constant speed before the run-up (the static deflection)')
    parser.add_argument('--cases', nargs='+', default=['50:0.02', '50:0.005', '200:0.02'],
                        help='RATE_RPM_PER_S:ZETA')
    args = parser.parse_args()
    if 'cost' in args.sections:
        cost()
    if 'transient' in args.sections:
        transient(args.cases)
    if 'rig' in args.sections:
        rig()
    if 'crack' in args.sections:
        crack(args.depths, args.steady_s)


if __name__ == '__main__':
    main()
