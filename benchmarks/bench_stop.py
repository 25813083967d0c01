# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""How long a node takes to end after Ctrl-C: while it starts, and once it runs.

Starts ``python -m bladerotor_ros.nodes.<node>`` as a user would (the whole process) and
sends it SIGINT, the same as Ctrl-C in its terminal or ``ros2 launch`` ending it, and
measures on the monotonic clock the time from the signal to the process's exit, with its
exit status.  Two cases per node:

* *starting*: the signal at a fixed delay after ``Popen`` (``--delays``), before or while
  the node is built (whether its "started" line had been printed is reported);
* *running*: the signal once the node has logged that it runs (``rig started``,
  ``monitor started``, ``recording to``), twice back to back (issue 21's double Ctrl-C).

Medians and maxima over ``--rounds`` are printed, and the load average.  The DDS domain is
claimed (``common.domains``), discovery is localhost; the recorder writes into a temporary
directory.

    .venv/bin/python benchmarks/bench_stop.py [--rounds 3] [--delays 0.5,1.0,1.5,2.0]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

from bladerotor_ros.common.domains import claim_domain

__all__ = ['main', 'stop_once']

#: The nodes, and the line each logs once it runs.
NODES = {'rig': 'rig started', 'monitor': 'monitor started', 'recorder': 'recording to'}
TIMEOUT_S = 120.0


def stop_once(node: str, env: dict, workdir: str, delay_s: float | None) -> dict:
    """Start ``node``; SIGINT it after ``delay_s`` (None: twice, once it runs); time the exit."""
    argv = [sys.executable, '-m', f'bladerotor_ros.nodes.{node}']
    if node == 'recorder':
        argv += ['--ros-args', '-p', f'rrd_path:={os.path.join(workdir, "session.rrd")}']
    process = subprocess.Popen(argv, env=env, cwd=workdir, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    running = threading.Event()

    def read() -> None:
        for line in process.stdout:
            lines.append(line)
            if NODES[node] in line:
                running.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        if delay_s is None:
            if not running.wait(TIMEOUT_S):
                raise RuntimeError(f'{node}: not running within {TIMEOUT_S} s:\n'
                                   + ''.join(lines))
        else:
            time.sleep(delay_s)
        ran = running.is_set()
        start = time.monotonic()
        process.send_signal(signal.SIGINT)
        if delay_s is None:
            process.send_signal(signal.SIGINT)
        status = process.wait(TIMEOUT_S)
        exit_s = time.monotonic() - start
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        reader.join(5.0)
    text = ''.join(lines)
    return {'exit_s': exit_s, 'status': status, 'ran': ran,
            'traceback': 'Traceback' in text}


def main() -> None:
    """Run the benchmark and print the medians and maxima."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--delays', default='0.5,1.0,1.5,2.0',
                        help='seconds after Popen of the "starting" signals, comma-separated')
    parser.add_argument('--domain', type=int, default=88)
    args = parser.parse_args()
    delays = [float(d) for d in args.delays.split(',')]
    claim = claim_domain(args.domain)
    env = dict(os.environ, ROS_DOMAIN_ID=str(claim.domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    env.pop('ROS_LOCALHOST_ONLY', None)
    results: dict[tuple[str, str], list[dict]] = {}
    loads = []
    try:
        for _ in range(args.rounds):
            for node in NODES:
                for delay in [*delays, None]:
                    case = 'running, 2 x SIGINT' if delay is None else f'SIGINT at {delay:g} s'
                    with tempfile.TemporaryDirectory(prefix='bench_stop_') as workdir:
                        loads.append(os.getloadavg()[0])
                        result = stop_once(node, env, workdir, delay)
                    results.setdefault((node, case), []).append(result)
                    print(f'{node:<8} {case:<20} exit {result["exit_s"]:.2f} s, status '
                          f'{result["status"]}, {"ran" if result["ran"] else "starting"}'
                          + (', TRACEBACK' if result['traceback'] else ''), flush=True)
    finally:
        claim.release()
    print(f'time from SIGINT to exit, median / max of {args.rounds} (load average '
          f'{min(loads):.2f}-{max(loads):.2f}):')
    for (node, case), runs in results.items():
        times = [r['exit_s'] for r in runs]
        statuses = sorted({r['status'] for r in runs})
        ran = sum(r['ran'] for r in runs)
        print(f'  {node:<8} {case:<20} {statistics.median(times):.2f} / {max(times):.2f} s  '
              f'status {statuses}  running when signalled {ran}/{len(runs)}  tracebacks '
              f'{sum(r["traceback"] for r in runs)}')


if __name__ == '__main__':
    main()
