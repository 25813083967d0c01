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
"""The virtual test rig node: steps the rotor model and publishes its sensors in blocks.

Node ``rig`` (console script ``rig_node``).  Topics (relative, so that rigs in different
namespaces run side by side; the contract is in ``doc/topics.md``):

* ``sensors/lateral``, ``sensors/torsion``, ``sensors/keyphasor``
  (std_msgs/Float64MultiArray, sensor-data QoS): blocks of samples, layout in
  :mod:`bladerotor_ros.messages`.
* ``ground_truth/state`` (diagnostic_msgs/DiagnosticArray, reliable, transient local): the
  rig's true state, for scoring diagnosis software only.
* ``ground_truth/rotor`` (std_msgs/Float64MultiArray, sensor-data QoS): true rotor snapshots
  (shaft and torsion angle, disk centre, blade tip deflections) for a 3D view, at most
  ``snapshot_rate`` per simulated second; ground truth, monitors must not need it.
* ``/clock`` (rosgraph_msgs/Clock): simulated time after each block (``publish_clock``).
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): achieved real-time factor, lag,
  overruns, simulated time and model state; WARN when the rig cannot keep up.
* Service ``~/reset`` (std_srvs/Trigger): restart from t = 0.

Parameters: every model setting of :data:`bladerotor_ros.config.PARAMETERS`, plus
:data:`RIG_NODE_PARAMETERS` (``real_time_factor``, ``block_rate``, ``publish_clock``,
``diagnostics_period``, ``snapshot_rate``, ``wait_for_subscribers``,
``wait_for_subscribers_timeout``, ``realtime_priority``).  Changes take effect at the next
block; a structural change (blade count, ...) rebuilds the model; a refused value leaves the
old one in force.
With ``wait_for_subscribers`` = k > 0 the rig does not step (at start and after a reset)
until every sensor publisher has k matched subscriptions, so that nodes started with it get
the data from t = 0.

Stepping runs in its own thread, scheduled on the monotonic clock: block ``k`` is published
at ``anchor + (end index of k - anchor index) / fs / real_time_factor``, so the schedule does
not drift.  If the rig falls behind by more than ``max(0.5 s, 5 blocks)`` it re-anchors the
schedule (counted as a resync) and reports WARN on ``/diagnostics``.  While pacing
(``real_time_factor`` > 0) the thread asks for ``SCHED_FIFO`` priority ``realtime_priority``
(else nice -10, else nothing, whatever the system permits; see :func:`raise_thread_priority`),
because a normal thread on a loaded machine wakes up several ms late.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
import time
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from .params import config_from_values, run_node, SpecParameters, split_values
from ..config import ConfigError, PARAMETERS, RigConfig
from ..node_parameters import RIG_NODE_PARAMETERS
from ..messages import (block_to_msg, CLOCK_TOPIC, DIAGNOSTICS_TOPIC, ground_truth_qos,
                        GROUND_TRUTH_TOPIC, RESET_SERVICE, ROTOR_SNAPSHOT_TOPIC, sensor_qos,
                        SENSOR_STREAMS, snapshot_to_msg, truth_to_msg)
from ..simulation import CHANNELS, RigSimulator, SensorBlock, SimulationError

__all__ = ['RIG_NODE_PARAMETERS', 'RigNode', 'RigSettings', 'main', 'raise_thread_priority',
           'reset_thread_priority', 'step_with_snapshots']

#: Continuous ground-truth values are republished at most this often while they change (s).
TRUTH_MIN_INTERVAL_S = 0.1
#: Ground-truth keys whose change is published at once.
_DISCRETE_TRUTH_KEYS = ('crack_present', 'crack_blades', 'blade_count', 'vane_count', 'seed',
                        'mistuning')
#: Ground-truth keys that vary all the time and do not trigger a publication.
_RUNNING_TRUTH_KEYS = ('time', 'sample_index', 'crack_open_fraction')
#: While waiting for subscribers: poll period and period of the log line (wall-clock s).
WAIT_POLL_S = 0.02
WAIT_LOG_PERIOD_S = 5.0
#: Once the rig's publishers see the subscriptions, it waits this long (wall-clock s) before
#: stepping: discovery is not symmetric, and a best-effort reader drops data from a writer it
#: has not matched yet.
WAIT_SETTLE_S = 0.1
#: Nice value asked for when SCHED_FIFO is not permitted.
FALLBACK_NICE = -10
#: The stepping thread gives up its raised priority when it is busy more than this fraction
#: of the wall-clock time (measured over BUSY_WINDOW_S): at a high real_time_factor a
#: real-time thread would take the CPU from the subscribers.
REALTIME_MAX_BUSY = 0.25
BUSY_WINDOW_S = 1.0


@dataclasses.dataclass(frozen=True)
class RigSettings:
    """The validated settings of a rig node: the model config plus the node-level values."""

    config: RigConfig
    real_time_factor: float
    block_rate: float
    publish_clock: bool
    diagnostics_period: float
    snapshot_rate: float = 25.0
    wait_for_subscribers: int = 0
    wait_for_subscribers_timeout: float = 0.0
    realtime_priority: int = 1

    @property
    def block_length(self) -> int:
        """Return the number of samples per block, ``round(sample_rate / block_rate)`` >= 1."""
        return max(1, int(round(self.config.sample_rate / self.block_rate)))

    @property
    def snapshot_interval(self) -> int:
        """Return the samples between rotor snapshots, ``ceil(fs / snapshot_rate)`` (0 = off).

        Rounding up keeps the rate at most ``snapshot_rate``.
        """
        if self.snapshot_rate <= 0:
            return 0
        return max(1, math.ceil(self.config.sample_rate / self.snapshot_rate - 1e-9))

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> 'RigSettings':
        """Return settings from converted parameter values (raises ConfigError)."""
        _, node_values = split_values(values)
        return cls(config=config_from_values(values), **{
            spec.name: node_values.get(spec.name, spec.default) for spec in RIG_NODE_PARAMETERS})


def step_with_snapshots(sim: RigSimulator, sample_count: int, snapshot_interval: int
                        ) -> tuple[SensorBlock, list[tuple[int, dict[str, Any]]]]:
    """Step ``sample_count`` samples and take the snapshots that fall inside the block.

    A snapshot is taken at every sample index ``i`` with ``i % snapshot_interval == 0`` and
    ``start <= i < start + sample_count``: the simulator is stepped up to ``i`` and
    :meth:`RigSimulator.snapshot` gives the state at the time of sample ``i``.  The sensor
    stream does not depend on where the block is cut, so the block equals
    ``sim.step(sample_count)``.  (Only the ground truth's ``crack_open_fraction``, a mean
    over the last ``step``, then covers the last piece of a cut block.)

    Parameters
    ----------
    sim : RigSimulator
    sample_count : int
        Samples in the block, >= 1.
    snapshot_interval : int
        Samples between snapshots; 0 = no snapshots.

    Returns
    -------
    block : SensorBlock
        The ``sample_count`` samples.
    snapshots : list of (int, dict)
        ``(sample_index, snapshot)`` in increasing index order.
    """
    start = sim.sample_index
    if snapshot_interval <= 0:
        return sim.step(sample_count), []
    end = start + sample_count
    first = -(-start // snapshot_interval) * snapshot_interval
    snapshots = []
    pieces = []
    for index in range(first, end, snapshot_interval):
        if index > sim.sample_index:
            pieces.append(sim.step(index - sim.sample_index).data)
        snapshots.append((index, sim.snapshot()))
    if not pieces:
        return sim.step(end - sim.sample_index), snapshots
    if end > sim.sample_index:
        pieces.append(sim.step(end - sim.sample_index).data)
    return SensorBlock(start, sim.config.sample_rate, np.concatenate(pieces)), snapshots


def raise_thread_priority(realtime_priority: int) -> str:
    """Raise the calling thread's scheduling priority as far as the system permits.

    Tries ``SCHED_FIFO`` with ``realtime_priority`` (1..99), then nice ``FALLBACK_NICE`` for
    this thread only; a refusal (no CAP_SYS_NICE / RLIMIT_RTPRIO, not Linux) is not an error.

    Parameters
    ----------
    realtime_priority : int
        SCHED_FIFO priority, 0 = leave the scheduling alone.

    Returns
    -------
    str
        What the thread got: ``'SCHED_FIFO 1'``, ``'nice -10'`` or ``'normal'`` (with the
        reason when the system refused).
    """
    if realtime_priority <= 0:
        return 'normal'
    refused = []
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(realtime_priority))
        return f'SCHED_FIFO {realtime_priority}'
    except (AttributeError, OSError) as exc:
        refused.append(f'SCHED_FIFO: {getattr(exc, "strerror", None) or exc}')
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), FALLBACK_NICE)
        return f'nice {FALLBACK_NICE}'
    except (AttributeError, OSError) as exc:
        refused.append(f'nice: {getattr(exc, "strerror", None) or exc}')
    return 'normal (refused ' + '; '.join(refused) + ')'


def reset_thread_priority() -> str:
    """Return the calling thread to ``SCHED_OTHER``, nice 0 (always permitted when lowering)."""
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 0)
    except (AttributeError, OSError):
        pass  # raising a nice value back to 0 from below needs no privilege; other systems
    return 'normal'


def _time_msg(sample_index: int, fs_hz: float) -> Time:
    nanoseconds = int(round(sample_index * 1e9 / fs_hz))
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


class _Stats:
    """Counters shared by the stepping thread and the diagnostics timer (under a lock)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.blocks = 0
        self.overruns = 0
        self.resyncs = 0
        self.sim_seconds = 0.0
        self.step_seconds = 0.0
        self.last_lag_s = 0.0
        self.max_lag_s = 0.0
        self.window_blocks = 0
        self.window_overruns = 0
        self.window_resyncs = 0

    def take_window(self) -> dict[str, float]:
        with self.lock:
            window = {'blocks': self.window_blocks, 'overruns': self.window_overruns,
                      'resyncs': self.window_resyncs, 'sim_seconds': self.sim_seconds,
                      'step_seconds': self.step_seconds, 'max_lag_s': self.max_lag_s,
                      'last_lag_s': self.last_lag_s, 'total_blocks': self.blocks,
                      'total_overruns': self.overruns, 'total_resyncs': self.resyncs}
            self.window_blocks = self.window_overruns = self.window_resyncs = 0
            self.sim_seconds = self.step_seconds = self.max_lag_s = 0.0
        return window


class RigNode(Node):
    """Virtual test rig: publishes sensor blocks, ground truth, /clock and /diagnostics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('rig', **kwargs)
        self._lock = threading.RLock()      # guards the simulator and the schedule
        self._stop = threading.Event()
        self._stats = _Stats()
        self._generation = 0                # bumped by reset: drops a block stepped before it
        self._reanchor = True
        self._wait_pending = True           # wait for subscribers before the next block
        self._waiting: str | None = None    # what the stepping thread is waiting for
        self._priority_demoted = False      # set on a resync: the thread runs flat out
        self._scheduling = 'normal'         # what the stepping thread got
        self._fault: str | None = None
        self._force_truth = True
        self._last_truth: dict[str, Any] | None = None
        self._last_truth_time = -math.inf
        self._params = SpecParameters(self, PARAMETERS + RIG_NODE_PARAMETERS,
                                      validate=RigSettings.from_values,
                                      apply=self._apply_settings)
        self._settings: RigSettings = self._params.state
        self._sim = RigSimulator(self._settings.config)
        self._columns = {s.name: [CHANNELS.index(c) for c in s.channels]
                         for s in SENSOR_STREAMS}
        self._sensor_publishers = {s.name: self.create_publisher(
            Float64MultiArray, s.topic, sensor_qos()) for s in SENSOR_STREAMS}
        self._truth_publisher = self.create_publisher(DiagnosticArray, GROUND_TRUTH_TOPIC,
                                                      ground_truth_qos())
        self._snapshot_publisher = self.create_publisher(Float64MultiArray,
                                                         ROTOR_SNAPSHOT_TOPIC, sensor_qos())
        self._clock_publisher = None
        self._set_clock_publishing(self._settings.publish_clock)
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray,
                                                            DIAGNOSTICS_TOPIC, 10)
        self._reset_service = self.create_service(Trigger, RESET_SERVICE, self.reset_callback)
        self._steady_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._diagnostics_timer = self._make_diagnostics_timer()
        self._window_start = (time.monotonic(), time.process_time())
        with self._lock:
            self._publish_truth_locked()
        self._thread = threading.Thread(target=self._run, name='rig_stepper', daemon=True)
        self._thread.start()
        cfg = self._settings.config
        self.get_logger().info(
            f'rig started: N_s={cfg.vane_count} vanes, N_d={cfg.blade_count} blades, '
            f'{cfg.speed_rpm:g} rpm, fs={cfg.sample_rate:g} Hz, '
            f'{self._settings.block_length} samples/block, '
            f'real_time_factor={self._settings.real_time_factor:g}')

    # ------------------------------------------------------------------ public
    @property
    def settings(self) -> RigSettings:
        """Return the settings in force."""
        return self._settings

    def shutdown(self) -> None:
        """Stop the stepping thread (called before the node is destroyed)."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)

    def reset_callback(self, request: Trigger.Request,
                       response: Trigger.Response) -> Trigger.Response:
        """Restart the simulation from t = 0 (same settings, same seed)."""
        with self._lock:
            self._sim.reset()
            self._generation += 1
            self._reanchor = True
            self._wait_pending = True
            self._priority_demoted = False
            self._fault = None
            self._publish_truth_locked()
        response.success = True
        response.message = 'rig reset: t = 0 s, sample index 0'
        self.get_logger().info(response.message)
        return response

    def diagnostics_callback(self) -> None:
        """Publish the pacing and model status on /diagnostics and the ground-truth heartbeat."""
        window = self._stats.take_window()
        now_wall, now_cpu = time.monotonic(), time.process_time()
        wall = max(now_wall - self._window_start[0], 1e-9)
        cpu = now_cpu - self._window_start[1]
        self._window_start = (now_wall, now_cpu)
        settings = self._settings
        with self._lock:
            truth = self._truth_now()
            fault = self._fault
        waiting = self._waiting
        target = settings.real_time_factor
        achieved = window['sim_seconds'] / wall
        block_wall_s = (settings.block_length / settings.config.sample_rate / target
                        if target > 0 else 0.0)
        level, message = DiagnosticStatus.OK, ''
        if fault:
            level, message = DiagnosticStatus.ERROR, f'simulation stopped: {fault}'
        elif waiting:
            message = f'not stepping yet: {waiting}'
        elif target > 0 and (window['overruns'] or window['resyncs']
                             or (window['blocks'] >= 3 and achieved < 0.9 * target)):
            level = DiagnosticStatus.WARN
            message = (f'cannot keep up: achieved RTF {achieved:.2f} < target {target:g}, '
                       f'max lag {1e3 * window["max_lag_s"]:.1f} ms, '
                       f'{window["overruns"]} overruns, {window["resyncs"]} resyncs')
        elif target > 0:
            message = f'running: achieved RTF {achieved:.2f} (target {target:g})'
        else:
            message = f'running as fast as possible: achieved RTF {achieved:.2f}'
        values = {
            'target_rtf': f'{target:g}',
            'achieved_rtf': f'{achieved:.4f}',
            'lag_ms': f'{1e3 * window["last_lag_s"]:.3f}',
            'max_lag_ms': f'{1e3 * window["max_lag_s"]:.3f}',
            'block_period_ms': f'{1e3 * block_wall_s:.3f}',
            'overruns': str(window['total_overruns']),
            'overruns_in_period': str(window['overruns']),
            'resyncs': str(window['total_resyncs']),
            'blocks_published': str(window['total_blocks']),
            'step_time_ms': (f'{1e3 * window["step_seconds"] / window["blocks"]:.4f}'
                             if window['blocks'] else '0'),
            'cpu_percent': f'{100.0 * cpu / wall:.2f}',
            'sim_time_s': f'{truth["time"]:.6f}',
            'sample_index': str(truth['sample_index']),
            'sample_rate_hz': f'{settings.config.sample_rate:g}',
            'block_length': str(settings.block_length),
            'speed_rpm': f'{truth["speed_rpm"]:g}',
            'crack_depth_ratio': f'{truth["crack_depth_ratio"]:g}',
            'crack_blades': str(truth['crack_blades']),
            'blade_count': str(truth['blade_count']),
            'vane_count': str(truth['vane_count']),
            'fault': fault or '',
            'waiting_for_subscribers': 'true' if waiting else 'false',
            'scheduling': self._scheduling,
        }
        fqn = self.get_fully_qualified_name()
        status = DiagnosticStatus(level=level, name=f'{fqn}: simulation', message=message,
                                  hardware_id=fqn,
                                  values=[KeyValue(key=k, value=v) for k, v in values.items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_publisher.publish(array)
        with self._lock:
            self._publish_truth_locked(truth)

    # ------------------------------------------------------------------ parameters
    def _apply_settings(self, old: RigSettings, new: RigSettings,
                        changed: frozenset[str]) -> None:
        """Take accepted settings into use at the next block (raises ConfigError to refuse)."""
        with self._lock:
            if new.config != old.config:
                try:
                    self._sim.apply(new.config)
                except ConfigError:
                    self._sim.apply(old.config)
                    raise
                self._fault = None
                if new.config.sample_rate != old.config.sample_rate:
                    self._reanchor = True
            if new.real_time_factor != old.real_time_factor:
                self._reanchor = True
            if (new.real_time_factor, new.realtime_priority) != (old.real_time_factor,
                                                                 old.realtime_priority):
                self._priority_demoted = False
            if new.publish_clock != old.publish_clock:
                self._set_clock_publishing(new.publish_clock)
            self._settings = new
            self._force_truth = True
        if new.diagnostics_period != old.diagnostics_period:
            self._diagnostics_timer.cancel()
            self.destroy_timer(self._diagnostics_timer)
            self._diagnostics_timer = self._make_diagnostics_timer()
        self.get_logger().info('parameters applied: ' + ', '.join(
            f'{name}={_value_of(new, name)!r}' for name in sorted(changed)))

    def _set_clock_publishing(self, enabled: bool) -> None:
        """Create or destroy the /clock publisher (a second rig must not publish /clock)."""
        with self._lock:
            if enabled and self._clock_publisher is None:
                self._clock_publisher = self.create_publisher(ClockMsg, CLOCK_TOPIC, 10)
            elif not enabled and self._clock_publisher is not None:
                self.destroy_publisher(self._clock_publisher)
                self._clock_publisher = None

    def _make_diagnostics_timer(self) -> Any:
        return self.create_timer(self._settings.diagnostics_period, self.diagnostics_callback,
                                 clock=self._steady_clock)

    # ------------------------------------------------------------------ ground truth
    def _truth_now(self) -> dict[str, Any]:
        truth = dict(self._sim.truth())
        truth['sample_index'] = self._sim.sample_index
        truth['scenario'] = self._sim.config.scenario
        return truth

    def _publish_truth_locked(self, truth: dict[str, Any] | None = None) -> None:
        if truth is None:
            truth = self._truth_now()
        stamp = _time_msg(truth['sample_index'], self._sim.config.sample_rate)
        self._truth_publisher.publish(truth_to_msg(truth, stamp,
                                                   self.get_fully_qualified_name()))
        self._last_truth = {k: v for k, v in truth.items() if k not in _RUNNING_TRUTH_KEYS}
        self._last_truth_time = truth['time']
        self._force_truth = False

    def _maybe_publish_truth_locked(self) -> None:
        truth = self._truth_now()
        current = {k: v for k, v in truth.items() if k not in _RUNNING_TRUTH_KEYS}
        last = self._last_truth or {}
        if self._force_truth or any(current.get(k) != last.get(k)
                                    for k in _DISCRETE_TRUTH_KEYS):
            self._publish_truth_locked(truth)
        elif current != last and (truth['time'] - self._last_truth_time >= TRUTH_MIN_INTERVAL_S
                                  or truth['time'] < self._last_truth_time):
            self._publish_truth_locked(truth)

    # ------------------------------------------------------------------ stepping thread
    def _wait_for_subscribers(self) -> bool:
        """Wait until each sensor publisher has ``wait_for_subscribers`` matches.

        Returns False if the node is stopping.  Logs every ``WAIT_LOG_PERIOD_S`` while it
        waits; after ``wait_for_subscribers_timeout`` (if > 0) it warns and goes on.
        """
        start = time.monotonic()
        next_log = start
        logger = self.get_logger()
        while not self._stop.is_set():
            settings = self._settings
            needed = settings.wait_for_subscribers
            counts = {s.topic: self._sensor_publishers[s.name].get_subscription_count()
                      for s in SENSOR_STREAMS}
            if needed <= 0 or min(counts.values()) >= needed:
                if needed > 0:
                    logger.info(f'{needed} matched subscription(s) on every sensor topic '
                                f'after {time.monotonic() - start:.2f} s: stepping starts')
                    if self._stop.wait(WAIT_SETTLE_S):
                        return False
                self._waiting = None
                return True
            have = ', '.join(f'{topic}: {count}' for topic, count in counts.items())
            self._waiting = (f'waiting for {needed} subscription(s) on every sensor topic '
                             f'(wait_for_subscribers), matched {have}')
            now = time.monotonic()
            timeout = settings.wait_for_subscribers_timeout
            if timeout > 0 and now - start >= timeout:
                logger.warning(f'{self._waiting} after {timeout:g} s '
                               '(wait_for_subscribers_timeout): stepping starts anyway')
                self._waiting = None
                return True
            if now >= next_log:
                logger.info(f'{self._waiting}; waited {now - start:.0f} s')
                next_log += WAIT_LOG_PERIOD_S
            self._stop.wait(WAIT_POLL_S)
        return False

    def _update_priority(self, wanted: int, current: int) -> int:
        """Give the stepping thread the scheduling ``wanted`` (0 = normal); return it."""
        if wanted == current:
            return current
        if wanted > 0:
            self._scheduling = raise_thread_priority(wanted)
        else:
            self._scheduling = reset_thread_priority()
        self.get_logger().info(f'stepping thread scheduling: {self._scheduling}')
        return wanted

    def _demote_priority(self, reason: str) -> None:
        """Run the stepping thread at normal priority until the next RTF change or reset."""
        with self._lock:
            if self._priority_demoted:
                return
            self._priority_demoted = True
            rtf = self._settings.real_time_factor
        self.get_logger().info(f'{reason} at real_time_factor={rtf:g}: back to normal '
                               'scheduling (until real_time_factor changes or a reset), so '
                               'that the subscribers get the CPU')

    def _run(self) -> None:
        anchor_wall, anchor_index = time.monotonic(), 0
        priority = 0
        busy_start = (time.monotonic(), time.thread_time())
        try:
            while not self._stop.is_set():
                with self._lock:
                    wait = self._wait_pending
                    self._wait_pending = False
                if wait:
                    if not self._wait_for_subscribers():
                        break
                    with self._lock:
                        self._reanchor = True
                now = (time.monotonic(), time.thread_time())
                if now[0] - busy_start[0] >= BUSY_WINDOW_S:
                    busy = (now[1] - busy_start[1]) / (now[0] - busy_start[0])
                    busy_start = now
                    if priority > 0 and busy > REALTIME_MAX_BUSY:
                        self._demote_priority(
                            f'stepping thread busy {100 * busy:.0f} % of the time')
                with self._lock:
                    settings = self._settings
                    demoted = self._priority_demoted
                priority = self._update_priority(
                    0 if demoted or settings.real_time_factor <= 0
                    else settings.realtime_priority, priority)
                with self._lock:
                    settings = self._settings
                    snapshots = []
                    if self._fault is not None or self._wait_pending:
                        block = None
                    else:
                        generation = self._generation
                        start_step = time.perf_counter()
                        try:
                            block, snapshots = step_with_snapshots(
                                self._sim, settings.block_length, settings.snapshot_interval)
                        except SimulationError as exc:
                            self._fault = str(exc)
                            self.get_logger().error(f'simulation stopped: {exc}')
                            block = None
                        step_s = time.perf_counter() - start_step
                    if block is not None:
                        rtf = settings.real_time_factor
                        fs = block.sample_rate
                        end_index = block.start_index + len(block.data)
                        if self._reanchor:
                            anchor_wall, anchor_index = time.monotonic(), block.start_index
                            self._reanchor = False
                if block is None:
                    if not self._wait_pending:
                        self._stop.wait(0.05)
                    continue
                messages = [(self._sensor_publishers[name], block_to_msg(
                    block.data[:, columns], block.start_index, 1.0 / fs,
                    stream.label, t0_s=block.t0))
                    for stream, (name, columns) in zip(SENSOR_STREAMS, self._columns.items())]
                messages += [(self._snapshot_publisher,
                              snapshot_to_msg(snapshot, index, 1.0 / fs))
                             for index, snapshot in snapshots]
                lag = 0.0
                if rtf > 0:
                    deadline = anchor_wall + (end_index - anchor_index) / fs / rtf
                    delay = deadline - time.monotonic()
                    if delay > 0 and self._stop.wait(delay):
                        break
                    lag = max(0.0, time.monotonic() - deadline)
                with self._lock:
                    if generation != self._generation:
                        continue  # stepped before a reset: drop it
                    for publisher, msg in messages:
                        publisher.publish(msg)
                    if self._clock_publisher is not None:
                        self._clock_publisher.publish(ClockMsg(clock=_time_msg(end_index, fs)))
                    self._maybe_publish_truth_locked()
                    block_wall_s = len(block.data) / fs / rtf if rtf > 0 else math.inf
                    resync = rtf > 0 and lag > max(0.5, 5 * block_wall_s)
                    if resync:
                        self._reanchor = True
                        if priority > 0:
                            self._demote_priority('the rig cannot keep up')
                self._record(len(block.data) / fs, step_s, lag, lag > block_wall_s, resync)
        except Exception as exc:  # noqa: B902 - the thread must not die silently
            if self._stop.is_set() or not self.context.ok():
                return  # shutting down: publishers are gone
            self._fault = f'{type(exc).__name__}: {exc}'
            self.get_logger().error(f'stepping thread stopped: {self._fault}')

    def _record(self, sim_s: float, step_s: float, lag_s: float, overrun: bool,
                resync: bool) -> None:
        stats = self._stats
        with stats.lock:
            stats.blocks += 1
            stats.window_blocks += 1
            stats.sim_seconds += sim_s
            stats.step_seconds += step_s
            stats.last_lag_s = lag_s
            stats.max_lag_s = max(stats.max_lag_s, lag_s)
            if overrun:
                stats.overruns += 1
                stats.window_overruns += 1
            if resync:
                stats.resyncs += 1
                stats.window_resyncs += 1


def _value_of(settings: RigSettings, name: str) -> Any:
    if hasattr(settings, name) and name != 'config':
        return getattr(settings, name)
    return settings.config.values[name]


def main(args: list[str] | None = None) -> None:
    """Run the rig node (console script ``rig_node``)."""
    raise SystemExit(run_node(RigNode, args))


if __name__ == '__main__':
    main()
