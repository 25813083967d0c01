# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""A dataset scenario's blade tip timing records (issue 20 section 2).

The store's BTT arrays, read back with zarr and xarray (not with our code), are bit for bit
the records ``recorded_blocks`` gives for the same configuration, the stream and the truth
apart; the labels name the cracked blade.
"""

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import zarr

from bladerotor_ros.bench.dataset import write_labels, write_scenario
from bladerotor_ros.bench.suite import parse_suite
from bladerotor_ros.model.btt import concatenate, RECORDS
from bladerotor_ros.model.simulation import recorded_blocks

SUITE = {'suite': 'bttrt', 'duration_s': 1.5, 'seeds': [3],
         'base': {'crack_blades': [2], 'blade_count': 5},
         'sweep': {'crack_depth_ratio': [0.3], 'crack_onset_s': [0.5]}}


@pytest.fixture(scope='module')
def written(tmp_path_factory):
    """Return (dataset directory, scenario): one cracked scenario's store and labels."""
    root = tmp_path_factory.mktemp('bttds')
    scenario = parse_suite(SUITE).scenarios()[0]
    # chunks of 0.3 s: the store's BTT arrays are cut other than recorded_blocks' 1 s blocks
    (root / 'scenarios').mkdir()
    write_scenario(scenario, root, chunk_s=0.3)
    write_labels(root, [scenario])
    return root, scenario


def test_btt_records_round_trip_and_the_labels_name_the_cracked_blade(written):
    tmp_path, scenario = written
    want = concatenate([b for *_, b in recorded_blocks(scenario.config,
                                                       scenario.duration_s)]).records()
    assert len(want['arrival_times_s']) > 100 and len(want['opr_times_s']) > 50
    store = tmp_path / 'scenarios' / f'{scenario.scenario_id}.zarr'
    group = zarr.open_group(str(store), mode='r')
    stream, truth = group['btt'], group['btt_truth']
    assert sorted(stream.array_keys()) == ['arrival_probes', 'arrival_times_s', 'opr_times_s']
    assert 'blade' not in stream  # a BTT system does not know which blade arrived
    for record, dtype in RECORDS.items():
        got = (truth[record[len('btt_truth_'):]] if record.startswith('btt_truth_')
               else stream[record])[:]
        assert got.dtype == np.dtype(dtype), record
        assert got.tobytes() == np.asarray(want[record], dtype=dtype).tobytes(), record
    attrs = dict(stream.attrs)
    cfg = scenario.config
    assert attrs['probe_angles_rad'] == list(cfg.btt_probe_angles_rad)
    assert attrs['tip_radius_m'] == cfg.disk_outer_radius + cfg.blade_length
    assert attrs['blade_count'] == 5 and attrs['clock_hz'] == cfg.btt_clock_hz
    # xarray reads the stream as a dataset of its own, the channels' reader does not see it
    ds = xr.open_zarr(store, group='btt')
    assert ds['arrival_times_s'].attrs['units'] == 's'
    assert ds['arrival_times_s'].dims == ('btt_arrival',)
    assert ds['opr_times_s'].dims == ('btt_opr',)
    assert set(xr.open_zarr(store, group='btt_truth')['blade'].values) == set(range(5))
    assert 'arrival_times_s' not in xr.open_zarr(store)
    labels = pd.read_parquet(tmp_path / 'labels.parquet')
    assert json.loads(labels['true_crack_blades'][0]) == [2]
    assert json.loads(labels['crack_blades'][0]) == [2]


def test_a_store_without_arrivals_has_empty_btt_arrays(tmp_path):
    """A scenario too short for one arrival still has the arrays (length 0), readable."""
    suite = dict(SUITE, duration_s=0.001, sweep={})
    scenario = parse_suite(suite).scenarios()[0]
    (tmp_path / 'scenarios').mkdir()
    write_scenario(scenario, tmp_path)
    ds = xr.open_zarr(tmp_path / 'scenarios' / f'{scenario.scenario_id}.zarr', group='btt')
    assert ds.sizes['btt_opr'] == 0 and ds['opr_times_s'].values.size == 0


def test_a_replayed_store_carries_the_btt_stream_on_the_rigs_topics(written):
    """The replay's BTT messages, decoded with the wire codecs, give the stored arrays back."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray

    from bladerotor_ros.bench.dataset_replay import open_scenario, scenario_messages
    from bladerotor_ros.wire.btt import msg_to_arrivals, msg_to_config, msg_to_opr, msg_to_truth

    root, scenario = written
    opened = open_scenario(root, scenario.scenario_id, block_rate=100.0)
    assert opened.btt and opened.block_length == 100
    got = {'arrivals': [], 'opr': [], 'truth': []}
    configs = []
    for m in scenario_messages(opened, chunk_blocks=7):
        if m.topic == '/sensors/btt_config':
            configs.append(msg_to_config(deserialize_message(m.data, DiagnosticArray)))
        elif m.topic in ('/sensors/btt_arrivals', '/sensors/btt_opr', '/ground_truth/btt'):
            msg = deserialize_message(m.data, Float64MultiArray)
            kind = m.topic.rsplit('_', 1)[1] if 'sensors' in m.topic else 'truth'
            decoded = {'arrivals': msg_to_arrivals, 'opr': msg_to_opr,
                       'truth': msg_to_truth}[kind](msg)
            index = decoded[0]
            assert index % 100 == 0 and m.timestamp_ns == round((index + 100) * 1e5)
            got[kind].append(decoded[1:])
    n_blocks = round(scenario.duration_s * 100)
    assert [len(v) for v in got.values()] == [n_blocks] * 3
    group = zarr.open_group(str(root / 'scenarios' / f'{scenario.scenario_id}.zarr'), mode='r')
    stream, truth = group['btt'], group['btt_truth']
    assert configs == [{**{k: stream.attrs[k] for k in ('probe_angles_rad', 'tip_radius_m',
                                                        'blade_count', 'clock_hz')},
                        'contract_version': configs[0]['contract_version']}]
    np.testing.assert_array_equal(np.concatenate([t for t, _ in got['arrivals']]),
                                  stream['arrival_times_s'][:])
    np.testing.assert_array_equal(np.concatenate([p for _, p in got['arrivals']]),
                                  stream['arrival_probes'][:])
    np.testing.assert_array_equal(np.concatenate([t for t, in got['opr']]),
                                  stream['opr_times_s'][:])
    for field in ('time_s', 'blade', 'deflection_m', 'missed'):
        np.testing.assert_array_equal(np.concatenate([t[field] for t, in got['truth']]),
                                      truth[field][:])
    # each block's arrivals lie in its span (the first block's from t = 0)
    for k, (times, _) in enumerate(got['arrivals']):
        assert np.all((times >= k / 100) & (times < (k + 1) / 100))
