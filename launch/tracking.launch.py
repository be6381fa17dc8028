# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Start the reference, the simulator (unless real_robot) and the controller.

    ros2 launch unicycle_tracking tracking.launch.py                       # paper, (0, 0)
    ros2 launch unicycle_tracking tracking.launch.py origin:=3_3 controller:=kanayama
    ros2 launch unicycle_tracking tracking.launch.py real_robot:=true namespace:=robot1 \
        odom_topic:=/diff_drive_controller/odom cmd_vel_topic:=/diff_drive_controller/cmd_vel

Arguments: ``namespace``; ``params_file`` (default: the paper file of ``origin``, or
``config/real_robot.yaml`` with ``real_robot``); ``use_sim_time``; ``autostart``
(false: the lifecycle nodes wait for ``ros2 lifecycle set`` or a lifecycle
manager); ``log_level``; ``controller``; ``odom_topic`` / ``cmd_vel_topic``.
The reference publisher and the controller are lifecycle nodes
(``LifecycleNode``).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import LifecycleNode, Node

PACKAGE = 'unicycle_tracking'


def generate_launch_description():
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    real_robot = LaunchConfiguration('real_robot')
    default_params = PythonExpression([
        "'", config, "/real_robot.yaml' if '", real_robot, "' == 'true' else '", config,
        "/paper_origin_' + '", LaunchConfiguration('origin'), "' + '.yaml'"])
    params_file = LaunchConfiguration('params_file')
    params = PythonExpression(["'", params_file, "' or '", default_params, "'"])
    remaps = [('odom', LaunchConfiguration('odom_topic')),
              ('cmd_vel', LaunchConfiguration('cmd_vel_topic'))]
    common = {'use_sim_time': PythonExpression(["'", LaunchConfiguration('use_sim_time'),
                                                "' == 'true' or ('", real_robot,
                                                "' != 'true' and '", params_file, "' == '')"]),
              'autostart': PythonExpression(["'", LaunchConfiguration('autostart'),
                                             "' == 'true'"])}
    logging = ['--log-level', LaunchConfiguration('log_level')]
    namespace = LaunchConfiguration('namespace')
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='', description='of every node'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='parameter file (default: by origin / real_robot)'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='true: /clock (the paper files set it themselves)'),
        DeclareLaunchArgument('autostart', default_value='true',
                              description='false: wait for a lifecycle manager'),
        DeclareLaunchArgument('log_level', default_value='info'),
        DeclareLaunchArgument('origin', default_value='0_0', description='0_0 or 3_3'),
        DeclareLaunchArgument('controller', default_value='spatial',
                              description='spatial, kanayama, panteley or ramsete'),
        DeclareLaunchArgument('real_robot', default_value='false'),
        DeclareLaunchArgument('odom_topic', default_value='odom'),
        DeclareLaunchArgument('cmd_vel_topic', default_value='cmd_vel'),
        LifecycleNode(package=PACKAGE, executable='reference_publisher',
                      name='reference_publisher', namespace=namespace,
                      parameters=[params, common], remappings=remaps, ros_arguments=logging),
        Node(package=PACKAGE, executable='unicycle_simulator', namespace=namespace,
             parameters=[params], remappings=remaps, ros_arguments=logging,
             condition=UnlessCondition(real_robot)),
        LifecycleNode(package=PACKAGE, executable='tracking_controller',
                      name='tracking_controller', namespace=namespace,
                      parameters=[params, common,
                                  {'controller': LaunchConfiguration('controller')}],
                      remappings=remaps, ros_arguments=logging),
    ])
