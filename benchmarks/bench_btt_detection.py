# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Blade tip timing against the shaft detector: POD, false alarms, latency (issue 20).

Run from the repository root::

    python benchmarks/bench_btt_detection.py                    # 6 seeds x 6 depths
    python benchmarks/bench_btt_detection.py --seeds 0 1 --depths 0 0.1 --save r.pkl
    python benchmarks/bench_btt_detection.py --load r.pkl       # the report again

One record per (seed, depth), the rig at its realistic defaults (doc/sensors.md: the shaft
probes and the BTT sensor, 1.5 % mistuning; each seed is another mistuning draw and other
noise), the 7 vanes putting EO 7 of the blades' first bending at ~3430 rpm::

    0-75 s       3200 rpm        healthy: the BTT static baseline, the shaft band at 3200
    75-85 s      -> 3700 rpm     healthy run-up at 50 rpm/s: the BTT EO 7 baseline
    85-160 s     3700 rpm        the shaft band at 3700 learned healthy
    160-170 s    -> 3200 rpm     coast-down
    171 s        crack of depth d on blade 0 (none at d = 0)
    171-231 s    3200 rpm        steady running with the crack: the BTT static test
    231-241 s    -> 3700 rpm     the run-up with the crack: the BTT EO 7 test
    241-301 s    3700 rpm        the shaft detector watched for 60 s more

Why this record: it is an ordinary operating record, a machine at its running speed, a
change of operating point through a resonance crossing and back, and a crack that appears
while it runs steadily.  Both detectors see the same record and each gets its chance: the
BTT its steady running (60 s, ~3170 revolutions, where a real machine runs for hours
between speed changes) and the crossing; the shaft detector 130 s after the onset, the
60 s at 3200 rpm, 230 rpm below the EO 7 crossing, where the crack breathes more than at
2900 rpm (there the shaft misses 0.3-0.4 in 180 s, test_detection), the run-up through the
crossing and 60 s at 3700 rpm.  The former record's 9 s of steady running after the onset
(~450 revolutions) left the BTT static indicator at 0.1 below the threshold (z 2.6-4.9).

The BTT detector (analysis/btt/, from arrivals and OPR only) compares the cracked part's
state (static deflection at 3200 rpm, EO 7 natural frequency) with the healthy one of the
same record (one run as the baseline) by :func:`detect_cracks` at its default false-alarm
probability 1e-6 per decision (z = 5.33 for 2 indicators x 5 blades).  **The verdict names
the blades whose static deflection changed beyond the threshold**, decided at the end of the
steady stretch (latency: revolutions from the onset to then); the natural-frequency
indicator, decided 1 s after the test run-up, is reported beside it (which blade it would
name) but does not name a blade: the mistuned disk's blades share modes, so a crack moves its
neighbours' fitted frequencies as much as its own (6 seeds, 25 Dec: at 0.1 the cracked
blade's z_f -3.6 to +1.4 while a neighbour rose by up to +6.5; it named another blade in
0, 1, 1, 0, 3 of 6 at 0.1, 0.15, 0.2, 0.3, 0.4; the static deflection blade 0 alone in 30/30).
Its share of the union bound is kept, so the static test is at p/2 per decision, the
threshold unchanged.  The table also shows today's :func:`detect_cracks` verdict, recomputed
from the stored states (also by ``--load``): the static blades, else the frequency's
(:func:`~bladerotor_ros.analysis.btt.attributed_blades`).  The shaft detector
(analysis/detector.py at the monitor's defaults, streamed block by block as in
bench_transients.py) watches the whole record; its latency is from the onset to its first
ERROR.  False alarms: any BTT blade named at d = 0, any shaft ERROR in a
healthy stretch (before the onset, or all of a d = 0 record).

Also printed: the static indicator's z against the length of the steady stretch after the
onset (8.5-59 s, the same records), the healthy blades' z at every length (does the healthy
spread grow with the length?), and a noise check (the scatter of 50-450-revolution means of
the healthy test stretches over their white-noise value: the standard error assumes
independent revolutions).

Nothing is asserted; the figures go into doc/benchmarks.md and doc/btt.md.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import math
import multiprocessing
from pathlib import Path
import pickle
import sys
import time
import warnings

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bladerotor_ros.analysis import btt  # noqa: E402
from bladerotor_ros.analysis.detector import CrackDetector  # noqa: E402
from bladerotor_ros.analysis.monitor_config import make_tracker, MonitorConfig  # noqa: E402
from bladerotor_ros.model.btt import concatenate, tip_radius_m  # noqa: E402
from bladerotor_ros.model.config import RigConfig  # noqa: E402
from bladerotor_ros.model.simulation import RigSimulator  # noqa: E402

CHANNELS = ('x', 'y', 'torsion_angle', 'torsion_rate')
LOW_RPM, HIGH_RPM, RATE_RPM_S = 3200.0, 3700.0, 50.0
RAMP_S = (HIGH_RPM - LOW_RPM) / RATE_RPM_S
HOLD_S = 75.0                      # a shaft band's 60 s baseline after the transient pause
UP1 = HOLD_S                       # healthy run-up starts
DOWN = UP1 + RAMP_S + HOLD_S       # coast-down starts
ONSET = DOWN + RAMP_S + 1.0        # the crack appears
STATIC_S = 60.0                    # steady running with the crack before the run-up
UP2 = ONSET + STATIC_S             # the run-up with the crack starts
DECIDE = UP2 + RAMP_S + 1.0        # the BTT decision
END = UP2 + RAMP_S + 60.0
EO = 7
#: Static test stretches (s after the onset + 0.5 s) also evaluated, for z against length.
SUB_S = (8.5, 20.0, 30.0, 45.0)


def scenario() -> str:
    frames = [(0.0, LOW_RPM), (UP1, LOW_RPM), (UP1 + RAMP_S, HIGH_RPM), (DOWN, HIGH_RPM),
              (DOWN + RAMP_S, LOW_RPM), (UP2, LOW_RPM), (UP2 + RAMP_S, HIGH_RPM)]
    return '; '.join(f'{t:g}: speed_rpm={rpm:g}' for t, rpm in frames)


def _rows(defl: btt.TipDeflections, t0: float, t1: float) -> btt.TipDeflections:
    """Return the revolutions of ``defl`` whose mean arrival time is in ``[t0, t1)``."""
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        t = np.nanmean(defl.time_s, axis=(1, 2))
    keep = (t >= t0) & (t < t1)
    return dataclasses.replace(
        defl, revolution=defl.revolution[keep], time_s=defl.time_s[keep],
        aoa_rad=defl.aoa_rad[keep], deflection_m=defl.deflection_m[keep],
        speed_rad_s=defl.speed_rad_s[keep],
        rejected_per_revolution=defl.rejected_per_revolution[keep])


def _state(defl: btt.TipDeflections, static: tuple[float, float],
           sweep: tuple[float, float], blades: int) -> btt.BladeState:
    st = btt.static_deflection(_rows(defl, *static), engine_orders=[EO])
    fits = btt.find_resonances(_rows(defl, *sweep), engine_orders=[EO])
    return btt.blade_state(fits, st, blade_count=blades, engine_order=EO)


class _Record:
    """The rig, the shaft monitor and the BTT blocks of one record, streamed in 0.1 s blocks."""

    def __init__(self, seed: int) -> None:
        self.sim = RigSimulator(RigConfig({'seed': seed, 'speed_rpm': LOW_RPM,
                                           'scenario': scenario()}))
        cfg = self.sim.config
        mon = MonitorConfig({'vane_count': cfg.vane_count, 'blade_count': cfg.blade_count})
        self.tracker = make_tracker(mon, 4, cfg.sample_rate)
        self.detector = CrackDetector(mon, CHANNELS)
        self.alarms, self.blocks, self.prev = [], [], 'OK'

    def until(self, t_s: float) -> None:
        cfg = self.sim.config
        block = int(round(0.1 * cfg.sample_rate))
        while self.sim.sample_index < int(round(t_s * cfg.sample_rate)):
            b = self.sim.step(block)
            self.blocks.append(b.btt)
            data = b.data
            for spectrum in self.tracker.push(b.start_index, data[:, :4],
                                              np.mod(data[:, 4], 2 * math.pi)):
                a = self.detector.update(spectrum, CHANNELS)
                if a.level == 'ERROR' and self.prev != 'ERROR':
                    self.alarms.append((a.time_s, a.message))
                self.prev = a.level


def run(seed: int, depths: list[float]) -> list[dict]:
    """Simulate the healthy part once, then each depth from the onset on (a copy of it)."""
    healthy = _Record(seed)
    healthy.until(ONSET)
    out = []
    for depth in depths:
        t0 = time.process_time()
        rec = copy.deepcopy(healthy)
        # the crack appears: crack_depth_ratio is not structural, the state goes on
        rec.sim.apply(rec.sim.config.replace(crack_depth_ratio=depth))
        rec.until(END)
        out.append(_analyse(rec))
        out[-1]['cpu'] = time.process_time() - t0
    return out


def _analyse(rec: _Record) -> dict:
    cfg = rec.sim.config
    stream = concatenate(rec.blocks)
    config = btt.BttConfig(probe_angles_rad=tuple(cfg.btt_probe_angles_rad),
                           tip_radius_m=tip_radius_m(cfg), blade_count=cfg.blade_count)
    defl = btt.tip_deflections(stream.arrival_times_s, stream.arrival_probes,
                               stream.opr_times_s, config)
    B = cfg.blade_count
    baseline = _state(defl, (2.0, UP1 - 1.0), (UP1 - 1.0, UP1 + RAMP_S + 1.0), B)
    current = _state(defl, (ONSET + 0.5, UP2 - 0.5), (UP2 - 0.5, DECIDE), B)
    decision = btt.detect_cracks(baseline, current)
    sub = {}
    for length in SUB_S:
        st = btt.static_deflection(_rows(defl, ONSET + 0.5, ONSET + 0.5 + length),
                                   engine_orders=[EO])
        sub[length] = btt.blade_state((), st, blade_count=B)
    opr = stream.opr_times_s
    per_rev = _rows(defl, ONSET + 0.5, UP2 - 0.5)
    return {'decision': decision, 'alarms': rec.alarms, 'baseline': baseline,
            'current': current, 'sub': sub,
            'test_static_deflection_m': per_rev.deflection_m,
            'test_aoa_rad': per_rev.aoa_rad,
            'bands': rec.detector.state.bands_rpm if rec.detector.state else (),
            'revs_to_decision': int(np.count_nonzero((opr > ONSET) & (opr <= DECIDE))),
            'opr': opr}


def _per_revolution_static(r: dict) -> np.ndarray:
    """Return ``(R, B)`` each test revolution's static deflection about its mean (the EO fit)."""
    s, aoa = r['test_static_deflection_m'], r['test_aoa_rad']
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        angles, per_probe = np.nanmean(aoa, axis=0), np.nanmean(s, axis=0)
    out = np.empty((s.shape[0], s.shape[1]))
    for b in range(s.shape[1]):
        design = np.stack([np.ones(angles.shape[1]), np.cos(EO * angles[b]),
                           np.sin(EO * angles[b])], axis=1)
        out[:, b] = (s[:, b] - per_probe[b]) @ np.linalg.pinv(design)[0]
    return out


def _batch_ratio(r: dict, revolutions: int) -> np.ndarray:
    """Return per blade the scatter of ``revolutions``-revolution means over its white-noise value.

    1 when the revolutions' errors are independent (what the static indicator's standard
    error assumes); above 1, slow noise that a longer stretch averages less than assumed.
    """
    x = _per_revolution_static(r)
    x = x[np.all(np.isfinite(x), axis=1)]
    n = x.shape[0] // revolutions
    means = x[:n * revolutions].reshape(n, revolutions, -1).mean(axis=1)
    return means.std(axis=0, ddof=1) * math.sqrt(revolutions) / x.std(axis=0, ddof=1)


def _span(values) -> str:
    values = [v for v in values if math.isfinite(v)]
    if not values:
        return '-'
    lo, hi = min(values), max(values)
    return f'{lo:.1f}' if f'{lo:.1f}' == f'{hi:.1f}' else f'{lo:.1f}-{hi:.1f}'


def report(seeds: list[int], depths: list[float], per_seed: list[list[dict]]) -> None:
    """Print the per-record lines, z against the static stretch's length and the table."""
    rows = []
    for k, depth in enumerate(depths):
        res = [runs[k] for runs in per_seed]
        for seed, r in zip(seeds, res):
            d = r['decision']
            print(f'  depth {depth:g} seed {seed}: static names {_static_named(r) or "none"}, '
                  f'frequency {_frequency_named(r) or "none"} (z_f '
                  f'{", ".join(f"{v:.1f}" for v in d.frequency_z)}; z_s '
                  f'{", ".join(f"{v:.1f}" for v in d.static_z)}); shaft ERRORs at '
                  f'{[round(t, 1) for t, _ in r["alarms"]]} s; bands '
                  f'{[round(b) for b in r["bands"]]}')
        rows.append((depth, res))
    n = len(seeds)
    threshold = rows[0][1][0]['decision'].threshold_z
    lengths = sorted(rows[0][1][0]['sub']) + [UP2 - ONSET - 1.0]

    def z_static(r, length):
        state = r['sub'].get(length, r['current'])
        return btt.detect_cracks(r['baseline'], state).static_z

    print(f'\nz_s against the static test stretch (s after the onset + 0.5 s; baseline '
          f'{UP1 - 3.0:.0f} s at {LOW_RPM:g} rpm); threshold {threshold:.2f}')
    print('| crack depth | ' + ' | '.join(f'{L:g} s' for L in lengths) + ' |')
    print('| --- |' + ' --- |' * len(lengths))
    for depth, res in rows:
        if depth == 0:
            cells = [_span([np.nanmax(z_static(r, L)) for r in res]) for L in lengths]
            print('| 0: largest of the 5 blades | ' + ' | '.join(cells) + ' |')
        else:
            cells = [_span([z_static(r, L)[0] for r in res]) for L in lengths]
            print(f'| {depth:g}: blade 0 | ' + ' | '.join(cells) + ' |')
    healthy = [z_static(r, L)[b] for depth, res in rows for r in res for L in lengths
               for b in range(r['decision'].static_z.size) if depth == 0 or b != 0]
    healthy = np.asarray(healthy)
    print(f'healthy blades (all of d = 0, blades 1-4 of the cracked records), every length: '
          f'rms z {np.sqrt(np.nanmean(healthy ** 2)):.2f}, largest {np.nanmax(healthy):.2f} '
          f'(n = {np.count_nonzero(np.isfinite(healthy))})')
    for m in (50, 200, 450):
        ratios = np.concatenate([_batch_ratio(r, m) for r in rows[0][1]])
        print(f'noise check, healthy test stretches: {m}-revolution means scatter '
              f'{np.min(ratios):.2f}-{np.max(ratios):.2f} x the white-noise value (median '
              f'{np.median(ratios):.2f}, {ratios.size} blades)')

    # the healthy time: each seed's part before the onset is one simulation (copied for
    # every depth), counted once; all of a d = 0 record
    healthy_s, shaft_fa = 0.0, 0
    for runs in per_seed:
        whole = depths[0] == 0
        healthy_s += END if whole else ONSET
        shaft_fa += sum(t <= ONSET or whole for t, _ in runs[0]['alarms'])
    btt_fa = 0
    revs = [int(np.count_nonzero((r['opr'] > ONSET) & (r['opr'] <= UP2 - 0.5)))
            for r in rows[0][1]]
    print(f'\n{n} seeds per depth ({", ".join(map(str, seeds))}); BTT threshold z = '
          f'{threshold:.2f}; the static verdict at {UP2 - 0.5 - ONSET:.1f} s after the onset '
          f'({np.mean(revs):.0f} rev), the frequency {DECIDE - ONSET:.0f} s')
    print('| crack depth (blade 0) | BTT POD: blade 0 named by its static deflection (alone) | '
          'frequency indicator: blade 0 / another named | the verdict (detect_cracks: the '
          'static blades, else the frequency\'s): blade 0 / another | BTT latency rev (s) | '
          f'shaft POD (to {END - ONSET:.0f} s after the onset) | shaft latency rev (s) |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for depth, res in rows:
        static = [_static_named(r) for r in res]
        freq = [_frequency_named(r) for r in res]
        # the verdict of today's detect_cracks on the stored states (so --load reports it)
        either = [btt.detect_cracks(r['baseline'], r['current']).cracked_blades for r in res]
        shaft_lat = []
        for r in res:
            after = [t for t, _ in r['alarms'] if t > ONSET]
            if depth > 0 and after:
                opr = r['opr']
                shaft_lat.append((int(np.count_nonzero((opr > ONSET) & (opr <= after[0]))),
                                  after[0] - ONSET))
        if depth == 0:
            btt_fa += sum(len(e) > 0 for e in either)
            print(f'| 0 (healthy) | {sum(bool(s) for s in static)}/{n} named (false alarms) | '
                  f'{sum(bool(f) for f in freq)}/{n} | {sum(bool(e) for e in either)}/{n} | - | '
                  f'- | - |')
            continue
        shaft = (f'{min(v[0] for v in shaft_lat)}-{max(v[0] for v in shaft_lat)} '
                 f'({_span([v[1] for v in shaft_lat])})') if shaft_lat else '-'
        f_own, f_other = sum(f == (0,) for f in freq), sum(bool(f) and f != (0,) for f in freq)
        e_own, e_other = sum(0 in e for e in either), sum(any(b != 0 for b in e) for e in either)
        print(f'| {depth:g} | {sum(0 in s for s in static)}/{n} '
              f'({sum(s == (0,) for s in static)}/{n}) | {f_own}/{n} / {f_other}/{n} | '
              f'{e_own}/{n} / {e_other}/{n} | {np.mean(revs):.0f} ({UP2 - 0.5 - ONSET:.1f}) | '
              f'{len(shaft_lat)}/{n} | {shaft} |')
    btt_decisions = sum(len(res) for depth, res in rows if depth == 0)
    print(f'\nfalse alarms: BTT (the verdict) {btt_fa} in {btt_decisions} healthy decisions; '
          f'shaft {shaft_fa} in {healthy_s / 3600:.3f} healthy machine hours')


def _static_named(r: dict) -> tuple[int, ...]:
    """Return the verdict: the blades whose static deflection changed beyond the threshold."""
    d = r['decision']
    return tuple(int(b) for b in np.flatnonzero(np.nan_to_num(d.static_z) > d.threshold_z))


def _frequency_named(r: dict) -> tuple[int, ...]:
    """Return the blade whose natural frequency dropped most beyond the threshold, if any."""
    d = r['decision']
    size = np.nan_to_num(-d.frequency_z, nan=-np.inf)
    return (int(np.argmax(size)),) if np.max(size) > d.threshold_z else ()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seeds', nargs='+', type=int, default=[0, 1, 2, 3, 4, 5])
    parser.add_argument('--depths', nargs='+', type=float,
                        default=[0.0, 0.1, 0.15, 0.2, 0.3, 0.4])
    parser.add_argument('--jobs', type=int, default=2, help='seeds simulated in parallel')
    parser.add_argument('--save', help='pickle the per-record results to this file')
    parser.add_argument('--load', help='report a pickle written by --save (no simulation)')
    args = parser.parse_args()
    if args.load:
        with open(args.load, 'rb') as f:
            saved = pickle.load(f)
        report(saved['seeds'], saved['depths'], saved['per_seed'])
        return
    t_wall = time.time()
    with multiprocessing.Pool(args.jobs) as pool:
        per_seed = pool.starmap(run, [(seed, args.depths) for seed in args.seeds])
    print(f'  wall {time.time() - t_wall:.0f} s')
    if args.save:
        with open(args.save, 'wb') as f:
            pickle.dump({'seeds': args.seeds, 'depths': args.depths, 'per_seed': per_seed}, f)
    report(args.seeds, args.depths, per_seed)


if __name__ == '__main__':
    main()
