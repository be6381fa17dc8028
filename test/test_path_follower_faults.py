# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A defect while path_follower follows a goal ends that goal, not the node.

As Nav2's controller server answers an exception from its controller: the
goal ends aborted with UNKNOWN and the error's one line, the robot gets a
zero command, and the next goal is followed. The node runs in this process
(an rclpy context of the test's own domain); its control tick is called
directly, and the goals are handed to it as its action thread does.
"""

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter

from unicycle_tracking.core.control.limits import ZERO
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.trajectory.path_timing import Waypoints
from unicycle_tracking.nodes.path_follower import _end_pose, Goal, PathFollower
from unicycle_tracking.ros.cdr import OdometryFields
from unicycle_tracking.ros.clock import clock_ns

pytestmark = pytest.mark.dds


class Handle:
    """What the tick asks of a goal's handle."""

    is_cancel_requested = False

    def __init__(self):
        self.feedback = []

    def publish_feedback(self, feedback):
        self.feedback.append(feedback)


def line_goal():
    waypoints = Waypoints(np.array([[0.0, 0.0], [2.0, 0.0]]), end_heading=0.0)
    return Goal(Handle(), 'odom', waypoints, _end_pose(waypoints))


def odometry(node):
    """Hand the node the robot's odometry now: 20 cm behind the path's start, 10 cm beside."""
    node.on_odometry(OdometryFields.from_planar(clock_ns(node.get_clock()), 'odom', 'base_link',
                                                Pose(-0.2, 0.1, 0.0), ZERO))


def drives(node, sent):
    """
    Return True once odometry and ticks make the node command a move.

    The rate limits hold the first commands until the odometry's typical step is known.
    """
    for _ in range(100):
        odometry(node)
        node.tick()
        if sent and sent[-1] != ZERO:
            return True
    return False


@pytest.fixture
def follower():
    rclpy.init()
    # a law with gains of its own at a reference at rest (RAMSETE's vanish there)
    node = PathFollower(parameter_overrides=[Parameter('controller', value='kanayama')])
    node.trigger_configure()
    node.trigger_activate()
    assert node.gate is not None and node.gate.active, node.configure_error
    yield node
    node.on_exit()
    node.destroy_node()
    rclpy.shutdown()


def test_an_error_while_following_ends_the_goal_with_a_zero_and_the_next_goal_is_followed(
        follower):
    sent = []
    send = follower.send

    def recorded(event):
        sent.append(event.command)
        send(event)
    follower.send = recorded
    odometry(follower)
    first = line_goal()
    follower.inbox.append(first)
    assert drives(follower, sent)  # the law drives the robot onto the path
    assert follower.goal is first and first.ending is None

    def broken(*_):
        raise RuntimeError('a defect')
    follower.timeline.window = broken
    follower.tick()
    assert follower.goal is None
    assert first.ending == ('abort', follower.action.Result.UNKNOWN,
                            'the controller failed: RuntimeError: a defect')
    assert sent[-1] == ZERO

    second = line_goal()
    follower.inbox.append(second)
    assert drives(follower, sent)
    assert follower.goal is second and second.ending is None
