# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The launch files and parameter files: what they name is installed, what they start is asked for.

Every executable and config file the tracking launch file names must exist in
the install space, and every parameter the config files set must be one the
node declares. The launch files' arguments are checked without DDS: each
file's launch description is visited in a ``LaunchContext`` with the
arguments given, as ``ros2 launch`` visits it, and each node it would start
is expanded to its command line (:func:`launched`); a refused argument is
checked on a real ``ros2 launch``, which starts nothing.
"""

import ast
import os
from pathlib import Path
import subprocess
import sys

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from launch import LaunchContext
from launch.launch_description_sources import get_launch_description_from_python_launch_file
from launch.utilities import perform_substitutions
from launch_ros.actions import Node
import pytest
from ros_harness import CONFIG, executable, ROOT
from unicycle_tracking.nodes import reference_publisher, tracking_controller, unicycle_simulator
import yaml

LAUNCH = ROOT / 'launch' / 'tracking.launch.py'
FOLLOWER_LAUNCH = ROOT / 'launch' / 'path_follower.launch.py'
SHARE_CONFIG = Path(get_package_share_directory('unicycle_tracking')) / 'config'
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


def launched(path, **arguments):
    """
    Return {executable: (parameter files, parameters)} of what launching ``path`` starts.

    The description's entities are visited in a LaunchContext holding the
    arguments (DeclareLaunchArgument fills in the defaults, the OpaqueFunction
    returns the nodes, an action whose condition is false is skipped); each
    node is expanded as Node.execute first does (``_perform_substitutions``)
    and its command line read: the ``--params-file`` arguments in order, and
    the parameters they give the node as rcl merges them: a later file over
    an earlier one, and the node's own sections over ``/**`` whatever the
    order. The files launch writes for dictionaries are removed once read.
    """
    context = LaunchContext()
    context.launch_configurations.update(arguments)
    pending = list(get_launch_description_from_python_launch_file(str(path)).entities)
    nodes = []
    while pending:
        entity = pending.pop(0)
        if entity.condition is not None and not entity.condition.evaluate(context):
            continue
        if isinstance(entity, Node):
            nodes.append(entity)  # visiting it would start the process
        else:
            pending[0:0] = entity.visit(context) or []
    started = {}
    for node in nodes:
        node._perform_substitutions(context)
        context.extend_locals({'ros_specific_arguments': {'name': '', 'ns': ''}})
        command = [perform_substitutions(context, part) for part in node.cmd]
        files = [command[i + 1] for i, word in enumerate(command) if word == '--params-file']
        shared, own = {}, {}
        name = node.node_executable  # each node is named as its executable
        for file in files:
            document = yaml.safe_load(Path(file).read_text())
            shared.update(document.get('/**', {}).get('ros__parameters', {}))
            for section in (name, f'/{name}'):  # launch writes '/name' for a dictionary
                own.update(document.get(section, {}).get('ros__parameters', {}))
            if Path(file).name.startswith('launch_params_'):
                os.remove(file)
        started[name] = files, {**shared, **own}
    return started


TRUE, FALSE = ('true', 'True', 'TRUE', '1'), ('false', 'False', '0')


@pytest.mark.parametrize('spelling', TRUE)
def test_real_robot_loads_its_file_on_wall_time_and_starts_no_simulator(spelling):
    started = launched(LAUNCH, real_robot=spelling)
    assert set(started) == {'reference_publisher', 'tracking_controller'}
    for files, parameters in started.values():
        assert files[0] == str(SHARE_CONFIG / 'real_robot.yaml')
        assert parameters['use_sim_time'] is False and parameters['autostart'] is True
    assert started['tracking_controller'][1]['max_linear_speed'] == 0.6  # the file's limit


@pytest.mark.parametrize('spelling', FALSE)
def test_without_real_robot_the_paper_file_of_the_origin_runs_in_simulated_time(spelling):
    started = launched(LAUNCH, real_robot=spelling, origin='3_3')
    assert set(started) == {'reference_publisher', 'unicycle_simulator', 'tracking_controller'}
    for name, (files, parameters) in started.items():
        assert files[0] == str(SHARE_CONFIG / 'paper_origin_3_3.yaml')
        assert parameters['use_sim_time'] is (name != 'unicycle_simulator')  # it is the clock


@pytest.mark.parametrize('use_sim_time, autostart, expected', [
    ('True', '1', (True, True)), ('1', 'False', (True, False)),
    ('TRUE', '0', (True, False)), ('0', 'true', (False, True)), ('False', 'FALSE', (False, False)),
])
def test_the_tracking_launch_reads_every_boolean_as_launch_does(
        use_sim_time, autostart, expected):
    started = launched(LAUNCH, real_robot='1', use_sim_time=use_sim_time, autostart=autostart)
    for _, parameters in started.values():
        assert (parameters['use_sim_time'], parameters['autostart']) == expected


@pytest.mark.parametrize('use_sim_time, autostart, expected', [
    ('True', '0', (True, False)), ('1', 'TRUE', (True, True)), ('false', 'False', (False, False)),
])
def test_the_follower_launch_reads_every_boolean_as_launch_does(
        use_sim_time, autostart, expected, tmp_path):
    params = tmp_path / 'nav2_params.yaml'
    params.write_text('path_follower:\n  ros__parameters:\n    controller: kanayama\n')
    for given in ('', str(params)):
        started = launched(FOLLOWER_LAUNCH, params_file=given, use_sim_time=use_sim_time,
                           autostart=autostart)
        files, parameters = started['path_follower']
        assert (parameters['use_sim_time'], parameters['autostart']) == expected
        assert files[:-1] == ([given] if given else [])  # then the booleans' own file
        assert parameters.get('controller') == ('kanayama' if given else None)


def test_a_given_params_file_replaces_the_default_on_wall_time():
    given = str(CONFIG / 'real_robot.yaml')
    for _, (files, parameters) in launched(LAUNCH, params_file=given).items():
        assert files[0] == given and parameters['use_sim_time'] is False


@pytest.mark.parametrize('path, arguments, named', [
    (LAUNCH, ['real_robot:=yes'], "'real_robot': got 'yes'"),
    (LAUNCH, ['use_sim_time:=on'], "'use_sim_time': got 'on'"),
    (LAUNCH, ['autostart:=t'], "'autostart': got 't'"),
    (LAUNCH, ['origin:=1_1'], "'origin': got '1_1', allowed: 0_0, 3_3"),
    (LAUNCH, ['params_file:=/nonexistent/params.yaml'], "'params_file': got '/nonexistent/"),
    (FOLLOWER_LAUNCH, ['autostart:=2'], "'autostart': got '2'"),
    (FOLLOWER_LAUNCH, ['params_file:=no_such_nav2_params.yaml'], "'params_file'"),
], ids=['real_robot', 'use_sim_time', 'autostart', 'origin', 'params_file', 'follower_autostart',
        'follower_params_file'])
def test_ros2_launch_refuses_an_invalid_argument_with_one_line_and_starts_nothing(
        path, arguments, named):
    done = subprocess.run(['ros2', 'launch', 'unicycle_tracking', path.name, *arguments],
                          capture_output=True, text=True, timeout=60)
    out = done.stdout + done.stderr
    assert done.returncode != 0, out
    errors = [line for line in out.splitlines() if 'ERROR' in line]
    assert len(errors) == 1 and f'launch argument {named}' in errors[0], out
    assert 'process started' not in out, out
