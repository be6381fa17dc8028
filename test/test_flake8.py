# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
ament_flake8 over all of the package's Python code, as ROS packages run it.

It runs in a process of its own: flake8 forks a pool of workers, and a fork
of the test process -- whose earlier DDS tests leave rclpy's and Fast DDS's
threads running -- once left a worker spinning in the tokenizer for 20
minutes (a fork copies no thread, and whatever they held stays held).
"""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
CODE = [ROOT / 'unicycle_tracking', ROOT / 'test', ROOT / 'setup.py', ROOT / 'launch',
        ROOT / 'benchmarks']
RUN = ('import sys; from ament_flake8.main import main_with_errors; '
       'rc, errors = main_with_errors(argv=sys.argv[1:]); '
       "print(f'{len(errors)} code style errors / warnings'); sys.exit(rc)")


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    result = subprocess.run([sys.executable, '-c', RUN, *(str(p) for p in CODE if p.exists())],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-20000:] + result.stderr[-2000:]
