# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Physics and analysis import neither rclpy nor rerun (they run offline, in notebooks)."""

import os
import subprocess
import sys

PURE = ['config', 'elements', 'rotor', 'excitation', 'faults', 'laws', 'modal', 'simulation',
        'spectral', 'detection']


def test_physics_and_analysis_do_not_import_ros_or_rerun():
    code = ('import sys\n'
            + ''.join(f'import bladerotor_ros.{m}\n' for m in PURE)
            + "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rerun'))\n"
            + 'print(bad)\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          env=os.environ.copy(), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == '[]'


def test_nodes_do_not_overwrite_rclpy_node_attributes():
    """A node adapter's ``self._x = ...`` must not replace one of ``rclpy.node.Node``'s own.

    ``MonitorNode`` once set ``self._subscriptions``: that is rclpy's list of the node's
    subscriptions, so the executor lost the time source's /clock subscription and a monitor
    with use_sim_time never saw the simulated time advance.
    """
    import inspect
    import re
    from pathlib import Path

    import rclpy.node

    assignment = re.compile(r'self\.(_\w+)\s*(?::[^=\n]+)?=(?!=)')
    rclpy_attributes = set(assignment.findall(inspect.getsource(rclpy.node)))
    assert '_subscriptions' in rclpy_attributes  # the check sees rclpy's attributes
    nodes = Path(__file__).resolve().parents[1] / 'bladerotor_ros' / 'nodes'
    clashes = {path.name: sorted(set(assignment.findall(path.read_text())) & rclpy_attributes)
               for path in sorted(nodes.glob('*.py'))}
    assert not any(clashes.values()), clashes
