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
"""The sink: one ``rerun.RecordingStream`` to a file and/or viewers, and its failures.

A failing sink (unwritable path, full disk, a dead viewer) never raises out of a logging
call: :meth:`Sink.guard` runs each send, reports the first failure once through ``warn``
and turns the sink into a no-op, so the rig and the monitor keep running.
"""

from __future__ import annotations

import atexit
import os
import time
import weakref
from typing import Any, Callable

from .layout import APPLICATION_ID
from .sdk import RecordingError, rr

__all__ = ['Sink']

#: Streams whose sink failed; never released (see :meth:`Sink.close`).
_ABANDONED_STREAMS: list[Any] = []
#: Closers of the recordings still open (``Recorder.close``), run at interpreter exit.
_OPEN: 'weakref.WeakSet[Any]' = weakref.WeakSet()


@atexit.register
def _close_open_recordings() -> None:
    """Close every recording still open, so that its last batch and its footer are written.

    Registered after rerun's own exit hook (rerun is imported first), so it runs before it.
    """
    for owner in list(_OPEN):
        try:
            owner.close()
        except Exception:  # noqa: BLE001, S110 - nothing to report to at exit
            pass


def _abandoned_stream_class() -> type:
    """Return a RecordingStream subclass whose ``__del__`` does nothing (see close())."""
    class AbandonedRecordingStream(rr.RecordingStream):
        def __del__(self) -> None:
            pass
    return AbandonedRecordingStream


class Sink:
    """The recording stream and its sinks (see ``Recorder`` for the parameters)."""

    def __init__(self, *, rrd_path: str | None, spawn: bool, connect_url: str | None,
                 serve_web: bool, web_port: int, grpc_port: int, recording_id: str | None,
                 recording_name: str | None, blueprint: Any, warn: Callable[[str], None],
                 flush_interval_s: float, server_memory_limit: str = '1GiB') -> None:
        self.rrd_path = rrd_path
        self.web_url: str | None = None
        self.grpc_url: str | None = None
        self.warn = warn
        self.active = False
        self.failed = False
        self._flush_interval_s = float(flush_interval_s)
        self._last_flush = time.monotonic()
        self.stream: Any = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id,
                                              send_properties=True)
        sinks = []
        try:
            if rrd_path:
                self._check_writable(rrd_path)
                sinks.append(rr.FileSink(rrd_path))
            if spawn:
                rr.spawn(port=grpc_port, connect=False, recording=self.stream)
                sinks.append(rr.GrpcSink(f'rerun+http://127.0.0.1:{grpc_port}/proxy'))
            if connect_url:
                sinks.append(rr.GrpcSink(connect_url))
            if serve_web:
                sinks.append(rr.GrpcServerSink(bind_ip='127.0.0.1', port=grpc_port,
                                               server_memory_limit=server_memory_limit))
            self.stream.set_sinks(*sinks, default_blueprint=blueprint)
            if serve_web:
                self.grpc_url = f'rerun+http://127.0.0.1:{grpc_port}/proxy'
                rr.serve_web_viewer(web_port=web_port, open_browser=False,
                                    connect_to=self.grpc_url)
                self.web_url = f'http://127.0.0.1:{web_port}/?url={self.grpc_url}'
        except (RuntimeError, OSError, ValueError) as exc:
            what = f'rrd={rrd_path!r}' if rrd_path else 'viewer'
            raise RecordingError(f'cannot open the recording ({what}): {exc}') from None
        if recording_name:
            self.stream.send_recording_name(recording_name)
        self.active = True

    @staticmethod
    def _check_writable(path: str) -> None:
        directory = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(directory):
            raise RecordingError(f'rrd={path!r} cannot be written: directory {directory!r} '
                                 'does not exist')
        try:
            with open(path, 'ab'):
                pass
        except OSError as exc:
            raise RecordingError(f'rrd={path!r} cannot be written: {exc.strerror}') from None

    def fail(self, exc: BaseException, where: str) -> None:
        """Stop recording (once, with one warning naming the target and the cause)."""
        if self.active:
            self.active = False
            self.failed = True
            target = f'rrd={self.rrd_path!r}' if self.rrd_path else 'viewer'
            self.warn(f'recording stopped ({target}) while {where}: {exc}; the session goes '
                      'on without a recording')

    def guard(self, where: str, fn: Callable[[], None], check: bool = True) -> None:
        """Run ``fn`` if active; a failure stops the recording; health check on a timer."""
        if not self.active:
            return
        try:
            fn()
        except Exception as exc:  # noqa: BLE001 - a sink failure must not stop the rig
            self.fail(exc, where)
            return
        now = time.monotonic()
        if check and now - self._last_flush > self._flush_interval_s:
            self._last_flush = now
            self.check(timeout_s=3.0)

    def check(self, timeout_s: float = 3.0) -> bool:
        """Health check: flush rerun's queues and look at the disk (warns once on failure)."""
        if not self.active:
            return False
        try:
            self.stream.flush(timeout_sec=timeout_s)
        except Exception as exc:  # noqa: BLE001
            self.fail(exc, 'flushing')
            return False
        if self.rrd_path and not self._disk_ok():
            return False
        return True

    def _disk_ok(self) -> bool:
        try:
            free = os.statvfs(os.path.dirname(os.path.abspath(self.rrd_path))).f_bavail
        except OSError:
            return True
        if free > 0:
            return True
        self.fail(OSError(28, 'No space left on device'), 'writing')
        return False

    def close(self) -> None:
        """Flush and close the sinks; the .rrd then has its footer (safe to call twice)."""
        if self.stream is None:
            return
        if self.active:
            try:
                self.stream.flush(timeout_sec=30.0)
            except Exception as exc:  # noqa: BLE001
                self.fail(exc, 'closing')
        self.active = False
        if self.failed:
            # after a sink failure rerun-sdk 0.41 blocks in disconnect() and in the stream's
            # __del__ (which disconnects orphans): keep the broken stream referenced
            _ABANDONED_STREAMS.append(self.stream)
            try:
                self.stream.__class__ = _abandoned_stream_class()
            except TypeError:  # pragma: no cover - a future RecordingStream layout
                pass
            # and its at-exit flush would wait for the dead writer forever: our recorders
            # are closed explicitly, so the hook is not needed
            rr.unregister_shutdown()
        else:
            try:
                self.stream.disconnect()
            except Exception as exc:  # noqa: BLE001
                self.warn(f'closing the recording: {exc}')
        self.stream = None
