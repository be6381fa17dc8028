# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The reference waits for a robot slowed downstream or by its own base, in the core.

path_follower's decisions without ROS: a :class:`ReferenceTimeline` timing a
planner-like curve (line, quarter circle of 1.5 m, line) with the wait rule,
a :class:`CommandGate` with RAMSETE answering 50 Hz odometry, and a unicycle
that realises the commands 40 ms late, scaled as a collision monitor's
slowdown zone scales them (0.3 for 5 s from the arc's entry; 0 for a stop
zone) or as a base whose wheels turn slower than commanded (v and Omega
alike). The cross-track error -- the robot's distance from the path, until it
is within the goal tolerance of the end, where the goal checker takes over --
stays within 1 cm of the unslowed run's, the robot never outruns the plan's
speed limit, and it arrives within the tolerance; also with a replan about
once a second (Nav2's default), the rest of the path from the robot.
"""

import math

import numpy as np
from plan_shapes import cross_track, curve
import planner_paths as planners
import pytest

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.loop.gate import CommandGate, Publish
from unicycle_tracking.core.loop.loop_config import (
    build_loop, default_values, gate_config, tracking_config)
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
from unicycle_tracking.core.trajectory.time_scaling import TimeScaling
from unicycle_tracking.core.trajectory.timeline import PlanTiming, ReferenceTimeline, WaitRule
from unicycle_tracking.ros.conversions import read_path

MS = 1_000_000
STEP_MS = 10  # the simulation's step: commands are held over it, integrated exactly
ODOMETRY_MS, TICK_MS, LATENCY_MS = 20, 50, 40  # 50 Hz odometry, 20 Hz controller_frequency
TOLERANCE = 0.05  # xy_goal_tolerance
MAX_SPEED = 0.5
# path_follower's: max speeds and accelerations, the plan at 0.9 of them, its sample grid
LIMITS = {'controller': 'ramsete', 'max_linear_speed': MAX_SPEED, 'max_angular_speed': 1.0,
          'max_linear_acceleration': 1.0, 'max_linear_deceleration': 1.0,
          'max_angular_acceleration': 2.0, 'wait_for_reference': False}
PLANS = PlanTiming(MotionLimits(0.45, 0.9, 0.9, 1.8), 0.9, 0.01)
PERIOD_NS, LOOKAHEAD_NS, RAMP = 10 * MS, 100 * MS, 0.5


def along_the_curve(robot):
    """Return the curve's waypoints (from the robot on, a robot given: a replan)."""
    plan = Waypoints(np.array(curve()), 0.0, None)
    return plan if robot is None else plan.rest_from(robot)


def drive(scale=lambda t, x: 1.0, wheels=1.0, wait=WaitRule(), replan_ms=None,
          plan=along_the_curve, plans=PLANS):
    """
    Drive a plan from rest; return (largest cross-track m, miss m, fastest m/s, time s).

    ``scale(t, x)`` scales each command as it leaves the controller (downstream);
    ``wheels`` is the share of every command the base realises; every ``replan_ms``
    a new plan arrives, ``plan(robot)``: the rest of the path from the robot (as a
    planner plans from the robot's pose: Nav2's default is once a second); the
    first is ``plan(None)``, the robot at its start and heading. The cross-track
    error is measured from the first plan.
    """
    first = plan(None)
    points = first.points
    robot = Pose(*points[0], first.start_heading)
    gate = CommandGate(build_loop(tracking_config({**default_values(), **LIMITS})),
                       gate_config(tracking_config({**default_values(), **LIMITS}), False))
    gate.activate()
    line = ReferenceTimeline(None, SampleGrid(PERIOD_NS, LOOKAHEAD_NS), TimeScaling(RAMP),
                             plans=plans, wait=wait)
    line.resume(0)
    line.new_plan(first)
    command, in_flight = (0.0, 0.0), []
    worst, fastest = 0.0, 0.0
    for ms in range(0, 120_000, STEP_MS):
        t, now = ms * 1e-3, ms * MS
        while in_flight and in_flight[0][0] <= ms:
            command = in_flight.pop(0)[1]
        if ms % ODOMETRY_MS == 0:
            for event in gate.on_odometry(t, now, robot, t, now):
                if isinstance(event, Publish):
                    share = scale(t, robot.x)
                    in_flight.append((ms + LATENCY_MS, (share * event.command.v,
                                                        share * event.command.omega)))
                    fastest = max(fastest, abs(event.command.v))
        if replan_ms and ms % replan_ms == 0 and ms > 0:
            line.new_plan(plan(robot))
        if ms % TICK_MS == 0:
            line.on_odometry(gate.latest.stamp_ns, gate.latest.pose)
            for sample in line.window(now, t):
                gate.on_reference(ReferenceSample(sample.stamp_ns * 1e-9, sample.pose,
                                                  sample.control_input, sample.waiting), t)
            miss = math.dist((robot.x, robot.y), points[-1])
            if miss < TOLERANCE:
                return worst, miss, fastest, t
            if line.arrived(now) and not gate.moving:  # path_follower's start from the robot
                line.restart(first.rest_from(robot))
                gate.loop.references.clear()
        worst = max(worst, cross_track(points, np.array([robot.x, robot.y])))
        v, omega = (wheels * c for c in command)
        robot = se2.plus(robot, (omega * STEP_MS * 1e-3, v * STEP_MS * 1e-3, 0.0))
    raise AssertionError(f'not arrived in 120 s: {robot}')


def zone(share, seconds=5.0, entry=1.5):
    """Return a downstream scale: ``share`` for ``seconds`` from the robot's x past ``entry``."""
    since = []

    def scale(t, x):
        if not since and x > entry:
            since.append(t)
        return share if since and t < since[0] + seconds else 1.0
    return scale


CASES = {  # what each slowed run drives with (made afresh: a zone remembers its entry)
    'slowdown zone 0.3': lambda: {'scale': zone(0.3)},
    'stop zone': lambda: {'scale': zone(0.0)},
    'wheels 0.5': lambda: {'wheels': 0.5},
    'wheels 0.3': lambda: {'wheels': 0.3},
}
# replans about once a second (Nav2's default), their phase against the curve varied: a
# replan of the path followed is kept (ReferenceTimeline.follows), so each slowed run keeps
# within 1 cm of the unslowed run replanned alike
REPLANS = (None, 950, 1000, 1050)


@pytest.fixture(scope='module')
def unslowed():
    return {replan_ms: drive(replan_ms=replan_ms) for replan_ms in REPLANS}


@pytest.mark.parametrize('case, replan_ms', [(case, replan_ms) for case in CASES
                                             for replan_ms in (None, 1000)]
                         + [('slowdown zone 0.3', 950), ('slowdown zone 0.3', 1050)])
def test_a_slowed_robot_keeps_to_the_path_as_an_unslowed_one(case, replan_ms, unslowed):
    worst, miss, fastest, t = drive(replan_ms=replan_ms, **CASES[case]())
    alike = unslowed[replan_ms]
    assert worst <= alike[0] + 0.01, (worst, alike[0])
    assert miss < TOLERANCE and fastest <= MAX_SPEED
    assert t > alike[3]  # slowed, it took longer: nothing was made up by a sprint


def test_a_replan_of_the_path_followed_changes_nothing(unslowed):
    """Replanned about once a second from the robot: the run of one plan, to float rounding."""
    for replan_ms in REPLANS[1:]:
        assert unslowed[replan_ms][0] == pytest.approx(unslowed[None][0], abs=1e-9)


def test_the_wait_asks_the_plans_speed_where_a_reference_scaled_with_it_would_not():
    """
    Without the wait, the robot chases the clock's reference across the curve.

    The same slowdown zone with a wait rule that never slows the pose (near
    and far beyond any lag here) cuts the corner by several times the 1 cm.
    """
    never = WaitRule(near=10.0, far=20.0)
    worst, _, _, _ = drive(scale=zone(0.3), wait=never)
    assert worst > drive(scale=zone(0.3))[0] + 0.03


# NavFn (Jazzy's default planner) round a wall, replanned from the robot as bt_navigator's
# default tree does, under path_follower's default path_tolerance (a cell of the costmap)
WALL = planners.Costmap((100, 80), 0.05, (-1.0, -1.0), [(1.0, -1.0, 1.6, 1.0)])
GOAL, GOAL_YAW = (3.0, 0.2), 0.5
NAVFN_PLANS = PlanTiming(PLANS.limits, PLANS.lateral_acceleration, 0.05)


def navfn(robot):
    """Return NavFn's plan from the robot (the start first) as path_follower reads it."""
    start = (0.0, 0.0) if robot is None else (robot.x, robot.y)
    poses = planners.navfn(WALL, start, GOAL, GOAL_YAW)
    waypoints = read_path(planners.path_msg(poses), 'map', False)
    if robot is None:  # a robot facing along the path's start (path_follower's from_the_robot)
        heading = planners.tangent_at(np.array([p[:2] for p in poses]), *start)
        return Waypoints(waypoints.points, heading, waypoints.end_heading)
    return waypoints


@pytest.fixture(scope='module')
def navfn_once():
    return drive(plan=navfn, plans=NAVFN_PLANS)


def test_a_grid_planners_path_is_driven_at_speed_within_the_tolerance(navfn_once):
    """
    The kinks of NavFn's path (grid moves of 30-50 degrees a few cm apart) are simplified away.

    Rounded one by one they took 2.5 times as long as the path's length at the plan's
    speed (a crawl at 2-5 cm/s) and put the robot 12 cm off the plan at its corners.
    """
    worst, miss, _, t = navfn_once
    points = navfn(None).points
    length = float(np.sum(np.hypot(*np.diff(points, axis=0).T)))
    assert miss < TOLERANCE
    assert t < 1.5 * length / PLANS.limits.max_linear_speed
    assert worst < NAVFN_PLANS.tolerance


@pytest.mark.parametrize('replan_ms', [950, 1000, 1050])
def test_a_grid_planner_replanning_from_the_robot_once_a_second_costs_nothing(
        navfn_once, replan_ms):
    """Each replan is NavFn's from the robot's cell; the run is the one-plan run's."""
    worst, miss, _, t = drive(plan=navfn, plans=NAVFN_PLANS, replan_ms=replan_ms)
    assert miss < TOLERANCE
    assert worst <= navfn_once[0] + 0.01 and t <= 1.1 * navfn_once[3]
