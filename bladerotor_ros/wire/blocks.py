# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Sensor blocks on the wire: the block layout, its codec and the keyphasor pulse codec.

The rig publishes its sensor channels in blocks of ``n`` samples as
``std_msgs/Float64MultiArray`` with this layout (see ``doc/topics.md``)::

    layout.dim[0] = MultiArrayDimension(label='sample', size=n, stride=n * c)
    layout.dim[1] = MultiArrayDimension(label='x[m],y[m]', size=c, stride=c)
    layout.data_offset = 4
    data = [start_index, t0_s, sample_period_s, contract_version,   # block header
            s[0, 0], ..., s[0, c-1], s[1, 0], ...]         # samples, row-major (n, c)

``start_index`` is the running index of the first sample (an integer carried exactly by
float64 up to 2**53), ``t0_s = start_index / fs_hz`` the simulated time of the first sample (s),
``sample_period_s = 1 / fs_hz`` and ``contract_version`` the :data:`CONTRACT_VERSION` of the
sender (contract 1 had no such value and a ``data_offset`` of 3; such blocks still decode,
with ``contract_version`` None).  The keyphasor pulses and the rotor snapshots
(:mod:`.ground_truth`) use the same layout.
"""

from __future__ import annotations

from array import array
import dataclasses
import math
import struct
from typing import Sequence, Union

import numpy as np
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

__all__ = [
    'BLOCK_HEADER_FIELDS', 'BLOCK_HEADER_LENGTH', 'CONTRACT_VERSION', 'KEYPHASOR_PULSES_LABEL',
    'MAX_BLOCK_CHANNELS', 'MAX_CONTRACT_VERSION', 'MIN_DATA_OFFSET',
    'MAX_BLOCK_SAMPLES', 'MAX_BLOCK_TIME_S', 'MAX_EXACT_INDEX', 'MAX_SAMPLE_PERIOD_S',
    'MIN_SAMPLE_PERIOD_S', 'BlockMessage', 'MessageError', 'SensorBlockView', 'block_to_msg',
    'channel_label',
    'msg_to_block', 'msg_to_pulses', 'parse_channel_label', 'pulses_to_msg',
]

#: Version of the wire contract (doc/topics.md, "Contract changes": one entry per version).
#: Every sensor block carries it as its fourth header value, the ground truth as its
#: ``contract_version`` value; ``test/test_wire_contract.py`` fails when the contract
#: (:func:`bladerotor_ros.wire.contract.contract_description`) changes and this version
#: and the changelog do not.
CONTRACT_VERSION = 5

#: Values stored in front of the samples (``layout.data_offset`` of them).
BLOCK_HEADER_FIELDS = ('start_index', 't0_s', 'sample_period_s', 'contract_version')
BLOCK_HEADER_LENGTH = len(BLOCK_HEADER_FIELDS)
#: The smallest ``data_offset`` a decoder takes: contract 1's header (no version value).
MIN_DATA_OFFSET = 3
#: The largest ``contract_version`` a decoder takes (a later sender's is passed on).
MAX_CONTRACT_VERSION = 1000000
#: Largest sample index that float64 carries exactly.
MAX_EXACT_INDEX = 2 ** 53
#: Most samples in one block message, and most channels: a larger block is refused by
#: :func:`msg_to_block` (the rig's largest is ``sample_rate / block_rate``, which it checks).
MAX_BLOCK_SAMPLES = 65536
MAX_BLOCK_CHANNELS = 256
#: Sample periods a block may carry (s): 1 ns .. 1 s; and its latest start time t0_s (s).
MIN_SAMPLE_PERIOD_S = 1e-9
MAX_SAMPLE_PERIOD_S = 1.0
MAX_BLOCK_TIME_S = 1e9

#: Channel label of the keyphasor pulse message (one channel, one row per pulse).
KEYPHASOR_PULSES_LABEL = 'pulse_time[s]'


def channel_label(channels: Sequence[str], units: Sequence[str]) -> str:
    """Return ``'name[unit],name[unit]'`` for ``layout.dim[1].label``."""
    if len(channels) != len(units):
        raise ValueError(f'channels={tuple(channels)!r} and units={tuple(units)!r} must have '
                         'the same length')
    for name in channels:
        if not name or any(ch in name for ch in ',[]'):
            raise ValueError(f'channel name {name!r} must be non-empty and contain none of ,[]')
    return ','.join(f'{name}[{unit}]' for name, unit in zip(channels, units))


def parse_channel_label(label: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Return ``(names, units)`` parsed from a ``'name[unit],...'`` label.

    Raises
    ------
    ValueError
        If an entry is not of the form ``name[unit]``.
    """
    names, units = [], []
    for entry in label.split(','):
        entry = entry.strip()
        if not entry.endswith(']') or '[' not in entry:
            raise ValueError(f'channel label {label!r}: entry {entry!r} must look like '
                             '"name[unit]"')
        name, unit = entry[:-1].split('[', 1)
        names.append(name)
        units.append(unit)
    return tuple(names), tuple(units)


@dataclasses.dataclass(frozen=True)
class SensorBlockView:
    """A decoded block message; ``samples`` is a read-only view into the message buffer."""

    start_index: int
    t0_s: float
    sample_period_s: float
    channels: tuple[str, ...]
    units: tuple[str, ...]
    samples: np.ndarray  # (n, c) float64
    contract_version: int | None = None  # the sender's; None: a contract-1 block (offset 3)
    label: str = ''  # ``layout.dim[1].label`` as sent, ``'name[unit],...'``

    @property
    def sample_count(self) -> int:
        """Return the number of samples n in the block."""
        return self.samples.shape[0]

    @property
    def next_index(self) -> int:
        """Return the running index the next contiguous block starts at."""
        return self.start_index + self.samples.shape[0]

    @property
    def fs_hz(self) -> float:
        """Return the sample rate 1 / sample_period_s (Hz)."""
        return 1.0 / self.sample_period_s

    def times(self) -> np.ndarray:
        """Return the time of each sample in s, ``(start_index + i) * sample_period_s``."""
        index = self.start_index + np.arange(self.samples.shape[0], dtype=np.float64)
        return index * self.sample_period_s

    def channel(self, name: str) -> np.ndarray:
        """Return one channel by name as a (strided, read-only) view."""
        try:
            return self.samples[:, self.channels.index(name)]
        except ValueError:
            raise KeyError(f'channel {name!r} not in {self.channels!r}') from None


def block_to_msg(samples: np.ndarray, start_index: int, sample_period_s: float,
                 label: str, t0_s: float | None = None,
                 msg: Float64MultiArray | None = None) -> Float64MultiArray:
    """Return a block message holding ``samples`` (n, c) with the block header in front.

    The data field is filled through one ``array('d')`` buffer (a memcpy, a few
    microseconds for 4000 values) instead of a per-element conversion.

    Parameters
    ----------
    samples : np.ndarray, shape (n, c)
        Sample values, row ``i`` = sample ``start_index + i``; any float dtype and strides.
    start_index : int
        Running index of the first sample, 0 <= start_index < 2**53.
    sample_period_s : float
        Sample period (s), > 0.
    label : str
        Channel label ``'name[unit],...'`` with c entries (see :func:`channel_label`).
    t0_s : float, optional
        Time of the first sample (s); default ``start_index * sample_period_s``.  The rig
        passes the simulator's ``start_index / fs_hz``.
    msg : Float64MultiArray, optional
        Message to fill (a new one by default).

    Returns
    -------
    Float64MultiArray

    Raises
    ------
    ValueError
        If ``samples`` is not 2-D, the label does not have c entries, or the index or
        period is out of range.
    """
    samples = np.asarray(samples)
    if samples.ndim != 2:
        raise ValueError(f'samples.shape={samples.shape!r} must be 2-D (sample, channel)')
    n, c = samples.shape
    names, _ = parse_channel_label(label)
    if len(names) != c:
        raise ValueError(f'label={label!r} names {len(names)} channels, samples has {c}')
    start_index = int(start_index)
    if not 0 <= start_index < MAX_EXACT_INDEX:
        raise ValueError(f'start_index={start_index} is out of range: allowed 0 <= '
                         'start_index < 2**53')
    if not (math.isfinite(sample_period_s) and sample_period_s > 0):
        raise ValueError(f'sample_period_s={sample_period_s!r} must be finite and > 0 (s)')
    offset = BLOCK_HEADER_LENGTH
    buffer = array('d', bytes(8 * (offset + n * c)))
    view = np.frombuffer(buffer, dtype=np.float64)
    view[0] = start_index
    view[1] = start_index * sample_period_s if t0_s is None else t0_s
    view[2] = sample_period_s
    view[3] = CONTRACT_VERSION
    view[offset:].reshape(n, c)[...] = samples
    if msg is None:
        msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='sample', size=n, stride=n * c),
                      MultiArrayDimension(label=label, size=c, stride=c)]
    msg.layout.data_offset = offset
    msg.data = buffer
    return msg


class MessageError(ValueError):
    """A message refused by a decoder; ``reason`` is a short key for drop counters.

    Reasons: ``wrong_layout``, ``wrong_length``, ``too_large``, ``bad_header``,
    ``non_finite``, ``bad_json``, ``bad_value``, ``no_status``.
    """

    def __init__(self, reason: str, text: str) -> None:
        super().__init__(text)
        self.reason = reason


#: A block message: the message, or its serialized CDR bytes (a ``raw=True`` subscription).
BlockMessage = Union[Float64MultiArray, bytes, bytearray, memoryview]
#: CDR encapsulations read from serialized bytes by :func:`msg_to_block` itself (plain CDR,
#: big and little endian: what Fast DDS and Cyclone DDS send for ROS messages); any other
#: is deserialized by rclpy first.
_CDR_BYTE_ORDER = {b'\x00\x00': '>', b'\x00\x01': '<'}
_U32 = {order: struct.Struct(order + 'I').unpack_from for order in '<>'}


def _cdr_fields(raw: bytes | bytearray | memoryview) -> tuple | None:
    """Return ``(dims, data_offset, values)`` of a serialized Float64MultiArray (plain CDR).

    ``dims`` is a list of ``(label, size)``, ``values`` a read-only float64 view into
    ``raw``; None for an encapsulation other than plain CDR.  The layout is that of the OMG
    CDR with the alignment counted from the end of the 4-byte encapsulation header: the
    dimension count (uint32), each dimension's label (uint32 length with the NUL, bytes),
    size and stride (uint32), ``data_offset`` (uint32), the data count (uint32), the
    doubles aligned to 8.

    Raises
    ------
    MessageError
        ``wrong_layout`` if the bytes end early or a label is not UTF-8.
    """
    order = _CDR_BYTE_ORDER.get(bytes(raw[:2]))
    if order is None:
        return None
    u32 = _U32[order]
    try:
        (ndim,) = u32(raw, 4)
        if ndim > 8:
            raise MessageError('wrong_layout', f'layout.dim has {ndim} entries, a sensor '
                               'block has 2 (sample, channels)')
        pos, dims = 8, []
        for _ in range(ndim):
            (length,) = u32(raw, pos)
            if pos + 4 + length > len(raw):
                raise struct.error('label past the end')
            label = bytes(raw[pos + 4:pos + 3 + length]).decode('utf-8') if length else ''
            pos = 4 + ((pos + 4 + length - 4 + 3) & ~3)   # align 4 from the body's start
            (size,) = u32(raw, pos)
            pos += 8   # size, stride
            dims.append((label, size))
        (offset,) = u32(raw, pos)
        (count,) = u32(raw, pos + 4)
        pos = 4 + ((pos + 8 - 4 + 7) & ~7)   # align 8 from the body's start
        values = (np.frombuffer(raw, dtype=order + 'f8', count=count, offset=pos) if count
                  else np.empty(0))
    except (struct.error, UnicodeDecodeError, ValueError) as exc:
        raise MessageError('wrong_layout', f'serialized Float64MultiArray of {len(raw)} '
                           f'bytes does not decode: {exc}') from None
    return dims, offset, values


def _message_fields(msg: BlockMessage) -> tuple:
    """Return ``(dims, data_offset, values)`` of a block message or its serialized bytes."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        fields = _cdr_fields(msg)
        if fields is not None:
            return fields
        from rclpy.serialization import deserialize_message
        try:
            msg = deserialize_message(bytes(msg), Float64MultiArray)
        except Exception as exc:  # noqa: B902 - rclpy raises its own errors
            raise MessageError('wrong_layout', f'serialized message does not decode: '
                               f'{exc}') from None
    dims = [(d.label, d.size) for d in msg.layout.dim]
    data = msg.data
    values = (np.frombuffer(data, dtype=np.float64) if isinstance(data, array)
              else np.asarray(data, dtype=np.float64))
    return dims, msg.layout.data_offset, values


def msg_to_block(msg: BlockMessage) -> SensorBlockView:
    """Return the decoded block of a message from :func:`block_to_msg` (no copy of the data).

    Every field is checked before use: at most ``MAX_BLOCK_SAMPLES`` samples and
    ``MAX_BLOCK_CHANNELS`` channels, ``start_index`` an integer in ``[0, 2**53)``, ``t0_s``
    in ``[0, 1e9]`` s, ``sample_period_s`` in ``[1e-9, 1]`` s, ``contract_version`` (with a
    ``data_offset`` of 4 or more) an integer in ``[1, MAX_CONTRACT_VERSION]``, every sample
    finite; a block of contract 1 (``data_offset`` 3) decodes with ``contract_version`` None.

    ``msg`` may also be the message's serialized bytes (a ``raw=True`` subscription): plain
    CDR is read in place with :func:`numpy.frombuffer`, without building the ROS message;
    3-4 us instead of rclpy's ~30 us, the recorder node's live topics, doc/benchmarks.md.

    Raises
    ------
    MessageError
        (a ValueError) with ``reason``: ``wrong_layout`` if the layout is not ``[sample,
        channels]`` with a header of at least 3 values, ``wrong_length`` if the data length
        does not match it, ``too_large``, ``bad_header`` or ``non_finite``.
    """
    dims, offset, values = _message_fields(msg)
    if len(dims) != 2:
        raise MessageError('wrong_layout', f'layout.dim has {len(dims)} entries, a sensor '
                           'block has 2 (sample, channels)')
    n, c = int(dims[0][1]), int(dims[1][1])
    label = dims[1][0]
    if n > MAX_BLOCK_SAMPLES or c > MAX_BLOCK_CHANNELS:
        raise MessageError('too_large', f'block of {n} samples x {c} channels: allowed at '
                           f'most {MAX_BLOCK_SAMPLES} x {MAX_BLOCK_CHANNELS}')
    offset = int(offset)
    if not MIN_DATA_OFFSET <= offset <= MIN_DATA_OFFSET + 64:
        raise MessageError('wrong_layout', f'layout.data_offset={offset} must be in '
                           f'[{MIN_DATA_OFFSET}, {MIN_DATA_OFFSET + 64}] '
                           f'(header {BLOCK_HEADER_FIELDS})')
    if len(values) != offset + n * c:
        raise MessageError('wrong_length', f'len(data)={len(values)} does not match layout: '
                           f'data_offset + n * c = {offset} + {n} * {c}')
    try:
        names, units = parse_channel_label(label)
    except ValueError as exc:
        raise MessageError('wrong_layout', str(exc)) from None
    if len(names) != c:
        raise MessageError('wrong_layout', f'layout.dim[1].label={label!r} names '
                           f'{len(names)} channels, size is {c}')
    header = values[:BLOCK_HEADER_LENGTH].tolist()   # Python floats, one call
    start, t0_s, period = header[:MIN_DATA_OFFSET]
    version = None
    if offset >= BLOCK_HEADER_LENGTH:
        raw = header[BLOCK_HEADER_LENGTH - 1]
        if not (math.isfinite(raw) and raw.is_integer() and 1 <= raw <= MAX_CONTRACT_VERSION):
            raise MessageError('bad_header', f'contract_version={raw!r} must be an integer in '
                               f'[1, {MAX_CONTRACT_VERSION}]')
        version = int(raw)
    if not (math.isfinite(start) and start.is_integer() and 0 <= start < MAX_EXACT_INDEX):
        raise MessageError('bad_header', f'start_index={start!r} must be an integer in '
                           '[0, 2**53)')
    if not 0.0 <= t0_s <= MAX_BLOCK_TIME_S:  # False for NaN
        raise MessageError('bad_header', f't0_s={t0_s!r} is out of range: allowed 0 <= t0_s '
                           f'<= {MAX_BLOCK_TIME_S:g} (s)')
    if not MIN_SAMPLE_PERIOD_S <= period <= MAX_SAMPLE_PERIOD_S:  # False for NaN
        raise MessageError('bad_header', f'sample_period_s={period!r} is out of range: '
                           f'allowed {MIN_SAMPLE_PERIOD_S:g} <= sample_period_s <= '
                           f'{MAX_SAMPLE_PERIOD_S:g} (s)')
    samples = values[offset:].reshape(n, c)
    if not np.isfinite(samples).all():
        raise MessageError('non_finite', f'block at index {int(start)} holds NaN or inf')
    samples.flags.writeable = False
    return SensorBlockView(start_index=int(start), t0_s=t0_s, sample_period_s=period,
                           channels=names, units=units, samples=samples,
                           contract_version=version, label=label)


def pulses_to_msg(times_s: np.ndarray, start_index: int, sample_period_s: float,
                  msg: Float64MultiArray | None = None) -> Float64MultiArray:
    """Return a pulse message: the keyphasor times (s) of the block at ``start_index``."""
    times = np.asarray(times_s, dtype=np.float64).reshape(-1, 1)
    return block_to_msg(times, start_index, sample_period_s, KEYPHASOR_PULSES_LABEL, msg=msg)


def msg_to_pulses(msg: BlockMessage) -> tuple[int, np.ndarray]:
    """Return ``(start_index, times_s)`` of a :func:`pulses_to_msg` message (read-only).

    Raises
    ------
    ValueError
        If the message is not a block with the one channel ``pulse_time[s]``.
    """
    block = msg_to_block(msg)
    if block.channels != ('pulse_time',) or block.units != ('s',):
        raise ValueError(f'layout.dim[1].label={block.label!r} must be '
                         f'{KEYPHASOR_PULSES_LABEL!r}')
    return block.start_index, block.samples[:, 0]
