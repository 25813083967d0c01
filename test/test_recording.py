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
import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from bladerotor_ros import demo, recording
from bladerotor_ros.config import RigConfig
from bladerotor_ros.recording import ENTITY_PATHS, Recorder, RecordingError
from bladerotor_ros.simulation import CHANNELS, RigSimulator, simulate

rerun = pytest.importorskip('rerun')  # rerun-sdk is in setup.py's `record` extra
from rerun.chunk import RrdReader  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parents[1]
SENSORS = [f"/{ENTITY_PATHS['sensors']}/{c}" for c in
           ('x', 'y', 'torsion_angle', 'torsion_rate', 'speed')]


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
    cfg = RigConfig({'noise_std': 1e-6, 'eccentricity': 1e-5, 'crack_depth_ratio': 0.3})
    sim = RigSimulator(cfg)
    path = tmp_path / 'blocks.rrd'
    n_blocks, block = 23, 437  # an odd block length: times must stay sample-exact
    with Recorder(rrd_path=path) as rec:
        rec.log_setup(cfg)
        for _ in range(n_blocks):
            b = sim.step(block)
            channels = {name: b.data[:, j] for j, name in enumerate(CHANNELS)}
            rec.log_sensor_block(b.t0, b.sample_rate, channels, start_index=b.start_index)
            rec.log_rotor_snapshot(b.t0, sim.snapshot(), crack_depth_ratio=0.3)
            rec.log_truth(b.t0, **{k: sim.truth()[k] for k in ('speed_rpm', 'crack_depth_ratio',
                                                              'crack_blades')})
    rows = temporal_rows(path)
    for entity in SENSORS:
        assert rows[entity] == n_blocks * block, entity
    assert rows['/rig/orbit'] == n_blocks
    assert rows['/rotor/blades'] > 0 and rows['/rotor'] == rows['/rotor/blades']
    assert rows['/rig/truth/crack'] == 1  # one state change: crack from the start
    assert {'/rotor/disk', '/stator/vanes', '/session/config'} <= static_paths(path)
    # sample k is at exactly k / fs (integer nanoseconds, 10 kHz -> 100 us)
    ns = times_ns(path, SENSORS[0])
    np.testing.assert_array_equal(ns, np.arange(n_blocks * block, dtype=np.int64) * 100_000)
    values = np.array(column_values(path, SENSORS[0], 'Scalars:scalars'), dtype=float).ravel()
    assert values.size == n_blocks * block and np.all(np.isfinite(values))


def test_offline_demo_records_the_alarm_with_its_explanation(tmp_path):
    path = tmp_path / 'demo.rrd'
    lines: list[str] = []
    cfg = demo.demo_config(crack_at_s=6.0)
    report = demo.run_offline(cfg, 8.0, rrd_path=str(path), crack_at_s=6.0, echo=lines.append)
    assert report.first_alarm_s is not None, lines
    assert 0.0 < report.latency_s < 2.0
    rows = temporal_rows(path)
    for entity in SENSORS:
        assert rows[entity] == 80000, entity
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
    assert classes['BarChart'] == len(recording.SPECTRUM_CHANNELS)
    assert classes['3D'] == 1 + len(recording.SPECTRUM_CHANNELS)  # rotor + waterfalls
    assert classes['2D'] == 1 and classes['TextLog'] == 1 and classes['StateTimeline'] == 1
    origins = {name: origin for _, name, origin in views}
    assert origins['Order spectrum x'].lstrip('/') == 'monitor/spectrum/x'
    assert origins['Shaft orbit (um, y up)'].lstrip('/') == 'rig/orbit'


def test_simulate_hook_writes_truth_from_the_scenario(tmp_path):
    cfg = RigConfig({'scenario': '1: crack_depth_ratio=0; 1.01: crack_depth_ratio=0.3',
                     'noise_std': 1e-6})
    result = simulate(cfg, 2.0, settle_s=0.5)
    path = tmp_path / 'sim.rrd'
    assert demo.log_simulation_file(str(path), result, cfg)
    rows = temporal_rows(path)
    for entity in SENSORS:
        assert rows[entity] == len(result['t']) == 20000
    truth = [s[0] for s in column_values(path, '/rig/truth/crack', 'StateChange:state')]
    assert truth == ['no crack', 'crack']
    assert rows['/monitor/spectrum/x/amplitude'] > 0
    assert rows['/rotor'] > 0


def test_unwritable_path_is_a_clear_error_and_the_hook_goes_on(tmp_path):
    missing = tmp_path / 'no' / 'such' / 'dir' / 'x.rrd'
    with pytest.raises(RecordingError, match='rrd=.*x.rrd.*does not exist'):
        Recorder(rrd_path=missing)
    warnings: list[str] = []
    cfg = RigConfig()
    result = simulate(cfg, 0.2)
    assert demo.log_simulation_file(str(missing), result, cfg, warn=warnings.append) is False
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
from bladerotor_ros.config import RigConfig
from bladerotor_ros.recording import Recorder
from bladerotor_ros.simulation import CHANNELS, RigSimulator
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


@pytest.mark.skipif(os.geteuid() != 0, reason='mounting a small tmpfs needs root')
def test_disk_filling_up_mid_run_warns_and_the_run_goes_on(tmp_path):
    mount = tmp_path / 'small'
    mount.mkdir()
    done = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=256k', 'tmpfs', str(mount)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f'cannot mount a tmpfs here: {done.stderr.strip()}')
    try:  # in a child with a timeout: a hang in the sink must not hang the suite
        env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
        run = subprocess.run([sys.executable, '-c', _FILL_DISK, str(mount / 'full.rrd')],
                             capture_output=True, text=True, timeout=60, env=env)
    finally:
        subprocess.run(['umount', '-l', str(mount)], check=False)
    assert run.returncode == 0, run.stderr
    assert 'active False samples 40000' in run.stdout
    assert 'warnings 1 recording stopped' in run.stdout and 'goes on' in run.stdout


def test_everything_runs_without_rerun(tmp_path):
    code = (
        'import sys; sys.modules["rerun"] = None; sys.modules["rerun.blueprint"] = None\n'
        'from bladerotor_ros import recording, demo\n'
        'from bladerotor_ros.config import RigConfig\n'
        'from bladerotor_ros.simulation import simulate\n'
        'assert not recording.rerun_available()\n'
        'try:\n'
        '    recording.Recorder(rrd_path="x.rrd")\n'
        'except recording.RecordingUnavailable as exc:\n'
        '    print("unavailable:", exc)\n'
        'cfg = RigConfig()\n'
        'print("hook:", demo.log_simulation_file("x.rrd", simulate(cfg, 0.1), cfg))\n'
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
])
def test_bad_recorder_options_name_the_parameter(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        Recorder(rrd_path=tmp_path / 'x.rrd', **kwargs)


def test_no_sink_is_refused():
    with pytest.raises(RecordingError, match='no recording sink'):
        Recorder()
