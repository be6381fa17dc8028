# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The latency baseline: a bare rclpy node that answers each Odometry with a TwistStamped."""

import sys

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.node import Node


def main() -> int:
    rclpy.init(args=sys.argv)
    node = Node('echo')
    publisher = node.create_publisher(TwistStamped, 'cmd_vel', 10)

    def answer(msg: Odometry) -> None:
        out = TwistStamped()
        out.header.stamp = msg.header.stamp
        publisher.publish(out)

    node.create_subscription(Odometry, 'odom', answer, 10)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    return 0


if __name__ == '__main__':
    sys.exit(main())
