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
"""ROS tests of the monitor node: rig + monitor end to end, bad input, parameters.

Every test runs its nodes in child processes, in its own ROS_DOMAIN_ID (31-50), and waits
on matched publishers/subscriptions, never on plain sleeps for discovery.
"""

import math
import signal

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from ros_helpers import (
    NodeProcess,
    ros_context,
    running,
    set_parameters,
    spin_until,
    wait_for_subscriptions_matched,
)
from std_msgs.msg import Bool, Float64MultiArray, MultiArrayDimension

from bladerotor_ros.wire.blocks import block_to_msg
from bladerotor_ros.wire.monitor_outputs import msg_to_spectrum
from bladerotor_ros.wire.topics import (
    alarm_qos,
    CRACK_ALARM_TOPIC,
    GROUND_TRUTH_TOPIC,
    KEYPHASOR,
    LATERAL,
    sensor_qos,
    SPECTRUM_TOPICS,
    TORSION,
)

MONITOR = 'bladerotor_ros.nodes.monitor'
RIG = 'bladerotor_ros.nodes.rig'


def _crack_status(msg):
    for status in msg.status:
        if status.name.endswith(': crack') and status.hardware_id.endswith('monitor'):
            return status
    return None


def _shaft_words(message):
    """Return the shaft detector's part of the crack status message."""
    if message.startswith('blade tip timing: '):
        return message.split('; shaft: ', 1)[1]
    return message


def _channel_status(msg, channel):
    for status in msg.status:
        if status.name.endswith(f': channel {channel}'):
            return status
    return None


def _values(status):
    return {kv.key: kv.value for kv in status.values}


class _Probe:
    """Test-side node that records /diagnostics, alarms and spectra."""

    def __init__(self, ctx, name='probe'):
        self.node = rclpy.create_node(name, context=ctx)
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(self.node)
        self.crack = []          # monitor crack statuses
        self.diagnostics = []    # whole DiagnosticArrays from the monitor
        self.alarms = []
        self.spectra = {name: [] for name in SPECTRUM_TOPICS}
        self.subs = [
            self.node.create_subscription(DiagnosticArray, '/diagnostics', self._diag, 50),
            self.node.create_subscription(Bool, CRACK_ALARM_TOPIC,
                                          lambda m: self.alarms.append(m.data), alarm_qos()),
        ]
        self.spectrum_subs = [
            self.node.create_subscription(
                Float64MultiArray, topic,
                lambda m, n=name: self.spectra[n].append(msg_to_spectrum(m)), 50)
            for name, topic in SPECTRUM_TOPICS.items()]

    def _diag(self, msg):
        status = _crack_status(msg)
        if status is not None:
            self.crack.append(status)
            self.diagnostics.append(msg)

    def spin_until(self, predicate, timeout, what, process=None):
        spin_until(self.executor, predicate, timeout, what, process)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


def test_rig_and_monitor_flag_a_crack_injected_at_runtime():
    """End to end: rig and monitor in two processes, crack switched on at runtime."""
    domain = 31
    with ros_context(domain) as ctx:
        rig = NodeProcess.start(RIG, domain, params={
            'vane_count': 7, 'blade_count': 5, 'eccentricity': 1e-5, 'probe_noise_m': 1e-7,
            'mistuning': 0.02, 'real_time_factor': 2.0, 'diagnostics_period': 0.5,
            # the paper's full vane-wake pulse: the 0.3 crack's shaft lines within seconds (at
            # the realistic 10 % wake they change by 3-7 dB at 2900 rpm: test_detection)
            'aero_paper_pulse': True})
        monitor = NodeProcess.start(MONITOR, domain, params={
            'vane_count': 7, 'blade_count': 5, 'baseline_duration': 3.0,
            'diagnostics_period': 0.5})
        with running(rig), running(monitor):
            probe = _Probe(ctx)
            try:
                wait_for_subscriptions_matched(probe.executor, probe.subs, 30.0, monitor)
                # transient local: the current (off) state arrives without waiting for a change
                probe.spin_until(lambda: probe.alarms, 20.0, 'latched crack alarm', monitor)
                assert probe.alarms[-1] is False
                # baseline learned on the healthy (eccentric, noisy, mistuned) rig: no alarm
                probe.spin_until(
                    lambda: probe.crack and 'learning' not in probe.crack[-1].message
                    and _values(probe.crack[-1]).get('learning_baseline') == 'false',
                    40.0, 'end of baseline learning', monitor)
                # 2 s of healthy data analysed (simulated time of the assessments, not wall)
                learned_at = float(_values(probe.crack[-1])['time_s'])
                probe.spin_until(
                    lambda: float(_values(probe.crack[-1]).get('time_s', 0)) > learned_at + 2.0,
                    60.0, '2 s of healthy data analysed', monitor)
                assert all(s.level != DiagnosticStatus.ERROR for s in probe.crack), \
                    [s.message for s in probe.crack if s.level == DiagnosticStatus.ERROR]
                assert True not in probe.alarms
                # what the detector does and why, in words (steady speed: judging)
                healthy = _values(probe.crack[-1])
                assert healthy['judgement'] == 'judging', healthy
                assert healthy['judgement_reason'] == ('judging against the healthy baseline '
                                                       'learned at 2900 rpm')
                assert math.isclose(float(healthy['speed_rpm']), 2900.0, abs_tol=1.0)
                assert healthy['baseline_bands_rpm'] == '2900.0'
                # the monitor plays the condition-monitoring system: no ground truth for it
                assert probe.node.count_subscribers(GROUND_TRUTH_TOPIC) == 0
                results = set_parameters(probe.executor, probe.node, '/rig',
                                         {'crack_depth_ratio': 0.3}, process=rig)
                assert results[0].successful, results[0].reason
                probe.spin_until(lambda: True in probe.alarms, 30.0, 'crack alarm on the topic',
                                 monitor)
                # the shaft detector's own words (blade tip timing, also on this rig, may name
                # blade 0 first: its words then come first, the shaft's after '; shaft: ')
                probe.spin_until(
                    lambda: probe.crack[-1].level == DiagnosticStatus.ERROR
                    and 'crack suspected' in _shaft_words(probe.crack[-1].message), 30.0,
                    "crack ERROR on /diagnostics with the shaft detector's words", monitor)
                status = probe.crack[-1]
                shaft = _shaft_words(status.message)
                assert 'lcm(N_s, N_d)=35' in shaft or 'N_s' in shaft
                values = _values(status)
                assert values['crack_detected'] == 'true'
                # the alarm comes from two active orders, or from the joint test over all
                # crack lines (then no order needs to be active on its own)
                active = [a for a in values['active_orders'].split(',') if a]
                assert all(
                    a in ('lateral:6', 'lateral:8', 'lateral:13', 'torsion:7', 'torsion:14')
                    for a in active), active
                assert len(active) >= 2 or 'the crack lines changed together' in shaft
                # one status per channel plus the crack status
                names = {s.name.split(': ', 1)[1] for s in probe.diagnostics[-1].status}
                assert {'channel x', 'channel y', 'channel torsion_angle',
                        'channel torsion_rate', 'crack'} <= names
                # spectra are published with orders from the measured speed
                spec = probe.spectra['lateral'][-1]
                assert spec['channels'] == ('x', 'y')
                assert math.isclose(spec['mean_speed_rad_s'], 2900 * 2 * math.pi / 60,
                                    rel_tol=1e-3)
                # a late subscriber sees the current (on) state at once
                late = []
                sub = probe.node.create_subscription(Bool, CRACK_ALARM_TOPIC,
                                                     lambda m: late.append(m.data), alarm_qos())
                probe.spin_until(lambda: late, 20.0, 'latched alarm for a late subscriber')
                assert late[-1] is True
                probe.node.destroy_subscription(sub)
            finally:
                probe.close()
            code, log = monitor.stop(signal.SIGINT)
            assert code == 0, log
            assert 'Traceback' not in log, log
            assert 'crack alarm ON' in log, log


# ---------------------------------------------------------------------------- bad input
FS = 10000.0
SHAFT_HZ = 50.0
BLOCK = 500


def _synthetic(start, n):
    """Return sines at 6x (x), 8x (y), 7x (torsion) at constant speed, and the keyphasor."""
    t = (start + np.arange(n)) / FS
    theta = 2 * np.pi * SHAFT_HZ * t
    rng = np.random.default_rng(start)
    lateral = np.stack([1e-6 * np.sin(6 * theta) + 1e-8 * rng.standard_normal(n),
                        1e-6 * np.cos(8 * theta) + 1e-8 * rng.standard_normal(n)], 1)
    torsion = np.stack([1e-5 * np.sin(7 * theta), 7e-5 * np.cos(7 * theta)], 1)
    key = np.stack([np.mod(theta, 2 * np.pi), np.full(n, 2 * np.pi * SHAFT_HZ)], 1)
    return lateral, torsion, key


def _publish_block(pubs, start, n=BLOCK, lateral=None):
    lat, tor, key = _synthetic(start, n)
    if lateral is not None:
        lat = lateral
    pubs['lateral'].publish(block_to_msg(lat, start, 1 / FS, LATERAL.label))
    pubs['torsion'].publish(block_to_msg(tor, start, 1 / FS, TORSION.label))
    pubs['keyphasor'].publish(block_to_msg(key, start, 1 / FS, KEYPHASOR.label))


def test_a_runtime_speed_change_pauses_judgement_and_diagnostics_say_why():
    """A runtime speed change: paused while it ramps, the new speed learned, then judged.

    speed_rpm set on the running rig ramps at its speed_ramp_rate (50 rpm/s); the monitor's
    crack status on /diagnostics says what it does and why, in words.
    """
    domain = 46
    with ros_context(domain) as ctx:
        rig = NodeProcess.start(RIG, domain, params={
            'vane_count': 7, 'blade_count': 5, 'mistuning': 0.02, 'real_time_factor': 2.0,
            'diagnostics_period': 0.5})
        monitor = NodeProcess.start(MONITOR, domain, params={
            'vane_count': 7, 'blade_count': 5, 'baseline_duration': 3.0,
            'diagnostics_period': 0.2})
        with running(rig), running(monitor):
            probe = _Probe(ctx)

            def seen(start, mode, rpm=None):
                for status in probe.crack[start:]:
                    v = _values(status)
                    if v.get('judgement') == mode and (rpm is None or math.isclose(
                            float(v.get('baseline_speed_rpm') or 'nan'), rpm, abs_tol=2.0)):
                        return v, status
                return None

            try:
                wait_for_subscriptions_matched(probe.executor, probe.subs, 30.0, monitor)
                probe.spin_until(lambda: seen(0, 'judging', 2900.0), 60.0,
                                 'judging at 2900 rpm', monitor)
                start = len(probe.crack)
                results = set_parameters(probe.executor, probe.node, '/rig',
                                         {'speed_rpm': 3100.0}, process=rig)
                assert results[0].successful, results[0].reason
                probe.spin_until(lambda: seen(start, 'paused'), 30.0, 'paused', monitor)
                values, status = seen(start, 'paused')
                assert values['judgement_reason'].startswith('speed changing at +'), values
                assert 'faster than transient_rate_rpm_s=10' in values['judgement_reason']
                assert status.message.startswith('judgement paused: speed changing')
                probe.spin_until(lambda: seen(start, 'learning', 3100.0), 30.0,
                                 'learning at 3100 rpm', monitor)
                values, _ = seen(start, 'learning', 3100.0)
                assert values['judgement_reason'].startswith(
                    'learning the healthy baseline at 3100 rpm'), values
                probe.spin_until(lambda: seen(start, 'judging', 3100.0), 60.0,
                                 'judging at 3100 rpm', monitor)
                values, _ = seen(start, 'judging', 3100.0)
                assert values['baseline_bands_rpm'] == '2900.0,3100.0', values
                assert math.isclose(float(values['speed_rpm']), 3100.0, abs_tol=2.0)
                assert all(s.level != DiagnosticStatus.ERROR for s in probe.crack), \
                    [s.message for s in probe.crack if s.level == DiagnosticStatus.ERROR]
                assert True not in probe.alarms
            finally:
                probe.close()


def test_gaps_nan_and_malformed_messages_neither_crash_nor_span_a_gap():
    domain = 32
    with ros_context(domain) as ctx:
        monitor = NodeProcess.start(MONITOR, domain, params={
            'baseline_duration': 0.5, 'diagnostics_period': 0.2})
        with running(monitor):
            probe = _Probe(ctx)
            try:
                pubs = {s.name: probe.node.create_publisher(Float64MultiArray, s.topic,
                                                            sensor_qos())
                        for s in (LATERAL, TORSION, KEYPHASOR)}
                wait_for_subscriptions_matched(probe.executor, probe.spectrum_subs + probe.subs,
                                               30.0, monitor)
                probe.spin_until(lambda: all(p.get_subscription_count() > 0
                                             for p in pubs.values()), 30.0,
                                 'monitor subscribed to the sensor topics', monitor)

                def pace():
                    probe.executor.spin_once(timeout_sec=0.005)

                index = 0
                for _ in range(30):           # 1.5 s of data: several windows of 0.64 s
                    _publish_block(pubs, index)
                    index += BLOCK
                    pace()
                # a gap of 1234 samples
                gap_from = index
                index += 1234
                gap_to = index
                # NaN block, then malformed ones: wrong dims, wrong length, wrong label
                bad = np.full((BLOCK, 2), np.nan)
                _publish_block(pubs, index, lateral=bad)
                index += BLOCK
                nan_at = index - BLOCK
                wrong = Float64MultiArray()
                wrong.layout.dim = [MultiArrayDimension(label='sample', size=10, stride=20)]
                wrong.data = [0.0] * 5
                pubs['lateral'].publish(wrong)
                short = block_to_msg(np.zeros((10, 2)), index, 1 / FS, LATERAL.label)
                short.data = short.data[:-3]
                pubs['lateral'].publish(short)
                pubs['torsion'].publish(block_to_msg(np.zeros((10, 3)), index, 1 / FS,
                                                     'a[m],b[m],c[m]'))

                def counters(channel='x'):
                    if not probe.diagnostics:
                        return None
                    return _values(_channel_status(probe.diagnostics[-1], channel))

                def drops(topic):
                    """Return the input status' counters of ``topic``: reason -> count."""
                    status = next(s for s in probe.diagnostics[-1].status
                                  if s.name.endswith(': input'))
                    prefix = f'dropped.{topic}.'
                    return {k[len(prefix):]: int(v) for k, v in _values(status).items()
                            if k.startswith(prefix)}

                def malformed(counts):
                    return sum(v for k, v in counts.items() if k not in (
                        'non_finite', 'wrong_channels', 'unmatched', 'keyphasor_length'))

                # counted before more data comes: the sensor QoS keeps the last 50 messages of
                # a topic, and a monitor behind on a loaded machine would lose these for them
                probe.spin_until(lambda: counters()
                                 and drops(LATERAL.topic).get('non_finite', 0) >= 1
                                 and malformed(drops(LATERAL.topic)) >= 2
                                 and drops(TORSION.topic).get('wrong_channels', 0) >= 1
                                 and int(counters()['dropped']) >= 3
                                 and int(counters('torsion_angle')['dropped']) >= 1,
                                 20.0,
                                 'drop counters on /diagnostics', monitor)
                for _ in range(30):
                    _publish_block(pubs, index)
                    index += BLOCK
                    pace()
                probe.spin_until(
                    lambda: any(s['t_start_s'] * FS >= nan_at for s in probe.spectra['lateral']),
                    20.0, 'a lateral spectrum after the gap', monitor)
                probe.spin_until(lambda: int(counters()['gaps']) >= 1, 10.0,
                                 'the gap counted on /diagnostics', monitor)
                # the stream starts again at index 0 (a rig reset): the monitor follows
                restart_from = index
                before = len(probe.spectra['lateral'])
                for i in range(0, 30 * BLOCK, BLOCK):
                    _publish_block(pubs, i)
                    pace()
                probe.spin_until(
                    lambda: any(s['t_end_s'] * FS < restart_from
                                for s in probe.spectra['lateral'][before:]),
                    20.0, 'a spectrum after the restart', monitor)
                probe.spin_until(lambda: int(counters().get('restarts', 0)) >= 1, 10.0,
                                 'restart counted', monitor)
            finally:
                probe.close()
            assert monitor.alive(), monitor.log()
            for name, spectra in probe.spectra.items():
                for spectrum in spectra:
                    start, end = spectrum['t_start_s'] * FS, spectrum['t_end_s'] * FS
                    # no window spans the gap
                    assert not (start < gap_to and end > gap_from), (name, start, end)
                    if name == 'lateral':  # nor the lateral NaN block (dropped: a gap too)
                        assert not (start < nan_at + BLOCK and end > nan_at), (start, end)
            assert probe.spectra['torsion'], 'no torsion spectrum'
            # orders from the measured speed: the 6x line reads its amplitude
            lat = probe.spectra['lateral'][-1]
            bin6 = int(round(6 * lat['revolutions']))
            assert lat['orders'][bin6] == pytest.approx(6.0)
            assert lat['amplitudes'][0, bin6] == pytest.approx(1e-6, rel=0.01)
            code, log = monitor.stop(signal.SIGINT)
            assert code == 0, log
            assert 'Traceback' not in log, log
            assert 'NaN/inf dropped' in log and 'malformed block dropped' in log, log


def test_monitor_on_sim_time_follows_the_rigs_clock():
    """With use_sim_time the monitor's /diagnostics period and stamps are simulated time."""
    domain = 34
    with ros_context(domain) as ctx:
        monitor = NodeProcess.start(MONITOR, domain, params={
            'use_sim_time': True, 'diagnostics_period': 0.5})
        rig = NodeProcess.start(RIG, domain, params={'real_time_factor': 5.0})
        with running(monitor), running(rig):
            probe = _Probe(ctx)
            try:
                probe.spin_until(lambda: len(probe.diagnostics) >= 8, 60.0,
                                 'eight /diagnostics from the monitor on sim time', monitor)
            finally:
                probe.close()
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                       for m in probe.diagnostics])
    assert np.all(stamps < 600.0), stamps  # simulated seconds since the rig started
    steps = np.diff(stamps)
    assert stamps[-1] > stamps[0] and np.all(steps >= 0), stamps
    # the cadence on simulated time is checked without load dependence by the next test


def test_monitor_diagnostics_timer_runs_on_simulated_time():
    """Simulated time driven by the test: one status per 60 s of it, whatever the wall time.

    The test publishes /clock itself, 600 s of simulated time in steps of 5 s, each step
    once the monitor's clock shows it.  A timer on simulated time fires 10 times; a
    wall-clock timer of 60 s would not fire at all in the few seconds this takes.
    """
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    from bladerotor_ros.nodes.monitor import MonitorNode
    with ros_context(35) as ctx:
        monitor = MonitorNode(context=ctx, parameter_overrides=[
            Parameter('use_sim_time', value=True), Parameter('diagnostics_period', value=60.0)])
        stamps: list = []
        monitor.diagnostics_callback = lambda: stamps.append(
            monitor.get_clock().now().nanoseconds * 1e-9)
        probe = _Probe(ctx)
        probe.executor.add_node(monitor)
        try:
            clock = probe.node.create_publisher(Clock, '/clock', 10)
            probe.spin_until(lambda: clock.get_subscription_count() > 0, 30.0,
                             'the monitor subscribed to /clock')
            for step in range(1, 121):
                t_ns = step * 5 * 10 ** 9
                msg = Clock()
                msg.clock.sec = t_ns // 10 ** 9

                def seen() -> bool:
                    clock.publish(msg)            # best effort, depth 1: send until it is seen
                    return monitor.get_clock().now().nanoseconds == t_ns
                probe.spin_until(seen, 30.0, f'the monitor at t={t_ns * 1e-9:g} s')
                for _ in range(5):                # let a due timer run
                    probe.executor.spin_once(timeout_sec=0.0)
        finally:
            probe.executor.remove_node(monitor)
            probe.close()
            monitor.destroy_node()
    np.testing.assert_allclose(stamps, 60.0 * np.arange(1, 11))


def test_parameters_are_validated_at_start_and_at_runtime():
    domain = 33
    with ros_context(domain) as ctx:
        bad = NodeProcess.start(MONITOR, domain, params={'window': 'triangle'})
        code, log = bad.wait(30.0)
        assert code == 2, log
        assert "window='triangle'" in log, log
        monitor = NodeProcess.start(MONITOR, domain)
        with running(monitor):
            probe = _Probe(ctx)
            try:
                wait_for_subscriptions_matched(probe.executor, probe.subs[1:], 30.0, monitor)
                results = set_parameters(probe.executor, probe.node, '/monitor',
                                         {'hop_revolutions': 64}, process=monitor)
                assert not results[0].successful
                assert 'hop_revolutions=64' in results[0].reason
                results = set_parameters(probe.executor, probe.node, '/monitor',
                                         {'baseline_file': '/nonexistent/base.json'},
                                         process=monitor)
                assert not results[0].successful
                assert 'baseline_file' in results[0].reason
                results = set_parameters(probe.executor, probe.node, '/monitor',
                                         {'snr_threshold_db': 15.0, 'vane_count': 5},
                                         process=monitor)
                assert all(r.successful for r in results), [r.reason for r in results]
            finally:
                probe.close()
            code, log = monitor.stop(signal.SIGTERM)
            assert code == 0, log
            assert 'structural change' in log, log
