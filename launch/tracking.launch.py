# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Start the reference, the simulator (unless real_robot) and the controller.

    ros2 launch unicycle_tracking tracking.launch.py                       # paper, (0, 0)
    ros2 launch unicycle_tracking tracking.launch.py origin:=3_3 controller:=kanayama
    ros2 launch unicycle_tracking tracking.launch.py real_robot:=true \
        odom_topic:=/diff_drive_controller/odom cmd_vel_topic:=/diff_drive_controller/cmd_vel
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

PACKAGE = 'unicycle_tracking'


def generate_launch_description():
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    real_robot = LaunchConfiguration('real_robot')
    params = PythonExpression([
        "'", config, "/real_robot.yaml' if '", real_robot, "' == 'true' else '", config,
        "/paper_origin_' + '", LaunchConfiguration('origin'), "' + '.yaml'"])
    remaps = [('odom', LaunchConfiguration('odom_topic')),
              ('cmd_vel', LaunchConfiguration('cmd_vel_topic'))]
    controller = {'controller': LaunchConfiguration('controller')}
    return LaunchDescription([
        DeclareLaunchArgument('origin', default_value='0_0', description='0_0 or 3_3'),
        DeclareLaunchArgument('controller', default_value='spatial',
                              description='spatial, kanayama, panteley or ramsete'),
        DeclareLaunchArgument('real_robot', default_value='false'),
        DeclareLaunchArgument('odom_topic', default_value='odom'),
        DeclareLaunchArgument('cmd_vel_topic', default_value='cmd_vel'),
        Node(package=PACKAGE, executable='reference_publisher', parameters=[params],
             remappings=remaps),
        Node(package=PACKAGE, executable='unicycle_simulator', parameters=[params],
             condition=UnlessCondition(real_robot)),
        Node(package=PACKAGE, executable='tracking_controller',
             parameters=[params, controller], remappings=remaps),
    ])
