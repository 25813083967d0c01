# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""``bladerotor analyze FILE.npz --baseline HEALTHY.npz``: the BTT part (apps/btt_offline.py).

Short records at the realistic sensor defaults (2 s at 2900 rpm, as in
test_btt_rig_analysis.py), one rig seed for all (the same machine: mistuning and probe
installation errors); the second healthy record is settled longer, so its noise is another
draw.  Blade 0 cracked to depth 0.3 must be named alone by the static deflection; a healthy
record against the healthy baseline names nobody.
"""

import json

import numpy as np
import pytest

from bladerotor_ros.apps import cli

COMMON = ['--vanes', '7', '--blades', '5', '--duration', '2', '--quiet']


@pytest.fixture(scope='module')
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp('analyze_btt')
    out = {name: root / f'{name}.npz' for name in ('healthy', 'healthy2', 'cracked')}
    assert cli.main(['simulate', '--out', str(out['healthy']), '--settle', '1', *COMMON]) == 0
    assert cli.main(['simulate', '--out', str(out['healthy2']), '--settle', '1.5',
                     *COMMON]) == 0
    assert cli.main(['simulate', '--out', str(out['cracked']), '--settle', '1',
                     '--crack-depth', '0.3', '--crack-blades', '0', *COMMON]) == 0
    out['root'] = root
    return out


def analyze_json(capsys, *argv):
    assert cli.main(['analyze', *map(str, argv), '--json']) == 0
    return json.loads(capsys.readouterr().out)


def test_cracked_blade_0_is_named_alone(files, capsys):
    out = analyze_json(capsys, files['cracked'], '--baseline', files['healthy'])
    b = out['btt']
    assert b['present'] is True
    assert b['cracked_blades'] == [0]
    assert b['crack_detected'] is True
    assert 'blade 0' in b['explanation'] and 'static deflection' in b['explanation']
    # the static deflections: 5 blades, each ~150-400 um at 2900 rpm (doc/btt.md: ~259 um)
    assert len(b['static_deflection_m']) == 5
    assert all(100e-6 < s < 500e-6 for s in b['static_deflection_m'])
    z = b['decision']['static_z']
    assert z[0] > b['decision']['threshold_z'] and max(z[1:]) < b['decision']['threshold_z']
    assert b['decision']['static_change_m'][0] > 1e-6       # the softened blade deflects more
    assert b['resonances'] == []                             # constant speed: no crossing


def test_healthy_against_healthy_names_no_blade(files, capsys):
    out = analyze_json(capsys, files['healthy2'], '--baseline', files['healthy'])
    b = out['btt']
    assert b['cracked_blades'] == [] and b['crack_detected'] is False
    assert max(b['decision']['static_z']) < b['decision']['threshold_z']


def test_printed_report_names_the_blade(files, capsys):
    assert cli.main(['analyze', str(files['cracked']), '--baseline', str(files['healthy'])]) == 0
    text = capsys.readouterr().out
    assert 'BTT CRACK DETECTED: crack suspected on blade 0' in text
    assert 'static tip deflection at 2900' in text


def test_without_baseline_no_decision(files, capsys):
    b = analyze_json(capsys, files['cracked'])['btt']
    assert b['decision'] is None and b['cracked_blades'] == []
    assert '--baseline' in b['note']


def strip(src, dst, drop):
    with np.load(src) as f:
        np.savez(dst, **{k: f[k] for k in f if not any(k.startswith(d) for d in drop)})


def test_file_without_btt_records_is_shaft_only(files, capsys):
    plain = files['root'] / 'plain.npz'
    strip(files['healthy'], plain, ('arrival_', 'opr_', 'btt_'))
    out = analyze_json(capsys, plain)
    assert out['btt'] == {'present': False, 'note': f'no BTT records in {plain}: shaft '
                                                    'analysis only'}
    assert cli.main(['analyze', str(plain)]) == 0
    assert f'no BTT records in {plain}: shaft analysis only' in capsys.readouterr().out


def test_incomplete_or_bad_btt_records_are_refused(files, capsys):
    part = files['root'] / 'part.npz'
    strip(files['healthy'], part, ('arrival_probes',))
    with pytest.raises(SystemExit, match='2'):
        cli.main(['analyze', str(part)])
    assert 'missing arrival_probes' in capsys.readouterr().err
    bad = files['root'] / 'bad.npz'
    with np.load(files['healthy']) as f:
        data = {k: f[k] for k in f}
    data['arrival_probes'] = data['arrival_probes'] + 7
    np.savez(bad, **data)
    with pytest.raises(SystemExit, match='2'):
        cli.main(['analyze', str(bad)])
    assert 'arrival_probes spans' in capsys.readouterr().err


def rrd_btt(path):
    from rerun.chunk import RrdReader
    reader = RrdReader(path)
    rows, texts, bars, points = {}, [], [], {}
    for chunk in reader.store().stream():
        batch = chunk.to_record_batch()
        name = chunk.entity_path
        if name.startswith('/monitor/btt/deflection/') and not chunk.is_static:
            assert {'sim_time', 'speed_rpm', 'btt_revolution'} <= set(batch.schema.names)
            rows[name.rsplit('_', 1)[1]] = (
                batch.column('btt_revolution').to_pylist(),
                [a[0] for a in batch.column('Scalars:scalars').to_pylist()])
        if name.startswith('/monitor/btt/resonance/') and not chunk.is_static:
            points[name.rsplit('_', 1)[1]] = (
                batch.column('speed_rpm').to_pylist(),
                [a[0] for a in batch.column('Scalars:scalars').to_pylist()])
        if name == '/monitor/btt/events':
            texts += [t[0] for t in batch.column('TextLog:text').to_pylist()]
        if name == '/monitor/btt/static_z':
            bars += [v[0]['buffer'] for v in batch.column('BarChart:values').to_pylist()]
    views = set()
    for chunk in reader.store(store=reader.blueprints()[0]).stream():
        batch = chunk.to_record_batch()
        if 'ViewBlueprint:space_origin' in batch.schema.names:
            views |= {(o[0] if isinstance(o, list) else o).lstrip('/')
                      for o in batch.column('ViewBlueprint:space_origin').to_pylist()}
    return rows, points, texts, bars, views


def test_recording_holds_the_btt_entities(files, capsys):
    pytest.importorskip('rerun')
    path = files['root'] / 'cracked.rrd'
    out = analyze_json(capsys, files['cracked'], '--baseline', files['healthy'], '--rrd', path)
    rows, _points, texts, bars, views = rrd_btt(path)
    assert sorted(rows) == ['0', '1', '2', '3', '4']
    revs, defl_um = rows['0']
    assert len(revs) == out['btt']['revolutions'] and revs == sorted(revs)
    # per revolution, mean over the probes: the static deflection (~280 um) within the
    # probes' installation offsets (-R d psi, ~100 um, doc/btt.md)
    assert np.median(defl_um) == pytest.approx(1e6 * out['btt']['static_deflection_m'][0],
                                               abs=150)
    decision = [t for t in texts if 'BTT crack decision' in t]
    assert len(decision) == 1 and 'crack suspected on blade 0' in decision[0]
    (values,) = bars
    assert int(np.argmax(values)) == 0 and len(values) == 5
    assert {'monitor/btt/static_z', 'monitor/btt/events'} <= views


def test_recorder_logs_a_resonance_fit_on_the_speed_timeline(tmp_path):
    pytest.importorskip('rerun')
    from bladerotor_ros.recording.session import open_recorder
    path = tmp_path / 'fit.rrd'
    rec = open_recorder(str(path))
    n = 50
    rec.log_btt(np.linspace(0, 1, n), np.arange(n), np.linspace(3400, 3450, n),
                np.full((n, 2), 2e-4),
                resonances=[{'blade': 1, 'engine_order': 7, 'natural_frequency_hz': 400.1,
                             'damping_ratio': 0.02, 'resonance_speed_rpm': 3429.4,
                             'amplitude_m': 4e-5, 'time_s': 0.5}],
                static_z=np.array([0.3, np.nan]), cracked_blades=(), explanation='none')
    rec.close()
    rows, points, texts, bars, _views = rrd_btt(path)
    assert points == {'1': ([3429], [pytest.approx(40.0)])}
    assert any('EO 7 at 3429.4 rpm, fn 400.10 Hz' in t for t in texts)
    assert bars == [[pytest.approx(0.3), 0.0]]        # NaN (unknown) drawn as 0
    assert rows['0'][1] == [pytest.approx(200.0)] * n


def test_simulate_rrd_records_the_btt_tip_deflections(files):
    pytest.importorskip('rerun')
    out, rrd = files['root'] / 'sim.npz', files['root'] / 'sim.rrd'
    assert cli.main(['simulate', '--out', str(out), '--rrd', str(rrd), '--settle', '1',
                     *COMMON]) == 0
    rows, _points, texts, bars, _views = rrd_btt(rrd)
    assert sorted(rows) == ['0', '1', '2', '3', '4'] and bars == [] and texts == []
    with np.load(out) as f:
        truth_blade, truth = f['btt_truth_blade'], f['btt_truth_deflection_m']
        n_opr = f['opr_times_s'].size
    for b, (revs, defl_um) in rows.items():
        assert n_opr - 2 <= len(revs) <= n_opr
        # the stream's deflection per revolution against the truth's mean: apart from the
        # mean of the 4 probes' installation offsets (-R d psi; 19 um at seed 0, doc/btt.md)
        assert np.median(defl_um) == pytest.approx(
            1e6 * truth[truth_blade == int(b)].mean(), abs=50)


def test_a_baseline_without_btt_gives_no_decision_and_another_layout_is_refused(files, capsys):
    shaft_only = files['root'] / 'shaft_only.npz'
    strip(files['healthy'], shaft_only, ('arrival_', 'opr_', 'btt_'))
    b = analyze_json(capsys, files['cracked'], '--baseline', shaft_only)['btt']
    assert b['decision'] is None and b['cracked_blades'] == []
    assert 'has no BTT records' in b['note']
    other = files['root'] / 'other_radius.npz'
    with np.load(files['healthy']) as f:
        data = {k: f[k] for k in f}
    data['btt_tip_radius_m'] = np.float64(0.2)
    np.savez(other, **data)
    with pytest.raises(SystemExit, match='2'):
        cli.main(['analyze', str(files['cracked']), '--baseline', str(other)])
    err = capsys.readouterr().err
    assert 'differs from the file' in err and 'tip radius 0.2 m' in err


RUN_UP = '0: speed_rpm=3150; 2: speed_rpm=3150; 14: speed_rpm=3750'


@pytest.fixture(scope='module')
def run_ups(tmp_path_factory):
    """Return a healthy and a blade-0-cracked (0.3) run-up 3150 -> 3750 rpm through EO 7."""
    root = tmp_path_factory.mktemp('analyze_btt_runup')
    out = {}
    for name, depth in (('healthy', '0'), ('cracked', '0.3')):
        out[name] = root / f'{name}.npz'
        assert cli.main(['simulate', '--out', str(out[name]), '--vanes', '7', '--blades', '5',
                         '--duration', '15.5', '--settle', '0', '--rpm', '3150',
                         '--scenario', RUN_UP, '--crack-depth', depth, '--crack-blades', '0',
                         '--quiet']) == 0
    return out


def test_a_run_up_names_the_cracked_blade_by_its_natural_frequency_in_words(run_ups, capsys):
    """Offline, the same words as the monitor's (measured: blade 0 -2.0 %, z = -41).

    Blade 3 rises by more sigmas (z = +43, the disk's coupling): the frequency test is
    one-sided, a crack only lowers its blade's frequency, so blade 0 is named.
    """
    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.model.modal import modal_analysis
    from bladerotor_ros.model.rotor import Rotor

    out = analyze_json(capsys, run_ups['cracked'], '--baseline', run_ups['healthy'])
    b = out['btt']
    assert b['cracked_blades'][:1] == [0] and b['crack_detected'] is True
    z = np.array(b['decision']['frequency_z'], dtype=float)
    assert z[0] < -b['decision']['threshold_z'] and z[0] == np.nanmin(z)
    words = b['explanation']
    assert 'blade 0: first-bending natural frequency' in words
    assert b['decision']['frequency_change_rel'][0] < 0
    assert '% below its own baseline at the EO 7 crossing near' in words
    # near the EO 7 crossing of the eigen-analysis's ND 2 blade modes (the crack moves it)
    rpm = int(words.split('crossing near ')[1].split()[0])
    cfg = RigConfig({'vane_count': 7, 'blade_count': 5, 'speed_rpm': float(rpm)})
    nd2 = [m.frequency_hz for m in modal_analysis(Rotor.from_config(cfg), cfg.omega)
           if m.kind == 'blade' and m.nodal_diameter == 2 and m.frequency_hz < 600]
    assert rpm == pytest.approx(min(nd2) / 7 * 60, rel=0.02)
    # the printed report has the same words
    assert cli.main(['analyze', str(run_ups['cracked']), '--baseline',
                     str(run_ups['healthy'])]) == 0
    assert f'BTT CRACK DETECTED: {words}' in capsys.readouterr().out
