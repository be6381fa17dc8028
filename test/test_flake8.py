# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""ament_flake8 over all of the package's Python code, as ROS packages run it."""

from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

ROOT = Path(__file__).resolve().parents[1]
CODE = [ROOT / 'unicycle_tracking', ROOT / 'test', ROOT / 'setup.py', ROOT / 'launch',
        ROOT / 'benchmarks']


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    rc, errors = main_with_errors(argv=[str(p) for p in CODE if p.exists()])
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
