# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
path_follower with a local costmap, over DDS: it stops short of an obstacle on the path.

A probe publishes ``local_costmap/costmap`` (nav_msgs/OccupancyGrid in odom,
5 cm cells, at 5 Hz as a rolling local costmap does) with a lethal wall
across the path. The robot's footprint (Nav2's default: a circle of
``robot_radius`` 0.1 m, padded 0.01 m) must never reach the wall: the
reference stops short of it. Blocked longer than ``collision_patience``,
the goal ends NO_VALID_CONTROL; a wall that clears before that lets the
robot drive on to the end. ``published_footprint`` carries the footprint.
"""

import math

from geometry_msgs.msg import PolygonStamped
from nav2_msgs.action import FollowPath
from nav_msgs.msg import OccupancyGrid
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros_harness import NodeProcess, Probe
from test_path_follower_dds import FOLLOWER, Navigator, path_msg, SIMULATOR
from test_path_follower_endings_dds import started, straight

pytestmark = pytest.mark.dds

RESOLUTION = 0.05  # m
WALL = (1.5, 1.7)  # m: the wall's extent along the path (odom x), across all of y
REACH = 0.1 + 0.01  # m: the footprint's reach ahead (robot_radius + footprint_padding)
STOP_MARGIN = 0.05  # m the reference stops short (core.loop.collision.STOP_MARGIN)


class Costmap:
    """The probe as a local costmap: a 5 x 3 m grid in odom, latched, republished at 5 Hz."""

    def __init__(self, probe):
        self.probe = probe
        self.wall = True
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)  # as Nav2's costmap
        self.publisher = probe.publisher(OccupancyGrid, 'local_costmap/costmap', latched)
        probe.node.create_timer(0.2, self.publish)

    def publish(self):
        msg = OccupancyGrid()
        msg.header.frame_id = 'odom'
        stamp = self.probe.node.get_clock().now().nanoseconds
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        msg.info.resolution = RESOLUTION
        msg.info.width, msg.info.height = 100, 60
        msg.info.origin.position.x, msg.info.origin.position.y = -1.0, -1.5
        msg.info.origin.orientation.w = 1.0
        cells = np.zeros((60, 100), dtype=np.int8)
        if self.wall:
            first, last = (round((x + 1.0) / RESOLUTION) for x in WALL)
            cells[:, first:last] = 100
        msg.data = cells.ravel().tolist()
        self.publisher.publish(msg)


def odom_x(navigator):
    return navigator.odometry[-1].pose.pose.position.x


@pytest.mark.parametrize('clears', [False, True])
def test_the_robot_stops_short_of_a_wall_then_fails_or_drives_on_when_it_clears(clears):
    patience = 30.0 if clears else 3.0
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER, '-p', f'collision_patience:={patience}'):
        navigator = started(probe, Navigator(probe))
        costmap = Costmap(probe)
        footprints = probe.record(PolygonStamped, 'published_footprint')
        probe.wait_for(lambda: costmap.publisher.get_subscription_count() > 0, 30, 'costmap')
        handle = navigator.send(path_msg(straight(4.0)))  # map: odom x from -0.5 to 3.5
        probe.wait_for(lambda: odom_x(navigator) > 0.5, 60, 'the robot under way')
        probe.wait_for(lambda: navigator.commands[-1].linear.x == 0.0
                       and odom_x(navigator) > 0.5, 60, 'the robot stopped')
        nearest = max(o.pose.pose.position.x for o in navigator.odometry)
        assert nearest + REACH < WALL[0], nearest  # the footprint never reached the wall
        # it stops short by the margin, not metres before (a cell and a pose step of slack)
        assert nearest + REACH > WALL[0] - STOP_MARGIN - 2 * RESOLUTION, nearest
        polygon = footprints[-1].polygon.points
        assert footprints[-1].header.frame_id == 'odom' and len(polygon) == 16
        centre = np.mean([(p.x, p.y) for p in polygon], axis=0)
        assert math.dist(centre, (odom_x(navigator), 0.0)) < 0.02
        if clears:
            costmap.wall = False
        result = navigator.result(handle)
        if clears:
            assert result.error_code == FollowPath.Result.NONE, result.error_msg
            assert math.dist(navigator.robot(), (4.0, 0.0)) <= 0.05 + 0.02
        else:
            assert result.error_code == FollowPath.Result.NO_VALID_CONTROL, result.error_msg
            assert max(o.pose.pose.position.x for o in navigator.odometry) + REACH < WALL[0]
