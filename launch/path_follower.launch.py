# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Start path_follower where a Nav2 bringup starts controller_server.

    ros2 launch unicycle_tracking path_follower.launch.py params_file:=nav2_params.yaml

In Nav2's bringup (navigation_launch.py) it replaces the ``controller_server``
node: the same node name is not needed, but the lifecycle manager's
``node_names`` must list ``path_follower``, and bt_navigator's FollowPath
goes to its ``follow_path`` action. ``cmd_vel`` is remapped to
``cmd_vel_nav`` as Nav2 does for controller_server, so the velocity_smoother
(cmd_vel_nav -> cmd_vel_smoothed) and collision_monitor (-> cmd_vel) chain
stays as it is; set ``cmd_vel_topic:=cmd_vel`` without that chain.

Arguments: ``namespace``, ``params_file`` (a Nav2 parameter file with a
``path_follower:`` section; keys it does not know are warned about),
``use_sim_time``, ``autostart`` (false under Nav2's lifecycle manager, which
configures and activates it and then keeps a bond with it), ``log_level``,
``cmd_vel_topic`` (default ``cmd_vel_nav``), ``odom_topic``.

The arguments are read once, in Python (:func:`nodes`): the booleans
(``use_sim_time``, ``autostart``) as launch's conditions read them
(true/false, 1/0, any case: :mod:`unicycle_tracking.ros.launch_arguments`);
an invalid boolean or a ``params_file`` that is not a file is one error line
and exit 1, before the node starts.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode

from unicycle_tracking.ros import launch_arguments

PACKAGE = 'unicycle_tracking'


def nodes(context):
    """Return path_follower with the file and booleans given (refused with one line)."""
    params_file = launch_arguments.parameter_file(context, 'params_file')
    overrides = {'use_sim_time': launch_arguments.boolean(context, 'use_sim_time'),
                 'autostart': launch_arguments.boolean(context, 'autostart')}
    return [LifecycleNode(
        package=PACKAGE, executable='path_follower', name='path_follower',
        namespace=LaunchConfiguration('namespace'),
        parameters=[params_file, overrides] if params_file else [overrides],
        remappings=[('cmd_vel', LaunchConfiguration('cmd_vel_topic')),
                    ('odom', LaunchConfiguration('odom_topic'))],
        ros_arguments=['--log-level', LaunchConfiguration('log_level')])]


def generate_launch_description():
    booleans = f'({launch_arguments.BOOLEANS})'
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value=''),
        DeclareLaunchArgument('params_file', default_value='',
                              description='a parameter file with a path_follower: section'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description=f'true: /clock {booleans}'),
        DeclareLaunchArgument('autostart', default_value='true',
                              description=f'false under a lifecycle manager {booleans}'),
        DeclareLaunchArgument('log_level', default_value='info'),
        DeclareLaunchArgument('cmd_vel_topic', default_value='cmd_vel_nav'),
        DeclareLaunchArgument('odom_topic', default_value='odom'),
        OpaqueFunction(function=nodes),
    ])
