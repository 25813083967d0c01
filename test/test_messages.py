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
"""Sensor-block and ground-truth messages: layout, round trips, refusals (no ROS graph)."""

from array import array

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import numpy.testing as npt
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray

from bladerotor_ros.wire.blocks import (
    block_to_msg,
    channel_label,
    CONTRACT_VERSION,
    msg_to_block,
    parse_channel_label,
)
from bladerotor_ros.wire.ground_truth import (
    GROUND_TRUTH_STATUS_NAME,
    msg_to_snapshot,
    msg_to_truth,
    snapshot_label,
    snapshot_to_msg,
    truth_to_msg,
)
from bladerotor_ros.wire.topics import KEYPHASOR, LATERAL, SENSOR_STREAMS, TORSION


def example_samples(n: int = 100, c: int = 2) -> np.ndarray:
    rng = np.random.default_rng(3)
    return rng.standard_normal((n, c)) * 1e-5


def test_layout_is_the_documented_one():
    samples = example_samples(100, 2)
    msg = block_to_msg(samples, start_index=12_300, sample_period_s=1e-4, label=LATERAL.label,
                       t0_s=1.23)
    dims = msg.layout.dim
    assert [(d.label, d.size, d.stride) for d in dims] == [
        ('sample', 100, 200), ('x[m],y[m]', 2, 2)]
    assert msg.layout.data_offset == 4
    assert isinstance(msg.data, array) and msg.data.typecode == 'd'
    assert len(msg.data) == 4 + 200
    assert list(msg.data[:4]) == [12_300.0, 1.23, 1e-4, 5.0]  # contract version 5
    assert CONTRACT_VERSION == 5
    # row-major: data[4 + i * c + j] = sample i, channel j
    assert msg.data[4 + 7 * 2 + 1] == samples[7, 1]
    assert msg_to_block(msg).contract_version == 5


def test_round_trip_through_serialisation_without_copies():
    samples = example_samples(400, 2)
    msg = block_to_msg(samples, 2 ** 40, 1e-4, TORSION.label)
    received = deserialize_message(serialize_message(msg), Float64MultiArray)
    view = msg_to_block(received)
    assert view.start_index == 2 ** 40
    assert view.t0_s == 2 ** 40 * 1e-4
    assert view.sample_period_s == 1e-4 and view.fs_hz == pytest.approx(1e4)
    assert view.channels == ('torsion_angle', 'torsion_rate')
    assert view.units == ('rad', 'rad/s')
    npt.assert_array_equal(view.samples, samples)
    assert view.next_index == 2 ** 40 + 400
    npt.assert_array_equal(view.channel('torsion_rate'), samples[:, 1])
    assert np.shares_memory(view.samples, np.frombuffer(received.data, dtype=np.float64))
    assert not view.samples.flags.writeable
    npt.assert_allclose(view.times()[[0, -1]], [2 ** 40 * 1e-4, (2 ** 40 + 399) * 1e-4])


def test_strided_input_columns_are_packed():
    data = example_samples(50, 6)
    msg = block_to_msg(data[:, [4, 5]], 0, 1e-4, KEYPHASOR.label)
    npt.assert_array_equal(msg_to_block(msg).samples, data[:, 4:6])


def test_label_helpers():
    assert channel_label(('x', 'y'), ('m', 'm')) == 'x[m],y[m]'
    assert parse_channel_label('torsion_angle[rad],torsion_rate[rad/s]') == (
        ('torsion_angle', 'torsion_rate'), ('rad', 'rad/s'))
    assert [s.topic for s in SENSOR_STREAMS] == [
        'sensors/lateral', 'sensors/torsion', 'sensors/keyphasor']
    assert all(not s.topic.startswith('/') for s in SENSOR_STREAMS)
    with pytest.raises(ValueError, match='name\\[unit\\]'):
        parse_channel_label('x,y')
    with pytest.raises(ValueError, match='same length'):
        channel_label(('x',), ('m', 'm'))


@pytest.mark.parametrize('kwargs, match', [
    ({'samples': np.zeros(5)}, 'samples.shape'),
    ({'samples': np.zeros((5, 3))}, 'names 2 channels'),
    ({'start_index': -1}, 'start_index'),
    ({'start_index': 2 ** 53}, 'start_index'),
    ({'sample_period_s': 0.0}, 'sample_period_s'),
    ({'sample_period_s': float('nan')}, 'sample_period_s'),
])
def test_block_to_msg_refuses(kwargs, match):
    args = {'samples': np.zeros((5, 2)), 'start_index': 0, 'sample_period_s': 1e-4,
            'label': LATERAL.label}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        block_to_msg(**args)


def test_msg_to_block_refuses_bad_layouts():
    good = block_to_msg(example_samples(10, 2), 0, 1e-4, LATERAL.label)
    short = Float64MultiArray(layout=good.layout, data=array('d', good.data[:-1]))
    with pytest.raises(ValueError, match='len\\(data\\)'):
        msg_to_block(short)
    no_header = block_to_msg(example_samples(10, 2), 0, 1e-4, LATERAL.label)
    no_header.layout.data_offset = 0
    with pytest.raises(ValueError, match='data_offset'):
        msg_to_block(no_header)
    one_dim = Float64MultiArray()
    one_dim.layout.dim = good.layout.dim[:1]
    with pytest.raises(ValueError, match='2'):
        msg_to_block(one_dim)


def test_longer_header_is_skipped():
    """A future producer may add header values: data_offset says where the samples start."""
    samples = example_samples(10, 2)
    msg = block_to_msg(samples, 5, 1e-3, LATERAL.label)
    msg.data = array('d', list(msg.data[:4]) + [99.0] + list(msg.data[4:]))
    msg.layout.data_offset = 5
    view = msg_to_block(msg)
    assert view.start_index == 5 and view.contract_version == 5
    npt.assert_array_equal(view.samples, samples)


def test_a_contract_1_block_without_a_version_still_decodes():
    """Contract 1's header was start_index, t0_s, sample_period_s (data_offset 3)."""
    samples = example_samples(10, 2)
    msg = block_to_msg(samples, 5, 1e-3, LATERAL.label)
    msg.data = array('d', list(msg.data[:3]) + list(msg.data[4:]))
    msg.layout.data_offset = 3
    view = msg_to_block(msg)
    assert view.start_index == 5 and view.contract_version is None
    npt.assert_array_equal(view.samples, samples)


@pytest.mark.parametrize('version', [0.0, 1.5, -2.0, float('nan'), 1e7])
def test_a_bad_contract_version_is_refused(version):
    msg = block_to_msg(example_samples(4, 2), 0, 1e-4, LATERAL.label)
    msg.data[3] = version
    with pytest.raises(ValueError, match='contract_version') as info:
        msg_to_block(msg)
    assert info.value.reason == 'bad_header'


def test_list_data_is_accepted():
    msg = block_to_msg(example_samples(4, 2), 8, 1e-4, LATERAL.label)
    msg.data = list(msg.data)
    assert msg_to_block(msg).start_index == 8


def test_truth_round_trip():
    truth = {'time': 1.5, 'speed_rpm': 2900.0, 'crack_present': True,
             'crack_blades': np.array([0, 3]), 'seed': np.int64(7), 'scenario': ''}
    msg = truth_to_msg(truth, hardware_id='/rig')
    received = deserialize_message(serialize_message(msg), DiagnosticArray)
    assert received.status[0].name == GROUND_TRUTH_STATUS_NAME
    assert received.status[0].hardware_id == '/rig'
    assert msg_to_truth(received) == {'contract_version': 5, 'time': 1.5, 'speed_rpm': 2900.0,
                                      'crack_present': True, 'crack_blades': [0, 3], 'seed': 7,
                                      'scenario': ''}
    # the first value, readable as JSON without this package
    assert (received.status[0].values[0].key, received.status[0].values[0].value) == (
        'contract_version', '5')
    with pytest.raises(ValueError, match='ground truth'):
        msg_to_truth(DiagnosticArray())


def test_the_truth_always_carries_this_contract_version_and_checks_a_received_one():
    # a caller's own contract_version does not replace the sender's
    msg = truth_to_msg({'contract_version': 99, 'time': 0.5})
    assert [(kv.key, kv.value) for kv in msg.status[0].values] == [
        ('contract_version', '5'), ('time', '0.5')]
    # contract 1 (no version value) still decodes; a malformed version is refused
    del msg.status[0].values[0]
    assert msg_to_truth(msg) == {'time': 0.5}
    for text in ('0', '1.5', '"2"', 'true', '1000001', 'null'):
        msg = truth_to_msg({'time': 0.5})
        msg.status[0].values[0].value = text
        with pytest.raises(ValueError, match='contract_version') as info:
            msg_to_truth(msg)
        assert info.value.reason == 'bad_value', text


def example_snapshot(blade_count: int = 5) -> dict:
    rng = np.random.default_rng(11)
    return {'shaft_angle': 1.25, 'torsion_angle': -3e-5,
            'disk_center': rng.standard_normal(2) * 1e-5,
            'blade_tip_deflection': rng.standard_normal(blade_count) * 1e-4,
            'cracked_blades': [2], 'blade_angles': np.linspace(0, 6, blade_count)}


def test_snapshot_round_trip_and_layout():
    snapshot = example_snapshot(5)
    msg = snapshot_to_msg(snapshot, sample_index=20_000, sample_period_s=1e-4)
    assert msg.layout.dim[0].size == 1
    assert msg.layout.dim[1].label == ('shaft_angle[rad],torsion_angle[rad],disk_x[m],'
                                       'disk_y[m],tip_0[m],tip_1[m],tip_2[m],tip_3[m],tip_4[m]')
    assert msg.layout.dim[1].size == 9 and msg.layout.data_offset == 4
    assert list(msg.data[:4]) == [20_000.0, 2.0, 1e-4, 5.0]
    received = deserialize_message(serialize_message(msg), Float64MultiArray)
    # it is a valid sensor block too
    assert msg_to_block(received).start_index == 20_000
    decoded = msg_to_snapshot(received)
    assert set(decoded) == {'time', 'sample_index', 'shaft_angle', 'torsion_angle',
                            'disk_center', 'blade_tip_deflection'}
    assert decoded['time'] == 2.0 and decoded['sample_index'] == 20_000
    assert decoded['shaft_angle'] == 1.25 and decoded['torsion_angle'] == -3e-5
    npt.assert_array_equal(decoded['disk_center'], snapshot['disk_center'])
    npt.assert_array_equal(decoded['blade_tip_deflection'], snapshot['blade_tip_deflection'])
    assert decoded['blade_tip_deflection'].shape == (5,)
    assert snapshot_label(2) == ('shaft_angle[rad],torsion_angle[rad],disk_x[m],disk_y[m],'
                                 'tip_0[m],tip_1[m]')


def test_snapshot_of_the_simulator():
    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.model.simulation import RigSimulator

    sim = RigSimulator(RigConfig().replace(blade_count=7, crack_depth_ratio=0.3))
    sim.step(123)
    snapshot = sim.snapshot()
    decoded = msg_to_snapshot(snapshot_to_msg(snapshot, sim.sample_index,
                                              1.0 / sim.config.sample_rate))
    assert decoded['sample_index'] == 123
    assert decoded['time'] == pytest.approx(sim.time)
    npt.assert_array_equal(decoded['blade_tip_deflection'], snapshot['blade_tip_deflection'])
    assert decoded['blade_tip_deflection'].shape == (7,)


@pytest.mark.parametrize('change, match', [
    ({'disk_center': np.zeros(3)}, 'disk_center'),
    ({'blade_tip_deflection': np.zeros(0)}, 'blade_tip_deflection'),
    ({'blade_tip_deflection': np.zeros((2, 2))}, 'blade_tip_deflection'),
])
def test_snapshot_to_msg_refuses(change, match):
    snapshot = {**example_snapshot(), **change}
    with pytest.raises(ValueError, match=match):
        snapshot_to_msg(snapshot, 0, 1e-4)


def test_msg_to_snapshot_refuses_other_blocks():
    with pytest.raises(ValueError, match='snapshot label'):
        msg_to_snapshot(block_to_msg(example_samples(1, 2), 0, 1e-4, LATERAL.label))
    with pytest.raises(ValueError, match='exactly 1 row'):
        msg_to_snapshot(block_to_msg(example_samples(2, 6), 0, 1e-4, snapshot_label(2)))
