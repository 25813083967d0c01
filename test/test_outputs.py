# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Atomic outputs: a signal while a temporary file is being created is held, not lost."""

import os
import signal
import threading

import pytest

from bladerotor_ros.common import outputs


def _signal_self_with_a_second_thread_alive(signum):
    """Send ``signum`` to this process while another thread (as OpenBLAS starts) runs.

    The kernel hands a process signal to any thread that does not block it; Python then
    raises it in the main thread at its next check, wherever that thread is.
    """
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        os.kill(os.getpid(), signum)
        for _ in range(200000):  # bytecode: Python checks its pending signals meanwhile
            pass
    finally:
        stop.set()
        other.join()


def test_a_ctrl_c_inside_a_deferred_block_is_raised_after_it():
    done = []
    # Python's own Ctrl-C handler, also where this runs as a script's background job (which
    # starts with SIGINT ignored)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            with outputs._signals_deferred():
                _signal_self_with_a_second_thread_alive(signal.SIGINT)
                done.append('block finished')
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)
    assert done == ['block finished']


def test_an_ignored_signal_stays_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with outputs._signals_deferred():
            _signal_self_with_a_second_thread_alive(signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_a_sigterm_handler_runs_after_the_block():
    seen = []
    previous = signal.signal(signal.SIGTERM, lambda s, f: seen.append(('handler', s)))
    try:
        with outputs._signals_deferred():
            _signal_self_with_a_second_thread_alive(signal.SIGTERM)
            seen.append('block finished')
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert seen == ['block finished', ('handler', signal.SIGTERM)]


def _write(target, blocks, extras, length=None):
    columns = list(blocks[0])
    rows = sum(len(b[columns[0]]) for b in blocks) if length is None else length
    with outputs.NpzStreamWriter(target, columns, rows) as writer:
        for block in blocks:
            writer.append(block)
        writer.finish(extras)
    return writer


def test_the_stream_writer_round_trips_exactly_what_savez_writes(tmp_path):
    """Values, keys, their order and dtypes: member for member what ``numpy.savez`` wrote."""
    import zipfile

    import numpy as np

    rng = np.random.default_rng(3)
    columns = {'t': np.arange(25003) / 1e4, 'x': rng.standard_normal(25003) * 1e-6,
               'speed': np.full(25003, 303.7)}
    cuts = [0, 1, 10000, 10000, 20000, 25003]  # uneven blocks, one of them empty
    blocks = [{k: v[a:b] for k, v in columns.items()} for a, b in zip(cuts, cuts[1:])]
    extras = {'sample_rate': 1e4, 'keyphasor_times_s': rng.uniform(size=7),
              'vane_count': 7, 'config': '{"a": 1}', 'empty': np.zeros(0)}
    target = tmp_path / 'run.npz'
    _write(target, blocks, extras)
    reference = tmp_path / 'ref.npz'
    np.savez(reference, **columns, **extras)
    with zipfile.ZipFile(target) as a, zipfile.ZipFile(reference) as b:
        assert a.testzip() is None                      # every CRC-32 right
        assert a.namelist() == b.namelist()
        for name in b.namelist():
            assert a.read(name) == b.read(name), name
        assert {i.compress_type for i in a.infolist()} == {zipfile.ZIP_STORED}
    with np.load(target) as got:
        assert got.files == [*columns, *extras]
        for name, value in {**columns, **extras}.items():
            assert got[name].dtype == np.asarray(value).dtype, name
            np.testing.assert_array_equal(got[name], value)


@pytest.mark.parametrize('memory_bytes', [0, 20_000, 1 << 30])
def test_growing_columns_are_spooled_and_written_as_savez_would(tmp_path, memory_bytes):
    """Event columns of unknown length: member for member what savez writes.

    Spooled at every block (0), spooled then held (20 kB: the first and third blocks'
    21 kB and 41 kB of events go to the spools, the last 1.6 kB is held), or all held.
    They follow the fixed columns; nothing but the target is left in the directory.
    """
    import zipfile

    import numpy as np

    rng = np.random.default_rng(5)
    columns = {'t': np.arange(3000) / 1e3}
    events = {'arrival_times_s': np.sort(rng.uniform(0, 3, 4001)),
              'arrival_probes': rng.integers(0, 4, 4001).astype('<i8'),
              'missed': rng.uniform(size=333) < 0.5, 'never': np.zeros(0)}
    dtypes = {'arrival_times_s': '<f8', 'arrival_probes': '<i8', 'missed': '|b1',
              'never': '<f8'}
    extras = {'sample_rate': 1e3, 'config': '{}'}
    target = tmp_path / 'run.npz'
    with outputs.NpzStreamWriter(target, ['t'], 3000, dtypes, memory_bytes) as writer:
        # the events of each block: uneven cuts, some empty, one column never extended
        cuts = {'arrival_times_s': [0, 1333, 1333, 3900, 4001],
                'arrival_probes': [0, 1333, 1333, 3900, 4001], 'missed': [0, 111, 111, 300, 333]}
        for k, (a, b) in enumerate([(0, 1000), (1000, 1000), (1000, 2500), (2500, 3000)]):
            writer.append({'t': columns['t'][a:b]})
            writer.extend({name: events[name][c[k]:c[k + 1]] for name, c in cuts.items()})
        writer.finish(extras)
    reference = tmp_path / 'ref.npz'
    np.savez(reference, **columns, **events, **extras)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['ref.npz', 'run.npz']
    with zipfile.ZipFile(target) as a, zipfile.ZipFile(reference) as b:
        assert a.testzip() is None
        assert a.namelist() == b.namelist()
        for name in b.namelist():
            assert a.read(name) == b.read(name), name
    with pytest.raises(ValueError, match="'x' is not a growing column"):
        with outputs.NpzStreamWriter(tmp_path / 'bad.npz', ['t'], 0, dtypes) as writer:
            writer.extend({'x': np.zeros(1)})


def test_the_stream_writer_writes_an_empty_record(tmp_path):
    import numpy as np

    _write(tmp_path / 'run.npz', [{'x': np.zeros(0)}], {'n': 0})
    with np.load(tmp_path / 'run.npz') as got:
        assert got['x'].shape == (0,) and got['n'] == 0


@pytest.mark.parametrize('rows, message', [(3, '4 rows appended: the file was laid out for '
                                                'length=3'),
                                           (5, '4 rows appended, length=5 announced')])
def test_the_stream_writer_refuses_a_record_of_another_length(tmp_path, rows, message):
    import numpy as np

    with pytest.raises(ValueError, match=message):
        _write(tmp_path / 'run.npz', [{'x': np.ones(2)}, {'x': np.ones(2)}], {}, rows)


def test_an_interrupted_stream_write_leaves_the_previous_file_intact(tmp_path):
    import numpy as np

    target = tmp_path / 'run.npz'
    target.write_bytes(b'previous result')
    with pytest.raises(KeyboardInterrupt):
        with outputs.atomic_path(target) as tmp, \
                outputs.NpzStreamWriter(tmp, ['x'], 4) as writer:
            writer.append({'x': np.ones(2)})
            assert tmp.stat().st_size > 0           # the half file, under the hidden name
            raise KeyboardInterrupt
    assert [p.name for p in tmp_path.iterdir()] == ['run.npz']
    assert target.read_bytes() == b'previous result'
