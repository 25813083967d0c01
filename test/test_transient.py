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
"""Transient views: Bode, polar, cascade and measured Campbell of run-ups.

The synthetic run-ups are written here from the analytic unbalance response of a Jeffcott
rotor (one mode, ``X = e r^2 / (1 - r^2 + 2 i zeta r)``) with keyphasor pulses solved
from the speed ramp; the simulated ones are compared with the model's Campbell crossing.
"""

import json
import math

import numpy as np
import pytest
import yaml

from bladerotor_ros.analysis.transient import (
    bode_resonances,
    compare_campbell,
    measured_campbell,
    one_x_vectors,
    order_cascade,
    slow_roll_compensated,
)
from bladerotor_ros.apps import cli
from bladerotor_ros.model.config import RigConfig
from bladerotor_ros.model.modal import campbell
from bladerotor_ros.model.rotor import Rotor
from bladerotor_ros.model.simulation import simulate

FS = 5000.0
F_N = 40.0             # Hz: critical speed 2400 rpm
ZETA = 0.02
ECC = 10e-6            # m


def run_up(rpm0=1200.0, rpm1=4800.0, duration_s=24.0, fs=FS, t0=0.013):
    """Return t, speed (rad/s), angle and pulse times of a linear ramp (pulses at angle 0)."""
    t = np.arange(int(round(duration_s * fs))) / fs
    w0, w1 = rpm0 * math.pi / 30, rpm1 * math.pi / 30
    alpha = (w1 - w0) / duration_s
    tau = t - t0                     # the mark passes the keyphasor at t0
    theta = w0 * tau + 0.5 * alpha * tau ** 2
    k = np.arange(math.ceil(theta[0] / (2 * math.pi)), math.floor(theta[-1] / (2 * math.pi)) + 1)
    pulses = t0 + (-w0 + np.sqrt(w0 ** 2 + 2 * alpha * 2 * math.pi * k)) / alpha
    return t, w0 + alpha * tau, theta, pulses


def jeffcott(speed_rad_s, wn=2 * math.pi * F_N, zeta=ZETA, ecc=ECC):
    """Complex unbalance response e r^2 / (1 - r^2 + 2 i zeta r) (m)."""
    r = speed_rad_s / wn
    return ecc * r ** 2 / (1 - r ** 2 + 2j * zeta * r)


@pytest.fixture(scope='module')
def synthetic():
    t, w, theta, pulses = run_up()
    z = jeffcott(w)
    # x = |X| cos(theta - phi) with X = |X| e^{-i phi}; y is a quarter turn later (forward)
    x = np.real(z * np.exp(1j * theta))
    y = np.imag(z * np.exp(1j * theta))
    return {'data': np.stack([x, y], axis=1), 'pulses': pulses}


def test_bode_of_a_jeffcott_run_up_peaks_at_the_critical_speed(synthetic):
    v = one_x_vectors(synthetic['data'], FS, synthetic['pulses'], channels=('x', 'y'))
    assert v.speed_rpm.size > 1000
    # each per-revolution vector is the analytic one at the revolution's mean speed, up to
    # the change of the vector within the revolution (~8 deg near the peak at 150 rpm/s:
    # the -1x image leaks |dX|/(4 pi) into 1x, 0.63 % of the peak measured)
    expected = jeffcott(v.speed_rpm * math.pi / 30)
    peak = ECC / (2 * ZETA)
    assert np.max(np.abs(v.vector_m[0] - expected)) < 0.01 * peak
    low = v.speed_rpm < 2000
    assert np.max(np.abs(v.vector_m[0] - expected)[low] / np.abs(expected[low])) < 3e-3
    lag_expected = np.degrees(np.angle(1 - (v.speed_rpm / 60 / F_N) ** 2
                                       + 2j * ZETA * v.speed_rpm / 60 / F_N))
    assert np.max(np.abs(v.phase_lag_deg[0] - lag_expected)) < 0.5
    # y sees the same vector a quarter revolution later: 90 deg more lag
    assert np.max(np.abs(np.mod(v.phase_lag_deg[1] - v.phase_lag_deg[0], 360) - 90)) < 1.0
    # the phase lag grows by 180 deg through the critical speed (API 670 sign: lag > 0)
    lag = v.unwrapped_phase_lag_deg()[0]
    low, high = v.speed_rpm < 1500, v.speed_rpm > 4500
    assert lag[high].mean() - lag[low].mean() == pytest.approx(180.0, abs=4.0)
    assert np.all(np.diff(lag) > -0.01)
    # the amplitude peak of e r^2/|1 - r^2 + 2 i zeta r| is at r = 1/sqrt(1 - 2 zeta^2)
    critical_rpm = 60 * F_N / math.sqrt(1 - 2 * ZETA ** 2)
    for ch in ('x', 'y'):
        (res,) = bode_resonances(v, ch)
        assert res.speed_rpm == pytest.approx(critical_rpm, rel=1e-3)
        assert res.amplitude_m == pytest.approx(peak, rel=0.01)
        assert res.amplification_factor == pytest.approx(1 / (2 * ZETA), rel=0.03)
        assert res.phase_change_deg == pytest.approx(90.0, abs=3.0)


def test_polar_loop_of_a_jeffcott_run_up(synthetic):
    v = one_x_vectors(synthetic['data'], FS, synthetic['pulses'], channels=('x', 'y'))
    z = v.vector_m[0]
    # starts in phase (e r^2/(1 - r^2) at r = 1/2), passes the peak at 90 deg lag, ends
    # near -e r^2/(r^2 - 1)
    assert z[0].real == pytest.approx(ECC / 3, rel=0.01)
    assert v.phase_lag_deg[0, 0] < 2.0
    top = int(np.argmax(np.abs(z)))    # at r = 1/sqrt(1 - 2 zeta^2): lag 90 + atan(zeta)
    assert v.phase_lag_deg[0, top] == pytest.approx(90.0 + math.degrees(ZETA), abs=1.5)
    r_end = v.speed_rpm[-1] / 60 / F_N
    assert z[-1].real == pytest.approx(-ECC * r_end ** 2 / (r_end ** 2 - 1), rel=0.01)
    # near the critical speed the loop is the modal circle through the origin: diameter
    # e/(2 zeta), centre on the 90 deg lag direction (X ~ (e/2) / ((1 - r) + i zeta))
    r = v.speed_rpm / 60 / F_N
    band = np.abs(r - 1) < ZETA
    px, py = z[band].real, z[band].imag
    (a, b, c), *_ = np.linalg.lstsq(np.stack([2 * px, 2 * py, np.ones_like(px)], axis=1),
                                    px ** 2 + py ** 2, rcond=None)
    radius = math.sqrt(c + a ** 2 + b ** 2)
    assert 2 * radius == pytest.approx(ECC / (2 * ZETA), rel=0.05)
    assert math.degrees(-math.atan2(b, a)) == pytest.approx(90.0, abs=3.0)
    assert math.hypot(a, b) == pytest.approx(radius, rel=0.05)   # passes through 0


def test_blocks_of_several_revolutions_average_the_vectors(synthetic):
    one = one_x_vectors(synthetic['data'], FS, synthetic['pulses'], channels=('x', 'y'))
    four = one_x_vectors(synthetic['data'], FS, synthetic['pulses'], channels=('x', 'y'),
                         revolutions=4)
    assert four.revolutions == 4
    assert four.speed_rpm.size == one.speed_rpm.size // 4
    np.testing.assert_allclose(four.vector_m[0, :10],
                               one.vector_m[0, :40].reshape(10, 4).mean(axis=1),
                               rtol=0, atol=1e-3 * ECC)


def test_cascade_and_measured_campbell_find_the_crossings():
    t, w, theta, pulses = run_up(duration_s=16.0)
    rng = np.random.default_rng(3)
    # 1x: the Jeffcott mode at 40 Hz; 7x meets a 350 Hz mode at 3000 rpm (zeta 0.01)
    z1 = jeffcott(w)
    z7 = jeffcott(7 * w, wn=2 * math.pi * 350.0, zeta=0.01, ecc=1e-6)
    x = np.real(z1 * np.exp(1j * theta) + z7 * np.exp(7j * theta))
    x = x + 2e-8 * rng.standard_normal(x.size)
    cascade = order_cascade(x, FS, pulses, channels=('x',), max_order=20)
    assert cascade.amplitude_m.shape == (1, cascade.speed_rpm.size, 20 * 16 + 1)
    assert np.all(np.diff(cascade.speed_rpm) > 0)
    crossings = measured_campbell(cascade)
    assert [c.order for c in crossings] == [1, 7]
    for c, f_hz in zip(crossings, (40.0, 350.0)):
        assert c.frequency_hz == pytest.approx(f_hz, rel=0.01)
        assert c.speed_rpm == pytest.approx(f_hz * 60 / c.order, rel=0.01)
    model = [{'mode': 'bending 1', 'order': 1, 'rpm': 2400.0},
             {'mode': 'other', 'order': 7, 'rpm': 2400.0},
             {'mode': 'blade 1', 'order': 7, 'rpm': 3000.0}]
    matches = compare_campbell(crossings, model)
    assert [m.mode for m in matches] == ['bending 1', 'blade 1']
    assert all(abs(m.speed_error_ratio) < 0.01 for m in matches)
    # a model crossing of the order 20 % away is no match: the crossing is reported unmatched
    far = compare_campbell(crossings, [{'mode': 'bending 1', 'order': 1, 'rpm': 2000.0}])
    assert [m.mode for m in far] == [None, None] and math.isnan(far[0].speed_error_ratio)
    # speed bins power-average the windows (a line of constant amplitude keeps it)
    binned = cascade.speed_binned(200.0)
    assert binned.averages.sum() == cascade.speed_rpm.size
    assert np.all(np.diff(binned.speed_rpm) > 150.0)
    far = binned.speed_rpm > 4000
    np.testing.assert_allclose(binned.order_track_m('x', 1)[far],
                               np.abs(jeffcott(binned.speed_rpm[far] * math.pi / 30)), rtol=0.01)


def model_first_critical_rpm(cfg):
    result = campbell(Rotor.from_config(cfg), cfg.vane_count, 3000.0, 121, 1)
    (rpm,) = {round(c['rpm'], 1) for c in result.crossings
              if c['order'] == 1 and c['mode'] == 'shaft bending 1 forward'}
    return rpm


def simulated_bode(rpm0, rpm1, rate_rpm_s):
    cfg = RigConfig({'sample_rate': 2000.0, 'speed_rpm': rpm0,
                     'scenario': f'0: speed_rpm={rpm0}; {abs(rpm1 - rpm0) / rate_rpm_s}: '
                                 f'speed_rpm={rpm1}'})
    rec = simulate(cfg, abs(rpm1 - rpm0) / rate_rpm_s, settle_s=1.0)
    data = np.stack([rec.x_m, rec.y_m], axis=1)
    start = int(round(rec.time_s[0] * rec.sample_rate_hz))
    v = one_x_vectors(data, rec.sample_rate_hz, rec.keyphasor_times_s, channels=('x', 'y'),
                      start_index=start)
    c = order_cascade(data, rec.sample_rate_hz, rec.keyphasor_times_s, channels=('x', 'y'),
                      start_index=start, max_order=30)
    return cfg, v, c


def test_simulated_run_up_peaks_at_the_models_first_critical_speed():
    cfg, up, cascade = simulated_bode(2100.0, 2700.0, 50.0)
    critical = model_first_critical_rpm(cfg)
    assert critical == pytest.approx(2399.0, abs=5.0)   # bladerotor campbell's table
    for ch in ('x', 'y'):
        (res,) = bode_resonances(up, ch)
        # measured +0.73 %: the response lags the sweep (about one time constant 1/(zeta wn))
        assert res.speed_rpm == pytest.approx(critical, rel=0.02)
        assert res.amplification_factor == pytest.approx(1 / (2 * 0.02), rel=0.15)
    matches = compare_campbell(measured_campbell(cascade),
                               campbell(Rotor.from_config(cfg), cfg.vane_count, 3000.0, 121,
                                        30).crossings)
    one = [m for m in matches if m.measured.order == 1]
    assert {m.measured.channel for m in one} == {'x', 'y'}
    for m in one:
        assert m.mode.startswith('shaft bending 1')
        assert abs(m.speed_error_ratio) < 0.02
    # a coast-down at the same rate lags the other way: the mean is the critical speed
    _, down, _ = simulated_bode(2700.0, 2100.0, 50.0)
    (res_up,), (res_down,) = bode_resonances(up, 'x'), bode_resonances(down, 'x')
    assert res_down.speed_rpm < critical < res_up.speed_rpm
    assert 0.5 * (res_up.speed_rpm + res_down.speed_rpm) == pytest.approx(critical, rel=0.003)


@pytest.fixture(scope='module')
def run_up_file(tmp_path_factory):
    root = tmp_path_factory.mktemp('transient')
    config = root / 'runup.yaml'
    config.write_text(yaml.safe_dump({'speed_rpm': 2000.0,
                                      'scenario': '0: speed_rpm=2000; 10: speed_rpm=2800'}))
    out = root / 'runup.npz'
    assert cli.main(['simulate', '--out', str(out), '--config', str(config), '--sample-rate',
                     '2000', '--duration', '10', '--settle', '0.5', '--quiet']) == 0
    return out


def test_analyze_plots_writes_the_pngs(run_up_file, tmp_path, capsys):
    plots = tmp_path / 'plots'
    assert cli.main(['analyze', str(run_up_file), '--plots', str(plots), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    names = ['bode.png', 'polar.png', 'waterfall.png', 'campbell.png']
    assert [p.split('/')[-1] for p in out['plots']] == names
    import matplotlib.pyplot as plt
    for name in names:
        path = plots / name
        assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
        image = plt.imread(path)
        assert image.shape[0] > 300 and image.shape[1] > 300
        assert image[..., :3].std() > 0.01           # not a blank canvas
    assert sorted(p.name for p in plots.iterdir()) == sorted(names)   # no temporary left
    resonances = out['transient']['bode_resonances']
    assert {r['channel'] for r in resonances} == {'x', 'y'}
    for r in resonances:
        assert r['speed_rpm'] == pytest.approx(2399.0, rel=0.02)
    # the text output names the resonance and the files
    assert cli.main(['analyze', str(run_up_file), '--plots', str(plots)]) == 0
    text = capsys.readouterr().out
    assert '1x resonance, probe x' in text and f'wrote {plots / "bode.png"}' in text


@pytest.mark.parametrize('where, fragment', [
    ('file', 'is not a directory'),
    ('missing/plots', 'does not exist'),
])
def test_a_bad_plots_directory_is_refused_before_the_work(run_up_file, tmp_path, capsys,
                                                          where, fragment):
    (tmp_path / 'file').write_text('x')
    with pytest.raises(SystemExit) as exc:
        cli.main(['analyze', str(run_up_file), '--plots', str(tmp_path / where)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert 'plots=' in err and where in err and fragment in err and 'allowed' in err


def test_a_file_without_keyphasor_pulses_is_refused_for_plots(run_up_file, tmp_path, capsys):
    with np.load(run_up_file) as f:
        members = {k: f[k] for k in f.files if k != 'keyphasor_times_s'}
    stripped = tmp_path / 'nopulses.npz'
    np.savez(stripped, **members)
    with pytest.raises(SystemExit) as exc:
        cli.main(['analyze', str(stripped), '--plots', str(tmp_path / 'plots')])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert 'keyphasor_times_s' in err and 'nopulses.npz' in err and 'allowed' in err
    assert not (tmp_path / 'plots').exists()


def test_recordings_hold_the_bode_data_on_a_speed_timeline(tmp_path):
    pytest.importorskip('rerun')
    from rerun.chunk import RrdReader

    from bladerotor_ros.recording import session
    cfg = RigConfig({'sample_rate': 2000.0, 'speed_rpm': 2100.0,
                     'scenario': '0: speed_rpm=2100; 12: speed_rpm=2700'})
    rec = simulate(cfg, 12.0, settle_s=0.5)
    path = tmp_path / 'runup.rrd'
    assert session.log_simulation_file(str(path), rec, cfg, spectra=False)
    reader = RrdReader(path)
    speed, amp, lag, polar = [], [], [], []
    for chunk in reader.store().stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path == '/monitor/bode/amplitude/x' and not chunk.is_static:
            speed += batch.column('speed_rpm').to_pylist()
            amp += [a[0] for a in batch.column('Scalars:scalars').to_pylist()]
            assert 'sim_time' in batch.schema.names
        if chunk.entity_path == '/monitor/bode/phase_lag/x' and not chunk.is_static:
            lag += [a[0] for a in batch.column('Scalars:scalars').to_pylist()]
        if chunk.entity_path == '/monitor/polar/x':
            polar += batch.column('LineStrips2D:strips').to_pylist()
    speed, amp, lag = np.array(speed), np.array(amp), np.array(lag)
    n_rev = len(rec.keyphasor_times_s)
    assert n_rev - 3 <= speed.size <= n_rev
    assert speed.min() < 2150 and speed.max() > 2650
    # on the speed timeline the amplitude peaks at the critical speed (um, 0-peak)
    assert speed[np.argmax(amp)] == pytest.approx(model_first_critical_rpm(cfg), rel=0.02)
    assert 50.0 < amp.max() < 500.0
    assert lag[speed > 2650].mean() - lag[speed < 2150].mean() == pytest.approx(180, abs=30)
    ((strip,),) = polar                 # one static row holding one strip per channel
    assert len(strip) == speed.size
    assert np.max(np.hypot(*np.array(strip).T)) == pytest.approx(amp.max(), rel=1e-6)
    views = set()
    for chunk in reader.store(store=reader.blueprints()[0]).stream():
        batch = chunk.to_record_batch()
        if 'ViewBlueprint:space_origin' in batch.schema.names:
            views |= {(o[0] if isinstance(o, list) else o).lstrip('/')
                      for o in batch.column('ViewBlueprint:space_origin').to_pylist()}
    assert {'monitor/bode/amplitude', 'monitor/bode/phase_lag', 'monitor/polar'} <= views


def test_slow_roll_compensation_removes_the_probe_runout():
    t, w, theta, pulses = run_up(rpm0=300.0, rpm1=3600.0, duration_s=20.0)
    runout = 2e-6 * np.exp(-1j * math.radians(40.0))     # 2 um at 40 deg lag
    z = jeffcott(w) + runout
    x = np.real(z * np.exp(1j * theta))
    v = one_x_vectors(x, FS, pulses, channels=('x',))
    slow = (v.speed_rpm >= 300) & (v.speed_rpm <= 450)
    # uncompensated, the slow roll reads the runout (the response there is e r^2 <= 0.35 um)
    assert abs(v.vector_m[0, slow].mean() - runout) < 0.4e-6
    c = slow_roll_compensated(v, 300.0, 450.0)
    expected = jeffcott(v.speed_rpm * math.pi / 30)
    expected = expected - expected[slow].mean()
    assert c.slow_roll_m[0] == pytest.approx(v.vector_m[0, slow].mean())
    assert np.max(np.abs(c.vector_m[0] - expected)) < 0.01 * ECC / (2 * ZETA)
    # the lag below the critical is the rotor's again (near 0, not the runout's 40 deg)
    mid = (v.speed_rpm > 1200) & (v.speed_rpm < 1500)
    assert np.all(c.phase_lag_deg[0, mid] < 4.0)
    assert np.all(v.phase_lag_deg[0, mid] > 8.0)
    with pytest.raises(ValueError, match=r'slow_roll_rpm=5000:6000: no revolution.*allowed'):
        slow_roll_compensated(v, 5000.0, 6000.0)
    with pytest.raises(ValueError, match='already compensated'):
        slow_roll_compensated(c, 300.0, 450.0)


def test_analyze_slow_roll_flag(run_up_file, tmp_path, capsys):
    plots = tmp_path / 'plots'
    assert cli.main(['analyze', str(run_up_file), '--plots', str(plots), '--slow-roll-rpm',
                     '2000:2100', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    slow = out['transient']['slow_roll']
    assert set(slow) == {'x', 'y'}
    # at 2000-2100 rpm the 50 rpm/s run-up's 1x is ~20 um (r ~ 0.85, e r^2/(1 - r^2))
    assert all(5e-6 < s['amplitude_m'] < 60e-6 for s in slow.values())
    for argv, fragment in [(['--slow-roll-rpm', '9:3'], "slow-roll-rpm='9:3'"),
                           (['--slow-roll-rpm', 'abc'], "slow-roll-rpm='abc'"),
                           (['--plots', str(plots), '--slow-roll-rpm', '100:300'],
                            'no revolution'),
                           (['--slow-roll-rpm', '100:300'], 'only with --plots')]:
        with pytest.raises(SystemExit) as exc:
            cli.main(['analyze', str(run_up_file), *argv])
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and fragment in err and 'allowed' in err


def test_the_one_x_stream_gives_the_offline_vectors_block_by_block():
    """OneXStream in 10 ms blocks = one_x_vectors over the whole run-up (but the last ones)."""
    from bladerotor_ros.analysis.transient import OneXStream

    cfg = RigConfig({'sample_rate': 2000.0, 'speed_rpm': 2100.0,
                     'scenario': '0: speed_rpm=2100; 6: speed_rpm=2700'})
    rec = simulate(cfg, 6.0, settle_s=0.5)
    fs = rec.sample_rate_hz
    data = np.stack([rec.x_m, rec.y_m], axis=1)
    start = int(round(rec.time_s[0] * fs))
    whole = one_x_vectors(data, fs, rec.keyphasor_times_s, channels=('x', 'y'),
                          start_index=start)
    stream = OneXStream(('x', 'y'))
    pulses = rec.keyphasor_times_s
    times, amps, lags = [], [], []
    for i in range(0, data.shape[0], 20):
        lo, hi = (start + i) / fs, (start + i + 20) / fs
        v, lag = stream.push(start + i, data[i:i + 20], fs,
                             pulses[(pulses >= lo) & (pulses < hi)])
        times.append(v.time_s)
        amps.append(v.amplitude_m)
        lags.append(lag)
    t = np.concatenate(times)
    amp, lag = np.concatenate(amps, axis=1), np.concatenate(lags, axis=1)
    assert np.all(np.diff(t) > 0)                       # each revolution once, in order
    # all but the last few (a revolution is out once 2 more pulses follow, every 8 pulses)
    assert whole.time_s.size - 12 <= t.size < whole.time_s.size
    k = np.argmin(np.abs(whole.time_s[None, :] - t[:, None]), axis=1)
    assert np.max(np.abs(whole.time_s[k] - t)) < 1e-9
    np.testing.assert_allclose(amp, whole.amplitude_m[:, k], rtol=1e-4)
    # unwrapped along the stream from its first vector; the offline unwrap is anchored at
    # the peak: the same curve up to whole turns
    offline = whole.unwrapped_phase_lag_deg()[:, k]
    shift = np.round((lag - offline)[:, :1] / 360.0) * 360.0
    np.testing.assert_allclose(lag - shift, offline, atol=0.05)
    # a gap in the samples starts the buffer again: no vector spans it
    v, _ = stream.push(start + data.shape[0] + 500, data[:20], fs, np.empty(0))
    assert v.time_s.size == 0
