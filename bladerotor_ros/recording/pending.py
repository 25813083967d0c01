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
"""The slow batch: low-rate series sent every ``series_batch_s`` of simulated time.

Why: every chunk an open rerun ``FileSink`` writes adds a row to the footer's manifest
(rerun-sdk 0.41, ``RrdManifestBuilder``), which the sink keeps in memory until the file
is closed.  The row holds a cell for every component and timeline the recording has ever
had, so with this recording's ~40 components a chunk costs ~2.5 kB of resident memory for
the rest of the session, whatever its size (doc/recording.md, "Memory over a long
session").  Sending each low-rate entity (spectrum bars and waterfall lines, ground truth,
detector indicators) once every few seconds as one chunk of many rows, instead of a chunk
per frame or per 0.5 s batch, divides the session's chunk count and so that growth.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .columns import Column, TimeNs
from .sdk import pa
from .series import ScalarRows

__all__ = ['SeriesBatch']


class SeriesBatch:
    """Rows of low-rate entities, buffered and sent as one chunk per entity.

    Holds the spectrum frames (:meth:`add`), the ground truth (:attr:`truth`) and the
    detector's indicators (:attr:`indicators`).

    Parameters
    ----------
    period_s : float
        Simulated time between two sends (s): rows go out once sim time is this much
        later than the oldest row buffered (or earlier than it by as much: a reset).
        0 sends every row at once.
    max_rows : int
        Rows of truth (values of indicators) buffered before they go out by themselves.
    """

    def __init__(self, period_s: float, max_rows: int = 4096) -> None:
        if not (math.isfinite(period_s) and period_s >= 0):
            raise ValueError(f'series_batch_s={period_s!r} must be >= 0 (s)')
        self.period_s = float(period_s)
        self.truth = ScalarRows(max_rows)
        self.indicators = ScalarRows(max_rows, count_values=True)
        self._rows: dict[str, tuple[list[Any], list[int], list[list[Any]]]] = {}
        self._oldest_s: float | None = None

    def mark(self, time_s: float) -> None:
        """Note that a row at ``time_s`` (s) was buffered (starts the period)."""
        if self._oldest_s is None:
            self._oldest_s = float(time_s)

    def add(self, path: str, time_s: float, columns: list[Column]) -> None:
        """Buffer one row of ``path`` at ``time_s`` (s): ``columns`` of one row each.

        Every row of one entity must carry the same components in the same order.
        """
        entry = self._rows.get(path)
        if entry is None:
            entry = self._rows[path] = ([c.component_descriptor() for c in columns], [],
                                        [[] for _ in columns])
        entry[1].append(round(float(time_s) * 1e9))
        for arrays, column in zip(entry[2], columns):
            arrays.append(column.as_arrow_array())
        self.mark(time_s)

    def send_if_due(self, rec: Any, time_s: float) -> None:
        """Send the rows if sim time ``time_s`` (s) ends the period or a buffer is full."""
        oldest = self._oldest_s
        if oldest is None:
            return
        if (time_s - oldest >= self.period_s or time_s < oldest - self.period_s
                or self.truth.pending >= self.truth.limit
                or self.indicators.pending >= self.indicators.limit):
            self.send(rec)

    def send(self, rec: Any) -> None:
        """Send every buffered row: one ``send_columns`` per entity; the buffers empty."""
        self.truth.send(rec)
        self.indicators.send(rec)
        rows, self._rows, self._oldest_s = self._rows, {}, None
        for path, (descriptors, ns, arrays) in rows.items():
            rec.send_columns(path, indexes=[TimeNs(np.array(ns, dtype=np.int64))], columns=[
                Column(descriptor, parts[0] if len(parts) == 1 else pa.concat_arrays(parts))
                for descriptor, parts in zip(descriptors, arrays)])
