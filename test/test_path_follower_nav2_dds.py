# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
path_follower against what Nav2 sends it, over DDS: speed limits, plugin ids, feedback, failures.

A speed filter's ``nav2_msgs/SpeedLimit`` (percentage, absolute, 0 = none)
bounds the commands and slows the rest of the path, which is still driven
to its end; a goal naming a controller or checker the node does not have
ends INVALID_CONTROLLER; the feedback's ``distance_to_goal`` is the path
length left; a localiser that dies is tolerated for ``failure_tolerance``
before TF_ERROR. Waits are on conditions.
"""

import math
import statistics
import time

from geometry_msgs.msg import Vector3Stamped
from nav2_msgs.action import FollowPath
from nav2_msgs.msg import SpeedLimit
import pytest
from ros_harness import NodeProcess, Probe
from test_path_follower_dds import FOLLOWER, Navigator, path_msg, SIMULATOR
from test_path_follower_endings_dds import started, StoppableNavigator, straight, under_way
from unicycle_tracking.core.trajectory.timeline import WaitRule

pytestmark = pytest.mark.dds

MAX_LINEAR_SPEED = 0.5  # path_follower's default
AMCL_POST_DATE = 1.0  # s: the navigator's transforms are stamped this far ahead


def speed_limit(value, percentage):
    msg = SpeedLimit()
    msg.percentage, msg.speed_limit = percentage, float(value)
    return msg


def test_a_speed_limit_bounds_the_commands_and_slows_the_rest_of_the_path_to_its_end():
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER):
        navigator = started(probe, Navigator(probe))
        limits = probe.publisher(SpeedLimit, 'speed_limit')
        probe.wait_for(lambda: limits.get_subscription_count() > 0, 30, 'speed_limit matched')
        errors = probe.record(Vector3Stamped, 'tracking_error_metrics')
        handle = navigator.send(path_msg(straight(5.0)))
        under_way(probe, navigator, navigator.commands)
        commands = navigator.commands
        for limit, percentage in ((40.0, True), (0.15, False)):
            allowed = 0.4 * MAX_LINEAR_SPEED if percentage else limit
            limits.publish(speed_limit(limit, percentage))
            probe.wait_for(lambda: commands[-1].linear.x <= allowed, 10, 'the limit in force')
            since, settled = len(commands), len(errors) + 50  # 1 s on: past the rate's ramp
            probe.wait_for(lambda: len(commands) > since + 100, 30, 'commands under it')
            assert max(c.linear.x for c in commands[since:]) <= allowed
            # the reference itself slows: its speed is path_speed_fraction (0.9) of the
            # limit, and the law's push on the lag mostly stays under it. Behind a reference
            # at full speed, clipping alone pins every command at the limit and the pose
            # waits in the wait rule's band (3-7 cm over DDS, measured with the re-timing
            # disabled); a loaded machine's late odometry may push single commands to it
            settled_commands = commands[since + 50:]  # 1 s on: past the rate's ramp
            assert statistics.median(c.linear.x for c in settled_commands) < allowed
            assert max(e.vector.y for e in errors[settled:]) < WaitRule().far
        limits.publish(speed_limit(0.0, True))  # lifted
        probe.wait_for(lambda: commands[-1].linear.x > 0.3, 10, 'the speed back')
        result = navigator.result(handle)
        assert result.error_code == FollowPath.Result.NONE, result.error_msg
        assert math.dist(navigator.robot(), (5.0, 0.0)) <= 0.05 + 0.02  # tolerance + a step


@pytest.mark.parametrize('field, value, code', [
    ('controller_id', 'Bogus', FollowPath.Result.INVALID_CONTROLLER),
    ('goal_checker_id', 'precise', FollowPath.Result.INVALID_CONTROLLER),
    ('progress_checker_id', 'other', FollowPath.Result.INVALID_CONTROLLER),
    ('controller_id', '', FollowPath.Result.NONE),
    ('goal_checker_id', 'general_goal_checker', FollowPath.Result.NONE)])
def test_a_goal_naming_a_plugin_the_node_has_not_ends_invalid_controller(field, value, code):
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER):
        navigator = started(probe, Navigator(probe))
        goal = FollowPath.Goal(path=path_msg(straight(0.5)), controller_id='FollowPath')
        setattr(goal, field, value)
        result = navigator.result(navigator.send_goal(goal))
        assert result.error_code == code, result.error_msg
        if code != FollowPath.Result.NONE:
            assert value in result.error_msg


def test_the_feedback_distance_is_the_path_length_left():
    corner = straight(2.0) + [(2.0, 0.05 * k) for k in range(1, 21)]  # 2 m, then 1 m left
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER):
        navigator = started(probe, Navigator(probe))
        result = navigator.result(navigator.send(path_msg(corner)))
        assert result.error_code == FollowPath.Result.NONE, result.error_msg
        left = [f.feedback.distance_to_goal for f in navigator.feedback]
        # the straight line from the start is sqrt(5) = 2.24 m; the path left is 3 m
        assert left[0] == pytest.approx(3.0, abs=0.05)
        assert left[-1] <= 0.05 + 0.02
        assert all(b <= a + 0.02 for a, b in zip(left, left[1:]))  # only a step of noise back


def test_a_dead_localiser_is_tolerated_for_failure_tolerance_then_tf_error():
    tolerance = 2.0
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER, '-p', f'failure_tolerance:={tolerance}'):
        navigator = started(probe, StoppableNavigator(probe))
        handle = navigator.send(path_msg(straight(6.0)))
        under_way(probe, navigator, navigator.commands)
        navigator.tf_stopped = True
        stopped = time.monotonic()
        result = navigator.result(handle, timeout=30.0)
        waited = time.monotonic() - stopped
        assert result.error_code == FollowPath.Result.TF_ERROR, result.error_msg
        # the last transform came at most one TF period (0.05 s) before the stop
        assert waited >= AMCL_POST_DATE + tolerance - 0.05
