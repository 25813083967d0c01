# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The monitor node's worst callback time around the end of a BTT speed sweep.

Run from the repository root::

    python benchmarks/bench_monitor_callbacks.py            # both variants, 2 repeats
    python benchmarks/bench_monitor_callbacks.py --repeats 3 --variants worker

The rig (defaults, seed 0, 1.5 rpm speed wander) runs 2900 rpm for 3 s, then up to 4900 rpm
at 50 rpm/s: the run-up's resonance fit (EO 7, 5 blades, ~2700 revolutions) is due 40
steady revolutions after the top.  Its messages (lateral, torsion, keyphasor, BTT arrivals
and OPR of every 10 ms block, and the BTT configuration) are built once, then fed to a
``MonitorNode`` in this process by calling its subscription callbacks directly, one block
after the other; after each block the node's executor is spun once (its timer and the
check for a finished sweep fit).  Up to 1.5 s of stream before the sweep's end the
blocks go in as fast as they are analysed; from there for 3 s of stream they are paced at
real time (a block every 10 ms), as the rig publishes them.

Variants of the same code: ``callback`` fits the sweep inside the arrivals' callback
(``make_btt_monitor`` without ``defer_sweep_fits``: what the node did before), ``worker``
is the node as it is (the sweep's revolutions joined on its worker thread, the fit in its
helper process, :mod:`bladerotor_ros.nodes.ordered_worker`), ``thread`` the same with the
fit on a second thread instead of the process (the GIL shared with the callbacks),
``control`` the node as it is over a stretch 5.5 s earlier (no sweep ends in it).
Printed per variant and repeat, over the paced stretch: the worst single callback (ms, and
which), the worst lateness of a block (its callbacks' end less its due time, ms: how long
shaft blocks queue), the blocks later than 20 ms, the sweep result's delay (blocks between
the sweep's end and its result on ``monitor/btt_blades``) and its fitted frequencies (the
same in every variant).  The figures go into doc/benchmarks.md.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import math
from pathlib import Path
import sys
import time

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

SCENARIO = '0: speed_rpm=2900; 3: speed_rpm=2900; 43: speed_rpm=4900'
SECONDS = 46.0
BLOCK_S = 0.01
PACED_BEFORE_S, PACED_S = 1.5, 3.0


def build_messages():
    """Return (config message, per-block message tuples, sweep-end block index)."""
    from bladerotor_ros.analysis.btt import BttConfig
    from bladerotor_ros.analysis.btt_monitor import BttMonitor
    from bladerotor_ros.model.btt import tip_radius_m
    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.model.simulation import CHANNELS, RigSimulator
    from bladerotor_ros.wire.blocks import block_to_msg
    from bladerotor_ros.wire.btt import arrivals_to_msg, config_to_msg, opr_to_msg
    from bladerotor_ros.wire.topics import SENSOR_STREAMS

    cfg = RigConfig(dict(speed_rpm=2900.0, seed=0, scenario=SCENARIO, speed_wander_rpm=1.5,
                         speed_wander_bandwidth_hz=0.05))
    sim = RigSimulator(cfg)
    columns = [[CHANNELS.index(c) for c in s.channels] for s in SENSOR_STREAMS]
    config_msg = config_to_msg(cfg.btt_probe_angles_rad, tip_radius_m(cfg), cfg.blade_count,
                               cfg.btt_clock_hz)
    probe = BttMonitor(BttConfig(probe_angles_rad=tuple(cfg.btt_probe_angles_rad),
                                 tip_radius_m=tip_radius_m(cfg), blade_count=cfg.blade_count),
                       engine_orders=(cfg.vane_count,), defer_sweep_fits=True)
    blocks, sweep_end = [], None
    n = int(round(cfg.sample_rate * BLOCK_S))
    for k in range(int(SECONDS / BLOCK_S)):
        b = sim.step(n)
        h = 1.0 / b.sample_rate
        shaft = tuple(block_to_msg(b.data[:, c], b.start_index, h, s.label, t0_s=b.t0)
                      for s, c in zip(SENSOR_STREAMS, columns))
        btt = b.btt
        blocks.append(shaft + (
            arrivals_to_msg(btt.arrival_times_s, btt.arrival_probes, b.start_index, h, b.t0),
            opr_to_msg(btt.opr_times_s, b.start_index, h, b.t0)))
        out = probe.push(btt.arrival_times_s, btt.arrival_probes, btt.opr_times_s)
        if sweep_end is None and any(not hasattr(r, 'source') for r in out):
            sweep_end = k
    if sweep_end is None:
        raise SystemExit('no sweep completed: lengthen SECONDS')
    return config_msg, blocks, sweep_end


def run(variant: str, config_msg, blocks, sweep_end: int) -> dict:
    """Feed the messages to a MonitorNode; return the paced stretch's figures."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from bladerotor_ros.analysis import monitor_config
    import bladerotor_ros.nodes.monitor as monitor_module

    make = monitor_config.make_btt_monitor
    if variant == 'control':
        sweep_end -= int((PACED_BEFORE_S + PACED_S + 1.0) / BLOCK_S)   # no sweep ends in it
    if variant == 'callback':
        monitor_module.make_btt_monitor = lambda c, layout, **_: make(c, layout)
    else:
        monitor_module.make_btt_monitor = make
    pool = monitor_module.quiet_process_pool
    if variant == 'thread':
        monitor_module.quiet_process_pool = lambda: concurrent.futures.ThreadPoolExecutor(1)
    published = []

    class Timed(monitor_module.MonitorNode):
        def _publish_btt(self, result):
            published.append((len(fed), result))
            super()._publish_btt(result)

    fed: list[int] = []
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = Timed(context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        node.btt_config_callback(config_msg)
        callbacks = (('lateral', node.lateral_callback), ('torsion', node.torsion_callback),
                     ('keyphasor', node.keyphasor_callback),
                     ('btt_arrivals', node.btt_arrivals_callback),
                     ('btt_opr', node.btt_opr_callback))
        first = max(0, sweep_end - int(PACED_BEFORE_S / BLOCK_S))
        last = min(len(blocks), first + int(PACED_S / BLOCK_S))
        worst, worst_what, late, lateness = 0.0, '', 0, []
        start = None
        for k, messages in enumerate(blocks[:last]):
            paced = k >= first
            if paced:
                if start is None:
                    start = time.perf_counter()
                due = start + (k - first) * BLOCK_S
                wait = due - time.perf_counter()
                if wait > 0:
                    time.sleep(wait)
            for (name, callback), msg in zip(callbacks, messages):
                t0 = time.perf_counter()
                callback(msg)
                spent = time.perf_counter() - t0
                if paced and spent > worst:
                    worst, worst_what = spent, name
            t0 = time.perf_counter()
            executor.spin_once(timeout_sec=0.0)
            spent = time.perf_counter() - t0
            if paced and spent > worst:
                worst, worst_what = spent, 'spin (timer, fit result)'
            fed.append(k)
            if paced:
                lateness.append(time.perf_counter() - due)
                late += lateness[-1] > 0.02
        # the result may still be on its way: spin until it is there (evidence, not time)
        while not any(r.source == 'resonance' for _, r in published) and \
                node._btt_worker.pending:
            executor.spin_once(timeout_sec=0.1)
        left = node.shutdown()
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        monitor_module.make_btt_monitor = make
        monitor_module.quiet_process_pool = pool
    sweep = [(at, r) for at, r in published if r.source == 'resonance']
    return dict(worst_ms=worst * 1e3, worst_what=worst_what,
                late_ms=max(lateness) * 1e3, late_blocks=late, paced_blocks=len(lateness),
                delay_blocks=(sweep[0][0] - sweep_end) if sweep else None,
                fn_hz=sweep[0][1].natural_frequency_hz if sweep else None, left=left)


def main() -> None:
    """Parse the arguments and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--repeats', type=int, default=2)
    parser.add_argument('--variants', nargs='+', default=['callback', 'worker'],
                        choices=['callback', 'worker', 'thread', 'control'])
    parser.add_argument('--switch-interval-s', type=float, default=None,
                        help="the interpreter's GIL switch interval (default: Python's 5 ms)")
    args = parser.parse_args()
    if args.switch_interval_s is not None:
        sys.setswitchinterval(args.switch_interval_s)
    t0 = time.process_time()
    config_msg, blocks, sweep_end = build_messages()
    print(f'stream: {len(blocks)} blocks built in {time.process_time() - t0:.1f} CPU s; the '
          f'sweep ends at block {sweep_end}', flush=True)
    print('| variant | worst callback ms (which) | worst block lateness ms | blocks > 20 ms '
          'late | result delay blocks | fn Hz per blade |')
    print('| --- | --- | --- | --- | --- | --- |')
    for _ in range(args.repeats):
        for variant in args.variants:
            r = run(variant, config_msg, blocks, sweep_end)
            fn = ', '.join(f'{f:.3f}' for f in r['fn_hz']) if r['fn_hz'] is not None else '-'
            print(f'| {variant} | {r["worst_ms"]:.1f} ({r["worst_what"]}) | {r["late_ms"]:.1f} '
                  f'| {r["late_blocks"]} of {r["paced_blocks"]} | {r["delay_blocks"]} | {fn} |'
                  + (f' threads left: {r["left"]}' if r['left'] else ''), flush=True)
    print(f'load average {", ".join(f"{v:.1f}" for v in __import__("os").getloadavg())}; '
          f'{math.nan if not blocks else len(blocks) * BLOCK_S:g} s of stream', flush=True)


if __name__ == '__main__':
    main()
