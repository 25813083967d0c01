# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The monitor's BTT sweep fits off its callbacks: order, result, stop (nodes/ordered_worker.py).

:class:`~bladerotor_ros.nodes.ordered_worker.OrderedWorker` hands outcomes back in the order
submitted, whichever job finishes first (its jobs held by events the test controls); the
monitor node fits a sweep in its helper process and the result still arrives,
the same as the synchronous :class:`~bladerotor_ros.analysis.btt_monitor.BttMonitor`
computes, with either executor, and the node stops with nothing left running.  Every wait is
on evidence (a job's event, a delivered result), never on time.

The sweep is synthesised in closed form as in test/test_btt_monitor.py: 2900 rpm, then a
step to 3000 rpm (a 100 rpm move, over :data:`~.btt_monitor.SWEEP_MIN_SPAN_RAD_S`), steady
after it: the sweep ends :data:`~.btt_monitor.SWEEP_SETTLE_REVOLUTIONS` revolutions later.
"""

import concurrent.futures
import math
import signal
import threading
import time

import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from ros_helpers import ros_context, spin_until

from bladerotor_ros.analysis.btt import BttConfig
from bladerotor_ros.analysis.btt_monitor import BttMonitor, SweepFit
from bladerotor_ros.nodes.ordered_worker import OrderedWorker, quiet_process_pool
from bladerotor_ros.wire.btt import arrivals_to_msg, config_to_msg, opr_to_msg

TWO_PI = 2.0 * math.pi
PROBES = (0.3491, 0.6458, 1.4137, 2.3213)
R, B = 0.18, 5
STATIC_M = 259e-6 + np.array([3.0, -2.0, 1.0, -4.0, 2.0]) * 1e-6


def step_stream(before=60, after=60, rpm=(2900.0, 3000.0), seed=0):
    """Return (arrival times, probes, OPR times): ``before`` turns at rpm[0], then rpm[1]."""
    rng = np.random.default_rng(seed)
    w0, w1 = (r * TWO_PI / 60.0 for r in rpm)
    theta1 = TWO_PI * before

    def time_at(angle):
        return np.where(angle < theta1, angle / w0, theta1 / w0 + (angle - theta1) / w1)

    n = np.arange(before + after)
    times, probes = [], []
    for b in range(B):
        for p, psi in enumerate(PROBES):
            angle = np.mod(psi - TWO_PI * b / B, TWO_PI) + TWO_PI * n - STATIC_M[b] / R
            times.append(time_at(angle))
            probes.append(np.full(n.size, p))
    t, p = np.concatenate(times), np.concatenate(probes)
    t = t + rng.normal(0.0, 20e-9, t.size)
    order = np.argsort(t)
    k = np.arange(before + after + 3)
    opr = time_at(TWO_PI * k) + rng.normal(0.0, 30e-9, k.size)
    return t[order], p[order], opr


def blocks(stream, block_s=0.01):
    """Yield (index, arrival times, probes, OPR times) of consecutive blocks."""
    t, p, opr = stream
    for k in range(int(opr[-1] / block_s) + 1):
        a = (t >= k * block_s) & (t < (k + 1) * block_s)
        o = (opr >= k * block_s) & (opr < (k + 1) * block_s)
        yield k, t[a], p[a], opr[o]


def test_outcomes_come_back_in_submission_order_whichever_finishes_first():
    woken = threading.Semaphore(0)
    delivered = []
    worker = OrderedWorker(lambda token, f: delivered.append((token, f)), woken.release,
                           name='test_fit')
    release_first, second_ran = threading.Event(), threading.Event()
    worker.submit('first', lambda: release_first.wait() and 1)
    worker.submit('second', lambda: second_ran.set() or 2)
    worker.put('ready', 3)
    worker.submit('fails', lambda: 1 / 0)
    assert worker.drain() == 0 and worker.pending == 4   # the first holds everything
    release_first.set()
    for _ in range(3):      # three jobs finished: three wakes (from the worker thread)
        woken.acquire()
    assert second_ran.is_set()
    assert worker.drain() == 4 and worker.pending == 0
    assert [t for t, _ in delivered] == ['first', 'second', 'ready', 'fails']
    assert [f.result() for _, f in delivered[:3]] == [1, 2, 3]
    with pytest.raises(ZeroDivisionError):
        delivered[3][1].result()
    assert worker.shutdown(timeout_s=10.0) == []


def test_discarded_jobs_are_not_delivered_and_a_running_job_is_reported_at_shutdown():
    delivered = []
    worker = OrderedWorker(lambda token, f: delivered.append(token), lambda: None,
                           name='test_fit_stop')
    started, release = threading.Event(), threading.Event()
    worker.submit('old', lambda: started.set() or release.wait())
    started.wait()
    worker.discard()
    worker.put('new', 0)
    assert delivered == ['new']
    worker.submit('held', lambda: release.wait())
    # a job that cannot finish: shutdown does not hang, it names the thread left running
    assert worker.shutdown(timeout_s=0.01) == ['test_fit_stop']
    worker.submit('after', lambda: 0)     # refused once shut down
    assert worker.pending == 0
    release.set()
    worker.drain()
    assert delivered == ['new']


def test_a_fit_hung_in_the_helper_process_does_not_hang_shutdown():
    # the job waits for the helper (as the monitor's fit does) and the helper never ends:
    # shutdown kills the helper's process, the job ends with it, nothing is left running
    worker = OrderedWorker(lambda token, f: None, None, name='test_fit_helper',
                           helper_factory=quiet_process_pool)
    assert worker.started_helper is None     # made at its first use, not before
    helper = worker.helper()
    started = threading.Event()

    def job():
        future = helper.submit(time.sleep, 3600.0)
        started.set()
        return future.result()

    worker.submit('hung', job)
    started.wait()
    processes = list(helper._processes.values())
    assert worker.shutdown(timeout_s=0.01) == []
    for process in processes:
        process.join()
        assert process.exitcode == -signal.SIGKILL


def _synchronous_sweep(stream):
    monitor = BttMonitor(BttConfig(PROBES, R, B), engine_orders=(7,))
    out = []
    for _, t, p, o in blocks(stream):
        out += [r for r in monitor.push(t, p, o) if r.source == 'resonance']
    return out


def test_deferred_sweeps_give_the_synchronous_results_in_order():
    stream = step_stream()
    expected = _synchronous_sweep(stream)
    assert len(expected) == 1, expected   # the step is one sweep
    monitor = BttMonitor(BttConfig(PROBES, R, B), engine_orders=(7,), defer_sweep_fits=True)
    got = []
    for _, t, p, o in blocks(stream):
        for item in monitor.push(t, p, o):
            if isinstance(item, SweepFit):
                got.append(monitor.apply_sweep(item, item.fit()))
                # the same with the fit on an executor
                with concurrent.futures.ThreadPoolExecutor(1) as pool:
                    again = item.fit(pool)
                assert again[1] == item.fit()[1]
    assert [r.message for r in got] == [r.message for r in expected]
    assert got[0].time_s == expected[0].time_s and got[0].sweep == 'run-up 2900 -> 3000 rpm'
    assert monitor.sweeps == 1


@pytest.mark.parametrize('executor_choice', ['events', 'single'])   # make_executor's
def test_the_node_fits_a_sweep_on_its_worker_and_publishes_the_result(executor_choice):
    from bladerotor_ros.nodes.monitor import MonitorNode

    stream = step_stream()
    expected = _synchronous_sweep(stream)
    published = []

    class Probe(MonitorNode):
        def _publish_btt(self, result):
            published.append(result)
            super()._publish_btt(result)

    with ros_context(141) as ctx:
        node = Probe(context=ctx)
        executor = (EventsExecutor if executor_choice == 'events'
                    else SingleThreadedExecutor)(context=ctx)
        executor.add_node(node)
        try:
            node.btt_config_callback(config_to_msg(PROBES, R, B, 0.0))
            worker = node._btt_worker
            for k, t, p, o in blocks(stream):
                node.btt_arrivals_callback(arrivals_to_msg(t, p, k, 1e-4))
                node.btt_opr_callback(opr_to_msg(o, k, 1e-4))
            # the sweep went to the worker thread and the helper process; its result
            # arrives through the executor
            spin_until(executor, lambda: any(r.source == 'resonance' for r in published),
                       60.0, "the sweep's result published")
            sweep = [r for r in published if r.source == 'resonance']
            assert [r.message for r in sweep] == [r.message for r in expected]
            assert worker.pending == 0
            assert isinstance(worker.started_helper, concurrent.futures.ProcessPoolExecutor)
            processes = list(worker.started_helper._processes.values())
            assert node.shutdown() == []
            for process in processes:
                process.join()      # ends once the pool is shut down (evidence, no timer)
                assert process.exitcode == 0
        finally:
            executor.shutdown()
            node.destroy_node()
