# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The CPU baseline of benchmark 9: a bare rclpy node that answers each Odometry with a Twist.

It subscribes ``odom`` with the sensor-data QoS the commanding nodes use and
publishes one zero geometry_msgs/Twist on ``cmd_vel`` per message, spun by
``rclpy.spin`` (the single-threaded executor).
"""

import sys

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data


def main() -> int:
    rclpy.init(args=sys.argv)
    node = Node('bare_node')
    publisher = node.create_publisher(Twist, 'cmd_vel', 10)

    def answer(msg: Odometry) -> None:
        publisher.publish(Twist())

    node.create_subscription(Odometry, 'odom', answer, qos_profile_sensor_data)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    return 0


if __name__ == '__main__':
    sys.exit(main())
