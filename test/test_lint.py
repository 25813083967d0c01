# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""Lint (pycodestyle + pyflakes via ruff, 99 columns; ruff.toml)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.linter
def test_ruff():
    proc = subprocess.run([sys.executable, '-m', 'ruff', 'check', '--output-format', 'concise',
                           'bladerotor_ros', 'test', 'benchmarks', 'launch', 'setup.py'],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
