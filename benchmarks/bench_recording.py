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
"""Cost of the rerun recordings at fs = 10 kHz, and .rrd size per simulated minute.

Prints figures, asserts nothing (timings are no test).  Run::

    python benchmarks/bench_recording.py            # offline figures
    python benchmarks/bench_recording.py --ros      # plus the recorder node at RTF 1

1. Offline: the simulator alone against the simulator plus the recording of the raw channels
   (``Recorder.log_sensor_array`` with ``SensorBlock.data``: rig/sensors and the orbit), in
   blocks of 1 s and of 0.05 s (the demo's): every sample, and the min/max envelope of 10
   samples (``raw_decimation=10``), and, as the floor that no recording code can go below,
   the same rows sent straight to rerun as ready Arrow columns.  Wall and process CPU time
   (the CPU time includes rerun's encoder and file-writer threads), and the time the
   caller's thread spends in the logging calls.  Every figure is the median of
   ``--repeats`` runs, the runs of all variants interleaved, after one warm-up run of each
   (imports, numba, rerun's threads): the machine is shared, single runs are noisy.
2. The full demo session offline (sim + order tracking + detector + everything recorded)
   against the same session without a recording, and the size of the .rrd per simulated
   minute.
3. ``--encoder``: every column kind the recorder sends, built by rerun's own column API
   (``rr.TimeColumn``, ``rr.Scalars.columns`` and the like) and by ``recording/columns.py``
   from the numpy buffers: CPU time per call, and per simulated second at a session's rates.
4. ``--cost``: the recording alone, without the simulator in the same run: 0.05 s blocks
   simulated beforehand, fed to the Recorder (every sample) and, as the floor, sent as ready
   columns one block per call, as in 1.; process CPU (rerun's threads included) per sample,
   the runs interleaved, and the ratio recorder / floor of the medians.
5. ``--memory MINUTES``: RSS of a Recorder fed MINUTES of simulated time offline at the
   recorder node's rates (samples, rotor snapshots, truth, spectra, detector), printed every
   simulated minute, with the growth from minute 2 on and the chunks sent
   (``--series-batch-s 0``: every spectrum frame and every truth row a chunk of its own).
6. ``--live``: the recorder node's live views (:class:`~bladerotor_ros.recording.live.
   LiveViews`: the BTT tip deflections from the arrivals and OPR through ``BttStream``, the
   1x vectors of the Bode and polar views from x, y and the keyphasor pulses) fed the rig's
   blocks of 10 ms at the defaults (BTT on) during a run-up, against the Recorder's samples
   alone: process CPU per simulated second, the runs interleaved, medians.
8. ``--topics``: the live views' three topics received and decoded, as rclpy messages
   against raw bytes (``raw=True``, decoded in place), the rest of the recorder left out.
7. ``--ros``: the rig node at real_time_factor 1 and the recorder node, CPU time of the
   recorder process over the run as a share of one core (target: at most 15 %), at the
   rig's default block_rate of 100 Hz and at the demo's 20 Hz.

The script runs against the tree it sits in (``REPO_ROOT``).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import signal
import statistics
import subprocess
import sys
import tempfile
import time

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

from bladerotor_ros.apps import demo  # noqa: E402
from bladerotor_ros.model.config import RigConfig  # noqa: E402
from bladerotor_ros.recording import ENTITY_PATHS, RAW_CHANNELS, Recorder  # noqa: E402

try:
    from bladerotor_ros.recording.columns import Column, f64_lists, TimeNs  # noqa: E402
except ImportError:  # the single-module recording.py before ca. 2026-12-16, for comparisons
    from bladerotor_ros.recording import _Column as Column  # noqa: E402
    from bladerotor_ros.recording import _f64_lists as f64_lists
    from bladerotor_ros.recording import _TimeNs as TimeNs
import numpy as np  # noqa: E402
import rerun as rr  # noqa: E402

from bladerotor_ros.model.simulation import CHANNELS, RigSimulator  # noqa: E402

RAW = [CHANNELS.index(name) for name, _unit in RAW_CHANNELS]


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _median(values: list[float]) -> float:
    return statistics.median(values)


def _offline_run(cfg: RigConfig, duration_s: float, block_s: float, path: str | None,
                 variant: str = 'sim') -> tuple[float, float, float, int]:
    """Return wall s, process CPU s, caller-thread s in logging calls, samples.

    ``variant``: ``sim`` (no recording), ``raw`` / ``raw/K`` (``Recorder.log_sensor_array``,
    every sample / the min-max envelope of K samples), ``floor`` (no Recorder: every block's
    raw channels straight to ``send_columns`` as ready Arrow columns, one row per sample:
    rerun's own cost, which no recording code can go below).
    """
    fs = cfg.sample_rate
    block = int(round(block_s * fs))
    n_blocks = int(round(duration_s / block_s))
    sim = RigSimulator(cfg)
    sim.step(block)  # warm caches (numba is compiled by the warm-up run)
    sim.reset()
    rec = stream = None
    if variant.startswith('raw'):
        rec = Recorder(rrd_path=path, raw_decimation=int(variant.partition('/')[2] or 1))
    elif variant == 'floor':
        stream = rr.RecordingStream('bench_floor')
        stream.save(path)
    caller = 0.0
    w0, c0 = _clock()
    for _ in range(n_blocks):
        b = sim.step(block)
        t = time.thread_time()
        if rec is not None:
            rec.log_sensor_array(b.t0, fs, b.data, CHANNELS)
        elif stream is not None:
            ns = (b.start_index + np.arange(len(b.data), dtype=np.int64)) * int(1e9 / fs)
            stream.send_columns(ENTITY_PATHS['sensors'], indexes=[TimeNs(ns)], columns=[
                Column(rr.Scalars.descriptor_scalars(),
                       f64_lists(np.ascontiguousarray(b.data[:, RAW])))])
        caller += time.thread_time() - t
    t = time.thread_time()
    if rec is not None:
        rec.close()  # the cost of writing everything out belongs to the recording
    elif stream is not None:
        stream.flush()
        stream.disconnect()
    caller += time.thread_time() - t
    w1, c1 = _clock()
    return w1 - w0, c1 - c0, caller, n_blocks * block


#: What the offline figure compares with the simulator alone.
_VARIANTS = ('raw', 'raw/10', 'floor')


def bench_offline(duration_s: float, block_s: float, tmp: str, repeats: int) -> dict:
    """Return median wall/CPU/caller seconds of the simulator alone and with each variant."""
    cfg = RigConfig({'probe_noise_m': 1e-6, 'eccentricity': 1e-5, 'crack_depth_ratio': 0.3})
    paths = {v: os.path.join(tmp, v.replace('/', '_') + '.rrd') for v in _VARIANTS}
    for v in ('sim',) + _VARIANTS:  # warm-up of each
        _offline_run(cfg, 1.0, block_s, paths.get(v), v)
    runs: dict[str, list] = {v: [] for v in ('sim',) + _VARIANTS}
    for _ in range(repeats):  # interleaved: each variant sees the same machine
        for v in runs:
            runs[v].append(_offline_run(cfg, duration_s, block_s, paths.get(v), v))
    out = {v: tuple(_median([r[i] for r in rs]) for i in range(3)) for v, rs in runs.items()}
    out['bytes'] = {v: os.path.getsize(p) for v, p in paths.items()}
    out['samples'] = runs['sim'][0][3]
    empty = [_open_close(os.path.join(tmp, 'empty.rrd')) for _ in range(repeats)]
    out['open_close'] = (_median([w for w, _c in empty]), _median([c for _w, c in empty]))
    return out


def _open_close(path: str) -> tuple[float, float]:
    """Return wall and CPU s of opening and closing a recording with no data."""
    w0, c0 = _clock()
    Recorder(rrd_path=path).close()
    w1, c1 = _clock()
    return w1 - w0, c1 - c0


def bench_session(duration_s: float, tmp: str, repeats: int) -> dict:
    """Return median wall/CPU and the size of the full offline session (demo.run_offline)."""
    cfg = demo.demo_config(crack_at_s=duration_s / 2)
    path = os.path.join(tmp, 'session.rrd')
    demo.run_offline(cfg, 1.0, rrd_path=path, echo=None)  # warm-up
    runs: dict[str, list] = {'session, no recording': [], 'session + recording': []}
    for _ in range(repeats):
        for label, rrd in (('session, no recording', None), ('session + recording', path)):
            w0, c0 = _clock()
            demo.run_offline(cfg, duration_s, rrd_path=rrd, echo=None)
            w1, c1 = _clock()
            runs[label].append((w1 - w0, c1 - c0))
    out = {label: (_median([r[0] for r in rs]), _median([r[1] for r in rs]))
           for label, rs in runs.items()}
    out['bytes'] = os.path.getsize(path)
    return out


def bench_cost(duration_s: float, tmp: str, repeats: int, block_s: float = 0.05
               ) -> dict[str, float]:
    """Return the median process CPU per sample (s) of the Recorder and of the floor alone."""
    cfg = RigConfig({'probe_noise_m': 1e-6, 'eccentricity': 1e-5, 'crack_depth_ratio': 0.3})
    sim = RigSimulator(cfg)
    fs = cfg.sample_rate
    block = int(round(block_s * fs))
    blocks = [sim.step(block) for _ in range(int(round(duration_s / block_s)))]
    n = len(blocks) * block
    path = os.path.join(tmp, 'cost.rrd')

    def recorder() -> None:
        rec = Recorder(rrd_path=path)
        for b in blocks:
            rec.log_sensor_array(b.t0, fs, b.data, CHANNELS, start_index=b.start_index)
        rec.close()

    def floor() -> None:
        stream = rr.RecordingStream('bench_floor')
        stream.save(path)
        for b in blocks:
            ns = (b.start_index + np.arange(len(b.data), dtype=np.int64)) * int(1e9 / fs)
            stream.send_columns(ENTITY_PATHS['sensors'], indexes=[TimeNs(ns)], columns=[
                Column(rr.Scalars.descriptor_scalars(),
                       f64_lists(np.ascontiguousarray(b.data[:, RAW])))])
        stream.flush()
        stream.disconnect()
    runs: dict[str, list[float]] = {'recorder': [], 'floor': []}
    for fn in (recorder, floor):  # warm-up
        fn()
    for _ in range(repeats):
        for name, fn in (('recorder', recorder), ('floor', floor)):
            c0 = time.process_time()
            fn()
            runs[name].append((time.process_time() - c0) / n)
    return {name: _median(values) for name, values in runs.items()}


def bench_live(duration_s: float, tmp: str, repeats: int) -> dict[str, float]:
    """Return the median process CPU per simulated second (s): samples, samples + live views."""
    from bladerotor_ros.recording.live import LiveViews

    cfg = RigConfig({'speed_rpm': 2100.0, 'scenario': f'0: speed_rpm=2100; {duration_s}: '
                     'speed_rpm=2900'})
    sim = RigSimulator(cfg)
    fs = cfg.sample_rate
    blocks = [sim.step(int(round(0.01 * fs))) for _ in range(int(round(duration_s / 0.01)))]
    xy = [CHANNELS.index('x'), CHANNELS.index('y')]
    layout = {'probe_angles_rad': cfg.btt_probe_angles_rad, 'blade_count': cfg.blade_count,
              'tip_radius_m': cfg.disk_outer_radius + cfg.blade_length}
    path = os.path.join(tmp, 'live.rrd')

    def run(live: bool) -> None:
        rec = Recorder(rrd_path=path, batch_s=1.0, series_batch_s=10.0)
        views = LiveViews(rec) if live else None
        if views is not None:
            views.btt_config(layout)
        for b in blocks:
            rec.log_sensor_array(b.t0, fs, b.data, CHANNELS, start_index=b.start_index)
            if views is not None:
                views.lateral(b.start_index, fs, b.data[:, xy])
                views.pulses(b.start_index, b.keyphasor_times_s)
                views.btt_arrivals(b.start_index, b.btt.arrival_times_s, b.btt.arrival_probes)
                views.btt_opr(b.start_index, b.btt.opr_times_s)
        rec.close()
    runs: dict[str, list[float]] = {'samples': [], 'live': []}
    for live in (False, True):  # warm-up
        run(live)
    for _ in range(repeats):
        for name, live in (('samples', False), ('live', True)):
            c0 = time.process_time()
            run(live)
            runs[name].append((time.process_time() - c0) / duration_s)
    return {name: _median(values) for name, values in runs.items()}


def _cpu_per_call(fn, repeats: int) -> float:
    """Return the median CPU time of one call of ``fn`` (s), over ``repeats`` rounds of 50."""
    fn()
    times = []
    for _ in range(repeats):
        c0 = time.process_time()
        for _ in range(50):
            fn()
        times.append((time.process_time() - c0) / 50)
    return _median(times)


def bench_encoder(repeats: int) -> list[tuple[str, float, float, float]]:
    """Return (column kind, calls per simulated second, ours s/call, rerun API s/call)."""
    from bladerotor_ros.recording import columns as enc
    rng = np.random.default_rng(0)
    ns = np.arange(5000, dtype=np.int64) * 100_000
    values = rng.standard_normal((5000, 5))
    orbit = rng.standard_normal((10, 250, 2)).astype(np.float32)
    quaternion = rng.standard_normal((15, 4)).astype(np.float32)
    translation = rng.standard_normal((15, 3)).astype(np.float32)
    blades = rng.standard_normal((15, 5, 7, 3)).astype(np.float32)
    colors = np.full(75, 0xBEC8D7FF, np.uint32)
    radii = np.full(75, 0.004, np.float32)
    labels = [f'blade {i % 5}' for i in range(75)]
    truth = rng.standard_normal(10)
    bars = rng.random(780).astype(np.float32)
    strip = rng.standard_normal((320, 3)).astype(np.float32)
    import pyarrow as pa

    def api(columns):
        return [c.as_arrow_array() for c in columns]
    kinds = [  # (kind, calls per simulated second at the defaults, ours, rerun's API)
        ('rig/sensors: 5000 rows x 5 (a 0.5 s batch)', 2.0,
         lambda: (enc.TimeNs(ns).as_arrow_array(), enc.f64_lists(values)),
         lambda: (rr.TimeColumn('sim_time', duration=ns.astype('timedelta64[ns]'))
                  .as_arrow_array(), api(rr.Scalars.columns(scalars=values)))),
        ('rig/orbit: 10 strips of 250 points', 2.0,
         lambda: enc.strip_lists(orbit.reshape(-1, 2), 250, 1, rows=10),
         lambda: api(rr.LineStrips2D.columns(strips=list(orbit)))),
        ('rotor: 15 poses', 2.0,
         lambda: (enc.vector_lists(translation), enc.vector_lists(quaternion)),
         lambda: api(rr.Transform3D.columns(translation=translation, quaternion=quaternion))),
        ('rotor/blades: 15 rows x 5 blades', 2.0,
         lambda: (enc.strip_lists(blades.reshape(-1, 3), 7, 5, rows=15),
                  enc.lists(pa.array(colors, pa.uint32()), 15, 5),
                  enc.lists(pa.array(radii, pa.float32()), 15, 5),
                  enc.lists(pa.array(labels, pa.string()), 15, 5)),
         lambda: api(rr.LineStrips3D.columns(strips=list(blades.reshape(-1, 7, 3)),
                                             colors=colors, radii=radii, labels=labels)
                     .partition([5] * 15))),
        ('rig/truth/*: 10 rows (4 series)', 8.0,
         lambda: enc.f64_lists(truth[:, None]),
         lambda: api(rr.Scalars.columns(scalars=truth))),
        ('monitor/spectrum/*: one frame of 780 bars (3 series x 3 channels)', 18.0,
         lambda: enc.tensor_f32_lists(bars),
         lambda: api(rr.BarChart.columns(values=bars[None, :]))),
        ('monitor/waterfall/*: one line of 320 points (3 channels)', 6.0,
         lambda: enc.strip_lists(strip, 320, 1, rows=1),
         lambda: api(rr.LineStrips3D.columns(strips=[strip]))),
    ]
    return [(kind, rate, _cpu_per_call(ours, repeats), _cpu_per_call(theirs, repeats))
            for kind, rate, ours, theirs in kinds]


def _rss_mb() -> float:
    """Return this process's resident set size (MB), from /proc/self/statm."""
    pages = int(Path('/proc/self/statm').read_text().split()[1])
    return pages * os.sysconf('SC_PAGE_SIZE') / 2**20


#: Indicators of the monitor's crack status (dB over the baseline), 1 Hz.
_MEMORY_INDICATORS = ('x_6x', 'y_6x', 'x_8x', 'y_8x', 'torsion_angle_6x', 'torsion_angle_8x',
                      'torsion_rate_6x', 'torsion_rate_8x')


def bench_memory(minutes: float, tmp: str, series_batch_s: float | None = None,
                 batch_s: float = 0.5,
                 split_s: float | None = None) -> tuple[list[tuple[float, float]], int]:
    """Feed a Recorder ``minutes`` of simulated time at the recorder node's rates.

    What the node gets from the soak's rig and monitor (defaults): 100 blocks a second of
    100 samples on each of the three sensor topics (one ``log_sensor_array`` call per
    topic), a rotor snapshot at 25 Hz, the ground truth at 10 Hz (speed, crack depth,
    open fraction, eccentricity), a spectrum of four channels at 2 Hz (800 bins), the crack
    status with eight indicators at 1 Hz.  The rerun stream is flushed every 0.5 s of
    simulated time, so that at most that much is queued, as at real time.

    Returns ((simulated minute, RSS MB) every minute, then (nan, RSS) after ``close()``;
    number of chunks sent with ``send_columns``).  ``series_batch_s`` None: the Recorder's
    default (so that the script also runs against a tree without the option); likewise
    ``split_s`` (the Recorder's default is one file).
    """
    cfg = RigConfig({'eccentricity': 1e-5})
    sim = RigSimulator(cfg)
    block, fs = 100, int(cfg.sample_rate)
    pattern = [sim.step(block) for _ in range(50)]
    snapshot = sim.snapshot()
    column = {name: i for i, name in enumerate(CHANNELS)}
    streams = [(names, [column[c] for c in names]) for names in
               (('x', 'y'), ('torsion_angle', 'torsion_rate'), ('shaft_angle', 'speed'))]
    orders = np.arange(1, 801) * 0.05
    amplitude = np.random.default_rng(0).random(800) * 1e-6
    options = {} if series_batch_s is None else {'series_batch_s': series_batch_s}
    if split_s is not None:
        options['split_s'] = split_s
    rec = Recorder(rrd_path=os.path.join(tmp, 'memory.rrd'), rotor_from_samples=True,
                   batch_s=batch_s, **options)
    rec.log_setup(cfg)
    chunks = [0]
    send_columns = rec.rec.send_columns

    def counted(*args, **kwargs):
        chunks[0] += 1
        return send_columns(*args, **kwargs)
    rec.rec.send_columns = counted
    per_second = fs // block
    per_minute = 60 * per_second
    out = [(0.0, _rss_mb())]
    for k in range(int(minutes * per_minute)):
        b, t = pattern[k % len(pattern)], k * block / fs
        for names, columns in streams:
            rec.log_sensor_array(t, fs, b.data[:, columns], names, start_index=k * block)
        if k % (per_second // 25) == 0:
            rec.log_rotor_snapshot(t, snapshot)
        if k % (per_second // 10) == 0:
            rec.log_truth(t, speed_rpm=2900.0 + 0.01 * (k % 7), crack_depth_ratio=0.0,
                          crack_open_fraction=0.0, eccentricity=1e-5)
        if k % (per_second // 2) == 0:
            for channel in ('x', 'y', 'torsion_angle', 'torsion_rate'):
                rec.log_spectrum(t, channel, orders, amplitude)
        if k % per_second == 0:
            rec.log_detector(t, 'healthy', {name: 0.1 * (k % 5) for name in _MEMORY_INDICATORS})
        if k % (per_second // 2) == 0:
            rec.rec.flush(timeout_sec=60.0)
        if (k + 1) % per_minute == 0:
            out.append(((k + 1) / per_minute, _rss_mb()))
    rec.close()
    out.append((math.nan, _rss_mb()))
    return out, chunks[0]


def bench_ros(seconds: float, block_rate_hz: float, domain_id: int, tmp: str,
              live_views: bool = True, tree: Path = REPO_ROOT) -> dict:
    """Run rig (RTF 1) + recorder of ``tree`` for ``seconds``; return the recorder's CPU."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONPATH=str(tree),
               PYTHONUNBUFFERED='1')
    env.pop('ROS_LOCALHOST_ONLY', None)
    rrd = os.path.join(tmp, f'ros_{block_rate_hz:g}.rrd')

    def start(module: str, *params: str) -> subprocess.Popen:
        args = [sys.executable, '-m', module, '--ros-args']
        for p in params:
            args += ['-p', p]
        return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True)

    recorder = start('bladerotor_ros.nodes.recorder', f'rrd_path:={rrd}',
                     f'live_views:={str(live_views).lower()}')
    time.sleep(3.0)  # start-up (imports) is not part of the steady-state figure
    rig = start('bladerotor_ros.nodes.rig', 'real_time_factor:=1.0',
                f'block_rate:={block_rate_hz}', 'probe_noise_m:=1e-6')
    deadline = time.monotonic() + 30.0  # measure once the samples flow into the file
    while time.monotonic() < deadline and (
            not os.path.exists(rrd) or os.path.getsize(rrd) < 100_000):
        time.sleep(0.1)
    time.sleep(1.0)
    before = _proc_cpu(recorder.pid)
    w0 = time.perf_counter()
    time.sleep(seconds)
    after = _proc_cpu(recorder.pid)
    wall = time.perf_counter() - w0
    for p in (rig, recorder):
        p.send_signal(signal.SIGINT)
    log = recorder.communicate(timeout=30)[0]
    rig.communicate(timeout=30)
    line = next((x for x in log.splitlines() if 'recording closed' in x), log[-300:])
    blocks = int(line.split(' blocks,')[0].rsplit(' ', 1)[1]) if ' blocks,' in line else 0
    return {'cpu_share': (after - before) / wall, 'wall': wall, 'log': line.strip(),
            'cpu_per_sim_s': (after - before) / max(blocks / block_rate_hz, 1e-9),
            'bytes': os.path.getsize(rrd) if os.path.exists(rrd) else 0}


_TOPICS_CHILD = r"""
import os, sys, time
import rclpy
from rclpy.experimental import EventsExecutor
from std_msgs.msg import Float64MultiArray
from bladerotor_ros.wire.blocks import msg_to_pulses
from bladerotor_ros.wire.btt import msg_to_arrivals, msg_to_opr
from bladerotor_ros.wire.topics import (BTT_ARRIVALS_TOPIC, BTT_OPR_TOPIC,
                                        KEYPHASOR_PULSES_TOPIC, sensor_qos)
raw, seconds = sys.argv[1] == 'raw', float(sys.argv[2])
rclpy.init()
node = rclpy.create_node('topics_bench')
blocks = [0]
subs = [node.create_subscription(Float64MultiArray, topic, lambda m, f=f: f(m), sensor_qos(100),
                                 raw=raw)
        for topic, f in ((KEYPHASOR_PULSES_TOPIC, msg_to_pulses),
                         (BTT_ARRIVALS_TOPIC, msg_to_arrivals), (BTT_OPR_TOPIC, msg_to_opr))]
node.create_subscription(Float64MultiArray, 'sensors/keyphasor',
                         lambda m: blocks.__setitem__(0, blocks[0] + 1), sensor_qos(100), raw=True)
ex = EventsExecutor()
ex.add_node(node)
while blocks[0] < 300:
    ex.spin_once(0.1)
b0, c0, end = blocks[0], time.process_time(), time.monotonic() + seconds
while time.monotonic() < end:
    ex.spin_once(0.1)
print((time.process_time() - c0) / ((blocks[0] - b0) / 100.0), flush=True)
os._exit(0)
"""


def bench_topics(seconds: float, domain_id: int, repeats: int) -> dict[str, float]:
    """Return the median process CPU per simulated s (s) of a subscriber to the live topics.

    A process subscribed to ``sensors/keyphasor_pulses``, ``btt_arrivals`` and ``btt_opr``
    (and, raw, ``sensors/keyphasor`` to count the blocks) that decodes every message with
    the recorder's decoders, fed by the rig at RTF 1 and 100 blocks/s: ``message`` (rclpy
    builds the Float64MultiArray) against ``raw`` (the serialized bytes, decoded in place).
    """
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONPATH=str(REPO_ROOT))
    env.pop('ROS_LOCALHOST_ONLY', None)
    rig = subprocess.Popen([sys.executable, '-m', 'bladerotor_ros.nodes.rig', '--ros-args',
                            '-p', 'real_time_factor:=1.0', '-p', 'block_rate:=100.0'],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs: dict[str, list[float]] = {'message': [], 'raw': []}
    try:
        for _ in range(repeats):
            for mode in runs:
                out = subprocess.run([sys.executable, '-c', _TOPICS_CHILD, mode, str(seconds)],
                                     env=env, capture_output=True, text=True, timeout=120)
                runs[mode].append(float(out.stdout.split()[-1]))
    finally:
        rig.send_signal(signal.SIGINT)
        rig.communicate(timeout=30)
    return {mode: _median(values) for mode, values in runs.items()}


def _proc_cpu(pid: int) -> float:
    """Return user+system CPU seconds of a process (all threads) from /proc."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    ticks = os.sysconf('SC_CLK_TCK')
    return (int(fields[11]) + int(fields[12])) / ticks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=20.0, help='sim seconds (20)')
    parser.add_argument('--repeats', type=int, default=5,
                        help='runs per offline figure, the median is printed (5)')
    parser.add_argument('--ros', action='store_true', help='also measure the recorder node')
    parser.add_argument('--live', action='store_true',
                        help="the cost of the recorder node's live BTT and Bode views")
    parser.add_argument('--encoder', action='store_true',
                        help="only compare the hand-built columns with rerun's column API")
    parser.add_argument('--cost', action='store_true',
                        help='only measure the recording against the floor, without the sim')
    parser.add_argument('--memory', type=float, default=0.0, metavar='MINUTES',
                        help='only measure the RSS of a Recorder fed MINUTES of sim time')
    parser.add_argument('--batch-s', type=float, default=0.5,
                        help='Recorder(batch_s=...) of --memory (0.5)')
    parser.add_argument('--series-batch-s', type=float, default=None,
                        help="Recorder(series_batch_s=...) of --memory (the Recorder's "
                        'default)')
    parser.add_argument('--split-s', type=float, default=None,
                        help="Recorder(split_s=...) of --memory: simulated time per part of "
                             "the file (the node's rrd_split_s is 120; default one file)")
    parser.add_argument('--ros-seconds', type=float, default=20.0)
    parser.add_argument('--domain-id', type=int, default=61)
    parser.add_argument('--ros-only', action='store_true',
                        help='only the recorder node at 100 blocks/s, live_views on and off, '
                        '--repeats rounds interleaved, medians')
    parser.add_argument('--against', type=Path, default=None, metavar='TREE',
                        help='with --ros-only: also the recorder node of another checkout '
                        '(e.g. a git worktree of an older commit), interleaved')
    parser.add_argument('--topics', action='store_true',
                        help="only the live views' three topics: rclpy messages against raw "
                        'bytes, decoded, --repeats rounds interleaved, medians')
    args = parser.parse_args()
    if args.topics:
        r = bench_topics(args.ros_seconds, args.domain_id, args.repeats)
        print(f"== the live views' topics at 100 blocks/s, decoded, {args.ros_seconds:g} s a "
              f'run, median of {args.repeats} interleaved (load {os.getloadavg()[0]:.1f}) ==')
        print(f"as rclpy messages {r['message'] * 1e3:.0f} ms CPU per simulated s, as raw "
              f"bytes {r['raw'] * 1e3:.0f} ms (a subscriber to sensors/keyphasor alone "
              'included in both)')
        return
    if args.ros_only:
        trees = [('this tree', REPO_ROOT)] + ([('against', args.against.resolve())]
                                               if args.against else [])
        runs: dict[tuple[str, bool], list[float]] = {}
        with tempfile.TemporaryDirectory() as tmp:
            for i in range(args.repeats):
                for name, tree in trees:
                    for live in (True, False):
                        r = bench_ros(args.ros_seconds, 100.0, args.domain_id, tmp, live, tree)
                        runs.setdefault((name, live), []).append(r['cpu_per_sim_s'])
                        print(f'round {i + 1} {name} live_views {str(live).lower()}: '
                              f'{r["cpu_per_sim_s"] * 1e3:.0f} ms per simulated s '
                              f'(load {os.getloadavg()[0]:.1f}); {r["log"]}', flush=True)
        print(f'== ROS: rig RTF 1 (100 blocks/s) + recorder node, {args.ros_seconds:g} s a run, '
              f'median of {args.repeats} interleaved ==')
        for name, _ in trees:
            on, off = _median(runs[(name, True)]), _median(runs[(name, False)])
            print(f'{name}: live_views true {on * 1e3:.0f} ms CPU per simulated s, false '
                  f'{off * 1e3:.0f} ms: the live views add {100 * (on / off - 1):+.0f} %')
        return
    if args.encoder:
        print(f'== encoder: CPU time per call, median of {args.repeats} x 50 calls ==')
        total = [0.0, 0.0]
        for kind, rate, ours, theirs in bench_encoder(args.repeats):
            total[0] += rate * ours
            total[1] += rate * theirs
            print(f'{kind}: ours {ours * 1e6:.1f} us, rerun API {theirs * 1e6:.1f} us '
                  f'({theirs / ours:.1f}x); at {rate:g} calls per simulated second: '
                  f'{rate * ours * 1e2:.3f} vs {rate * theirs * 1e2:.3f} us per sample at 10 kHz')
        print(f'all kinds: ours {total[0] * 1e2:.3f}, rerun API {total[1] * 1e2:.3f} us per '
              'sample at 10 kHz')
        return
    if args.live:
        with tempfile.TemporaryDirectory() as tmp:
            r = bench_live(args.duration, tmp, args.repeats)
        print(f'== live views, 10 ms blocks of a run-up 2100 -> 2900 rpm, {args.duration:g} s '
              f'of sim time, median of {args.repeats} ==')
        print(f"Recorder, samples only: {r['samples'] * 1e3:.1f} ms CPU per simulated s; with "
              f"the live BTT and Bode views {r['live'] * 1e3:.1f} ms "
              f"({100 * (r['live'] / r['samples'] - 1):+.0f} %; the views "
              f"{(r['live'] - r['samples']) * 1e3:.1f} ms, "
              f"{100 * (r['live'] - r['samples']):.1f} % of one core at RTF 1)")
        return
    if args.cost:
        with tempfile.TemporaryDirectory() as tmp:
            r = bench_cost(args.duration, tmp, args.repeats)
        print(f'== recording alone, 0.05 s blocks, {args.duration:g} s of sim time, median of '
              f'{args.repeats} ==')
        print(f"Recorder (every sample) {r['recorder'] * 1e6:.3f} us CPU per sample; rerun's "
              f"floor {r['floor'] * 1e6:.3f} us; ratio {r['recorder'] / r['floor']:.2f}")
        return
    if args.memory:
        with tempfile.TemporaryDirectory() as tmp:
            rows, chunks = bench_memory(args.memory, tmp, args.series_batch_s, args.batch_s,
                                        args.split_s)
            parts = sorted(Path(tmp).glob('memory*.rrd'))
            megabytes = sum(p.stat().st_size for p in parts) / 1e6
        batch = 'default' if args.series_batch_s is None else f'{args.series_batch_s:g} s'
        split = 'one file' if not args.split_s else f'split_s {args.split_s:g} s'
        print(f'== RSS of a Recorder fed {args.memory:g} simulated minutes at the recorder '
              f"node's rates (batch_s {args.batch_s:g} s, series_batch_s {batch}, {split}) ==")
        print(f'{len(parts)} file(s), {megabytes:.0f} MB')
        for minute, rss in rows:
            print(f'{"after close" if math.isnan(minute) else f"minute {minute:g}"}: '
                  f'RSS {rss:.1f} MB')
        by_minute = {minute: rss for minute, rss in rows if not math.isnan(minute)}
        last = max(by_minute)
        if 2 in by_minute and last > 2:
            minutes = [m for m in by_minute if m >= 2]
            slope = np.polyfit(minutes, [by_minute[m] for m in minutes], 1)[0]
            print(f'minute 2 -> {last:g}: {100 * (by_minute[last] / by_minute[2] - 1):+.1f} %; '
                  f'fitted slope {slope:.2f} MB per simulated minute; {chunks} chunks '
                  f'({chunks / (60 * args.memory):.1f} per simulated second)')
        return
    with tempfile.TemporaryDirectory() as tmp:
        print(f'== offline, fs = 10 kHz, {args.duration:g} s of sim time, median of '
              f'{args.repeats} ==')
        for block_s in (1.0, 0.05):
            r = bench_offline(args.duration, block_s, tmp, args.repeats)
            ws, cs, _ = r['sim']
            n = r['samples']
            print(f'blocks of {block_s:g} s: simulator {ws:.3f} s wall / {cs:.3f} s CPU '
                  f'({ws / n * 1e6:.2f} us/sample)')
            for v in _VARIANTS:
                wl, cl, caller = r[v]
                label = {'raw': 'raw channels, every sample',
                         'raw/10': 'raw channels, min/max envelope of 10 samples',
                         'floor': "rerun's floor (ready columns, no Recorder)"}[v]
                print(f'  + {label}: overhead {100 * (wl - ws) / ws:+.0f} % wall, '
                      f'{100 * (cl - cs) / cs:+.0f} % CPU ({(wl - ws) / n * 1e6:.3f} us/sample '
                      f'wall, {(cl - cs) / n * 1e6:.3f} us CPU; caller thread '
                      f'{caller / n * 1e6:.3f} us/sample); '
                      f'{r["bytes"][v] / (n / 1e4) * 60 / 1e6:.1f} MB per simulated minute')
            ow, oc = r['open_close']
            print(f'  (opening + closing an empty Recorder: {ow * 1e3:.1f} ms wall, '
                  f'{oc * 1e3:.1f} ms CPU, {100 * ow / ws:.0f} % of the simulator\'s wall time '
                  'for this duration; included in the recorder\'s figures above)')
        s = bench_session(args.duration, tmp, max(1, args.repeats // 2))
        (w0, c0), (w1, c1) = s['session, no recording'], s['session + recording']
        print(f'full demo session (sim + order tracking + detector): {w0:.2f} s wall / {c0:.2f} s '
              f'CPU; with the recording {w1:.2f} s / {c1:.2f} s CPU: '
              f'{100 * (w1 - w0) / w0:+.0f} % wall, {100 * (c1 - c0) / c0:+.0f} % CPU')
        print(f'full session .rrd: {s["bytes"] / 1e6:.1f} MB, '
              f'{s["bytes"] / args.duration * 60 / 1e6:.0f} MB per simulated minute')
        if args.ros:
            for rate, live in ((100.0, True), (100.0, False), (20.0, True)):
                r = bench_ros(args.ros_seconds, rate, args.domain_id, tmp, live)
                print(f'== ROS: rig RTF 1 (block_rate {rate:g} Hz) + recorder node '
                      f'(live_views {str(live).lower()}), {r["wall"]:.0f} s ==')
                print(f'recorder CPU {100 * r["cpu_share"]:.1f} % of one core, '
                      f'{r["cpu_per_sim_s"] * 1e3:.0f} ms per simulated s (the rig may fall '
                      f'behind RTF 1 on a loaded machine); {r["bytes"] / 1e6:.1f} MB; '
                      f'{r["log"]}')


if __name__ == '__main__':
    main()
