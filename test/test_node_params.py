# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The nodes' shared start-up (nodes/params.py): executor choice, --help, executor errors."""

import signal

import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import (
    assert_clean_exit,
    domain,
    NodeProcess,
    RIG_MODULE,
    rig_session,
    set_parameters,
    spin_until,
    START_TIMEOUT,
    wait_for_subscriptions_matched,
)
from std_msgs.msg import Float64MultiArray

from bladerotor_ros.wire.blocks import msg_to_block


def test_executor_choice_single_fallback_runs_and_a_bad_choice_exits_2():
    """run_node spins the EventsExecutor by default; BLADEROTOR_EXECUTOR=single still works."""
    from bladerotor_ros.nodes.params import EXECUTOR_ENV, make_executor
    with pytest.raises(ValueError, match=EXECUTOR_ENV):
        make_executor('multi')
    bad = NodeProcess.start(RIG_MODULE, 20, env={EXECUTOR_ENV: 'multi'})
    code, log = bad.wait(START_TIMEOUT)
    assert code == 2 and f"{EXECUTOR_ENV}='multi' is not one of events, single" in log, log
    blocks: list = []
    with rig_session(20, env={EXECUTOR_ENV: 'single'},
                     params={'real_time_factor': 5.0}) as (rig, node, executor):
        sub = node.create_subscription(Float64MultiArray, '/sensors/lateral',
                                       lambda m: blocks.append(msg_to_block(m)),
                                       QoSProfile(depth=50,
                                                  reliability=ReliabilityPolicy.BEST_EFFORT))
        wait_for_subscriptions_matched(executor, [sub], START_TIMEOUT, rig)
        spin_until(executor, lambda: len(blocks) >= 5, 20.0, 'blocks', rig)
        (result,) = set_parameters(executor, node, '/rig', {'diagnostics_period': 0.5},
                                   process=rig)
        assert result.successful, result.reason
        code, log = rig.stop(signal.SIGTERM)
    assert_clean_exit(code, log)


def test_an_error_of_the_executor_itself_is_logged_and_the_node_spins_on(monkeypatch, capfd):
    """One failed event (the EventsExecutor raised RuntimeError once, under load) is survived."""
    import rclpy

    from bladerotor_ros.nodes import params
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain(67)))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

    class FlakyExecutor:
        calls = 0

        def add_node(self, node):
            pass

        def spin_once(self, timeout_sec=None):
            FlakyExecutor.calls += 1
            if FlakyExecutor.calls == 1:
                raise RuntimeError("Unable to convert call argument '0' to Python object")
            if FlakyExecutor.calls == 3:
                rclpy.shutdown()                        # as a signal would

        def shutdown(self):
            pass

    monkeypatch.setattr(params, 'make_executor', lambda choice=None: (FlakyExecutor(), 'x'))
    status = params.run_node(lambda: rclpy.create_node('executor_error_probe'), args=[])
    assert status == 0 and FlakyExecutor.calls == 3
    log = capfd.readouterr().err
    assert "executor error, event dropped (RuntimeError: Unable to convert call argument" in log


@pytest.mark.parametrize('module, names', [
    ('bladerotor_ros.nodes.rig', ['real_time_factor', 'crack_depth_ratio', '0 <= '
                                  'crack_depth_ratio <= 0.9']),
    ('bladerotor_ros.nodes.monitor', ['baseline_duration', 'diagnostics_period']),
    ('bladerotor_ros.nodes.recorder', ['rrd_path', '1 <= web_port <= 65535']),
])
def test_help_prints_the_parameter_table_and_exits_without_ros(tmp_path, module, names):
    """--help answers and exits 0 at once: no node, no ROS log, no session.rrd."""
    import subprocess
    import sys

    from ros_helpers import ros_env
    done = subprocess.run([sys.executable, '-m', module, '--help'], cwd=tmp_path,
                          env=ros_env(21), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith('usage: '), done.stdout
    for name in names:
        assert name in done.stdout, done.stdout
    assert '[INFO]' not in done.stdout + done.stderr, done.stderr
    assert list(tmp_path.iterdir()) == []                   # recorder: no session.rrd


def test_in_a_node_process_only_the_stop_handlers_act_on_a_signal():
    """A node process starts rclpy without its signal handlers; a real SIGINT stops it, 0.

    Else rclpy's thread shuts the context down while the EventsExecutor may still register
    the node's entities (that race aborted a monitor, status -6, in about 1 of 15 double
    Ctrl-Cs).
    """
    import subprocess
    import sys

    from ros_helpers import ros_env
    code = ('import os, signal, sys; sys.argv = ["rig_node"]; import bladerotor_ros.nodes\n'
            'import rclpy, rclpy.signals\n'
            'from bladerotor_ros.nodes import params\n'
            'seen = []\n'
            'def factory():\n'
            '    seen.append(rclpy.signals.get_current_signal_handlers_options().name)\n'
            '    os.kill(os.getpid(), signal.SIGINT)\n'
            '    return rclpy.create_node("signal_probe")\n'
            'status = params.run_node(factory, args=[])\n'
            'print(seen, status, rclpy.ok(), flush=True)\n')
    done = subprocess.run([sys.executable, '-c', code], env=ros_env(22), capture_output=True,
                          text=True, timeout=START_TIMEOUT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["['NO']", '0', 'False'], done.stdout + done.stderr
