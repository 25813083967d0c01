# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""``bladerotor bench-node``: our monitor_node scored over the smoke suite through ROS."""

import json
import os
from pathlib import Path
import shlex
import signal
import subprocess
import sys
import time

import pytest
import yaml

from bladerotor_ros.bench.suite import load_suite
from bladerotor_ros.common.domains import LOCK_DIR

SUITES = Path(__file__).resolve().parents[1] / 'config' / 'suites'
REPO_ROOT = Path(__file__).resolve().parents[1]


def _env():
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [str(REPO_ROOT)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    return env


def run(*args, timeout=600):
    return subprocess.run([sys.executable, '-m', 'bladerotor_ros.apps.cli', 'bench-node', *args],
                          capture_output=True, text=True, env=_env(), timeout=timeout)


def test_monitor_node_scored_on_the_smoke_suite(tmp_path):
    """doc/bench.md's example: the node gets the suite's detector settings and detects."""
    out = tmp_path / 'card.json'
    proc = run(str(SUITES / 'smoke.yaml'), '--node',
               f'{sys.executable} -m bladerotor_ros.nodes.monitor',
               # real time, not the default 5x: on a loaded machine a node that lags behind
               # the rig alarms after its scenario's end (a node's lag counts, by contract)
               '--parallel', '2', '--real-time-factor', '1',
               '--json', str(out), '--plots', str(tmp_path / 'card'), '--logs',
               str(tmp_path / 'logs'))
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert 'not judged' not in proc.stderr, proc.stderr
    card = json.loads(out.read_text())
    scenarios = load_suite(SUITES / 'smoke.yaml').scenarios()
    assert card['scenarios'] == 4 and card['failed'] == {} and card['not_judged'] == {}
    assert card['settings'] == {'baseline_duration': 3.0, 'averages': 4}
    # the 0.4 crack appearing at 5 s is flagged on both seeds, the healthy rotors never
    assert card['confusion'] == {'tp': 2, 'fn': 0, 'fp': 0, 'tn': 2}
    assert card['pod_by_depth'] == [{'depth': 0.4, 'n': 2, 'detected': 2, 'pod': 1.0,
                                     'ci95': card['pod_by_depth'][0]['ci95']}]
    by_id = {row['scenario_id']: row for row in card['per_scenario']}
    assert set(by_id) == {s.scenario_id for s in scenarios}
    for s in scenarios[2:]:
        row = by_id[s.scenario_id]
        assert row['outcome'] == 'detected' and row['first_alarm_s'] >= 5.0
        assert 0.0 <= row['latency_s'] <= s.duration_s - s.crack_onset_s
    assert card['false_alarms'] == 0
    assert card['healthy_hours'] == 2 * 8.0 / 3600.0
    assert (tmp_path / 'card_pod.png').stat().st_size > 0
    # the node got the machine's counts, sim time and the suite's detector settings, the
    # rig the scenario's settings
    node = yaml.safe_load((tmp_path / 'logs' / f'{scenarios[2].scenario_id}.node.yaml')
                          .read_text())['/**']['ros__parameters']
    assert node == {'use_sim_time': True, 'vane_count': 7, 'blade_count': 5,
                    'baseline_duration': 3.0, 'averages': 4}
    rig = yaml.safe_load((tmp_path / 'logs' / f'{scenarios[2].scenario_id}.rig.yaml')
                         .read_text())['/**']['ros__parameters']
    assert rig['scenario'] == '5.0: crack_depth_ratio=0.4' and rig['seed'] == 0
    assert rig['wait_for_subscribers'] == 1


#: A 2 s suite the monitor judges without a baseline (its first spectra at 0.83 s).
ONE_SUITE = {'suite': 'one', 'duration_s': 2.0, 'detector': {'baseline_duration': 0.0}}


def test_a_node_that_dies_fails_its_scenario_with_the_reason(tmp_path):
    """... and a scenario too short for the detector settings is not run, said per scenario."""
    suite = tmp_path / 'one.yaml'
    suite.write_text(yaml.safe_dump({**ONE_SUITE, 'sweep': {'crack_depth_ratio': [0.0, 0.4],
                                                            'crack_onset_s': [1.0]}}))
    # averages=3: the crack of 1 s is judged from 1 + (32 + 2 x 8 + 8) / (2900 / 60) = 2.16 s
    proc = run(str(suite), '--node', f'{sys.executable} -c "import sys; sys.exit(3)"',
               '--param', 'averages=3', '--logs', str(tmp_path / 'logs'))
    assert proc.returncode == 1
    healthy, cracked = (s.scenario_id for s in load_suite(suite).scenarios())
    assert f'scenario {healthy} failed: RuntimeError: node: no publisher of ' \
        'monitor/crack_alarm:' in proc.stderr and 'exited with status 3' in proc.stderr, \
        proc.stderr
    assert f'bladerotor bench-node: scenario {cracked} not judged: ends at 2 s, before the ' \
        'monitor can judge its crack of 1 s (2.16 s' in proc.stderr, proc.stderr
    assert 'FAILED' in proc.stdout and f'NOT JUDGED {cracked}' in proc.stdout
    assert not (tmp_path / 'logs' / f'{cracked}.node.yaml').exists()  # never started
    node = yaml.safe_load((tmp_path / 'logs' / f'{healthy}.node.yaml').read_text())
    assert node['/**']['ros__parameters']['averages'] == 3  # --param over the suite's


def test_a_suite_nothing_of_which_can_be_judged_is_refused(tmp_path):
    suite = tmp_path / 'short.yaml'
    suite.write_text(yaml.safe_dump({'suite': 'short', 'duration_s': 2.0}))  # 60 s baseline
    proc = run(str(suite), '--node', 'monitor_node')
    assert proc.returncode == 2 and proc.stderr.strip().count('\n') == 0, proc.stderr
    assert 'no scenario can be judged with these detector settings (first: ends at 2 s, ' \
        'before the monitor judges anything (60.3 s' in proc.stderr, proc.stderr
    proc = run(str(SUITES / 'smoke.yaml'), '--node', 'monitor_node', '--param', 'averages=0')
    assert proc.returncode == 2 and '--param: averages=0 is out of range' in proc.stderr, \
        proc.stderr


def test_bad_options_exit_2_with_one_line(tmp_path):
    for args, fragment in ((['--node', 'no_such_command_xyz'], "'no_such_command_xyz' is not "
                            'an executable'),
                           (['--node', 'monitor_node', '--real-time-factor', '-1'],
                            'real_time_factor=-1.0 is out of range')):
        proc = run(str(SUITES / 'smoke.yaml'), *args)
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.strip().count('\n') == 0 and fragment in proc.stderr, proc.stderr


#: A node that writes its pid and waits (it never publishes a verdict).
_PID_NODE = ('import os, sys, time\n'
             'open(sys.argv[1], "w").write(str(os.getpid()))\n'
             'time.sleep(600)\n')


@pytest.mark.parametrize('sig', [signal.SIGKILL, signal.SIGTERM])
def test_the_node_stops_when_bench_node_is_killed_or_stopped(tmp_path, sig):
    """SIGKILL: the node dies with bench-node; SIGTERM: it is stopped, exit 143, one line."""
    suite = tmp_path / 'one.yaml'
    suite.write_text(yaml.safe_dump(ONE_SUITE))
    pid_file = tmp_path / 'node.pid'
    node = shlex.join([sys.executable, '-c', _PID_NODE, str(pid_file)])
    scratch = tmp_path / 'tmp'   # bench-node's temporary directory: removed unless killed
    scratch.mkdir()
    bench = subprocess.Popen([sys.executable, '-m', 'bladerotor_ros.apps.cli', 'bench-node',
                              str(suite), '--node', node], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True,
                             env={**_env(), 'TMPDIR': str(scratch),
                                  'BLADEROTOR_DOMAIN_LOCK_DIR': str(LOCK_DIR)})
    try:
        deadline = time.monotonic() + 120
        while not (pid_file.exists() and pid_file.read_text().strip()):
            assert time.monotonic() < deadline and bench.poll() is None, bench.communicate()
            time.sleep(0.05)
        child = int(pid_file.read_text())
        bench.send_signal(sig)
        _, stderr = bench.communicate(timeout=60)
        deadline = time.monotonic() + 30
        while _alive(child):
            assert time.monotonic() < deadline, 'the node outlived bench-node'
            time.sleep(0.05)
        if sig == signal.SIGTERM:
            assert bench.returncode == 128 + signal.SIGTERM, stderr
            assert stderr.strip() == ('bladerotor bench-node: stopped by SIGTERM; the rig and '
                                      'node processes are stopped'), stderr
            assert not list(scratch.glob('bench_node_*')), 'the temporary directory is left'
    finally:
        if bench.poll() is None:
            bench.kill()
            bench.wait()


def _alive(pid: int) -> bool:
    try:
        with open(f'/proc/{pid}/stat') as handle:
            return handle.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except OSError:
        return False
