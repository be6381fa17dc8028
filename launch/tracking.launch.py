# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Start the reference, the simulator (unless real_robot) and the controller.

    ros2 launch unicycle_tracking tracking.launch.py                       # paper, (0, 0)
    ros2 launch unicycle_tracking tracking.launch.py origin:=3_3 controller:=kanayama
    ros2 launch unicycle_tracking tracking.launch.py real_robot:=true namespace:=robot1 \
        odom_topic:=/diff_drive_controller/odom cmd_vel_topic:=/diff_drive_controller/cmd_vel

Arguments: ``namespace``; ``params_file`` (default: the paper file of
``origin``, or ``config/real_robot.yaml`` with ``real_robot``);
``use_sim_time`` (true with the default paper file, which runs in simulated
time); ``autostart`` (false: the lifecycle nodes wait for ``ros2 lifecycle
set`` or a lifecycle manager); ``log_level``; ``origin`` (``0_0`` or
``3_3``); ``controller``; ``real_robot``; ``odom_topic`` / ``cmd_vel_topic``.
The reference publisher and the controller are lifecycle nodes
(``LifecycleNode``).

The arguments are read once, in Python (:func:`nodes`): the booleans
(``real_robot``, ``use_sim_time``, ``autostart``) as launch's conditions read
them (true/false, 1/0, any case: :mod:`unicycle_tracking.ros.launch_arguments`);
an invalid boolean, an ``origin`` other than ``0_0`` or ``3_3`` or a
``params_file`` that is not a file is one error line and exit 1, before any
node starts.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node

from unicycle_tracking.ros import launch_arguments

PACKAGE = 'unicycle_tracking'
ORIGINS = ('0_0', '3_3')


def nodes(context):
    """Return the nodes the arguments ask for, each read once (refused with one line)."""
    real_robot = launch_arguments.boolean(context, 'real_robot')
    use_sim_time = launch_arguments.boolean(context, 'use_sim_time')
    autostart = launch_arguments.boolean(context, 'autostart')
    origin = launch_arguments.choice(context, 'origin', ORIGINS)
    params_file = launch_arguments.parameter_file(context, 'params_file')
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    params = params_file or os.path.join(
        config, 'real_robot.yaml' if real_robot else f'paper_origin_{origin}.yaml')
    # the paper files run in simulated time: the simulator owns /clock
    common = {'use_sim_time': use_sim_time or not (real_robot or params_file),
              'autostart': autostart}
    remaps = [('odom', LaunchConfiguration('odom_topic')),
              ('cmd_vel', LaunchConfiguration('cmd_vel_topic'))]
    logging = ['--log-level', LaunchConfiguration('log_level')]
    namespace = LaunchConfiguration('namespace')
    simulator = [] if real_robot else [
        Node(package=PACKAGE, executable='unicycle_simulator', namespace=namespace,
             parameters=[params], remappings=remaps, ros_arguments=logging)]
    return [
        LifecycleNode(package=PACKAGE, executable='reference_publisher',
                      name='reference_publisher', namespace=namespace,
                      parameters=[params, common], remappings=remaps, ros_arguments=logging),
        *simulator,
        LifecycleNode(package=PACKAGE, executable='tracking_controller',
                      name='tracking_controller', namespace=namespace,
                      parameters=[params, common,
                                  {'controller': LaunchConfiguration('controller')}],
                      remappings=remaps, ros_arguments=logging),
    ]


def generate_launch_description():
    booleans = f'({launch_arguments.BOOLEANS})'
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='', description='of every node'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='parameter file (default: by origin / real_robot)'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='true: /clock (always with the default paper '
                              f'file) {booleans}'),
        DeclareLaunchArgument('autostart', default_value='true',
                              description=f'false: wait for a lifecycle manager {booleans}'),
        DeclareLaunchArgument('log_level', default_value='info'),
        DeclareLaunchArgument('origin', default_value='0_0',
                              description=' or '.join(ORIGINS)),
        DeclareLaunchArgument('controller', default_value='spatial',
                              description='spatial, kanayama, panteley or ramsete'),
        DeclareLaunchArgument('real_robot', default_value='false',
                              description='true: config/real_robot.yaml, no simulator '
                              f'{booleans}'),
        DeclareLaunchArgument('odom_topic', default_value='odom'),
        DeclareLaunchArgument('cmd_vel_topic', default_value='cmd_vel'),
        OpaqueFunction(function=nodes),
    ])
