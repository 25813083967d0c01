# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""A node's slow jobs off its executor thread, their outcomes handed back in submission order.

The monitor node fits each BTT speed sweep's resonances (0.1-0.2 CPU s a sweep, ~1 s on a
loaded machine) here instead of in the arrivals' callback, so that shaft blocks and
``/diagnostics`` are not held up meanwhile (doc/benchmarks.md, "monitor callbacks").
:class:`OrderedWorker` runs the jobs one at a time on a thread (a
``concurrent.futures.ThreadPoolExecutor`` of one); :meth:`OrderedWorker.drain`, called on
the owner's thread (the monitor: at each BTT block and from a steady timer, rclpy's
EventsExecutor having no guard conditions), hands each finished outcome to ``deliver`` in
the order the jobs and the ready values were submitted: a later job never overtakes an
earlier one, and a value put behind a job waits for it.

A job may hand its heavy part on to a helper process (:func:`quiet_process_pool`) and wait
for it: the fit is mostly small numpy operations that hold the GIL, and run on the thread
itself the node's callbacks wait for the GIL at each of their releases meanwhile.  The
monitor joins a sweep's revolutions on the thread (10-30 ms, a Python loop) and fits them in
the helper process (only the joined arrays are pickled).
"""

from __future__ import annotations

import collections
import concurrent.futures
import multiprocessing
import signal
import threading
from typing import Any, Callable

__all__ = ['OrderedWorker', 'quiet_process_pool']

_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: How long :meth:`OrderedWorker.shutdown` waits, once the helper's process is killed, for
#: the job that waited on it to fail (s).
BROKEN_HELPER_WAIT_S = 5.0


def _ignore_stop_signals() -> None:
    for signum in _STOP_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)


def _ready() -> bool:
    import bladerotor_ros.analysis.btt  # noqa: F401 - the fit's imports, done once up front
    return True


def quiet_process_pool() -> concurrent.futures.ProcessPoolExecutor:
    """Return a pool of one spawned process that Ctrl-C and SIGTERM do not stop.

    The process is started now (SIGINT and SIGTERM blocked in the calling thread meanwhile)
    and imports the fit's modules; its initializer makes it ignore both signals: a Ctrl-C
    at the terminal, which reaches the whole process group, stops the node only, which then
    stops the pool (:meth:`OrderedWorker.shutdown`).  Measured (25 Dec, load 14): ready 3.5 s
    after the call, 126 MB resident (spawn imports the node's main module, rclpy included),
    SIGINT and SIGTERM ignored and none blocked once it runs, so a signal in the first
    instants of its start, before the node's stop handlers (:mod:`.stop`) are in, is not
    covered.
    """
    block = hasattr(signal, 'pthread_sigmask')
    if block:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    try:
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=1, mp_context=multiprocessing.get_context('spawn'),
            initializer=_ignore_stop_signals)
        pool.submit(_ready)
    finally:
        if block:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
    return pool


class OrderedWorker:
    """Run jobs on an executor; hand back their outcomes in order on the caller's thread.

    Parameters
    ----------
    deliver : callable
        ``deliver(token, future)`` for each job or value, in submission order, from
        :meth:`drain`; ``future`` is done (``future.result()`` returns the job's value or
        raises its exception).
    wake : callable or None
        Called (from the executor's thread) when a job finished: it may make the owner call
        :meth:`drain` on its own thread soon.  An exception of it is ignored (the node may be
        going down).
    name : str
        The worker thread's name, and what :meth:`shutdown` reports when a job could not be
        stopped.
    helper_factory : callable or None
        Makes the helper pool the jobs hand work to (:meth:`helper`), on first use (the
        monitor calls it at once: a helper started at a sweep's end, seconds of imports,
        made its callbacks seconds late).  :meth:`shutdown` stops it too.
    """

    def __init__(self, deliver: Callable[[Any, concurrent.futures.Future], None],
                 wake: Callable[[], None] | None, name: str = 'worker',
                 helper_factory: Callable[[], concurrent.futures.ProcessPoolExecutor] | None = None
                 ) -> None:
        self._deliver = deliver
        self._wake = wake
        self.name = name
        self._helper_factory = helper_factory
        self._helper: concurrent.futures.ProcessPoolExecutor | None = None
        self._helper_lock = threading.Lock()
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1,
                                                           thread_name_prefix=name)
        self._queue: collections.deque[tuple[Any, concurrent.futures.Future]] = \
            collections.deque()
        self._closed = False

    def helper(self) -> concurrent.futures.ProcessPoolExecutor:
        """Return the helper pool, made now if this is its first use (from any thread).

        Raises
        ------
        RuntimeError
            If there is no ``helper_factory``, or once :meth:`shutdown` was called.
        """
        with self._helper_lock:
            if self._closed or self._helper_factory is None:
                raise RuntimeError(f'{self.name}: no helper (none given, or shut down)')
            if self._helper is None:
                self._helper = self._helper_factory()
            return self._helper

    @property
    def started_helper(self) -> concurrent.futures.ProcessPoolExecutor | None:
        """Return the helper pool if it was made (None before its first use)."""
        return self._helper

    @property
    def pending(self) -> int:
        """Return the jobs and values not yet delivered."""
        return len(self._queue)

    def submit(self, token: Any, job: Callable[..., Any], *args: Any) -> None:
        """Run ``job(*args)`` on the thread; deliver ``(token, its future)`` in turn.

        Nothing is run once :meth:`shutdown` was called.
        """
        if self._closed:
            return
        future = self._pool.submit(job, *args)
        self._queue.append((token, future))
        if self._wake is not None:
            future.add_done_callback(self._done)

    def put(self, token: Any, value: Any) -> None:
        """Deliver ``value`` (as a done future) after every job submitted before it."""
        future: concurrent.futures.Future = concurrent.futures.Future()
        future.set_result(value)
        self._queue.append((token, future))
        self.drain()

    def drain(self) -> int:
        """Deliver what is done at the head of the queue, in order; return how many."""
        delivered = 0
        while self._queue and self._queue[0][1].done():
            token, future = self._queue.popleft()
            if not future.cancelled():
                delivered += 1
                self._deliver(token, future)
        return delivered

    def discard(self) -> None:
        """Forget every job and value not yet delivered (a job running goes on, unheard)."""
        queued, self._queue = self._queue, collections.deque()
        for _, future in queued:
            future.cancel()

    def shutdown(self, timeout_s: float) -> list[str]:
        """Stop: nothing more runs or is delivered; return the thread left running, if any.

        Jobs not started are cancelled; a running one is waited for up to ``timeout_s``
        (s).  Then the helper's process is killed (SIGKILL: it ignores SIGTERM; Python has no
        public API for it before 3.14), which ends a job waiting for it at once; a job still
        running after that is reported (``[name]``: what a node's ``shutdown()`` returns to
        :func:`.params.run_node`).
        """
        with self._helper_lock:
            self._closed = True
            helper = self._helper
        running = [f for _, f in self._queue if not f.done()]
        self.discard()
        self._pool.shutdown(wait=False, cancel_futures=True)
        _, left = concurrent.futures.wait(running, timeout=timeout_s)
        if helper is not None:
            if left:
                for process in list((getattr(helper, '_processes', None) or {}).values()):
                    process.kill()
                    process.join()
                # the pool's manager thread fails the waiting job once it sees the process
                # gone (milliseconds); this only bounds it
                _, left = concurrent.futures.wait(left, timeout=BROKEN_HELPER_WAIT_S)
            helper.shutdown(wait=not left, cancel_futures=True)
        return [self.name] if left else []

    def _done(self, _future: concurrent.futures.Future) -> None:
        try:
            self._wake()
        except Exception:  # noqa: B902 - the node may be destroyed: nothing to wake
            pass
