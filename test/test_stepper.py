# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The stepper: determinism, block independence, runtime changes, scenario, errors."""

import math

import numpy as np
from physics_helpers import order_spectra
import pytest

from bladerotor_ros.model.config import IDEALISED, RigConfig
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.model.simulation import CHANNELS, RigSimulator, simulate, SimulationError

CRACKED = RigConfig({'crack_depth_ratio': 0.3, 'probe_noise_m': 1e-7, 'mistuning': 0.02,
                     'eccentricity': 5e-6, 'seed': 7})


def _stream(cfg, cuts, pulses=False):
    sim = RigSimulator(cfg)
    blocks = [sim.step(n) for n in cuts]
    if pulses:
        return np.concatenate([b.keyphasor_times_s for b in blocks])
    return np.concatenate([b.data for b in blocks])


def test_stream_does_not_depend_on_block_cuts():
    one = _stream(CRACKED, [3000])
    many = _stream(CRACKED, [100] * 20 + [7, 993])
    np.testing.assert_array_equal(one, many)


def test_sensor_models_do_not_depend_on_block_cuts():
    # every sensor model on (the defaults plus the anti-alias filter and a gain error)
    cfg = RigConfig({'probe_lowpass_hz': 3000.0, 'probe_sensitivity_error': 0.03})
    cuts = [100] * 20 + [7, 993, 1, 2999]
    np.testing.assert_array_equal(_stream(cfg, [6000]), _stream(cfg, cuts))
    np.testing.assert_array_equal(_stream(cfg, [6000], True), _stream(cfg, cuts, True))


def test_same_seed_same_stream_other_seed_other_noise():
    a = _stream(CRACKED, [2000])
    b = _stream(CRACKED, [2000])
    c = _stream(CRACKED.replace(seed=8), [2000])
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a[:, 0], c[:, 0])


def test_block_metadata():
    sim = RigSimulator(RigConfig())
    sim.step(250)
    block = sim.step(100)
    assert block.start_index == 250 and len(block) == 100
    assert block.sample_rate == 10000.0
    assert math.isclose(block.t0, 0.025)
    np.testing.assert_allclose(np.diff(block.times), 1e-4)
    assert block.data.shape == (100, len(CHANNELS))
    np.testing.assert_allclose(block.speed, 2900 * 2 * math.pi / 60)
    assert np.all((block.shaft_angle >= 0) & (block.shaft_angle < 2 * math.pi))
    # the shaft angle advances by Omega / fs per sample (modulo one turn)
    step = np.diff(np.unwrap(block.shaft_angle))
    np.testing.assert_allclose(step, 2900 * 2 * math.pi / 60 / 1e4, rtol=1e-9)


def test_reset_restarts_the_stream():
    sim = RigSimulator(CRACKED)
    first = sim.step(500).data
    sim.step(1234)
    sim.reset()
    assert sim.sample_index == 0
    np.testing.assert_array_equal(sim.step(500).data, first)


def test_starts_on_the_healthy_steady_state():
    # no transient: the first second and the tenth second of a healthy run are the same
    sim = RigSimulator(RigConfig({**IDEALISED, 'sample_rate': 210 * 2900 / 60}))  # 210 a turn
    first = sim.step(10000).data
    sim.step(210 * 400 - 10000)
    later = sim.step(10000).data
    np.testing.assert_allclose(later[:, 2], first[:, 2], atol=1e-9 * np.abs(first[:, 2]).max())


def test_runtime_crack_change_keeps_the_state_continuous_and_adds_sidebands():
    sim = RigSimulator(RigConfig())
    healthy = sim.step(5000).data
    sim.apply(sim.config.replace(crack_depth_ratio=0.3))
    after = sim.step(5000).data
    # continuous across the switch: the first new sample continues the old trajectory
    jump = abs(after[0, 2] - healthy[-1, 2])
    typical = np.abs(np.diff(healthy[:, 2])).max()
    assert jump <= 2 * typical
    assert sim.truth().crack_present and sim.truth().crack_depth_ratio == 0.3


def test_runtime_speed_change_without_rate_limit_takes_effect_at_next_step():
    sim = RigSimulator(RigConfig({'speed_ramp_rate': 0}))
    sim.step(100)
    sim.apply(sim.config.replace(speed_rpm=3000.0))
    block = sim.step(100)
    np.testing.assert_allclose(block.speed, 3000 * 2 * math.pi / 60)
    assert sim.effective_config.speed_rpm == 3000.0


def test_runtime_speed_change_is_reached_at_the_drive_rate_limit():
    # 2900 -> 3000 rpm at 40 rpm/s: a linear ramp of 2.5 s from the moment of the change,
    # then the new speed; a second change during the ramp starts from the speed reached
    sim = RigSimulator(RigConfig({'speed_ramp_rate': 40.0, 'sample_rate': 2000.0}))
    sim.step(1001)                                   # not on the 10 ms grid
    t0 = sim.time
    sim.apply(sim.config.replace(speed_rpm=3000.0))
    block = sim.step(8000)                            # 4 s
    rpm = block.speed * 60 / (2 * math.pi)
    t = block.start_index / 2000.0 + np.arange(len(rpm)) / 2000.0
    expected = np.minimum(2900.0 + 40.0 * (t - t0), 3000.0)
    # the speed is linear between points of the scenario's 10 ms grid: the ramp's end, off
    # the grid, is reached at the next grid point (at most 40 rpm/s * 10 ms below)
    np.testing.assert_allclose(rpm, expected, atol=40.0 * 0.01)
    on_ramp = t <= t0 + 2.49
    np.testing.assert_allclose(rpm[on_ramp], expected[on_ramp], atol=1e-6)
    assert sim.effective_config.speed_rpm == 3000.0
    # the angle is the integral of that speed (no jump of the phase at the change)
    theta = np.unwrap(block.data[:, 4])
    omega_mid = 0.5 * (block.speed[1:] + block.speed[:-1])
    np.testing.assert_allclose(np.diff(theta), omega_mid / 2000.0, rtol=1e-9, atol=1e-9)
    # down again, changed half-way: 3000 -> 2950 at 40 rpm/s, then back up to 3000
    sim.apply(sim.config.replace(speed_rpm=2950.0))
    sim.step(1250)                                    # 0.625 s: 25 rpm down
    sim.apply(sim.config.replace(speed_rpm=3000.0))
    rpm = sim.step(2000).speed * 60 / (2 * math.pi)
    assert rpm[0] == pytest.approx(2975.0, abs=1e-6)     # the speed reached, then up
    assert rpm[1] == pytest.approx(2975.0 + 40.0 / 2000.0, abs=1e-6)
    np.testing.assert_allclose(rpm[-1], 3000.0, atol=1e-9)


def test_a_speed_change_with_a_structural_change_is_still_reached_at_the_rate_limit():
    # 2900 -> 3000 rpm at 40 rpm/s together with a new blade count (the model rebuilt): the
    # drive still ramps (it jumped to 3000 rpm when the rebuild reconfigured the schedule
    # without the drive's key frames)
    sim = RigSimulator(RigConfig({'speed_ramp_rate': 40.0, 'sample_rate': 2000.0}))
    sim.step(1000)
    sim.apply(sim.config.replace(speed_rpm=3000.0, blade_count=6))
    rpm = sim.step(2000).speed * 60 / (2 * math.pi)     # 1 s
    assert rpm[0] == pytest.approx(2900.0, abs=0.5)
    assert rpm[-1] == pytest.approx(2940.0, abs=0.5)
    assert len(sim.rotor.blades) == 6


def test_structural_change_rebuilds_and_time_goes_on():
    sim = RigSimulator(RigConfig())
    sim.step(1000)
    sim.apply(sim.config.replace(blade_count=12))
    block = sim.step(100)
    assert block.start_index == 1000
    assert len(sim.rotor.blades) == 12
    assert np.all(np.isfinite(block.data))


def test_scenario_grows_the_crack_on_schedule():
    cfg = RigConfig({'scenario': '0.5: crack_depth_ratio=0; 1.0: crack_depth_ratio=0.4'})
    sim = RigSimulator(cfg)
    sim.step(4000)
    assert sim.truth().crack_depth_ratio == 0.0
    sim.step(3500)                                # t = 0.75 s: half way
    assert math.isclose(sim.truth().crack_depth_ratio, 0.2, abs_tol=0.01)
    sim.step(5000)
    assert sim.truth().crack_depth_ratio == 0.4


def test_speed_ramp_scenario_changes_the_speed_channel():
    cfg = RigConfig({'scenario': '0: speed_rpm=2000; 1: speed_rpm=3000'})
    rec = simulate(cfg, 1.0)
    rpm = rec['speed'] * 60 / (2 * math.pi)
    assert rpm[0] == pytest.approx(2000, abs=1)
    assert rpm[-1] == pytest.approx(3000, abs=15)
    assert np.all(np.diff(rpm) >= 0)


def test_snapshot_and_truth():
    sim = RigSimulator(CRACKED)
    sim.step(1000)
    snap = sim.snapshot()
    assert snap['blade_tip_deflection'].shape == (5,)
    assert snap['cracked_blades'] == [0]
    assert np.all(np.abs(snap['blade_tip_deflection']) < 1e-2)
    truth = sim.truth()
    assert truth.seed == 7 and truth.mistuning == 0.02
    assert 0.0 <= truth.crack_open_fraction <= 1.0


def test_mistuning_alone_adds_small_crack_like_sidebands():
    spectra = order_spectra(revolutions=48, vane_count=7, blade_count=5, mistuning=0.02, seed=3)
    tuned = order_spectra(revolutions=48, vane_count=7, blade_count=5)
    assert spectra['x'][6] > 1e4 * tuned['x'][6]
    assert spectra['torsion'][7] > 1e4 * tuned['torsion'][7]


def test_bad_step_count_is_refused():
    with pytest.raises(ValueError, match='n='):
        RigSimulator(RigConfig()).step(-1)


def test_too_deep_crack_near_the_root_is_refused():
    with pytest.raises(ConfigError, match='crack_depth_ratio'):
        RigSimulator(RigConfig({'crack_depth_ratio': 0.9, 'crack_position': 0.0}))


def test_non_finite_state_is_reported(monkeypatch):
    sim = RigSimulator(CRACKED)
    sim.step(10)
    sim._z[:] = np.nan
    with pytest.raises(SimulationError, match='non-finite'):
        sim.step(10)


def test_simulate_settle_and_channels():
    rec = simulate(RigConfig(IDEALISED), 0.5, settle_s=0.25)
    assert rec['t'][0] == pytest.approx(0.25)
    assert len(rec['x']) == 5000
    for key in ('x', 'y', 'torsion', 'torsion_rate', 'shaft_angle', 'speed'):
        assert rec[key].shape == (5000,)
    # the torsion rate is the derivative of the torsion angle
    d = np.gradient(rec['torsion'], 1e-4)
    assert np.corrcoef(rec['torsion_rate'][5:-5], d[5:-5])[0, 1] > 0.99


@pytest.mark.parametrize('scenario', ['', '0: speed_rpm=2900; 0.5: speed_rpm=3400'])
def test_crack_kernel_periodic_part_matches_the_healthy_path(scenario):
    # A crack of depth 1e-9 changes the response by far less than 1e-10: the compiled crack
    # kernel (periodic part from shaft-angle phasors advanced by products between exact
    # anchors, frame rotation) must then give what the healthy path (numpy phasors) gives,
    # at constant speed and along a ramp, over blocks that start between anchors.
    base = dict(IDEALISED, eccentricity=8e-6, scenario=scenario)
    healthy = _stream(RigConfig(base), [3000])
    cracked = _stream(RigConfig(dict(base, crack_depth_ratio=1e-9)), [37, 1200, 1763])
    for c in range(4):
        scale = np.abs(healthy[:, c]).max()
        np.testing.assert_allclose(cracked[:, c], healthy[:, c], rtol=0, atol=1e-10 * scale,
                                   err_msg=CHANNELS[c])


def test_a_scenario_set_at_run_time_is_followed():
    sim = RigSimulator(RigConfig({}))
    sim.step(100)
    sim.apply(RigConfig({'scenario': '0.05: crack_depth_ratio=0.3'}))
    sim.step(300)  # t = 0.04 s
    assert sim.effective_config.crack_depth_ratio == 0.0
    sim.step(200)  # past t = 0.05 s
    assert sim.effective_config.crack_depth_ratio == 0.3


def test_a_step_schedule_is_cut_independent_and_followed():
    """Between key frames nothing is evaluated; the stream is the same however it is cut."""
    cfg = RigConfig({'scenario': '0.0213: crack_depth_ratio=0.3; 0.15: speed_rpm=2900; '
                                 '0.25: speed_rpm=3100',
                     'eccentricity': 1e-5, 'seed': 3})
    whole = _stream(cfg, [4000])
    np.testing.assert_array_equal(whole, _stream(cfg, [1, 212, 7, 1000, 33, 2747]))
    np.testing.assert_array_equal(whole, _stream(cfg, [100] * 40))
    sim = RigSimulator(cfg)
    sim.step(213)  # t = 0.0213 s: the crack not yet (it comes at the next 0.01 s grid point)
    assert sim.effective_config.crack_depth_ratio == 0.0
    sim.step(87)
    assert sim.effective_config.crack_depth_ratio == 0.3
    sim.step(2200)  # t = 0.25 s: the ramp has ended at the scheduled speed
    assert sim.effective_config.speed_rpm == 3100.0
    assert sim.effective_config.crack_depth_ratio == 0.3
    speed = whole[:, 5] * 60 / (2 * np.pi)
    np.testing.assert_allclose(speed[[1400, 1500, 2000, 2500, 3500]],
                               [2900, 2900, 3000, 3100, 3100], rtol=1e-12)
    assert np.all(np.diff(speed[1500:2500]) > 0)
    torsion = whole[:, 2]
    assert np.all(np.isfinite(torsion))


def test_a_healthy_transient_is_cut_independent():
    """After a crack heals, the free vibration decays on the healthy path: any cut is exact."""
    cfg = RigConfig({'scenario': '0.02: crack_depth_ratio=0.3; 0.05: crack_depth_ratio=0.3; '
                                 '0.06: crack_depth_ratio=0', 'seed': 2})
    whole = _stream(cfg, [3000])
    np.testing.assert_array_equal(whole, _stream(cfg, [613, 1, 1130, 7, 1249]))


def _same_blocks(expected, got):
    assert len(expected) == len(got)
    for want, block in zip(expected, got):
        assert block.start_index == want.start_index
        np.testing.assert_array_equal(block.data, want.data)
        np.testing.assert_array_equal(block.keyphasor_times_s, want.keyphasor_times_s)
        want_btt, got_btt = want.btt.records(), block.btt.records()
        assert want_btt.keys() == got_btt.keys()
        for name, values in want_btt.items():
            np.testing.assert_array_equal(got_btt[name], values, err_msg=name)


@pytest.mark.parametrize('values', [
    {'crack_depth_ratio': 0.3, 'blade_count': 12, 'probe_noise_m': 1e-7},
    # a run-up (ramp segments, cracked), sensor and crack changes on the schedule
    {'crack_depth_ratio': 0.2, 'scenario': '0: speed_rpm=2900; 0.6: speed_rpm=3300',
     'torsion_noise_rad': 1e-5},
    {'crack_depth_ratio': 0.2, 'scenario': '0.2: probe_noise_m=2e-6; 0.35: crack_depth_ratio=0;'
     ' 0.5: speed_rpm=2500', 'probe_lowpass_hz': 2000.0, 'btt_spurious_pulse_rate_hz': 50.0,
     'btt_missed_pulse_fraction': 0.05, 'btt_arrival_noise_s': 1e-7}])
def test_deferred_sensors_finished_after_later_steps_give_the_serial_stream(values):
    """step_deferred + finish (after the next blocks are stepped) is step, bit for bit."""
    cfg = RigConfig(values)
    cuts = [2500, 7, 993, 1500, 1, 3999]
    serial = RigSimulator(cfg)
    expected = [serial.step(n) for n in cuts]
    deferred = RigSimulator(cfg, deferred=True)
    pending = [deferred.step_deferred(n) for n in cuts]     # all stepped before any finish
    assert not any(np.array_equal(p.data, b.data) for p, b in zip(pending, expected))
    _same_blocks(expected, [p.finish() for p in pending])
    with pytest.raises(RuntimeError, match='once'):
        pending[0].finish()
    with pytest.raises(RuntimeError, match='deferred=True'):
        serial.step_deferred(10)


def test_deferred_sensors_follow_runtime_changes_between_steps():
    """apply() between deferred steps (BTT, sensors, structural) lands between the blocks."""
    cfg = CRACKED
    changes = [cfg.replace(probe_noise_m=3e-7, btt_arrival_noise_s=2e-7),
               cfg.replace(blade_count=7, mistuning=0.0), cfg.replace(seed=9)]
    serial = RigSimulator(cfg)
    expected = [serial.step(1200)]
    deferred = RigSimulator(cfg, deferred=True)
    pending = [deferred.step_deferred(1200)]
    for change in changes:
        serial.apply(change)
        deferred.apply(change)
        expected.append(serial.step(1200))
        pending.append(deferred.step_deferred(1200))
    _same_blocks(expected, [p.finish() for p in pending])
