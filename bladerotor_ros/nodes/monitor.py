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
"""Condition-monitoring node ``monitor``: order spectra and law-aware crack detection.

Subscribes (sensor-data QoS, best effort) to the rig's block topics ``sensors/lateral``
(x, y), ``sensors/torsion`` (torsion_angle, torsion_rate) and ``sensors/keyphasor``
(shaft_angle, speed), joins each data block with the keyphasor block of the same sample
index, order-tracks it (:mod:`..spectral`) and runs the crack detector (:mod:`..detector`).
It never subscribes to the rig's ground truth.

Publishes

* ``monitor/spectrum/lateral`` and ``monitor/spectrum/torsion`` (std_msgs/Float64MultiArray):
  the latest order spectrum, rows ``(order, amplitude of each channel)``, see
  :func:`spectrum_to_msg`;
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): one status per channel and one crack
  status (OK/WARN/ERROR, indicator orders, amplitudes, dB over floor and baseline, and a
  one-line explanation in the paper's terms), every ``diagnostics_period`` and at once when
  the crack level changes;
* ``monitor/crack_alarm`` (std_msgs/Bool, reliable, transient local, depth 1): true while
  the crack alarm is on; late subscribers get the current state;
* ``monitor/btt_blades`` (std_msgs/Float64MultiArray): per-blade blade tip timing results,
  one message per window (:func:`~bladerotor_ros.wire.monitor_outputs.btt_blades_to_msg`),
  and the ``<node>: btt`` status on ``/diagnostics``, from ``sensors/btt_arrivals`` and
  ``sensors/btt_opr`` (sensor QoS, joined by ``start_index``) and the latched
  ``sensors/btt_config``, judged by :class:`~bladerotor_ros.analysis.btt_monitor.BttMonitor`.
  Without a BTT stream the status says so at level OK.  A speed sweep's resonance fit
  (0.1-0.2 CPU s, about 1 s on a loaded machine) runs in a helper process, its
  revolutions joined on a worker thread (:mod:`.ordered_worker`; the process started with the
  BTT analysis), instead of in the arrivals' callback; its result, and every BTT result behind
  it, is published in order once it is done (at the next BTT block, or within
  :data:`FIT_POLL_S`).

Every message is validated before use (:func:`~bladerotor_ros.wire.blocks.msg_to_block`); a
refused one is dropped, logged (throttled) and counted once, per topic and reason
(:class:`.drop_counts.DropCounts`), in the ``<node>: input`` status on ``/diagnostics``
(``dropped.<topic>.<reason>``), keyphasor blocks included; a channel status shows its
topic's total (``dropped``).  An exception of the analysis of one block is caught, counted
(``analysis_error``) and logged: no message stops the monitor.

Why this module is longer than ~600 lines: it is one concern, the monitor's ROS adapter
(topics in, statuses and alarm out); every computation is in ``analysis/`` (tracker,
detector, :class:`~bladerotor_ros.analysis.btt_monitor.BttMonitor`), the join buffers'
and drops' rules are here because they are the messages'.  Its shaft and BTT halves share
the crack alarm, the crack status and the parameters: apart, each would need the other's
state passed in.  A split along that seam (the BTT half, ~200 lines) is the one to make if
it grows.

Parameters: :data:`~bladerotor_ros.analysis.monitor_config.MONITOR_PARAMETERS` (validated by
``MonitorConfig``; a refused set-request keeps the old values).  Changing a structural one
(counts, window...), ``baseline_file`` or ``baseline_duration`` restarts the analysis and
learns (or loads) the baseline anew, from the data that comes next.
"""

from __future__ import annotations

import math
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from std_msgs.msg import Bool, Float64MultiArray

from bladerotor_ros.analysis.btt import BttConfig
from bladerotor_ros.analysis.btt_monitor import BttBladeResults, BttMonitor, SweepFit
from bladerotor_ros.analysis.btt_status import btt_status, crack_alarm, with_btt_crack
from bladerotor_ros.analysis.detector import CrackDetector
from bladerotor_ros.analysis.indicators import CrackAssessment
from bladerotor_ros.analysis.monitor_config import (
    CHANNEL_UNITS,
    make_btt_monitor,
    make_tracker,
    MONITOR_PARAMETERS,
    MonitorConfig,
)
from bladerotor_ros.analysis.spectral import OrderSpectrum, OrderTracker
from bladerotor_ros.common.diagnostic_keys import BTT_STATUS_SUFFIX, CRACK_STATUS_SUFFIX
from bladerotor_ros.common.units import rad_s_to_rpm
from bladerotor_ros.model.config import PARAMETERS
from bladerotor_ros.wire.blocks import MessageError, msg_to_block
from bladerotor_ros.wire.btt import msg_to_arrivals, msg_to_config, msg_to_opr
from bladerotor_ros.wire.monitor_outputs import (
    btt_blades_to_msg,
    spectrum_to_msg,
)
from bladerotor_ros.wire.topics import (
    alarm_qos,
    BTT_ARRIVALS_TOPIC,
    BTT_BLADES_TOPIC,
    BTT_CONFIG_TOPIC,
    BTT_OPR_TOPIC,
    CRACK_ALARM_TOPIC,
    DIAGNOSTICS_TOPIC,
    KEYPHASOR,
    latched_qos,
    LATERAL,
    sensor_qos,
    SensorStream,
    SPECTRUM_STREAMS,
    SPECTRUM_TOPICS,
    TORSION,
)

from .drop_counts import DropCounts, WARN_THROTTLE_S
from .ordered_worker import OrderedWorker, quiet_process_pool
from .params import one_line, run_node, SpecParameters

__all__ = ['MonitorNode', 'main']

#: Data streams analysed (each joined with the keyphasor stream).
ANALYSED_STREAMS: tuple[SensorStream, ...] = SPECTRUM_STREAMS
#: Blocks waiting for their keyphasor partner (or keyphasor blocks for theirs), per stream.
_JOIN_DEPTH = 64
#: Samples collected before one resampling call (s of data); bounds the per-block cost.
_CHUNK_S = 0.05
#: Sample rates analysed: the rig's sample_rate range (Hz).
_MIN_FS_HZ, _MAX_FS_HZ = next((float(p.minimum), float(p.maximum)) for p in PARAMETERS
                              if p.name == 'sample_rate')
#: Period of the check for finished sweep fits when no BTT block comes (s, steady clock):
#: a result is applied at the next BTT block (10 ms) or within this.
FIT_POLL_S = 0.05
#: How long :meth:`MonitorNode.shutdown` waits for a sweep fit running (s; one takes 0.1-0.2
#: s, about 1 s on a loaded machine); past it the helper process is killed.
FIT_JOIN_S = 2.0
_LEVELS = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN,
           'ERROR': DiagnosticStatus.ERROR}


class _StreamState:
    """Join buffer, tracker and counters of one analysed stream."""

    def __init__(self, stream: SensorStream) -> None:
        self.stream = stream
        self.tracker: OrderTracker | None = None
        self.fs_hz: float | None = None
        self.pending: dict[int, Any] = {}
        self.blocks = 0
        self.samples = 0
        self.dropped_reported = 0   # the topic's drop count at the last channel report
        self.last_block_wall: float | None = None
        self.last_index: int | None = None
        self.restarts = 0
        self.last_spectrum: OrderSpectrum | None = None
        self.spectra = 0


class MonitorNode(Node):
    """Crack monitor: order spectra of the rig's sensors, crack status on /diagnostics.

    Topics: subscribes ``sensors/lateral``, ``sensors/torsion``, ``sensors/keyphasor``;
    publishes ``monitor/spectrum/{lateral,torsion}``, ``/diagnostics``,
    ``monitor/crack_alarm``.  Parameters: ``MONITOR_PARAMETERS`` (see doc/monitor.md).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('monitor', **kwargs)
        self._params = SpecParameters(self, MONITOR_PARAMETERS,
                                      validate=lambda values: MonitorConfig(values),
                                      apply=self._apply_config)
        self._config: MonitorConfig = self._params.state
        self._streams = {s.name: _StreamState(s) for s in ANALYSED_STREAMS}
        self._keyphasor: dict[int, Any] = {}
        # topic -> reason -> count, every drop of every topic (the ``input`` status)
        self._drops = DropCounts([s.topic for s in ANALYSED_STREAMS + (KEYPHASOR,)]
                                 + [BTT_ARRIVALS_TOPIC, BTT_OPR_TOPIC],
                                 self.get_logger().warning)
        self._last_key_index: int | None = None
        self._detector = self._make_detector(self._config)
        self._assessment: CrackAssessment | None = None
        self._alarm_state: bool | None = None
        self._last_level = 'OK'
        self._fqn = self.get_fully_qualified_name()
        qos = sensor_qos(depth=100)  # 1 s of blocks: a loaded machine stalls a process
        # Each QoS event handler is one more entity in every executor wait (300 sensor
        # messages/s): keep only the incompatible-QoS warning of the subscriptions.
        sub_events = SubscriptionEventCallbacks(incompatible_qos=self._incompatible_qos_callback,
                                                use_default_callbacks=False)
        pub_events = PublisherEventCallbacks(use_default_callbacks=False)
        self._sensor_subscriptions = [
            self.create_subscription(Float64MultiArray, stream.topic, callback, qos,
                                     event_callbacks=sub_events)
            for stream, callback in ((LATERAL, self.lateral_callback),
                                     (TORSION, self.torsion_callback),
                                     (KEYPHASOR, self.keyphasor_callback))]
        self._spectrum_publishers = {
            name: self.create_publisher(Float64MultiArray, topic, 10, event_callbacks=pub_events)
            for name, topic in SPECTRUM_TOPICS.items()}
        self._diagnostics_publisher = self.create_publisher(
            DiagnosticArray, DIAGNOSTICS_TOPIC, 10, event_callbacks=pub_events)
        self._alarm_publisher = self.create_publisher(Bool, CRACK_ALARM_TOPIC, alarm_qos(),
                                                      event_callbacks=pub_events)
        self._publish_alarm(False)
        # blade tip timing: blocks joined by start_index, the analysis once the config is in
        self._btt: BttMonitor | None = None
        self._btt_layout: BttConfig | None = None
        self._btt_pending: dict[str, dict[int, Any]] = {BTT_ARRIVALS_TOPIC: {},
                                                        BTT_OPR_TOPIC: {}}
        self._btt_last_index: int | None = None
        self._btt_named: tuple[int, ...] = ()
        self._blocks_without_btt = 0    # keyphasor blocks since the last BTT block
        self._btt_subscriptions = [
            self.create_subscription(Float64MultiArray, topic, callback, qos,
                                     event_callbacks=sub_events)
            for topic, callback in ((BTT_ARRIVALS_TOPIC, self.btt_arrivals_callback),
                                    (BTT_OPR_TOPIC, self.btt_opr_callback))]
        self._btt_subscriptions.append(self.create_subscription(
            DiagnosticArray, BTT_CONFIG_TOPIC, self.btt_config_callback, latched_qos()))
        self._btt_publisher = self.create_publisher(Float64MultiArray, BTT_BLADES_TOPIC, 10,
                                                    event_callbacks=pub_events)
        # a sweep's resonance fit runs in a helper process (started with the BTT analysis),
        # its revolutions joined on a worker thread;
        # its result, and the results behind it, are applied in order on the executor's
        # thread: at the next BTT block or poll (the EventsExecutor has no guard conditions)
        self._btt_worker: OrderedWorker | None = None
        self._btt_poll: Any = None
        self._last_timer_stamp: Any = None
        self._diagnostics_timer = self.create_timer(self._config.diagnostics_period,
                                                    self._diagnostics_timer_callback)
        cfg = self._config
        self.get_logger().info(
            f'monitor started: N_s={cfg.vane_count}, N_d={cfg.blade_count}, window '
            f'{cfg.window_revolutions} rev ({cfg.window}), hop {cfg.hop_revolutions} rev, '
            f'baseline {cfg.baseline_mode} over '
            + (f'file {cfg.baseline_file}' if cfg.baseline_file
               else f'the first {cfg.baseline_duration:g} s') + '; indicators: '
            + ', '.join(sorted({f'{i.kind} {i.order}x' for i in self._detector.indicators},
                               key=lambda t: (t.split()[0], int(t.split()[1][:-1])))))

    # ------------------------------------------------------------------ configuration
    def _channels(self) -> tuple[str, ...]:
        return tuple(c for s in ANALYSED_STREAMS for c in s.channels)

    def _make_detector(self, config: MonitorConfig) -> CrackDetector:
        return CrackDetector(config, self._channels())

    def _apply_config(self, old: MonitorConfig, new: MonitorConfig,
                      changed: frozenset[str]) -> None:
        # structural includes baseline_file and baseline_duration: learn (or load) anew
        structural = new.structural_change(old)
        if structural:
            detector = self._make_detector(new)  # may raise ConfigError: refused, old kept
            self._detector = detector
            for state in self._streams.values():
                state.tracker = None
                state.last_spectrum = None
            self._assessment = None
            self._config = new
            self._restart_btt()
            self.get_logger().info(f'structural change of {sorted(changed)}: analysis and '
                                   'baseline restarted')
        else:
            self._detector.update_config(new)
        if 'diagnostics_period' in changed:
            self.destroy_timer(self._diagnostics_timer)
            self._diagnostics_timer = self.create_timer(new.diagnostics_period,
                                                        self._diagnostics_timer_callback)
        self._config = new

    # ------------------------------------------------------------------ callbacks
    def lateral_callback(self, msg: Float64MultiArray) -> None:
        """Decode a lateral block and analyse it once its keyphasor block is there."""
        self._data_block(self._streams[LATERAL.name], msg)

    def torsion_callback(self, msg: Float64MultiArray) -> None:
        """Decode a torsion block and analyse it once its keyphasor block is there."""
        self._data_block(self._streams[TORSION.name], msg)

    def keyphasor_callback(self, msg: Float64MultiArray) -> None:
        """Keep the keyphasor block and analyse the data blocks waiting for it."""
        block = self._decode(msg, KEYPHASOR)
        if block is None:
            return
        if not np.all((block.samples[:, 0] >= 0) & (block.samples[:, 0] < 2 * math.pi + 1e-9)):
            self._drops.drop(KEYPHASOR.topic, 'bad_value',
                             f'block at index {block.start_index} with a shaft angle '
                             'outside [0, 2*pi) dropped')
            return
        if self._last_key_index is not None and block.start_index < self._last_key_index:
            # the stream went back (rig reset): what is cached belongs to the old run; data
            # blocks of the new run up to this index may already be waiting
            self._keyphasor.clear()
            for state in self._streams.values():
                for index in [i for i in state.pending if i > block.start_index]:
                    del state.pending[index]
        self._last_key_index = block.start_index
        if self._btt is not None:
            self._blocks_without_btt += 1
        self._keyphasor[block.start_index] = block
        _trim(self._keyphasor)
        for state in self._streams.values():
            waiting = state.pending.pop(block.start_index, None)
            if waiting is not None:
                self._analyse(state, waiting, block)

    def _diagnostics_timer_callback(self) -> None:
        # On sim time a jump of /clock (the first message, a rig far ahead) makes the timer
        # catch up on every period it missed at one instant: publish once per instant.
        now = self.get_clock().now()
        if now != self._last_timer_stamp:
            self._last_timer_stamp = now
            self.diagnostics_callback()

    def diagnostics_callback(self) -> None:
        """Publish one status per channel and the crack status on /diagnostics."""
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = self._channel_statuses() + [self._crack_status(), self._btt_status(),
                                                 self._drops.input_status(self._fqn)]
        self._diagnostics_publisher.publish(msg)

    # ------------------------------------------------------------------ blade tip timing
    def btt_config_callback(self, msg: DiagnosticArray) -> None:
        """Set up (or, for a new layout, restart) the BTT analysis from the rig's config."""
        try:
            values = msg_to_config(msg)
            layout = BttConfig(probe_angles_rad=tuple(values['probe_angles_rad']),
                               tip_radius_m=float(values['tip_radius_m']),
                               blade_count=int(values['blade_count']))
        except (MessageError, ValueError) as exc:
            self._drops.drop(BTT_CONFIG_TOPIC, 'bad_value',
                             f'BTT configuration refused ({one_line(exc)})')
            return
        if layout != self._btt_layout:
            self._btt_layout = layout
            self._restart_btt()
            self.get_logger().info(
                f'blade tip timing: {layout.blade_count} blades, {layout.probe_count} probes; '
                f'baseline over {self._config.btt_baseline_revolutions} steady revolutions')

    def btt_arrivals_callback(self, msg: Float64MultiArray) -> None:
        """Keep a BTT arrivals block until its OPR block is there, then analyse both."""
        try:
            index, times, probes = msg_to_arrivals(msg)
        except (MessageError, ValueError, IndexError, TypeError) as exc:
            self._drops.drop(BTT_ARRIVALS_TOPIC, getattr(exc, 'reason', 'malformed'),
                             f'BTT arrivals dropped ({one_line(exc)})')
            return
        self._btt_block(BTT_ARRIVALS_TOPIC, index, (times, probes))

    def btt_opr_callback(self, msg: Float64MultiArray) -> None:
        """Keep a BTT OPR block until its arrivals block is there, then analyse both."""
        try:
            index, times = msg_to_opr(msg)
        except (MessageError, ValueError, IndexError, TypeError) as exc:
            self._drops.drop(BTT_OPR_TOPIC, getattr(exc, 'reason', 'malformed'),
                             f'BTT OPR block dropped ({one_line(exc)})')
            return
        self._btt_block(BTT_OPR_TOPIC, index, times)

    def shutdown(self) -> list[str]:
        """Stop the sweep-fit worker (before the node is destroyed); return a thread left.

        A fit running is waited for up to :data:`FIT_JOIN_S`; one not started is dropped.
        """
        return self._btt_worker.shutdown(FIT_JOIN_S) if self._btt_worker is not None else []

    def _restart_btt(self) -> None:
        self._btt_named = ()
        self._blocks_without_btt = 0
        if self._btt_worker is not None:
            self._btt_worker.discard()   # results of the old analysis are not applied
        if self._btt_layout is None:
            self._btt = None
            return
        self._btt = make_btt_monitor(self._config, self._btt_layout, defer_sweep_fits=True)
        if self._btt_worker is None:
            self._btt_worker = OrderedWorker(self._btt_deliver, None, name='monitor_btt_fit',
                                             helper_factory=quiet_process_pool)
            # started now, not at the first sweep: its start (seconds of imports) at a
            # sweep's end made the callbacks seconds late (bench_monitor_callbacks.py)
            self._btt_worker.helper()
            self._btt_poll = self.create_timer(FIT_POLL_S, self._drain_btt,
                                               clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _btt_block(self, topic: str, index: int, value: Any) -> None:
        self._drain_btt()   # a sweep's result, if its fit is done, goes before this block's
        if self._btt_last_index is not None and index < self._btt_last_index - _JOIN_DEPTH:
            # the stream went back (rig reset): the analysis starts again, baseline included
            for pending in self._btt_pending.values():
                pending.clear()
            self._btt_last_index = None
            self._restart_btt()
        pending = self._btt_pending[topic]
        pending[index] = value
        evicted = _trim(pending)
        if evicted:
            self._drops.add(topic, 'unmatched', evicted)
        other = self._btt_pending[BTT_OPR_TOPIC if topic == BTT_ARRIVALS_TOPIC
                                  else BTT_ARRIVALS_TOPIC]
        if index not in other:
            return
        arrivals = self._btt_pending[BTT_ARRIVALS_TOPIC].pop(index)
        opr = self._btt_pending[BTT_OPR_TOPIC].pop(index)
        if self._btt is None:
            return  # no configuration yet: nothing to place the arrivals with
        if self._btt_last_index is not None and index <= self._btt_last_index:
            self._drops.drop(topic, 'reordered', f'BTT block at index {index} after '
                             f'{self._btt_last_index} dropped')
            return
        self._btt_last_index = index
        self._blocks_without_btt = 0
        try:
            results = self._btt.push(arrivals[0], arrivals[1], opr)
        except Exception as exc:  # noqa: B902 - no message may stop the monitor
            self._restart_btt()
            self._drops.drop(topic, 'analysis_error',
                             f'BTT block at index {index} dropped, the analysis failed and '
                             f'restarts: {one_line(exc)}')
            return
        monitor = self._btt
        for item in results:
            if isinstance(item, SweepFit):
                # joined on the worker thread, fitted in the helper process
                self._btt_worker.submit((monitor, item), _fit_in_helper, item, self._btt_worker)
            else:
                self._btt_worker.put((monitor, None), item)

    def _drain_btt(self) -> None:
        if self._btt_worker is not None:
            self._btt_worker.drain()

    def _btt_deliver(self, token: tuple[BttMonitor, SweepFit | None], future: Any) -> None:
        """Apply (a sweep's fit) and publish one BTT result, in the order they were made."""
        monitor, job = token
        if monitor is not self._btt:
            return   # the analysis restarted since
        try:
            result = future.result() if job is None else monitor.apply_sweep(job,
                                                                             future.result())
        except Exception as exc:  # noqa: B902 - no message may stop the monitor
            self._restart_btt()
            self._drops.drop(BTT_ARRIVALS_TOPIC, 'analysis_error',
                             'the BTT sweep fit failed, the analysis restarts: '
                             f'{one_line(exc)}')
            return
        self._publish_btt(result)

    def _publish_btt(self, result: BttBladeResults) -> None:
        self._btt_publisher.publish(btt_blades_to_msg(result))
        named = self._btt.cracked_blades
        if result.phase == 'judging' and named != self._btt_named:
            self._btt_named = named
            log = self.get_logger().error if named else self.get_logger().info
            log(f'blade tip timing at t={result.time_s:.2f} s: {result.message}')
            self._update_alarm(result.time_s, self._btt.crack_words() or result.message)
            self.diagnostics_callback()

    def _btt_status(self) -> DiagnosticStatus:
        level, message, values = btt_status(self._btt,
                                            blocks_without_btt=self._blocks_without_btt)
        return DiagnosticStatus(level=_LEVELS[level], name=f'{self._fqn}{BTT_STATUS_SUFFIX}',
                                message=message, hardware_id=self._fqn,
                                values=[KeyValue(key=k, value=v) for k, v in values])

    def _incompatible_qos_callback(self, event: Any) -> None:
        self.get_logger().warning(
            f'a sensor publisher has an incompatible QoS (policy {event.last_policy_kind}); '
            'the monitor subscribes best effort (sensor-data QoS)',
            throttle_duration_sec=WARN_THROTTLE_S)

    # ------------------------------------------------------------------ internals
    def _decode(self, msg: Float64MultiArray, stream: SensorStream) -> Any:
        try:
            block = msg_to_block(msg)
        except MessageError as exc:
            if exc.reason == 'non_finite':
                self._drops.drop(stream.topic, exc.reason,
                                 f'block with NaN/inf dropped ({exc}); the analysis window '
                                 'restarts')
            else:
                self._drops.drop(stream.topic, exc.reason,
                                 f'malformed block dropped ({exc})')
            return None
        except (ValueError, IndexError, TypeError, OverflowError) as exc:
            self._drops.drop(stream.topic, 'malformed',
                             f'malformed block dropped ({one_line(exc)})')
            return None
        if block.channels != stream.channels:
            self._drops.drop(stream.topic, 'wrong_channels',
                             f'block with channels {block.channels} dropped, expected '
                             f'{stream.channels}')
            return None
        if not _MIN_FS_HZ <= block.fs_hz <= _MAX_FS_HZ:
            self._drops.drop(stream.topic, 'bad_sample_rate',
                             f'block with sample rate {block.fs_hz:g} Hz dropped (the '
                             f'rig\'s range is {_MIN_FS_HZ:g} .. {_MAX_FS_HZ:g} Hz)')
            return None
        if block.sample_count == 0:
            return None
        return block

    def _data_block(self, state: _StreamState, msg: Float64MultiArray) -> None:
        block = self._decode(msg, state.stream)
        if block is None:
            return
        state.last_block_wall = time.monotonic()
        if state.last_index is not None and block.start_index < state.last_index:
            # the stream went back (rig reset): drop what waits from the old run
            state.restarts += 1
            state.pending.clear()
            for index in [i for i in self._keyphasor if i > block.start_index]:
                del self._keyphasor[index]
        state.last_index = block.start_index
        key = self._keyphasor.get(block.start_index)
        if key is None:
            state.pending[block.start_index] = block
            evicted = _trim(state.pending)
            if evicted:
                self._drops.add(state.stream.topic, 'unmatched', evicted)
            return
        self._analyse(state, block, key)

    def _analyse(self, state: _StreamState, block: Any, key: Any) -> None:
        """Analyse a joined block; an exception of the analysis drops it (counted)."""
        if key.sample_count != block.sample_count:
            self._drops.drop(state.stream.topic, 'keyphasor_length',
                             f'block at index {block.start_index} has {block.sample_count} '
                             f'samples, its keyphasor block {key.sample_count}: dropped')
            return
        if abs(key.sample_period_s - block.sample_period_s) > 1e-9 * block.sample_period_s:
            self._drops.drop(state.stream.topic, 'keyphasor_period',
                             f'block at index {block.start_index}: sample period '
                             f'{block.sample_period_s!r} s, its keyphasor block '
                             f'{key.sample_period_s!r} s: dropped')
            return
        try:
            self._analyse_joined(state, block, key)
        except Exception as exc:  # noqa: B902 - no message may stop the monitor
            state.tracker = None  # start the analysis window afresh
            self._drops.drop(state.stream.topic, 'analysis_error',
                             f'block at index {block.start_index} dropped, the analysis failed: '
                             f'{one_line(exc)}')

    def _analyse_joined(self, state: _StreamState, block: Any, key: Any) -> None:
        fs = block.fs_hz
        if state.tracker is None or state.fs_hz is None or abs(fs - state.fs_hz) > 1e-9 * fs:
            state.tracker = make_tracker(self._config, len(state.stream.channels), fs,
                                         chunk_samples=max(1, int(round(_CHUNK_S * fs))))
            state.fs_hz = fs
        state.blocks += 1
        state.samples += block.sample_count
        angle = key.samples[:, 0]
        spectra = state.tracker.push(block.start_index, block.samples, angle)
        for spectrum in spectra:
            state.last_spectrum = spectrum
            state.spectra += 1
            self._assessment = self._detector.update(spectrum, state.stream.channels)
        if spectra:
            self._spectrum_publishers[state.stream.name].publish(spectrum_to_msg(
                spectra[-1], state.stream.channels, self._config.spectrum_max_order))
            self._on_assessment()

    def _on_assessment(self) -> None:
        a = self._assessment
        if a is None:
            return
        self._update_alarm(a.time_s, a.message)
        if a.level != self._last_level:
            self._last_level = a.level
            self.diagnostics_callback()

    def _update_alarm(self, time_s: float, why: str) -> None:
        """Publish the crack alarm when it changes: the shaft detector's or a BTT blade."""
        shaft = self._assessment is not None and self._assessment.crack_detected
        on = crack_alarm(shaft, self._btt)
        if on != self._alarm_state:
            self._publish_alarm(on)
            log = self.get_logger().error if on else self.get_logger().info
            log(f'crack alarm {"ON" if on else "off"} at t={time_s:.2f} s: {why}')

    def _publish_alarm(self, on: bool) -> None:
        self._alarm_state = on
        self._alarm_publisher.publish(Bool(data=bool(on)))

    def _channel_statuses(self) -> list[DiagnosticStatus]:
        out = []
        now = time.monotonic()
        for state in self._streams.values():
            dropped = self._drops.topic_total(state.stream.topic)
            out += [_channel_status(state, row, channel, dropped, now, self._config, self._fqn)
                    for row, channel in enumerate(state.stream.channels)]
            state.dropped_reported = dropped
        return out

    def _crack_status(self) -> DiagnosticStatus:
        a = self._assessment
        if a is None:
            level, message, values = 'OK', 'no spectrum yet', [('crack_detected', 'false')]
        else:
            level, message, values = a.level, a.message, list(a.key_values())
        level, message, values = with_btt_crack(level, message, values, self._btt)
        status = DiagnosticStatus(level=_LEVELS[level], message=message,
                                  values=[KeyValue(key=k, value=v) for k, v in values])
        status.name = f'{self._fqn}{CRACK_STATUS_SUFFIX}'
        status.hardware_id = self._fqn
        return status


def _channel_status(state: _StreamState, row: int, channel: str, dropped: int, now: float,
                    config: MonitorConfig, fqn: str) -> DiagnosticStatus:
    """Return the ``<fqn>: channel <channel>`` status of row ``row`` of a stream's spectra.

    ``dropped`` is the stream's topic's drop count (:meth:`.DropCounts.topic_total`), ``now``
    the monotonic time (s).
    """
    spectrum = state.last_spectrum
    values = [('blocks', str(state.blocks)), ('samples', str(state.samples)),
              ('spectra', str(state.spectra))]
    values.append(('dropped', str(dropped)))
    tracker = state.tracker
    if tracker is not None:
        values += [('gaps', str(tracker.gaps)), ('reorders', str(tracker.reorders)),
                   ('slow_blocks', str(tracker.slow_blocks)),
                   ('restarts', str(state.restarts))]
    if spectrum is not None:
        values += [
            ('spectrum_time_s', f'{spectrum.t_end_s:.3f}'),
            ('speed_rpm', f'{rad_s_to_rpm(spectrum.mean_speed_rad_s):.1f}'),
            ('unit', CHANNEL_UNITS[channel]),
            ('1x.amplitude', f'{spectrum.amplitude(row, 1):.4g}')]
        peak = int(np.argmax(spectrum.amplitudes[row, 1:])) + 1
        values.append(('peak.order', f'{spectrum.orders[peak]:.3f}'))
        values.append(('peak.amplitude', f'{spectrum.amplitudes[row, peak]:.4g}'))
    level, message = DiagnosticStatus.OK, 'order spectra up to date'
    new_drops = dropped - state.dropped_reported
    if state.last_block_wall is None:
        level, message = DiagnosticStatus.WARN, f'no data on {state.stream.topic}'
    elif now - state.last_block_wall > max(2.0, 2 * config.diagnostics_period):
        level, message = DiagnosticStatus.WARN, (
            f'no data on {state.stream.topic} for {now - state.last_block_wall:.1f} s')
    elif spectrum is None:
        level, message = DiagnosticStatus.WARN, (
            f'waiting for a full window of {config.window_revolutions} '
            'revolutions (shaft turning above min_speed_rad_s, no gap)')
    elif new_drops:
        level, message = DiagnosticStatus.WARN, (
            f'{new_drops} block(s) dropped since the last report '
            '(NaN/inf, layout, length); see the input status')
    return DiagnosticStatus(level=level, name=f'{fqn}: channel {channel}', message=message,
                            hardware_id=fqn,
                            values=[KeyValue(key=k, value=v) for k, v in values])


def _fit_in_helper(job: SweepFit, worker: OrderedWorker) -> Any:
    """Join a sweep's revolutions here (the worker thread) and fit them in the helper."""
    return job.fit(worker.helper())


def _trim(buffer: dict[int, Any]) -> int:
    """Drop the oldest entries beyond the join depth; return how many were dropped."""
    extra = len(buffer) - _JOIN_DEPTH
    if extra <= 0:
        return 0
    for index in sorted(buffer)[:extra]:
        del buffer[index]
    return extra


def main(args: list[str] | None = None) -> None:
    """Run the monitor node (console script ``monitor_node``)."""
    raise SystemExit(run_node(MonitorNode, args, specs=MONITOR_PARAMETERS, prog='monitor_node',
                              summary='Condition monitor: order spectra of the rig\'s sensor '
                              'blocks and law-aware crack detection on /diagnostics '
                              '(doc/monitor.md).'))


if __name__ == '__main__':
    main()
