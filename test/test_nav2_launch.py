# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
launch/nav2_navigation.launch.py: Nav2's navigation bringup with path_follower, without Nav2.

The node list is :func:`navigation_nodes` of the launch file, called with a
stand-in for ``installed`` (which packages the ament index has): each node it
returns is expanded to its command line as ``Node.execute`` first does, and
its name, remappings and parameters read from it. Here, where Nav2 is not
installed, a real ``ros2 launch`` refuses with one line naming what is
missing; one test has rcl read the namespaced parameter file.
"""

from pathlib import Path
import subprocess

from launch import LaunchContext
from launch.actions import DeclareLaunchArgument, LogInfo
from launch.launch_description_sources.python_launch_file_utilities import (
    load_python_launch_file_as_module)
from launch.utilities import perform_substitutions
from launch_ros.actions import Node
import pytest
import rclpy
from rclpy.node import Node as RclpyNode
from ros_harness import ROOT
from unicycle_tracking.nodes import path_follower
from unicycle_tracking.ros.launch_arguments import LaunchArgumentError
import yaml

LAUNCH = ROOT / 'launch' / 'nav2_navigation.launch.py'
DOC = ROOT / 'docs' / 'nav2.md'
bringup = load_python_launch_file_as_module(str(LAUNCH))
NAV2_ORDER = ['path_follower', 'smoother_server', 'planner_server', 'route_server',
              'behavior_server', 'velocity_smoother', 'collision_monitor', 'bt_navigator',
              'waypoint_follower', 'docking_server']
TF = [('/tf', 'tf'), ('/tf_static', 'tf_static')]
COSTMAP = '/local_costmap/local_costmap'
PARAMS = """\
path_follower:
  ros__parameters:
    controller: ramsete
    max_linear_speed: 0.4
local_costmap:
  local_costmap:
    ros__parameters:
      global_frame: odom
      rolling_window: true
"""


class LaunchYaml(yaml.SafeLoader):
    """YAML as launch writes a dictionary: a list is a tuple, dumped as !!python/tuple."""


LaunchYaml.add_constructor('tag:yaml.org,2002:python/tuple',  # rcl reads it as a list
                           lambda loader, node: loader.construct_sequence(node))


@pytest.fixture
def params_file(tmp_path):
    path = tmp_path / 'nav2_params.yaml'
    path.write_text(PARAMS)
    return str(path)


def everything(package):
    return True


def all_but(*absent):
    return lambda package: package not in absent


def context_of(**arguments):
    """Return a LaunchContext holding ``arguments`` and the declared defaults."""
    context = LaunchContext()
    context.launch_configurations.update(arguments)
    for entity in bringup.generate_launch_description().entities:
        if isinstance(entity, DeclareLaunchArgument):
            entity.visit(context)
    return context


class Started:
    """A node as its command line starts it."""

    def __init__(self, node, context):
        node._perform_substitutions(context)
        context.extend_locals({'ros_specific_arguments': {'name': '', 'ns': ''}})
        # cmd[0] is the executable, looked up in the package's install: not here without Nav2
        command = [perform_substitutions(context, part) for part in node.cmd[1:]]
        self.package, self.executable = node.node_package, node.node_executable
        self.name = node.node_name  # fully qualified
        self.namespace = node.expanded_node_namespace
        self.remappings = node.expanded_remapping_rules
        files = [command[i + 1] for i, word in enumerate(command) if word == '--params-file']
        self.files, self.own = [], {}  # the files given, the parameters launch wrote
        for file in files:
            if Path(file).name.startswith('launch_params_'):
                document = yaml.load(Path(file).read_text(), LaunchYaml)
                self.own.update(document[self.name]['ros__parameters'])
                Path(file).unlink()
            else:
                self.files.append(file)


def started(context, installed):
    """Return ({node name: Started}, [LogInfo lines]) of navigation_nodes."""
    actions = bringup.navigation_nodes(context, installed)
    nodes = [Started(a, context) for a in actions if isinstance(a, Node)]
    lines = [perform_substitutions(context, a.msg) for a in actions if isinstance(a, LogInfo)]
    assert len(nodes) + len(lines) == len(actions)
    return {node.name: node for node in nodes}, lines


def test_path_follower_takes_controller_servers_place_with_cmd_vel_nav(params_file):
    nodes, lines = started(context_of(params_file=params_file), everything)
    assert lines == []
    executables = {node.executable for node in nodes.values()}
    assert 'controller_server' not in executables
    assert {node.package for node in nodes.values()} == {
        'unicycle_tracking', 'nav2_smoother', 'nav2_planner', 'nav2_route', 'nav2_behaviors',
        'nav2_velocity_smoother', 'nav2_collision_monitor', 'nav2_bt_navigator',
        'nav2_waypoint_follower', 'opennav_docking', 'nav2_lifecycle_manager',
        'nav2_costmap_2d'}
    follower = nodes['/path_follower']
    assert (follower.package, follower.executable) == ('unicycle_tracking', 'path_follower')
    for name in ('path_follower', 'behavior_server', 'velocity_smoother'):  # as Nav2
        assert nodes[f'/{name}'].remappings == TF + [('cmd_vel', 'cmd_vel_nav')], name
    for name in ('planner_server', 'bt_navigator', 'collision_monitor', 'docking_server'):
        assert nodes[f'/{name}'].remappings == TF, name
    assert nodes['/docking_server'].executable == 'opennav_docking'


@pytest.mark.parametrize('autostart, expected', [('true', True), ('0', False)])
def test_the_lifecycle_managers_list_path_follower_and_the_costmap(
        autostart, expected, params_file):
    nodes, _ = started(context_of(params_file=params_file, autostart=autostart,
                                  use_sim_time='True'), everything)
    navigation = nodes['/lifecycle_manager_navigation'].own
    assert navigation['node_names'] == NAV2_ORDER
    assert navigation['autostart'] is expected
    assert 'bond_timeout' not in navigation  # Nav2's default: a bond with every server
    costmap = nodes['/lifecycle_manager_costmap'].own
    assert costmap['node_names'] == ['local_costmap/local_costmap']
    assert costmap['bond_timeout'] == 0.0 and costmap['autostart'] is expected
    for manager in ('/lifecycle_manager_navigation', '/lifecycle_manager_costmap'):
        for name in nodes[manager].own['node_names']:
            assert f'/{name}' in nodes  # each name is a node started, in the same namespace
    # under the managers, path_follower never starts itself
    assert nodes['/path_follower'].own == {'use_sim_time': True, 'autostart': False}
    for node in nodes.values():
        assert node.own['use_sim_time'] is True
        if not node.name.startswith('/lifecycle_manager'):
            assert node.files == [params_file]  # the whole file to each, as Nav2


def test_the_standalone_costmap_is_controller_servers_local_costmap(params_file):
    nodes, _ = started(context_of(params_file=params_file), everything)
    costmap = nodes[COSTMAP]
    assert (costmap.package, costmap.executable) == ('nav2_costmap_2d', 'nav2_costmap_2d')
    assert costmap.namespace == '/local_costmap'  # topics local_costmap/costmap, ...
    renamed = dict(costmap.remappings)
    assert renamed['clear_entirely_costmap'] == 'clear_entirely_local_costmap'  # the BT's
    assert renamed['/tf'] == 'tf' and len(renamed) == 7


def test_without_nav2_costmap_2d_there_is_no_costmap_and_one_line_says_so(params_file):
    nodes, lines = started(context_of(params_file=params_file), all_but('nav2_costmap_2d'))
    assert COSTMAP not in nodes and '/lifecycle_manager_costmap' not in nodes
    assert not any(node.package == 'nav2_costmap_2d' for node in nodes.values())
    assert nodes['/lifecycle_manager_navigation'].own['node_names'] == NAV2_ORDER
    assert len(lines) == 1
    assert 'nav2_costmap_2d is not installed' in lines[0]
    assert 'path_follower runs without' in lines[0]


def test_without_nav2_route_there_is_no_route_server(params_file):
    nodes, lines = started(context_of(params_file=params_file), all_but('nav2_route'))
    assert '/route_server' not in nodes
    names = nodes['/lifecycle_manager_navigation'].own['node_names']
    assert names == [name for name in NAV2_ORDER if name != 'route_server']
    assert lines == ['nav2_route is not installed: no route_server']


def test_missing_nav2_packages_are_refused_by_name(params_file):
    context = context_of(params_file=params_file)
    with pytest.raises(bringup.Nav2NotInstalled) as refused:
        bringup.navigation_nodes(context, all_but('nav2_planner', 'opennav_docking', 'x'))
    assert 'missing: nav2_planner, opennav_docking (' in str(refused.value)
    with pytest.raises(bringup.Nav2NotInstalled):
        bringup.navigation_nodes(context, all_but('nav2_lifecycle_manager'))


@pytest.mark.parametrize('arguments, named', [
    ({'use_respawn': 'yes'}, "'use_respawn': got 'yes'"),
    ({'use_sim_time': 'on'}, "'use_sim_time': got 'on'"),
    ({'params_file': ''}, "'params_file': got ''"),
    ({'params_file': '/nonexistent/nav2_params.yaml'}, "'params_file': got '/nonexistent"),
], ids=['use_respawn', 'use_sim_time', 'empty_params_file', 'params_file'])
def test_a_bad_argument_is_refused_before_the_packages_are_looked_at(
        arguments, named, params_file):
    context = context_of(**{'params_file': params_file, **arguments})
    with pytest.raises(LaunchArgumentError, match=named):
        bringup.navigation_nodes(context, all_but('nav2_planner'))


@pytest.mark.parametrize('spelling, expected', [('True', True), ('1', True), ('FALSE', False)])
def test_use_respawn_is_read_as_launch_reads_a_boolean(spelling, expected, params_file):
    actions = bringup.navigation_nodes(
        context_of(params_file=params_file, use_respawn=spelling), everything)
    servers = [a for a in actions if isinstance(a, Node)
               and a.node_package != 'nav2_lifecycle_manager']
    assert len(servers) == 11
    for node in servers:  # ExecuteLocal keeps the bool it was given (no public getter)
        assert node._ExecuteLocal__respawn is expected
        assert node._ExecuteLocal__respawn_delay == 2.0  # Nav2's


def test_a_namespace_puts_every_node_and_the_file_under_it(params_file):
    nodes, _ = started(context_of(params_file=params_file, namespace='robot1'), everything)
    assert set(nodes) == {f'/robot1/{name}' for name in NAV2_ORDER} | {
        '/robot1/lifecycle_manager_navigation', '/robot1/lifecycle_manager_costmap',
        '/robot1/local_costmap/local_costmap'}
    [rewritten] = nodes['/robot1/path_follower'].files
    assert yaml.safe_load(Path(rewritten).read_text()) == {'/robot1': yaml.safe_load(PARAMS)}
    for node in nodes.values():
        assert node.files in ([], [rewritten])
    try:
        read = parameters_rcl_gives(rewritten, [('path_follower', '/robot1'),
                                                ('local_costmap', '/robot1/local_costmap')])
    finally:
        Path(rewritten).unlink()
    assert read[0] == {'controller': 'ramsete', 'max_linear_speed': 0.4}
    assert read[1] == {'global_frame': 'odom', 'rolling_window': True}


def parameters_rcl_gives(path, names):
    """Return the parameters rcl gives nodes ``names`` [(name, namespace)] from ``path``."""
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', path], context=context)
    try:
        read = []
        for name, namespace in names:
            node = RclpyNode(name, namespace=namespace, context=context,
                             start_parameter_services=False, enable_rosout=False,
                             automatically_declare_parameters_from_overrides=True)
            read.append({key: p.value for key, p in node.get_parameters_by_prefix('').items()
                         if key not in ('use_sim_time', 'start_type_description_service')})
            node.destroy_node()
        return read
    finally:
        rclpy.shutdown(context=context)


def test_the_documented_parameter_file_is_what_path_follower_declares():
    section = DOC.read_text().split('\n## A Nav2 bringup with path_follower\n')[1]
    fragment = yaml.safe_load(section.split('```yaml\n')[1].split('```')[0])
    settings = {setting.name: setting for setting in path_follower.SETTINGS}
    for name, value in fragment['path_follower']['ros__parameters'].items():
        assert name in settings, name
        settings[name].check(value)  # raises if refused
    costmap = fragment['local_costmap']['local_costmap']['ros__parameters']
    assert costmap['robot_radius'] == fragment['path_follower']['ros__parameters']['robot_radius']


def ros2_launch(*arguments):
    done = subprocess.run(['ros2', 'launch', 'unicycle_tracking', LAUNCH.name, *arguments],
                          capture_output=True, text=True, timeout=60)
    out = done.stdout + done.stderr
    return done.returncode, out, [line for line in out.splitlines() if 'ERROR' in line]


def test_ros2_launch_here_without_nav2_is_one_line_naming_what_is_missing(params_file):
    missing = [p for p in bringup.REQUIRED if not bringup.package_installed(p)]
    if not missing:
        pytest.skip('Nav2 is installed here: the launch would start it')
    code, out, errors = ros2_launch(f'params_file:={params_file}')
    assert code == 1, out
    assert len(errors) == 1 and 'Nav2 is not installed, missing: ' in errors[0], out
    assert all(package in errors[0] for package in missing), out
    assert 'process started' not in out, out


def test_ros2_launch_without_a_params_file_is_one_line():
    code, out, errors = ros2_launch()
    assert code == 1, out
    assert len(errors) == 1 and "missing required argument 'params_file'" in errors[0], out
