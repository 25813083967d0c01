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
"""Recovering a recording whose writer died (SIGKILL, power loss) before writing its footer.

rerun writes an .rrd as a stream of messages and, on close, a footer with the manifest of
its chunks.  A recorder that stops by any way it survives (``Recorder.close``, SIGINT or
SIGTERM in the nodes, the end of the interpreter) writes the footer.  After SIGKILL the
file ends without it, possibly in the middle of a message: ``rerun rrd verify`` and
``rerun.chunk.RrdReader(path).store()`` refuse it, ``RrdReader(path).stream()`` still reads
it (with a warning), and ``rerun rrd merge`` rewrites every whole message into a new file
with a footer.  Data still buffered in the recorder (up to one batch, ``batch_s``) or in
rerun's queues at the kill is lost.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

from .sdk import RecordingError, require_rerun

__all__ = ['recover_rrd']


def recover_rrd(path: str | os.PathLike, out: str | os.PathLike | None = None,
                timeout_s: float = 600.0) -> str:
    """Rewrite the readable part of a recording without footer into a complete .rrd.

    Runs ``rerun rrd merge --continue-on-error PATH -o OUT`` (the ``rerun`` of rerun-sdk),
    writing to a temporary file in OUT's directory that is renamed on success.

    Parameters
    ----------
    path : str or path-like
        The damaged recording.
    out : str, path-like or None
        Where to write the recovered recording; default ``<path without .rrd>.recovered.rrd``.
    timeout_s : float
        Wall time allowed for rerun (s).

    Returns
    -------
    str
        The path of the recovered recording.

    Raises
    ------
    RecordingError
        If the file does not exist or rerun cannot recover it (one line, with rerun's reason).
    """
    require_rerun()
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise RecordingError(f'rrd={path!r} cannot be recovered: no such file')
    if out is None:
        out = (path[:-4] if path.endswith('.rrd') else path) + '.recovered.rrd'
    out = os.fspath(out)
    fd, tmp = tempfile.mkstemp(suffix='.rrd', dir=os.path.dirname(os.path.abspath(out)))
    os.close(fd)
    try:
        done = subprocess.run([sys.executable, '-m', 'rerun_cli', 'rrd', 'merge',
                               '--continue-on-error', path, '-o', tmp],
                              capture_output=True, text=True, timeout=timeout_s)
        if done.returncode != 0 or os.path.getsize(tmp) == 0:
            reason = (done.stderr.strip().splitlines() or ['no output'])[-1]
            raise RecordingError(f'rrd={path!r} cannot be recovered: {reason}')
        os.replace(tmp, out)
    except subprocess.TimeoutExpired:
        raise RecordingError(f'rrd={path!r} cannot be recovered: rerun took more than '
                             f'{timeout_s:g} s') from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out
