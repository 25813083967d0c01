# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The crack monitor through speed transients: false alarms and detection latency.

Run from the repository root::

    python benchmarks/bench_transients.py                 # both tables (~7 min on 2 cores)
    python benchmarks/bench_transients.py --quick         # one cycle per case (~2 min)
    python benchmarks/bench_transients.py --sections false --cycles 8

Prints (rig at the realistic defaults, doc/sensors.md, with 2 % mistuning; monitor at its
defaults: 60 s baselines per speed band, 128 vector averages, joint test 1e-3/h,
transient_rate_rpm_s 10, baseline_band_rpm 50; the rig and the monitor streamed block by
block, as the node gets them, so memory does not grow with the machine time):

1. false alarms over healthy operation: each cycle of :func:`operation_cycle` (15 min) has
   run-ups and coast-downs at 50 rpm/s (2900 <-> 4900 rpm, 2900 <-> 1000 rpm through the
   first critical), set-point steps of +-100 rpm at 100 rpm/s, and a slow wander of the set
   point within +-25 rpm (every 20-60 s, 5 s ramps) wherever the speed is held, and the
   drive's continuous wander (1.5 rpm rms, 0.05 Hz) throughout.  Per case:
   machine hours, spectra, crack alarms and WARNs per hour, the share of spectra paused,
   the speed bands learned, the largest joint statistic over its threshold while judging;
2. a 0.3 crack through a run-up: the crack appears as the run-up starts, after a healthy
   first visit to both speeds learned their bands; latency = first alarm - the time the
   run-up reaches its steady speed (target within 60 s), for a run-up 1000 -> 2900 rpm
   through the first critical, and 2900 -> 4900 rpm; for reference, the same crack
   appearing at a steady 2900 and 4900 rpm (latency after the onset).

Both tables run the monitor's two crack judgements as the node does: the shaft detector and
the blade tip timing judgement (``BttMonitor`` at the monitor's defaults: 500-revolution
static windows judged at the speed of the first one, the sweeps' EO N_s crossings against
the first healthy sweep of each direction), from the published streams only; the monitor's
crack alarm is on when either is.

Nothing is asserted; the figures go into doc/benchmarks.md.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
import sys
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bladerotor_ros.analysis.btt import BttConfig  # noqa: E402
from bladerotor_ros.analysis.detector import CrackDetector  # noqa: E402
from bladerotor_ros.analysis.monitor_config import (  # noqa: E402
    make_btt_monitor,
    make_tracker,
    MonitorConfig,
)
from bladerotor_ros.model.config import RigConfig  # noqa: E402
from bladerotor_ros.model.simulation import RigSimulator  # noqa: E402

CHANNELS = ('x', 'y', 'torsion_angle', 'torsion_rate')
#: the realistic defaults (doc/sensors.md) with 2 % mistuning, and the continuous speed
#: wander of a grid-fed drive (1.5 rpm rms, 0.05 Hz: doc/sensors.md; off by default)
HEALTHY = {'mistuning': 0.02, 'speed_wander_rpm': 1.5, 'speed_wander_bandwidth_hz': 0.05}
#: run-ups and coast-downs (rpm/s), set-point steps (rpm, rpm/s)
RAMP_RPM_S = 50.0
STEP_RPM, STEP_RPM_S = 100.0, 100.0
CYCLE_S = 900.0


class _Frames:
    """Scenario key frames of the speed set point, built in time order."""

    def __init__(self, rpm: float, rng: np.random.Generator) -> None:
        self.t, self.rpm, self.rng = 0.0, rpm, rng
        self.frames = [f'0: speed_rpm={rpm:g}']

    def ramp(self, rpm: float, rate_rpm_s: float) -> None:
        self.frames.append(f'{self.t:.2f}: speed_rpm={self.rpm:.1f}')
        self.t += abs(rpm - self.rpm) / rate_rpm_s
        self.rpm = rpm
        self.frames.append(f'{self.t:.2f}: speed_rpm={rpm:.1f}')

    def hold(self, seconds: float, wander: bool = True) -> None:
        """Hold the set point; with ``wander``, move it within +-25 rpm every 20-60 s."""
        centre, end = self.rpm, self.t + seconds
        self.t += 60.0          # the first minute steady: a new band's baseline
        while wander and self.t + 65.0 < end:
            self.ramp(centre + self.rng.uniform(-25.0, 25.0), 5.0)   # <= 10 rpm/s
            self.t += self.rng.uniform(20.0, 60.0)
        if wander and abs(self.rpm - centre) > 0:
            self.ramp(centre, 5.0)
        self.t = max(self.t, end)

    def text(self) -> str:
        return '; '.join(self.frames)


def operation_cycle(cycles: int, seed: int) -> tuple[str, float]:
    """Return (scenario, duration s) of ``cycles`` x 15 min of healthy operation."""
    f = _Frames(2900.0, np.random.default_rng(seed))
    for _ in range(cycles):
        start = f.t
        f.hold(120.0)
        f.ramp(4900.0, RAMP_RPM_S)                  # run-up
        f.hold(140.0)
        f.ramp(2900.0, RAMP_RPM_S)                  # coast-down
        f.hold(80.0)
        f.ramp(2900.0 + STEP_RPM, STEP_RPM_S)       # set-point step up
        f.hold(120.0)
        f.ramp(2900.0, STEP_RPM_S)                  # and back
        f.hold(80.0)
        f.ramp(1000.0, RAMP_RPM_S)                  # coast-down through the critical
        f.hold(120.0)
        f.ramp(2900.0, RAMP_RPM_S)                  # run-up through it
        f.t = max(f.t, start + CYCLE_S)
    return f.text(), f.t


def _stream(rig: dict, seconds: float, onset_s: float | None = None) -> dict:
    """Run rig and monitor block by block; stop 0.5 s after the first alarm past the onset.

    The monitor is both of its crack judgements, as the node runs them: the shaft detector
    on the order spectra and the BTT judgement (``BttMonitor`` at the monitor's defaults) on
    the arrivals and OPR; its crack alarm is on when either is.  Stops once both have
    alarmed past the onset (or at the end).
    """
    sim = RigSimulator(RigConfig(rig))
    cfg = sim.config
    mon = MonitorConfig({'vane_count': cfg.vane_count, 'blade_count': cfg.blade_count})
    tracker = make_tracker(mon, 4, cfg.sample_rate)
    detector = CrackDetector(mon, CHANNELS)
    btt = make_btt_monitor(mon, BttConfig(probe_angles_rad=tuple(cfg.btt_probe_angles_rad),
                                          tip_radius_m=cfg.disk_outer_radius + cfg.blade_length,
                                          blade_count=cfg.blade_count))
    out = {'spectra': 0, 'paused': 0, 'alarms': [], 'warns': [], 'max_joint': 0.0,
           'btt_alarms': [], 'btt_windows': 0, 'btt_sweeps': 0}
    prev_level, block = 'OK', int(round(0.1 * cfg.sample_rate))
    btt_named: tuple[int, ...] = ()
    n_total = int(round(seconds * cfg.sample_rate))
    stop_at = math.inf

    def past_onset(alarms: list) -> bool:
        return onset_s is not None and any(a[0] > onset_s for a in alarms)

    while sim.sample_index < min(n_total, stop_at):
        b = sim.step(block)
        data = b.data
        for spectrum in tracker.push(b.start_index, data[:, :4], np.mod(data[:, 4],
                                                                        2 * math.pi)):
            a = detector.update(spectrum, CHANNELS)
            out['spectra'] += 1
            out['paused'] += a.state.mode == 'paused'
            if a.state.mode == 'judging' and detector.joint is not None:
                out['max_joint'] = max(out['max_joint'],
                                       detector.joint.statistic / detector.joint.threshold)
            if a.level == 'ERROR' and prev_level != 'ERROR':
                out['alarms'].append((a.time_s, a.state.speed_rpm, a.message))
            if a.level == 'WARN' and prev_level == 'OK':
                out['warns'].append((a.time_s, a.state.speed_rpm, a.message))
            prev_level = a.level
        for r in btt.push(b.btt.arrival_times_s, b.btt.arrival_probes, b.btt.opr_times_s):
            out['btt_windows'] += r.source == 'static' and r.phase == 'judging'
            out['btt_sweeps'] += r.source == 'resonance' and r.phase == 'judging'
            named = btt.cracked_blades
            if named and named != btt_named:
                out['btt_alarms'].append((float(r.time_s), named, btt.crack_words()))
            btt_named = named
        if stop_at == math.inf and past_onset(out['alarms']) and past_onset(out['btt_alarms']):
            stop_at = sim.sample_index + int(0.5 * cfg.sample_rate)
    out['bands'] = detector.state.bands_rpm if detector.state else ()
    out['seconds'] = sim.sample_index / cfg.sample_rate
    return out


def bench_false_alarms(cases: tuple[tuple[int, int], ...], cycles: int) -> None:
    hours = cycles * CYCLE_S / 3600.0
    print(f'\n== 1. false alarms, healthy operation with transients: {cycles} cycle(s) of '
          f'{CYCLE_S / 60:.0f} min per case ({hours:.2f} machine h); run-ups/coast-downs '
          f'{RAMP_RPM_S:g} rpm/s 2900<->4900 and 2900<->1000 rpm, steps +-{STEP_RPM:g} rpm at '
          f'{STEP_RPM_S:g} rpm/s, +-25 rpm set-point wander (5 s ramps) while held')
    print(f'  {"N_s/N_d":8s} {"seed":>4s} {"mach. h":>7s} {"spectra":>8s} {"alarms":>7s} '
          f'{"WARNs":>6s} {"paused":>7s} {"max T/thr":>9s} {"BTT al.":>7s} {"BTT win/sw":>10s} '
          f'{"CPU s":>6s}  bands learned (rpm)')
    total_h = total_alarms = total_btt = 0.0
    for vanes, seed in cases:
        t0 = time.process_time()
        scenario, duration = operation_cycle(cycles, seed)
        run = _stream({**HEALTHY, 'vane_count': vanes, 'seed': seed, 'scenario': scenario},
                      duration)
        cpu = time.process_time() - t0
        total_h += run['seconds'] / 3600.0
        total_alarms += len(run['alarms'])
        total_btt += len(run['btt_alarms'])
        judged = f'{run["btt_windows"]}/{run["btt_sweeps"]}'
        print(f'  {vanes}/5{"":5s} {seed:4d} {run["seconds"] / 3600:7.2f} {run["spectra"]:8d} '
              f'{len(run["alarms"]):7d} {len(run["warns"]):6d} '
              f'{100 * run["paused"] / max(1, run["spectra"]):6.1f}% {run["max_joint"]:9.2f} '
              f'{len(run["btt_alarms"]):7d} {judged:>10s} '
              f'{cpu:6.0f}  {",".join(f"{b:.0f}" for b in run["bands"])}', flush=True)
        for what in ('alarms', 'warns'):
            for t, rpm, msg in run[what][:3]:
                print(f'      {what[:-1]} at {t:.1f} s, {rpm:.0f} rpm: {msg[:200]}')
        for t, named, words in run['btt_alarms'][:3]:
            print(f'      BTT alarm at {t:.1f} s, blades {named}: {words[:200]}')
    print(f'  total: {total_alarms:.0f} shaft and {total_btt:.0f} BTT false alarm(s) in '
          f'{total_h:.2f} machine hours')


def latency_scenario(kind: str, onset_extra_s: float = 0.0) -> tuple[str, float, float, float]:
    """Return (scenario, crack onset s, time the run-up reaches steady speed s, duration s).

    ``'critical'``: 2 min at 2900 rpm, coast-down to 1000 rpm, 2 min there, then the crack
    and the run-up to 2900 rpm through the first critical.  ``'4900'``: 2 min at 2900 rpm, a
    healthy run-up to 4900 rpm and 2 min there, back to 2900 rpm for 80 s, then the crack
    and the run-up to 4900 rpm.
    """
    if kind.startswith('steady'):
        rpm = float(kind[len('steady'):])
        f = _Frames(rpm, np.random.default_rng(0))
        f.hold(125.0, wander=False)
        onset = f.t
        crack = f'; {onset:.2f}: crack_depth_ratio=0; {onset + 0.001:.3f}: crack_depth_ratio=0.3'
        return f.text() + crack, onset, onset, onset + 120.0
    low, high = (1000.0, 2900.0) if kind == 'critical' else (2900.0, 4900.0)
    f = _Frames(2900.0, np.random.default_rng(0))
    f.hold(120.0, wander=False)
    if kind == 'critical':
        f.ramp(low, RAMP_RPM_S)
        f.hold(120.0, wander=False)
    else:
        f.ramp(high, RAMP_RPM_S)
        f.hold(120.0, wander=False)
        f.ramp(low, RAMP_RPM_S)
        f.hold(80.0, wander=False)
    onset = f.t + onset_extra_s
    f.ramp(high, RAMP_RPM_S)
    steady = f.t
    crack = f'; {onset:.2f}: crack_depth_ratio=0; {onset + 0.001:.3f}: crack_depth_ratio=0.3'
    return f.text() + crack, onset, steady, steady + 120.0


def bench_latency(cases: tuple[tuple[int, int], ...]) -> None:
    print('\n== 2. a 0.3 crack on blade 0 through a run-up (appearing as it starts; both '
          'speeds learned healthy before): latency after the run-up reaches its steady speed '
          '(target <= 60 s; watched for 120 s) of the shaft detector, of the BTT judgement '
          '(the blades it names) and of the monitor (its crack alarm: either)')
    print(f'  {"run-up":18s} {"N_s/N_d":8s} {"seed":>4s} {"shaft s":>8s} {"BTT s":>8s} '
          f'{"named":>6s} {"monitor s":>9s} {"CPU s":>6s}  what raised it first')
    for kind, label in (('critical', '1000->2900 rpm'), ('4900', '2900->4900 rpm'),
                        ('steady2900', 'steady 2900 (ref.)'),
                        ('steady4900', 'steady 4900 (ref.)')):
        for vanes, seed in cases:
            t0 = time.process_time()
            scenario, onset, steady, duration = latency_scenario(kind)
            run = _stream({**HEALTHY, 'vane_count': vanes, 'seed': seed,
                           'scenario': scenario}, duration, onset_s=onset)
            cpu = time.process_time() - t0
            before = ([f'shaft at {a[0]:.1f} s' for a in run['alarms'] if a[0] <= onset]
                      + [f'BTT at {a[0]:.1f} s' for a in run['btt_alarms'] if a[0] <= onset])
            shaft = [a for a in run['alarms'] if a[0] > onset]
            btt = [a for a in run['btt_alarms'] if a[0] > onset]
            first = min(shaft[:1] + btt[:1], key=lambda a: a[0], default=None)

            def late(alarms):
                return f'{alarms[0][0] - steady:8.1f}' if alarms else f'{"missed":>8s}'

            named = ','.join(map(str, btt[0][1])) if btt else '-'
            monitor = f'{first[0] - steady:9.1f}' if first else f'{"missed":>9s}'
            what = '' if first is None else (('shaft: ' if first in shaft else 'BTT: ')
                                              + str(first[-1])[:100])
            if before:
                what = f'FALSE ALARM before the onset ({", ".join(before[:2])}); ' + what
            print(f'  {label:18s} {vanes}/5{"":5s} {seed:4d} {late(shaft)} {late(btt)} '
                  f'{named:>6s} {monitor} {cpu:6.0f}  {what}', flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--sections', default='false,latency',
                        help='comma list of: false, latency')
    parser.add_argument('--cycles', type=int, default=None,
                        help='15 min cycles per false-alarm case (default 1 quick, 2 full)')
    parser.add_argument('--quick', action='store_true', help='fewer cases')
    args = parser.parse_args()
    sections = set(args.sections.split(','))
    false_cases = ((7, 0), (5, 1)) if args.quick else ((7, 0), (5, 1), (7, 2))
    latency_cases = ((7, 0),) if args.quick else ((7, 0), (5, 1), (7, 2))
    cycles = args.cycles or (1 if args.quick else 2)
    if 'false' in sections:
        bench_false_alarms(false_cases, cycles)
    if 'latency' in sections:
        bench_latency(latency_cases)


if __name__ == '__main__':
    main()
