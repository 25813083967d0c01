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
"""Benchmark of the rig node (prints figures; not a test, asserts nothing).

1. Real time: the rig at real_time_factor 1, fs = 10 kHz, 100 blocks/s, for ``--duration`` s
   (default 60) with a subscriber on the three sensor topics.  Prints the rig process's CPU
   (% of one core, from /proc; target <= 25 %), the largest lag reported on /diagnostics
   (target < one block period, 10 ms), overruns, achieved RTF, and blocks lost.
2. Highest sustainable RTF with the subscriber attached: first flat out (RTF 0), then a
   ladder of targets set at run time; a target is sustained when the achieved RTF is within
   2 % of it, the rig never re-anchored its schedule, and the subscriber lost < 1 % of blocks.

    python benchmarks/bench_rig_node.py [--duration 60] [--step-s 4] [--domain 30]
"""

import argparse
import json
import math
import os
from pathlib import Path
import statistics
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / 'test')]

from bladerotor_ros.messages import msg_to_block, SENSOR_STREAMS  # noqa: E402
from ros_helpers import (NodeProcess, ros_context, running, set_parameters,  # noqa: E402
                         spin_until, wait_for_subscriptions_matched)

CLOCK_TICKS = os.sysconf('SC_CLK_TCK')
#: A bare python loop waking every 10 ms, run beside the rig: how late does the OS wake a
#: thread on this machine right now?  Separates machine load from the rig's own lag.
REFERENCE_TIMER = """
import json, sys, threading, time
duration = float(sys.argv[1]); event = threading.Event(); start = time.monotonic()
maxima, late, k = [], 0.0, 0
while True:
    k += 1
    deadline = start + 0.01 * k
    if deadline - start > duration:
        break
    event.wait(max(0.0, deadline - time.monotonic()))
    late = max(late, time.monotonic() - deadline)
    if k % 100 == 0:
        maxima.append(late * 1e3); late = 0.0
print(json.dumps(maxima))
"""


def process_cpu_s(pid: int) -> float:
    """Return user + system CPU time (s) of process ``pid`` and its threads."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


class Probe:
    """Subscriber on the sensor topics and /diagnostics, counting blocks and gaps."""

    def __init__(self, node, rig_name: str = '/rig') -> None:
        qos = QoSProfile(depth=200, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.subs = [node.create_subscription(Float64MultiArray, '/' + s.topic,
                                              lambda m, n=s.name: self._block(n, m), qos)
                     for s in SENSOR_STREAMS]
        node.create_subscription(DiagnosticArray, '/diagnostics', self._diagnostics, 50)
        self.rig_name = rig_name
        self.diagnostics: list[dict] = []
        self.restart()

    def restart(self) -> None:
        self.received = {s.name: 0 for s in SENSOR_STREAMS}
        self.lost = {s.name: 0 for s in SENSOR_STREAMS}
        self.next_index = {s.name: None for s in SENSOR_STREAMS}
        self.diagnostics = []

    def _block(self, name: str, msg: Float64MultiArray) -> None:
        block = msg_to_block(msg)
        expected = self.next_index[name]
        if expected is not None and block.start_index > expected:
            self.lost[name] += (block.start_index - expected) // block.sample_count
        self.next_index[name] = block.next_index
        self.received[name] += 1

    def _diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.hardware_id == self.rig_name:
                values = {kv.key: kv.value for kv in status.values}
                values['level'] = status.level
                self.diagnostics.append(values)

    def loss_fraction(self) -> float:
        total = sum(self.received.values()) + sum(self.lost.values())
        return sum(self.lost.values()) / total if total else 1.0


def spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)


def window(probe: Probe, executor, rig, seconds: float) -> dict:
    """Measure over ``seconds`` of wall time (diagnostics periods that end inside it)."""
    probe.restart()
    cpu0, wall0 = process_cpu_s(rig.pid), time.monotonic()
    spin_for(executor, seconds)
    cpu1, wall1 = process_cpu_s(rig.pid), time.monotonic()
    diags = probe.diagnostics[1:]  # the first period may straddle a parameter change
    if not diags:
        diags = probe.diagnostics
    return {
        'period_max_lag_ms': [float(d['max_lag_ms']) for d in diags],
        'cpu_percent': 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
        'achieved_rtf': (sum(float(d['achieved_rtf']) for d in diags) / len(diags)
                         if diags else 0.0),
        'max_lag_ms': max((float(d['max_lag_ms']) for d in diags), default=math.nan),
        'overruns': sum(int(d['overruns_in_period']) for d in diags),
        'resyncs': (int(diags[-1]['resyncs']) - int(diags[0]['resyncs'])) if diags else 0,
        'warn_periods': sum(d['level'] != b'\x00' for d in diags),
        'periods': len(diags),
        'received': dict(probe.received),
        'lost': dict(probe.lost),
        'loss_fraction': probe.loss_fraction(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=60.0, help='real-time phase (s)')
    parser.add_argument('--step-s', type=float, default=4.0,
                        help='wall time per RTF target of the ladder (s)')
    parser.add_argument('--domain', type=int, default=30, help='ROS_DOMAIN_ID')
    args = parser.parse_args()
    config = REPO / 'config' / 'paper_asynchronous.yaml'
    with ros_context(args.domain) as context:
        rig = NodeProcess.start('bladerotor_ros.nodes.rig', args.domain, params_file=config,
                                params={'real_time_factor': 1.0, 'block_rate': 100.0,
                                        'diagnostics_period': 1.0})
        with running(rig):
            node = rclpy.create_node('bench_probe', context=context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            probe = Probe(node)
            wait_for_subscriptions_matched(executor, probe.subs, 60.0, rig)
            spin_until(executor, lambda: len(probe.diagnostics) >= 2, 30.0, 'diagnostics',
                       rig)
            print(f'rig pid {rig.pid}; real-time phase: RTF 1, fs 10 kHz, 100 blocks/s, '
                  f'{args.duration:g} s, subscriber on {len(SENSOR_STREAMS)} topics',
                  flush=True)
            load_before = os.getloadavg()[0]
            reference = subprocess.Popen([sys.executable, '-c', REFERENCE_TIMER,
                                          str(args.duration)], stdout=subprocess.PIPE, text=True)
            rt = window(probe, executor, rig, args.duration)
            reference_maxima = json.loads(reference.communicate(timeout=60)[0])
            blocks = sum(rt['received'].values()) + sum(rt['lost'].values())
            lags = rt['period_max_lag_ms']
            print(f'  load average       {load_before:.2f} -> {os.getloadavg()[0]:.2f} (2 cores)')
            print(f'  rig CPU            {rt["cpu_percent"]:6.2f} % of one core (target <= 25 %)')
            print(f'  max lag            {rt["max_lag_ms"]:6.2f} ms (block period 10 ms); '
                  f'per 1 s period: median {statistics.median(lags):.2f} ms, '
                  f'{sum(v < 10.0 for v in lags)} of {len(lags)} periods below 10 ms')
            print(f'  reference timer    a bare python 10 ms sleep loop beside it woke up to '
                  f'{max(reference_maxima):.2f} ms late; per 1 s: median '
                  f'{statistics.median(reference_maxima):.2f} ms')
            print(f'  overruns           {rt["overruns"]} (blocks later than one block period); '
                  f'WARN periods {rt["warn_periods"]} of {rt["periods"]}')
            print(f'  achieved RTF       {rt["achieved_rtf"]:.4f}')
            print(f'  blocks received    {sum(rt["received"].values())} of {blocks} '
                  f'(lost {sum(rt["lost"].values())})', flush=True)

            print('highest sustainable RTF, subscriber attached:', flush=True)
            set_parameters(executor, node, '/rig', {'real_time_factor': 0.0}, process=rig)
            flat = window(probe, executor, rig, args.step_s)
            print(f'  RTF 0 (flat out): achieved {flat["achieved_rtf"]:.1f}, rig CPU '
                  f'{flat["cpu_percent"]:.0f} %, subscriber lost '
                  f'{100 * flat["loss_fraction"]:.1f} % of blocks', flush=True)
            best = 1.0
            for target in (2, 5, 10, 20, 30, 50, 75, 100, 150, 200, 300, 500):
                if target > 1.2 * flat['achieved_rtf']:
                    break
                set_parameters(executor, node, '/rig', {'real_time_factor': float(target)},
                               process=rig)
                w = window(probe, executor, rig, args.step_s)
                held = (w['achieved_rtf'] >= 0.98 * target and w['resyncs'] == 0
                        and w['loss_fraction'] < 0.01)
                print(f'  RTF {target:>4}: achieved {w["achieved_rtf"]:7.2f}, max lag '
                      f'{w["max_lag_ms"]:6.2f} ms, rig CPU {w["cpu_percent"]:5.1f} %, '
                      f'lost {100 * w["loss_fraction"]:5.2f} % -> '
                      f'{"sustained" if held else "NOT sustained"}', flush=True)
                if not held:
                    break
                best = float(target)
            print(f'highest sustainable RTF with a subscriber attached: {best:g}', flush=True)
            executor.shutdown()
            node.destroy_node()
            code, _ = rig.stop()
            print(f'rig exit status {code}')


if __name__ == '__main__':
    main()
