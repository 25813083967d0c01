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
* ``/clock`` (rosgraph_msgs/Clock): simulated time after each block (``publish_clock``).
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): achieved real-time factor, lag,
  overruns, simulated time and model state; WARN when the rig cannot keep up.
* Service ``~/reset`` (std_srvs/Trigger): restart from t = 0.

Parameters: every model setting of :data:`bladerotor_ros.config.PARAMETERS`, plus
:data:`RIG_NODE_PARAMETERS` (``real_time_factor``, ``block_rate``, ``publish_clock``,
``diagnostics_period``).  Changes take effect at the next block; a structural change
(blade count, ...) rebuilds the model; a refused value leaves the old one in force.

Stepping runs in its own thread, scheduled on the monotonic clock: block ``k`` is published
at ``anchor + (end index of k - anchor index) / fs / real_time_factor``, so the schedule does
not drift.  If the rig falls behind by more than ``max(0.5 s, 5 blocks)`` it re-anchors the
schedule (counted as a resync) and reports WARN on ``/diagnostics``.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from .params import config_from_values, run_node, SpecParameters, split_values
from ..config import ConfigError, PARAMETERS, ParameterSpec, RigConfig
from ..messages import (block_to_msg, CLOCK_TOPIC, DIAGNOSTICS_TOPIC, ground_truth_qos,
                        GROUND_TRUTH_TOPIC, RESET_SERVICE, sensor_qos, SENSOR_STREAMS,
                        truth_to_msg)
from ..simulation import CHANNELS, RigSimulator, SimulationError

__all__ = ['RIG_NODE_PARAMETERS', 'RigNode', 'RigSettings', 'main']

#: Node-level settings of the rig (not model settings; listed in config.NODE_ONLY_PARAMETERS).
RIG_NODE_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('real_time_factor', 1.0, float, 0.0, 1000.0, '',
                  'Pacing: simulated seconds per wall-clock second (1 = real time, '
                  '5 = five times faster, 0 = as fast as possible)', False, 'node'),
    ParameterSpec('block_rate', 100.0, float, 1.0, 10000.0, 'Hz',
                  'Sensor blocks per simulated second; a block holds '
                  'round(sample_rate / block_rate) samples', False, 'node'),
    ParameterSpec('publish_clock', True, bool, None, None, '',
                  'Publish /clock with the simulated time (false for a second rig in one '
                  'ROS graph)', False, 'node'),
    ParameterSpec('diagnostics_period', 1.0, float, 0.1, 60.0, 's',
                  'Wall-clock period of /diagnostics and of the ground-truth heartbeat',
                  False, 'node'),
)
#: Continuous ground-truth values are republished at most this often while they change (s).
TRUTH_MIN_INTERVAL_S = 0.1
#: Ground-truth keys whose change is published at once.
_DISCRETE_TRUTH_KEYS = ('crack_present', 'crack_blades', 'blade_count', 'vane_count', 'seed',
                        'mistuning')
#: Ground-truth keys that vary all the time and do not trigger a publication.
_RUNNING_TRUTH_KEYS = ('time', 'sample_index', 'crack_open_fraction')


@dataclasses.dataclass(frozen=True)
class RigSettings:
    """The validated settings of a rig node: the model config plus the node-level values."""

    config: RigConfig
    real_time_factor: float
    block_rate: float
    publish_clock: bool
    diagnostics_period: float

    @property
    def block_length(self) -> int:
        """Return the number of samples per block, ``round(sample_rate / block_rate)`` >= 1."""
        return max(1, int(round(self.config.sample_rate / self.block_rate)))

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> 'RigSettings':
        """Return settings from converted parameter values (raises ConfigError)."""
        _, node_values = split_values(values)
        return cls(config=config_from_values(values), **{
            spec.name: node_values.get(spec.name, spec.default) for spec in RIG_NODE_PARAMETERS})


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
        target = settings.real_time_factor
        achieved = window['sim_seconds'] / wall
        block_wall_s = (settings.block_length / settings.config.sample_rate / target
                        if target > 0 else 0.0)
        level, message = DiagnosticStatus.OK, ''
        if fault:
            level, message = DiagnosticStatus.ERROR, f'simulation stopped: {fault}'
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
    def _run(self) -> None:
        anchor_wall, anchor_index = time.monotonic(), 0
        try:
            while not self._stop.is_set():
                with self._lock:
                    settings = self._settings
                    if self._fault is not None:
                        block = None
                    else:
                        generation = self._generation
                        start_step = time.perf_counter()
                        try:
                            block = self._sim.step(settings.block_length)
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
                    self._stop.wait(0.05)
                    continue
                messages = [(self._sensor_publishers[name], block_to_msg(
                    block.data[:, columns], block.start_index, 1.0 / fs,
                    stream.label, t0_s=block.t0))
                    for stream, (name, columns) in zip(SENSOR_STREAMS, self._columns.items())]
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
