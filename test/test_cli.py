# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The offline command line, run as a user would (separate process)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest


def run(*args, cwd=None):
    return subprocess.run([sys.executable, '-m', 'bladerotor_ros.cli', *args],
                          capture_output=True, text=True, cwd=cwd, env=os.environ.copy(),
                          timeout=120)


def test_simulate_writes_the_npz(tmp_path):
    out = tmp_path / 'run.npz'
    proc = run('simulate', '--out', str(out), '--vanes', '7', '--blades', '5',
               '--crack-depth', '0.3', '--duration', '0.5', '--settle', '0.2', '--seed', '3',
               '--noise', '1e-8', '--eccentricity', '1e-6', '--mistuning', '0.01')
    assert proc.returncode == 0, proc.stderr
    data = np.load(out)
    for key in ('t', 'x', 'y', 'torsion', 'fs', 'rpm', 'vanes', 'blades', 'config'):
        assert key in data.files
    assert len(data['t']) == 5000 and float(data['fs']) == 10000.0
    assert data['t'][0] == pytest.approx(0.2)
    cfg = json.loads(str(data['config']))
    assert cfg['crack_depth_ratio'] == 0.3 and cfg['seed'] == 3
    assert int(data['vanes']) == 7 and int(data['blades']) == 5


@pytest.mark.parametrize('args, fragment', [
    (['--vanes', '0'], 'vane_count=0 is out of range'),
    (['--rpm', '-100'], 'speed_rpm=-100.0 is out of range'),
    (['--crack-depth', '1.0'], 'crack_depth_ratio=1.0 is out of range'),
    (['--config', 'missing.yaml'], "config='missing.yaml' cannot be read"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, fragment):
    proc = run('simulate', '--out', str(tmp_path / 'x.npz'), *args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], proc.stderr
    assert 'Traceback' not in proc.stderr


def test_unknown_key_and_bad_yaml(tmp_path):
    (tmp_path / 'k.yaml').write_text('/**:\n  ros__parameters:\n    blade_cout: 5\n')
    (tmp_path / 'y.yaml').write_text('vane_count: [\n')
    for name, fragment in (('k.yaml', "unknown parameter 'blade_cout'"),
                           ('y.yaml', 'is not valid YAML')):
        proc = run('simulate', '--out', 'x.npz', '--config', name, cwd=tmp_path)
        assert proc.returncode == 2 and fragment in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1


def test_laws_json():
    proc = run('laws', '--vanes', '7', '--blades', '5', '--json')
    law = json.loads(proc.stdout)
    assert law['bezout_j'] == 3 and law['coprime'] is True and law['gcd'] == 1
    assert law['lateral']['aero'] == [15, 20, 50, 55]
    assert law['torsion'] == {'aero': [35], 'crack': [7, 14, 21, 28, 42, 49, 56]}
    text = run('laws', '--vanes', '5', '--blades', '5').stdout
    assert 'not coprime' in text and '(none)' in text


def test_modes_json_labels():
    proc = run('modes', '--rpm', '2900', '--json')
    modes = json.loads(proc.stdout)['modes']
    labels = [m['label'] for m in modes]
    assert 'shaft torsion 1' in labels
    assert any(label.startswith('shaft bending 1 forward') for label in labels)
    assert any(m['kind'] == 'blade' and m['nodal_diameter'] == 2 for m in modes)


def test_campbell_table_and_picture(tmp_path):
    png = tmp_path / 'c.png'
    proc = run('campbell', '--rpm-max', '6000', '--points', '21', '--out', str(png))
    assert proc.returncode == 0, proc.stderr
    assert 'crossings' in proc.stdout and 'blade bending 1' in proc.stdout
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_help_for_each_subcommand():
    for sub in ('simulate', 'laws', 'modes', 'campbell'):
        proc = run(sub, '--help')
        assert proc.returncode == 0 and 'usage: bladerotor' in proc.stdout
