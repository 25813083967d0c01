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
"""Rerun recordings read back from the .rrd: entity paths, row counts, events, blueprint.

No ROS here (see test_demo.py for the recorder node and the ROS demo).  Files are read
with ``rerun.chunk.RrdReader(path).store()``, which needs the footer written on close.
"""

from __future__ import annotations

import collections
import math
import os
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np
import pytest

# rerun-sdk is in setup.py's `record` extra, which CI installs: a missing rerun must fail here,
# not turn these tests into silent skips
import rerun
from rerun.chunk import RrdReader

from bladerotor_ros import recording
from bladerotor_ros.apps import demo
from bladerotor_ros.model.config import RigConfig
from bladerotor_ros.model.simulation import CHANNELS, RigSimulator, simulate
from bladerotor_ros.recording import ENTITY_PATHS, Recorder, RecordingError, session

REPO_ROOT = Path(__file__).resolve().parents[1]
SENSORS = f"/{ENTITY_PATHS['sensors']}"  # one row per sample, the raw channels as series
#: Columns of SensorBlock.data (simulation.CHANNELS) in the order of a rig/sensors row.
RAW = [CHANNELS.index(name) for name, _unit in recording.RAW_CHANNELS]


def temporal_rows(path: str | os.PathLike) -> collections.Counter:
    """Return entity path -> number of non-static rows in the recording store."""
    rows: collections.Counter = collections.Counter()
    for chunk in RrdReader(path).store().stream():
        if not chunk.is_static:
            rows[chunk.entity_path] += chunk.num_rows
    return rows


def static_paths(path: str | os.PathLike) -> set[str]:
    """Return the entity paths that have static data."""
    return {c.entity_path for c in RrdReader(path).store().stream() if c.is_static}


def column_values(path: str | os.PathLike, entity: str, column: str) -> list:
    """Return every row of ``column`` of ``entity`` (time-ordered within each chunk)."""
    out = []
    for chunk in RrdReader(path).store().stream():
        if chunk.entity_path == entity:
            batch = chunk.to_record_batch()
            if column in batch.schema.names:
                out.extend(batch.column(column).to_pylist())
    return out


def times_ns(path: str | os.PathLike, entity: str) -> np.ndarray:
    """Return the sorted ``sim_time`` values of ``entity`` in integer nanoseconds."""
    import pyarrow as pa
    out = []
    for chunk in RrdReader(path).store().stream():
        if chunk.entity_path == entity and not chunk.is_static:
            out.append(np.asarray(chunk.to_record_batch().column('sim_time')
                                  .cast(pa.int64()).to_numpy()))
    return np.sort(np.concatenate(out))


def timed_values(path: str | os.PathLike, entity: str, column: str) -> list:
    """Return every non-static row of ``column`` of ``entity``, sorted by sim_time."""
    import pyarrow as pa
    rows = []
    for chunk in RrdReader(path).store().stream():
        if chunk.entity_path == entity and not chunk.is_static:
            batch = chunk.to_record_batch()
            if column in batch.schema.names:
                rows += zip(batch.column('sim_time').cast(pa.int64()).to_pylist(),
                            batch.column(column).to_pylist())
    return [value for _t, value in sorted(rows, key=lambda r: r[0])]


def sensor_table(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Return (sim_time ns, values (rows, 5)) of rig/sensors, sorted by time."""
    import pyarrow as pa
    times, values = [], []
    for chunk in RrdReader(path).store().stream():
        if chunk.entity_path == SENSORS and not chunk.is_static:
            batch = chunk.to_record_batch()
            times.append(batch.column('sim_time').cast(pa.int64()).to_numpy())
            values.append(np.array(batch.column('Scalars:scalars').to_pylist(), dtype=float))
    times, values = np.concatenate(times), np.concatenate(values)
    order = np.argsort(times, kind='stable')
    return times[order], values[order]


def blade_tip_heights(path: str | os.PathLike) -> np.ndarray:
    """Return the out-of-plane coordinate (z) of every blade tip of rotor/blades."""
    tips = []
    for row in column_values(path, '/rotor/blades', 'LineStrips3D:strips'):
        tips.extend(strip[-1][2] for strip in row or [])
    return np.asarray(tips, dtype=float)


def blueprint_views(path: str | os.PathLike) -> list[tuple[str, str, str]]:
    """Return (class, display name, origin) of every view in the recording's blueprint."""
    reader = RrdReader(path)
    stores = reader.blueprints()
    assert stores, 'the recording holds no blueprint'
    views = []
    for chunk in reader.store(store=stores[0]).stream():
        batch = chunk.to_record_batch()
        if 'ViewBlueprint:class_identifier' in batch.schema.names:
            for cls, name, origin in zip(batch.column('ViewBlueprint:class_identifier')
                                         .to_pylist(),
                                         batch.column('ViewBlueprint:display_name').to_pylist(),
                                         batch.column('ViewBlueprint:space_origin').to_pylist()):
                views.append((_first(cls), _first(name), _first(origin)))
    return views


def _first(value):
    return value[0] if isinstance(value, list) else value


@pytest.fixture(autouse=True)
def strict_rerun():
    """Make a rerun conversion error fail the test instead of printing a warning."""
    rerun.set_strict_mode(True)
    yield
    rerun.set_strict_mode(False)


def test_sensor_rows_match_the_samples_simulated(tmp_path):
    cfg = RigConfig({'probe_noise_m': 1e-6, 'eccentricity': 1e-5, 'crack_depth_ratio': 0.3})
    sim = RigSimulator(cfg)
    path = tmp_path / 'blocks.rrd'
    n_blocks, block = 23, 437  # an odd block length: times must stay sample-exact
    data = []
    with Recorder(rrd_path=path) as rec:
        rec.log_setup(cfg)
        for k in range(n_blocks):
            b = sim.step(block)
            data.append(b.data)
            if k % 2:  # both entry points: a mapping of channels and a (n, c) array
                channels = {name: b.data[:, j] for j, name in enumerate(CHANNELS)}
                rec.log_sensor_block(b.t0, b.sample_rate, channels, start_index=b.start_index)
            else:
                rec.log_sensor_array(b.t0, b.sample_rate, b.data, CHANNELS,
                                     start_index=b.start_index)
            rec.log_rotor_snapshot(b.t0, sim.snapshot(), crack_depth_ratio=0.3)
            truth = sim.truth()
            rec.log_truth(b.t0, speed_rpm=truth.speed_rpm,
                          crack_depth_ratio=truth.crack_depth_ratio,
                          crack_blades=list(truth.crack_blades))
        assert rec.samples_logged < n_blocks * block  # the last batch is still buffered
    assert rec.samples_logged == n_blocks * block  # close() sent it
    rows = temporal_rows(path)
    assert rows[SENSORS] == n_blocks * block
    assert not any(p.startswith(SENSORS + '/') for p in rows)  # one entity, not one per channel
    # one orbit strip per 50 ms (500 samples at 10 kHz), the last one partial
    assert rows['/rig/orbit'] == math.ceil(n_blocks * block / 500)
    assert rows['/rotor/blades'] == rows['/rotor'] == n_blocks  # one snapshot per block
    assert np.any(np.abs(blade_tip_heights(path)) > 0)  # the blades are deflected
    assert rows['/rig/truth/speed_rpm'] == rows['/rig/truth/crack_depth_ratio'] == n_blocks
    assert rows['/rig/truth/crack'] == 1  # one state change: crack from the start
    assert {'/rotor/disk', '/stator/vanes', '/session/config', SENSORS,
            '/rig/orbit'} <= static_paths(path)
    # sample k is at exactly k / fs (integer nanoseconds, 10 kHz -> 100 us), and a row holds
    # x, y, torsion_angle, torsion_rate, speed of that sample, bit for bit
    ns, values = sensor_table(path)
    np.testing.assert_array_equal(ns, np.arange(n_blocks * block, dtype=np.int64) * 100_000)
    np.testing.assert_array_equal(values, np.concatenate(data)[:, RAW])
    names = column_values(path, SENSORS, 'SeriesLines:names')[0]
    assert [n.split()[0] for n in names] == [c for c, _u in recording.RAW_CHANNELS]


def test_channels_in_separate_calls_make_one_row_per_sample(tmp_path):
    """The recorder node's pattern: one call per topic, blocks lost, a stream late."""
    sim = RigSimulator(RigConfig({'probe_noise_m': 1e-6}))
    path = tmp_path / 'streams.rrd'
    streams = {'lateral': ('x', 'y'), 'torsion': ('torsion_angle', 'torsion_rate'),
               'keyphasor': ('shaft_angle', 'speed')}
    block, n_blocks = 100, 120  # 12000 samples = 2.4 batches of 0.5 s
    lost = {('torsion', 7), ('lateral', 30)}
    data = []
    late = []
    with Recorder(rrd_path=path, rotor_from_samples=True) as rec:
        rec.log_setup(RigConfig())
        for k in range(n_blocks):
            b = sim.step(block)
            data.append(b.data)
            for stream, names in streams.items():
                part = b.data[:, [CHANNELS.index(n) for n in names]]
                if (stream, k) in lost:
                    continue
                if stream == 'keyphasor' and k == 49:  # arrives after the next block
                    late.append((b.t0, b.sample_rate, part, names, b.start_index))
                    continue
                rec.log_sensor_array(b.t0, b.sample_rate, part, names,
                                     start_index=b.start_index)
            if k == 50:
                t0, fs, part, names, start = late.pop()
                rec.log_sensor_array(t0, fs, part, names, start_index=start)
    data = np.concatenate(data)[:, RAW]
    ns, values = sensor_table(path)
    np.testing.assert_array_equal(ns, np.arange(n_blocks * block, dtype=np.int64) * 100_000)
    expected = data.copy()
    expected[700:800, 2:4] = np.nan  # torsion block 7 lost
    expected[3000:3100, 0:2] = np.nan  # lateral block 30 lost
    np.testing.assert_array_equal(values, expected)
    assert rec.samples_logged == n_blocks * block
    rows = temporal_rows(path)
    assert rows[SENSORS] == n_blocks * block
    # 3D pose from the samples: 30 Hz in sim time, on the sample grid (every 333 samples)
    assert rows['/rotor'] == len(range(0, n_blocks * block, 333))
    assert rows['/rotor/blades'] == 1  # undeflected blades, drawn once


def _decimated_table(path, blocks, decimation, cut):
    """Record ``blocks`` (SensorBlocks) cut into pieces of ``cut`` samples; return the table."""
    with Recorder(rrd_path=path, raw_decimation=decimation) as rec:
        rec.log_setup(RigConfig())
        for b in blocks:
            for a in range(0, len(b.data), cut):
                rec.log_sensor_array(b.t0, b.sample_rate, b.data[a:a + cut], CHANNELS,
                                     start_index=b.start_index + a)
    return rec, sensor_table(path)


def test_decimated_recording_is_the_min_max_envelope_of_every_sample(tmp_path):
    sim = RigSimulator(RigConfig({'probe_noise_m': 1e-6, 'crack_depth_ratio': 0.3}))
    blocks = [sim.step(437) for _ in range(23)]  # 10051 samples: the last group is 1 sample
    samples = np.concatenate([b.data for b in blocks])[:, RAW]
    k = 10
    rec, (ns, values) = _decimated_table(tmp_path / 'env.rrd', blocks, k, cut=437)
    groups = -(-len(samples) // k)
    assert rec.samples_logged == len(samples) and rec.sensor_rows_logged == 2 * groups
    # expected from the samples themselves: per group of k on the sample grid, the minimum
    # at its first sample and the maximum at its middle one
    padded = np.full((groups * k, samples.shape[1]), np.nan)
    padded[:len(samples)] = samples
    grouped = padded.reshape(groups, k, -1)
    expected = np.stack([np.nanmin(grouped, axis=1), np.nanmax(grouped, axis=1)], axis=1)
    np.testing.assert_array_equal(values, expected.reshape(-1, samples.shape[1]))
    start = np.arange(groups, dtype=np.int64) * k
    np.testing.assert_array_equal(
        ns, (np.stack([start, start + k // 2], axis=1).reshape(-1)) * 100_000)
    assert np.all(values[1::2] >= values[0::2])
    # the envelope does not depend on how the caller cut its blocks
    _rec, (ns2, values2) = _decimated_table(tmp_path / 'cut.rrd', blocks, k, cut=61)
    np.testing.assert_array_equal(ns2, ns)
    np.testing.assert_array_equal(values2, values)
    # the legend says what the rows are; the orbit still has every sample's strip
    names = column_values(tmp_path / 'env.rrd', SENSORS, 'SeriesLines:names')[0]
    assert all(name.endswith('min/max of 10 samples)') for name in names)
    assert temporal_rows(tmp_path / 'env.rrd')['/rig/orbit'] == math.ceil(len(samples) / 500)


def test_raw_decimation_option_reaches_the_recording(tmp_path):
    path = tmp_path / 'sim.rrd'
    done = subprocess.run(
        [sys.executable, '-m', 'bladerotor_ros.apps.cli', 'simulate', '--duration', '1',
         '--settle', '0', '--out', str(tmp_path / 'sim.npz'), '--rrd-path', str(path),
         '--raw-decimation', '4', '--quiet'], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert temporal_rows(path)[SENSORS] == 2 * 10_000 // 4
    refused = subprocess.run(
        [sys.executable, '-m', 'bladerotor_ros.apps.cli', 'simulate', '--duration', '1',
         '--out', str(tmp_path / 'x.npz'), '--rrd', str(tmp_path / 'x.rrd'),
         '--raw-decimation', '0'], capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2
    assert ('--raw-decimation: raw_decimation=0 is out of range: allowed 1 <= raw_decimation '
            '<= 1000') in refused.stderr


def test_a_reset_of_the_rig_starts_a_new_sample_grid(tmp_path):
    """After ``~/reset`` the sample index starts at 0 again: every sample is still a row."""
    path = tmp_path / 'reset.rrd'
    sim = RigSimulator(RigConfig())
    with Recorder(rrd_path=path) as rec:
        for n_blocks in (70, 30):  # 7000 samples, reset, 3000 samples
            sim.reset()
            for _ in range(n_blocks):
                b = sim.step(100)
                rec.log_sensor_array(b.t0, b.sample_rate, b.data, CHANNELS,
                                     start_index=b.start_index)
    ns, values = sensor_table(path)
    assert len(ns) == 10000 and np.all(np.isfinite(values))
    expected = np.sort(np.concatenate([np.arange(7000), np.arange(3000)])) * 100_000
    np.testing.assert_array_equal(ns, expected)


def test_arrow_columns_have_reruns_types(tmp_path):
    """The columns built from numpy buffers must have the types rerun's builders give."""
    path = tmp_path / 'types.rrd'
    sim = RigSimulator(RigConfig())
    with Recorder(rrd_path=path, rotor_from_samples=True) as rec:
        rec.log_setup(RigConfig())
        b = sim.step(6000)
        rec.log_sensor_array(b.t0, b.sample_rate, b.data, CHANNELS, start_index=0)
        rec.log_truth(0.1, speed_rpm=2900.0, crack_depth_ratio=0.0)
        rec.log_rotor_snapshot(0.2, sim.snapshot())
        orders = np.arange(1, 401) * 0.1
        frames = np.random.default_rng(1).random((3, 400)) * 1e-6
        for k, amplitude in enumerate(frames):  # the first by rerun, the others by us
            assert rec.log_spectrum(0.5 * k, 'x', orders, amplitude)
    expected = {
        '/rig/sensors': rerun.Scalars.columns(scalars=np.zeros((2, 5))),
        '/rig/orbit': rerun.LineStrips2D.columns(strips=[[[0, 0], [1, 1]]]),
        '/rotor': rerun.Transform3D.columns(translation=np.zeros((1, 3)),
                                            quaternion=np.zeros((1, 4))),
        '/rotor/blades': rerun.LineStrips3D.columns(
            strips=[[[0, 0, 0], [1, 1, 1]]], colors=[[1, 2, 3, 4]], radii=[0.1],
            labels=['a'], show_labels=[True]),
        '/rig/truth/speed_rpm': rerun.Scalars.columns(scalars=np.zeros(2)),
        '/monitor/spectrum/x/amplitude': rerun.BarChart.columns(values=np.zeros((1, 3))),
        '/monitor/waterfall/x': rerun.LineStrips3D.columns(strips=[[[0, 0, 0], [1, 1, 1]]]),
    }
    stored: dict[tuple[str, str], set] = collections.defaultdict(set)
    for chunk in RrdReader(path).store().stream():
        if not chunk.is_static:
            for field in chunk.to_record_batch().schema:
                stored[chunk.entity_path, field.name].add(field.type)
    for entity, columns in expected.items():
        for column in columns:
            name = str(column.component_descriptor())
            assert stored[entity, name] == {column.as_arrow_array().type}, (entity, name)
    # the spectrum frames hold the amplitudes (um, float32), whoever built the column
    bars = timed_values(path, '/monitor/spectrum/x/amplitude', 'BarChart:values')
    assert len(bars) == 3
    keep = orders >= 0.5  # no DC bins
    for bar, amplitude in zip(bars, frames):
        assert bar[0]['shape'] == [keep.sum()]
        np.testing.assert_array_equal(bar[0]['buffer'],
                                      (amplitude[keep] * 1e6).astype(np.float32))


def test_offline_demo_records_the_alarm_with_its_explanation(tmp_path):
    path = tmp_path / 'demo.rrd'
    lines: list[str] = []
    cfg = demo.demo_config(crack_at_s=6.0)
    report = demo.run_offline(cfg, 8.0, rrd_path=str(path), crack_at_s=6.0, echo=lines.append)
    assert report.first_alarm_s is not None, lines
    assert 0.0 < report.latency_s < 2.0
    rows = temporal_rows(path)
    assert rows[SENSORS] == 80000
    assert rows['/rotor/blades'] > 0 and np.any(np.abs(blade_tip_heights(path)) > 0)
    texts = [t[0] if isinstance(t, list) else t
             for t in column_values(path, '/monitor/events', 'TextLog:text')]
    alarms = [t for t in texts if '[ALARM]' in t]
    assert len(alarms) == 1, texts
    assert 'crack suspected' in alarms[0] and 'torsion' in alarms[0]
    levels = column_values(path, '/monitor/events', 'TextLog:level')
    assert ['ERROR'] in levels or 'ERROR' in levels
    states = [s[0] for s in column_values(path, '/monitor/state', 'StateChange:state')]
    assert states[0] == 'learning' and states[-1] == 'alarm'
    truth = [s[0] for s in column_values(path, '/rig/truth/crack', 'StateChange:state')]
    assert truth == ['no crack', 'crack']
    for ch in recording.SPECTRUM_CHANNELS:
        assert rows[f'/monitor/spectrum/{ch}/amplitude'] > 0
        assert rows[f'/monitor/spectrum/{ch}/crack_orders'] == \
            rows[f'/monitor/spectrum/{ch}/amplitude']
        assert rows[f'/monitor/waterfall/{ch}'] == rows[f'/monitor/spectrum/{ch}/amplitude']
    # spectra are rate-limited to spectrum_rate_hz = 2 frames a simulated second
    assert rows['/monitor/spectrum/x/amplitude'] <= 2 * 8 + 1
    assert any(p.startswith('/monitor/indicators/') for p in rows)


def test_blueprint_lays_out_the_views(tmp_path):
    path = tmp_path / 'bp.rrd'
    with Recorder(rrd_path=path) as rec:
        rec.log_setup(RigConfig())
    views = blueprint_views(path)
    classes = collections.Counter(cls for cls, _, _ in views)
    assert classes['TimeSeries'] >= 5
    assert classes['BarChart'] == len(recording.SPECTRUM_CHANNELS) + 1   # + BTT static z
    assert classes['3D'] == 1 + len(recording.SPECTRUM_CHANNELS)  # rotor + waterfalls
    assert classes['2D'] == 2 and classes['TextLog'] == 2 and classes['StateTimeline'] == 1
    origins = {name: origin for _, name, origin in views}
    assert origins['Order spectrum x'].lstrip('/') == 'monitor/spectrum/x'
    assert origins['Shaft orbit (um, y up)'].lstrip('/') == 'rig/orbit'
    assert origins['Polar 1x (um, lag clockwise from the top)'].lstrip('/') == 'monitor/polar'
    assert origins['Lateral x, y (m)'].lstrip('/') == 'rig/sensors'
    assert origins['BTT static deflection change per blade (|z|)'].lstrip('/') == \
        'monitor/btt/static_z'
    assert origins['BTT resonances and crack decision'].lstrip('/') == 'monitor/btt/events'
    # each sensor view draws its channels of rig/sensors only (visible_series overrides)
    reader = RrdReader(path)
    overrides = []
    for chunk in reader.store(store=reader.blueprints()[0]).stream():
        batch = chunk.to_record_batch()
        if 'SeriesLines:visible_series' in batch.schema.names:
            overrides += batch.column('SeriesLines:visible_series').to_pylist()
    assert sorted(overrides) == sorted([[True, True, False, False, False],
                                        [False, False, True, False, False],
                                        [False, False, False, True, False],
                                        [False, False, False, False, True]])


def test_a_long_alarm_text_gets_a_row_per_further_clause(tmp_path):
    """The event log cuts a row at its width: each clause of a long alarm is a row too."""
    lateral = 'lateral 6x (N_s-1) risen 12 dB over baseline: ' + 'a' * 90
    torsion = 'torsion 7x (N_s) risen 11 dB over baseline: ' + 'b' * 90
    path = tmp_path / 'long.rrd'
    with Recorder(rrd_path=path) as rec:
        rec.log_setup(RigConfig())
        rec.log_alarm(4.0, 'warning', 'indicator active', 'torsion 7x up 8 dB')
        rec.log_alarm(9.5, 'alarm', 'CRACK SUSPECTED', f'{lateral}; {torsion}; crack suspected')
    texts = [t[0] for t in column_values(path, '/monitor/events', 'TextLog:text')]
    levels = [lv[0] for lv in column_values(path, '/monitor/events', 'TextLog:level')]
    full = f't=9.500 s  [ALARM] CRACK SUSPECTED: {lateral}; {torsion}; crack suspected'
    assert texts == ['t=4.000 s  [WARNING] indicator active: torsion 7x up 8 dB', full,
                     f't=9.500 s    \u21b3 {torsion}']  # (the headline's repeat dropped)
    assert levels == ['WARN', 'ERROR', 'ERROR']


def test_crack_indicators_go_to_two_views_whose_legends_fit(tmp_path):
    """The paper's rotor has ten indicators: torsion ones in one view, lateral in another."""
    names = ['torsion_angle_7x', 'torsion_angle_14x', 'torsion_rate_7x', 'torsion_rate_14x',
             'x_6x', 'x_8x', 'x_13x', 'y_6x', 'y_8x', 'y_13x']
    path = tmp_path / 'ind.rrd'
    with Recorder(rrd_path=path) as rec:
        rec.log_setup(RigConfig())
        for k in range(3):
            rec.log_detector(0.5 * k, 'healthy', {n: float(k) for n in names})
        rec.log_indicator_columns(np.array([2.0, 2.5]), {'x_6x': np.array([1.0, 2.0])})
    paths = {p for p in temporal_rows(path) if p.startswith('/monitor/indicators/')}
    assert paths == {f'/monitor/indicators/torsion/{n}' for n in names[:4]} | \
        {f'/monitor/indicators/lateral/{n}' for n in names[4:]}
    origins = {name: origin.lstrip('/') for _, name, origin in blueprint_views(path)}
    views = {name: origin for name, origin in origins.items() if 'indicators' in origin}
    assert views == {'Crack indicators, torsion (dB over baseline)': 'monitor/indicators/torsion',
                     'Crack indicators, lateral (dB over baseline)': 'monitor/indicators/lateral'}
    # a legend of at most six entries (the old single view listed ten and rerun clipped two)
    for origin in views.values():
        assert 0 < sum(p.lstrip('/').startswith(origin + '/') for p in paths) <= 6


def test_simulate_hook_writes_truth_from_the_scenario(tmp_path):
    cfg = RigConfig({'scenario': '1: crack_depth_ratio=0; 1.01: crack_depth_ratio=0.3',
                     'probe_noise_m': 1e-6})
    result = simulate(cfg, 2.0, settle_s=0.5)
    path = tmp_path / 'sim.rrd'
    assert session.log_simulation_file(str(path), result, cfg)
    rows = temporal_rows(path)
    assert rows[SENSORS] == len(result['t']) == 20000
    truth = [s[0] for s in column_values(path, '/rig/truth/crack', 'StateChange:state')]
    assert truth == ['no crack', 'crack']
    assert rows['/monitor/spectrum/x/amplitude'] > 0
    assert rows['/rotor'] > 0
    # the blades are drawn at t = 0 and redrawn (red) as the truth's crack grows to 0.3
    labels = timed_values(path, '/rotor/blades', 'LineStrips3D:labels')
    assert len(labels) >= 2 and labels[0][0] == 'blade 0'
    assert labels[-1][0] == 'blade 0: crack a/h=0.30'


def test_unwritable_path_is_a_clear_error_and_the_hook_goes_on(tmp_path):
    missing = tmp_path / 'no' / 'such' / 'dir' / 'x.rrd'
    with pytest.raises(RecordingError, match='rrd=.*x.rrd.*does not exist'):
        Recorder(rrd_path=missing)
    warnings: list[str] = []
    cfg = RigConfig()
    result = simulate(cfg, 0.2)
    assert session.log_simulation_file(str(missing), result, cfg,
                                       warn=warnings.append) is False
    assert len(warnings) == 1 and 'x.rrd' in warnings[0]


def test_full_disk_at_open_is_a_clear_error():
    with pytest.raises(RecordingError, match='/dev/full'):
        Recorder(rrd_path='/dev/full')


def test_sink_failure_mid_run_warns_once_and_stops_logging(tmp_path):
    warnings: list[str] = []
    rec = Recorder(rrd_path=tmp_path / 'x.rrd', warn=warnings.append, flush_interval_s=0.0)

    def broken_flush(timeout_sec: float = 0.0) -> None:
        raise RuntimeError('File-writer thread shut down prematurely')
    rec.rec.flush = broken_flush
    sim = RigSimulator(RigConfig())
    for _ in range(5):  # the simulation keeps going; the recorder becomes a no-op
        b = sim.step(100)
        rec.log_sensor_block(b.t0, b.sample_rate, {'x': b.x, 'y': b.y})
    assert not rec.active
    assert len(warnings) == 1 and 'File-writer' in warnings[0] and 'goes on' in warnings[0]
    rec.close()


_FILL_DISK = """
import sys
from bladerotor_ros.model.config import RigConfig
from bladerotor_ros.recording import Recorder
from bladerotor_ros.model.simulation import CHANNELS, RigSimulator
warnings = []
rec = Recorder(rrd_path=sys.argv[1], warn=warnings.append, flush_interval_s=0.0)
sim = RigSimulator(RigConfig())
for _ in range(40):  # ~ 40 * 1000 * 5 values * 20 B = 4 MB >> 256 kB
    b = sim.step(1000)
    rec.log_sensor_block(b.t0, b.sample_rate, {n: b.data[:, j] for j, n in enumerate(CHANNELS)})
rec.close()
print('active', rec.active, 'samples', sim.sample_index)
print('warnings', len(warnings), warnings[0] if warnings else '')
"""


def test_disk_filling_up_mid_run_warns_and_the_run_goes_on(tmp_path):
    """A 256 kB tmpfs fills up under the recorder: one warning, the run goes on.

    The tmpfs is mounted in a user and mount namespace of its own (``unshare -rm``), so the
    test needs no root: it runs for every user of a kernel that allows unprivileged user
    namespaces, and the mount vanishes with the child.  It is skipped, naming the cause, only
    where the kernel refuses such a namespace or ``unshare`` is missing.
    """
    mount = tmp_path / 'small'
    mount.mkdir()
    probe = subprocess.run(['unshare', '-rm', 'mount', '-t', 'tmpfs', '-o', 'size=256k', 'tmpfs',
                            str(mount)], capture_output=True, text=True) if shutil.which(
        'unshare') else None
    if probe is None or probe.returncode != 0:
        pytest.skip('cannot mount a tmpfs in a user namespace here: '
                    + (probe.stderr.strip() if probe else 'unshare (util-linux) is missing'))
    # in a child with a timeout: a hang in the sink must not hang the suite
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    run = subprocess.run(['unshare', '-rm', 'sh', '-c',
                          'mount -t tmpfs -o size=256k tmpfs "$1" && shift && exec "$@"', 'sh',
                          str(mount), sys.executable, '-c', _FILL_DISK, str(mount / 'full.rrd')],
                         capture_output=True, text=True, timeout=60, env=env)
    assert run.returncode == 0, run.stderr
    assert 'active False samples 40000' in run.stdout
    assert 'warnings 1 recording stopped' in run.stdout and 'goes on' in run.stdout


def test_everything_runs_without_rerun(tmp_path):
    code = (
        'import sys; sys.modules["rerun"] = None; sys.modules["rerun.blueprint"] = None\n'
        'from bladerotor_ros import recording\n'
        'from bladerotor_ros.apps import demo\n'
        'from bladerotor_ros.recording import session\n'
        'from bladerotor_ros.model.config import RigConfig\n'
        'from bladerotor_ros.model.simulation import simulate\n'
        'assert not recording.rerun_available()\n'
        'try:\n'
        '    recording.Recorder(rrd_path="x.rrd")\n'
        'except recording.RecordingUnavailable as exc:\n'
        '    print("unavailable:", exc)\n'
        'cfg = RigConfig()\n'
        'print("hook:", session.log_simulation_file("x.rrd", simulate(cfg, 0.1), cfg))\n'
        'r = demo.run_offline(demo.demo_config(), 0.5, rrd_path="x.rrd", echo=None)\n'
        'print("offline:", r.rrd_path)\n')
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    done = subprocess.run([sys.executable, '-c', code], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert 'unavailable: recording needs rerun-sdk 0.41' in done.stdout
    assert 'hook: False' in done.stdout and 'offline: None' in done.stdout
    assert 'rerun-sdk' in done.stderr  # the warning says what to install
    assert not (tmp_path / 'x.rrd').exists()


@pytest.mark.parametrize('kwargs, match', [
    ({'rotor_rate_hz': 0.0}, 'rotor_rate_hz'),
    ({'spectrum_rate_hz': -1.0}, 'spectrum_rate_hz'),
    ({'max_order': 0.0}, 'max_order'),
    ({'orbit_points': 1}, 'orbit_points'),
    ({'orbit_period_s': 0.0}, 'orbit_period_s'),
    ({'batch_s': 0.01}, 'batch_s'),
    ({'raw_decimation': 0}, r'raw_decimation=0 must be an integer in \[1, 1000\]'),
    ({'raw_decimation': 2.5}, 'raw_decimation=2.5'),
])
def test_bad_recorder_options_name_the_parameter(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        Recorder(rrd_path=tmp_path / 'x.rrd', **kwargs)


def test_no_sink_is_refused():
    with pytest.raises(RecordingError, match='no recording sink'):
        Recorder()


def _api_column(columns, descriptor: str):
    """Return the Arrow array of the column ``descriptor`` of rerun's ``columns(...)``."""
    return next(c.as_arrow_array() for c in columns if str(c.component_descriptor()) == descriptor)


def test_encoder_columns_equal_reruns_own():
    """Each hand-built column (recording/columns.py) equals rerun's API output, type and values."""
    from bladerotor_ros.recording import columns as enc
    rng = np.random.default_rng(7)

    def same(ours, theirs):
        assert ours.type == theirs.type
        assert ours.to_pylist() == theirs.to_pylist()

    ns = np.arange(5, dtype=np.int64) * 100_000 + 3
    same(enc.TimeNs(ns).as_arrow_array(), rerun.TimeColumn(
        recording.TIMELINE, duration=ns.astype('timedelta64[ns]')).as_arrow_array())
    values = rng.standard_normal((5, 5))
    same(enc.f64_lists(values),
         _api_column(rerun.Scalars.columns(scalars=values), 'Scalars:scalars'))
    strips = rng.standard_normal((3, 4, 2)).astype(np.float32)  # 3 rows of one 4-point strip
    same(enc.strip_lists(strips.reshape(-1, 2), 4, 1, rows=3),
         _api_column(rerun.LineStrips2D.columns(strips=list(strips)), 'LineStrips2D:strips'))
    ragged = [strips[0, :3], strips[1], strips[2, :2]]
    same(enc.strip_lists(np.concatenate(ragged), np.array([3, 4, 2]), 1, rows=3),
         _api_column(rerun.LineStrips2D.columns(strips=ragged), 'LineStrips2D:strips'))
    quaternion = rng.standard_normal((4, 4)).astype(np.float32)
    translation = rng.standard_normal((4, 3)).astype(np.float32)
    api = rerun.Transform3D.columns(translation=translation, quaternion=quaternion)
    same(enc.vector_lists(quaternion), _api_column(api, 'Transform3D:quaternion'))
    same(enc.vector_lists(translation), _api_column(api, 'Transform3D:translation'))
    bars = rng.random(11).astype(np.float32)
    ours = enc.tensor_f32_lists(bars)  # one row holding rr.BarChart(bars)'s 1-D tensor
    assert ours.type == _api_column(rerun.BarChart.columns(values=np.zeros((1, 3))),
                                    'BarChart:values').type
    theirs = next(b for b in rerun.BarChart(bars).as_component_batches()
                  if str(b.component_descriptor()) == 'BarChart:values').as_arrow_array()
    assert ours.values.to_pylist() == theirs.to_pylist()
    blades = rng.standard_normal((2, 3, 7, 3)).astype(np.float32)  # 2 rows of 3 blades
    api = rerun.LineStrips3D.columns(
        strips=list(blades.reshape(-1, 7, 3)), colors=[[1, 2, 3, 4]] * 6,
        radii=np.full(6, 0.004, np.float32), labels=[f'blade {i}' for i in range(6)]
    ).partition([3, 3])
    same(enc.strip_lists(blades.reshape(-1, 3), 7, 3, rows=2),
         _api_column(api, 'LineStrips3D:strips'))
    import pyarrow as pa
    same(enc.lists(pa.array(np.full(6, enc.rgba_u32((1, 2, 3, 4)), np.uint32)), 2, 3),
         _api_column(api, 'LineStrips3D:colors'))
    same(enc.lists(pa.array(np.full(6, 0.004, np.float32)), 2, 3),
         _api_column(api, 'LineStrips3D:radii'))
    same(enc.lists(pa.array([f'blade {i}' for i in range(6)], pa.string()), 2, 3),
         _api_column(api, 'LineStrips3D:labels'))


def test_the_recording_opens_on_the_first_alarm(tmp_path):
    """The first alarm re-sends the default blueprint: paused, a time selection around it."""
    path = tmp_path / 'alarm.rrd'
    with Recorder(rrd_path=path) as rec:
        rec.log_setup(RigConfig())
        rec.log_alarm(4.0, 'warning', 'crack indicator active')
        rec.log_alarm(5.0, 'alarm', 'crack suspected', 'torsion 7x up 20 dB')
        rec.log_alarm(6.0, 'ok', 'back to normal')
        rec.log_alarm(7.0, 'alarm', 'crack suspected again')
    assert rec.first_alarm_s == 5.0
    reader = RrdReader(path)
    panels = []
    for store in reader.blueprints():
        fields = {}
        for chunk in reader.store(store=store).stream():
            if chunk.entity_path == '/time_panel':
                batch = chunk.to_record_batch()
                fields.update({n: batch.column(n).to_pylist()[0] for n in batch.schema.names
                               if n.startswith('TimePanelBlueprint:')})
        panels.append(fields)
    assert len(panels) == 2  # the layout at the start, and once more at the first alarm only
    opened, on_alarm = sorted(panels, key=len)
    assert 'TimePanelBlueprint:time_selection' not in opened
    # 3 s before the alarm to 2 s after it (integer ns), paused (PlayState 1)
    assert on_alarm['TimePanelBlueprint:time_selection'] == [
        {'min': 2_000_000_000, 'max': 7_000_000_000}]
    assert on_alarm['TimePanelBlueprint:play_state'] == [1]
    assert str(rerun.blueprint.components.PlayState.Paused.value) == '1' or \
        int(rerun.blueprint.components.PlayState.Paused.value) == 1
    # the event text is one line: the headline and its explanation
    texts = [t[0] for t in column_values(path, '/monitor/events', 'TextLog:text')]
    assert 't=5.000 s  [ALARM] crack suspected: torsion 7x up 20 dB' in texts


def test_the_batching_engine_cuts_the_absolute_sample_grid_without_rerun():
    """Pure numpy: blocks of any cut give the same batches, each sample in exactly one row."""
    code = (
        'import sys; sys.modules["rerun"] = None; sys.modules["pyarrow"] = None\n'
        'import numpy as np\n'
        'from bladerotor_ros.recording import batching\n'
        'rng = np.random.default_rng(3)\n'
        'data = rng.standard_normal((2600, 2))\n'
        'out = {}\n'
        'for cut in (37, 500, 2600):\n'
        '    buf = batching.SampleBuffer(batch_s=0.1, orbit_period_s=0.05, group=1)\n'
        '    buf.restart(10_000.0, 0)\n'
        '    windows = []\n'
        '    for a in range(0, 2600, cut):\n'
        '        part = data[a:a + cut]\n'
        '        windows += buf.add(a, len(part), [(0, 2, part)])\n'
        '    windows += buf.drain()\n'
        '    rows = [(w.index, batching.sensor_rows(w, 1)) for w in windows]\n'
        '    out[cut] = [(i, r[1].tolist(), r[2]) for i, r in rows]\n'
        '    values = np.concatenate([r[0][:, :2] for _i, r in rows])\n'
        '    assert np.array_equal(values, data), cut\n'
        '    assert np.isnan(np.concatenate([r[0][:, 2:] for _i, r in rows])).all()\n'
        'assert out[37] == out[500] == out[2600]\n'
        'print([(i, len(r), n) for i, r, n in out[37]])\n'
        'print(batching.envelope(np.array([[1.0], [5.0], [np.nan], [2.0]]), 2))\n')
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    done = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    # 0.1 s at 10 kHz: batches of 1000 samples on the grid 0, 1000, 2000 (the last partial)
    assert lines[0] == '[(0, 1000, 1000), (1, 1000, 1000), (2, 600, 600)]'
    # min at each group's first row, max at its middle row; NaN ignored
    assert 'array([[1.],\n       [5.],\n       [2.],\n       [2.]]), array([0, 1, 2, 3]))' \
        in done.stdout


_WRITE_THEN_WAIT = """
import sys, time
from bladerotor_ros.model.config import RigConfig
from bladerotor_ros.recording import Recorder
from bladerotor_ros.model.simulation import CHANNELS, RigSimulator
sim = RigSimulator(RigConfig())
rec = Recorder(rrd_path=sys.argv[1])
rec.log_setup(RigConfig())
for _ in range(int(sys.argv[2])):
    b = sim.step(500)
    rec.log_sensor_array(b.t0, b.sample_rate, b.data, CHANNELS, start_index=b.start_index)
if sys.argv[3] == 'wait':
    rec.rec.flush(timeout_sec=60.0)  # every full batch is on disk
    print('flushed', rec.samples_logged, flush=True)
    time.sleep(600)
print('exit without close', rec.samples_logged, flush=True)
"""


def test_a_recording_left_open_is_closed_at_exit(tmp_path):
    """No close(): the exit hook sends the last batch and writes the footer."""
    path = tmp_path / 'open.rrd'
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    done = subprocess.run([sys.executable, '-c', _WRITE_THEN_WAIT, str(path), '31', 'exit'],
                          env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert 'exit without close 15000' in done.stdout  # 3 batches sent, 500 samples buffered
    assert temporal_rows(path)[SENSORS] == 31 * 500  # store() reads it: the footer is there


def test_a_killed_recording_is_recovered_up_to_the_last_batch_written(tmp_path):
    path = tmp_path / 'killed.rrd'
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    child = subprocess.Popen([sys.executable, '-c', _WRITE_THEN_WAIT, str(path), '25', 'wait'],
                             env=env, stdout=subprocess.PIPE, text=True)
    try:
        line = child.stdout.readline()  # evidence: the child flushed its full batches
    finally:
        child.kill()
        child.wait(timeout=30)
    assert line.startswith('flushed '), line
    written = int(line.split()[1])
    assert written == 10000  # 12500 samples: two batches of 5000, the rest still buffered
    with pytest.raises(Exception, match='(?i)footer|manifest'):
        RrdReader(path).store()
    out = recording.recover_rrd(path)
    assert out == str(tmp_path / 'killed.recovered.rrd')
    ns, values = sensor_table(out)
    np.testing.assert_array_equal(ns, np.arange(written, dtype=np.int64) * 100_000)
    assert '/session/config' in static_paths(out)
    # a file cut in the middle of a message: every whole message is kept
    cut = tmp_path / 'cut.rrd'
    cut.write_bytes(path.read_bytes()[:path.stat().st_size * 2 // 3])
    rows = temporal_rows(recording.recover_rrd(cut, tmp_path / 'cut_fixed.rrd'))
    assert 0 < rows[SENSORS] <= written and rows[SENSORS] % 5000 == 0
    with pytest.raises(RecordingError, match='no such file'):
        recording.recover_rrd(tmp_path / 'missing.rrd')


def test_live_views_join_blocks_in_either_order_and_report_the_lost_ones(tmp_path):
    """recording.live.LiveViews without ROS: partners in either order, a lost block, a reset."""
    from bladerotor_ros.recording.live import LiveViews

    cfg = RigConfig({'blade_count': 5})
    sim = RigSimulator(cfg)
    fs = cfg.sample_rate
    blocks = [sim.step(100) for _ in range(300)]            # 3 s in the rig's 10 ms blocks
    path = tmp_path / 'live.rrd'
    rec = Recorder(rrd_path=path, series_batch_s=1.0)
    live = LiveViews(rec)
    live.btt_config({'probe_angles_rad': cfg.btt_probe_angles_rad, 'blade_count': 5,
                     'tip_radius_m': cfg.disk_outer_radius + cfg.blade_length})
    for k, b in enumerate(blocks):
        if k == 120:
            continue                                          # lost: neither topic came
        calls = [lambda: live.btt_arrivals(b.start_index, b.btt.arrival_times_s,
                                           b.btt.arrival_probes),
                 lambda: live.btt_opr(b.start_index, b.btt.opr_times_s),
                 lambda: live.lateral(b.start_index, fs, b.data[:, :2]),
                 lambda: live.pulses(b.start_index, b.keyphasor_times_s)]
        for call in (calls if k % 2 else calls[::-1]):         # partners in either order
            call()
    counts = live.counts()
    assert counts['btt_blocks'] == 299 and counts['btt_first_index'] == 0
    assert counts['btt_missing'] == [[12000, 12100]] and live.btt_lost_blocks == 1
    assert counts['btt_unmatched'] == counts['one_x_unmatched'] == 0
    # 145 revolutions: the last are not yet complete; the 1x buffer restarts at the gap
    assert counts['btt_revolutions'] > 100 and counts['one_x_vectors'] > 60
    # a reset of the rig (the stream goes back to index 0) starts the analysis again
    assert not live.btt_config({'probe_angles_rad': cfg.btt_probe_angles_rad,
                                'blade_count': 5,
                                'tip_radius_m': cfg.disk_outer_radius + cfg.blade_length})
    again = RigSimulator(cfg).step(100)
    live.btt_opr(again.start_index, again.btt.opr_times_s)
    live.btt_arrivals(again.start_index, again.btt.arrival_times_s, again.btt.arrival_probes)
    assert live.counts()['btt_first_index'] == 0 and live.counts()['btt_missing'] == []
    rec.close()
    rows = temporal_rows(path)
    # every revolution a row, but those without an arrival of the blade (the lost block)
    for b in range(5):
        assert counts['btt_revolutions'] - 2 <= rows[f'/monitor/btt/deflection/blade_{b}'] \
            <= counts['btt_revolutions'], b
    assert rows['/monitor/bode/amplitude/x'] == counts['one_x_vectors']
    assert rows['/monitor/polar/x'] >= 1
