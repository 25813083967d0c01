# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Atomic output files: a result appears at its path complete, or not at all.

Every file the package writes for a user in one go (``.npz``, baselines, plots, datasets'
tables, recovered recordings) goes through :func:`atomic_path`: the writer fills a temporary
file in the target's own directory (same file system, so the final ``os.replace`` is atomic),
which is
flushed to disk and renamed over the target only when the writer finished without an
exception.  On any failure or interruption (KeyboardInterrupt, SIGTERM turned into an
exception, a full disk) the temporary file is removed and a previous file at the target
path is left intact.  After SIGKILL only a hidden ``.NAME.*.part`` file can remain.  (A
live recording is the exception: rerun streams it to its path as it goes; doc/recording.md,
"After a crash", says what survives.)

No rclpy or rerun import: physics, analysis and adapters all use it.
"""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path
import struct
import tempfile
import time
from typing import Any, Iterable, Iterator, Mapping
import zlib

__all__ = ['NpzStreamWriter', 'OutputError', 'atomic_path', 'check_output_path']


class OutputError(ValueError):
    """An output path that cannot be written; the message names the path and why."""


def check_output_path(path: str | os.PathLike, what: str = 'out') -> Path:
    """Return ``path`` as a Path if a file can be created there, else raise OutputError.

    Refuses, with one line naming ``what`` and the path: an existing directory, a missing
    or non-directory parent, and a parent this process cannot write to.  Call it before
    long work so that a bad path fails at once, not after the work is done.
    """
    target = Path(path)
    if target.is_dir():
        raise OutputError(f'{what}={str(target)!r} is a directory: give a file name')
    parent = target.parent if str(target.parent) else Path('.')
    if not parent.is_dir():
        raise OutputError(f'{what}={str(target)!r}: directory {str(parent)!r} does not exist')
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f'{what}={str(target)!r}: directory {str(parent)!r} is not writable')
    try:  # access() says yes to root on /proc and to read-only mounts: try it
        handle, name = tempfile.mkstemp(prefix=f'.{target.name}.', suffix='.part', dir=parent)
    except OSError as exc:
        raise OutputError(f'{what}={str(target)!r}: directory {str(parent)!r} is not '
                          f'writable ({exc.strerror})') from None
    os.close(handle)
    os.unlink(name)
    return target


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, what: str = 'out') -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` if the block succeeds.

    Parameters
    ----------
    path : str or os.PathLike
        Final location of the file.
    what : str
        Name of the option or parameter that gave ``path`` (used in error messages).

    Raises
    ------
    OutputError
        If ``path`` cannot be written (see :func:`check_output_path`) or the rename fails.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> target = os.path.join(tempfile.mkdtemp(), 'run.npz')
    >>> with atomic_path(target) as tmp:
    ...     with open(tmp, 'wb') as f:
    ...         np.savez(f, x=np.zeros(3))
    >>> sorted(np.load(target).files)
    ['x']
    """
    target = check_output_path(path, what)
    tmp: Path | None = None
    try:
        with _signals_deferred():  # no signal between creating the file and owning it
            try:
                handle, name = tempfile.mkstemp(
                    prefix=f'.{target.name}.', suffix='.part',
                    dir=target.parent if str(target.parent) else '.')
            except OSError as exc:
                raise OutputError(
                    f'{what}={str(target)!r} cannot be written: {exc.strerror}') from None
            os.close(handle)
            tmp = Path(name)
        yield tmp
        with open(tmp, 'rb+') as f:
            os.fsync(f.fileno())
        try:
            os.replace(tmp, target)
        except OSError as exc:
            raise OutputError(
                f'{what}={str(target)!r} cannot be written: {exc.strerror}') from None
    finally:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()


class NpzStreamWriter:
    """Write an ``.npz`` whose long 1-D columns arrive block by block, in bounded memory.

    The file is what :func:`numpy.savez` writes (one stored, uncompressed ``NAME.npy``
    member per array, npy format 1.0, zip64, members in the order of ``columns`` then
    ``extras``), so :func:`numpy.load` and :mod:`zipfile` read it unchanged.  The number of
    rows is given up front, so every column has its fixed place in the file: each block is
    written there at once (``os.pwrite``) and its CRC-32 carried on; :meth:`finish` writes
    the zip headers, the small ``extras`` and the central directory.  Each byte is written
    once, memory stays the size of one block, and the disk holds nothing but the target.
    Stored, not deflated: deflate cost 3.7x the stepper's CPU time and halves the size only.
    The zip records are written here rather than by :mod:`zipfile` (one member open at a
    time, so the columns had to be spooled and copied): hand-rolled for speed, 9 % of the
    stepper's CPU time against 15 % for spooling into :mod:`zipfile`, and no spool on disk
    (``benchmarks/bench_cli.py --sections codecs``; doc/benchmarks.md, "simulate").  Use it
    inside :func:`atomic_path`, which removes the unfinished file, and as a context manager.

    Columns whose length is not known up front (``growing``: event records such as the
    blade tip timing arrivals, a fifth of the samples' bytes with 5 blades) are appended
    with :meth:`extend` and held in memory up to ``memory_bytes`` in all; past that they go
    to a spool each, an anonymous temporary file in the target's directory (unlinked at
    once, so nothing is left on disk whatever happens).  :meth:`finish` writes them into the
    zip right after the fixed columns.  Held in memory, their bytes are written once (the
    spool's write, read and copy cost 0.3 ms per simulated second with 5 blades, 3 % of the
    stepper: doc/benchmarks.md, "simulate"); memory stays bounded whatever the duration:
    one block plus ``memory_bytes`` (the default keeps ~160 s of 5-blade arrivals).

    Parameters
    ----------
    target : pathlib.Path
        The (temporary) file the zip is written to; created or truncated.
    columns : sequence of str
        Names of the 1-D float64 columns, in file order.
    length : int
        Number of rows of every column (>= 0).
    growing : mapping of str to dtype, optional
        Names and dtypes (``'<f8'``, ``'<i8'``, ``'|b1'``) of the 1-D columns of unknown
        length, in file order.
    memory_bytes : int, optional
        Bytes of growing columns held in memory before they are spooled (>= 0).
    """

    #: Default of ``memory_bytes``: 16 MiB.
    MEMORY_BYTES = 16 << 20

    def __init__(self, target: Path, columns: Iterable[str], length: int,
                 growing: Mapping[str, str] | None = None,
                 memory_bytes: int = MEMORY_BYTES) -> None:
        if length < 0:
            raise ValueError(f'length={length!r} must be >= 0 (rows)')
        if memory_bytes < 0:
            raise ValueError(f'memory_bytes={memory_bytes!r} must be >= 0 (bytes)')
        self.target = Path(target)
        self.columns = tuple(columns)
        self.growing = dict(growing or {})
        self._spools: dict[str, list] = {}   # name -> [file, rows, dtype]
        self._held: dict[str, list] = {name: [] for name in self.growing}  # arrays in memory
        self._held_bytes = 0
        self._memory_bytes = int(memory_bytes)
        self.length = 0                 # rows written so far
        self._rows = int(length)
        self._fd: int | None = None
        self._members: list[_Member] = []
        self._end = 0                   # file offset after the last column's data

    def __enter__(self) -> 'NpzStreamWriter':
        import numpy as np

        fmt = np.lib.format
        header = {'descr': fmt.dtype_to_descr(np.dtype('<f8')), 'fortran_order': False,
                  'shape': (self._rows,)}
        offset = 0
        for name in self.columns:
            buffer = io.BytesIO()
            fmt.write_array_header_1_0(buffer, header)
            member = _Member(f'{name}.npy', offset, buffer.getvalue(), 8 * self._rows)
            self._members.append(member)
            offset = member.end
        self._end = offset
        try:  # __exit__ is not called if this raises (a signal held below included)
            with _signals_deferred():  # no signal between opening the file and owning it
                self._fd = os.open(self.target, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            for member in self._members:
                self._pwrite(member.npy_header, member.data_offset - len(member.npy_header))
                member.crc = zlib.crc32(member.npy_header)
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def append(self, block: Mapping[str, Any]) -> None:
        """Append one block: ``{column: 1-D array}``, all columns of equal length."""
        import numpy as np

        lengths = {len(block[name]) for name in self.columns}
        if len(lengths) != 1:
            raise ValueError(f'block columns differ in length: {sorted(lengths)}')
        n = lengths.pop()
        if self.length + n > self._rows:
            raise ValueError(f'{self.length + n} rows appended: the file was laid out for '
                             f'length={self._rows}')
        for name, member in zip(self.columns, self._members):
            data = memoryview(np.ascontiguousarray(block[name], dtype='<f8')).cast('B')
            self._pwrite(data, member.data_offset + 8 * self.length)
            member.crc = zlib.crc32(data, member.crc)
        self.length += n

    def finish(self, extras: Mapping[str, Any]) -> None:
        """Write the zip headers, then ``extras`` (small arrays or scalars) and the directory."""
        import numpy as np

        if self.length != self._rows:
            raise ValueError(f'{self.length} rows appended, length={self._rows} announced')
        for member in self._members:
            self._pwrite(member.local_header(), member.offset)
        offset = self._end
        for name in self.growing:
            offset = self._copy_spool(name, offset)
        for name, value in extras.items():
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.asanyarray(value), allow_pickle=False)
            payload = buffer.getvalue()
            member = _Member(f'{name}.npy', offset, b'', len(payload))
            member.crc = zlib.crc32(payload)
            self._pwrite(member.local_header() + payload, offset)
            self._members.append(member)
            offset = member.end
        directory = b''.join(member.central_header() for member in self._members)
        count = len(self._members)
        zip64_end = struct.pack('<IQHHIIQQQQ', 0x06064b50, 44, _VERSION, _VERSION, 0, 0,
                                count, count, len(directory), offset)
        locator = struct.pack('<IIQI', 0x07064b50, 0, offset + len(directory), 1)
        end = struct.pack('<IHHHHIIH', 0x06054b50, 0, 0, min(count, 0xFFFF),
                          min(count, 0xFFFF), 0xFFFFFFFF, 0xFFFFFFFF, 0)
        self._pwrite(directory + zip64_end + locator + end, offset)

    def extend(self, values: Mapping[str, Any]) -> None:
        """Append to growing columns: ``{name: 1-D array}``, each of any length."""
        import numpy as np

        for name, value in values.items():
            if name not in self.growing:
                raise ValueError(f'{name!r} is not a growing column of {sorted(self.growing)}')
            # a copy: a view would keep its (maybe larger) base alive
            data = np.array(value, dtype=self.growing[name], copy=True).ravel()
            if data.nbytes:
                self._held[name].append(data)
                self._held_bytes += data.nbytes
        if self._held_bytes > self._memory_bytes:
            self._spill()

    def _spill(self) -> None:
        """Append the growing columns held in memory to their spools."""
        import numpy as np

        for name, held in self._held.items():
            if not held:
                continue
            spool = self._spools.get(name)
            if spool is None:
                spool = self._spools[name] = [
                    tempfile.TemporaryFile(dir=self.target.parent, prefix='.spool.'), 0]
            data = np.concatenate(held)
            spool[0].write(memoryview(data).cast('B'))
            spool[1] += len(data)
            held.clear()
        self._held_bytes = 0

    def close(self) -> None:
        """Close the file (idempotent); an unfinished file is left to :func:`atomic_path`."""
        with _signals_deferred():
            if self._fd is not None:
                os.close(self._fd)
                self._fd = None
            for spool in self._spools.values():
                spool[0].close()
            self._spools = {}
            self._held = {name: [] for name in self.growing}
            self._held_bytes = 0

    def _copy_spool(self, name: str, offset: int) -> int:
        """Write growing column ``name`` as a member at ``offset``; return the offset after."""
        import numpy as np

        spool = self._spools.get(name)
        dtype = np.dtype(self.growing[name])
        held = np.concatenate(self._held[name]) if self._held[name] else None
        rows = (spool[1] if spool else 0) + (len(held) if held is not None else 0)
        buffer = io.BytesIO()
        np.lib.format.write_array_header_1_0(buffer, {
            'descr': np.lib.format.dtype_to_descr(dtype), 'fortran_order': False,
            'shape': (rows,)})
        header = buffer.getvalue()
        member = _Member(f'{name}.npy', offset, header, rows * dtype.itemsize)
        crc = zlib.crc32(header)
        position = member.data_offset
        if spool:
            spool[0].flush()
            spool[0].seek(0)
            while chunk := spool[0].read(1 << 20):
                crc = zlib.crc32(chunk, crc)
                self._pwrite(chunk, position)
                position += len(chunk)
        if held is not None:
            view = memoryview(held).cast('B')
            crc = zlib.crc32(view, crc)
            self._pwrite(view, position)
        member.crc = crc
        self._pwrite(member.local_header() + header, offset)
        self._members.append(member)
        return member.end

    def _pwrite(self, data: bytes | memoryview, offset: int) -> None:
        view = memoryview(data)
        while view:  # pwrite may write less than asked (signals, large writes)
            written = os.pwrite(self._fd, view, offset)
            view, offset = view[written:], offset + written


#: Zip "version needed" 4.5 (zip64); "made by" adds the host system 3 (Unix) in its high byte.
_VERSION = 45
_SENTINEL = 0xFFFFFFFF


class _Member:
    """One stored member of the zip: where it lies, its npy header, size and CRC-32."""

    def __init__(self, name: str, offset: int, npy_header: bytes, data_size: int) -> None:
        self.name = name.encode('ascii')
        self.offset = offset                    # of the local header
        self.npy_header = npy_header
        self.size = len(npy_header) + data_size  # the member's bytes (stored: as written)
        self.crc = 0
        self.data_offset = offset + 30 + len(self.name) + 20 + len(npy_header)
        self.end = self.data_offset + data_size
        now = time.localtime()
        self.dos_time = (now.tm_hour << 11) | (now.tm_min << 5) | (now.tm_sec // 2)
        self.dos_date = ((max(now.tm_year, 1980) - 1980) << 9) | (now.tm_mon << 5) | now.tm_mday

    def local_header(self) -> bytes:
        """Local file header with its zip64 extra field (sizes in the extra)."""
        return (struct.pack('<IHHHHHIIIHH', 0x04034b50, _VERSION, 0, 0, self.dos_time,
                            self.dos_date, self.crc, _SENTINEL, _SENTINEL, len(self.name), 20)
                + self.name + struct.pack('<HHQQ', 0x0001, 16, self.size, self.size))

    def central_header(self) -> bytes:
        """Central directory entry with its zip64 extra field (sizes and offset there)."""
        return (struct.pack('<IHHHHHHIIIHHHHHII', 0x02014b50, (3 << 8) | _VERSION, _VERSION,
                            0, 0, self.dos_time, self.dos_date, self.crc, _SENTINEL,
                            _SENTINEL, len(self.name), 28, 0, 0, 0, 0o600 << 16, _SENTINEL)
                + self.name + struct.pack('<HHQQQ', 0x0001, 24, self.size, self.size,
                                          self.offset))


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends, then act on them as before.

    The Python handlers are swapped for one that only notes the signal: a thread signal
    mask would not do, because the kernel then hands the signal to another thread
    (OpenBLAS and numba start some) and Python still raises it in the main thread, inside
    the block.  Outside the main thread (where handlers cannot be set) nothing is held.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: held.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for s in dict.fromkeys(held):
            handler = previous[s]
            if callable(handler):
                handler(s, None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(s)
