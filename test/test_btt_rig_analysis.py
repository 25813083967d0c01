# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The BTT analysis (analysis/btt/) on the rig's own BTT stream (model/btt.py).

The analysis gets the stream only. The sensor's truth (blade, exact deflection per arrival)
is used here to judge the result:

* ideal sensor: every arrival is given to the right blade, and its deflection equals the
  truth to < 0.01 um;
* realistic sensor defaults: the error rms, less each probe's fixed installation offset,
  matches :func:`predicted_deflection_noise_m` with the rig's clock, noise and OPR jitter.

The runs are at constant speed (2900 rpm) with the default mistuning, 2 s and 10 s.
"""

import math

import numpy as np
import pytest

from bladerotor_ros.analysis import btt
from bladerotor_ros.model.btt import concatenate
from bladerotor_ros.model.config import IDEALISED, RigConfig
from bladerotor_ros.model.simulation import RigSimulator


def run(settings, seconds=2.0):
    cfg = RigConfig(settings)
    sim = RigSimulator(cfg)
    blocks = [sim.step(int(cfg.sample_rate / 2)).btt for _ in range(int(2 * seconds))]
    stream = concatenate(blocks)
    config = btt.BttConfig(probe_angles_rad=tuple(cfg.btt_probe_angles_rad),
                           tip_radius_m=cfg.disk_outer_radius + cfg.blade_length,
                           blade_count=cfg.blade_count)
    result = btt.tip_deflections(stream.arrival_times_s, stream.arrival_probes,
                                 stream.opr_times_s, config)
    return cfg, stream, result


def matched(stream, result):
    """Return (truth index, found blade, found deflection) of every reported arrival."""
    ok = np.isfinite(result.time_s)
    blade = np.broadcast_to(np.arange(ok.shape[1])[None, :, None], ok.shape)[ok]
    times, found = result.time_s[ok], result.deflection_m[ok]
    truth = stream.truth
    # the reported arrivals are the truth's unmissed ones between the first and the last OPR
    # (before or after them there is no shaft angle), in time order (noise << spacing)
    inside = (truth.time_s > stream.opr_times_s[0]) & (truth.time_s < stream.opr_times_s[-1])
    reported = np.flatnonzero(~truth.missed & inside)
    assert result.arrivals_outside == np.count_nonzero(~truth.missed & ~inside)
    order = np.argsort(times)
    assert times.size == reported.size
    return reported, blade[order], found[order]


@pytest.fixture(scope='module')
def ideal():
    return run(dict(IDEALISED, mistuning=0.015))


@pytest.fixture(scope='module')
def realistic():
    return run({}, seconds=10.0)


def test_the_rig_stream_ideal_every_blade_named_and_deflections_exact(ideal):
    cfg, stream, result = ideal
    assert result.arrivals_rejected == 0
    index, blade, found = matched(stream, result)
    assert np.array_equal(blade, stream.truth.blade[index])
    err = found - stream.truth.deflection_m[index]
    assert np.max(np.abs(err)) < 1e-8                      # 0.01 um
    assert np.ptp(stream.truth.deflection_m) > 1e-6          # and there is something to see


def test_the_rig_stream_realistic_error_matches_the_noise_model(realistic):
    cfg, stream, result = realistic
    index, blade, found = matched(stream, result)
    assert np.array_equal(blade, stream.truth.blade[index])
    err = found - stream.truth.deflection_m[index]
    probe = stream.truth.probe[index]
    offset = np.array([np.mean(err[probe == p]) for p in range(len(cfg.btt_probe_angles_rad))])
    # a probe installed d psi off reads -R d psi on every blade: 5e-4 rad rms is 90 um
    assert 20e-6 < math.sqrt(np.mean(offset ** 2)) < 250e-6
    rms = math.sqrt(np.mean((err - offset[probe]) ** 2))
    speed = np.nanmean(result.speed_rad_s)
    predicted = btt.predicted_deflection_noise_m(
        speed, cfg.disk_outer_radius + cfg.blade_length, cfg.btt_arrival_noise_s,
        cfg.btt_clock_hz, opr_jitter_s=cfg.btt_opr_jitter_s)
    assert predicted == pytest.approx(2.0e-6, rel=0.1)       # 2900 rpm, 20 ns, 30 ns OPR
    # two thirds of the variance is the OPR's, shared by the 20 arrivals of a revolution:
    # 480 OPRs in 10 s know it to sqrt(2/480) = 6.5 %, so the rms is known to ~2.2 %
    assert rms == pytest.approx(predicted, rel=0.07)
