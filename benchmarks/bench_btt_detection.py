# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Blade tip timing against the shaft detector: POD, false alarms, latency (issue 20).

Run from the repository root::

    python benchmarks/bench_btt_detection.py                    # 4 seeds x 5 depths
    python benchmarks/bench_btt_detection.py --seeds 0 1 --depths 0 0.1

One record per (seed, depth), the rig at its realistic defaults (doc/sensors.md: the shaft
probes and the BTT sensor, 1.5 % mistuning; each seed is another mistuning draw and other
noise), the 7 vanes putting EO 7 of the blades' first bending at ~3430 rpm::

    0-75 s       3200 rpm        healthy: the BTT static baseline, the shaft band at 3200
    75-85 s      -> 3700 rpm     healthy run-up at 50 rpm/s: the BTT EO 7 baseline
    85-160 s     3700 rpm        the shaft band at 3700 learned healthy
    160-170 s    -> 3200 rpm     coast-down
    171 s        crack of depth d on blade 0 (none at d = 0)
    171-180 s    3200 rpm        the BTT static test stretch
    180-190 s    -> 3700 rpm     the run-up with the crack: the BTT EO 7 test
    190-250 s    3700 rpm        the shaft detector watched for 60 s more

The BTT detector (analysis/btt/, from arrivals and OPR only) compares the test run-up's
state (static deflection at 3200 rpm, EO 7 natural frequency) with the healthy one of the
same record (one run as the baseline) by :func:`detect_cracks` at its default false-alarm
probability 1e-6 per decision; it decides once, 1 s after the test run-up ends (latency =
revolutions from the crack's onset to then).  The shaft detector (analysis/detector.py at
the monitor's defaults, streamed block by block as in bench_transients.py) watches the
whole record; its latency is from the onset to its first ERROR.  False alarms: any BTT blade
named at d = 0, any shaft ERROR in a healthy stretch (before the onset, or all of a d = 0
record).

Nothing is asserted; the figures go into doc/benchmarks.md and doc/btt.md.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import math
import multiprocessing
from pathlib import Path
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
UP2 = ONSET + 9.0                  # the run-up with the crack starts
DECIDE = UP2 + RAMP_S + 1.0        # the BTT decision
END = UP2 + RAMP_S + 60.0
EO = 7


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
    opr = stream.opr_times_s
    return {'decision': decision, 'alarms': rec.alarms,
            'bands': rec.detector.state.bands_rpm if rec.detector.state else (),
            'revs_to_decision': int(np.count_nonzero((opr > ONSET) & (opr <= DECIDE))),
            'opr': opr}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seeds', nargs='+', type=int, default=[0, 1, 2, 3])
    parser.add_argument('--depths', nargs='+', type=float, default=[0.0, 0.1, 0.2, 0.3, 0.4])
    parser.add_argument('--jobs', type=int, default=2, help='seeds simulated in parallel')
    args = parser.parse_args()
    t_wall = time.time()
    with multiprocessing.Pool(args.jobs) as pool:
        per_seed = pool.starmap(run, [(seed, args.depths) for seed in args.seeds])
    rows = []
    for k, depth in enumerate(args.depths):
        res = [runs[k] for runs in per_seed]
        for seed, r in zip(args.seeds, res):
            d = r['decision']
            print(f'  depth {depth:g} seed {seed}: BTT named {d.cracked_blades or "none"} '
                  f'(z_f {", ".join(f"{v:.1f}" for v in d.frequency_z)}; z_s '
                  f'{", ".join(f"{v:.1f}" for v in d.static_z)}); shaft ERRORs at '
                  f'{[round(t, 1) for t, _ in r["alarms"]]} s; bands '
                  f'{[round(b) for b in r["bands"]]}; {r["cpu"]:.0f} CPU s')
        rows.append((depth, res))
    print(f'  wall {time.time() - t_wall:.0f} s')
    n = len(args.seeds)
    # the healthy time: each seed's part before the onset is one simulation (copied for
    # every depth), counted once; all of a d = 0 record
    healthy_s, shaft_fa = 0.0, 0
    for runs in per_seed:
        whole = args.depths[0] == 0
        healthy_s += END if whole else ONSET
        shaft_fa += sum(t <= ONSET or whole for t, _ in runs[0]['alarms'])
    btt_fa = 0
    print(f'\n{n} seeds per depth ({", ".join(map(str, args.seeds))}); BTT threshold z = '
          f'{rows[0][1][0]["decision"].threshold_z:.2f}')
    print('| crack depth (blade 0) | BTT POD, blade 0 named | BTT named another blade | '
          'BTT blade 0 alone | BTT latency rev (s) | shaft POD within 60 s of the run-up | '
          'shaft latency rev (s) |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for depth, res in rows:
        named = [0 in r['decision'].cracked_blades for r in res]
        alone = [r['decision'].cracked_blades == (0,) for r in res]
        other = [any(b != 0 for b in r['decision'].cracked_blades) for r in res]
        shaft_lat = []
        for r in res:
            after = [t for t, _ in r['alarms'] if t > ONSET]
            if depth > 0 and after:
                opr = r['opr']
                shaft_lat.append((int(np.count_nonzero((opr > ONSET) & (opr <= after[0]))),
                                  after[0] - ONSET))
        if depth == 0:
            btt_fa += sum(len(r['decision'].cracked_blades) > 0 for r in res)
            print(f'| 0 (healthy) | - | {sum(other)}/{n} (false alarms) | - | - | - | - |')
            continue
        lat = np.mean([r['revs_to_decision'] for r in res])
        shaft = (f'{np.mean([v[0] for v in shaft_lat]):.0f} '
                 f'({np.mean([v[1] for v in shaft_lat]):.1f})') if shaft_lat else '-'
        print(f'| {depth:g} | {sum(named)}/{n} | {sum(other)}/{n} | {sum(alone)}/{n} | {lat:.0f} '
              f'({DECIDE - ONSET:.0f}) | {len(shaft_lat)}/{n} | {shaft} |')
    btt_decisions = sum(len(res) for depth, res in rows if depth == 0)
    print(f'\nfalse alarms: BTT {btt_fa} in {btt_decisions} healthy decisions; shaft {shaft_fa} '
          f'in {healthy_s / 3600:.3f} healthy machine hours')


if __name__ == '__main__':
    main()
