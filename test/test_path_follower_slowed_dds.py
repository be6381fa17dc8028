# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A robot slowed downstream or by its own base keeps to the path, over DDS.

path_follower drives a planner-like curve (line, quarter circle, line) in
map. Between it and the base sits a relay that scales its commands, as a
collision monitor's slowdown zone does: by 0.3 for 5 s from the arc's entry,
with an AMCL-like map -> odom drifting 1 cm/s. Or the base's wheels turn at
half the commanded speed (a ramp, a heavy load: the simulator's
``speed_scale`` 0.5 with ``track_scale`` 2, so v and Omega alike), with map
standing in odom: a drift of so much per second, which the law corrects per
metre travelled, would weigh twice on a robot half as fast. The reference
waits for the robot, so the cross-track error -- the robot's distance from the
path until it is within the goal tolerance of the end -- stays within 1 cm of
the unslowed run's in the same conditions, and the goal ends within its
tolerance. Waits are on conditions.
"""

import math
import time

from nav2_msgs.action import FollowPath
from nav_msgs.msg import Odometry
import numpy as np
from plan_shapes import cross_track, curve
import pytest
from ros_harness import NodeProcess, Probe
from test_path_follower_dds import FOLLOWER, Navigator, path_msg, SIMULATOR
from test_path_follower_endings_dds import Relay, started, under_way

pytestmark = pytest.mark.dds

SLOWDOWN = (0.3, 5.0)  # the relay's scale, for this long (s)
ARC_ENTRY = 1.5  # m along map x: the arc starts here
TOLERANCE = 0.05  # FOLLOWER's xy_goal_tolerance
WHEELS = ('-p', 'speed_scale:=0.5', '-p', 'track_scale:=2.0')


def drive(slowed=False, simulator=(), drift_step=0.0005):
    """Drive the curve; return the largest cross-track error (m), the result, the end's miss."""
    points = np.array(curve())
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR, *simulator), \
            NodeProcess('path_follower', *FOLLOWER, '-r', 'cmd_vel:=cmd_vel_nav'):
        relay = Relay(probe)
        navigator = started(probe, Navigator(probe, drift_step=drift_step))
        errors = []  # until the robot is within the goal tolerance of the end

        def on_odometry(_):
            position = np.array(navigator.robot())
            if not errors or errors[-1] is not None:
                near_end = math.dist(position, points[-1]) < TOLERANCE
                errors.append(None if near_end else cross_track(points, position))
        probe.node.create_subscription(Odometry, 'odom', on_odometry, 10)
        handle = navigator.send(path_msg(points.tolist()))
        under_way(probe, navigator, relay.received, x=0.1)
        if slowed:
            probe.wait_for(lambda: navigator.robot()[0] > ARC_ENTRY, 60, 'the arc')
            relay.scale = SLOWDOWN[0]
            since = time.monotonic()
            probe.wait_for(lambda: time.monotonic() > since + SLOWDOWN[1], SLOWDOWN[1] + 1.0,
                           'the slowdown')
            relay.scale = 1.0
        result = navigator.result(handle)
        worst = max(e for e in errors if e is not None)
        return worst, result, math.dist(navigator.robot(), points[-1])


@pytest.mark.parametrize('case', ['slowdown zone', 'slow wheels'])
def test_a_slowed_robot_keeps_to_the_path_as_an_unslowed_one(case):
    drift_step = 0.0005 if case == 'slowdown zone' else 0.0
    unslowed, _, _ = drive(drift_step=drift_step)
    if case == 'slowdown zone':
        slowed, result, miss = drive(slowed=True)
    else:
        slowed, result, miss = drive(simulator=WHEELS, drift_step=0.0)
    assert result.error_code == FollowPath.Result.NONE, result.error_msg
    assert miss <= TOLERANCE + 0.02  # and one odometry step at most
    assert slowed <= unslowed + 0.01, (slowed, unslowed)
