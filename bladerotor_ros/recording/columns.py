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
"""The encoder: ready Arrow columns for ``send_columns`` from numpy buffers.

Why hand-built: rerun's own column API (``rr.TimeColumn`` and ``rr.Scalars.columns``,
``rr.LineStrips2D.columns``, ``rr.Transform3D.columns``, ``rr.BarChart.columns``, ...) gives
the same columns, but its conversions cost 7-10 times as much per call as building the
Arrow arrays over the numpy buffers here (``python benchmarks/bench_recording.py
--encoder`` prints both for every column kind the recorder sends, at the rates of a
session).  Summed over a session that is more than the recording's whole cost on the
caller's side, so the columns sent per batch or per frame are built here; rerun's API is
used where a column goes out once per session (``Recorder.log_truth_columns``,
``Recorder.log_indicator_columns``).  The layouts are those of rerun-sdk 0.41;
test/test_recording.py (``test_encoder_columns_equal_reruns_own``) checks types and values
against rerun's builders, so a new rerun release that changes a layout fails there.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from .layout import TIMELINE
from .sdk import pa, rr

__all__ = ['Column', 'TimeNs', 'f64_lists', 'lists', 'rgba_u32', 'strip_lists',
           'tensor_f32_lists', 'vector_lists']


class TimeNs:
    """``sim_time`` index column from integer nanoseconds (the ``TimeColumnLike`` protocol)."""

    __slots__ = ('_array',)

    def __init__(self, ns: np.ndarray) -> None:
        ns = np.ascontiguousarray(ns, dtype=np.int64)
        self._array = pa.Array.from_buffers(pa.duration('ns'), len(ns), [None, pa.py_buffer(ns)])

    def timeline_name(self) -> str:
        """Return the timeline's name."""
        return TIMELINE

    def as_arrow_array(self) -> Any:
        """Return the times as an Arrow ``duration[ns]`` array."""
        return self._array


class Column:
    """A ready Arrow component column (the ``ComponentColumn`` protocol of ``send_columns``)."""

    __slots__ = ('_descriptor', '_array')

    def __init__(self, descriptor: Any, array: Any) -> None:
        self._descriptor = descriptor
        self._array = array

    def component_descriptor(self) -> Any:
        """Return the component's descriptor (e.g. ``Scalars:scalars``)."""
        return self._descriptor

    def as_arrow_array(self) -> Any:
        """Return the column's Arrow array, one list per row."""
        return self._array


_OFFSETS_CACHE: dict[tuple[int, int], Any] = {}


def _offsets(rows: int, width: int) -> Any:
    """Return list offsets 0, width, 2 * width, ... (int32, ``rows + 1`` of them)."""
    key = (rows, width)
    cached = _OFFSETS_CACHE.get(key)
    if cached is None:
        if len(_OFFSETS_CACHE) > 64:
            _OFFSETS_CACHE.clear()
        cached = _OFFSETS_CACHE[key] = pa.array(
            np.arange(0, rows * width + 1, width, dtype=np.int32))
    return cached


def lists(flat: Any, rows: int, width: int, item_nullable: bool = True) -> Any:
    """Return a list array of ``rows`` lists of ``width`` items of ``flat``."""
    return pa.ListArray.from_arrays(_offsets(rows, width), flat, type=pa.list_(
        pa.field('item', flat.type, nullable=item_nullable)))


def f64_lists(values: np.ndarray) -> Any:
    """``list<double>``, one list per row of a float64 (n, k) array (no copy if C-contiguous).

    The ``Scalars:scalars`` column: ``rr.Scalars.columns(scalars=values)``.
    """
    values = np.ascontiguousarray(values, dtype=np.float64)
    rows, width = values.shape
    flat = pa.Array.from_buffers(pa.float64(), rows * width, [None, pa.py_buffer(values)])
    return lists(flat, rows, width)


def _fixed_f32(points: np.ndarray) -> Any:
    """``fixed_size_list<float not null>[k]`` of a float32 (m, k) array."""
    points = np.ascontiguousarray(points, dtype=np.float32)
    m, k = points.shape
    flat = pa.Array.from_buffers(pa.float32(), m * k, [None, pa.py_buffer(points)])
    return pa.FixedSizeListArray.from_arrays(
        flat, type=pa.list_(pa.field('item', pa.float32(), nullable=False), k))


def vector_lists(vectors: np.ndarray) -> Any:
    """One vector per row (``Transform3D`` translation, quaternion)."""
    return lists(_fixed_f32(vectors), len(vectors), 1)


def strip_lists(points: np.ndarray, strip_length: int | np.ndarray,
                strips_per_row: int | np.ndarray, rows: int | None = None) -> Any:
    """LineStrips ``strips``: per row a list of strips, a strip a list of points.

    ``strip_length`` and ``strips_per_row`` are ints (all alike, ``rows`` rows) or arrays.
    """
    vectors = _fixed_f32(points)
    if isinstance(strip_length, (int, np.integer)):
        count = len(vectors) // int(strip_length)
        inner = _offsets(count, int(strip_length))
    else:
        count = len(strip_length)
        inner = np.zeros(count + 1, dtype=np.int32)
        np.cumsum(strip_length, out=inner[1:])
        inner = pa.array(inner)
    if isinstance(strips_per_row, (int, np.integer)):
        outer = _offsets(int(rows), int(strips_per_row))
    else:
        outer = np.zeros(len(strips_per_row) + 1, dtype=np.int32)
        np.cumsum(strips_per_row, out=outer[1:])
        outer = pa.array(outer)
    strips = pa.ListArray.from_arrays(inner, vectors, type=pa.list_(
        pa.field('item', vectors.type, nullable=False)))
    return pa.ListArray.from_arrays(outer, strips, type=pa.list_(
        pa.field('item', strips.type)))


_TENSOR_TYPE: list[Any] = []


def tensor_f32_lists(values: np.ndarray) -> Any:
    """``BarChart:values`` of one row: a 1-D float32 TensorData.

    Its type is taken from rerun's own builder once.
    """
    if not _TENSOR_TYPE:
        batch = next(b for b in rr.BarChart.from_fields(values=np.zeros(1, np.float32))
                     .as_component_batches()
                     if str(b.component_descriptor()) == 'BarChart:values')
        tensor = batch.as_arrow_array().type
        union = tensor.field('buffer').type
        slot = [f.name for f in union].index('F32')
        empty = [pa.array([], type=f.type) for f in union]  # immutable: shared by all rows
        _TENSOR_TYPE.extend([tensor, union, slot, empty, pa.nulls(1, tensor.field('names').type),
                             pa.py_buffer(np.array([union.type_codes[slot]], np.int8)),
                             pa.py_buffer(np.zeros(1, np.int32))])
    tensor, union, slot, empty, names, type_id, offset = _TENSOR_TYPE
    values = np.ascontiguousarray(values, dtype=np.float32).reshape(-1)
    n = len(values)
    flat = pa.Array.from_buffers(pa.float32(), n, [None, pa.py_buffer(values)])
    children = list(empty)
    children[slot] = pa.ListArray.from_arrays(_offsets(1, n), flat, type=union[slot].type)
    buffer = pa.Array.from_buffers(union, 1, [None, type_id, offset], children=children)
    shape = pa.ListArray.from_arrays(_offsets(1, 1), pa.array([n], pa.uint64()),
                                     type=tensor.field('shape').type)
    return lists(pa.StructArray.from_arrays([shape, names, buffer], fields=list(tensor)), 1, 1)


def rgba_u32(color: Sequence[int]) -> int:
    """Return an RGBA colour (0-255 each) packed as rerun's ``Color`` (0xRRGGBBAA)."""
    r, g, b, a = (int(c) & 0xFF for c in color)
    return (r << 24) | (g << 16) | (b << 8) | a
