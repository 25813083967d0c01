# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""model/jit.py: a cached loop's numba cache is emptied when a file of its callees is newer."""

import os
import types

from bladerotor_ros.model.jit import drop_stale_cache


def _dispatcher(index_path, flushed):
    cache_file = types.SimpleNamespace(_index_path=str(index_path))
    cache = types.SimpleNamespace(_cache_file=cache_file, flush=lambda: flushed.append(1))
    return types.SimpleNamespace(_cache=cache)


def test_a_callee_edited_after_the_cache_empties_it(tmp_path):
    index, callee = tmp_path / 'kernel.nbi', tmp_path / 'callee.py'
    index.write_bytes(b'')
    callee.write_text('')
    os.utime(index, (1000.0, 1000.0))
    os.utime(callee, (2000.0, 2000.0))              # edited after the cache was written
    flushed = []
    assert drop_stale_cache(_dispatcher(index, flushed), str(callee)) is True
    assert flushed == [1]


def test_an_older_callee_or_no_cache_leaves_it(tmp_path):
    index, callee = tmp_path / 'kernel.nbi', tmp_path / 'callee.py'
    index.write_bytes(b'')
    callee.write_text('')
    os.utime(callee, (1000.0, 1000.0))
    os.utime(index, (2000.0, 2000.0))
    flushed = []
    assert drop_stale_cache(_dispatcher(index, flushed), str(callee)) is False
    assert drop_stale_cache(_dispatcher(tmp_path / 'none.nbi', flushed), str(callee)) is False
    assert drop_stale_cache(lambda: None, str(callee)) is False      # plain Python: no cache
    assert flushed == []
