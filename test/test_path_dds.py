# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A planner's nav_msgs/Path on ``plan``, driven in lockstep; a new plan mid-way; a bad plan.

The robot stands where the plan begins (a planner plans from the robot);
the reference publisher times the plan under ``path_limits``, the controller
commands within the base's limits, and the robot stays on the reference.
"""

import math

from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from ros_harness import NodeProcess, Probe
from test_closed_loop_dds import poses_from


pytestmark = pytest.mark.dds

PLAN = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]]
SECOND = [[3.0, 2.0], [4.0, 2.0]]
SHORT = [[0.0, 0.0], [1.2, 0.0], [1.2, 0.6]]  # the wall-clock run: a corner in 8 s
LIMITS = [0.4, 0.4, 0.8, 0.8]
BASE = ['-p', 'max_linear_speed:=0.5', '-p', 'max_angular_speed:=1.0',
        '-p', 'max_linear_acceleration:=0.5', '-p', 'max_linear_deceleration:=0.5',
        '-p', 'max_angular_acceleration:=2.0']


def plan_msg(points, frame='odom'):
    msg = Path()
    msg.header.frame_id = frame
    for x, y in points:
        pose = PoseStamped()
        pose.header.frame_id = frame
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        pose.pose.orientation.w = 1.0  # heading 0: the planner's start and goal orientation
        msg.poses.append(pose)
    return msg


def at_goal_and_stopped(reference, goal):
    """Return True when the latest reference sample stands still at ``goal``."""
    samples = list(reference)
    if not samples:
        return False
    last = samples[-1]
    p = last.pose.pose.position
    return (math.hypot(p.x - goal[0], p.y - goal[1]) < 1e-9
            and last.twist.twist.linear.x == 0.0 and last.twist.twist.angular.z == 0.0)


def test_a_plan_is_driven_within_the_limits_and_a_new_one_taken_over_smoothly():
    # no duration: in lockstep the clock runs as fast as the nodes answer, so when the probe
    # sends the second plan depends on the load; the run ends at the second plan's goal
    with Probe() as probe:
        odometry = probe.record(Odometry, 'odom')
        reference = probe.record(Odometry, 'reference')
        plan = probe.publisher(Path, 'plan')
        with NodeProcess('reference_publisher', '-p', 'use_sim_time:=true', '-p',
                         'trajectory:=path', '-p', f'path_limits:={LIMITS}') as publisher, \
                NodeProcess('unicycle_simulator', '-p', 'publish_clock:=true', '-p',
                            'lockstep:=true') as simulator, \
                NodeProcess('tracking_controller', '-p', 'use_sim_time:=true', '-p',
                            'controller:=kanayama', *BASE) as controller:
            probe.wait_for(lambda: plan.get_subscription_count() > 0, 30, 'the plan subscriber')
            plan.publish(plan_msg(PLAN, frame='map'))  # not the reference's frame: dropped
            plan.publish(plan_msg(PLAN))
            probe.wait_for(lambda: any(m.header.stamp.sec >= 6 for m in list(odometry)), 120,
                           'six seconds of the first plan')
            plan.publish(plan_msg(SECOND))  # while moving: brake, then drive the new plan
            probe.wait_for(lambda: at_goal_and_stopped(reference, SECOND[-1]), 180,
                           "the reference at the second plan's goal")
            assert simulator.stop() == 0, simulator.log()
            assert controller.stop() == 0, controller.log()
            assert publisher.stop() == 0
            log = publisher.log()
        with probe.lock:
            odom, ref = list(odometry), list(reference)
    assert "dropped plan: path in frame 'map', expected 'odom'" in log
    t_odom, robot = poses_from(odom)
    t_ref, want = poses_from(ref)
    t_ref, first = np.unique(t_ref, return_index=True)
    want = type(want)(*(f[first] for f in want))
    v_ref = np.array([ref[i].twist.twist.linear.x for i in first])
    # the reference starts from rest and its speed changes within the limits throughout,
    # across the switch to the second plan too (the samples are 10 ms apart)
    assert v_ref[0] == 0.0
    assert np.max(np.abs(np.diff(v_ref))) <= LIMITS[1] * 0.01 * (1 + 1e-6)
    # ends at the second plan's goal
    assert math.hypot(want.x[-1] - 4.0, want.y[-1] - 2.0) < 1e-9
    # the robot: within 5 cm of the reference after the first 2 s, the whole way
    t_odom, keep = np.unique(t_odom, return_index=True)
    on_grid = np.isin(t_odom, t_ref) & (t_odom > t_ref[0] + 2.0)
    index = np.searchsorted(t_ref, t_odom[on_grid])
    error = np.hypot(robot.x[keep][on_grid] - want.x[index],
                     robot.y[keep][on_grid] - want.y[index])
    assert len(error) > 100 and np.max(error) < 0.05, np.max(error)
    twist = np.array([[m.twist.twist.angular.z, m.twist.twist.linear.x] for m in odom])
    assert np.max(np.abs(twist[:, 1])) <= 0.5 and np.max(np.abs(twist[:, 0])) <= 1.0


def test_a_plan_is_driven_in_real_time():
    """The same plan on the wall clock: unaligned stamps, real timers, the same 5 cm bound."""
    with Probe() as probe:
        odometry = probe.record(Odometry, 'odom')
        reference = probe.record(Odometry, 'reference')
        commands = probe.record(Twist, 'cmd_vel')
        plan = probe.publisher(Path, 'plan')
        # matched before the plan's clock starts, whatever discovery's delays on a loaded
        # machine (2-3 s seen): the reference waits for its two subscribers (the
        # probe, the controller); the controller holds its answers until cmd_vel has its two
        # (the probe, the simulator), so a command the probe sees reaches the simulator too
        with NodeProcess('reference_publisher', '-p', 'trajectory:=path',
                         '-p', f'path_limits:={LIMITS}',
                         '-p', 'wait_for_subscribers:=2') as publisher, \
                NodeProcess('unicycle_simulator') as simulator, \
                NodeProcess('tracking_controller', '-p', 'controller:=kanayama', *BASE,
                            '-p', 'wait_for_cmd_vel_subscribers:=2'):
            probe.wait_for(lambda: plan.get_subscription_count() > 0, 30, 'the plan subscriber')
            probe.wait_for(lambda: len(odometry) > 0, 30, 'odometry')
            probe.wait_for(lambda: len(commands) > 0, 30, 'a command (zero until a plan)')
            plan.publish(plan_msg(SHORT))
            probe.wait_for(lambda: at_goal_and_stopped(reference, SHORT[-1]), 120,
                           'the reference to reach the goal')
            assert publisher.stop() == 0 and simulator.stop() == 0
        with probe.lock:
            odom, ref = list(odometry), list(reference)
    t_odom, robot = poses_from(odom)
    t_ref, want = poses_from(ref)
    t_ref, first = np.unique(t_ref, return_index=True)
    # the reference at each odometry stamp (100 Hz samples, 0.4 m/s: linear interpolation
    # is off by at most v^2 dt^2 kappa / 8, far below a millimetre; on a line, exact)
    moving = (t_odom > t_ref[0] + 2.0) & (t_odom < t_ref[-1])
    x = np.interp(t_odom[moving], t_ref, want.x[first])
    y = np.interp(t_odom[moving], t_ref, want.y[first])
    error = np.hypot(robot.x[moving] - x, robot.y[moving] - y)
    assert len(error) > 100 and np.max(error) < 0.05, np.max(error)
    twist = np.array([[m.twist.twist.angular.z, m.twist.twist.linear.x] for m in odom])
    assert np.max(np.abs(twist[:, 1])) <= 0.5 and np.max(np.abs(twist[:, 0])) <= 1.0
