# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The core and the bag library import without ROS: rclpy made unimportable."""

from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def test_core_and_bag_never_import_rclpy():
    modules = sorted(
        '.'.join(p.relative_to(ROOT).with_suffix('').parts)
        for folder in ('unicycle_tracking/core', 'unicycle_tracking/bag')
        for p in (ROOT / folder).rglob('*.py') if p.name != '__init__.py')
    program = ('import sys\n'
               "for name in ('rclpy', 'rosidl_runtime_py', 'ament_index_python'):\n"
               '    sys.modules[name] = None  # any import of them raises ImportError\n'
               f'for module in {modules!r}:\n'
               '    __import__(module)\n')
    done = subprocess.run([sys.executable, '-c', program], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert len(modules) > 15
