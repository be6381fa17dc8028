# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Nav2's navigation bringup (Jazzy) with path_follower in controller_server's place.

    ros2 launch unicycle_tracking nav2_navigation.launch.py params_file:=nav2_params.yaml

It starts the nodes Jazzy's ``nav2_bringup/launch/navigation_launch.py`` starts,
with this package's ``path_follower`` instead of ``controller_server``:
smoother_server, planner_server, route_server (where ``nav2_route`` is
installed: Jazzy has it from 1.3.9), behavior_server, velocity_smoother,
collision_monitor, bt_navigator, waypoint_follower and docking_server, each
with the whole parameter file, and ``lifecycle_manager_navigation`` over them
with path_follower first in its ``node_names``. ``cmd_vel`` is remapped to
``cmd_vel_nav`` for path_follower, behavior_server and velocity_smoother, as
Nav2 does; ``/tf`` and ``/tf_static`` to ``tf`` and ``tf_static``.

controller_server hosts the local costmap; here, where ``nav2_costmap_2d``
is installed, its standalone node stands in: node ``local_costmap`` in
namespace ``local_costmap`` (so its topics are ``local_costmap/costmap``,
``local_costmap/costmap_raw``, ``local_costmap/published_footprint``, ... and
its parameters the file's ``local_costmap: local_costmap:`` section), its
services renamed to controller_server's costmap's
(``clear_entirely_costmap`` -> ``clear_entirely_local_costmap``, which
bt_navigator's default trees call). It is managed by a lifecycle manager of
its own, ``lifecycle_manager_costmap``, with ``bond_timeout: 0.0``: Jazzy's
standalone costmap makes no bond, and a node that makes none fails the
bringup of a manager that waits for one. Without ``nav2_costmap_2d`` one line
(LogInfo) says so and path_follower runs without a costmap.

Arguments, as Nav2's: ``namespace`` (the nodes' namespace, absolute, and the
parameter file's root key, as Nav2's RewrittenYaml makes it), ``params_file``
(required: a Nav2 parameter file with a ``path_follower:`` section),
``use_sim_time``, ``autostart`` (the lifecycle managers'; path_follower always
gets ``autostart: false``, the manager configures it), ``use_respawn``,
``log_level``. No ``use_composition``: path_follower is a Python node.

The arguments are read once, in Python (:func:`navigation_nodes`): the
booleans as launch's conditions read them
(:mod:`unicycle_tracking.ros.launch_arguments`); an invalid boolean, a
``params_file`` that is not a file, or Nav2's packages not installed is one
error line and exit 1 of ``ros2 launch``, before any node starts.
"""

import tempfile
from typing import Callable, NamedTuple

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo, OpaqueFunction, SetEnvironmentVariable
from launch_ros.actions import Node
from unicycle_tracking import Error
from unicycle_tracking.ros import launch_arguments
import yaml

PACKAGE = 'unicycle_tracking'
ROUTE, COSTMAP, MANAGER = 'nav2_route', 'nav2_costmap_2d', 'nav2_lifecycle_manager'
TF = [('/tf', 'tf'), ('/tf_static', 'tf_static')]
CMD_VEL_NAV = [('cmd_vel', 'cmd_vel_nav')]
COSTMAP_NAMESPACE = COSTMAP_NAME = 'local_costmap'
# the standalone costmap is named 'costmap' inside, and so are its services
COSTMAP_SERVICES = [(f'{service}_costmap', f'{service}_local_costmap') for service in (
    'clear_except', 'clear_around', 'clear_around_pose', 'clear_entirely', 'get_cost')]


class Server(NamedTuple):
    """A node of the bringup under lifecycle_manager_navigation."""

    package: str
    executable: str
    name: str
    remappings: list


SERVERS = (  # in lifecycle_manager_navigation's order, Jazzy's with path_follower first
    Server(PACKAGE, 'path_follower', 'path_follower', TF + CMD_VEL_NAV),
    Server('nav2_smoother', 'smoother_server', 'smoother_server', TF),
    Server('nav2_planner', 'planner_server', 'planner_server', TF),
    Server(ROUTE, 'route_server', 'route_server', TF),
    Server('nav2_behaviors', 'behavior_server', 'behavior_server', TF + CMD_VEL_NAV),
    Server('nav2_velocity_smoother', 'velocity_smoother', 'velocity_smoother',
           TF + CMD_VEL_NAV),
    Server('nav2_collision_monitor', 'collision_monitor', 'collision_monitor', TF),
    Server('nav2_bt_navigator', 'bt_navigator', 'bt_navigator', TF),
    Server('nav2_waypoint_follower', 'waypoint_follower', 'waypoint_follower', TF),
    Server('opennav_docking', 'opennav_docking', 'docking_server', TF),
)
# what the bringup cannot start without (route_server and the costmap are optional)
REQUIRED = tuple(sorted({s.package for s in SERVERS} - {PACKAGE, ROUTE} | {MANAGER}))


class Nav2NotInstalled(Error, RuntimeError):
    """Nav2's packages this launch file starts nodes of are not installed."""


def package_installed(package: str) -> bool:
    """Return whether ``package`` is in the ament index (``ros2 pkg prefix`` finds it)."""
    try:
        get_package_share_directory(package)
    except PackageNotFoundError:
        return False
    return True


def absolute_namespace(context: LaunchContext) -> str:
    """Return the ``namespace`` argument as '' or ``/name`` (a parent's push adds nothing)."""
    name = launch_arguments.text(context, 'namespace').strip('/')
    return f'/{name}' if name else ''


def required_parameter_file(context: LaunchContext) -> str:
    """Return the ``params_file`` argument, an existing file ('' refused too)."""
    path = launch_arguments.parameter_file(context, 'params_file')
    if not path:
        raise launch_arguments.LaunchArgumentError(
            "launch argument 'params_file': got '', allowed: an existing parameter file")
    return path


def under_namespace(path: str, namespace: str) -> str:
    """Return ``path``, or with a namespace a copy of it under that root key (RewrittenYaml)."""
    if not namespace:
        return path
    with open(path) as source:
        document = yaml.safe_load(source) or {}
    with tempfile.NamedTemporaryFile('w', prefix='nav2_navigation_', suffix='.yaml',
                                     delete=False) as rewritten:
        yaml.safe_dump({namespace: document}, rewritten)
    return rewritten.name


def lifecycle_manager(name: str, node_names: list, parameters: dict, **common) -> Node:
    """Return a Nav2 lifecycle manager over ``node_names`` (names relative to its namespace)."""
    return Node(package=MANAGER, executable='lifecycle_manager', name=name,
                parameters=[{**parameters, 'node_names': node_names}], **common)


def navigation_nodes(context: LaunchContext,
                     installed: Callable[[str], bool] = package_installed) -> list:
    """
    Return the bringup's actions for the arguments given: nodes and LogInfo lines.

    ``installed(package)`` says whether a package is there; a missing
    required one raises :class:`Nav2NotInstalled` naming them all, a bad
    argument :class:`~unicycle_tracking.ros.launch_arguments.LaunchArgumentError`.
    """
    namespace = absolute_namespace(context)
    params_file = required_parameter_file(context)
    use_sim_time = launch_arguments.boolean(context, 'use_sim_time')
    autostart = launch_arguments.boolean(context, 'autostart')
    use_respawn = launch_arguments.boolean(context, 'use_respawn')
    missing = [package for package in REQUIRED if not installed(package)]
    if missing:
        raise Nav2NotInstalled(
            f"Nav2 is not installed, missing: {', '.join(missing)} "
            '(apt: ros-jazzy-navigation2; path_follower.launch.py starts path_follower alone)')
    actions = []
    servers = list(SERVERS)
    if not installed(ROUTE):
        servers = [s for s in servers if s.package != ROUTE]
        actions.append(LogInfo(msg=f'{ROUTE} is not installed: no route_server'))
    params = under_namespace(params_file, namespace)
    common = {'namespace': namespace, 'output': 'screen',
              'ros_arguments': ['--log-level', launch_arguments.text(context, 'log_level')]}
    respawn = {'respawn': use_respawn, 'respawn_delay': 2.0}
    sim_time = {'use_sim_time': use_sim_time}
    for server in servers:
        own = {**sim_time, 'autostart': False} if server.package == PACKAGE else sim_time
        actions.append(Node(package=server.package, executable=server.executable,
                            name=server.name, parameters=[params, own],
                            remappings=server.remappings, **common, **respawn))
    actions.append(lifecycle_manager('lifecycle_manager_navigation', [s.name for s in servers],
                                     {**sim_time, 'autostart': autostart}, **common))
    if not installed(COSTMAP):
        actions.append(LogInfo(msg=f'{COSTMAP} is not installed: no local costmap, '
                                   'path_follower runs without one (no collision checking)'))
        return actions
    costmap_namespace = f'{namespace}/{COSTMAP_NAMESPACE}' if namespace else COSTMAP_NAMESPACE
    costmap_common = {**common, 'namespace': costmap_namespace}
    actions.append(Node(package=COSTMAP, executable=COSTMAP, name=COSTMAP_NAME,
                        parameters=[params, sim_time], remappings=TF + COSTMAP_SERVICES,
                        **costmap_common, **respawn))
    actions.append(lifecycle_manager(
        'lifecycle_manager_costmap', [f'{COSTMAP_NAMESPACE}/{COSTMAP_NAME}'],
        {**sim_time, 'autostart': autostart, 'bond_timeout': 0.0}, **common))
    return actions


def generate_launch_description():
    booleans = f'({launch_arguments.BOOLEANS})'
    return LaunchDescription([
        SetEnvironmentVariable('RCUTILS_LOGGING_BUFFERED_STREAM', '1'),
        DeclareLaunchArgument('namespace', default_value='', description='top-level namespace'),
        DeclareLaunchArgument('params_file',
                              description='a Nav2 parameter file with a path_follower: section'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description=f'true: /clock {booleans}'),
        DeclareLaunchArgument('autostart', default_value='true',
                              description=f'the lifecycle managers start the nodes {booleans}'),
        DeclareLaunchArgument('use_respawn', default_value='false',
                              description=f'respawn a node that exits {booleans}'),
        DeclareLaunchArgument('log_level', default_value='info'),
        OpaqueFunction(function=navigation_nodes),
    ])
