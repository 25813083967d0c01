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
