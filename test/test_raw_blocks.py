# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Block decoders on serialized bytes (``raw=True`` subscriptions): the same blocks as rclpy's."""

import itertools

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from bladerotor_ros.wire.blocks import (
    block_to_msg,
    MessageError,
    msg_to_block,
    msg_to_pulses,
    pulses_to_msg,
)
from bladerotor_ros.wire.btt import arrivals_to_msg, msg_to_arrivals, msg_to_opr, opr_to_msg


@pytest.mark.parametrize('n,label', list(itertools.product(
    [0, 1, 2, 3, 7, 100], ['a[m]', 'ab[m]', 'abc[m]', 'x[m],y[m]', 'long_name[s],q[1],r[22]'])))
def test_serialized_block_decodes_to_the_samples_sent(n, label):
    # label lengths 5..24 and n move every CDR alignment (4 for the strings, 8 for the data)
    c = label.count(',') + 1
    samples = np.random.default_rng(n).normal(size=(n, c))
    block = msg_to_block(serialize_message(block_to_msg(samples, 12345, 1e-4, label,
                                                        t0_s=1.2345)))
    assert block.samples.shape == (n, c)
    np.testing.assert_array_equal(block.samples, samples)
    assert (block.start_index, block.t0_s, block.sample_period_s) == (12345, 1.2345, 1e-4)
    assert block.label == label and block.contract_version is not None


def test_serialized_btt_and_pulse_messages():
    index, times, probes = msg_to_arrivals(serialize_message(
        arrivals_to_msg(np.array([0.1, 0.2, 0.3]), np.array([0, 3, 1]), 7, 1e-4)))
    assert index == 7 and times.tolist() == [0.1, 0.2, 0.3] and probes.tolist() == [0, 3, 1]
    assert msg_to_opr(serialize_message(opr_to_msg(np.array([0.5]), 9, 1e-4)))[1].tolist() \
        == [0.5]
    index, pulses = msg_to_pulses(serialize_message(pulses_to_msg(np.array([]), 11, 1e-4)))
    assert index == 11 and pulses.size == 0
    with pytest.raises(MessageError) as info:   # an OPR message is no arrivals message
        msg_to_arrivals(serialize_message(opr_to_msg(np.array([0.5]), 9, 1e-4)))
    assert info.value.reason == 'wrong_layout'


def test_serialized_block_refused_like_the_message():
    raw = serialize_message(block_to_msg(np.ones((10, 2)), 5, 1e-4, 'x[m],y[m]'))
    for cut in (3, 10, 30, len(raw) - 8):   # truncated anywhere
        with pytest.raises(MessageError) as info:
            msg_to_block(raw[:cut])
        assert info.value.reason in ('wrong_layout', 'wrong_length')
    bad = bytearray(raw)
    bad[-8:] = np.array([np.nan]).tobytes()   # the last sample NaN
    with pytest.raises(MessageError) as info:
        msg_to_block(bytes(bad))
    assert info.value.reason == 'non_finite'
    big_endian = bytearray(raw)
    big_endian[1] = 0   # the same bytes read as big-endian CDR: a nonsense layout
    with pytest.raises(MessageError):
        msg_to_block(bytes(big_endian))
