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
"""Samples in and out: blocks checked and cut into column runs, batches sent to rerun."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from .batching import column_runs, orbit_strips, SampleBuffer, SampleWindow, sensor_rows
from .columns import Column, f64_lists, strip_lists, TimeNs
from .layout import BUFFER_COLUMNS, ENTITY_PATHS
from .sdk import rr

__all__ = ['array_runs', 'check_block_array', 'block_runs', 'send_orbit', 'send_sensor_rows']

#: (first buffer column, width, samples (n, width)) of a group of neighbouring channels.
Run = tuple[int, int, np.ndarray]


def block_runs(channels: Mapping[str, np.ndarray]) -> tuple[int, list[Run]]:
    """Return (samples n, runs) of a mapping of channel -> samples (n,); others ignored."""
    names = [name for name in channels if name in BUFFER_COLUMNS]
    if not names:
        return 0, []
    n = len(channels[names[0]])
    runs = []
    for name in names:
        values = np.asarray(channels[name], dtype=np.float64)
        if values.shape != (n,):
            raise ValueError(f'channel {name!r} has shape {values.shape}, expected ({n},)')
        runs.append((BUFFER_COLUMNS[name], 1, values[:, None]))
    return n, runs


def check_block_array(data: np.ndarray, channel_names: Sequence[str]) -> np.ndarray:
    """Return ``data`` as float64, or raise ValueError unless it is (n, len(channel_names))."""
    data = np.asarray(data, dtype=np.float64)
    if data.ndim != 2 or data.shape[1] != len(channel_names):
        raise ValueError(f'data.shape={data.shape} must be (n, {len(channel_names)}) for '
                         f'channel_names={tuple(channel_names)}')
    return data


def array_runs(data: np.ndarray, channel_names: Sequence[str]) -> tuple[int, list[Run]]:
    """Return (samples n, runs) of a checked (n, c) block: neighbours are one slice."""
    return data.shape[0], [(column, width, data[:, a:a + width])
                           for a, width, column in column_runs(tuple(channel_names))]


def send_sensor_rows(rec: Any, buf: SampleBuffer, window: SampleWindow,
                     group: int) -> tuple[int, int]:
    """Send the batch's rows of ``rig/sensors``; return (samples covered, rows sent)."""
    values, rows, samples = sensor_rows(window, group)
    if not len(rows):
        return 0, 0
    rec.send_columns(ENTITY_PATHS['sensors'],
                     indexes=[TimeNs(buf.ns(window.index * buf.length + rows))],
                     columns=[Column(rr.Scalars.descriptor_scalars(), f64_lists(values))])
    return samples, len(rows)


def send_orbit(rec: Any, buf: SampleBuffer, window: SampleWindow, max_points: int) -> None:
    """Send the batch's orbit strips (um; y negated) to ``rig/orbit``."""
    strips = orbit_strips(window, buf.segment, max_points)
    if strips is None:
        return
    points, lengths, ends = strips
    # micrometres; y negated because 2D views draw +y downward: the orbit keeps its
    # handedness (forward whirl turns counter-clockwise on screen)
    shown = np.empty(points.shape, dtype=np.float32)
    shown[:, 0] = points[:, 0] * 1e6
    shown[:, 1] = points[:, 1] * -1e6
    rec.send_columns(ENTITY_PATHS['orbit'],
                     indexes=[TimeNs(buf.ns(window.index * buf.length + ends))],
                     columns=[Column(rr.LineStrips2D.descriptor_strips(),
                                     strip_lists(shown, lengths, 1, rows=len(ends)))])
