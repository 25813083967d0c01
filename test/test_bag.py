# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Sessions as rosbag2 bags: recorded live, read back without ROS by two outside readers.

A short live session (rig with a crack scheduled early, monitor, recorder with ``bag_path``)
is recorded; the bag is read back by ``rosbags`` and by the MCAP reference reader ``mcap``
(message count per topic against what the recorder received, sensor values against what a
subscriber of the test received, the live alarm time); ``bladerotor replay`` then publishes
it into a fresh monitor in another domain, which must reach the same verdict with the same
alarm time (within one analysis hop).
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray
from mcap.reader import make_reader
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from ros_helpers import NodeProcess, ros_context, ros_env, running, spin_until
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
from std_msgs.msg import Float64MultiArray
import yaml

from bladerotor_ros.common.child_status import last_status, STATUS_FILE_ENV
from bladerotor_ros.recording.bag import BAG_QOS, BagError, BagTopic, BagWriter
from bladerotor_ros.wire.blocks import msg_to_block
from bladerotor_ros.wire.contract import CONTRACT, describe_qos, QOS_PROFILES
from bladerotor_ros.wire.monitor_outputs import parse_crack_status
from bladerotor_ros.wire.topics import LATERAL, sensor_qos

RIG = 'bladerotor_ros.nodes.rig'
MONITOR = 'bladerotor_ros.nodes.monitor'
RECORDER = 'bladerotor_ros.nodes.recorder'
SPEED_RPM = 2900.0
HOP_REVOLUTIONS = 8
#: One analysis hop of the monitor at the rig's speed (s).
HOP_S = HOP_REVOLUTIONS / (SPEED_RPM / 60.0)
CRACK_AT_S = 4.0
MONITOR_PARAMS = {'vane_count': 7, 'blade_count': 5, 'baseline_duration': 3.0,
                  'hop_revolutions': HOP_REVOLUTIONS, 'diagnostics_period': 0.05,
                  'use_sim_time': True}


def _is_monitor_crack(status) -> bool:
    return status.name.endswith(': crack') and status.hardware_id.endswith('monitor')


class _Watch:
    """Test-side node: the monitor's crack statuses and the lateral blocks received."""

    def __init__(self, context, lateral: bool = False) -> None:
        self.node = rclpy.create_node('bag_watch', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.crack = []
        self.blocks = {}
        self.gaps = {}    # the monitor's latest gap count per channel (its /diagnostics)
        self.gaps_at_alarm = None   # those counts when the first alarm came
        self.subs = [self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                                   self._on_diagnostics, 50)]
        if lateral:
            self.subs.append(self.node.create_subscription(
                Float64MultiArray, LATERAL.topic, self._on_lateral, sensor_qos(100)))

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if ': channel ' in status.name and status.hardware_id.endswith('monitor'):
                gaps = next((v.value for v in status.values if v.key == 'gaps'), None)
                if gaps is not None:
                    self.gaps[status.name] = int(gaps)
        for status in msg.status:
            crack = parse_crack_status(status) if _is_monitor_crack(status) else None
            if crack is not None:
                self.crack.append(crack)
                if crack.crack_detected and self.gaps_at_alarm is None:
                    self.gaps_at_alarm = dict(self.gaps)

    def _on_lateral(self, msg) -> None:
        view = msg_to_block(msg)
        self.blocks[view.start_index] = np.array(view.samples)

    def alarm_time(self) -> float | None:
        return next((c.time_s for c in self.crack if c.crack_detected), None)

    def spin_until(self, predicate, timeout, what, process=None) -> None:
        spin_until(self.executor, predicate, timeout, what, process)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def _record_live_session(tmp_path):
    """Run rig + monitor + recorder (bag only); return (bag, watch data, recorder status)."""
    bag = tmp_path / 'session_bag'
    status_path = tmp_path / 'recorder.status.jsonl'
    domain_id = 74
    with ros_context(domain_id) as context:
        watch = _Watch(context, lateral=True)
        recorder = NodeProcess.start(RECORDER, domain_id, params={
            'rrd_path': '', 'bag_path': str(bag)}, env={STATUS_FILE_ENV: str(status_path)})
        monitor = NodeProcess.start(MONITOR, domain_id, params=MONITOR_PARAMS)
        # monitor 1 + recorder 2 (its rerun and its bag subscriptions) on every sensor topic
        rig = NodeProcess.start(RIG, domain_id, params={
            'vane_count': 7, 'blade_count': 5, 'speed_rpm': SPEED_RPM, 'eccentricity': 1e-5,
            'probe_noise_m': 1e-7, 'mistuning': 0.02, 'real_time_factor': 1.0,
            'block_rate': 20.0, 'diagnostics_period': 0.5, 'wait_for_subscribers': 3,
            # the paper's full vane-wake pulse: a 0.3 crack's shaft lines within seconds
            # (at the realistic 10 % wake they change by 3-7 dB: test_detection)
            'aero_paper_pulse': True,
            'scenario': f'{CRACK_AT_S}: crack_depth_ratio=0; {CRACK_AT_S + 0.05}: '
                        'crack_depth_ratio=0.3'})
        try:
            with running(rig), running(monitor), running(recorder):
                watch.spin_until(lambda: watch.alarm_time() is not None, 120.0,
                                 'the live crack alarm', monitor)
                alarm = watch.alarm_time()
                watch.spin_until(lambda: watch.crack[-1].time_s > alarm + 1.0, 60.0,
                                 '1 s analysed after the alarm', monitor)
                for process in (rig, monitor):
                    code, log = process.stop(signal.SIGINT)
                    assert code == 0, log
                code, log = recorder.stop(signal.SIGINT)
                assert code == 0 and 'Traceback' not in log, log
                assert 'bag closed:' in log, log
        finally:
            watch.close()
    closed = last_status(status_path, 'bag_closed')
    assert closed is not None and closed['path'] == str(bag)
    return bag, watch, closed['counts']


@pytest.fixture(scope='module')
def live(tmp_path_factory):
    return _record_live_session(tmp_path_factory.mktemp('bag'))


def test_the_bag_is_rosbag2_mcap_read_by_rosbags_with_every_topic(live):
    bag, watch, counts = live
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', f'{bag.name}.mcap']
    assert not list(bag.parent.glob(f'.{bag.name}.*'))  # the temporary directory is gone
    store = get_typestore(Stores.ROS2_KILTED)
    read: dict[str, list] = {}
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['storage_identifier'] == 'mcap' and info['version'] == 9
    with Reader(bag) as reader:
        for connection, _, raw in reader.messages():
            read.setdefault(connection.topic, []).append(
                store.deserialize_cdr(raw, connection.msgtype))
        metadata_counts = {t: info.msgcount for t, info in reader.topics.items()}
        types = {t: info.msgtype for t, info in reader.topics.items()}
    topics = {('' if e.name.startswith('/') else '/') + e.name: e.type
              for e in CONTRACT if e.qos}
    assert types == topics
    # a second, independent reader (the MCAP reference library): a ROS 2 MCAP file, as
    # rosbag2's storage plugin writes it, with the same count per topic
    with open(bag / f'{bag.name}.mcap', 'rb') as f:
        mcap = make_reader(f)
        assert mcap.get_header().profile == 'ros2'
        summary = mcap.get_summary()
        channels = summary.channels.values()
        assert {c.message_encoding for c in channels} == {'cdr'}
        assert {summary.schemas[c.schema_id].encoding for c in channels} == {'ros2msg'}
        assert {c.topic: summary.schemas[c.schema_id].name for c in channels} == topics
        mcap_counts = {c.topic: summary.statistics.channel_message_counts.get(c.id, 0)
                       for c in channels}
    # every message the recorder received is in the bag, once
    assert mcap_counts == metadata_counts
    assert metadata_counts == counts == {t: len(read.get(t, [])) for t in topics}
    for topic in ('/sensors/lateral', '/sensors/torsion', '/sensors/keyphasor', '/clock',
                  '/diagnostics', '/ground_truth/state', '/monitor/spectrum/lateral',
                  '/monitor/crack_alarm'):
        assert counts[topic] > 0, (topic, counts)
    # the sensor values are those a subscriber received, bit for bit
    blocks = {int(m.data[0]): m.data[m.layout.data_offset:].reshape(-1, 2)
              for m in read['/sensors/lateral']}
    starts = sorted(blocks)  # the whole session, no block lost: contiguous from sample 0
    assert starts[0] == 0
    assert all(b == a + len(blocks[a]) for a, b in zip(starts, starts[1:]))
    common = sorted(set(blocks) & set(watch.blocks))
    assert len(common) >= 0.9 * len(watch.blocks) > 0
    for start in common:
        np.testing.assert_array_equal(blocks[start], watch.blocks[start])
    # the crack status of the live monitor is in the bag, alarm included
    recorded = [parse_crack_status(s) for m in read['/diagnostics'] for s in m.status
                if _is_monitor_crack(s)]
    first = next(c.time_s for c in recorded if c is not None and c.crack_detected)
    assert first == watch.alarm_time()
    assert read['/monitor/crack_alarm'][-1].data is True


def test_a_replayed_bag_gives_the_monitor_the_live_verdict_and_alarm_time(live):
    bag, live_watch, counts = live
    domain_id = 75
    with ros_context(domain_id) as context:
        watch = _Watch(context)
        monitor = NodeProcess.start(MONITOR, domain_id, params=MONITOR_PARAMS)
        replay = NodeProcess.start('bladerotor_ros.apps.cli', domain_id, use_ros_args=False,
                                   args=['replay', str(bag), '--real-time-factor', '1',
                                         '--wait-for-subscribers', '1'])
        try:
            with running(monitor), running(replay):
                code, log = replay.wait(180.0)
                assert code == 0, log
                # (or a gap in its input: then no alarm time to compare, see below)
                watch.spin_until(lambda: watch.alarm_time() is not None
                                 or any(watch.gaps.values()), 30.0,
                                 'the replayed crack alarm', monitor)
                code, mlog = monitor.stop(signal.SIGINT)
                assert code == 0, mlog
        finally:
            watch.close()
    # the rig's topics were replayed, every message of them; not the monitor's outputs
    line = next(x for x in log.splitlines() if x.startswith('replayed '))
    for topic in ('/sensors/lateral', '/sensors/keyphasor', '/clock', '/ground_truth/state'):
        assert f'{topic}={counts[topic]}' in line, line
    assert '/monitor/' not in line and '/diagnostics' not in line, line
    live_alarm, replay_alarm = live_watch.alarm_time(), watch.alarm_time()
    # The premise of an equal alarm time: both monitors analysed every block up to the
    # alarm.  The sensor topics are best effort, so a monitor starved of CPU loses blocks;
    # each gap restarts its analysis window (and the vector average), which delays the alarm
    # by tens of seconds on a loaded machine (seen: 8 gaps by 7 s, 287 by 58 s, 5 spectra
    # between, alarm at 59.7 s against 7.1 s by analyze on the same, bit-equal samples).
    # Say so rather than compare the alarm times.
    for name, watched in (('live', live_watch), ('replayed', watch)):
        gaps = watched.gaps if watched.gaps_at_alarm is None else watched.gaps_at_alarm
        assert gaps and not any(gaps.values()), (
            f'the {name} monitor lost blocks before its alarm (gaps per channel {gaps}): '
            f'its alarm time ({watched.alarm_time()}) is not comparable; machine too loaded')
    assert CRACK_AT_S < live_alarm
    assert math.isclose(replay_alarm, live_alarm, abs_tol=HOP_S), (replay_alarm, live_alarm)
    assert all(c.crack_detected for c in watch.crack if c.time_s >= replay_alarm + HOP_S)
    assert not any(c.crack_detected for c in watch.crack if c.time_s < CRACK_AT_S)


def test_bag_writer_is_atomic_and_refuses_a_taken_path(tmp_path):
    target = tmp_path / 'b'
    writer = BagWriter(target, [BagTopic('/clock', 'rosgraph_msgs/msg/Clock')])
    assert not target.exists()
    writer.abort()
    assert list(tmp_path.iterdir()) == []
    target.mkdir()
    with pytest.raises(BagError, match=r"^bag_path='.*/b' exists already"):
        BagWriter(target, [])
    with pytest.raises(BagError, match='does not exist'):
        BagWriter(tmp_path / 'no' / 'b', [])


def test_the_qos_a_bag_offers_is_the_contracts():
    """``ros2 bag play`` publishes with the offered QoS: the contract's profile of the topic."""
    for name, (reliability, durability, depth) in BAG_QOS.items():
        expected = (f"{reliability.lower().replace('_', ' ')}, "
                    f"{durability.lower().replace('_', ' ')}, keep last {depth}")
        assert describe_qos(QOS_PROFILES[name]()) == expected, name
    assert set(BAG_QOS) == {e.qos for e in CONTRACT if e.qos}


def test_replay_refuses_a_missing_bag_in_one_line(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'bladerotor_ros.apps.cli', 'replay',
                           str(tmp_path / 'none')], capture_output=True, text=True,
                          env=ros_env(75), timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1 and "bag='" in proc.stderr, proc.stderr
    assert proc.stdout == ''
