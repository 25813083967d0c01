# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The recorder node's live BTT and transient views, read back from the .rrd it wrote.

One short live session: rig, monitor and recorder as child processes in their own domain
(localhost discovery), and a probe in the test that receives the same BTT stream and the
monitor's ``monitor/btt_blades``.  The rig holds 2900 rpm, cracks blade 0 at 2.3 s (the
monitor learns each blade's baseline from 40 steady revolutions, done at 2.07 s, and names
it in the windows after the crack), coasts down to 2100 rpm from 5 to 11 s (133 rpm/s,
through the first critical speed, 2399 rpm in ``bladerotor campbell``'s table), and starts
only once the monitor, the recorder and the probe subscribe to its sensor topics, so
recorder and probe see the stream from its first block.  The test waits on the recorder's
own status lines and the probe's messages, never on wall time.  Then:

* each blade's recorded tip deflection per revolution equals the offline analysis of the
  probe's arrivals (``analysis.btt.tip_deflections`` over the whole record, mean over the
  probes: the rows ``simulate --rrd`` records), on the same revolution and speed;
* the monitor's per-blade results are recorded as they were published, and blade 0 is
  flagged;
* the live Bode amplitude, on the ``speed_rpm`` timeline, peaks near the critical speed and
  the phase lag turns by about 180 deg through it (a run-down of that rate, like a run-up,
  shifts the peak by about one percent: test_transient.py).
"""

from __future__ import annotations

import signal
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import pyarrow as pa
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rerun.chunk import RrdReader
from ros_helpers import NodeProcess, ros_context, running, spin_until
from std_msgs.msg import Float64MultiArray

from bladerotor_ros.analysis import btt
from bladerotor_ros.common.child_status import last_status, STATUS_FILE_ENV
from bladerotor_ros.recording.live import BTT_CHUNK_REVOLUTIONS
from bladerotor_ros.wire.btt import msg_to_arrivals, msg_to_config, msg_to_opr
from bladerotor_ros.wire.monitor_outputs import msg_to_btt_blades
from bladerotor_ros.wire.topics import latched_qos, SENSOR_STREAMS

RIG = 'bladerotor_ros.nodes.rig'
MONITOR = 'bladerotor_ros.nodes.monitor'
RECORDER = 'bladerotor_ros.nodes.recorder'
RAMP_S = (5.0, 11.0)
SCENARIO = ('0: speed_rpm=2900, crack_depth_ratio=0; 2.2: crack_depth_ratio=0; '
            f'2.3: crack_depth_ratio=0.3; {RAMP_S[0]}: speed_rpm=2900; '
            f'{RAMP_S[1]}: speed_rpm=2100')
#: The model's first critical speed (rpm; test_transient.py, bladerotor campbell's table).
CRITICAL_RPM = 2399.0
#: Keyphasor blocks (100 per simulated s) the recorder must have received: past the ramp.
BLOCKS = 1180
#: The rig's default sample rate (Hz) and samples per block (sample_rate / block_rate).
FS_HZ, BLOCK = 1e4, 100


def _rrd_rows(path):
    """Return {entity: list of (columns dict)} of every non-static chunk, and statics."""
    rows, statics = {}, {}
    for chunk in RrdReader(path).store().stream():
        batch = chunk.to_record_batch()
        cols = {}
        for name in batch.schema.names:
            column = batch.column(name)
            cols[name] = (column.cast(pa.int64()).to_numpy() if name == 'sim_time'
                          else column.to_pylist())
        (statics if chunk.is_static else rows).setdefault(chunk.entity_path, []).append(cols)
    return rows, statics


def _series(rows, entity, timeline='sim_time'):
    """Return (timeline values, scalars (n, k)) of a scalar entity, sorted by sim_time."""
    t, idx, v = [], [], []
    for cols in rows.get(entity, ()):
        t.append(np.asarray(cols['sim_time']))
        idx.append(np.asarray(cols[timeline]))
        v += cols['Scalars:scalars']
    t = np.concatenate(t)
    order = np.argsort(t, kind='stable')
    return t[order], np.concatenate(idx)[order], np.array(v, dtype=float)[order]


class _Recorded:
    """The keyphasor blocks the recorder reported (its JSON status lines), read at 5 Hz.

    Cheap between reads, so that the probe spinning on it keeps up with the stream.
    """

    def __init__(self, status_path, processes) -> None:
        self.path, self.processes = status_path, processes
        self.blocks, self._next = 0, 0.0

    def __call__(self) -> int:
        now = time.monotonic()
        if now >= self._next:
            self._next = now + 0.2
            for p in self.processes:
                assert p.alive(), p.log()
            status = last_status(self.path, 'recording')
            self.blocks = 0 if status is None else status['blocks']
        return self.blocks


def test_the_recorder_logs_the_btt_stream_and_a_live_bode_of_a_run_up(tmp_path):
    domain = 91
    rrd = tmp_path / 'live.rrd'
    status_path = tmp_path / 'recorder.status.jsonl'
    arrivals, oprs, blades, config = {}, {}, [], []
    with ros_context(domain) as ctx:
        node = rclpy.create_node('live_probe', context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        best_effort = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)

        def on_arrivals(msg):
            index, t, p = msg_to_arrivals(msg)
            arrivals[index] = (np.array(t), np.array(p))

        def on_opr(msg):
            index, t = msg_to_opr(msg)
            oprs[index] = np.array(t)

        blades_sub = node.create_subscription(
            Float64MultiArray, 'monitor/btt_blades',
            lambda m: blades.append(msg_to_btt_blades(m)), 50)
        node.create_subscription(Float64MultiArray, 'sensors/btt_arrivals', on_arrivals,
                                 best_effort)
        node.create_subscription(Float64MultiArray, 'sensors/btt_opr', on_opr, best_effort)
        node.create_subscription(DiagnosticArray, 'sensors/btt_config',
                                 lambda m: config.append(msg_to_config(m)), latched_qos())
        rig = NodeProcess.start(RIG, domain, params={
            'speed_rpm': 2900.0, 'real_time_factor': 0.5, 'scenario': SCENARIO,
            'wait_for_subscribers': 3, 'wait_for_subscribers_timeout': 120.0})
        monitor = NodeProcess.start(MONITOR, domain, params={
            'btt_baseline_revolutions': 40, 'baseline_duration': 3.0})
        recorder = NodeProcess.start(RECORDER, domain, params={'rrd_path': str(rrd)},
                                     env={STATUS_FILE_ENV: str(status_path)})
        with running(rig), running(monitor), running(recorder):
            # the monitor's first (learning) result must not go out before the probe
            # listens: the probe subscribes to the sensor topics (counted by the rig's
            # wait_for_subscribers) only once it has matched the monitor's publisher
            spin_until(executor, lambda: blades_sub.get_publisher_count() >= 1, 120.0,
                       "the monitor's btt_blades publisher matched", monitor)
            for stream in SENSOR_STREAMS:
                node.create_subscription(Float64MultiArray, stream.topic, lambda m: None,
                                         QoSProfile(depth=1,
                                                    reliability=ReliabilityPolicy.BEST_EFFORT))
            # the probe spins while it waits (its queue holds 100 blocks)
            recorded = _Recorded(status_path, (rig, monitor))
            spin_until(executor, lambda: recorded() >= BLOCKS,
                       240.0, f'the recorder to report {BLOCKS} blocks', recorder)
            try:
                spin_until(executor, lambda: any(
                    b['phase'] == 'judging' and b['cracked'].any() for b in blades), 60.0,
                    'a judged BTT window naming a blade', monitor)
            except AssertionError as exc:
                raise AssertionError(f'{exc}\nbtt_blades: ' + '; '.join(
                    f"{b['phase']} t={b['time_s']:.2f} z={np.round(b['static_z'], 1)}"
                    for b in blades)) from None
            rig.stop()
            code, log = recorder.stop(signal.SIGINT)
            assert code == 0 and 'Traceback' not in log, log
            closed = last_status(status_path, 'recording_closed')
            assert closed is not None, log
            # the probe's queue holds what it has not yet taken (up to 100 blocks)
            spin_until(executor, lambda: max(oprs, default=-1) >= closed['btt_last_index']
                       and max(arrivals, default=-1) >= closed['btt_last_index'], 60.0,
                       'the BTT stream up to the last block recorded', monitor)
            executor.shutdown()
            node.destroy_node()
    rows, statics = _rrd_rows(rrd)

    # --- the premise: the probe has every block the recorder analysed (best effort: on a
    # loaded machine either may lose some; the recorder says which ones it lost)
    first, last = closed['btt_first_index'], closed['btt_last_index']
    lost = closed['btt_missing']
    assert len(lost) < 100, lost
    indices = [i for i in range(first, last + 1, BLOCK)
               if not any(lo <= i < hi for lo, hi in lost)]
    assert first == 0 and closed['btt_blocks'] == len(indices), (closed, len(indices))
    missing = [i for i in indices if i not in arrivals or i not in oprs]
    assert not missing, f'premise: the probe lost {len(missing)} blocks the recorder has'

    # --- the tip deflections: the offline analysis of the same arrivals
    values = config[0]
    layout = btt.BttConfig(probe_angles_rad=tuple(values['probe_angles_rad']),
                           tip_radius_m=values['tip_radius_m'],
                           blade_count=values['blade_count'])
    defl = btt.tip_deflections(np.concatenate([arrivals[i][0] for i in indices]),
                               np.concatenate([arrivals[i][1] for i in indices]),
                               np.concatenate([oprs[i] for i in indices]), layout)
    with np.errstate(all='ignore'):
        ref_t = np.round(np.nanmean(defl.time_s, axis=(1, 2)) * 1e9).astype(np.int64)
        ref_um = np.nanmean(defl.deflection_m, axis=2) * 1e6
    ref_rpm = defl.revolution_speed_rad_s() * 30.0 / np.pi
    near_step = np.zeros(ref_t.size, bool)
    # the stream's 2-revolution lead rounds an acceleration step, and a lost block
    steps = list(RAMP_S) + [i / FS_HZ for r in lost for i in r]
    for step in steps:
        near_step |= np.abs(ref_t / 1e9 - step) < 0.2
    stream, chunk, parts = btt.BttStream(layout), [], []
    for i in indices:   # every BTT_CHUNK_REVOLUTIONS OPR pulses, as the recorder pushes
        chunk.append((arrivals[i][0], arrivals[i][1], oprs[i]))
        if sum(c[2].size for c in chunk) >= BTT_CHUNK_REVOLUTIONS:
            part = stream.push(*(np.concatenate(c) for c in zip(*chunk)))
            chunk = []
            if part is not None:
                parts.append(part)
    stream_rev = np.concatenate([p.revolution for p in parts])
    with np.errstate(all='ignore'):
        stream_um = np.concatenate([np.nanmean(p.deflection_m, axis=2) for p in parts]) * 1e6
    worst = 0.0
    for b in range(layout.blade_count):
        entity = f'/monitor/btt/deflection/blade_{b}'
        t, rev, um = _series(rows, entity, 'btt_revolution')
        _, rpm, _ = _series(rows, entity, 'speed_rpm')
        assert t.size > 0.9 * closed['btt_revolutions'] > 300, (b, t.size, closed)
        k = np.searchsorted(defl.revolution, rev)   # counted from the same first OPR
        assert np.array_equal(defl.revolution[k], rev), b
        far = ~near_step[k]
        dt = np.abs(ref_t[k] - t)
        assert np.all(dt[far] <= 1000), (b, t[far][dt[far] > 1000] / 1e9, lost)  # to 1 us
        assert np.all(np.abs(rpm - ref_rpm[k])[far] <= 0.51), b
        diff = np.abs(um[:, 0] - ref_um[k, b])
        # the stream's 2-revolution lead: the shaft-angle spline's end condition, decaying
        # ~3.7x a revolution, leaves up to 0.18 um at the last revolution of each push
        # (measured at the defaults, 3 runs), 0.005 um at its fourth from last
        assert np.all(diff[far] < 0.5), (b, np.max(diff[far]), t[far][diff[far] >= 0.3] / 1e9,
                                         lost)
        assert np.sqrt(np.mean(diff[far] ** 2)) < 0.03, b
        assert np.all(diff < 3.0), (b, np.max(diff))
        worst = max(worst, float(np.max(diff[far])))
        # and bit for bit the stream analysis of the same blocks, pushed as the recorder does
        np.testing.assert_allclose(um[:, 0], stream_um[np.searchsorted(stream_rev, rev), b],
                                   rtol=1e-12, atol=1e-9)
        # every revolution of the offline analysis with this blade, in the recorded range
        # and away from the steps, was recorded
        inside = ((defl.revolution >= rev.min()) & (defl.revolution <= rev.max())
                  & np.isfinite(ref_um[:, b]) & np.isfinite(ref_rpm) & ~near_step)
        assert set(defl.revolution[inside]) <= set(rev), b
    assert closed['btt_revolutions'] > 300 and worst < 0.5

    # --- the monitor's per-blade results, as published, and the flagged blade
    t, _, static = _series(rows, '/monitor/btt/blades/static_deflection')
    recorded = 0
    for b in blades:
        k = int(np.argmin(np.abs(t - b['time_s'] * 1e9))) if t.size else -1
        if k < 0 or abs(t[k] - b['time_s'] * 1e9) > 1000:
            continue
        recorded += 1
        np.testing.assert_allclose(static[k], b['static_deflection'] * 1e6, rtol=1e-12)
    assert recorded == t.size >= max(2, len(blades) - 1), (recorded, t.size, len(blades))
    states = [s[0] for cols in rows['/monitor/btt/flagged']
              for s in cols['StateChange:state']]
    assert states[0] == 'none' and 'blade 0' in states, states
    events = [e[0] for cols in rows['/monitor/btt/events'] for e in cols['TextLog:text']]
    assert any('flagged blade 0' in e for e in events), events
    names = [n[0] for cols in statics['/monitor/btt/deflection/blade_0']
             for n in cols.get('SeriesLines:names', []) if n]
    assert names and '(flagged)' in names[-1], names

    # --- the live Bode on the speed timeline: the peak at the critical speed
    _, speed, amp = _series(rows, '/monitor/bode/amplitude/x', 'speed_rpm')
    _, _, lag = _series(rows, '/monitor/bode/phase_lag/x', 'speed_rpm')
    assert closed['one_x_vectors'] == speed.size > 300
    assert speed.min() < 2150 and speed.max() > 2850
    peak = speed[np.argmax(amp[:, 0])]
    # a sweep lags the steady critical speed (0.73 % at 50 rpm/s offline, test_transient)
    assert abs(peak / CRITICAL_RPM - 1) < 0.03, peak
    assert 50.0 < amp.max() < 500.0
    turn = lag[speed > 2850, 0].mean() - lag[speed < 2150, 0].mean()
    assert abs(turn - 180.0) < 30.0, turn
    assert rows['/monitor/polar/x'] and '/monitor/polar/x' in statics
