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
"""``bladerotor analyze``: the monitor's detector offline on ``bladerotor simulate`` files."""

import json

import numpy as np
import pytest
import yaml

from bladerotor_ros.apps import cli

COMMON = ['--vanes', '7', '--blades', '5', '--eccentricity', '1e-5', '--probe-noise-m', '1e-7',
          '--mistuning', '0.02', '--duration', '8', '--settle', '1', '--quiet']


@pytest.fixture(scope='module')
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp('analyze')
    healthy, cracked, onset = root / 'healthy.npz', root / 'cracked.npz', root / 'onset.npz'
    healthy_pulse = root / 'healthy_pulse.npz'
    assert cli.main(['simulate', '--out', str(healthy), *COMMON]) == 0
    # the paper's full vane-wake pulse: crack lines ~20x the realistic ones, visible in an
    # 8 s file (test_detection checks the realistic defaults over 60 s)
    pulse = root / 'pulse.yaml'
    pulse.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'aero_paper_pulse': True}}}))
    assert cli.main(['simulate', '--out', str(healthy_pulse), '--config', str(pulse),
                     *COMMON]) == 0
    assert cli.main(['simulate', '--out', str(cracked), '--crack-depth', '0.3', '--config',
                     str(pulse), *COMMON]) == 0
    config = root / 'onset.yaml'
    config.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'scenario': '6: crack_depth_ratio=0; 6.001: crack_depth_ratio=0.3',
        'aero_paper_pulse': True}}}))
    assert cli.main(['simulate', '--out', str(onset), '--config', str(config), *COMMON]) == 0
    return {'healthy': healthy, 'healthy_pulse': healthy_pulse, 'cracked': cracked,
            'onset': onset, 'root': root}


def analyze_json(capsys, *argv):
    assert cli.main(['analyze', *map(str, argv), '--json']) == 0
    return json.loads(capsys.readouterr().out)


def test_healthy_file_has_no_alarm_and_the_json_layout(files, capsys):
    out = analyze_json(capsys, files['healthy'])
    assert out['crack_detected'] is False
    assert out['level'] == 'OK'
    for entry in out['indicators']:
        assert {'channel', 'order', 'amplitude', 'snr_db'} <= set(entry)
    assert {(e['channel'], e['order']) for e in out['indicators']} == {
        (c, o) for c in ('x', 'y') for o in (6, 8, 13)} | {
        (c, o) for c in ('torsion_angle', 'torsion_rate') for o in (7, 14)}
    for ch in ('x', 'y', 'torsion_angle', 'torsion_rate'):
        orders, amps = out['spectrum_orders'][ch], out['spectrum_amplitudes'][ch]
        assert len(orders) == len(amps) == 60 * 32 + 1
        assert orders[32] == pytest.approx(1.0)
    # 1x is the largest lateral line (eccentricity) and reported, not an indicator
    x = np.array(out['spectrum_amplitudes']['x'])
    assert int(np.argmax(x[1:])) + 1 == 32
    assert out['one_x']['x'] == pytest.approx(x[32])
    assert out['mean_speed_rpm'] == pytest.approx(2900, rel=1e-4)


def test_crack_from_the_start_is_flagged_against_a_healthy_baseline_file(files, capsys):
    out = analyze_json(capsys, files['cracked'], '--baseline', files['healthy_pulse'])
    assert out['crack_detected'] is True
    assert out['level'] == 'ERROR'
    active = {(e['channel'], e['order']) for e in out['indicators'] if e['active']}
    assert active and {o for _, o in active} <= {6, 8, 13, 7, 14}
    # the same file with its own first seconds as baseline cannot know it was cracked
    own = analyze_json(capsys, files['cracked'])
    assert own['crack_detected'] is False


def test_crack_switched_on_mid_file_is_flagged_within_2s(files, capsys):
    out = analyze_json(capsys, files['onset'], '--baseline-duration', '5',
                       '--param', 'vector_averages=4')
    assert out['crack_detected'] is True
    assert 6.0 < out['first_alarm_time_s'] <= 8.0
    assert 'crack suspected' in out['message']


def test_saved_baseline_is_reused(files, capsys, tmp_path):
    base = tmp_path / 'base.json'
    assert cli.main(['analyze', str(files['healthy_pulse']), '--save-baseline', str(base)]) == 0
    text = capsys.readouterr().out
    assert 'no crack alarm' in text and 'N_s=7 N_d=5' in text
    saved = json.loads(base.read_text())
    assert saved['vane_count'] == 7 and len(saved['indicators']) == 10
    out = analyze_json(capsys, files['cracked'], '--baseline', base)
    assert out['crack_detected'] is True


def test_counts_and_parameters_from_the_command_line(files, capsys):
    out = analyze_json(capsys, files['healthy'], '--vanes', '5', '--blades', '5',
                       '--param', 'window_revolutions=64', '--param', 'hop_revolutions=16')
    orders = {e['order'] for e in out['indicators']}
    assert orders == {4, 6, 9, 11}
    assert out['spectrum_orders']['x'][64] == pytest.approx(1.0)


def test_the_stored_rig_configuration_is_not_needed(files, capsys, tmp_path):
    """Only the measured channels are read: a file without 'config' analyses the same."""
    with np.load(files['onset']) as f:
        kept = {k: f[k] for k in f.files if k not in ('config', 'speed_rpm')}
    stripped = tmp_path / 'stripped.npz'
    np.savez(stripped, **kept)
    a = analyze_json(capsys, files['onset'])
    b = analyze_json(capsys, stripped)
    assert a['first_alarm_time_s'] == b['first_alarm_time_s']
    assert a['indicators'] == b['indicators']


def test_nan_samples_split_the_record_without_crashing(files, capsys, tmp_path):
    with np.load(files['healthy']) as f:
        kept = {k: f[k] for k in f.files}
    kept['x'] = kept['x'].copy()
    kept['x'][30000:30100] = np.nan
    holed = tmp_path / 'holed.npz'
    np.savez(holed, **kept)
    out = analyze_json(capsys, holed)
    assert out['gaps'] == 1
    assert out['crack_detected'] is False


@pytest.mark.parametrize('argv, match', [
    (['missing.npz'], "file='missing.npz'"),
    (['{healthy}', '--param', 'window=triangle'], "window='triangle'"),
    (['{healthy}', '--param', 'nonsense=1'], "'nonsense' is not a monitor parameter"),
    (['{healthy}', '--vanes', '0'], 'vane_count=0'),
    (['{healthy}', '--baseline-duration', '-1'], 'baseline_duration=-1'),
])
def test_bad_input_exits_2_naming_the_parameter(files, capsys, argv, match):
    argv = [a.format(healthy=files['healthy']) for a in argv]
    with pytest.raises(SystemExit) as exc:
        cli.main(['analyze', *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert match in err
    assert len(err.strip().splitlines()) == 1


def test_a_crack_in_the_learning_window_is_warned_about(files, capsys):
    """README's own cracked run: without --baseline the crack becomes the baseline."""
    out = analyze_json(capsys, files['cracked'])
    assert out['crack_detected'] is False            # the crack was learned as healthy...
    (warning,) = out['warnings']                      # ...and the user is told so
    assert 'crack_depth_ratio=0.3' in warning and '--baseline' in warning
    assert cli.main(['analyze', str(files['cracked'])]) == 0
    err = capsys.readouterr().err
    assert 'warning' in err and 'learning window' in err and len(err.splitlines()) == 1


def test_no_warning_for_a_healthy_file_an_onset_after_learning_or_a_given_baseline(files,
                                                                                   capsys):
    assert analyze_json(capsys, files['healthy'])['warnings'] == []
    # the onset file's crack starts at 6 s: after the 5 s learned from its first sample at 1 s
    assert analyze_json(capsys, files['onset'], '--baseline-duration', '5')['warnings'] == []
    assert analyze_json(capsys, files['cracked'], '--baseline',
                        files['healthy_pulse'])['warnings'] == []
    # a longer learning window reaches the onset
    (warning,) = analyze_json(capsys, files['onset'], '--baseline-duration', '5.5')['warnings']
    assert 't=6.001 s' in warning


def test_a_baseline_without_phasors_is_refused_at_load(files, capsys, tmp_path):
    from bladerotor_ros.analysis.baseline import Baseline
    from bladerotor_ros.analysis.detector import CrackDetector
    from bladerotor_ros.analysis.monitor_config import MonitorConfig
    from bladerotor_ros.model.parameters import ConfigError
    saved = tmp_path / 'b.json'
    assert cli.main(['analyze', str(files['healthy']), '--save-baseline', str(saved)]) == 0
    capsys.readouterr()
    data = json.loads(saved.read_text())
    for entry in data['indicators']:
        del entry['phasor']
    config = MonitorConfig({'vane_count': 7, 'blade_count': 5})
    with pytest.raises(ConfigError, match='no finite phasor'):
        CrackDetector(config, ('x', 'y', 'torsion_angle', 'torsion_rate'),
                      baseline=Baseline.from_dict(data))
    # the amplitude comparison needs no phasors
    CrackDetector(config.replace(baseline_mode='amplitude'), ('x', 'y'),
                  baseline=Baseline.from_dict(data))
    bad = dict(data, indicators=[dict(data['indicators'][0], amplitude=float('nan'))])
    with pytest.raises(ConfigError, match='finite amplitude'):
        Baseline.from_dict(bad)


def test_save_baseline_is_checked_before_the_work_and_written_atomically(files, capsys,
                                                                         tmp_path):
    target = tmp_path / 'b.json'
    target.write_text('previous')
    with pytest.raises(SystemExit) as exc:   # a bad input file: the old baseline stays
        cli.main(['analyze', str(tmp_path / 'missing.npz'), '--save-baseline', str(target)])
    assert exc.value.code == 2 and target.read_text() == 'previous'
    assert cli.main(['analyze', str(files['healthy']), '--save-baseline', str(target)]) == 0
    assert json.loads(target.read_text())['vane_count'] == 7
    assert [p.name for p in tmp_path.iterdir()] == ['b.json']
