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
"""The rig node end to end: the rig runs in a child process, the test subscribes over DDS.

Each test has its own ROS_DOMAIN_ID (11-30) with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and
waits for matched publishers, subscriptions and services (see ros_helpers.py).  No timing
assertions: the speed of the rig is measured by benchmarks/bench_rig_node.py.
"""

import math
import signal
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import numpy.testing as npt
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import (
    assert_clean_exit,
    ASYNCHRONOUS,
    call_service,
    get_parameters,
    NodeProcess,
    RIG_MODULE,
    rig_session,
    ros_context,
    running,
    set_parameters,
    spin_until,
    START_TIMEOUT,
    wait_for_subscriptions_matched,
    write_params,
)
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from bladerotor_ros.apps import cli
from bladerotor_ros.model.laws import order_law
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.model.simulation import RigSimulator
from bladerotor_ros.wire.blocks import msg_to_block
from bladerotor_ros.wire.ground_truth import msg_to_snapshot, msg_to_truth
from bladerotor_ros.wire.node_parameters import load_rig_yaml as load_yaml
from bladerotor_ros.wire.topics import ground_truth_qos, LATERAL, SENSOR_STREAMS


# ---------------------------------------------------------------------- doc/topics.md's table only
def decode_per_table(msg: Float64MultiArray) -> dict:
    """Decode a block using nothing but the topic table of doc/topics.md (no helpers)."""
    offset = msg.layout.data_offset                       # 4
    n = msg.layout.dim[0].size                            # samples
    c = msg.layout.dim[1].size                            # channels
    data = np.asarray(msg.data, dtype=np.float64)
    entries = msg.layout.dim[1].label.split(',')          # 'x[m],y[m]'
    return {'start_index': int(data[0]), 't0_s': data[1], 'sample_period_s': data[2],
            'contract_version': int(data[3]),
            'names': [e.split('[')[0] for e in entries],
            'units': [e.split('[')[1].rstrip(']') for e in entries],
            'samples': data[offset:offset + n * c].reshape(n, c)}


TABLE = {  # topic -> (channel names, units), as in doc/topics.md
    '/sensors/lateral': (['x', 'y'], ['m', 'm']),
    '/sensors/torsion': (['torsion_angle', 'torsion_rate'], ['rad', 'rad/s']),
    '/sensors/keyphasor': (['shaft_angle', 'speed'], ['rad', 'rad/s']),
}
OFFLINE_KEYS = {'x': 'x', 'y': 'y', 'torsion_angle': 'torsion', 'torsion_rate': 'torsion_rate',
                'shaft_angle': 'shaft_angle', 'speed': 'speed'}


def test_table_subscriber_gets_gapless_blocks_equal_to_offline(tmp_path):
    """10 s of blocks, no gap, period 1/fs, data equal to `bladerotor simulate`."""
    duration_s = 10.0
    # real time: a best-effort transport drops blocks when the subscriber (this process)
    # gets too little CPU, as on a loaded machine at 5x; the rig's own stream has no gap
    params = write_params(tmp_path / 'rig.yaml', real_time_factor=1.0, probe_noise_m=1e-7,
                          seed=11, mistuning=0.01)
    fs = load_yaml(params).sample_rate
    total = int(round(duration_s * fs))
    received: dict[str, list] = {topic: [] for topic in TABLE}
    with rig_session(11, params_file=params) as (rig, node, executor):
        qos = QoSProfile(depth=2000, reliability=ReliabilityPolicy.BEST_EFFORT)
        subs = [node.create_subscription(Float64MultiArray, topic,
                                         lambda m, t=topic: received[t].append(
                                             decode_per_table(m)), qos)
                for topic in TABLE]
        wait_for_subscriptions_matched(executor, subs, START_TIMEOUT, rig)
        reset = node.create_client(Trigger, '/rig/reset')
        assert call_service(executor, reset, Trigger.Request(), 20.0, rig).success

        def after_reset(blocks: list) -> list:
            starts = [i for i, b in enumerate(blocks) if b['start_index'] == 0]
            return blocks[starts[-1]:] if starts else []

        def complete() -> bool:
            return all(sum(len(b['samples']) for b in after_reset(blocks)) >= total
                       for blocks in received.values())
        spin_until(executor, complete, 120.0, '10 s of blocks on every topic', rig)
        code, log = rig.stop(signal.SIGINT)
    assert_clean_exit(code, log)

    offline_npz = tmp_path / 'offline.npz'
    assert cli.main(['simulate', '--config', str(params), '--duration', str(duration_s),
                     '--settle', '0', '--out', str(offline_npz), '--quiet']) == 0
    offline = np.load(offline_npz)
    for topic, (names, units) in TABLE.items():
        blocks = after_reset(received[topic])
        index = [b['start_index'] for b in blocks]
        lengths = [len(b['samples']) for b in blocks]
        gaps = [(a, n, b) for a, n, b in zip(index, lengths, index[1:]) if a + n != b]
        assert not gaps, f'{topic}: gaps or reordering (start, length, next start) {gaps[:5]}'
        for b in blocks:
            assert b['names'] == names and b['units'] == units, topic
            assert b['sample_period_s'] == 1.0 / fs, topic
            assert b['t0_s'] == b['start_index'] / fs, topic
            assert b['contract_version'] == 5, topic  # doc/topics.md's Contract changes
        samples = np.concatenate([b['samples'] for b in blocks])[:total]
        for j, name in enumerate(names):
            expected = offline[OFFLINE_KEYS[name]][:total]
            scale = np.max(np.abs(expected))
            npt.assert_allclose(samples[:, j], expected, rtol=1e-9, atol=1e-12 * scale,
                                err_msg=f'{topic} channel {name} differs from offline')


def test_refused_parameters_keep_old_values_and_reset_restarts(tmp_path):
    params = write_params(tmp_path / 'rig.yaml', real_time_factor=2.0)
    config = load_yaml(params)
    truths: list = []
    blocks: list = []
    with rig_session(12, params_file=params) as (rig, node, executor):
        node.create_subscription(DiagnosticArray, '/ground_truth/state',
                                 lambda m: truths.append(msg_to_truth(m)), ground_truth_qos())
        sub = node.create_subscription(Float64MultiArray, '/' + LATERAL.topic,
                                       lambda m: blocks.append(msg_to_block(m).start_index),
                                       QoSProfile(depth=100,
                                                  reliability=ReliabilityPolicy.BEST_EFFORT))
        wait_for_subscriptions_matched(executor, [sub], START_TIMEOUT, rig)

        def refuse(name: str, value: Any) -> str:
            (result,) = set_parameters(executor, node, '/rig', {name: value}, process=rig)
            assert not result.successful, f'{name}={value!r} was accepted'
            return result.reason

        # plain out-of-range numbers: rclpy's descriptor check names the range
        reason = refuse('crack_depth_ratio', 1.5)
        assert 'crack_depth_ratio' in reason and '0.9' in reason, reason
        reason = refuse('blade_count', 100)
        assert 'blade_count' in reason and '64' in reason, reason
        # everything else: the ConfigError text, same as the CLI prints
        for name, value in (('crack_blades', [7]), ('speed_rpm', 'fast'),
                            ('crack_depth_ratio', 2), ('scenario', '10: speed=3')):
            with pytest.raises(ConfigError) as refused:
                config.replace(**{name: value})
            assert refuse(name, value) == str(refused.value)
        # accepted by RigConfig, refused by the simulator (crack too deep for the model)
        reason = refuse('crack_depth_ratio', 0.89)
        assert reason.startswith('crack_depth_ratio=0.89'), reason
        values = get_parameters(executor, node, '/rig',
                                ['crack_depth_ratio', 'crack_blades', 'speed_rpm', 'scenario'],
                                process=rig)
        assert values == {'crack_depth_ratio': 0.0, 'crack_blades': [0], 'speed_rpm': 2900.0,
                          'scenario': ''}
        # an integer for a float setting is accepted and stored as a double
        (result,) = set_parameters(executor, node, '/rig', {'speed_rpm': 3100}, process=rig)
        assert result.successful, result.reason
        assert get_parameters(executor, node, '/rig', ['speed_rpm'],
                              process=rig) == {'speed_rpm': 3100.0}
        spin_until(executor, lambda: truths and truths[-1]['speed_rpm'] == 3100.0, 20.0,
                   'ground truth with the new speed', rig)
        seen = len(blocks)
        spin_until(executor, lambda: len(blocks) > seen + 3, 20.0, 'blocks after refusals', rig)
        # a structural change rebuilds the model; time and sample index go on
        (result,) = set_parameters(executor, node, '/rig', {'blade_count': 6}, process=rig)
        assert result.successful, result.reason
        spin_until(executor, lambda: truths[-1]['blade_count'] == 6, 20.0,
                   'ground truth with 6 blades', rig)
        rebuilt_at = truths[-1]['sample_index']
        spin_until(executor, lambda: blocks[-1] > rebuilt_at, 20.0, 'blocks after rebuild', rig)
        assert rebuilt_at > 0 and blocks == sorted(blocks)
        # reset: the next blocks start again at sample index 0.  Taken before the reset: blocks
        # from 0 may arrive while the call is answered (the busy check's run 3 failed so)
        seen, before = len(blocks), blocks[-1]
        assert call_service(executor, node.create_client(Trigger, '/rig/reset'),
                            Trigger.Request(), 20.0, rig).success
        # time went back to 0 (the block at index 0 itself may be dropped: best effort)
        spin_until(executor, lambda: any(b < before for b in blocks[seen:]), 20.0,
                   'blocks from the start after the reset', rig)
        code, log = rig.stop(signal.SIGTERM)
    assert_clean_exit(code, log)
    assert 'parameters applied: speed_rpm=3100.0' in log


def order_amplitudes(x: np.ndarray, y: np.ndarray, fs_hz: float, rotation_hz: float,
                     orders: list[int]) -> dict[int, float]:
    """Return the whirl amplitude (m) at each order of the rotation frequency."""
    z = x + 1j * y
    window = np.hanning(len(z))
    spectrum = np.fft.fft(z * window) / window.sum()
    freqs = np.fft.fftfreq(len(z), 1.0 / fs_hz)
    return {o: max(abs(spectrum[np.argmin(abs(freqs - s * o * rotation_hz))]) for s in (1, -1))
            for o in orders}


def contiguous_run(blocks: list, first_index: int, count: int) -> np.ndarray | None:
    """Return ``count`` contiguous samples starting at a block >= first_index, if received."""
    blocks = sorted((b for b in blocks if b.start_index >= first_index),
                    key=lambda b: b.start_index)
    run: list = []
    for b in blocks:
        if run and b.start_index != run[-1].next_index:
            run = []
        run.append(b)
        if sum(r.sample_count for r in run) >= count:
            return np.concatenate([r.samples for r in run])[:count]
    return None


def test_crack_switched_on_at_runtime_shows_lateral_crack_orders(tmp_path):
    """N_s=7, N_d=5: a crack switched on by `ros2 param set` adds lateral 6x and 8x."""
    params = write_params(tmp_path / 'rig.yaml', real_time_factor=10.0, block_rate=10.0)
    config = load_yaml(params)
    law = order_law(config.vane_count, config.blade_count, max_order=20)
    assert {6, 8} <= set(law.lateral_crack) and 15 in law.lateral_aero
    fs, rotation_hz = config.sample_rate, config.omega / (2 * math.pi)
    count = int(fs)                                           # 1 s of samples
    blocks: list = []
    truths: list = []
    with rig_session(13, params_file=params) as (rig, node, executor):
        node.create_subscription(DiagnosticArray, '/ground_truth/state',
                                 lambda m: truths.append(msg_to_truth(m)), ground_truth_qos())
        sub = node.create_subscription(Float64MultiArray, '/sensors/lateral',
                                       lambda m: blocks.append(msg_to_block(m)),
                                       QoSProfile(depth=500,
                                                  reliability=ReliabilityPolicy.BEST_EFFORT))
        wait_for_subscriptions_matched(executor, [sub], START_TIMEOUT, rig)
        spin_until(executor, lambda: contiguous_run(blocks, 0, count) is not None, 60.0,
                   '1 s of healthy data', rig)
        healthy = contiguous_run(blocks, 0, count)
        (result,) = set_parameters(executor, node, '/rig', {'crack_depth_ratio': 0.4},
                                   process=rig)
        assert result.successful, result.reason
        spin_until(executor, lambda: truths and truths[-1]['crack_present'], 20.0,
                   'ground truth with the crack', rig)
        onset = truths[-1]['sample_index']
        after = onset + int(0.2 * fs)
        spin_until(executor, lambda: contiguous_run(blocks, after, count) is not None, 60.0,
                   '1 s of cracked data', rig)
        cracked = contiguous_run(blocks, after, count)
        code, log = rig.stop()
    assert_clean_exit(code, log)
    before = order_amplitudes(healthy[:, 0], healthy[:, 1], fs, rotation_hz, [6, 8, 15])
    now = order_amplitudes(cracked[:, 0], cracked[:, 1], fs, rotation_hz, [6, 8, 15])
    reference = before[15]                                    # aero order, present throughout
    assert reference > 0
    for order in (6, 8):
        assert before[order] < 1e-3 * reference, (order, before)
        assert now[order] > 0.1 * reference, (order, now)


def test_use_sim_time_node_follows_clock_at_rtf_0(tmp_path):
    """A use_sim_time node's clock is the rig's /clock; a YAML scenario runs on that time."""
    scenario = '0.5: crack_depth_ratio=0; 1.0: crack_depth_ratio=0.3'
    params = write_params(tmp_path / 'rig.yaml', real_time_factor=0.0, scenario=scenario)
    clocks: list = []
    truths: list = []
    keep_all = QoSProfile(depth=10000)
    with rig_session(14, params_file=params) as (rig, node, executor):
        follower = rclpy.create_node('follower', context=node.context, parameter_overrides=[
            Parameter('use_sim_time', value=True)])
        executor.add_node(follower)
        subs = [node.create_subscription(Clock, '/clock', lambda m: clocks.append(
            m.clock.sec * 10 ** 9 + m.clock.nanosec), keep_all)]
        truth_qos = ground_truth_qos()
        truth_qos.depth = 10000
        subs.append(node.create_subscription(DiagnosticArray, '/ground_truth/state',
                                             lambda m: truths.append(msg_to_truth(m)),
                                             truth_qos))
        wait_for_subscriptions_matched(executor, subs, START_TIMEOUT, rig)
        # restart at t = 0 so that the scenario runs while we listen
        assert call_service(executor, node.create_client(Trigger, '/rig/reset'),
                            Trigger.Request(), 20.0, rig).success
        reset_at = len(truths)
        spin_until(executor, lambda: len(truths) > reset_at and truths[-1]['time'] > 2.5, 60.0,
                   'ground truth at 2.5 s simulated time after the reset', rig)

        def follower_ns() -> int:
            return follower.get_clock().now().nanoseconds
        spin_until(executor, lambda: 2 * 10 ** 9 < follower_ns() < 50 * 10 ** 9, 20.0,
                   'the follower clock between 2 s and 50 s', rig)
        followed = follower_ns()
        assert follower.get_clock().ros_time_is_active
        spin_until(executor, lambda: clocks[-1] >= followed, 20.0, 'the same /clock', rig)
        code, log = rig.stop()
        follower.destroy_node()
    assert_clean_exit(code, log)
    restart = max(i for i in range(len(clocks)) if i == 0 or clocks[i] < clocks[i - 1])
    after_reset = clocks[restart:]
    assert followed in set(after_reset)     # the follower's time is a published /clock value
    assert np.all(np.diff(after_reset) > 0)
    truths = truths[reset_at:]
    assert truths[-1]['crack_depth_ratio'] == pytest.approx(0.3)
    assert truths[-1]['scenario'] == scenario
    assert all(t['crack_depth_ratio'] == 0 for t in truths if t['time'] <= 0.5)
    ramp = [t['crack_depth_ratio'] for t in truths if 0.55 < t['time'] < 0.95]
    assert ramp and all(0 < d < 0.3 for d in ramp), ramp


def test_two_rigs_in_namespaces_side_by_side(tmp_path):
    params = write_params(tmp_path / 'rig.yaml', real_time_factor=1.0)
    speeds: dict[str, list] = {'/rig1': [], '/rig2': []}
    with ros_context(15) as context:
        rig1 = NodeProcess.start(RIG_MODULE, 15, params_file=params,
                                 ros_args=['-r', '__ns:=/rig1'], params={'speed_rpm': 2900.0})
        rig2 = NodeProcess.start(RIG_MODULE, 15, params_file=params,
                                 ros_args=['-r', '__ns:=/rig2'],
                                 params={'speed_rpm': 3600.0, 'publish_clock': False})
        with running(rig1), running(rig2):
            node = rclpy.create_node('probe', context=context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.BEST_EFFORT)
            subs = [node.create_subscription(
                Float64MultiArray, f'{ns}/sensors/keyphasor',
                lambda m, ns=ns: speeds[ns].append(msg_to_block(m).channel('speed')[0]), qos)
                for ns in speeds]
            names: dict[str, int] = {}
            subs.append(node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: [
                names.__setitem__(s.name, names.get(s.name, 0) + 1) for s in m.status], 50))
            wait_for_subscriptions_matched(executor, subs, START_TIMEOUT, rig2)
            spin_until(executor, lambda: all(len(v) > 3 for v in speeds.values()), 30.0,
                       'blocks of both rigs', rig1)
            # each rig reports under its full name, as doc/topics.md says
            spin_until(executor, lambda: all(names.get(f'{ns}/rig: simulation', 0) >= 2
                                             for ns in speeds), 30.0,
                       '/diagnostics of both rigs', rig2)
            for ns in speeds:
                reset = node.create_client(Trigger, f'{ns}/rig/reset')
                assert call_service(executor, reset, Trigger.Request(), 20.0, rig1).success
            topics = dict(node.get_topic_names_and_types())
            assert node.count_publishers('/clock') == 1
            executor.shutdown()
            node.destroy_node()
            results = [rig1.stop(), rig2.stop()]
    for code, log in results:
        assert_clean_exit(code, log)
    for stream in SENSOR_STREAMS:
        assert f'/rig1/{stream.topic}' in topics and f'/rig2/{stream.topic}' in topics
    assert '/sensors/lateral' not in topics
    npt.assert_allclose(speeds['/rig1'], 2900.0 * 2 * math.pi / 60)
    npt.assert_allclose(speeds['/rig2'], 3600.0 * 2 * math.pi / 60)


@pytest.mark.parametrize('values, expected', [
    ({'crack_blades': [9]}, 'crack_blades=[9] is out of range'),
    ({'crack_depth_ratio': 1.5}, 'crack_depth_ratio'),
])
def test_refused_params_file_exits_2_with_one_line(tmp_path, values, expected):
    params = write_params(tmp_path / 'bad.yaml', **values)
    rig = NodeProcess.start(RIG_MODULE, 16, params_file=params)
    code, log = rig.wait(START_TIMEOUT)
    assert code == 2, log
    assert expected in log, log
    assert 'Traceback' not in log, log
    errors = [line for line in log.splitlines() if 'ERROR' in line]
    assert len(errors) == 1, log


def rig_diagnostics(node: Any, store: list, rig_name: str = '/rig') -> Any:
    """Subscribe to /diagnostics; append the rig's key values (plus 'level') to ``store``."""
    def callback(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.hardware_id == rig_name:
                values = {kv.key: kv.value for kv in status.values}
                values['level'] = status.level
                values['message'] = status.message
                store.append(values)
    return node.create_subscription(DiagnosticArray, '/diagnostics', callback, 50)


def test_wait_for_subscribers_gives_data_from_t0_and_snapshots_are_ground_truth():
    """The rig waits for its subscribers (at start and after a reset); snapshots are true."""
    config = load_yaml(ASYNCHRONOUS)
    fs = config.sample_rate
    diagnostics: list = []
    blocks: dict[str, list] = {s.name: [] for s in SENSOR_STREAMS}
    snapshots: list = []
    best_effort = QoSProfile(depth=500, reliability=ReliabilityPolicy.BEST_EFFORT)
    with rig_session(18, params_file=ASYNCHRONOUS, params={
            'wait_for_subscribers': 1, 'real_time_factor': 2.0, 'diagnostics_period': 0.2,
            'snapshot_rate': 25.0}) as (rig, node, executor):
        diag_sub = rig_diagnostics(node, diagnostics)
        wait_for_subscriptions_matched(executor, [diag_sub], START_TIMEOUT, rig)

        def waiting_reports() -> list:
            return [d for d in diagnostics if d['waiting_for_subscribers'] == 'true']
        spin_until(executor, lambda: len(waiting_reports()) >= 3, 20.0,
                   'three diagnostics while the rig waits', rig)
        assert all(d['sample_index'] == '0' and d['level'] == b'\x00'
                   for d in waiting_reports()), waiting_reports()
        assert 'not stepping yet' in waiting_reports()[-1]['message']
        # the rig has not stepped: subscribers created now get everything from t = 0
        subs = [node.create_subscription(Float64MultiArray, '/' + s.topic,
                                         lambda m, n=s.name: blocks[n].append(msg_to_block(m)),
                                         best_effort) for s in SENSOR_STREAMS]
        subs.append(node.create_subscription(Float64MultiArray, '/ground_truth/rotor',
                                             lambda m: snapshots.append(msg_to_snapshot(m)),
                                             best_effort))
        wait_for_subscriptions_matched(executor, subs, 20.0, rig)
        spin_until(executor, lambda: all(len(b) >= 20 for b in blocks.values())
                   and len(snapshots) >= 5, 30.0, 'blocks and snapshots', rig)
        for name, received in blocks.items():
            starts = [b.start_index for b in received]
            assert starts[0] == 0, f'{name}: first block starts at {starts[0]}'
            assert starts == [k * 100 for k in range(len(starts))], f'{name}: gap {starts}'
        # snapshots: every 400 samples (fs / 25 Hz), from t = 0, equal to the simulator's
        indices = [s['sample_index'] for s in snapshots]
        assert indices[:5] == [0, 400, 800, 1200, 1600], indices
        offline = RigSimulator(config)
        for snapshot in snapshots[:5]:
            offline.step(snapshot['sample_index'] - offline.sample_index)
            expected = offline.snapshot()
            assert snapshot['time'] == pytest.approx(snapshot['sample_index'] / fs)
            assert snapshot['blade_tip_deflection'].shape == (config.blade_count,)
            npt.assert_allclose(snapshot['blade_tip_deflection'],
                                expected['blade_tip_deflection'], rtol=1e-9, atol=1e-15)
            npt.assert_allclose(snapshot['disk_center'], expected['disk_center'],
                                rtol=1e-9, atol=1e-15)
            assert snapshot['shaft_angle'] == pytest.approx(expected['shaft_angle'], abs=1e-12)
            assert snapshot['torsion_angle'] == pytest.approx(expected['torsion_angle'],
                                                              rel=1e-9, abs=1e-15)
        assert np.max(np.abs([s['blade_tip_deflection'] for s in snapshots])) > 0
        # after a reset the rig waits again: ask for 2 subscriptions per topic, we have 1
        (result,) = set_parameters(executor, node, '/rig', {'wait_for_subscribers': 2},
                                   process=rig)
        assert result.successful, result.reason
        assert call_service(executor, node.create_client(Trigger, '/rig/reset'),
                            Trigger.Request(), 20.0, rig).success
        seen = len(diagnostics)
        spin_until(executor, lambda: len([d for d in diagnostics[seen:]
                                          if d['waiting_for_subscribers'] == 'true']) >= 2,
                   20.0, 'diagnostics while waiting after the reset', rig)
        assert [d['sample_index'] for d in diagnostics[seen:]
                if d['waiting_for_subscribers'] == 'true'][-2:] == ['0', '0']
        for stream in blocks.values():
            stream.clear()
        second = [node.create_subscription(Float64MultiArray, '/' + s.topic,
                                           lambda m: None, best_effort)
                  for s in SENSOR_STREAMS]
        wait_for_subscriptions_matched(executor, second, 20.0, rig)

        def new_run(b: list) -> list:
            starts = [x.start_index for x in b]
            return starts[starts.index(0):] if 0 in starts else []
        spin_until(executor, lambda: all(len(new_run(b)) >= 5 for b in blocks.values()) or any(
            len(b) >= 100 for b in blocks.values()), 30.0, 'blocks after the second reset', rig)
        for name, received in blocks.items():
            # blocks of the run before the reset may still wait in the probe's queue (a
            # loaded machine): the new run is what follows them, and it starts at 0
            starts = [b.start_index for b in received]
            assert 0 in starts, (name, starts)
            run = starts[starts.index(0):]
            assert run == [100 * k for k in range(len(run))], (name, starts)
        code, log = rig.stop()
    assert_clean_exit(code, log)
    assert 'waiting for 1 subscription(s) on every sensor topic' in log, log
    assert 'stepping starts' in log, log


def test_wait_timeout_and_snapshot_rate_at_runtime():
    """No subscriber: the rig starts after the timeout; snapshot_rate 0 is off, 10 Hz works."""
    diagnostics: list = []
    snapshots: list = []
    clocks: list = []
    with rig_session(19, params_file=ASYNCHRONOUS, params={
            'wait_for_subscribers': 1, 'wait_for_subscribers_timeout': 0.5,
            'snapshot_rate': 0.0, 'real_time_factor': 5.0,
            'diagnostics_period': 0.2}) as (rig, node, executor):
        subs = [rig_diagnostics(node, diagnostics),
                node.create_subscription(Float64MultiArray, '/ground_truth/rotor',
                                         lambda m: snapshots.append(msg_to_snapshot(m)),
                                         QoSProfile(depth=100,
                                                    reliability=ReliabilityPolicy.BEST_EFFORT)),
                node.create_subscription(Clock, '/clock', lambda m: clocks.append(
                    m.clock.sec + 1e-9 * m.clock.nanosec), 100)]
        wait_for_subscriptions_matched(executor, subs, START_TIMEOUT, rig)
        spin_until(executor, lambda: diagnostics and int(diagnostics[-1]['sample_index']) > 0,
                   20.0, 'stepping after the timeout', rig)
        start = clocks[-1] if clocks else 0.0
        spin_until(executor, lambda: clocks and clocks[-1] > start + 2.0, 20.0,
                   '2 s of simulated time', rig)
        assert snapshots == []                                   # snapshot_rate 0: off
        (result,) = set_parameters(executor, node, '/rig', {'snapshot_rate': 10.0},
                                   process=rig)
        assert result.successful, result.reason
        spin_until(executor, lambda: len(snapshots) >= 4, 20.0, 'snapshots at 10 Hz', rig)
        indices = [s['sample_index'] for s in snapshots]
        assert all(i % 1000 == 0 for i in indices), indices      # fs / 10 Hz
        assert set(np.diff(indices)) <= {1000, 2000}, indices   # best effort may drop one
        code, log = rig.stop()
    assert_clean_exit(code, log)
    assert 'stepping starts anyway' in log, log


# ---------------------------------------------------------------------- robustness (issue 11)


ALIAS_BOMB = 'a: &a ["x","x","x","x","x","x","x","x","x"]\n' + ''.join(
    f'{c}: &{c} [*{p},*{p},*{p},*{p},*{p},*{p},*{p},*{p},*{p}]\n'
    for p, c in zip('abcdefgh', 'bcdefghi'))


@pytest.mark.parametrize('content, expected', [
    (None, ': no such file'),
    ('a: [\n', "' is not valid YAML"),
    (ALIAS_BOMB, "' is not valid YAML: YAML anchors (&a) are not allowed"),
    ('# padding\n' * 200_000,
     "': 2000000 bytes is too large: allowed at most 1048576 bytes of YAML"),
    (b'rig:\n  ros__parameters: {speed_rpm: \xff\xfe}\n', "' is not UTF-8 text"),
], ids=['missing', 'broken', 'alias-bomb', 'too-large', 'binary'])
def test_missing_or_broken_params_file_exits_2_with_one_line(tmp_path, content, expected):
    """Checked before rcl reads it: one line naming the file, as the CLI's --config."""
    path = tmp_path / 'params.yaml'
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    rig = NodeProcess.start(RIG_MODULE, 21, params_file=path)
    code, log = rig.wait(START_TIMEOUT)
    assert code == 2, log
    assert log.strip().count('\n') == 0 and len(log) < 400, log      # one short line
    assert '--params-file' in log and str(path) in log and expected in log, log


@pytest.mark.parametrize('name, value, expected', [
    ('real_time_factor', 1e-300, 'real_time_factor=1e-300 is out of range: allowed 0'),
    ('snapshot_rate', 1e-300, 'snapshot_rate=1e-300 is out of range: allowed 0'),
    ('block_rate', 1.0, 'block_rate=1.0 is out of range for sample_rate=1e+06'),
    ('crack_depth_ratio', 1.5, 'crack_depth_ratio=1.5 is out of range: allowed 0 <= '
                               'crack_depth_ratio <= 0.9'),
    ('shaft_radius', 0.001, 'the mass matrix is numerically singular'),
])
def test_bad_start_up_value_is_one_line_naming_it_with_status_2(name, value, expected):
    # rcl reads 1e-300 (no dot) and any subnormal as a string: write 1.0e-300
    ros_args = ['-p', f'{name}:={value:.1e}' if value < 1e-200 else f'{name}:={value!r}']
    if name == 'block_rate':
        ros_args += ['-p', 'sample_rate:=1000000.0']   # 1e6 samples per block: over the limit
    if name == 'shaft_radius':                         # a 617 t disk on a 49 g shaft
        ros_args += ['-p', 'disk_outer_radius:=5.0', '-p', 'disk_thickness:=1.0',
                     '-p', 'shaft_length:=2.0', '-p', 'disk_position:=1.0']
    rig = NodeProcess.start(RIG_MODULE, 21, ros_args=ros_args)
    code, log = rig.wait(START_TIMEOUT)
    assert code == 2, log
    assert 'Traceback' not in log, log
    assert [line for line in log.splitlines() if line.strip()] == [
        line for line in log.splitlines() if expected in line], log


def test_in_range_values_that_break_the_model_are_refused_and_the_rig_runs_on():
    """Values inside the documented ranges either work or are refused; nothing kills the rig."""
    diagnostics: list = []
    blocks: list = []
    with rig_session(22, params={'real_time_factor': 5.0, 'diagnostics_period': 0.2}) as (
            rig, node, executor):
        sub = node.create_subscription(Float64MultiArray, '/sensors/lateral',
                                       lambda m: blocks.append(msg_to_block(m)),
                                       QoSProfile(depth=100,
                                                  reliability=ReliabilityPolicy.BEST_EFFORT))
        subs = [sub, rig_diagnostics(node, diagnostics)]
        wait_for_subscriptions_matched(executor, subs, START_TIMEOUT, rig)
        for name, value in (('crack_depth_ratio', 5e-324), ('real_time_factor', 5e-324),
                            ('snapshot_rate', 5e-324), ('disk_position', 5e-324),
                            ('crack_depth_ratio', 1e-20)):
            (result,) = set_parameters(executor, node, '/rig', {name: value}, process=rig)
            if result.successful:
                continue                    # accepted: then it must run, checked below
            assert result.reason.startswith(f'{name}={value!r}'), result.reason
        seen = len(blocks)
        spin_until(executor, lambda: len(blocks) > seen + 5, 30.0, 'blocks after the values',
                   rig)
        count = len(diagnostics)
        spin_until(executor, lambda: len(diagnostics) > count + 1, 30.0, 'diagnostics', rig)
        assert diagnostics[-1]['level'] != b'\x02', diagnostics[-1]
        assert all(np.isfinite(b.samples).all() for b in blocks)
        code, log = rig.stop()
    assert_clean_exit(code, log)


class _FaultySteps:
    """Patch RigSimulator.step: ``mode`` None (normal), 'raise' or 'nan'."""

    def __init__(self, monkeypatch: Any) -> None:
        self.mode: str | None = None
        original = RigSimulator.step

        def step(sim: RigSimulator, n: int) -> Any:
            if self.mode == 'raise':
                raise RuntimeError('injected fault')
            block = original(sim, n)
            if self.mode == 'nan' and n > 0:
                block.data[n // 2, 0] = math.nan
            return block
        monkeypatch.setattr(RigSimulator, 'step', step)


def test_a_fault_stops_the_stepping_as_error_until_reset_or_a_change_revives_it(monkeypatch):
    """Faults in the stepping thread: ERROR with the reason, no data, revived for real."""
    from bladerotor_ros.nodes.rig import RigNode
    faults = _FaultySteps(monkeypatch)
    diagnostics: list = []
    blocks: list = []
    with ros_context(23) as context:
        rig = RigNode(context=context, parameter_overrides=[
            Parameter('real_time_factor', value=5.0),
            Parameter('diagnostics_period', value=0.2)])
        node = rclpy.create_node('probe', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(rig)
        executor.add_node(node)
        try:
            subs = [node.create_subscription(Float64MultiArray, '/sensors/lateral',
                                             lambda m: blocks.append(msg_to_block(m)),
                                             QoSProfile(depth=500,
                                                        reliability=ReliabilityPolicy.BEST_EFFORT)),
                    rig_diagnostics(node, diagnostics)]
            wait_for_subscriptions_matched(executor, subs, START_TIMEOUT)
            spin_until(executor, lambda: len(blocks) > 3, 30.0, 'blocks')

            def level() -> bytes | None:
                return diagnostics[-1]['level'] if diagnostics else None

            def revived() -> bool:
                # OK, or WARN where a loaded machine cannot keep RTF 5; never the fault
                return level() in (b'\x00', b'\x01') and diagnostics[-1]['fault'] == ''

            def reports(count: int) -> None:
                start = len(diagnostics)
                spin_until(executor, lambda: len(diagnostics) >= start + count, 30.0,
                           f'{count} more /diagnostics')

            # an exception: ERROR with its one-line reason, and no more blocks
            faults.mode = 'raise'
            spin_until(executor, lambda: level() == b'\x02', 30.0, 'ERROR on /diagnostics')
            assert 'RuntimeError: injected fault' in diagnostics[-1]['message']
            assert diagnostics[-1]['fault'] == 'RuntimeError: injected fault'
            reports(2)
            stopped_at = len(blocks)
            reports(2)
            assert len(blocks) == stopped_at and level() == b'\x02'
            # a parameter change that cannot revive it is refused; still ERROR
            (result,) = set_parameters(executor, node, '/rig', {'speed_rpm': 3000.0})
            assert not result.successful and 'injected fault' in result.reason, result.reason
            reports(2)
            assert level() == b'\x02' and len(blocks) == stopped_at
            # a reset with the cause gone: stepping restarts from index 0, OK again
            faults.mode = None
            assert call_service(executor, node.create_client(Trigger, '/rig/reset'),
                                Trigger.Request(), 20.0).success
            last = blocks[stopped_at - 1].start_index
            spin_until(executor, lambda: any(b.start_index < last for b in blocks[stopped_at:]),
                       30.0, 'blocks from the start after the reset')
            spin_until(executor, revived, 30.0, 'the fault cleared after the reset')
            # a non-finite sample is a fault and is never published
            faults.mode = 'nan'
            spin_until(executor, lambda: level() == b'\x02', 30.0, 'ERROR on a NaN block')
            assert 'non-finite sample' in diagnostics[-1]['message'], diagnostics[-1]
            faults.mode = None
            reports(2)
            stopped_at = len(blocks)
            # an accepted parameter change revives the stepping (time goes on)
            (result,) = set_parameters(executor, node, '/rig', {'speed_rpm': 3000.0})
            assert result.successful, result.reason
            spin_until(executor, lambda: len(blocks) > stopped_at + 3, 30.0,
                       'blocks after the change')
            spin_until(executor, revived, 30.0, 'the fault cleared after the change')
            assert blocks[-1].start_index > 0
            assert all(np.isfinite(b.samples).all() for b in blocks)
        finally:
            rig.shutdown()
            executor.shutdown()
            node.destroy_node()
            rig.destroy_node()


def test_onset_truth_has_no_open_fraction_before_a_cracked_sample_and_kernel_is_warm():
    from bladerotor_ros.nodes.rig import RigNode
    truths: list = []
    with ros_context(24) as context:
        rig = RigNode(context=context, parameter_overrides=[
            Parameter('real_time_factor', value=0.0)])
        try:
            # warmed up in its own thread: the cracked model was stepped once there
            assert rig._kernel_ready.wait(START_TIMEOUT)
            assert rig._diagnostics.capacity_rtf > 0, rig._diagnostics.capacity_rtf
            config = rig.settings.config.replace(crack_depth_ratio=0.3)
            with rig._lock:
                rig._sim.apply(config)
                rig._open_fraction_known = False
                truth = rig._truth_now()
            assert truth['crack_present'] and truth['crack_open_fraction'] is None, truth
            truths.append(truth)
        finally:
            rig.shutdown()
            rig.destroy_node()
    sim = RigSimulator(config)
    assert sim.truth().crack_open_fraction is None or math.isnan(
        sim.truth().crack_open_fraction)                 # simulator: unknown, not 1.0
    sim.step(100)
    assert 0.0 <= sim.truth().crack_open_fraction < 1.0


def test_an_aliasing_configuration_is_a_warn_on_diagnostics():
    """sample_rate 100 Hz at 30000 rpm: every line aliases; the rig says so, and runs."""
    diagnostics: list = []
    with rig_session(25, params={'sample_rate': 100.0, 'speed_rpm': 30000.0,
                                 'block_rate': 10.0, 'real_time_factor': 5.0,
                                 'diagnostics_period': 0.2}) as (rig, node, executor):
        sub = rig_diagnostics(node, diagnostics)
        wait_for_subscriptions_matched(executor, [sub], START_TIMEOUT, rig)
        spin_until(executor, lambda: any('Nyquist' in d['message'] for d in diagnostics), 30.0,
                   'a WARN naming the Nyquist frequency', rig)
        warned = next(d for d in diagnostics if 'Nyquist' in d['message'])
        assert warned['level'] == b'\x01', warned
        code, log = rig.stop()
    assert code == 0, log
    assert '[WARN]' in log and 'configuration: sample_rate=100 Hz' in log, log


def test_an_orbit_larger_than_the_shaft_is_a_warn_on_diagnostics():
    """Probe noise of 1 mm on a 2 mm shaft: the published orbit is beyond the model's geometry."""
    diagnostics: list = []
    with rig_session(27, params={'shaft_radius': 2e-3, 'probe_noise_m': 1e-3,
                                 'probe_range_m': 1e-2, 'diagnostics_period': 0.2}) as (
            rig, node, executor):
        sub = rig_diagnostics(node, diagnostics)
        wait_for_subscriptions_matched(executor, [sub], START_TIMEOUT, rig)
        spin_until(executor, lambda: any('more than shaft_radius' in d['message']
                                         for d in diagnostics), 30.0,
                   'a WARN naming the orbit beyond the shaft', rig)
        warned = next(d for d in diagnostics if 'more than shaft_radius' in d['message'])
        assert warned['level'] == b'\x01', warned
        assert float(warned['peak_orbit_m']) > 2e-3, warned
        assert 'shaft_radius=0.002 m' in warned['config_warnings'], warned
        code, log = rig.stop()
    assert code == 0, log
    assert log.count('amplitude: the probe displacement reaches') == 1, log


def test_without_numba_the_rig_warns_at_start_up_that_it_cannot_keep_real_time():
    """NUMBA_DISABLE_JIT runs the crack kernel as plain Python, as without numba."""
    diagnostics: list = []
    with rig_session(24, env={'NUMBA_DISABLE_JIT': '1'}, params={
            'real_time_factor': 20.0, 'diagnostics_period': 0.2}) as (rig, node, executor):
        sub = rig_diagnostics(node, diagnostics)
        wait_for_subscriptions_matched(executor, [sub], START_TIMEOUT, rig)
        spin_until(executor, lambda: any('numba is disabled' in d['message']
                                         for d in diagnostics), 30.0, 'the warning', rig)
        warned = next(i for i, d in enumerate(diagnostics) if 'numba is disabled' in d['message'])
        spin_until(executor, lambda: len(diagnostics) >= warned + 3, 30.0, 'diagnostics', rig)
        # WARN from the warm-up on (the statuses before it may be OK: starting)
        assert all(d['level'] == b'\x01' for d in diagnostics[warned:]), diagnostics
        code, log = rig.stop()
    assert code == 0, log
    assert '[WARN]' in log and 'cannot keep real time with a crack' in log, log


def test_keyphasor_pulses_topic_gives_one_pulse_per_revolution_at_the_angle_wrap():
    """sensors/keyphasor_pulses: the jittered once-per-rev times, where shaft_angle wraps."""
    from bladerotor_ros.wire.blocks import msg_to_pulses
    from bladerotor_ros.wire.topics import KEYPHASOR, KEYPHASOR_PULSES_TOPIC
    pulses: list = []
    angle: dict[int, Any] = {}
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
    with rig_session(26, params={'real_time_factor': 2.0, 'keyphasor_jitter_s': 2e-6}) as (
            rig, node, executor):
        subs = [node.create_subscription(Float64MultiArray, KEYPHASOR_PULSES_TOPIC,
                                         lambda m: pulses.append(msg_to_pulses(m)), qos),
                node.create_subscription(Float64MultiArray, KEYPHASOR.topic, lambda m: angle.
                                         __setitem__(msg_to_block(m).start_index,
                                                     msg_to_block(m).samples[:, 0].copy()), qos)]
        wait_for_subscriptions_matched(executor, subs, START_TIMEOUT, rig)
        spin_until(executor, lambda: sum(len(t) for _, t in pulses) >= 60, 60.0,
                   '60 keyphasor pulses', rig)
        code, log = rig.stop()
    assert code == 0, log
    fs, rev_s = 10000.0, 60.0 / 2900.0
    times = np.concatenate([t for _, t in pulses])
    npt.assert_allclose(np.diff(times), rev_s, atol=2e-5)      # 2 us jitter: far below
    for start, t in pulses:
        assert np.all((t >= (start - 1) / fs - 1e-5) & (t < (start + 100) / fs + 1e-5)), (start, t)
    # where the angle wraps (first sample after it), over the blocks received back to back
    starts = sorted(angle)
    runs = [s for s in starts if s + 100 in angle]
    wrap_times = np.array([(s + 100 - 0.5) / fs for s in runs if angle[s + 100][0] <
                           angle[s][-1]] + [(s + w - 0.5) / fs for s in starts
                                            for w in np.flatnonzero(np.diff(angle[s]) < 0) + 1])
    # a pulse after a block's last sample has its wrap at the next block's first: covered
    # only if that block came too (best effort: the last ones may not, the rig is stopped)
    covered = [t for t in times if any(s / fs <= t < (s + 100) / fs and (
        s + 100 in angle or t < (s + 99) / fs - 1e-5) for s in starts)]
    assert len(covered) >= 10
    for t in covered:      # each pulse sits between the samples around a wrap (+- jitter)
        assert np.min(np.abs(wrap_times - t)) <= 0.5 / fs + 1e-5, t


def test_blade_tip_timing_topics_carry_the_stream_its_truth_and_the_latched_configuration():
    """The BTT topics: the stream and its truth with every block, the configuration latched.

    sensors/btt_arrivals, sensors/btt_opr and ground_truth/btt come with every sensor block,
    sensors/btt_config is latched (a late subscriber gets it); every blade passes every
    probe once per revolution, the stream has no blade index and is the truth measured; the
    records are the offline simulator's for the same samples.
    """
    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.wire.btt import ARRIVALS_LABEL, msg_to_arrivals, msg_to_config, msg_to_opr
    from bladerotor_ros.wire.btt import msg_to_truth as msg_to_btt_truth
    from bladerotor_ros.wire.topics import (
        BTT_ARRIVALS_TOPIC,
        BTT_CONFIG_TOPIC,
        BTT_OPR_TOPIC,
        BTT_TRUTH_TOPIC,
        latched_qos,
    )
    arrivals: dict[int, Any] = {}
    oprs: dict[int, Any] = {}
    truths: dict[int, Any] = {}
    labels: set = set()
    configs: list = []
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)

    def on_arrivals(msg):
        labels.add(msg.layout.dim[1].label)
        start, t, p = msg_to_arrivals(msg)
        arrivals[start] = (t.copy(), p.copy())

    def on_opr(msg):
        start, t = msg_to_opr(msg)
        oprs[start] = t.copy()

    def on_truth(msg):
        start, values = msg_to_btt_truth(msg)
        truths[start] = {k: v.copy() for k, v in values.items()}

    with rig_session(28, params={'real_time_factor': 2.0}) as (rig, node, executor):
        subs = [node.create_subscription(Float64MultiArray, BTT_ARRIVALS_TOPIC, on_arrivals,
                                         qos),
                node.create_subscription(Float64MultiArray, BTT_OPR_TOPIC, on_opr, qos),
                node.create_subscription(Float64MultiArray, BTT_TRUTH_TOPIC, on_truth, qos)]
        wait_for_subscriptions_matched(executor, subs, START_TIMEOUT, rig)
        spin_until(executor, lambda: len(set(arrivals) & set(truths) & set(oprs)) >= 60, 60.0,
                   '60 blocks of BTT records', rig)
        # latched: a subscriber that comes late still gets the configuration
        late = node.create_subscription(DiagnosticArray, BTT_CONFIG_TOPIC,
                                        lambda m: configs.append(msg_to_config(m)),
                                        latched_qos())
        spin_until(executor, lambda: configs, 30.0, 'the latched BTT configuration', rig)
        node.destroy_subscription(late)
        code, log = rig.stop()
    assert_clean_exit(code, log)
    assert labels == {ARRIVALS_LABEL} and 'blade' not in ARRIVALS_LABEL
    cfg = RigConfig()
    config = configs[0]
    assert config['probe_angles_rad'] == cfg.btt_probe_angles_rad
    assert config['tip_radius_m'] == pytest.approx(0.18) and config['blade_count'] == 5
    assert config['clock_hz'] == 5e7 and config['contract_version'] == 5
    # blocks received back to back: every blade at every probe once per revolution
    starts = sorted(set(arrivals) & set(truths) & set(oprs))
    run = max((starts[i:j] for i in range(len(starts)) for j in range(i + 1, len(starts) + 1)
               if all(b - a == 100 for a, b in zip(starts[i:j], starts[i + 1:j]))), key=len)
    assert len(run) >= 30
    times = np.concatenate([arrivals[s][0] for s in run])
    probes = np.concatenate([arrivals[s][1] for s in run])
    truth = {k: np.concatenate([truths[s][k] for s in run]) for k in truths[run[0]]}
    assert np.all(np.diff(times) >= 0) and set(np.unique(probes)) <= set(range(4))
    revolutions = len(run) * 100 / 10000.0 * 2900 / 60
    for p in range(4):
        for b in range(5):
            n = np.sum((truth['probe'] == p) & (truth['blade'] == b))
            assert abs(n - revolutions) <= 1, (p, b, n)
    assert np.array_equal(probes, truth['probe'])              # none missed at the defaults
    assert np.max(np.abs(times - truth['time_s'])) < 200e-9    # 20 ns noise, 50 MHz clock
    opr = np.concatenate([oprs[s] for s in run])
    assert abs(len(opr) - revolutions) <= 1 and np.all(np.diff(opr) > 0)
    # the same records as the offline simulator's (the stream does not depend on the cuts)
    sim = RigSimulator(cfg)
    sim.step(run[0])
    offline = sim.step(100 * len(run)).btt
    npt.assert_allclose(times, offline.arrival_times_s, rtol=0, atol=1e-12)
    npt.assert_allclose(truth['deflection_m'], offline.truth.deflection_m, rtol=0, atol=1e-12)
    npt.assert_allclose(opr, offline.opr_times_s, rtol=0, atol=1e-12)
