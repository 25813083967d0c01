# Copyright 2026 The bladerotor_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""Monitor benchmark: analysis cost, node CPU at real time, and a detection table.

Run from the repository root::

    python benchmarks/bench_monitor.py            # everything (about 10 min on 2 cores)
    python benchmarks/bench_monitor.py --quick    # shorter runs (false alarms over 0.25 h)
    python benchmarks/bench_monitor.py --skip-node --hours 2

Prints

1. offline analysis cost (order tracking + rolling FFT + detector) at fs = 10 kHz, as a
   multiple of real time for the 4 channels and per channel (target >= 200x per channel);
2. CPU of the monitor node (% of one core) while a rig runs at real_time_factor 1 with
   4 channels at 10 kHz in 100-sample blocks (target <= 15 %);
3. the detection table: smallest crack depth flagged for each sensor noise level, the
   detection latency after a crack switched on mid-run, and false alarms per simulated
   hour of healthy data (eccentric, noisy, 2 % mistuned rotor).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import sys
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from bladerotor_ros.analyze import analyze_arrays  # noqa: E402
from bladerotor_ros.config import RigConfig  # noqa: E402
from bladerotor_ros.detection import CrackDetector, make_tracker, MonitorConfig  # noqa: E402
from bladerotor_ros.simulation import RigSimulator, simulate  # noqa: E402

CHANNELS = ('x', 'y', 'torsion_angle', 'torsion_rate')
HEALTHY = {'eccentricity': 1e-5, 'noise_std': 1e-7, 'mistuning': 0.02}


def _data(result: dict) -> np.ndarray:
    return np.stack([result['x'], result['y'], result['torsion'], result['torsion_rate']], 1)


def bench_analysis(duration_s: float) -> None:
    print(f'\n== 1. offline analysis cost, fs = 10 kHz, {duration_s:g} s of data, '
          f'{len(CHANNELS)} channels')
    cfg = RigConfig({'vane_count': 7, 'blade_count': 5, **HEALTHY})
    r = simulate(cfg, duration_s)
    data = _data(r)
    mon = MonitorConfig({'vane_count': 7, 'blade_count': 5})
    for label, block in (('offline, 6.5 s blocks', None), ('stream, 100-sample blocks', 100)):
        best = math.inf
        for _ in range(3):
            t0 = time.process_time()
            if block is None:
                result = analyze_arrays(data, r['shaft_angle'], r['fs'], mon)
                spectra = result.spectra
            else:
                tracker = make_tracker(mon, 4, r['fs'], chunk_samples=500)
                detector = CrackDetector(mon, CHANNELS)
                spectra = 0
                angle = r['shaft_angle']
                for i in range(0, data.shape[0], block):
                    for s in tracker.push(i, data[i:i + block], angle[i:i + block]):
                        detector.update(s, CHANNELS)
                        spectra += 1
            best = min(best, time.process_time() - t0)
        x_all = duration_s / best
        print(f'  {label:28s}: {best:6.3f} s CPU for {spectra} spectra -> '
              f'{x_all:6.0f}x real time for 4 channels, {4 * x_all:6.0f}x per channel')


def _proc_cpu_s(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    ticks = os.sysconf('SC_CLK_TCK')
    return (int(fields[11]) + int(fields[12])) / ticks


def bench_node(seconds: float, block_rate: float = 100.0, domain: int = 50) -> None:
    block = int(round(10000 / block_rate))
    print(f'\n== 2. monitor node CPU at real_time_factor 1 (4 channels, 10 kHz, {block}-sample '
          f'blocks, 3 topics at {block_rate:g} msg/s each), {seconds:g} s')
    sys.path.insert(0, str(REPO / 'test'))
    from rclpy.executors import SingleThreadedExecutor
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from ros_helpers import NodeProcess, ros_context, running, spin_until

    with ros_context(domain) as ctx:
        rig = NodeProcess.start('bladerotor_ros.nodes.rig', domain, params={
            'vane_count': 7, 'blade_count': 5, **HEALTHY, 'real_time_factor': 1.0,
            'block_rate': block_rate})
        monitor = NodeProcess.start('bladerotor_ros.nodes.monitor', domain,
                                    params={'vane_count': 7, 'blade_count': 5})
        with running(rig), running(monitor):
            node = rclpy.create_node('bench_probe', context=ctx)
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(node)
            last = {}

            def on_diag(msg):
                for s in msg.status:
                    if s.hardware_id.endswith('monitor') and s.name.endswith('channel x'):
                        last['x'] = {kv.key: kv.value for kv in s.values}
            node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 50)
            spin_until(executor, lambda: 'x' in last and int(last['x']['spectra']) > 5, 60.0,
                       'monitor spectra', monitor)
            blocks0 = int(last['x']['blocks'])
            cpu0, rig0, wall0 = _proc_cpu_s(monitor.pid), _proc_cpu_s(rig.pid), time.monotonic()
            end = wall0 + seconds
            spin_until(executor, lambda: time.monotonic() > end, seconds + 10, 'bench window')
            cpu1, rig1, wall1 = _proc_cpu_s(monitor.pid), _proc_cpu_s(rig.pid), time.monotonic()
            spin_until(executor, lambda: int(last['x']['blocks']) > blocks0, 10, 'diagnostics')
            blocks = int(last['x']['blocks']) - blocks0
            dropped = sum(int(v) for k, v in last['x'].items() if k.startswith('dropped_'))
            executor.shutdown()
            node.destroy_node()
        wall = wall1 - wall0
        print(f'  monitor: {100 * (cpu1 - cpu0) / wall:5.1f} % of one core '
              f'(rig: {100 * (rig1 - rig0) / wall:5.1f} %), {blocks} lateral blocks analysed '
              f'in ~{wall:.1f} s wall (rig sends {block_rate:g}/s), dropped blocks so far: '
              f'{dropped}')


def _onset_run(vanes: int, blades: int, noise: float, depth: float, onset: float,
               duration: float, window: int = 32, seed: int = 0,
               mistuning: float = 0.02) -> float | None:
    rig = {'vane_count': vanes, 'blade_count': blades, 'eccentricity': 1e-5,
           'mistuning': mistuning, 'noise_std': noise, 'seed': seed,
           'scenario': f'{onset}: crack_depth_ratio=0; {onset + 0.001}: crack_depth_ratio={depth}'}
    r = simulate(RigConfig(rig), duration)
    mon = MonitorConfig({'vane_count': vanes, 'blade_count': blades,
                         'window_revolutions': window, 'hop_revolutions': max(1, window // 4)})
    result = analyze_arrays(_data(r), r['shaft_angle'], r['fs'], mon)
    if result.first_alarm_s is None or result.first_alarm_s < onset:
        return None if result.first_alarm_s is None else -1.0
    return result.first_alarm_s - onset


def bench_detection_table(quick: bool) -> None:
    noises = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4) if not quick else (1e-7, 1e-5)
    depths = (0.005, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5)
    print('\n== 3a. smallest crack depth flagged (alarm within 4 s of onset at 6 s), '
          'eccentricity 10 um, seed 0, default settings (window 32 rev)')
    print('  noise_std is the rig\'s white noise, the same number in each channel\'s unit '
          '(m for x/y, rad, rad/s):')
    print('  1e-7 is 1 % of the 10 um 1x line for x/y, but far below the torsion_rate lines '
          '(~1e-3 rad/s), so torsion_rate keeps small cracks visible up to high noise_std')
    print(f'  {"N_s/N_d":8s} {"mistuning":>9s} {"noise_std":>10s} {"smallest depth":>15s} '
          f'{"latency (s)":>12s}  depths detected')
    for vanes, blades, mistuning in ((7, 5, 0.0), (7, 5, 0.02), (5, 5, 0.0), (5, 5, 0.02)):
        for noise in noises:
            detected = {}
            for depth in depths:
                latency = _onset_run(vanes, blades, noise, depth, 6.0, 10.0,
                                     mistuning=mistuning)
                if latency is not None and 0 <= latency <= 4.0:
                    detected[depth] = latency
            smallest = min(detected) if detected else None
            text = ', '.join(f'{d:g}' for d in sorted(detected)) or '-'
            print(f'  {vanes}/{blades:<6d} {mistuning:9.2f} {noise:10.0e} '
                  f'{(f"{smallest:g}" if smallest is not None else "none"):>15s} '
                  f'{(f"{detected[smallest]:.2f}" if smallest is not None else "-"):>12s}  '
                  f'{text}')
    print('\n== 3b. detection latency after onset, crack depth 0.3, noise 1e-7, by window '
          '(hop = window/4)')
    print(f'  {"N_s/N_d":8s} {"window (rev)":>12s} {"window (s)":>10s} {"latency (s)":>12s}'
          ' over seeds 0-2')
    for vanes, blades in ((7, 5), (5, 5)):
        for window in (16, 32, 64):
            lat = [_onset_run(vanes, blades, 1e-7, 0.3, 6.0, 12.0, window, seed)
                   for seed in range(3)]
            text = ', '.join('miss' if v is None else f'{v:.2f}' for v in lat)
            print(f'  {vanes}/{blades:<6d} {window:12d} {window * 60 / 2900:10.2f} {text:>20s}')


def bench_false_alarms(hours: float) -> None:
    print(f'\n== 3c. false alarms on healthy data: {hours:g} simulated hour(s) per case, '
          'eccentricity 10 um, default monitor settings')
    print(f'  {"N_s/N_d":8s} {"mistuning":>9s} {"noise_std":>9s} {"sim h":>6s} {"spectra":>8s} '
          f'{"alarms/h":>9s} {"warn/h":>8s} {"wall s":>7s}')
    for vanes, blades, mistuning, noise in ((7, 5, 0.02, 1e-7), (5, 5, 0.02, 1e-7),
                                            (7, 5, 0.0, 1e-5)):
        t0 = time.monotonic()
        sim = RigSimulator(RigConfig({'vane_count': vanes, 'blade_count': blades,
                                      'eccentricity': 1e-5, 'mistuning': mistuning,
                                      'noise_std': noise}))
        mon = MonitorConfig({'vane_count': vanes, 'blade_count': blades})
        tracker = make_tracker(mon, 4, sim.config.sample_rate)
        detector = CrackDetector(mon, CHANNELS)
        n_total = int(hours * 3600 * sim.config.sample_rate)
        block = int(10 * sim.config.sample_rate)
        alarms = warns = spectra = 0
        prev_level = 'OK'
        while sim.sample_index < n_total:
            b = sim.step(min(block, n_total - sim.sample_index))
            for s in tracker.push(b.start_index, b.data[:, :4], b.data[:, 4]):
                a = detector.update(s, CHANNELS)
                spectra += 1
                if a.level != prev_level:
                    if a.level == 'ERROR':
                        alarms += 1
                    elif a.level == 'WARN' and prev_level == 'OK':
                        warns += 1
                    prev_level = a.level
        wall = time.monotonic() - t0
        print(f'  {vanes}/{blades:<6d} {mistuning:9.2f} {noise:9.0e} {hours:6.2f} {spectra:8d} '
              f'{alarms / hours:9.2f} {warns / hours:8.2f} {wall:7.0f}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='shorter runs')
    parser.add_argument('--hours', type=float, default=None,
                        help='simulated hours of healthy data per case (default 1, quick 0.25)')
    parser.add_argument('--skip-node', action='store_true', help='skip the ROS node benchmark')
    parser.add_argument('--node-seconds', type=float, default=20.0)
    parser.add_argument('--sections', default='analysis,node,table,false',
                        help='comma-separated subset of analysis,node,table,false')
    args = parser.parse_args()
    sections = set(args.sections.split(','))
    if args.skip_node:
        sections.discard('node')
    hours = args.hours if args.hours is not None else (0.25 if args.quick else 1.0)
    print(f'bench_monitor: {os.cpu_count()} CPUs')
    if 'analysis' in sections:
        bench_analysis(20.0 if args.quick else 60.0)
    if 'node' in sections:
        bench_node(args.node_seconds, 100.0, 50)
        bench_node(args.node_seconds, 25.0, 49)
    if 'table' in sections:
        bench_detection_table(args.quick)
    if 'false' in sections:
        bench_false_alarms(hours)


if __name__ == '__main__':
    main()
