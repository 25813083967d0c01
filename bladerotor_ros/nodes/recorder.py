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
"""The recorder node: one rerun recording (.rrd) of a rig session, from its topics.

Node ``recorder`` (console script ``recorder_node``).  Subscribes (relative names, so that
it records the rig of its namespace):

* ``sensors/lateral``, ``sensors/torsion``, ``sensors/keyphasor`` (std_msgs/Float64MultiArray,
  sensor-data QoS): the rig's sample blocks, recorded at the full rate (one row of
  ``rig/sensors`` per sample); x, y also make the orbit, and until the first rotor snapshot
  the keyphasor angle, the torsion and x, y give the pose of the 3D rotor.
* ``ground_truth/rotor`` (std_msgs/Float64MultiArray, sensor-data QoS): the rig's rotor
  snapshots (true disk centre, angles, blade tip deflections), which drive the 3D rotor with
  its deflected blades, as the offline demo does.
* ``ground_truth/state`` (diagnostic_msgs/DiagnosticArray, transient local): speed, crack
  on/off and depth, vane and blade counts (these set the law's orders and the 3D rotor).
* ``monitor/spectrum/lateral``, ``monitor/spectrum/torsion`` (std_msgs/Float64MultiArray):
  the monitor's rolling order spectra;
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): the monitor's crack status (detector
  state, indicators in dB over the baseline, explanation), recorded as a state and, on each
  change, as a text event;
* ``monitor/crack_alarm`` (std_msgs/Bool, transient local): each change as an event.
* ``sensors/keyphasor_pulses`` (sensor-data QoS) with ``sensors/lateral``: the live Bode
  (1x amplitude and phase lag against the ``speed_rpm`` timeline) and polar views, each
  revolution's 1x vector once it is complete (:mod:`bladerotor_ros.recording.live`).
* ``sensors/btt_arrivals``, ``sensors/btt_opr`` (sensor-data QoS) and ``sensors/btt_config``
  (latched): each blade's tip deflection per revolution, against time, speed and revolution,
  from the stream (never ``ground_truth/btt``); ``monitor/btt_blades``: the monitor's
  per-blade results and the flagged blade.

Parameters (read once; see
:data:`~bladerotor_ros.wire.node_parameters.RECORDER_PARAMETERS`): ``rrd_path``, ``spawn_viewer``,
``connect_url``, ``serve_web``, ``web_port``, ``grpc_port``, ``recording_name``,
``raw_decimation``, ``bag_path``, ``rrd_split_s``, ``live_views`` (false: the live Bode,
polar and BTT topics are not subscribed).

With ``bag_path`` set the node also writes a rosbag2 MCAP bag of every topic of the session
(:mod:`.bag_recorder`; doc/recording.md, "ROS bags"); with ``bag_path``
and no rerun sink (``rrd_path`` empty, no viewer) it writes the bag only.

The timeline is the simulated time carried in the messages (block header ``t0_s``, truth
``time``, spectrum window end), so ``use_sim_time`` does not matter.  The callbacks only
decode (``bladerotor_ros.wire.blocks`` and its siblings) and hand the arrays to the
:class:`~bladerotor_ros.recording.Recorder`, which copies them into its batch buffers and
sends them to rerun every :data:`RRD_BATCH_S` of simulated time (1 s; the spectra, the
truth and the indicators every :data:`RRD_SERIES_BATCH_S`, 10 s), so the per-message cost
stays small at the rig's default 100 blocks a second.  The block topics are
subscribed raw (serialized bytes, decoded in place with ``numpy.frombuffer``): rclpy's
message objects cost more than the decoding (the live views' three topics 88 -> 64 ms CPU
per simulated s, ``bench_recording.py --topics``, doc/benchmarks.md).
Every ``rrd_split_s`` of simulated
time (120 s) the file is closed and the recording goes on in its next part
(``session.001.rrd``, ...), so that the memory stays flat over a long session: an open .rrd
holds an index entry per chunk (doc/recording.md, "Memory over a long session").  The
recording is closed (flushed, footer written) when the node shuts down, on SIGINT or
SIGTERM.  If rerun
is missing or the file cannot be written the node logs one error and keeps running without
a recording, so the rig and the monitor are never held up.

Every message is validated before use (:mod:`bladerotor_ros.wire.blocks`); a refused one, or
one whose recording raised, is dropped, logged (throttled) and counted per topic and
reason.  The recorder publishes ``/diagnostics`` (status ``<node>: recorder``) every
``DIAGNOSTICS_PERIOD_S`` s: message counts, gaps and the ``dropped.<topic>.<reason>``
counters; WARN while messages are being dropped or without a recording.
"""

from __future__ import annotations

import functools
import math
import time
from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from bladerotor_ros.common import child_status
from bladerotor_ros.common.diagnostic_keys import CRACK_STATUS_SUFFIX
from bladerotor_ros.model.config import PARAMETERS, RigConfig
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.recording import Recorder, RecordingError
from bladerotor_ros.recording.live import LiveViews
from bladerotor_ros.recording.session import SessionLog
from bladerotor_ros.wire.blocks import BlockMessage, MessageError, msg_to_block, msg_to_pulses
from bladerotor_ros.wire.btt import msg_to_arrivals, msg_to_config, msg_to_opr
from bladerotor_ros.wire.ground_truth import msg_to_snapshot, msg_to_truth
from bladerotor_ros.wire.monitor_outputs import (
    msg_to_btt_blades,
    msg_to_spectrum,
    parse_crack_status,
)
from bladerotor_ros.wire.node_parameters import RECORDER_PARAMETERS, RecorderSettings
from bladerotor_ros.wire.topics import (
    alarm_qos,
    BTT_ARRIVALS_TOPIC,
    BTT_BLADES_TOPIC,
    BTT_CONFIG_TOPIC,
    BTT_OPR_TOPIC,
    CRACK_ALARM_TOPIC,
    DIAGNOSTICS_TOPIC,
    ground_truth_qos,
    GROUND_TRUTH_TOPIC,
    KEYPHASOR_PULSES_TOPIC,
    latched_qos,
    ROTOR_SNAPSHOT_TOPIC,
    sensor_qos,
    SENSOR_STREAMS,
    SPECTRUM_TOPICS,
)

from .params import one_line, run_node

__all__ = ['RecorderNode', 'main', 'parse_crack_status']
#: Wall-clock period of the recorder's /diagnostics (s).
DIAGNOSTICS_PERIOD_S = 1.0
#: Simulated time per batch of samples, orbit and rotor (s), ``Recorder(batch_s=...)``: a
#: live viewer sees them up to about that late.
RRD_BATCH_S = 1.0
#: Simulated time per batch of spectra, truth and indicators (s), ``Recorder(series_batch_s=
#: ...)``: up to that late in a live viewer (states, events and alarms at once).  Every chunk
#: written costs ~2.5 kB of memory until the .rrd is closed (rerun's footer index); these
#: two give ~7 chunks per simulated second instead of ~56 (bench_recording.py --memory).
RRD_SERIES_BATCH_S = 10.0
#: Sample rates recorded: the rig's sample_rate range (Hz).
_MIN_FS_HZ, _MAX_FS_HZ = next((float(p.minimum), float(p.maximum)) for p in PARAMETERS
                              if p.name == 'sample_rate')


def _guarded(topic: str) -> Callable:
    """Decorate a callback: any exception drops the message, counted under ``topic``."""
    def wrap(callback: Callable) -> Callable:
        @functools.wraps(callback)
        def guarded(self: Any, *args: Any) -> None:
            node = getattr(self, 'node', self)
            try:
                callback(self, *args)
            except MessageError as exc:
                node.drop(topic if '{' not in topic else topic.format(*args), exc.reason,
                          str(exc))
            except Exception as exc:  # noqa: B902 - no message may stop the recorder
                node.drop(topic if '{' not in topic else topic.format(*args), 'record_error',
                          one_line(exc))
        return guarded
    return wrap


class RecorderNode(Node):
    """Record the rig's and the monitor's topics into one rerun recording."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('recorder', **kwargs)
        self._settings = self._declare_settings()
        self._recorder = self._open_recording()
        self._bag = self._open_bag()
        self._setup_key: tuple[int, int] | None = None
        self._expected: dict[str, int] = {}
        self.samples = {s.name: 0 for s in SENSOR_STREAMS}
        self.gaps = 0
        self.blocks = 0
        self.truths = 0
        self.snapshots = 0
        self.monitor_messages = 0
        self.last_time_s = 0.0
        self.drops: dict[str, dict[str, int]] = {}
        self._drops_reported = 0
        self._drop_logged: dict[tuple[str, str], float] = {}
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                            10)
        self._diagnostics_timer = self.create_timer(
            DIAGNOSTICS_PERIOD_S, self.diagnostics_callback,
            clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._monitor = _MonitorAdapter(self)
        self._truth_subscription = self.create_subscription(
            DiagnosticArray, GROUND_TRUTH_TOPIC, self.truth_callback, ground_truth_qos())
        self._snapshot_subscription = self.create_subscription(
            Float64MultiArray, ROTOR_SNAPSHOT_TOPIC, self.snapshot_callback, sensor_qos(50))
        self.live = None if self._recorder is None or not self._settings.live_views \
            else LiveViews(self._recorder)
        # raw: the serialized bytes, decoded in place (wire.blocks.msg_to_block); rclpy's
        # message objects cost more than the views' analysis (doc/benchmarks.md)
        self._live_subscriptions = [] if self.live is None else [
            self.create_subscription(Float64MultiArray, topic, callback, sensor_qos(100),
                                     raw=True)
            for topic, callback in ((KEYPHASOR_PULSES_TOPIC, self.pulses_callback),
                                    (BTT_ARRIVALS_TOPIC, self.btt_arrivals_callback),
                                    (BTT_OPR_TOPIC, self.btt_opr_callback))]
        self._live_subscriptions += [] if self.live is None else [
            self.create_subscription(DiagnosticArray, BTT_CONFIG_TOPIC,
                                     self.btt_config_callback, latched_qos()),
            self.create_subscription(Float64MultiArray, BTT_BLADES_TOPIC,
                                     self.btt_blades_callback, 10)]
        # last: a matched sensor subscription means the node is ready to spin (the demo
        # starts the rig when it sees it)
        self._sensor_subscriptions = [
            self.create_subscription(Float64MultiArray, stream.topic,
                                     self._sensor_callback_for(stream.name), sensor_qos(100),
                                     raw=True)
            for stream in SENSOR_STREAMS]

    # ------------------------------------------------------------------ set-up
    def _declare_settings(self) -> RecorderSettings:
        """Declare the read-only parameters; return their values as the typed table."""
        values = {}
        for spec in RECORDER_PARAMETERS:
            descriptor = ParameterDescriptor(
                description=spec.description + (f' ({spec.unit})' if spec.unit else ''),
                read_only=True)
            values[spec.name] = self.declare_parameter(spec.name, spec.default,
                                                       descriptor).value
        return RecorderSettings(values)

    def _open_recording(self) -> Any:
        s = self._settings
        if s.bag_path and not (s.rrd_path or s.spawn_viewer or s.connect_url or s.serve_web):
            return None  # a bag only
        try:
            rec = Recorder(rrd_path=s.rrd_path or None, spawn=s.spawn_viewer,
                           connect_url=s.connect_url or None, serve_web=s.serve_web,
                           web_port=s.web_port, grpc_port=s.grpc_port,
                           recording_name=s.recording_name or None,
                           raw_decimation=s.raw_decimation,
                           warn=self.get_logger().warning, rotor_from_samples=True,
                           batch_s=RRD_BATCH_S, series_batch_s=RRD_SERIES_BATCH_S,
                           split_s=s.rrd_split_s)
        except RecordingError as exc:
            self.get_logger().error(f'no recording, the session goes on without one: {exc}')
            return None
        where = s.rrd_path or 'viewer'
        if rec.split_s:
            where += f' (a new part every {rec.split_s:g} s of sim time)'
        if rec.web_url:
            where += f', web viewer {rec.web_url}'
        self.get_logger().info(f'recording to {where}')
        return rec

    def _open_bag(self) -> Any:
        path = self._settings.bag_path
        if not path:
            return None
        from bladerotor_ros.recording.bag import BagError

        from .bag_recorder import BagRecording
        try:
            bag = BagRecording(self, path)
        except BagError as exc:
            self.get_logger().error(f'no bag, the session goes on without one: {exc}')
            return None
        self.get_logger().info(f'recording a rosbag2 bag to {path} (at shutdown)')
        return bag

    @property
    def recorder(self) -> Any:
        """The :class:`~bladerotor_ros.recording.Recorder` (None without a recording)."""
        return self._recorder

    def shutdown(self) -> None:
        """Flush and close the recording and the bag (``run_node``, on SIGINT/SIGTERM)."""
        self._close_bag()
        rec, self._recorder = self._recorder, None
        if rec is None:
            return
        rec.close()  # sends the last batch: samples_logged is final after it
        child_status.report('recording_closed', **self._counts(),
                            samples_logged=rec.samples_logged, web_url=rec.web_url)
        counts = ' '.join(f'{k}={v}' for k, v in self.samples.items())
        text = (f'recording closed: {rec.samples_logged} samples ({counts}) in '
                f'{self.blocks} blocks, {self.gaps} gaps, {self.truths} ground-truth, '
                f'{self.snapshots} rotor snapshot and {self.monitor_messages} monitor messages')
        if self.context.ok():
            self.get_logger().info(text)
        else:  # the context is down (rclpy's signal handlers, outside a node process)
            print(f'[INFO] [recorder]: {text}', flush=True)

    def _close_bag(self) -> None:
        bag, self._bag = self._bag, None
        if bag is None:
            return
        from bladerotor_ros.recording.bag import BagError, describe_topics
        try:
            path = bag.close()
        except BagError as exc:  # after SIGINT/SIGTERM /rosout cannot be published: print
            print(f'[ERROR] [recorder]: {exc}', flush=True)
            return
        child_status.report('bag_closed', path=path, counts=bag.counts)
        print(f'[INFO] [recorder]: bag closed: {path} ({describe_topics(bag.counts)})',
              flush=True)

    def _counts(self) -> dict[str, Any]:
        out = {'blocks': self.blocks, 'samples': dict(self.samples), 'gaps': self.gaps,
               'truths': self.truths, 'snapshots': self.snapshots,
               'monitor_messages': self.monitor_messages}
        if self.live is not None:
            out.update(self.live.counts())
        return out

    def _ensure_setup(self, vane_count: int, blade_count: int) -> None:
        key = (int(vane_count), int(blade_count))
        if self._setup_key == key or self._recorder is None:
            return
        self._setup_key = key
        try:
            config = RigConfig({'vane_count': key[0], 'blade_count': key[1],
                                'crack_blades': [0]})
        except ConfigError as exc:
            self.get_logger().warning(f'ground truth refused for the 3D view: {exc}')
            return
        self._recorder.log_setup(config)

    # ------------------------------------------------------------------ callbacks
    def _sensor_callback_for(self, name: str) -> Callable[[BlockMessage], None]:
        def callback(msg: BlockMessage) -> None:
            self.sensor_callback(name, msg)
        return callback

    def drop(self, topic: str, reason: str, text: str) -> None:
        """Count a dropped message of ``topic`` under ``reason`` and log it (throttled)."""
        counts = self.drops.setdefault(topic, {})
        counts[reason] = counts.get(reason, 0) + 1
        now = time.monotonic()
        if now - self._drop_logged.get((topic, reason), -math.inf) >= 5.0:
            self._drop_logged[(topic, reason)] = now  # throttled per topic and reason
            self.get_logger().warning(f'{topic}: message dropped ({reason}, {counts[reason]} '
                                      f'so far): {text}')

    def diagnostics_callback(self) -> None:
        """Publish the recorder's status: counts, gaps, dropped messages per topic/reason."""
        total = sum(c for counts in self.drops.values() for c in counts.values())
        new, self._drops_reported = total - self._drops_reported, total
        level, message = DiagnosticStatus.OK, 'recording'
        if self._recorder is None and self._bag is None:
            level, message = DiagnosticStatus.WARN, 'no recording (see the log)'
        elif new:
            level, message = DiagnosticStatus.WARN, (
                f'{new} message(s) dropped since the last report; see dropped.* values')
        values = [('blocks', str(self.blocks)), ('gaps', str(self.gaps)),
                  ('truths', str(self.truths)), ('snapshots', str(self.snapshots)),
                  ('monitor_messages', str(self.monitor_messages)),
                  ('sim_time_s', f'{self.last_time_s:.6f}'), ('dropped_total', str(total))]
        if self._bag is not None:
            values.append(('bag_messages', str(sum(self._bag.counts.values()))))
        if self._recorder is not None and self._recorder.rrd_part_path:
            values.append(('rrd_part', self._recorder.rrd_part_path))
        values += [(f'samples.{k}', str(v)) for k, v in self.samples.items()]
        if self.live is not None:   # the live views: BTT blocks, revolutions, 1x vectors
            counts = self.live.counts()
            values += [(f'live.{k}', str(counts[k])) for k in (
                'btt_blocks', 'btt_revolutions', 'btt_results', 'one_x_vectors')]
            values.append(('live.btt_lost_blocks', str(self.live.btt_lost_blocks)))
        values += [(f'dropped.{topic}.{reason}', str(count))
                   for topic, counts in self.drops.items()
                   for reason, count in sorted(counts.items())]
        fqn = self.get_fully_qualified_name()
        status = DiagnosticStatus(level=level, name=f'{fqn}: recorder', message=message,
                                  hardware_id=fqn,
                                  values=[KeyValue(key=k, value=v) for k, v in values])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_publisher.publish(array)

    @_guarded('sensors/{0}')
    def sensor_callback(self, stream: str, msg: BlockMessage) -> None:
        """Record one sample block of ``stream`` (lateral, torsion or keyphasor)."""
        view = msg_to_block(msg)
        if not _MIN_FS_HZ <= view.fs_hz <= _MAX_FS_HZ:
            raise MessageError('bad_sample_rate', f'sample rate {view.fs_hz:g} Hz outside the '
                               f"rig's range {_MIN_FS_HZ:g} .. {_MAX_FS_HZ:g} Hz")
        expected_channels = next(s.channels for s in SENSOR_STREAMS if s.name == stream)
        if view.channels != expected_channels:
            raise MessageError('wrong_channels', f'channels {view.channels}, expected '
                               f'{expected_channels}')
        n = view.sample_count
        expected = self._expected.get(stream)
        if expected is not None and view.start_index != expected:
            self.gaps += 1
        self._expected[stream] = view.start_index + n
        self.samples[stream] += n
        self.blocks += stream == 'keyphasor'
        if stream == 'keyphasor' and self.blocks % child_status.PROGRESS_EVERY_BLOCKS == 1:
            child_status.report('recording', **self._counts())
        self.last_time_s = view.t0_s + n * view.sample_period_s
        rec = self._recorder
        if rec is not None:
            rec.log_sensor_array(view.t0_s, view.fs_hz, view.samples, view.channels,
                                 start_index=view.start_index)
        if self.live is not None and stream == 'lateral':
            self.live.lateral(view.start_index, view.fs_hz, view.samples)

    @_guarded(KEYPHASOR_PULSES_TOPIC)
    def pulses_callback(self, msg: BlockMessage) -> None:
        """Join the keyphasor pulses of a block with its lateral block (live Bode, polar)."""
        index, times = msg_to_pulses(msg)
        if self.live is not None:
            self.live.pulses(index, times)

    @_guarded(BTT_ARRIVALS_TOPIC)
    def btt_arrivals_callback(self, msg: BlockMessage) -> None:
        """Join the BTT arrivals of a block with its OPR block (live tip deflections)."""
        index, times, probes = msg_to_arrivals(msg)
        if self.live is not None:
            self.live.btt_arrivals(index, times, probes)

    @_guarded(BTT_OPR_TOPIC)
    def btt_opr_callback(self, msg: BlockMessage) -> None:
        """Join the BTT OPR times of a block with its arrivals block."""
        index, times = msg_to_opr(msg)
        if self.live is not None:
            self.live.btt_opr(index, times)

    @_guarded(BTT_CONFIG_TOPIC)
    def btt_config_callback(self, msg: DiagnosticArray) -> None:
        """Set up (or restart) the live BTT analysis from the rig's latched configuration."""
        values = msg_to_config(msg)
        if self.live is not None and self.live.btt_config(values):
            self.get_logger().info(f"blade tip timing: {values['blade_count']} blades, "
                                   f"{len(values['probe_angles_rad'])} probes recorded")

    @_guarded(BTT_BLADES_TOPIC)
    def btt_blades_callback(self, msg: Float64MultiArray) -> None:
        """Record the monitor's per-blade BTT results of one window and the flagged blade."""
        result = msg_to_btt_blades(msg)
        self.monitor_messages += 1
        if self.live is not None:
            self.live.btt_blades(result)

    @_guarded(ROTOR_SNAPSHOT_TOPIC)
    def snapshot_callback(self, msg: Float64MultiArray) -> None:
        """Record a rotor snapshot of the rig (pose and blade tip deflections, 3D view)."""
        snapshot = msg_to_snapshot(msg)
        self.snapshots += 1
        if self._recorder is not None:
            self._recorder.log_rotor_snapshot(snapshot['time'], snapshot)

    @_guarded(GROUND_TRUTH_TOPIC)
    def truth_callback(self, msg: DiagnosticArray) -> None:
        """Record the rig's ground truth (speed, crack) and set up the law and the 3D view."""
        truth = msg_to_truth(msg)  # validated: numbers finite, counts integers
        self.truths += 1
        if 'vane_count' in truth and 'blade_count' in truth:
            self._ensure_setup(truth['vane_count'], truth['blade_count'])
        depth = float(truth.get('crack_depth_ratio', 0.0))
        blades = list(truth.get('crack_blades', []))
        if self._recorder is not None:
            self._recorder.log_truth(
                float(truth.get('time', 0.0)), speed_rpm=float(truth.get('speed_rpm', math.nan)),
                crack_depth_ratio=depth, crack_blades=blades,
                crack_open_fraction=truth.get('crack_open_fraction'),
                eccentricity=truth.get('eccentricity'))


class _MonitorAdapter:
    """Subscriptions to the monitor's topics: spectra, crack status on /diagnostics, alarm."""

    def __init__(self, node: RecorderNode) -> None:
        from std_msgs.msg import Bool

        self.node = node
        self._msg_to_spectrum = msg_to_spectrum
        self.log = SessionLog(node.recorder)
        self.alarm: bool | None = None
        self.subscriptions = [
            node.create_subscription(Float64MultiArray, topic, self.spectrum_callback, 10)
            for topic in SPECTRUM_TOPICS.values()]
        self.subscriptions.append(node.create_subscription(
            DiagnosticArray, DIAGNOSTICS_TOPIC, self.diagnostics_callback, 50))
        self.subscriptions.append(node.create_subscription(
            Bool, CRACK_ALARM_TOPIC, self.alarm_callback, alarm_qos()))

    @_guarded('monitor/spectrum')
    def spectrum_callback(self, msg: Float64MultiArray) -> None:
        """Record a rolling order spectrum (every channel of the message)."""
        spectrum = self._msg_to_spectrum(msg)
        self.node.monitor_messages += 1
        rec = self.node.recorder
        if rec is None:
            return
        for row, channel in enumerate(spectrum['channels']):
            rec.log_spectrum(spectrum['t_end_s'], channel, spectrum['orders'],
                             spectrum['amplitudes'][row])

    @_guarded(DIAGNOSTICS_TOPIC)
    def diagnostics_callback(self, msg: DiagnosticArray) -> None:
        """Record the monitor's crack status: detector state, indicators, transitions."""
        for status in msg.status:
            if not status.name.endswith(CRACK_STATUS_SUFFIX):
                continue
            crack = parse_crack_status(status)
            if crack is None:
                continue
            self.node.monitor_messages += 1
            self.log.recorder = self.node.recorder
            self.log.crack_status(crack)

    @_guarded('monitor/crack_alarm')
    def alarm_callback(self, msg: Any) -> None:
        """Record each change of the latched crack-alarm topic as an event."""
        on = bool(msg.data)
        if on == self.alarm:
            return
        self.alarm = on
        rec = self.node.recorder
        if rec is not None:
            rec.log_event(self.node.last_time_s, f'monitor/crack_alarm -> {str(on).lower()}',
                          level='ERROR' if on else 'INFO')


def main(args: list[str] | None = None) -> int:
    """Run the recorder node (console script ``recorder_node``)."""
    return run_node(RecorderNode, args, specs=RECORDER_PARAMETERS, prog='recorder_node',
                    summary="Records the rig's and the monitor's topics into one rerun "
                    'recording (.rrd); see doc/recording.md.')


if __name__ == '__main__':
    raise SystemExit(main())
