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
"""The slow batch of the low-rate series (``Recorder(series_batch_s=...)``), read back.

Every chunk written to an open .rrd costs memory until the file is closed (rerun's footer
index, doc/recording.md "Memory over a long session"), so spectrum frames and ground truth
go out as one chunk per entity every ``series_batch_s`` of simulated time.  The chunks are
counted as written (``RrdReader(path).stream()``), the values read back.
"""

from __future__ import annotations

import collections

import numpy as np
import pytest
from rerun.chunk import RrdReader

from bladerotor_ros.config import RigConfig
from bladerotor_ros.recording import ENTITY_PATHS, Recorder

AMPLITUDE = f"/{ENTITY_PATHS['spectrum']}/x/amplitude"
SPEED = f"/{ENTITY_PATHS['truth']}/speed_rpm"
ORDERS = np.arange(1, 401) * 0.1  # 0.1 .. 40: the bins from order 0.5 on are recorded


def _session(path, series_batch_s: float) -> np.ndarray:
    """12.5 s: truth at 10 Hz (speed 3000 + step), a spectrum of x at 2 Hz; its amplitudes."""
    amplitudes = np.random.default_rng(3).random((25, len(ORDERS))) * 1e-6
    with Recorder(rrd_path=path, series_batch_s=series_batch_s) as rec:
        rec.log_setup(RigConfig())
        for step in range(125):
            t = 0.1 * step
            rec.log_truth(t, speed_rpm=3000.0 + step, crack_depth_ratio=0.0)
            if step % 5 == 0:
                assert rec.log_spectrum(t, 'x', ORDERS, amplitudes[step // 5])
    return amplitudes


def _chunks(path) -> dict[str, list]:
    """Return entity path -> its temporal chunks as written, in file order."""
    out: dict[str, list] = collections.defaultdict(list)
    for chunk in RrdReader(path).stream():
        if not chunk.is_static:
            out[chunk.entity_path].append(chunk)
    return out


def _rows(chunks: list, column: str) -> list[tuple[int, object]]:
    """Return (sim_time ns, value) of every row of ``column``, sorted by time."""
    rows = []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if column in batch.schema.names:
            times = batch.column('sim_time').cast('int64').to_pylist()
            rows += zip(times, batch.column(column).to_pylist())
    return sorted(rows, key=lambda row: row[0])


def test_series_go_out_as_one_chunk_per_entity_every_series_batch_s(tmp_path):
    path = tmp_path / 'slow.rrd'
    amplitudes = _session(path, series_batch_s=5.0)
    chunks = _chunks(path)
    # by hand: the clock starts with the truth at t = 0; the truth at t = 5.0 sends rows
    # 0 .. 5.0 and the frames 0.5 .. 4.5 (the frame at 0 goes at once, with its order
    # axis), the truth at 10.0 sends the next 5 s, close() the rest
    assert len(chunks[SPEED]) == 3
    assert len(chunks[AMPLITUDE]) == 1 + 3
    speed = _rows(chunks[SPEED], 'Scalars:scalars')
    assert [ns for ns, _ in speed] == [step * 100_000_000 for step in range(125)]
    np.testing.assert_array_equal([v[0] for _, v in speed], 3000.0 + np.arange(125))
    bars = _rows(chunks[AMPLITUDE], 'BarChart:values')
    assert [ns for ns, _ in bars] == [frame * 500_000_000 for frame in range(25)]
    kept = ORDERS >= 0.5
    for frame, (_ns, tensor) in enumerate(bars):  # um, as float32
        np.testing.assert_array_equal(
            tensor[0]['buffer'], (amplitudes[frame][kept] * 1e6).astype(np.float32))


def test_series_batch_s_zero_sends_every_frame_at_once(tmp_path):
    path = tmp_path / 'each.rrd'
    _session(path, series_batch_s=0.0)
    chunks = _chunks(path)
    assert len(chunks[AMPLITUDE]) == 25
    assert len(chunks[SPEED]) == 125
    assert len(_rows(chunks[AMPLITUDE], 'BarChart:values')) == 25


@pytest.mark.parametrize('value', [-1.0, float('nan'), float('inf')])
def test_a_bad_series_batch_s_is_refused_with_its_name(tmp_path, value):
    with pytest.raises(ValueError, match='series_batch_s'):
        Recorder(rrd_path=tmp_path / 'x.rrd', series_batch_s=value)
    assert not (tmp_path / 'x.rrd').exists()
