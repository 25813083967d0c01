# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Speed of the physics stepper: real-time factor at fs = 10 kHz on one core.

Targets (issues 2, 9): >= 100x real time with the breathing crack on (default config), >= 20x
with 12 blades.  Prints medians over repeated 1 s blocks, as CPU time of this process pinned
to one core (the machine is shared), plus the wall-clock median for reference, and the crack
case with numba blocked (plain-Python kernel) to show what the compiled kernel earns.

Measured 17 Dec on the loaded 2-core machine (CPU time, medians of interleaved runs): the
crack at the defaults went from 76x (first kernel) to about 200x with bladerotor_ros/
crack_kernel.py; see doc/benchmarks.md.

    python benchmarks/bench_physics.py [--repeats 15] [--sections rtf,btt]

Cracked 50 rpm/s run-up (issue 22, target >= 100x and <= 1.5x the constant-speed step time):
25 Dec, the ramp's model update cut (a band's periodic iteration stopped on a bound of the
error left, RAMP_PERIODIC_TOL 1e-9 -> 1e-7: 12 -> 7.4 iterations per update; RAMP_BAND_RPM
100 -> 200: an eigen-analysis every 4 s instead of 2 s at 50 rpm/s; the kept modes' rows once
per band, the three terms' rows in one product, ~20 array operations fewer per update).
Interleaved with the tree before (d66f8ab), load 7-14 on 2 cores: this benchmark, 4 rounds
each, cracked run-up 35/58/44/33x -> 61/56/47/43x (medians 40x -> 52x), constant speed with
crack 118-125x -> 85-135x; finely interleaved 1 s blocks of two processes (20 blocks, 3 runs):
14.3 -> 13.7, 22.0 -> 22.6, 19.6 -> 20.2 ms CPU per simulated s, i.e. within the noise.  Not
met: ~2x the constant-speed step time.  The update's expansion as one numba function (the
five solves and two drives, BLAS products inside) cost 305 us against 295 us as numpy calls
(min of 15 x 200 updates, loaded): the products (9 x 64 @ 64 x 64 complex, ~16 us each) are
its cost, not numpy's per-call overhead, so it was not kept.
25 Dec, later (fe79e3b: two segments of one band re-expressed on the band's shared modes
without the physical state, one expm1 per segment, RigConfig.replace 60 -> <1 us per tick):
two processes stepping alternate 1 s blocks (20 per case), against main before (725a66d),
load 4-5: cracked run-up 11.94 -> 11.98 ms CPU per simulated s (84x; no change measurable),
healthy run-up 9.33 -> 8.95 (107x -> 112x), constant speed with crack 7.23 -> 7.27 (138x):
the cracked run-up costs 1.65x the constant-speed step.  Where the gap goes (ramp minus
constant speed, ms CPU per simulated s, 30 x 1 s blocks with the functions wrapped, load 4,
13.2 against 7.75): the segment builds 3.1 (the band's five periodic solves 1.1: ~8.4
products of 9 x 64 by 64 x 64 complex per update at ~23 us; the eigen-analysis and band set-up
per 200 rpm 0.56; the rest of the operands 1.5), the state's re-expression and settings at the
switch 0.4, the scenario tick 0.26, the BTT's rows and restart per segment +0.95 (4.3 kernel
calls a second instead of 2), the kernel's ramp terms +0.3, the rest +0.2: ~1.6 ms per update
at 3.3 updates a second.  Still not met; see doc/benchmarks.md for what would meet it.
25 Dec 07:17, met: the update interval from a bound of the periodic response's error
(model/ramp_interval.py; 11.5-13.5 rpm at the critical, 16-17 rpm at EO 7, 60 rpm between:
22 updates in this run-up instead of 50).  Alternate 1 s blocks against main before (c80c5c3),
5 runs x 15 blocks, load 3.8: cracked run-up 10.45 -> 8.28 ms CPU per simulated s (96x ->
121x), constant speed with crack 6.15 / 6.13: 1.71x -> 1.35x (every block counted: 105x,
1.47x); this benchmark in the same hour 112x and 152x.

``--sections btt``: what the blade tip timing sensor (model/btt.py) adds to the stepper
(issue 20, target <= 10 % at the defaults: 4-8 probes, 5-12 blades): the stepper's CPU time
with the BTT and with it replaced by a stub that solves nothing, interleaved, medians, for 1 s
blocks (simulate, datasets) and 10 ms blocks (the rig node); and the CPU time per arrival.
Measured 24 Dec (loaded machine, 30 repeats): at the defaults +11-14 % in 1 s blocks (0.26-0.37
us per arrival; the periodic state's arrivals are exact roots at fixed angles, no state
needed), +12 % in 10 ms blocks (+25 % before the sensor model went into a compiled loop);
with a crack (every arrival from the sampled state) +49 % (5 blades, 4 probes) to +229 %
(12 blades, 8 probes) in 1 s blocks (2.5-3 us per arrival): the 10 % target is not met there.
25 Dec, after the arrivals went into the crack kernel's loop (two rows per sample of the walk,
one row product per part, a ring of states instead of a whole stretch's): interleaved with the
tree before (d8a2c04), machine at load 12-14 on 2 cores, medians of 4-5 interleaved rounds:
12 blades x 8 probes, 1 s blocks, +163 % -> +105 % (with the BTT 23.3 -> 17.6 ms CPU per
simulated s, the stepper alone 9.4 / 8.7, i.e. the BTT's own cost ~14 -> ~8.5 ms/s, 1.8 us
per arrival); 12 x 4 +100 % -> +67 %, 5 x 4 +45 % -> +27-36 %; 10 ms blocks within the noise
at that load (doc/benchmarks.md).  With a crack the 10 % target is
still not met: the floor is ~12 row products of the 46 modes per arrival.
25 Dec 04:35, the crack kernel's Newton stopped on an error bound (2 instead of 3 force
evaluations per sub-step: 490 -> 380 ns per sample at 5 blades, 595 -> 420-475 at 12) and an
arrival's parts in two fused passes, against the tree before (1ceac64), 6 rounds of
alternating processes, load 4-5, 1 s blocks, CPU ms per simulated s with the BTT: 5 x 4
8.69 -> 7.36, 12 x 4 10.98 -> 9.44, 12 x 8 14.73 -> 12.65 (the stepper alone 7.37 -> 5.90,
7.51 -> 6.16, 7.48 -> 6.70, so the BTT's share is +25 %, +53 %, +89 %); 10 ms blocks 35.8 ->
33.3, 38.3 -> 36.8, 45.5 -> 41.1.  All in, an arrival costs ~1.5 us at 5 x 4 (in the kernel:
ring records 0.12, batched calls 0.18, the walk's two evaluations 0.36, parts 0.26 us; outside
it ~0.6 us of Python per arrival): the 10 % target needs <= ~0.6 us.
"""

import argparse
import os

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
os.environ.setdefault('OMP_NUM_THREADS', '1')

import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from bladerotor_ros.model import btt, btt_kernel, crack_kernel, simulation  # noqa: E402
from bladerotor_ros.model.config import RigConfig  # noqa: E402

CASES = [
    ('healthy, 5 blades, 7 vanes', {}),
    ('breathing crack 0.3, 5 blades (target >= 100x)', {'crack_depth_ratio': 0.3}),
    ('breathing crack 0.3 + noise, ecc., mistuning', {
        'crack_depth_ratio': 0.3, 'probe_noise_m': 1e-7, 'eccentricity': 1e-5, 'mistuning': 0.02}),
    ('breathing crack 0.3, 12 blades (target >= 20x)', {'crack_depth_ratio': 0.3,
                                                        'blade_count': 12}),
    ('crack 0.3 from t = 1 s (step schedule, as in suites)', {
        'scenario': '1: crack_depth_ratio=0.3'}),
    ('run-up 50 rpm/s, healthy', {'scenario': '0: speed_rpm=2900; 40: speed_rpm=4900'}),
    ('run-up 50 rpm/s, breathing crack 0.3 (target >= 100x)', {
        'crack_depth_ratio': 0.3, 'scenario': '0: speed_rpm=2900; 40: speed_rpm=4900'}),
]


def measure(settings, repeats, block_s=1.0):
    cfg = RigConfig(settings)
    sim = simulation.RigSimulator(cfg)
    n = int(cfg.sample_rate * block_s)
    sim.step(1000)  # compile / warm up
    cpu, wall = [], []
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        sim.step(n)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return block_s / statistics.median(cpu), block_s / statistics.median(wall)


EIGHT_PROBES = [0.3491, 0.6458, 1.0647, 1.4137, 2.3213, 3.0718, 3.9794, 4.4157]
BTT_CASES = [
    ('healthy, 5 blades, 4 probes (defaults)', {}),
    ('crack 0.3, 5 blades, 4 probes', {'crack_depth_ratio': 0.3}),
    ('crack 0.3, 12 blades, 4 probes', {'crack_depth_ratio': 0.3, 'blade_count': 12}),
    ('crack 0.3, 12 blades, 8 probes', {'crack_depth_ratio': 0.3, 'blade_count': 12,
                                        'btt_probe_angles_rad': EIGHT_PROBES}),
]


class _NoBtt:
    """Stand-in for the stepper's BttSensor that solves nothing (the baseline)."""

    def plan(self, theta, speed, periodic=False):
        return np.array([len(theta) - 1])

    def kernel_args(self, segment, n_modes, s0=0.0):
        """Return a one-state ring and BTT arguments with no window (the kernel solves none)."""
        none, index, rows = np.empty(0), np.empty(0, np.int64), np.zeros((1, 1, 2, 1))
        scratch = btt_kernel.window_scratch(rows, np.zeros((1, 2, n_modes)))
        return np.empty((1, 2, n_modes)), (
            np.zeros(2), np.zeros(2), 0, np.zeros((1, 1)), none, index, index, index,
            np.zeros(1), 1, 1.0, 1.0, rows, rows[:0], rows[:0], 0.0, 1.0, rows, 1,
            np.zeros(1, np.int64), (none, index, none, np.empty((0, 4))),
            np.array([0, 0, 0, btt.KERNEL_BATCH], np.int64), np.zeros(1), scratch, True)

    def solve(self, index, segment, z_at, s0=0.0):
        pass

    def take(self):
        return btt.BttBlock.empty()

    def update(self, settings):
        pass

    def rebuild(self, rotor):
        pass


def _btt_run(settings, block, with_btt, seconds=2.0):
    sim = simulation.RigSimulator(RigConfig(settings))
    if not with_btt:
        sim._btt = _NoBtt()
    sim.step(1000)
    steps = max(1, int(seconds * 10000 / block))
    arrivals = 0
    c0 = time.process_time()
    for _ in range(steps):
        arrivals += len(sim.step(block).btt)
    return (time.process_time() - c0) / (steps * block / 10000), arrivals / (steps * block / 1e4)


def btt_section(repeats):
    """Print the BTT's share of the stepper's CPU time (interleaved runs, medians)."""
    print(f'{"BTT case":40s} {"block":>6s} {"stepper ms/s":>13s} {"with BTT":>9s} '
          f'{"added":>7s} {"us/arrival":>11s}')
    for name, settings in BTT_CASES:
        for block in (10000, 100):
            off, on, per = [], [], []
            for _ in range(repeats):
                base, _ = _btt_run(settings, block, False)
                full, rate = _btt_run(settings, block, True)
                off.append(base)
                on.append(full)
                per.append((full - base) / rate if rate else float('nan'))
            a, b = statistics.median(off), statistics.median(on)
            print(f'{name:40s} {block:6d} {1e3 * a:13.2f} {1e3 * b:9.2f} '
                  f'{100 * (b / a - 1):6.0f}% {1e6 * statistics.median(per):11.2f}')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=15)
    parser.add_argument('--sections', default='rtf,btt',
                        help='comma-separated: rtf (real-time factors), btt (BTT cost)')
    args = parser.parse_args()
    sections = set(args.sections.split(','))
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        pinned = 'pinned to one core'
    except (AttributeError, OSError):
        pinned = 'not pinned'
    print(f'bench_physics: fs = 10 kHz, 1 s blocks, {args.repeats} repeats, {pinned}, '
          f'numba = {crack_kernel.HAVE_NUMBA}')
    if 'btt' in sections:
        btt_section(max(3, args.repeats // 3))
    if 'rtf' not in sections:
        return
    print(f'{"case":56s} {"RTF (cpu) median":>17s} {"RTF (wall) median":>18s}')
    for name, settings in CASES:
        rtf_cpu, rtf_wall = measure(settings, args.repeats)
        print(f'{name:56s} {rtf_cpu:16.0f}x {rtf_wall:17.0f}x')
    if crack_kernel.HAVE_NUMBA:
        rtf_nb, _ = measure({'crack_depth_ratio': 0.3}, args.repeats)
        rtf_py = _plain_python_rtf()
        print(f'crack kernel as plain Python (numba blocked at import): {rtf_py:.2f}x real '
              f'time; numba speed-up {rtf_nb / rtf_py:.0f}x')


def _plain_python_rtf() -> float:
    """Return the crack case's CPU-time RTF in a child process where numba cannot import."""
    code = ('import sys; sys.modules["numba"] = None\n'
            'sys.path.insert(0, sys.argv[1])\n'
            'import bench_physics\n'
            'print(bench_physics.measure({"crack_depth_ratio": 0.3}, 3, block_s=0.05)[0])\n')
    here = os.path.dirname(os.path.abspath(__file__))
    done = subprocess.run([sys.executable, '-c', code, here], check=True, capture_output=True,
                          text=True)
    return float(done.stdout.split()[-1])

if __name__ == '__main__':
    main()
