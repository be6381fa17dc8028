# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A stock planner's paths through ``follow_path``, over DDS: NavFn's identity orientations, one pose.

The probe plays bt_navigator as in test_path_follower_dds (``Navigator``:
``map -> odom``, post-dated as AMCL's, here held still, and the action
client); ``unicycle_simulator`` is the base, its robot at the plan's start
facing along it. A plan as NavFn makes
it (:func:`planner_paths.navfn`: the identity on every pose but the last,
two equal last poses; a costmap inflated wide and gradually, 1.5 m at
scaling 3, as Nav2's tuning guide has it for NavFn) is driven twice, each
with fresh nodes: with tangent orientations, and as NavFn sends it (the
start from the robot's heading; a robot heading unknown when the goal
starts is test_planner_paths' case: the reference then starts along the
path). Measured while the robot moves, away from the plan's first and
last 20 cm (NavFn's step out of the start cell, its approach to the goal
cell): the heading's error against the path's tangent and the distance to
the plan; the identity run must stay near the tangent run's own numbers
(a drifting map, as test_path_follower_dds has it, made the two runs
differ by up to 3 cm of distance from its start alone). Then one pose at
the robot (NavFn's plan when start and goal share x, y): a turn in place,
error code NONE.
"""

import math
import time

from nav2_msgs.action import FollowPath
from nav_msgs.msg import Odometry
import numpy as np
import planner_paths as planners
import pytest
from ros_harness import NodeProcess, Probe
from test_path_follower_dds import FOLLOWER, Navigator, SIMULATOR

from unicycle_tracking.core.geometry.se2 import wrap_angle, yaw_from_quaternion

pytestmark = pytest.mark.dds

MOVING = 0.05  # m/s: the robot is driving (not turning in place, not standing)
ENDS = 0.2  # m of the plan at either end left out of the measures


def robot_at(heading):
    """Return the simulator's arguments, its robot at map (0, 0) facing ``heading``."""
    pose = f'initial_pose:=[-0.5, 0.0, {heading!r}]'  # map's origin is at odom (-0.5, 0)
    return tuple(pose if item.startswith('initial_pose:=') else item for item in SIMULATOR)


class MapNavigator(Navigator):
    """A Navigator whose map stands still in odom, keeping the robot's poses in map."""

    def __init__(self, probe):
        self.published = 0
        super().__init__(probe, drift_step=0.0)
        self.poses = []  # (x, y, yaw, v)
        probe.node.create_subscription(Odometry, 'odom', self.keep, 50)

    def publish_tf(self):
        super().publish_tf()
        self.published += 1

    def keep(self, msg):
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        self.poses.append((p.x - (self.offset[0] + self.drift), p.y - self.offset[1],
                           yaw_from_quaternion(q.x, q.y, q.z, q.w), msg.twist.twist.linear.x))


def drive(poses, heading, replan=None, every=1.0):
    """
    Send a plan from rest; return the last goal's result, the seconds to it, the robot's poses.

    ``replan(here)``: every ``every`` s a new goal with the plan it returns from the robot's
    map position (bt_navigator's default tree: ComputePathToPose at 1 Hz), replacing the last.
    """
    with Probe() as probe, NodeProcess('unicycle_simulator', *robot_at(heading)), \
            NodeProcess('path_follower', *FOLLOWER) as follower:
        navigator = MapNavigator(probe)
        probe.wait_for(lambda: navigator.odometry, 30, 'odometry')
        # both runs start from the robot's heading: the follower has had a second of
        # map -> odom after its action server came up (a goal before its first one starts
        # from the path's own first direction, 0.11 rad from the robot's here, and such
        # runs were 1-4 cm apart in the distance to the plan)
        assert navigator.client.wait_for_server(timeout_sec=30.0), 'follow_path'
        published = navigator.published
        probe.wait_for(lambda: navigator.published > published + 20, 30, 'map -> odom')
        start = time.monotonic()
        future = navigator.ending(navigator.send(planners.path_msg(poses)))
        while not future.done():
            due = time.monotonic() + (every if replan else 120.0)
            probe.wait_for(lambda: future.done() or time.monotonic() > due, 130, 'the result')
            if not future.done():
                with probe.lock:
                    here = navigator.robot()
                future = navigator.ending(navigator.send(planners.path_msg(replan(here))))
        seconds = time.monotonic() - start
        assert follower.stop() == 0
        with probe.lock:
            return future.result().result, seconds, np.array(navigator.poses)


def errors(plan, driven):
    """Return (max, RMS) of the heading's error (rad) and the distance to the plan (m)."""
    along = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(plan, axis=0).T))))
    nearest = np.array([np.argmin(np.hypot(plan[:, 0] - x, plan[:, 1] - y))
                        for x, y, *_ in driven])
    inside = (along[nearest] > ENDS) & (along[nearest] < along[-1] - ENDS)
    moving = driven[(np.abs(driven[:, 3]) > MOVING) & inside]
    heading = np.array([wrap_angle(yaw - planners.tangent_at(plan, x, y))
                        for x, y, yaw, _ in moving])
    off = np.array([planners.distance_to(plan, x, y) for x, y, *_ in moving])
    return (float(np.max(np.abs(heading))), float(np.sqrt(np.mean(heading ** 2))),
            float(np.max(off)), float(np.sqrt(np.mean(off ** 2))))


def test_a_navfn_plan_is_driven_as_close_as_the_same_plan_with_tangent_orientations():
    costmap = planners.Costmap((80, 70), 0.05, (-1.0, -1.5), [(0.9, -1.5, 1.3, 0.3)],
                               radius=1.5, scaling=3.0)
    navfn = planners.navfn(costmap, (0.0, 0.0), (2.2, -0.5), 0.0)  # 4.8 m round the wall
    plan = np.array([p[:2] for p in navfn])
    heading = planners.tangent_at(plan, 0.0, 0.0, span=0.2)  # about 90 degrees off map's x
    measured = {}
    for name, poses in (('tangents', planners.with_tangents(navfn)), ('identity', navfn)):
        result, _, driven = drive(poses, heading)
        assert result.error_code == FollowPath.Result.NONE, (name, result.error_msg)
        end = driven[-1]
        assert math.dist(end[:2], plan[-1]) < 0.05 + 0.02 and abs(wrap_angle(end[2])) < 0.1
        measured[name] = errors(plan, driven)
    print({name: tuple(round(value, 4) for value in values)
           for name, values in measured.items()})
    for value, reference, slack in zip(measured['identity'], measured['tangents'],
                                       (0.02, 0.01, 0.005, 0.002)):
        # run to run, either orientations (3 runs each): the distance within 15 %, the
        # heading within 0.025 rad (max) and 0.005 rad (RMS): the timing of odometry, commands
        assert value <= 1.2 * reference + slack, measured


def test_one_pose_at_the_robot_turns_it_in_place_and_ends_none():
    with Probe() as probe, NodeProcess('unicycle_simulator', *robot_at(0.0)), \
            NodeProcess('path_follower', *FOLLOWER) as follower:
        navigator = MapNavigator(probe)
        probe.wait_for(lambda: navigator.odometry and navigator.poses, 30, 'odometry')
        x, y, *_ = navigator.poses[-1]
        result = navigator.result(navigator.send(planners.path_msg([(x, y, 1.5)])), 60)
        assert result.error_code == FollowPath.Result.NONE, result.error_msg
        driven = np.array(navigator.poses)
        assert abs(wrap_angle(driven[-1, 2] - 1.5)) < 0.1  # yaw_goal_tolerance
        odom = np.array([(m.pose.pose.position.x, m.pose.pose.position.y)
                         for m in navigator.odometry])
        assert np.max(np.hypot(*(odom - odom[0]).T)) < 0.01  # it stays where it was
        assert max(c.angular.z for c in navigator.commands) > 0.5  # turned, at speed
        assert follower.stop() == 0


def test_navfn_replanned_from_the_robot_once_a_second_is_driven_as_one_plan():
    """
    Nav2's default inflation (0.55 m, scaling 3) round a wall: NavFn's kinks at its edge.

    Replanned once a second from where the robot is (each goal replacing the last), the
    run takes as long as the one-plan run and keeps as close to the first plan. Measured
    (twice, to the goal's NONE): one plan 15.2 s and 3.2 cm, replanned 15.7 s and 2.4 /
    4.3 cm; the bounds are that spread (the replans' phase against the corners) with a
    margin. The core's copy of this loop (test_wait_for_robot): 12.8 s, 4.2 cm both ways.
    """
    costmap = planners.Costmap((100, 80), 0.05, (-1.0, -1.0), [(1.0, -1.0, 1.6, 1.0)])
    goal, yaw = (3.0, 0.2), 0.5
    first = planners.navfn(costmap, (0.0, 0.0), goal, yaw)
    plan = np.array([p[:2] for p in first])
    heading = planners.tangent_at(plan, 0.0, 0.0)

    def again(here):
        return planners.navfn(costmap, here, goal, yaw)
    runs = {}
    for name, replan in (('one plan', None), ('replanned', again)):
        result, seconds, driven = drive(first, heading, replan)
        assert result.error_code == FollowPath.Result.NONE, (name, result.error_msg)
        off = max(planners.distance_to(plan, x, y) for x, y, *_ in driven)
        runs[name] = (seconds, off)
    print({name: tuple(round(v, 3) for v in values) for name, values in runs.items()})
    assert runs['one plan'][1] < 0.05 + 0.02  # path_tolerance, and the tracking's 2 cm
    assert runs['replanned'][0] <= 1.15 * runs['one plan'][0]
    assert runs['replanned'][1] <= runs['one plan'][1] + 0.03
