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
"""The demo (ROS graph and offline) and the recorder node, read back from the .rrd.

ROS tests run the nodes as child processes, each test in its own ROS_DOMAIN_ID (claimed by
ros_helpers.domain), localhost discovery; discovery is awaited on matched publishers and
subscriptions, and the recorder's progress on its JSON status lines (child_status), never on
wall time.
"""

from __future__ import annotations

import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy  # noqa: F401 - ROS tests must run where ROS is installed (CI): never skip
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64MultiArray

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ros_helpers import (domain, NodeProcess, REPO_ROOT, ros_context, ros_env, running,  # noqa
                         spin_until)
from test_recording import (blade_tip_heights, blueprint_views, column_values,  # noqa: E402
                            sensor_table, SENSORS, static_paths, temporal_rows)

from bladerotor_ros import recording  # noqa: E402
from bladerotor_ros.common.child_status import last_status, STATUS_FILE_ENV  # noqa: E402
from bladerotor_ros.common.domains import LOCK_DIR  # noqa: E402
from bladerotor_ros.wire.topics import LATERAL, sensor_qos  # noqa: E402


def _texts(path, entity):
    return [t[0] if isinstance(t, list) else t for t in column_values(path, entity,
                                                                       'TextLog:text')]


def test_ros_demo_prints_the_alarm_and_leaves_a_recording(tmp_path):
    rrd = tmp_path / 'demo.rrd'
    done = subprocess.run(
        [sys.executable, '-m', 'bladerotor_ros.apps.demo', 'demo', '--domain-id', str(domain(56)),
         '--duration', '14', '--crack-at', '9', '--rrd', str(rrd)],
        cwd=tmp_path, env=ros_env(56), capture_output=True, text=True, timeout=120)
    out = done.stdout
    assert done.returncode == 0, out + done.stderr
    assert 'ALARM at t=' in out and 'crack suspected' in out, out
    assert 'detection latency:' in out and 'injecting a crack' in out, out
    injected = float(out.split('injected at t=')[1].split()[0])
    assert injected >= 9.0
    assert f'open it with: rerun {rrd}' in out
    rows = temporal_rows(rrd)
    # every block the recorder received is in the file; it receives from the moment DDS
    # matched it with the rig (1-2 s of wall time after the rig starts)
    received = int(out.split('wrote ')[1].split('(')[1].split()[2])
    assert rows[SENSORS] == received > 0
    # the recording covers the alarm, which came after the injection
    alarm_s = float(out.split('ALARM at t=')[1].split()[0])
    ns, _ = sensor_table(rrd)
    assert ns[0] * 1e-9 < injected < alarm_s <= ns[-1] * 1e-9 + 0.05
    # the command that serves the file at the alarm, and the fragment of the link it prints
    prefix = (f'viewer at the alarm: {sys.executable} -m bladerotor_ros.recording '
              f'{rrd.resolve()} --at ')
    assert prefix in out, out
    at_s = float(out.split(prefix)[1].split()[0])   # printed to the ms, the alarm to 10 ms
    assert abs(at_s - alarm_s) <= 0.005 + 1e-9, (at_s, alarm_s)
    when, start, end = re.search(r'#when=sim_time@\+([0-9.]+)s&time_selection=sim_time@'
                                 r'\+([0-9.]+)s\.\.\+([0-9.]+)s\)', out).groups()
    assert float(when) == at_s
    assert abs(float(start) - (alarm_s - 3)) <= 0.0055  # the alarm is printed to 10 ms
    assert abs(float(end) - (alarm_s + 2)) <= 0.0055
    # the recording's own first alarm is the one printed (what the command opens at)
    assert abs(recording.first_alarm_s(rrd) - alarm_s) <= 0.005 + 1e-9
    alarms = [t for t in _texts(rrd, '/monitor/events') if '[ALARM]' in t]
    assert len(alarms) == 1 and 'crack suspected' in alarms[0]
    assert any('crack_alarm -> true' in t for t in _texts(rrd, '/monitor/events'))
    assert rows['/monitor/spectrum/torsion_angle/amplitude'] > 0
    truth = [s[0] for s in column_values(rrd, '/rig/truth/crack', 'StateChange:state')]
    assert truth[-1] == 'crack'
    assert len(blueprint_views(rrd)) >= 12
    # the 3D view is driven by the rig's rotor snapshots: deflected blades
    assert rows['/rotor/blades'] > 0 and np.any(np.abs(blade_tip_heights(rrd)) > 0)


def test_offline_demo_cli(tmp_path):
    rrd = tmp_path / 'off.rrd'
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    done = subprocess.run(
        [sys.executable, '-m', 'bladerotor_ros.apps.demo', 'demo', '--mode', 'offline',
         '--duration', '8', '--crack-at', '6', '--rrd', str(rrd)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'ALARM at t=' in done.stdout and 'detection latency:' in done.stdout
    assert temporal_rows(rrd)[SENSORS] == 80000


@pytest.mark.parametrize('argv, match', [
    (['--crack-at', '20', '--duration', '10'], 'crack-at=20.0 is out of range'),
    (['--crack-depth', '1.5'], 'crack_depth_ratio=1.5 is out of range'),
    (['--crack-depth-ratio', '0'], 'crack_depth_ratio=0.0 is out of range'),
    (['--real-time-factor', '-1'], 'argument --real-time-factor: real_time_factor=-1.0 is out '
                                   'of range: allowed 0 (as fast as possible) or 0.001 <= '
                                   'real_time_factor <= 1000'),
    # the rig node refuses it at start: so does the flag, from the same table
    (['--real-time-factor', '0.0005'], 'real_time_factor=0.0005 is out of range: allowed 0 '
                                       '(as fast as possible) or 0.001 <='),
    (['--rtf', '3'], 'unrecognized arguments: --rtf'),
])
def test_demo_refuses_bad_options(argv, match):
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    done = subprocess.run([sys.executable, '-m', 'bladerotor_ros.apps.demo', 'demo', *argv],
                          env=env, capture_output=True, text=True, timeout=30)
    assert done.returncode == 2
    assert match in done.stderr


def _wait_for_recording(domain_id: int, rig: NodeProcess, recorder: NodeProcess,
                        ctx) -> None:
    """Wait until the recorder subscribes to the rig's lateral topic and data flows."""
    node = rclpy.create_node('probe', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    got = []
    node.create_subscription(Float64MultiArray, '/' + LATERAL.topic, got.append, sensor_qos())
    topic = '/' + LATERAL.topic
    spin_until(executor, lambda: node.count_subscribers(topic) >= 2, 30.0,
               'the recorder to subscribe', recorder)
    spin_until(executor, lambda: len(got) >= 50, 30.0, 'sensor blocks from the rig', rig)
    node.destroy_node()


def _wait_for_recorder_status(status_path: Path, recorder: NodeProcess, rig: NodeProcess,
                              blocks: int, limit_s: float = 120.0) -> dict:
    """Wait until the recorder itself reports ``blocks`` keyphasor blocks and a snapshot.

    Evidence from the recorder (its JSON status lines), not from another subscriber: under
    load the recorder may match the rig's topics seconds after a probe does.
    """
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        status = last_status(status_path, 'recording')
        if (status is not None and status['blocks'] >= blocks and status['snapshots'] > 0
                and min(status['samples'].values()) > 0):
            return status
        for process in (recorder, rig):
            assert process.alive(), process.log()
        time.sleep(0.05)
    raise AssertionError(f'the recorder reported {last_status(status_path, "recording")} '
                         f'after {limit_s:g} s:\n{recorder.log()[-2000:]}')


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_recorder_closes_a_readable_recording_on_signal(tmp_path, sig):
    domain_id = 57 if sig == signal.SIGTERM else 58  # ros_helpers map it to a claimed id
    rrd = tmp_path / 'session.rrd'
    status_path = tmp_path / 'recorder.status.jsonl'
    with ros_context(domain_id):
        rig = NodeProcess.start('bladerotor_ros.nodes.rig', domain_id,
                                params={'real_time_factor': 2.0, 'block_rate': 20.0})
        recorder = NodeProcess.start('bladerotor_ros.nodes.recorder', domain_id,
                                     params={'rrd_path': str(rrd)},
                                     env={STATUS_FILE_ENV: str(status_path)})
        with running(rig), running(recorder):
            _wait_for_recorder_status(status_path, recorder, rig, blocks=41)
            code, log = recorder.stop(sig)
            rig.stop()
    assert code == 0, log
    assert 'Traceback' not in log and 'recording closed:' in log, log
    closed = last_status(status_path, 'recording_closed')
    assert closed is not None, log
    recorded = closed['samples_logged']
    assert recorded == int(log.split('recording closed:')[1].split()[0])
    rows = temporal_rows(rrd)  # store() needs the footer: the file was closed properly
    assert rows[SENSORS] == recorded > 0
    ns, values = sensor_table(rrd)
    assert len(np.unique(ns)) == len(ns) == recorded  # one row per sample received
    # each topic's samples are in the file, every one the recorder received (x: lateral,
    # torsion_angle: torsion, speed: keyphasor columns of a rig/sensors row)
    finite = np.isfinite(values).sum(axis=0)
    for column, stream in ((0, 'lateral'), (2, 'torsion'), (4, 'keyphasor')):
        assert finite[column] == closed['samples'][stream] > 0, (stream, finite, closed)
    assert rows['/rig/truth/speed_rpm'] > 0 and rows['/rotor'] > 0
    # blade deflection from the rig's ground_truth/rotor snapshots (25 Hz by default)
    assert closed['snapshots'] > 0 and rows['/rotor/blades'] > 0
    assert np.any(np.abs(blade_tip_heights(rrd)) > 0)


def test_the_recorder_node_writes_a_long_session_in_parts(tmp_path):
    """rrd_split_s: each part is closed (footer) and the next begins; every sample once."""
    domain_id = 54
    rrd = tmp_path / 'session.rrd'
    status_path = tmp_path / 'recorder.status.jsonl'
    with ros_context(domain_id):
        rig = NodeProcess.start('bladerotor_ros.nodes.rig', domain_id,
                                params={'real_time_factor': 2.0, 'block_rate': 20.0})
        recorder = NodeProcess.start('bladerotor_ros.nodes.recorder', domain_id,
                                     params={'rrd_path': str(rrd), 'rrd_split_s': 1.0},
                                     env={STATUS_FILE_ENV: str(status_path)})
        with running(rig), running(recorder):
            # 61 blocks of 0.05 s received span two whole 1 s batches at least: each one
            # sent completes 1 s of its part, so two parts were closed
            _wait_for_recorder_status(status_path, recorder, rig, blocks=61)
            code, log = recorder.stop(signal.SIGINT)
            rig.stop()
    assert code == 0, log
    assert 'a new part every 1 s of sim time' in log, log
    closed = last_status(status_path, 'recording_closed')
    assert closed is not None, log
    parts = sorted(tmp_path.glob('session*.rrd'))
    assert len(parts) >= 3 and rrd in parts, parts
    times = [sensor_table(part)[0] for part in parts]  # store(): each part has its footer
    ns = np.concatenate(times)
    assert len(np.unique(ns)) == len(ns) == closed['samples_logged'] > 0
    # the set-up (at the first ground truth) is repeated at the start of every later part
    assert closed['truths'] > 0
    last = max(parts, key=lambda p: p.stat().st_mtime_ns)
    assert {'/session/config', SENSORS, '/rotor/disk'} <= static_paths(last), last


def test_unwritable_recording_path_keeps_the_recorder_running(tmp_path):
    domain_id = 59
    bad = tmp_path / 'missing' / 'dir' / 'x.rrd'
    with ros_context(domain_id) as ctx:
        rig = NodeProcess.start('bladerotor_ros.nodes.rig', domain_id,
                                params={'real_time_factor': 2.0, 'block_rate': 20.0})
        recorder = NodeProcess.start('bladerotor_ros.nodes.recorder', domain_id,
                                     params={'rrd_path': str(bad)})
        with running(rig), running(recorder):
            _wait_for_recording(domain_id, rig, recorder, ctx)
            assert recorder.alive() and rig.alive()
            code, log = recorder.stop(signal.SIGINT)
            rig_code, _ = rig.stop()
    assert code == 0 and rig_code == 0, log
    assert 'no recording, the session goes on without one' in log
    assert 'does not exist' in log and 'Traceback' not in log
    assert not bad.exists()


def _children_of(pid: int) -> list[int]:
    """Return the pids of the live (not zombie) child processes of ``pid`` (from /proc)."""
    out = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
        except OSError:
            continue
        fields = stat.rsplit(')', 1)[1].split()
        if int(fields[1]) == pid and fields[0] != 'Z':
            out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return False
    return stat.rsplit(')', 1)[1].split()[0] != 'Z'


def _wait(predicate, what: str, limit_s: float = 90.0) -> None:
    deadline = time.monotonic() + limit_s
    while not predicate():
        assert time.monotonic() < deadline, f'timed out after {limit_s:g} s waiting for {what}'
        time.sleep(0.05)


def test_demo_names_a_foreign_publisher_and_claims_a_free_domain(tmp_path):
    """A stray rig on the environment's domain: named with --domain-id, avoided without."""
    stray_domain = domain(60)
    with ros_context(60) as ctx:
        stray = NodeProcess.start('bladerotor_ros.nodes.rig', 60,
                                  params={'real_time_factor': 1.0, 'block_rate': 20.0})
        with running(stray):
            node = rclpy.create_node('stray_probe', context=ctx)
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(node)
            spin_until(executor, lambda: node.count_publishers('/clock') >= 1, 60.0,
                       'the stray rig on /clock', stray)
            node.destroy_node()
            refused = subprocess.run(
                [sys.executable, '-m', 'bladerotor_ros.apps.demo', 'demo', '--domain-id',
                 str(stray_domain), '--duration', '8', '--crack-at', '6', '--rrd',
                 str(tmp_path / 'refused.rrd')],
                cwd=tmp_path, env=ros_env(60), capture_output=True, text=True, timeout=120)
            assert refused.returncode == 1, refused.stdout + refused.stderr
            assert 'foreign ROS process' in refused.stderr, refused.stderr
            assert '/rig on /clock' in refused.stderr, refused.stderr
            # no --domain-id: the demo claims a free domain and the stray rig is not seen,
            # although the environment's ROS_DOMAIN_ID is the stray rig's
            done = subprocess.run(
                [sys.executable, '-m', 'bladerotor_ros.apps.demo', 'demo', '--duration', '12',
                 '--crack-at', '7', '--rrd', str(tmp_path / 'demo.rrd')],
                cwd=tmp_path, env=ros_env(60), capture_output=True, text=True, timeout=180)
            assert stray.alive()
    assert done.returncode == 0, done.stdout + done.stderr
    claimed = int(done.stdout.split('ROS_DOMAIN_ID=')[1].split()[0])
    assert claimed != stray_domain and '(claimed, free)' in done.stdout
    assert 'ALARM at t=' in done.stdout


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGKILL])
def test_demo_nodes_stop_when_the_demo_is_stopped_or_killed(tmp_path, sig):
    """The nodes stop with the demo; the recording is closed even when the demo is killed.

    After SIGKILL the recorder gets SIGTERM from the kernel (PR_SET_PDEATHSIG) and closes
    its file.  The demo sets its own SIGINT handler, so SIGINT stops it even where it was
    started with SIGINT ignored (a background job of a script).  The signal comes once the
    demo has printed the monitor's first state (LEARNING): the monitor has made a spectrum
    of the rig's data, and the recorder, subscribed before the rig started
    (``wait_for_subscribers: 2``), has the same samples, so the closed recording holds some.
    """
    rrd = tmp_path / 'demo.rrd'
    log = tmp_path / 'demo.out'
    scratch = tmp_path / 'tmp'   # the demo's temporary directory: removed unless killed
    scratch.mkdir()
    with open(log, 'w') as out_file:
        demo = subprocess.Popen(
            [sys.executable, '-m', 'bladerotor_ros.apps.demo', 'demo', '--domain-id',
             str(domain(62)), '--duration', '600', '--crack-at', '500', '--real-time-factor',
             '1', '--rrd', str(rrd)],
            cwd=tmp_path, env={**ros_env(62), 'TMPDIR': str(scratch),
                 'BLADEROTOR_DOMAIN_LOCK_DIR': str(LOCK_DIR)}, stdout=out_file,
            stderr=subprocess.STDOUT, text=True)
    try:
        # the rig is the last of the three nodes to start
        _wait(lambda: len(_children_of(demo.pid)) >= 3 or demo.poll() is not None,
              'the three nodes')
        _wait(lambda: 'LEARNING' in log.read_text() or demo.poll() is not None,
              "the monitor's first state")
        assert demo.poll() is None, log.read_text()
        nodes = _children_of(demo.pid)
        demo.send_signal(sig)
        demo.wait(timeout=90)
        _wait(lambda: not any(_alive(pid) for pid in nodes), 'the nodes to stop', 60.0)
    finally:
        if demo.poll() is None:
            demo.kill()
            demo.wait()
    out = log.read_text()
    if sig != signal.SIGKILL:
        assert demo.returncode == 128 + sig, out
        assert f'stopped by {signal.Signals(sig).name}' in out, out
        assert not list(scratch.glob('bladerotor_demo_*')), 'the temporary directory is left'
    assert temporal_rows(rrd)[SENSORS] > 0  # closed with its footer: store() reads it


def test_launcher_nodes_stop_when_the_launcher_is_killed(tmp_path):
    config = tmp_path / 'rig.yaml'
    config.write_text('rig:\n  ros__parameters:\n    real_time_factor: 1.0\n')
    launcher = subprocess.Popen(
        [sys.executable, '-m', 'bladerotor_ros.apps.launcher', str(config), '--nodes',
         'rig,monitor'], env=ros_env(63), stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL)
    try:
        _wait(lambda: len(_children_of(launcher.pid)) >= 2, 'the two nodes')
        nodes = _children_of(launcher.pid)
        launcher.kill()
        launcher.wait(30)
        _wait(lambda: not any(_alive(pid) for pid in nodes), 'the nodes to stop', 60.0)
    finally:
        if launcher.poll() is None:
            launcher.kill()
