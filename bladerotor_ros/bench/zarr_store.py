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
"""A streaming writer of zarr v2 stores of 1-D float64 arrays along one dimension.

Why not ``zarr.Array.__setitem__``: zarr-python 3 hands every write to its event-loop
thread and runs the codec pipeline there, ~1.3 ms of CPU per call whatever the size, and
creating the arrays and consolidating the metadata costs ~30 ms per store.  A dataset
scenario writes 7 arrays x (duration / chunk) chunks, so that overhead was ~30 % of the
stepper's time (benchmarks/bench_dataset.py); encoding the same chunks with numcodecs'
Blosc (the codec zarr itself calls) and writing them as the zarr v2 spec lays them out
costs a quarter of it.  The output is a plain zarr v2 store with consolidated metadata,
identical in layout and metadata to what ``zarr.open_group(..., zarr_format=2)`` writes
(test/test_dataset_store.py compares the two and reads ours back with zarr and xarray).

Layout (zarr v2 spec): ``.zgroup``, ``.zattrs``, ``.zmetadata`` (consolidated) at the
root; per array ``NAME/.zarray``, ``NAME/.zattrs`` and one file per chunk, ``NAME/K``
(chunk index ``K``; the last chunk is padded to the full chunk length, as zarr does).

Besides the arrays along the time axis, a writer can hold *appended* 1-D arrays of any
length known only at the end (events: blade tip timing arrivals), of any fixed dtype, in
sub-groups (``GROUP/NAME``, each group with its own ``.zgroup`` and ``.zattrs``): they are
buffered up to one chunk of :data:`EVENT_CHUNK` values and written chunk by chunk, their
shape set by :meth:`ZarrV2Writer.close`.  Readers of the root's arrays do not see them
(``zarr.Group.array_keys`` lists the root's arrays; ``xarray.open_zarr(store, group=GROUP)``
reads a sub-group).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ['EVENT_CHUNK', 'ZarrV2Writer']

#: Values per chunk of an appended array (512 kB of float64).
EVENT_CHUNK = 65536


class ZarrV2Writer:
    """Write a zarr v2 group of equally long 1-D float64 arrays, one chunk at a time.

    Parameters
    ----------
    path : path
        The store's directory (created; must not exist).
    length : int
        Samples per array.
    chunk : int
        Samples per chunk.
    arrays : sequence of (str, mapping)
        Name and attributes of each array (``_ARRAY_DIMENSIONS`` included by the caller).
    attrs : mapping
        The group's attributes (JSON-serialisable).
    cname, clevel, shuffle
        Blosc settings (numcodecs.Blosc): compressor name, level 0-9, 0/1/2 = none, byte,
        bit shuffle.
    groups : mapping of str to mapping, optional
        Sub-groups (name without ``/``) and their attributes.
    appended : sequence of (str, str, mapping), optional
        Appended arrays: path (``GROUP/NAME``, the group in ``groups``), numpy dtype string
        (``'<f8'``, ``'<i8'``, ``'|b1'``) and attributes; filled by :meth:`extend`.
    event_chunk : int
        Values per chunk of the appended arrays.

    Notes
    -----
    Chunks are written with :meth:`write` in any order, each whole (the last one may be
    short); the metadata is written by :meth:`close`, so a store without ``.zmetadata``
    is incomplete.
    """

    def __init__(self, path: str | Path, length: int, chunk: int,
                 arrays: Sequence[tuple[str, Mapping[str, Any]]], attrs: Mapping[str, Any],
                 cname: str = 'lz4', clevel: int = 5, shuffle: int = 1,
                 groups: Mapping[str, Mapping[str, Any]] | None = None,
                 appended: Sequence[tuple[str, str, Mapping[str, Any]]] = (),
                 event_chunk: int = EVENT_CHUNK) -> None:
        import numcodecs

        if not (isinstance(length, int) and length >= 1):
            raise ValueError(f'length={length!r} must be an integer >= 1')
        if not (isinstance(chunk, int) and chunk >= 1):
            raise ValueError(f'chunk={chunk!r} must be an integer >= 1')
        self._path = Path(path)
        self._length, self._chunk = length, chunk
        self._names = [name for name, _ in arrays]
        self._array_attrs = {name: dict(a) for name, a in arrays}
        self._attrs = dict(attrs)
        self._codec = numcodecs.Blosc(cname=cname, clevel=clevel, shuffle=shuffle)
        self._pad = np.zeros(chunk, dtype='<f8')
        self._groups = {str(g): dict(a) for g, a in (groups or {}).items()}
        self._event_chunk = int(event_chunk)
        self._events: dict[str, dict[str, Any]] = {}
        for name, dtype, attrs in appended:
            group = name.rpartition('/')[0]
            if group not in self._groups or '/' in group:
                raise ValueError(f'appended array {name!r} must be GROUP/NAME with GROUP one '
                                 f'of groups {sorted(self._groups)}')
            self._events[name] = {'dtype': np.dtype(dtype), 'attrs': dict(attrs),
                                  'buffer': [], 'buffered': 0, 'written': 0}
        self._path.mkdir()
        for name in (*self._names, *self._groups, *self._events):
            (self._path / name).mkdir()

    @property
    def chunk(self) -> int:
        """Samples per chunk."""
        return self._chunk

    def _zarray(self) -> dict[str, Any]:
        return {'shape': [self._length], 'chunks': [self._chunk], 'dtype': '<f8',
                'fill_value': None, 'order': 'C', 'filters': None,
                'dimension_separator': '.', 'compressor': self._codec.get_config(),
                'zarr_format': 2}

    def write(self, start: int, columns: Mapping[str, np.ndarray]) -> None:
        """Write one chunk of every array, starting at sample ``start``.

        Parameters
        ----------
        start : int
            First sample; a multiple of the chunk.
        columns : mapping of str to 1-D arrays
            One array per name, all of the chunk's length (shorter for the last chunk).

        Raises
        ------
        ValueError
            If ``start`` is not on a chunk boundary, a column is missing or its length is
            not the chunk's.
        """
        if start % self._chunk or not 0 <= start < self._length:
            raise ValueError(f'start={start!r} must be a multiple of chunk={self._chunk} '
                             f'in [0, {self._length})')
        size = min(self._chunk, self._length - start)
        key = str(start // self._chunk)
        for name in self._names:
            if name not in columns:
                raise ValueError(f'columns lacks {name!r}')
            col = np.ascontiguousarray(columns[name], dtype='<f8')
            if col.shape != (size,):
                raise ValueError(f'columns[{name!r}] has shape {col.shape}, expected '
                                 f'({size},)')
            if size < self._chunk:
                padded = self._pad.copy()
                padded[:size] = col
                col = padded
            (self._path / name / key).write_bytes(self._codec.encode(col))

    def extend(self, columns: Mapping[str, np.ndarray]) -> None:
        """Append values to appended arrays (any of them, any lengths).

        Raises
        ------
        ValueError
            For a name that is not an appended array or a column that is not 1-D.
        """
        for name, values in columns.items():
            entry = self._events.get(name)
            if entry is None:
                raise ValueError(f'{name!r} is not an appended array: allowed '
                                 + ', '.join(self._events))
            col = np.asarray(values)
            if col.ndim != 1:
                raise ValueError(f'columns[{name!r}] has shape {col.shape}, expected 1-D')
            entry['buffer'].append(col.astype(entry['dtype'], copy=False))
            entry['buffered'] += col.size
            if entry['buffered'] >= self._event_chunk:
                self._flush(name, entry, final=False)

    def _flush(self, name: str, entry: dict[str, Any], final: bool) -> None:
        values = np.concatenate(entry['buffer']) if entry['buffer'] else \
            np.empty(0, entry['dtype'])
        size = self._event_chunk
        whole = values.size - values.size % size if not final else values.size
        for k in range(0, whole, size):
            piece = values[k:k + size]
            if piece.size < size:  # the last chunk, padded as zarr does
                piece = np.concatenate([piece, np.zeros(size - piece.size, entry['dtype'])])
            key = str(entry['written'] // size)
            (self._path / name / key).write_bytes(
                self._codec.encode(np.ascontiguousarray(piece)))
            entry['written'] += min(size, values.size - k)
        rest = values[whole:]
        entry['buffer'] = [rest] if rest.size else []
        entry['buffered'] = rest.size

    def close(self) -> None:
        """Write the metadata of the group and arrays, and the consolidated metadata."""
        meta: dict[str, Any] = {'.zgroup': {'zarr_format': 2}, '.zattrs': self._attrs}
        zarray = self._zarray()
        for name in self._names:
            meta[f'{name}/.zattrs'] = self._array_attrs[name]
            meta[f'{name}/.zarray'] = zarray
        for group, attrs in self._groups.items():
            meta[f'{group}/.zgroup'] = {'zarr_format': 2}
            meta[f'{group}/.zattrs'] = attrs
        for name, entry in self._events.items():
            self._flush(name, entry, final=True)
            meta[f'{name}/.zattrs'] = entry['attrs']
            meta[f'{name}/.zarray'] = {**zarray, 'shape': [entry['written']],
                                       'chunks': [self._event_chunk],
                                       'dtype': entry['dtype'].str}
        for key, value in meta.items():
            (self._path / key).write_text(json.dumps(value, indent=2, allow_nan=True))
        (self._path / '.zmetadata').write_text(
            json.dumps({'metadata': meta, 'zarr_consolidated_format': 1}, allow_nan=True))
