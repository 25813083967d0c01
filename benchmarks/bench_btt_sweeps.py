# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The monitor's natural-frequency indicator through the rig's run-ups (issue 20 section 3).

Run from the repository root::

    python benchmarks/bench_btt_sweeps.py                       # depths 0 and 0.3, seed 0
    python benchmarks/bench_btt_sweeps.py --seeds 0 1 --depths 0 0.1 0.3

One record per (seed, depth): the rig at its realistic defaults with 1.5 rpm speed wander,
2900 -> 4900 -> 2900 -> 4900 rpm at 50 rpm/s with 3 s steady between (131 s); blade 0
cracked at 88 s (none at depth 0), after the learning run-up and coast-down.  The stream is
fed in the rig's 10 ms blocks to :class:`~bladerotor_ros.analysis.btt_monitor.BttMonitor`
(engine order 7, the vane count) as the monitor node does.  Printed per sweep: its phase,
each blade's fitted frequency and ``z_f``, the blades named, the fit's CPU time; per
record the monitor's CPU time in all.  Nothing is asserted; the figures go into doc/btt.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bladerotor_ros.analysis.btt import BttConfig  # noqa: E402
from bladerotor_ros.analysis.btt_monitor import BttMonitor  # noqa: E402
from bladerotor_ros.model.config import RigConfig  # noqa: E402
from bladerotor_ros.model.simulation import RigSimulator  # noqa: E402

SCENARIO = ('0: speed_rpm=2900; 3: speed_rpm=2900; 43: speed_rpm=4900; 46: speed_rpm=4900; '
            '86: speed_rpm=2900; 89: speed_rpm=2900; 129: speed_rpm=4900')
SECONDS = 131.0
CRACK_AT_S = 88.0


def record(seed: int, depth: float) -> None:
    """Run one record and print its sweeps."""
    scenario = SCENARIO + (f'; {CRACK_AT_S:g}: crack_depth_ratio=0; {CRACK_AT_S + 0.1:g}: '
                           f'crack_depth_ratio={depth:g}' if depth else '')
    cfg = RigConfig(dict(speed_rpm=2900.0, seed=seed, scenario=scenario,
                         speed_wander_rpm=1.5, speed_wander_bandwidth_hz=0.05))
    sim = RigSimulator(cfg)
    monitor = BttMonitor(BttConfig(probe_angles_rad=tuple(cfg.btt_probe_angles_rad),
                                   tip_radius_m=cfg.disk_outer_radius + cfg.blade_length,
                                   blade_count=cfg.blade_count),
                         engine_orders=(cfg.vane_count,))
    cpu = 0.0
    block = int(round(cfg.sample_rate * 0.01))
    for _ in range(int(SECONDS / 0.01)):
        b = sim.step(block).btt
        start = time.process_time()
        results = monitor.push(b.arrival_times_s, b.arrival_probes, b.opr_times_s)
        spent = time.process_time() - start
        cpu += spent
        for r in results:
            if r.source != 'resonance':
                continue
            print(f'| {seed} | {depth:g} | {r.sweep} | {r.phase} | '
                  + ', '.join(f'{f:.2f}' for f in r.natural_frequency_hz) + ' | '
                  + ', '.join(f'{z:.1f}' for z in r.frequency_z) + ' | '
                  + (','.join(map(str, r.cracked_blades)) or 'none')
                  + f' | {spent:.2f} |', flush=True)
    print(f'seed {seed}, depth {depth:g}: the monitor\'s BTT part {cpu:.1f} CPU s for '
          f'{SECONDS:g} s of stream; named at the end: {monitor.cracked_blades or "none"}',
          flush=True)


def main() -> None:
    """Parse the arguments and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seeds', type=int, nargs='+', default=[0])
    parser.add_argument('--depths', type=float, nargs='+', default=[0.0, 0.3])
    args = parser.parse_args()
    print('| seed | depth | sweep | phase | fn Hz per blade | z_f per blade | named | '
          'push CPU s (the fit included) |')
    print('| --- | --- | --- | --- | --- | --- | --- | --- |')
    for seed in args.seeds:
        for depth in args.depths:
            record(seed, depth)


if __name__ == '__main__':
    main()
