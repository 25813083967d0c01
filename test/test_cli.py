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
    return subprocess.run([sys.executable, '-m', 'bladerotor_ros.apps.cli', *args],
                          capture_output=True, text=True, cwd=cwd, env=os.environ.copy(),
                          timeout=120)


def test_simulate_writes_the_npz(tmp_path):
    out = tmp_path / 'run.npz'
    proc = run('simulate', '--out', str(out), '--vane-count', '7', '--blade-count', '5',
               '--crack-depth-ratio', '0.3', '--duration', '0.5', '--settle', '0.2', '--seed',
               '3', '--probe-noise-m', '1e-8', '--eccentricity', '1e-6', '--mistuning', '0.01')
    assert proc.returncode == 0, proc.stderr
    data = np.load(out)
    for key in ('t', 'x', 'y', 'torsion', 'sample_rate', 'speed_rpm', 'vane_count',
                'blade_count', 'config'):
        assert key in data.files
    assert len(data['t']) == 5000 and float(data['sample_rate']) == 10000.0
    assert data['t'][0] == pytest.approx(0.2)
    cfg = json.loads(str(data['config']))
    assert cfg['crack_depth_ratio'] == 0.3 and cfg['seed'] == 3
    assert int(data['vane_count']) == 7 and int(data['blade_count']) == 5


def test_simulate_writes_the_blade_tip_timing_records(tmp_path):
    """The BTT stream and its truth as plain arrays, usable without our code.

    Read back with numpy alone: every blade passes every probe once per revolution after the
    settle time, the stream is the truth measured (sorted, probes in range, no blade index),
    and the configuration an outside tool needs is there.
    """
    out = tmp_path / 'run.npz'
    proc = run('simulate', '--out', str(out), '--duration', '1.5', '--settle', '0.25',
               '--seed', '2', '--quiet')
    assert proc.returncode == 0, proc.stderr
    with np.load(out) as data:
        t, probes, opr = data['arrival_times_s'], data['arrival_probes'], data['opr_times_s']
        angles, radius = data['btt_probe_angles_rad'], float(data['btt_tip_radius_m'])
        blades, fs = int(data['blade_count']), float(data['sample_rate'])
        truth_t, truth_blade = data['btt_truth_time_s'], data['btt_truth_blade']
        truth_probe, missed = data['btt_truth_probe'], data['btt_truth_missed']
        assert not any('blade' in name for name in data.files
                       if not name.startswith('btt_truth_') and name != 'blade_count')
        assert float(data['btt_clock_hz']) == 5e7
        deflection = data['btt_truth_deflection_m']
    assert t.dtype == np.float64 and probes.dtype == np.int64 and missed.dtype == bool
    assert radius == pytest.approx(0.18) and len(angles) == 4 and blades == 5
    # 1.5 s at 2900 rpm: 72.5 revolutions, every blade at every probe once in each
    revolutions = 1.5 * 2900 / 60
    for p in range(4):
        for b in range(blades):
            n = np.sum((truth_probe == p) & (truth_blade == b))
            assert abs(n - revolutions) <= 1
    assert np.all(truth_t >= 0.25 - 1 / fs) and np.all(t >= 0.25 - 1 / fs)
    assert abs(len(opr) - revolutions) <= 1 and np.all(np.diff(opr) > 0)
    assert np.all(np.diff(t) >= 0) and set(np.unique(probes)) == {0, 1, 2, 3}
    assert len(t) == np.sum(~missed) == len(truth_t)         # none missed at the defaults
    # the stream is the truth measured: 20 ns noise, 20 ns clock, the probe installation
    # error (5e-4 rad rms, 1.6 us at 2900 rpm) is the truth's, not an error of the stream
    order = np.argsort(truth_t, kind='stable')
    assert np.array_equal(probes, truth_probe[order])
    assert np.max(np.abs(t - truth_t[order])) < 200e-9
    assert 1e-7 < np.max(np.abs(deflection)) < 1e-3


@pytest.mark.parametrize('depth', ['1e-20', '5e-324'])
def test_a_vanishing_crack_depth_simulates_as_no_crack(tmp_path, depth):
    """Inside the range, so it must work (it once raised ZeroDivisionError in the kernel)."""
    out = tmp_path / 'run.npz'
    proc = run('simulate', '--out', str(out), '--crack-depth', depth, '--duration', '0.05',
               '--settle', '0')
    assert proc.returncode == 0 and 'Traceback' not in proc.stderr, proc.stderr
    with np.load(out) as data:
        assert np.isfinite(data['x']).all() and len(data['x']) == 500


@pytest.mark.parametrize('args, fragment', [
    (['--vanes', '0'], 'vane_count=0 is out of range'),
    (['--rpm', '-100'], 'speed_rpm=-100.0 is out of range'),
    (['--crack-depth', '1.0'], 'crack_depth_ratio=1.0 is out of range'),
    (['--config', 'missing.yaml'], "config='missing.yaml' cannot be read"),
    (['--sample-rate', '0'], 'argument --sample-rate: sample_rate=0.0 is out of range: allowed '
                             '100 <= sample_rate <= 1e+06 (Hz)'),
    (['--fs', '1e4'], 'unrecognized arguments: --fs 1e4'),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, fragment):
    proc = run('simulate', '--out', str(tmp_path / 'x.npz'), *args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], proc.stderr
    assert 'Traceback' not in proc.stderr


def test_a_flag_that_sets_a_table_parameter_is_named_after_it():
    """``--sample-rate`` for sample_rate, in every subcommand; aliases only the documented."""
    import argparse

    from bladerotor_ros.apps.cli import build_parser
    from bladerotor_ros.model.parameters import flag_of
    from bladerotor_ros.wire.node_parameters import NODE_PARAMETERS

    names = {spec.name for table in NODE_PARAMETERS.values() for spec in table}
    sub = next(a for a in build_parser(None)._actions
               if isinstance(a, argparse._SubParsersAction))
    aliases, seen = set(), set()
    for command, parser in sub.choices.items():
        for action in parser._actions:
            if action.dest in names:
                assert action.option_strings[0] == flag_of(action.dest), (command, action)
                aliases.update(action.option_strings[1:])
                seen.add(action.dest)
    assert aliases == {'--vanes', '--blades', '--rpm', '--crack-depth', '--rrd', '--connect'}
    assert {'sample_rate', 'probe_noise_m', 'real_time_factor', 'block_rate',
            'baseline_duration', 'crack_blades', 'rrd_path', 'raw_decimation',
            'connect_url', 'web_port'} <= seen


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
    assert law['vane_count'] == 7 and law['blade_count'] == 5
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


def test_help_and_laws_import_neither_numpy_scipy_nor_rerun():
    """Start-up cost: ``bladerotor --help`` and ``laws`` load only what they use."""
    code = ('import sys, contextlib, io\n'
            'from bladerotor_ros.apps import cli\n'
            'for argv in (["--help"], ["laws", "--vanes", "7", "--blades", "5"]):\n'
            '    with contextlib.redirect_stdout(io.StringIO()):\n'
            '        try:\n'
            '            cli.main(argv)\n'
            '        except SystemExit:\n'
            '            pass\n'
            'print(sorted({m.split(".")[0] for m in sys.modules} & '
            '{"numpy", "scipy", "rerun", "pyarrow", "rclpy", "matplotlib"}))\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == '[]'


def test_subcommand_help_still_lists_the_lazy_ones():
    proc = run('--help')
    assert proc.returncode == 0
    for sub in ('simulate', 'laws', 'modes', 'campbell', 'analyze', 'demo'):
        assert sub in proc.stdout
    proc = run('analyze', '--help')
    assert proc.returncode == 0 and '--save-baseline' in proc.stdout


def test_simulate_output_is_member_for_member_what_savez_wrote(tmp_path):
    """The streamed file equals, byte for byte per member, the in-memory savez of before."""
    import zipfile

    from bladerotor_ros.model.config import RigConfig
    from bladerotor_ros.model.simulation import simulate
    out = tmp_path / 'run.npz'
    proc = run('simulate', '--out', str(out), '--duration', '2.5', '--settle', '0.3',
               '--crack-depth', '0.3', '--probe-noise-m', '1e-7', '--seed', '4', '--quiet')
    assert proc.returncode == 0, proc.stderr
    cfg = RigConfig({'crack_depth_ratio': 0.3, 'probe_noise_m': 1e-7, 'seed': 4})
    result = simulate(cfg, 2.5, 0.3)
    assert len(result['keyphasor_times_s']) >= 2.5 * 2900 / 60 - 1     # one pulse per rev
    ref = tmp_path / 'ref.npz'
    assert len(result['arrival_times_s']) > 0
    np.savez(ref, **result.to_npz(), speed_rpm=cfg.speed_rpm, vane_count=cfg.vane_count,
             blade_count=cfg.blade_count, config=cfg.to_json(),
             btt_probe_angles_rad=cfg.btt_probe_angles_rad, btt_tip_radius_m=0.18,
             btt_clock_hz=cfg.btt_clock_hz)
    with zipfile.ZipFile(out) as a, zipfile.ZipFile(ref) as b:
        assert a.testzip() is None
        assert a.namelist() == b.namelist()
        for name in b.namelist():
            assert a.read(name) == b.read(name), name
        assert {i.compress_type for i in a.infolist()} == {zipfile.ZIP_STORED}
    assert sorted(p.name for p in tmp_path.iterdir()) == ['ref.npz', 'run.npz']


def test_no_progress_meter_when_stderr_is_not_a_terminal(tmp_path):
    # (duration + settle) * fs > 2e6 samples is a "long run" that shows the meter on a TTY
    proc = run('simulate', '--out', str(tmp_path / 'long.npz'), '--sample-rate', '1e5',
               '--duration', '20.5', '--settle', '0', '--no-aero')
    assert proc.returncode == 0, proc.stderr
    assert '\r' not in proc.stderr and '%' not in proc.stderr


def _wait_for(predicate, proc):
    """Wait until ``predicate()`` (evidence), failing if the process ends first."""
    import time
    while not predicate():
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.02)


@pytest.mark.parametrize('sig, status, word', [('SIGTERM', 143, 'terminated'),
                                               ('SIGINT', 130, 'interrupted')])
def test_a_signal_during_simulate_leaves_the_previous_file_intact(tmp_path, sig, status, word):
    import signal
    out = tmp_path / 'run.npz'
    out.write_bytes(b'previous result')
    # a shell script's background job (`pytest ... &`) ignores SIGINT, and so would the
    # child: give it the default disposition, as an interactive shell does
    proc = subprocess.Popen([sys.executable, '-m', 'bladerotor_ros.apps.cli', 'simulate', '--out',
                             str(out), '--duration', '3000', '--settle', '0', '--quiet'],
                            stderr=subprocess.PIPE, text=True, env=os.environ.copy(),
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        # evidence that the writer runs: its hidden .part file beside the target
        _wait_for(lambda: any(p.name.startswith('.run.npz.') for p in tmp_path.iterdir()),
                  proc)
        proc.send_signal(getattr(signal, sig))
        err = proc.communicate(timeout=120)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, err
    assert err.strip().splitlines() == [f'bladerotor: {word}']
    assert out.read_bytes() == b'previous result'
    assert [p.name for p in tmp_path.iterdir()] == ['run.npz']


def test_a_full_disk_during_simulate_gives_one_line_and_keeps_the_previous_file(
        tmp_path, monkeypatch, capsys):
    import errno

    from bladerotor_ros.apps import cli

    out = tmp_path / 'run.npz'
    out.write_bytes(b'previous result')
    calls = []

    def pwrite(fd, data, offset):  # the disk fills up on the 20th write
        calls.append(offset)
        if len(calls) == 20:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return len(data)  # pretends to write: the file stays sparse

    monkeypatch.setattr(os, 'pwrite', pwrite)
    with pytest.raises(SystemExit) as stop:
        cli.main(['simulate', '--out', str(out), '--duration', '5', '--settle', '0',
                  '--quiet'])
    assert stop.value.code == 2 and len(calls) == 20
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f'bladerotor: error: out={str(out)!r} cannot be written: '
                   f'{os.strerror(errno.ENOSPC)}'], err
    assert [p.name for p in tmp_path.iterdir()] == ['run.npz']
    assert out.read_bytes() == b'previous result'


def test_simulate_steps_at_most_the_pipeline_depth_ahead_of_the_writer(tmp_path, monkeypatch):
    """Memory stays flat: the stepping waits for the writer when it is that far ahead."""
    import concurrent.futures
    import threading

    from bladerotor_ros.apps import cli
    from bladerotor_ros.model import simulation

    depth = cli.SIMULATE_PIPELINE_DEPTH
    real_blocks, real_result = simulation.deferred_blocks, concurrent.futures.Future.result
    seen = {'stepped': 0, 'finished': 0, 'waits': 0, 'done': False, 'ahead': []}
    change = threading.Condition()

    def result(future, timeout=None):      # evidence that the stepping waits for the writer
        with change:
            seen['waits'] += 1
            change.notify_all()
        return real_result(future, timeout)

    def lagging(finish, k):
        def run():
            with change:   # a slow writer: block k is finished once the stepping waits for
                change.wait_for(lambda: seen['waits'] > k or seen['done']   # it, or has
                                or seen['stepped'] > k + depth + 1)         # gone past that
            record = finish()
            with change:
                seen['finished'] += 1
            return record
        return run

    def counted(*args, **kwargs):
        for k, finish in enumerate(real_blocks(*args, **kwargs)):
            with change:
                seen['ahead'].append(k - seen['finished'])
                seen['stepped'] = k + 1
                change.notify_all()
            yield lagging(finish, k)
        with change:
            seen['done'] = True
            change.notify_all()

    monkeypatch.setattr(simulation, 'deferred_blocks', counted)
    monkeypatch.setattr(concurrent.futures.Future, 'result', result)
    out = tmp_path / 'run.npz'
    assert cli.main(['simulate', '--out', str(out), '--duration', '9', '--settle', '0',
                     '--crack-depth-ratio', '0.3', '--quiet']) == 0
    assert seen['stepped'] == 9 and seen['finished'] == 9
    assert max(seen['ahead']) == depth, seen['ahead']
    with np.load(out) as record:
        assert len(record['x']) == 9 * 10000 and np.all(np.diff(record['t']) > 0)


def test_simulate_on_one_core_writes_the_same_file_serially(tmp_path, monkeypatch):
    import zipfile

    from bladerotor_ros.apps import cli
    from bladerotor_ros.model import simulation

    cfg = cli.RigConfig({'crack_depth_ratio': 0.3, 'blade_count': 7, 'probe_noise_m': 1e-7})
    cli.write_simulation(tmp_path / 'two.npz', cfg, 2.5, 0.4)
    monkeypatch.setattr(os, 'sched_getaffinity', lambda pid: {0})
    monkeypatch.setattr(simulation, 'deferred_blocks', None)       # not called on one core
    cli.write_simulation(tmp_path / 'one.npz', cfg, 2.5, 0.4)
    with zipfile.ZipFile(tmp_path / 'two.npz') as a, zipfile.ZipFile(tmp_path / 'one.npz') as b:
        assert a.namelist() == b.namelist()
        for name in a.namelist():
            assert a.read(name) == b.read(name), name


@pytest.mark.parametrize('where', ['stepping', 'writer'])
def test_a_simulation_error_in_either_thread_gives_one_line_and_keeps_the_previous_file(
        tmp_path, monkeypatch, capsys, where):
    from bladerotor_ros.apps import cli
    from bladerotor_ros.model import simulation

    out = tmp_path / 'run.npz'
    out.write_bytes(b'previous result')
    real_blocks = simulation.deferred_blocks
    message = 'the model state became non-finite (a test)'

    def failing(*args, **kwargs):
        for k, finish in enumerate(real_blocks(*args, **kwargs)):
            if k == 3 and where == 'stepping':
                raise simulation.SimulationError(message)
            if k == 3:
                def finish():
                    raise simulation.SimulationError(message)
            yield finish

    monkeypatch.setattr(simulation, 'deferred_blocks', failing)
    with pytest.raises(SystemExit) as stop:
        cli.main(['simulate', '--out', str(out), '--duration', '6', '--settle', '0',
                  '--quiet'])
    assert stop.value.code == 2
    assert capsys.readouterr().err.strip().splitlines() == [f'bladerotor: error: {message}']
    assert [p.name for p in tmp_path.iterdir()] == ['run.npz']
    assert out.read_bytes() == b'previous result'


def test_a_killed_simulate_leaves_no_file_under_the_final_name(tmp_path):
    """SIGKILL (no clean-up at all) mid-write: only the hidden .part file remains."""
    import signal
    out = tmp_path / 'run.npz'
    proc = subprocess.Popen([sys.executable, '-m', 'bladerotor_ros.apps.cli', 'simulate', '--out',
                             str(out), '--duration', '3000', '--settle', '0', '--quiet'],
                            stderr=subprocess.PIPE, text=True, env=os.environ.copy())
    try:
        # evidence of a half-written record: the .part file holds data beyond its headers
        _wait_for(lambda: any(p.name.endswith('.part') and p.stat().st_size > 1 << 20
                              for p in tmp_path.iterdir()), proc)
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    names = [p.name for p in tmp_path.iterdir()]
    assert len(names) == 1 and names[0].startswith('.run.npz.') and names[0].endswith('.part')


@pytest.mark.parametrize('lowpass_hz, loaded', [(None, False), (2000.0, True)])
def test_simulate_imports_scipy_signal_only_for_the_probe_filter(tmp_path, lowpass_hz, loaded):
    """Start-up cost: scipy.signal (~1.7 s) is loaded only when the probe low-pass is on.

    ``None``: the command as a user runs it (filter off by default); 2000 Hz: the same run
    with the filter switched on in its configuration, where scipy.signal is needed.
    """
    code = ('import sys\n'
            'from bladerotor_ros.apps import cli\n')
    if lowpass_hz is not None:  # no flag for it, and --config loads the node tables
        code += ('config_from_args = cli.config_from_args\n'
                 'cli.config_from_args = lambda args: config_from_args(args).replace('
                 f'probe_lowpass_hz={lowpass_hz})\n')
    code += (f'status = cli.main(["simulate", "--out", {str(tmp_path / "x.npz")!r}, '
             '"--duration", "0.05", "--settle", "0", "--quiet"])\n'
             'print(status, "scipy.signal" in sys.modules)\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ['0', str(loaded)]


def test_sigint_during_start_up_gives_one_line_and_130(monkeypatch, capsys):
    """Ctrl-C while a subcommand's modules load (scipy, rerun: most of the start-up)."""
    import importlib

    from bladerotor_ros.apps import cli

    def interrupted(name, *args):
        raise KeyboardInterrupt

    monkeypatch.setattr(importlib, 'import_module', interrupted)
    assert cli.main(['analyze', 'run.npz']) == 130
    assert capsys.readouterr().err.strip().splitlines() == ['bladerotor: interrupted']


def test_an_exponent_float_without_a_dot_means_the_same_to_cli_and_launcher(tmp_path):
    """``probe_noise_m: 1e-7`` is a double to ROS's params parser; so it is to us."""
    config = tmp_path / 'p.yaml'
    config.write_text('/**:\n  ros__parameters:\n    probe_noise_m: 1e-7\n'
                      '    eccentricity: 1.0e-6\n    sample_rate: 1e4\n')
    out = tmp_path / 'a.npz'
    proc = run('simulate', '--out', str(out), '--config', str(config), '--duration', '0.1',
               '--settle', '0', '--quiet')
    assert proc.returncode == 0, proc.stderr
    stored = json.loads(str(np.load(out)['config']))
    assert stored['probe_noise_m'] == 1e-7 and stored['eccentricity'] == 1e-6
    assert stored['sample_rate'] == 1e4
    launch = subprocess.run([sys.executable, '-m', 'bladerotor_ros.apps.launcher', str(config),
                             '--dry-run', '-p', 'probe_noise_m:=2e-7'], capture_output=True,
                            text=True, timeout=120, env=os.environ.copy())
    assert launch.returncode == 0, launch.stderr
    assert 'Traceback' not in launch.stderr


def test_yaml_alias_bomb_is_refused_at_once_with_a_short_line(tmp_path):
    from bladerotor_ros.model.parameters import ConfigError
    from bladerotor_ros.model.params_file import load_yaml
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for i in range(1, 9):
        prev = chr(96 + i)
        lines.append(f'{chr(97 + i)}: &{chr(97 + i)} [' + ','.join([f'*{prev}'] * 9) + ']')
    bomb = tmp_path / 'bomb.yaml'
    bomb.write_text('\n'.join(lines) + '\n')
    with pytest.raises(ConfigError, match='anchors') as exc:
        load_yaml(bomb)
    assert len(str(exc.value)) < 300


def test_ros_params_parser_reads_the_file_as_the_cli_does(tmp_path):
    """The reference: rcl's own params-file parser (through rclpy) on the same file."""
    from ros_helpers import ros_env

    from bladerotor_ros.model.params_file import read_yaml
    params = tmp_path / 'p.yaml'
    params.write_text('/**:\n  ros__parameters:\n    probe_noise_m: 1e-7\n    eccentricity: 2E-6\n'
                      '    aero_mean_load: 1.5e2\n    speed_rpm: 2900.0\n')
    code = ('import json, rclpy\n'
            'from rclpy.node import Node\n'
            f'rclpy.init(args=["--ros-args", "--params-file", {str(params)!r}])\n'
            'node = Node("rig")\n'
            'out = {}\n'
            'for name in ("probe_noise_m", "eccentricity", "aero_mean_load", "speed_rpm"):\n'
            '    out[name] = node.declare_parameter(name, 0.0).value\n'
            'print(json.dumps(out))\n'
            'node.destroy_node()\n'
            'rclpy.shutdown()\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, env=ros_env(83))
    assert proc.returncode == 0, proc.stderr
    ros = json.loads(proc.stdout.strip().splitlines()[-1])
    assert ros == {'probe_noise_m': 1e-7, 'eccentricity': 2e-6, 'aero_mean_load': 150.0,
                   'speed_rpm': 2900.0}
    assert read_yaml(params)['/**']['ros__parameters'] == ros
