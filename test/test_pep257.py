# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""ament_pep257 over all of the package's Python code, as ROS packages run it."""

from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parents[1]
CODE = [ROOT / 'unicycle_tracking', ROOT / 'test', ROOT / 'setup.py', ROOT / 'launch',
        ROOT / 'benchmarks']


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(p) for p in CODE if p.exists()])
    assert rc == 0, 'Found code style errors / warnings'
