# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""ROS test of the monitor's blade tip timing results: rig + monitor, a crack injected later.

The rig runs at 2900 rpm with its realistic BTT sensor; its scenario cracks blade 0 (depth
0.3) at 20 s of simulated time, and waits for the monitor's subscriptions before it starts
(at 12 s, once, on a loaded machine, the baseline was learned after the crack: the monitor
starts its BTT part when the latched configuration arrives, which can lag the stepping).
The monitor learns every blade's baseline from its first 100 steady revolutions (about 2.4 s
with the margins), judges the next windows and must name
blade 0 alone, on ``monitor/btt_blades`` and in its ``<node>: btt`` status; the windows
judged before the crack name nobody.  The shaft detector learns for 600 s (it cannot alarm
in this run), so the crack alarm (``monitor/crack_alarm``) and the ``<node>: crack`` status
naming blade 0 come from the BTT decision.  The test waits on those messages, never on time.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import NodeProcess, ros_context, running, spin_until
from std_msgs.msg import Bool, Float64MultiArray

from bladerotor_ros.wire.monitor_outputs import msg_to_btt_blades
from bladerotor_ros.wire.topics import alarm_qos, CRACK_ALARM_TOPIC, SENSOR_STREAMS

MONITOR = 'bladerotor_ros.nodes.monitor'
RIG = 'bladerotor_ros.nodes.rig'
CRACK_AT_S = 20.0


def test_the_monitor_names_the_blade_cracked_after_its_btt_baseline():
    domain = 83
    with ros_context(domain) as ctx:
        # the probe first: its subscriptions are known before the monitor publishes its
        # first (learning) result, which would otherwise race the discovery
        node = rclpy.create_node('btt_probe', context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        blades, statuses, crack_statuses, alarms = [], [], [], []

        def on_diagnostics(msg):
            statuses.extend(s for s in msg.status if s.name.endswith(': btt'))
            crack_statuses.extend(s for s in msg.status if s.name.endswith(': crack'))

        blades_sub = node.create_subscription(Float64MultiArray, 'monitor/btt_blades',
                                              lambda m: blades.append(msg_to_btt_blades(m)),
                                              50)
        node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 50)
        node.create_subscription(Bool, CRACK_ALARM_TOPIC, lambda m: alarms.append(m.data),
                                 alarm_qos())
        # the rig steps once the monitor and this probe subscribe to its sensor topics; the
        # probe does so only when it has matched the monitor's btt_blades publisher, so that
        # the monitor's first result (learning) cannot go out before the probe listens
        rig = NodeProcess.start(RIG, domain, params={
            'vane_count': 7, 'blade_count': 5, 'real_time_factor': 2.0,
            'wait_for_subscribers': 2, 'wait_for_subscribers_timeout': 120.0,
            'scenario': f'{CRACK_AT_S}: crack_depth_ratio=0; {CRACK_AT_S + 0.1}: '
                        'crack_depth_ratio=0.3'})
        monitor = NodeProcess.start(MONITOR, domain, params={
            'vane_count': 7, 'blade_count': 5, 'baseline_duration': 600.0,
            'diagnostics_period': 0.2, 'btt_baseline_revolutions': 100})
        with running(rig), running(monitor):
            spin_until(executor, lambda: blades_sub.get_publisher_count() >= 1, 120.0,
                       "the monitor's monitor/btt_blades publisher matched", monitor)
            sensor_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
            for stream in SENSOR_STREAMS:   # counted by wait_for_subscribers, not read
                node.create_subscription(Float64MultiArray, stream.topic, lambda m: None,
                                         sensor_qos)

            def named():
                # a window wholly after the crack (a window is 100 revolutions, ~2.1 s)
                return any(b['phase'] == 'judging' and b['time_s'] > CRACK_AT_S + 2.5
                           for b in blades)

            try:
                try:
                    spin_until(executor, named, 120.0, 'a window after the crack judged',
                               monitor)
                except AssertionError as exc:
                    last = statuses[-1] if statuses else None
                    raise AssertionError(
                        f'{exc}\n{len(blades)} btt_blades messages, phases '
                        f'{[(b["phase"], round(b["time_s"], 2)) for b in blades]}; last btt '
                        f'status {last.message if last else None!r} '
                        f'{[(kv.key, kv.value) for kv in last.values] if last else None}'
                    ) from None
                spin_until(executor, lambda: any(
                    s.level == DiagnosticStatus.ERROR for s in statuses), 30.0,
                    'the btt status at ERROR', monitor)
                spin_until(executor, lambda: True in alarms and any(
                    s.level == DiagnosticStatus.ERROR for s in crack_statuses), 30.0,
                    'the crack alarm on and the crack status at ERROR', monitor)
            finally:
                executor.shutdown()
                node.destroy_node()
    assert blades[0]['phase'] == 'learning' and not blades[0]['cracked'].any()
    assert blades[0]['revolutions'] == 100
    assert abs(blades[0]['speed_rad_s'] * 30 / 3.141592653589793 - 2900) < 2
    before = [b for b in blades if b['phase'] == 'judging' and b['time_s'] < CRACK_AT_S]
    assert before, [(b['phase'], b['time_s']) for b in blades]
    assert not any(b['cracked'].any() for b in before), before
    first = next(b for b in blades if b['phase'] == 'judging' and b['cracked'].any())
    assert list(first['cracked']) == [True, False, False, False, False], first
    after = next(b for b in blades if b['phase'] == 'judging'
                 and b['time_s'] > CRACK_AT_S + 2.5)
    assert list(after['cracked']) == [True, False, False, False, False], after
    # softened, it deflects more (+3.7 um measured here at 2900 rpm; doc/btt.md's table has
    # +8.67 um at 3150 rpm), the other blades' changes are far smaller
    change = after['static_change']
    assert change[0] > 1e-6 and change[0] > 3 * max(abs(change[1:])), after
    error = next(s for s in statuses if s.level == DiagnosticStatus.ERROR)
    values = {kv.key: kv.value for kv in error.values}
    assert values['btt_cracked_blades'] == '0' and values['btt_phase'] == 'judging'
    assert values['blade.0.cracked'] == 'true' and values['blade.1.cracked'] == 'false'
    assert 'blade 0' in error.message and 'static deflection' in error.message, error.message
    # before any stream or while learning the status is never an error
    assert statuses[0].level == DiagnosticStatus.OK
    # the BTT decision sets the monitor's crack alarm and its crack status names the blade
    assert alarms[0] is False, alarms
    crack = next(s for s in crack_statuses if s.level == DiagnosticStatus.ERROR)
    assert crack.message.startswith('blade tip timing: '), crack.message
    assert 'blade 0' in crack.message and 'static deflection' in crack.message, crack.message
    assert {kv.key: kv.value for kv in crack.values}['crack_detected'] == 'true'
    assert crack_statuses[0].level != DiagnosticStatus.ERROR, crack_statuses[0].message


def test_the_btt_status_is_never_ok_while_the_probes_are_silent():
    """Every BTT pulse missed (``btt_missed_pulse_fraction`` 1): OPR pulses, no arrival.

    The ``<node>: btt`` status turns WARN naming the cause, and once a block was analysed it
    is never OK again (evidence: the statuses received, not time).
    """
    domain = 84
    with ros_context(domain) as ctx:
        node = rclpy.create_node('btt_silent_probe', context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        statuses = []
        node.create_subscription(
            DiagnosticArray, '/diagnostics',
            lambda msg: statuses.extend(s for s in msg.status if s.name.endswith(': btt')), 50)
        rig = NodeProcess.start(RIG, domain, params={
            'vane_count': 7, 'blade_count': 5, 'real_time_factor': 2.0,
            'btt_missed_pulse_fraction': 1.0, 'wait_for_subscribers': 1,
            'wait_for_subscribers_timeout': 120.0})
        monitor = NodeProcess.start(MONITOR, domain, params={
            'vane_count': 7, 'blade_count': 5, 'diagnostics_period': 0.2})
        with running(rig), running(monitor):
            try:
                spin_until(executor, lambda: any(
                    s.level == DiagnosticStatus.WARN for s in statuses), 120.0,
                    'the btt status at WARN', monitor)
                first = next(i for i, s in enumerate(statuses)
                             if s.level == DiagnosticStatus.WARN)
                count = len(statuses)
                spin_until(executor, lambda: len(statuses) >= count + 5, 30.0,
                           'five more btt statuses', monitor)
            finally:
                executor.shutdown()
                node.destroy_node()
    warn = statuses[first]
    assert 'not working' in warn.message and 'no blade arrival' in warn.message, warn.message
    assert all(s.level != DiagnosticStatus.OK for s in statuses[first:]), [
        (s.level, s.message) for s in statuses[first:]]
