# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The launch file and parameter files name only what is installed.

``launch`` is not installable here, so the launch file is read as Python
source: every executable and config file it names must exist in the install
space, and every parameter the config files set must be one the node declares.
"""

import ast
from pathlib import Path
import sys

from ament_index_python.packages import get_package_prefix, get_package_share_directory
import pytest
from ros_harness import CONFIG, executable, ROOT
from unicycle_tracking.nodes import reference_publisher, tracking_controller, unicycle_simulator
import yaml

LAUNCH = ROOT / 'launch' / 'tracking.launch.py'
NODE_SETTINGS = {'reference_publisher': reference_publisher.SETTINGS,
                 'unicycle_simulator': unicycle_simulator.SETTINGS,
                 'tracking_controller': tracking_controller.SETTINGS}
BUILTIN = {'use_sim_time'}


def launch_keywords(name):
    tree = ast.parse(LAUNCH.read_text())
    return [kw.value.value for node in ast.walk(tree) if isinstance(node, ast.Call)
            for kw in node.keywords if kw.arg == name and isinstance(kw.value, ast.Constant)]


def test_launch_file_executables_and_configs_are_installed():
    executables = launch_keywords('executable')
    assert set(executables) == set(NODE_SETTINGS)
    for name in executables:
        executable(name)  # raises if not installed as ros2 run would find it
    share = Path(get_package_share_directory('unicycle_tracking'))
    assert (share / 'launch' / LAUNCH.name).is_file()
    for origin in ('0_0', '3_3'):  # the names the launch file builds
        assert (share / 'config' / f'paper_origin_{origin}.yaml').is_file()
    assert (share / 'config' / 'real_robot.yaml').is_file()


def test_the_install_puts_no_python_package_but_ours_on_the_path():
    """The benchmarks and tests stay in the source tree: a top-level `benchmarks` clashes."""
    python = f'python{sys.version_info.major}.{sys.version_info.minor}'
    site = Path(get_package_prefix('unicycle_tracking')) / 'lib' / python / 'site-packages'
    packages = sorted(p.name for p in site.iterdir() if (p / '__init__.py').is_file())
    assert packages == ['unicycle_tracking']


@pytest.mark.parametrize('path', sorted(CONFIG.glob('*.yaml')), ids=lambda p: p.name)
def test_config_files_set_only_declared_parameters_with_valid_values(path):
    document = yaml.safe_load(path.read_text())
    shared = document.get('/**', {}).get('ros__parameters', {})
    for node, settings in NODE_SETTINGS.items():
        by_name = {item.name: item for item in settings}
        own = document.get(node, {}).get('ros__parameters', {})
        for name, value in own.items():
            assert name in by_name or name in BUILTIN, f'{path.name}: {node}.{name} unknown'
            if name in by_name:
                by_name[name].check(value)
        for name, value in shared.items():
            if name in by_name:
                by_name[name].check(value)
