# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""A dataset scenario as the rig's messages: what ``bladerotor replay DIR --scenario ID`` sends.

A scenario of a ``bladerotor dataset`` directory (its zarr store, :mod:`.dataset`) is cut
into the rig's blocks (``round(sample_rate / block_rate)`` samples) and each block becomes
the messages the rig node publishes for it, with its codecs
(:mod:`bladerotor_ros.wire.blocks`, :mod:`bladerotor_ros.wire.ground_truth`): ``/clock`` at
the block's end (first, so that the player, which paces a message on the latest ``/clock``
before it, sends the block when its end is due, as the rig does), the three sensor blocks,
the keyphasor pulses, then the ground truth on
``ground_truth/state`` when the rig would send it (:func:`~bladerotor_ros.nodes.rig_outputs.
truth_due`, from the scenario's configuration and schedule at the block's end).  They are
serialized (CDR) as :class:`~bladerotor_ros.recording.bag.BagMessage` so that the bag
player (:class:`bladerotor_ros.nodes.replay.BagPlayer`) publishes and paces them as it does
a bag's: one player, one pacing.

A store with blade tip timing records (its ``btt`` and ``btt_truth`` groups, :mod:`.dataset`)
is replayed on the rig's BTT topics too (:mod:`bladerotor_ros.wire.btt`): the latched
``sensors/btt_config`` at start (from the group's attributes), and after each block's
keyphasor pulses its ``sensors/btt_arrivals``, ``sensors/btt_opr`` and ``ground_truth/btt``,
the events whose time lies in the block's span ``[start, end) / sample_rate`` (the rig puts
an arrival in the block in which it happens; its measured time, noise and clock included,
can lie up to a few microseconds on the other side of a block edge).

What a dataset does not hold is not invented: the keyphasor pulses are the zero crossings
of the recorded shaft angle (:func:`bladerotor_ros.model.sensors.wrap_times`), without the
rig's keyphasor jitter; ``crack_open_fraction`` is null while a crack is present; there are
no rotor snapshots (``ground_truth/rotor``).

Cost (measured on the loaded 2-core machine while writing this, 5 s at 2000 Hz): 0.36 s of
CPU at ``block_rate`` 100 (2502 messages, 145 us each: serialization and block encoding
about equally), 14x real time; a replay asked to go faster than that publishes as fast as
it can.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Iterator

import numpy as np

from bladerotor_ros.model.config import RigConfig
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.model.schedule import ScenarioSchedule
from bladerotor_ros.model.sensors import wrap_times
from bladerotor_ros.model.simulation import CHANNELS, ground_truth
from bladerotor_ros.wire.blocks import block_to_msg, MAX_BLOCK_SAMPLES, pulses_to_msg
from bladerotor_ros.wire.node_parameters import NODE_PARAMETERS_BY_NAME
from bladerotor_ros.wire.topics import (
    BTT_ARRIVALS_TOPIC,
    BTT_CONFIG_TOPIC,
    BTT_OPR_TOPIC,
    BTT_TRUTH_TOPIC,
    CLOCK_TOPIC,
    GROUND_TRUTH_TOPIC,
    KEYPHASOR_PULSES_TOPIC,
    SENSOR_STREAMS,
)

from .dataset import BTT_GROUP, BTT_TRUTH_GROUP, DATASET_FORMAT

__all__ = ['DatasetScenario', 'TRUTH_HARDWARE_ID', 'describe', 'open_scenario',
           'scenario_messages', 'scenario_topics']

#: ``hardware_id`` of the replayed ground truth (the rig's is its node name).
TRUTH_HARDWARE_ID = '/replay'
_ARRAY = 'std_msgs/msg/Float64MultiArray'
#: Topic (absolute) -> ROS type of every topic a dataset replay publishes.
_TOPICS: dict[str, str] = {**{'/' + s.topic: _ARRAY for s in SENSOR_STREAMS},
                           '/' + KEYPHASOR_PULSES_TOPIC: _ARRAY,
                           CLOCK_TOPIC: 'rosgraph_msgs/msg/Clock',
                           '/' + GROUND_TRUTH_TOPIC: 'diagnostic_msgs/msg/DiagnosticArray',
                           **{'/' + t: _ARRAY for t in (BTT_ARRIVALS_TOPIC, BTT_OPR_TOPIC,
                                                        BTT_TRUTH_TOPIC)},
                           '/' + BTT_CONFIG_TOPIC: 'diagnostic_msgs/msg/DiagnosticArray'}
#: The truth fields of a ``ground_truth/btt`` message, as arrays of the ``btt_truth`` group.
_BTT_TRUTH_FIELDS = ('time_s', 'probe', 'blade', 'deflection_m', 'bending_m', 'axial_m',
                     'torsion_m', 'lateral_m', 'missed')


def scenario_topics() -> dict[str, str]:
    """Return topic (absolute) -> ROS type of the topics a dataset replay publishes."""
    return dict(_TOPICS)


@dataclasses.dataclass(frozen=True)
class DatasetScenario:
    """One scenario of a dataset, opened for replay (see :func:`open_scenario`)."""

    scenario_id: str
    store: Path
    config: RigConfig
    sample_rate_hz: float
    samples: int
    block_length: int
    btt: bool = False     # the store holds blade tip timing records

    @property
    def duration_s(self) -> float:
        """Simulated time of the scenario (s)."""
        return self.samples / self.sample_rate_hz


def open_scenario(dataset: str | Path, scenario_id: str, block_rate: float
                  ) -> DatasetScenario:
    """Return scenario ``scenario_id`` of ``dataset``, checked, cut in blocks at ``block_rate``.

    Raises
    ------
    ConfigError
        One line naming the flag and value: no dataset, no such scenario (the ids held are
        named), a store that is not a ``bladerotor dataset`` store, or a ``block_rate``
        out of the rig's range or giving blocks longer than a message may hold.
    """
    import zarr

    from .scorecard import read_labels

    block_rate = NODE_PARAMETERS_BY_NAME['rig']['block_rate'].validate(block_rate)
    labels = read_labels(dataset)
    ids = [str(i) for i in labels['scenario_id']]
    if scenario_id not in ids:
        shown = ', '.join(ids[:5]) + (f', ... ({len(ids)} in all)' if len(ids) > 5 else '')
        raise ConfigError(f'--scenario={scenario_id!r} is not a scenario of dataset '
                          f'{str(dataset)!r}: allowed {shown or "none (empty dataset)"}')
    row = labels.iloc[ids.index(scenario_id)]
    store = Path(dataset) / str(row['store'])
    try:
        group = zarr.open_group(str(store), mode='r')
        attrs = dict(group.attrs)
        arrays = {name: group[name] for name in ('time', *CHANNELS)}
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(f'--scenario={scenario_id!r}: store {str(store)!r} cannot be read '
                          f'as a {DATASET_FORMAT} store ({type(exc).__name__}: '
                          f'{exc})'.splitlines()[0]) from None
    if attrs.get('format') != DATASET_FORMAT or not isinstance(attrs.get('config'), dict):
        raise ConfigError(f'--scenario={scenario_id!r}: store {str(store)!r} has format='
                          f'{attrs.get("format")!r}: allowed {DATASET_FORMAT!r} (written by '
                          'bladerotor dataset, with its configuration)')
    config = RigConfig(attrs['config'])
    fs = float(config.sample_rate)
    samples = int(arrays['time'].shape[0])
    lengths = {name: int(a.shape[0]) for name, a in arrays.items()}
    if set(lengths.values()) != {samples} or samples < 1:
        raise ConfigError(f'--scenario={scenario_id!r}: store {str(store)!r} holds arrays of '
                          f'lengths {lengths}: allowed one length >= 1')
    block_length = max(1, int(round(fs / block_rate)))
    if block_length > MAX_BLOCK_SAMPLES:
        raise ConfigError(f'--block-rate={block_rate!r} is out of range for sample_rate='
                          f'{fs:g}: a block would hold {block_length} samples, allowed at '
                          f'most {MAX_BLOCK_SAMPLES} (block_rate >= '
                          f'{fs / MAX_BLOCK_SAMPLES:g} Hz)')
    btt = BTT_GROUP in group and BTT_TRUTH_GROUP in group
    return DatasetScenario(scenario_id, store, config, fs, samples, block_length, btt)


class _Events:
    """A store's BTT events: the time arrays held, the others read one chunk at a time.

    :meth:`chunk` reads every array over a span of blocks (a zarr read costs about a
    millisecond whatever its size: once per chunk, not per block), :meth:`block` cuts it.
    """

    def __init__(self, group: Any) -> None:
        stream, truth = group[BTT_GROUP], group[BTT_TRUTH_GROUP]
        self.attrs = dict(stream.attrs)
        self._probes, self._truth = stream['arrival_probes'], truth
        self._times = {'arrivals': np.asarray(stream['arrival_times_s'][:], dtype=np.float64),
                       'opr': np.asarray(stream['opr_times_s'][:], dtype=np.float64),
                       'truth': np.asarray(truth['time_s'][:], dtype=np.float64)}
        self._part: dict[str, Any] = {}

    @staticmethod
    def _span(times: np.ndarray, t0_s: float, t1_s: float, first: bool, last: bool
              ) -> tuple[int, int]:
        lo = 0 if first else int(np.searchsorted(times, t0_s, side='left'))
        hi = times.size if last else int(np.searchsorted(times, t1_s, side='left'))
        return lo, hi

    def chunk(self, t0_s: float, t1_s: float, first: bool, last: bool) -> None:
        """Read the events in ``[t0_s, t1_s)`` (all before/after it at the first/last)."""
        spans = {k: self._span(v, t0_s, t1_s, first, last) for k, v in self._times.items()}
        (a0, a1), (o0, o1), (r0, r1) = spans['arrivals'], spans['opr'], spans['truth']
        self._part = {'arrival_times_s': self._times['arrivals'][a0:a1],
                      'arrival_probes': np.asarray(self._probes[a0:a1]),
                      'opr_times_s': self._times['opr'][o0:o1],
                      **{f'truth.{name}': (self._times['truth'][r0:r1] if name == 'time_s'
                                           else np.asarray(self._truth[name][r0:r1]))
                         for name in _BTT_TRUTH_FIELDS}}

    def block(self, t0_s: float, t1_s: float, first: bool, last: bool) -> tuple[Any, ...]:
        """Return (arrival times, probes, OPR times, truth) in ``[t0_s, t1_s)`` of the chunk."""
        p = self._part
        a0, a1 = self._span(p['arrival_times_s'], t0_s, t1_s, first, last)
        o0, o1 = self._span(p['opr_times_s'], t0_s, t1_s, first, last)
        r0, r1 = self._span(p['truth.time_s'], t0_s, t1_s, first, last)
        truth = SimpleNamespace(**{name: p[f'truth.{name}'][r0:r1]
                                   for name in _BTT_TRUTH_FIELDS})
        return (p['arrival_times_s'][a0:a1], p['arrival_probes'][a0:a1],
                p['opr_times_s'][o0:o1], truth)


def scenario_messages(scenario: DatasetScenario, chunk_blocks: int = 100
                      ) -> Iterator[Any]:
    """Yield the scenario's messages as the rig publishes them (CDR ``BagMessage`` items).

    The store is read ``chunk_blocks`` blocks at a time (memory: one chunk).  Timestamps
    are the simulated times (ns) of the block ends.
    """
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    import zarr

    from bladerotor_ros.nodes.rig_outputs import truth_due, truth_sent
    from bladerotor_ros.nodes.rig_step import time_msg
    from bladerotor_ros.recording.bag import BagMessage
    from bladerotor_ros.wire.btt import arrivals_to_msg, config_to_msg, opr_to_msg
    from bladerotor_ros.wire.btt import truth_to_msg as btt_truth_to_msg
    from bladerotor_ros.wire.ground_truth import truth_to_msg

    group = zarr.open_group(str(scenario.store), mode='r')
    arrays = [group[name] for name in CHANNELS]
    fs, n, length = scenario.sample_rate_hz, scenario.samples, scenario.block_length
    config = scenario.config
    schedule = ScenarioSchedule()
    schedule.configure(config, fs)
    columns = {s.topic: [CHANNELS.index(c) for c in s.channels] for s in SENSOR_STREAMS}
    angle, speed = CHANNELS.index('shaft_angle'), CHANNELS.index('speed')
    last_truth: dict[str, Any] | None = None
    last_time = -math.inf
    prev_angle: float | None = None

    def message(topic: str, msg: Any, index: int) -> BagMessage:
        return BagMessage(topic, _TOPICS[topic], int(round(index * 1e9 / fs)),
                          serialize_message(msg))

    def truth_at(index: int) -> dict[str, Any]:
        effective = schedule.scheduled(config, index / fs)
        truth = ground_truth(effective, index, fs, None, config.scenario).to_wire()
        truth['sample_index'] = index
        if truth['crack_present']:
            truth['crack_open_fraction'] = None  # not in a dataset: null, as the rig's unknown
        return truth

    def truth_message(truth: dict[str, Any], index: int) -> BagMessage:
        msg = truth_to_msg(truth, time_msg(index, fs), TRUTH_HARDWARE_ID)
        return message('/' + GROUND_TRUTH_TOPIC, msg, index)

    events = _Events(group) if scenario.btt else None
    if events is not None:  # latched, before the first block (the rig's order)
        a = events.attrs
        yield message('/' + BTT_CONFIG_TOPIC, config_to_msg(
            a['probe_angles_rad'], a['tip_radius_m'], a['blade_count'], a['clock_hz'],
            stamp=time_msg(0, fs), hardware_id=TRUTH_HARDWARE_ID), 0)
    truth = truth_at(0)  # the rig sends its truth at start
    yield truth_message(truth, 0)
    last_truth, last_time = truth_sent(truth), truth['time']
    step = length * max(1, int(chunk_blocks))
    for lo in range(0, n, step):
        hi = min(n, lo + step)
        data = np.stack([np.asarray(a[lo:hi], dtype=np.float64) for a in arrays], axis=1)
        if events is not None:
            events.chunk(lo / fs, hi / fs, lo == 0, hi >= n)
        for start in range(lo, hi, length):
            block = data[start - lo:min(hi, start + length) - lo]
            end = start + len(block)
            # /clock first: the player sends a message at the pace of the latest /clock
            # before it, so the block goes out when its end is due, as the rig's does
            yield message(CLOCK_TOPIC, Clock(clock=time_msg(end, fs)), end)
            for stream in SENSOR_STREAMS:
                msg = block_to_msg(block[:, columns[stream.topic]], start, 1.0 / fs,
                                   stream.label, t0_s=start / fs)
                yield message('/' + stream.topic, msg, end)
            pulses = wrap_times(block[:, angle], block[:, speed], prev_angle, start, fs)
            prev_angle = float(block[-1, angle])
            yield message('/' + KEYPHASOR_PULSES_TOPIC, pulses_to_msg(pulses, start, 1.0 / fs),
                          end)
            if events is not None:
                times, probes, opr, btt_truth = events.block(start / fs, end / fs,
                                                             start == lo, end >= hi)
                yield message('/' + BTT_ARRIVALS_TOPIC, arrivals_to_msg(
                    times, probes, start, 1.0 / fs, t0_s=start / fs), end)
                yield message('/' + BTT_OPR_TOPIC, opr_to_msg(opr, start, 1.0 / fs,
                                                              t0_s=start / fs), end)
                yield message('/' + BTT_TRUTH_TOPIC, btt_truth_to_msg(
                    btt_truth, start, 1.0 / fs, t0_s=start / fs), end)
            truth = truth_at(end)
            if truth_due(truth, last_truth, last_time):
                yield truth_message(truth, end)
                last_truth, last_time = truth_sent(truth), truth['time']


def describe(scenario: DatasetScenario) -> str:
    """Return a one-line description of a scenario for the command line."""
    return (f'scenario {scenario.scenario_id}: {scenario.duration_s:g} s at '
            f'{scenario.sample_rate_hz:g} Hz in blocks of {scenario.block_length} samples '
            f'({json.dumps(scenario.config.scenario)})')
