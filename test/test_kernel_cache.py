# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""kernel_cache.exercise steps the model through every compiled loop that cache_state checks.

If it misses one, the cache built at install (or by the rig's helper process) never counts as
built, and every rig start compiles that loop in its own process (benchmarks/bench_cold_start.py).
"""

import pytest

from bladerotor_ros.model import btt, kernel_cache, simulation
from bladerotor_ros.model.config import RigConfig


@pytest.mark.parametrize('values', [{}, {'crack_depth_ratio': 0.3}, {'speed_rpm': 100.0}])
def test_exercise_calls_both_loops(monkeypatch, values):
    calls = {'crack_kernel': 0, 'modal_rows': 0, 'window_scratch': 0, 'periodic_arrivals': 0,
             'solve_arrivals': 0}

    def counted(name, function):
        def call(*args):
            calls[name] += 1
            return function(*args)
        return call

    monkeypatch.setattr(simulation, '_crack_kernel',
                        counted('crack_kernel', simulation._crack_kernel))
    monkeypatch.setattr(simulation, '_modal_rows', counted('modal_rows', simulation._modal_rows))
    for name in ('window_scratch', 'periodic_arrivals', 'solve_arrivals'):   # the BTT's
        monkeypatch.setattr(btt, name, counted(name, getattr(btt, name)))
    config = RigConfig.from_mapping(values)
    assert config.speed_ramp_rate > 0   # a runtime speed change is a ramp by default
    kernel_cache.exercise(simulation.RigSimulator(config))
    assert all(calls.values()), calls
    assert {f.__name__ for f in kernel_cache.LOOPS} == set(calls)
