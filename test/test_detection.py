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
"""Law-aware crack detection: synthetic spectra for the logic, the simulator for the physics."""

import numpy as np
import pytest

from bladerotor_ros.analysis.baseline import Baseline
from bladerotor_ros.analysis.detector import CrackDetector
from bladerotor_ros.analysis.feed import MonitorFeed
from bladerotor_ros.analysis.indicators import crack_indicators, indicator_label
from bladerotor_ros.analysis.monitor_config import MonitorConfig
from bladerotor_ros.analysis.spectral import order_spectra, OrderSpectrum
from bladerotor_ros.apps.analyze import analyze_arrays
from bladerotor_ros.model.config import IDEALISED, RigConfig
from bladerotor_ros.model.laws import order_law
from bladerotor_ros.model.parameters import ConfigError
from bladerotor_ros.model.simulation import simulate

R = 32          # window revolutions
N_BINS = 128 * R + 1
FS = 10000.0
SHAFT = 2 * np.pi * 2900 / 60
CHANNELS = ('x', 'y', 'torsion_angle', 'torsion_rate')


def spectrum(index, lines=None, noise=1e-9, seed=None):
    """Return a synthetic order spectrum (window number index) with noise and lines."""
    rng = np.random.default_rng(index if seed is None else seed)
    phasors = noise * (rng.standard_normal((4, N_BINS)) + 1j * rng.standard_normal((4, N_BINS)))
    phasors /= np.sqrt(2)
    for (row, order), value in (lines or {}).items():
        phasors[row, order * R] += value
    hop_samples = 8 * FS * 2 * np.pi / SHAFT
    end = 32 * FS * 2 * np.pi / SHAFT + index * hop_samples
    return OrderSpectrum(np.arange(N_BINS) / R, np.abs(phasors), R, end - 32 * FS * 2 * np.pi
                         / SHAFT, end, FS, 1, phasors)


def feed(detector, count, lines=None, start=0, noise=1e-9):
    out = []
    for i in range(start, start + count):
        out.append(detector.update(spectrum(i, lines, noise), CHANNELS))
    return out


def config(**kw):
    # single-spectrum changes (no vector averaging) unless a test sets vector_averages
    base = {'vane_count': 7, 'blade_count': 5, 'baseline_duration': 3.0, 'vector_averages': 1}
    base.update(kw)
    return MonitorConfig(base)


def test_indicators_follow_the_law_and_never_include_1x():
    law = order_law(7, 5, max_order=60, harmonics=2)
    ind = crack_indicators(law, CHANNELS)
    lateral = sorted({i.order for i in ind if i.kind == 'lateral'})
    torsion = sorted({i.order for i in ind if i.kind == 'torsion'})
    assert lateral == [6, 8, 13]          # 15 = 2*7+1 is an aero order for 7/5
    assert torsion == [7, 14]             # 35 = lcm(7, 5) would be aero
    assert 1 not in lateral
    assert {i.channel for i in ind if i.kind == 'torsion'} == {'torsion_angle', 'torsion_rate'}
    law55 = order_law(5, 5, max_order=60, harmonics=2)
    ind55 = crack_indicators(law55, CHANNELS)
    assert sorted({i.order for i in ind55 if i.kind == 'lateral'}) == [4, 6, 9, 11]
    assert [i for i in ind55 if i.kind == 'torsion'] == []   # every k*5 is a multiple of 5
    labels = {i.order: indicator_label(i.harmonic, i.sideband) for i in ind}
    assert labels[6] == 'N_s-1' and labels[8] == 'N_s+1' and labels[13] == '2N_s-1'
    assert labels[14] == '2N_s'
    with pytest.raises(ValueError, match='channel'):
        crack_indicators(law, ['z'])


@pytest.mark.parametrize('mode', ['amplitude', 'vector'])
def test_new_sidebands_raise_the_alarm_after_persistence(mode):
    det = CrackDetector(config(baseline_mode=mode, persistence=3), CHANNELS)
    healthy = feed(det, 25)
    assert healthy[0].learning and 'learning' in healthy[0].message
    assert all(a.level == 'OK' for a in healthy)
    assert not healthy[-1].learning
    crack = {(0, 6): 5e-8, (0, 8): 4e-8j, (1, 6): 5e-8, (1, 8): 4e-8}
    after = feed(det, 5, crack, start=25)
    assert [a.level for a in after[:2]] == ['OK', 'OK']      # persistence 3
    assert after[2].level == 'ERROR' and after[2].crack_detected
    assert after[2].active_keys == (('lateral', 6), ('lateral', 8))
    msg = after[2].message
    assert msg.startswith('lateral 6x and 8x (N_s-1, N_s+1) risen ')
    assert 'dB over baseline: a mistuned blade modulates the 7x blade load by the rotation' \
        in msg and msg.endswith('crack suspected')
    readings = {(r.indicator.channel, r.indicator.order): r for r in after[2].readings}
    assert readings[('x', 6)].snr_db > 30 and readings[('x', 6)].over_baseline_db > 20
    assert readings[('x', 13)].active is False


def test_hysteresis_keeps_the_alarm_until_the_line_falls_well_below():
    det = CrackDetector(config(baseline_mode='amplitude', persistence=2, snr_threshold_db=12,
                               hysteresis_db=6), CHANNELS)
    feed(det, 25)
    floor = 1e-9 * 1.18  # median of the Rayleigh noise amplitude (sigma 1e-9)
    on = {(0, 6): 20 * floor, (0, 8): 20 * floor}
    assert feed(det, 3, on, start=25)[-1].level == 'ERROR'
    # 9 dB over the floor: below the 12 dB threshold but above threshold - hysteresis
    half = {(0, 6): 2.8 * floor, (0, 8): 2.8 * floor}
    still = feed(det, 4, half, start=28, noise=1e-12)
    assert all(a.level == 'ERROR' for a in still)
    gone = feed(det, 3, None, start=32)
    assert gone[-1].level == 'OK' and not gone[-1].crack_detected


def test_eccentricity_1x_and_aero_orders_never_alarm():
    det = CrackDetector(config(), CHANNELS)
    feed(det, 25)
    huge = {(0, 1): 1e-4, (1, 1): 1e-4j, (0, 15): 1e-6, (1, 20): 1e-6, (2, 35): 1e-5,
            (3, 35): 1e-3}
    out = feed(det, 10, huge, start=25)
    assert all(a.level == 'OK' for a in out)
    assert out[-1].one_x['x'] == pytest.approx(1e-4, rel=0.01)
    assert '1x = 0.0001 m is eccentricity (Fig. 6d), never a crack indicator' in out[-1].message


def test_one_order_gives_warn_two_orders_give_the_alarm():
    det = CrackDetector(config(), CHANNELS)
    feed(det, 25)
    one = feed(det, 4, {(2, 14): 1e-7, (3, 14): 1e-5}, start=25)
    assert one[-1].level == 'WARN' and not one[-1].crack_detected
    assert 'torsion 14x (2N_s)' in one[-1].message and 'lcm(N_s, N_d)=35' in one[-1].message
    two = feed(det, 4, {(2, 14): 1e-7, (3, 14): 1e-5, (2, 7): 1e-7}, start=29)
    assert two[-1].level == 'ERROR'


@pytest.mark.parametrize('mode', ['amplitude', 'vector'])
def test_mistuned_healthy_lines_are_learned_not_alarmed(mode):
    mistuned = {(0, 6): 3e-8, (0, 8): 2e-8j, (1, 6): 3e-8j, (1, 8): 2e-8, (2, 7): 1e-6}
    det = CrackDetector(config(baseline_mode=mode), CHANNELS)
    feed(det, 25, mistuned)
    stay = feed(det, 40, mistuned, start=25)
    assert all(a.level == 'OK' for a in stay)
    r = {(x.indicator.channel, x.indicator.order): x for x in stay[-1].readings}
    assert r[('x', 6)].snr_db > 20                        # a real line, far above noise
    assert abs(r[('x', 6)].over_baseline_db) < 1          # but as it was when healthy
    # the same lines grown by a crack (in phase): alarm
    grown = {k: 3 * v for k, v in mistuned.items()}
    assert feed(det, 3, grown, start=65)[-1].level == 'ERROR'


def test_vector_mode_sees_a_change_of_phase_that_amplitude_misses():
    before = {(0, 6): 3e-8, (1, 6): 3e-8, (0, 8): 3e-8, (1, 8): 3e-8}
    after = {k: v * np.exp(2.5j) for k, v in before.items()}    # same size, new phase
    results = {}
    for mode in ('amplitude', 'vector'):
        # the per-order tests only: the joint test is a vector test in either mode
        for budget in (0.0, 1e-3):
            det = CrackDetector(config(baseline_mode=mode, joint_false_alarms_per_hour=budget),
                                CHANNELS)
            feed(det, 25, before)
            results[mode, budget] = feed(det, 4, after, start=25)[-1]
    assert {mode: results[mode, 0.0].level for mode in ('amplitude', 'vector')} == {
        'amplitude': 'OK', 'vector': 'ERROR'}
    assert results['amplitude', 1e-3].level == 'ERROR'
    assert results['amplitude', 1e-3].joint_active


def test_vector_average_moves_over_vector_averages_spectra_and_cuts_the_noise():
    """After a step of the lines, the averaged change grows by 1/M per spectrum (by hand)."""
    before = {(0, 6): 3e-8, (1, 6): 3e-8}
    after = {k: 4 * v for k, v in before.items()}            # change 9e-8 once fully in
    det = CrackDetector(config(vector_averages=4), CHANNELS)
    feed(det, 25, before)
    feed(det, 4, before, start=25)                           # the average holds 4 healthy
    changes = []
    for i in range(29, 35):
        reading = {(r.indicator.channel, r.indicator.order): r
                   for r in det.update(spectrum(i, after), CHANNELS).readings}
        changes.append(reading[('x', 6)].change)
    np.testing.assert_allclose(changes, [9e-8 * k / 4 for k in (1, 2, 3, 4, 4, 4)],
                               atol=3e-9)                    # noise 1e-9 per bin
    # its noise: 4 spectra hop 8 of a 32-rev window are one independent window (m = 1), the
    # n baseline spectra n * 8/32: change noise = floor * sqrt(1 + 4/n)
    r = reading[('x', 6)]
    n = det.baseline.spectra
    assert n >= 12
    assert r.change_snr_db == pytest.approx(
        20 * np.log10(r.change / (r.floor * np.sqrt(1 + 4 / n))), abs=0.01)


def test_a_stream_that_starts_late_learns_its_own_baseline():
    """Torsion data arriving after the lateral baseline is done must not alarm on its lines."""
    det = CrackDetector(config(), CHANNELS)
    lateral = ('x', 'y')
    torsion = ('torsion_angle', 'torsion_rate')
    for i in range(25):
        a = det.update(spectrum(i), lateral)
    assert not det.channel_learning('x') and det.channel_learning('torsion_angle')
    assert a.learning
    mistuned = {(0, 7): 1e-6, (1, 7): 2e-3, (0, 14): 5e-8, (1, 14): 2e-4}
    out = [det.update(spectrum(i, mistuned), torsion) for i in range(25, 60)]
    assert all(a.level == 'OK' for a in out), [a.message for a in out if a.level != 'OK']
    assert not out[-1].learning
    grown = {k: 4 * v for k, v in mistuned.items()}
    assert [det.update(spectrum(i, grown), torsion) for i in range(60, 63)][-1].level == 'ERROR'


def test_baseline_round_trips_through_a_file(tmp_path):
    det = CrackDetector(config(), CHANNELS)
    feed(det, 25, {(0, 6): 3e-8})
    path = tmp_path / 'base.json'
    det.baseline.save(path)
    loaded = Baseline.load(path)
    assert loaded.amplitude == pytest.approx(det.baseline.amplitude)
    assert loaded.phasor[('x', 6)] == pytest.approx(det.baseline.phasor[('x', 6)])
    det2 = CrackDetector(config(baseline_file=str(path)), CHANNELS)
    assert not det2.learning
    assert feed(det2, 3, {(0, 6): 3e-8})[-1].learning is False
    with pytest.raises(ConfigError, match='vane_count=7'):
        CrackDetector(config(vane_count=5, blade_count=5), CHANNELS, baseline=loaded)
    with pytest.raises(ConfigError, match='baseline_file'):
        Baseline.load(tmp_path / 'missing.json')
    (tmp_path / 'bad.json').write_text('{"indicators": 3}')
    with pytest.raises(ConfigError, match='not a baseline file'):
        Baseline.load(tmp_path / 'bad.json')


@pytest.mark.parametrize('values, match', [
    ({'hop_revolutions': 40}, 'hop_revolutions=40'),
    ({'window': 'triangle'}, "window='triangle'"),
    ({'baseline_mode': 'phase'}, "baseline_mode='phase'"),
    ({'samples_per_revolution': 255}, 'samples_per_revolution=255'),
    ({'max_order': 127}, 'max_order=127'),
    ({'snr_threshold_db': -1.0}, 'snr_threshold_db=-1.0'),
    ({'vane_count': 0}, 'vane_count=0'),
    ({'persistence': 1.5}, 'persistence=1.5'),
    ({'window_revolutions': 8, 'hop_revolutions': 4, 'window': 'flattop'},
     'window_revolutions=8'),
    ({'no_such': 1}, "unknown parameter 'no_such'"),
])
def test_bad_monitor_settings_are_refused_with_the_parameter_named(values, match):
    with pytest.raises(ConfigError, match=match):
        MonitorConfig(values)


def test_structural_change_is_detected():
    a = config()
    assert a.structural_change(a.replace(window_revolutions=64))
    assert not a.structural_change(a.replace(snr_threshold_db=20.0))
    det = CrackDetector(a, CHANNELS)
    det.update_config(a.replace(persistence=5))
    assert det.config.persistence == 5
    with pytest.raises(ValueError, match='structural'):
        det.update_config(a.replace(vane_count=5))


# --------------------------------------------------------------- on the rig's own physics
#: the realistic defaults (G2.5 unbalance, probe noise and runout, torsion noise, keyphasor
#: jitter: doc/sensors.md; 10 % wake depth) with 2 % mistuning
HEALTHY = {'mistuning': 0.02}
#: the paper's fully modulated vane-wake pulse: crack lines ~20x the realistic ones, so short
#: records and short averages show the detector's logic
PAPER_LOAD = {'aero_paper_pulse': True}
SHORT = {'vector_averages': 4}


def _run(rig, duration_s, monitor=None, baseline_s=5.0):
    cfg = RigConfig(rig)
    r = simulate(cfg, duration_s)
    data = np.stack([r['x'], r['y'], r['torsion'], r['torsion_rate']], axis=1)
    mon = {'vane_count': cfg.vane_count, 'blade_count': cfg.blade_count,
           'baseline_duration': baseline_s}
    mon.update(monitor or {})
    return analyze_arrays(data, r['shaft_angle'], r['sample_rate'], MonitorConfig(mon))


@pytest.mark.parametrize('vanes, blades, seed', [(7, 5, 0), (5, 5, 1), (7, 5, 2), (5, 5, 3)])
def test_healthy_eccentric_noisy_mistuned_rig_raises_no_alarm(vanes, blades, seed):
    result = _run({'vane_count': vanes, 'blade_count': blades, 'seed': seed, **HEALTHY}, 20.0)
    assert result.spectra > 100
    assert not result.crack_detected, result.assessment.message
    assert result.first_warn_s is None, result.assessment.message
    # eccentricity dominates 1x (Fig. 6d) and is still not an alarm
    assert result.assessment.one_x['x'] > 30 * max(
        r.amplitude for r in result.assessment.readings if r.indicator.channel == 'x')


@pytest.mark.parametrize('vanes, blades, expected', [
    (7, 5, {('lateral', 6), ('lateral', 8), ('lateral', 13), ('torsion', 7), ('torsion', 14)}),
    (5, 5, {('lateral', 4), ('lateral', 6), ('lateral', 9), ('lateral', 11)}),
])
@pytest.mark.parametrize('mistuning', [0.0, 0.02])
def test_crack_switched_on_mid_run_is_flagged_within_2s_through_the_right_orders(
        vanes, blades, expected, mistuning):
    onset = 6.0
    rig = {'vane_count': vanes, 'blade_count': blades, **HEALTHY, **PAPER_LOAD,
           'mistuning': mistuning,
           'scenario': f'{onset}: crack_depth_ratio=0; {onset + 0.001}: crack_depth_ratio=0.3'}
    result = _run(rig, 10.0, SHORT)
    assert result.crack_detected, result.assessment.message
    assert onset < result.first_alarm_s <= onset + 2.0
    active = set(result.assessment.active_keys)
    assert len(active) >= 2 and active <= expected, active
    assert result.assessment.level == 'ERROR'
    assert 'crack suspected' in result.assessment.message
    if vanes == 5:
        assert 'lateral 4x' in result.assessment.message      # N_s - 1 for the 5/5 disk


def test_amplitude_mode_on_the_tuned_rig_also_flags_the_crack():
    rig = {**IDEALISED, 'vane_count': 5, 'blade_count': 5, 'eccentricity': 1e-5,
           'probe_noise_m': 1e-7, **PAPER_LOAD,
           'scenario': '6: crack_depth_ratio=0; 6.001: crack_depth_ratio=0.3'}
    result = _run(rig, 10.0, {'baseline_mode': 'amplitude'})
    assert result.crack_detected and result.first_alarm_s <= 8.0
    assert set(result.assessment.active_keys) <= {('lateral', o) for o in (4, 6, 9, 11)}


def test_speed_ramp_on_the_rig_gives_integer_orders():
    """Rig ramps 2600 -> 3200 rpm; the monitor is not told; 1x, 15x, 20x stay on their bins."""
    # the paper's fully modulated pulse: with a 10 % wake the 20x line is below this noise
    rig = {**IDEALISED, **PAPER_LOAD, 'vane_count': 7, 'blade_count': 5, 'eccentricity': 1e-5,
           'probe_noise_m': 1e-8,
           'scenario': '0.5: speed_rpm=2600; 5.5: speed_rpm=3200'}
    cfg = RigConfig(rig).replace(speed_rpm=2600.0)
    r = simulate(cfg, 6.0)
    data = np.stack([r['x'], r['y'], r['torsion'], r['torsion_rate']], axis=1)
    spectra = order_spectra(data, r['shaft_angle'], r['sample_rate'])
    ramp = [s for s in spectra if 0.5 < s.t_start_s and s.t_end_s < 5.5]
    assert len(ramp) > 10
    speeds = [s.mean_speed_rad_s * 60 / (2 * np.pi) for s in ramp]
    assert speeds[-1] - speeds[0] > 300
    for s in ramp:
        for order in (1, 15, 20):
            lo, hi = s.bin_of(order - 0.5), s.bin_of(order + 0.5)
            peak = s.orders[lo + int(np.argmax(s.amplitudes[0, lo:hi]))]
            assert abs(peak - order) <= 0.05, (order, peak, s.t_start_s)


@pytest.mark.parametrize('vanes', [7, 5])
def test_noise_free_healthy_rig_raises_no_alarm(vanes):
    # without noise the indicator lines and their neighbourhood sit at round-off; the floor
    # is then the dynamic range below the largest line, or round-off would "rise" and alarm
    result = _run({**IDEALISED, 'vane_count': vanes, 'blade_count': 5}, 20.0)
    assert not result.crack_detected, result.assessment.message
    assert result.first_warn_s is None, result.assessment.message
    cracked = _run({**IDEALISED, **PAPER_LOAD, 'vane_count': vanes, 'blade_count': 5,
                    'scenario': '8: crack_depth_ratio=0; 8.001: crack_depth_ratio=0.05'}, 12.0,
                   SHORT)
    assert cracked.crack_detected and cracked.first_alarm_s <= 10.0


def test_crack_at_the_realistic_defaults_is_flagged_within_60s_with_default_settings():
    """A 0.5 crack at the rig's and the monitor's defaults is flagged within 60 s of its onset.

    Rig defaults: 10 % wake depth, G2.5 unbalance, 1.5 % mistuning, 0.5 um probe noise,
    runout, 1e-5 rad torsion noise; monitor defaults: 60 s baseline, 21 s vector average.

    Depth 0.5: since the crack law is incremental (a crack never stiffens its blade, doc/model.md
    section 5) a crack of 0.3 or 0.4 changes the shaft's crack lines by 3-7 dB at these
    defaults and is not flagged in 180 s (measured 25 Dec, 7 vanes); 0.5 is flagged 19 s after
    its onset, 0.6 14 s.  With 5 vanes on the 5 blades 0.5 is not flagged in 120 s and 0.6
    after 68 s.  Blade tip
    timing sees the shallower ones (doc/btt.md).
    """
    vanes = 7
    onset = 65.0
    rig = {'vane_count': vanes, 'blade_count': 5,
           'scenario': f'{onset}: crack_depth_ratio=0; {onset + 0.001}: crack_depth_ratio=0.5'}
    cfg = RigConfig(rig)
    r = simulate(cfg, onset + 60.0)
    data = np.stack([r['x'], r['y'], r['torsion'], r['torsion_rate']], axis=1)
    result = analyze_arrays(data, r['shaft_angle'], r['sample_rate'],
                            MonitorConfig({'vane_count': vanes, 'blade_count': 5}))
    assert result.crack_detected, result.assessment.message
    assert result.first_warn_s is None or result.first_warn_s > onset
    assert onset < result.first_alarm_s <= onset + 60.0


# ------------------------------------------------------------------ through speed transients
#: a run-up 2900 -> 3300 rpm at 50 rpm/s (the rate of the rig's run-up scenario), held; and
#: the coast-down back to 2900 rpm; the lines of the healthy mistuned disk change with speed
#: (6x and 8x grow 25-fold from 2900 to 3400 rpm at the realistic load)
RUN_UP = '8: speed_rpm=2900; 16: speed_rpm=3300'
RUN_UP_AND_BACK = RUN_UP + '; 30: speed_rpm=3300; 38: speed_rpm=2900'
#: test-sized monitor: 5 s baselines, 4-spectrum vector averages
TRANSIENT = {'baseline_duration': 5.0, 'vector_averages': 4}


def _through(rig, duration_s, monitor):
    """Return every (spectrum, assessment) of a simulated run fed as the node gets it."""
    cfg = RigConfig(rig)
    r = simulate(cfg, duration_s)
    data = np.stack([r['x'], r['y'], r['torsion'], r['torsion_rate']], axis=1)
    feed = MonitorFeed({'vane_count': cfg.vane_count, 'blade_count': cfg.blade_count,
                        **monitor}, r['sample_rate'])
    out = []
    for i in range(0, len(data), 1000):
        out += feed.push(i, data[i:i + 1000], r['shaft_angle'][i:i + 1000])
    return out


def _rpm(spectrum):
    return spectrum.mean_speed_rad_s * 60 / (2 * np.pi)


@pytest.mark.parametrize('vanes, seed', [(7, 0), (5, 3)])
def test_healthy_run_up_pauses_judgement_learns_the_new_speed_and_raises_no_alarm(vanes, seed):
    rig = {'vane_count': vanes, 'blade_count': 5, 'seed': seed, **HEALTHY, **PAPER_LOAD,
           'scenario': RUN_UP}
    out = _through(rig, 30.0, TRANSIENT)
    levels = [a.level for _, a in out]
    assert levels.count('OK') == len(levels), [a.message for _, a in out if a.level != 'OK']
    modes = [a.state.mode for _, a in out]
    # windows wholly inside the ramp: paused, and the measured rate is the ramp's
    inside = [(s, a) for s, a in out if 8.0 + 0.7 < s.t_start_s and s.t_end_s < 16.0]
    assert len(inside) > 30
    for s, a in inside:
        assert a.state.mode == 'paused' and not a.crack_detected
        assert a.state.reason.startswith('speed changing at +')
        assert a.state.speed_rate_rpm_s == pytest.approx(50.0, abs=1.0)
        assert a.message.startswith('judgement paused: speed changing')
    # nothing is judged or learned away from the speed of its band
    for s, a in out:
        if a.state.mode != 'paused':
            assert abs(_rpm(s) - a.state.baseline_speed_rpm) <= 25.0
    # after the ramp: the new speed is learned, then judged; both bands are kept
    after = [(s, a) for s, a in out if s.t_start_s > 16.0 and a.state.mode != 'paused']
    assert after[0][1].state.mode == 'learning'
    assert after[0][1].state.baseline_speed_rpm == pytest.approx(3300, abs=1)
    assert 'learning the healthy baseline at 3300 rpm' in after[0][1].message
    assert modes[-1] == 'judging' and out[-1][1].state.bands_rpm == pytest.approx((2900, 3300),
                                                                                  abs=1)
    assert out[-1][1].state.reason == 'judging against the healthy baseline learned at 3300 rpm'
    kv = dict(out[-1][1].key_values())
    assert kv['judgement'] == 'judging' and kv['baseline_bands_rpm'] == '2900.0,3300.0'
    paused_kv = dict(inside[0][1].key_values())
    assert paused_kv['judgement'] == 'paused' and 'faster than transient_rate_rpm_s=10' in \
        paused_kv['judgement_reason']
    # the same record judged against the 2900 rpm baseline all along alarms: what the speed
    # bands and the pause are for
    unbanded = _through(rig, 30.0, {**TRANSIENT, 'transient_rate_rpm_s': 1e5,
                                    'baseline_band_rpm': 1e5})
    assert any(a.crack_detected for _, a in unbanded)


@pytest.mark.parametrize('scenario, onset, alarm_window', [
    # appears during the coast-down: judged against the 2900 rpm baseline kept from the start
    (RUN_UP_AND_BACK, 34.0, (38.0, 41.0)),
    # appears after the run-up, once the 3300 rpm baseline is learned (by 22.4 s)
    (RUN_UP_AND_BACK, 25.0, (25.0, 27.0)),
    # appears before a run-up to a speed never learned: flagged before it, held through it
    (RUN_UP, 6.0, (6.0, 8.0)),
])
def test_cracked_run_up_is_flagged_at_the_new_speed_through_the_right_orders(
        scenario, onset, alarm_window):
    expected = {('lateral', 6), ('lateral', 8), ('lateral', 13), ('torsion', 7),
                ('torsion', 14)}
    rig = {'vane_count': 7, 'blade_count': 5, **HEALTHY, **PAPER_LOAD,
           'scenario': f'{scenario}; {onset}: crack_depth_ratio=0; '
                       f'{onset + 0.001}: crack_depth_ratio=0.3'}
    out = _through(rig, 50.0 if scenario == RUN_UP_AND_BACK else 26.0, TRANSIENT)
    first = next(a for _, a in out if a.crack_detected)
    assert alarm_window[0] < first.time_s <= alarm_window[1], first.time_s
    # once on, the alarm holds: through the pause of a ramp, and judged again after it
    after = [a for _, a in out if a.time_s >= first.time_s]
    assert all(a.crack_detected for a in after), [a.message for a in after
                                                  if not a.crack_detected][:3]
    if first.time_s < 30.0:     # a ramp follows the alarm
        assert any(a.state.mode == 'paused' and 'verdict held' in a.message for a in after)
    last = out[-1][1]
    active = set(last.active_keys)
    assert len(active) >= 2 and active <= expected, active
    assert 'crack suspected' in last.message
    if scenario == RUN_UP:
        # no healthy baseline at 3300 rpm and the alarm on: nothing is learned there
        assert last.state.mode == 'paused' and last.state.bands_rpm == pytest.approx((2900,),
                                                                                     abs=1)
        assert 'the crack alarm is on: a cracked machine is not learned as healthy' in \
            last.state.reason
    else:
        assert last.state.mode == 'judging'
        assert last.state.baseline_speed_rpm == pytest.approx(2900, abs=1)


def test_a_baseline_file_of_another_speed_pauses_judgement_and_says_why(tmp_path):
    det = CrackDetector(config(), CHANNELS)
    feed(det, 25)
    path = tmp_path / 'base.json'
    det.baseline.save(path)
    loaded = CrackDetector(config(baseline_file=str(path)), CHANNELS)
    at_2900 = feed(loaded, 3)[-1]
    assert at_2900.state.mode == 'judging' and at_2900.state.baseline_speed_rpm == \
        pytest.approx(2900)
    # the same spectra with windows 20 % shorter: 3625 rpm, steady
    faster = [spectrum(i) for i in range(3, 15)]
    faster = [OrderSpectrum(s.orders, s.amplitudes, s.revolutions, s.end_sample
                            - 0.8 * (s.end_sample - s.start_sample), s.end_sample, s.fs_hz,
                            1, s.phasors) for s in faster]
    out = [loaded.update(s, CHANNELS) for s in faster]
    assert out[-1].state.mode == 'paused'
    assert out[-1].state.speed_rpm == pytest.approx(3625, rel=1e-6)
    assert out[-1].state.reason == ('no healthy baseline at 3625 rpm (the baseline given is for '
                                    '2900 rpm +-25): verdict held')


def test_a_record_that_starts_in_a_ramp_learns_only_once_the_speed_is_steady():
    rig = {'vane_count': 7, 'blade_count': 5, **HEALTHY, 'speed_rpm': 2600.0,
           'scenario': '0: speed_rpm=2600; 8: speed_rpm=3000'}
    out = _through(rig, 18.0, TRANSIENT)
    ramp = [a for s, a in out if s.t_end_s < 8.0 and a.state.mode == 'paused']
    assert len(ramp) > 20
    assert all(a.message.endswith('; no crack decision yet') for a in ramp)
    assert all(not a.learning and a.state.bands_rpm == () for a in ramp)
    learned = [(s, a) for s, a in out if a.state.mode == 'learning']
    # only the very first spectrum (no rate yet) and the steady 3000 rpm after the ramp
    assert all(s.t_start_s > 8.0 for s, _ in learned[1:]) and len(learned) > 10
    assert all(abs(_rpm(s) - 3000) < 1 for s, _ in learned[1:])
    last = out[-1][1]
    assert last.state.mode == 'judging' and last.level == 'OK'
    assert last.state.bands_rpm == pytest.approx((3000,), abs=1)
