# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Atomic output files: a result appears at its path complete, or not at all.

Every file the package writes for a user (``.npz``, baselines, plots, datasets' tables,
recordings) goes through :func:`atomic_path`: the writer fills a temporary file in the
target's own directory (same file system, so the final ``os.replace`` is atomic), which is
flushed to disk and renamed over the target only when the writer finished without an
exception.  On any failure or interruption (KeyboardInterrupt, SIGTERM turned into an
exception, a full disk) the temporary file is removed and a previous file at the target
path is left intact.  After SIGKILL only a hidden ``.NAME.*.part`` file can remain.

No rclpy or rerun import: physics, analysis and adapters all use it.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
import tempfile
from typing import Iterator

__all__ = ['OutputError', 'atomic_path', 'check_output_path']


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
    handle, name = tempfile.mkstemp(prefix=f'.{target.name}.', suffix='.part',
                                    dir=target.parent if str(target.parent) else '.')
    os.close(handle)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, 'rb+') as f:
            os.fsync(f.fileno())
        try:
            os.replace(tmp, target)
        except OSError as exc:
            raise OutputError(
                f'{what}={str(target)!r} cannot be written: {exc.strerror}') from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
