# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Paths as Nav2's stock planners publish them, read and timed (read_path, the plan timings).

The paths come from :mod:`planner_paths` (NavFn, Smac 2D, Theta*, Smac
Hybrid-A* / State Lattice, each as its code builds them); the map: 5 x 4 m
at 5 cm, a wall to go round. Checked: headings along the path, never turned
toward the map's x by an identity orientation; the end at the goal's yaw;
cusps and reversing segments; repeated points; one pose a turn in place.
The bounds are the path tolerance and the limits.
"""

from dataclasses import replace
from functools import lru_cache
import math

import numpy as np
import planner_paths as planners
import pytest

from unicycle_tracking.core.geometry.se2 import Pose, wrap_angle
from unicycle_tracking.core.trajectory.path_timing import MotionLimits
from unicycle_tracking.core.trajectory.smooth_timing import ALIGNED, takeover
from unicycle_tracking.core.trajectory.timeline import PlanTiming
from unicycle_tracking.nodes.path_follower import _end_pose
from unicycle_tracking.ros.conversions import read_path

LIMITS = MotionLimits(0.45, 0.9, 0.9, 1.8)  # path_follower's: 90 % of its default limits
TOLERANCE = 0.01  # path_tolerance
START, GOAL, GOAL_YAW = (0.0, 0.0), (3.0, 0.2), 0.5
THETA_STAR = [(0.025, 0.025), (0.975, 1.575), (1.825, 1.575), (3.025, 0.225)]
# Smac Hybrid-A* with reversing (Reeds-Shepp), as into a parallel spot: forward, cusp,
# backing up an S (arcs of r 0.8 m), cusp, forward; 2.5 cm between poses
MANOEUVRE = [(1.0, 0.0, 1), (0.5, -1.25, -1), (0.5, 1.25, -1), (0.4, 0.0, 1)]
STEPS = [direction for length, _, direction in MANOEUVRE for _ in range(round(length / 0.025))]


@lru_cache(maxsize=None)
def costmap():
    return planners.Costmap((100, 80), 0.05, (-1.0, -1.0), [(1.0, -1.0, 1.6, 1.0)])


@lru_cache(maxsize=None)
def navfn():
    return tuple(planners.navfn(costmap(), START, GOAL, GOAL_YAW))


def timed(poses, reversing=False, mode='smooth', robot=None):
    """Return the waypoints read and the reference of a plan (from rest, robot's heading)."""
    waypoints = read_path(planners.path_msg(poses), 'map', reversing)
    if robot is not None:  # path_follower's from_the_robot
        waypoints = replace(waypoints, start_heading=robot)
    return waypoints, PlanTiming(LIMITS, 0.9, TOLERANCE, mode).timed(waypoints)


def sampled(reference, dt=0.01):
    t = np.arange(0.0, reference.period + dt, dt)
    return t, reference.pose(t), reference.control_input(t)


def positions(poses):
    return np.array([p[:2] for p in poses])


def within_tolerance(poses, reference):
    _, pose, _ = sampled(reference, 0.05)
    points = positions(poses)
    return max(planners.distance_to(points, x, y) for x, y in zip(pose.x, pose.y))


def test_navfn_leaves_the_identity_on_all_but_the_last_pose_and_it_is_not_a_heading():
    poses = navfn()
    assert all(yaw is None for *_, yaw in poses[:-1]) and poses[-1][2] == GOAL_YAW
    waypoints, reference = timed(poses, reversing=True)
    assert waypoints.start_heading is None and waypoints.backward is None
    assert waypoints.end_heading == pytest.approx(GOAL_YAW, abs=1e-12)
    # NavFn goes up round the wall: its start is ~ 90 degrees from the map's x, and the
    # reference starts along it, not toward the map's x (what the identity would say)
    start = planners.tangent_at(positions(poses), *START)
    first = reference.pose(0.0).theta
    assert abs(wrap_angle(start - 0.0)) > 1.0
    assert abs(wrap_angle(first - start)) < 0.15  # the first chord within the tolerance
    t, pose, u = sampled(reference)
    assert u.v[1] > 0.0  # it drives at once: no turn in place first
    moving = u.v > 0.05
    tangent = np.array([planners.tangent_at(positions(poses), x, y)
                        for x, y in zip(pose.x[moving][::10], pose.y[moving][::10])])
    # NavFn's kinks (grid moves, up to 50 degrees) are followed within the tolerance
    assert np.median(np.abs(wrap_angle(pose.theta[moving][::10] - tangent))) < 0.05
    assert within_tolerance(poses, reference) <= TOLERANCE + 1e-9
    end = reference.pose(reference.period + 1.0)
    assert (end.x, end.y) == pytest.approx(GOAL, abs=1e-9)
    assert wrap_angle(end.theta - GOAL_YAW) == pytest.approx(0.0, abs=1e-9)


def test_the_same_navfn_plan_with_tangent_orientations_is_driven_the_same_from_the_robot():
    """From the robot's heading (path_follower) the identity and the tangents are one plan."""
    poses = navfn()
    robot = planners.tangent_at(positions(poses), *START)
    _, identity = timed(poses, robot=robot)
    _, tangents = timed(planners.with_tangents(poses), robot=robot)
    t = np.arange(0.0, identity.period, 0.01)
    assert identity.period == tangents.period
    assert np.array_equal(identity.pose(t).theta, tangents.pose(t).theta)


@pytest.mark.parametrize('smooth', [True, False])
def test_smac_2d_with_and_without_its_smoother(smooth):
    """Smoothed: the tangents on every pose but the last (carried); else the identity."""
    poses = planners.smac_2d(costmap(), START, GOAL, GOAL_YAW, smooth=smooth)
    waypoints, reference = timed(poses, reversing=True)
    if smooth:
        assert waypoints.start_heading == pytest.approx(poses[0][2], abs=1e-12)
        assert not np.any(waypoints.backward)  # the orientations go along: all forward
    else:
        assert waypoints.start_heading is None and waypoints.backward is None
    _, _, u = sampled(reference)
    assert np.min(u.v) >= 0.0
    assert within_tolerance(poses, reference) <= TOLERANCE + 1e-9
    end = reference.pose(reference.period + 1.0)
    assert (end.x, end.y) == pytest.approx(poses[-1][:2], abs=1e-9)  # Smac's: the goal cell
    assert wrap_angle(end.theta - GOAL_YAW) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('mode', ['smooth', 'stop'])
def test_theta_star_straights_are_driven_on_their_direction_through_each_vertex(mode):
    poses = planners.theta_star(THETA_STAR, GOAL_YAW)
    waypoints, reference = timed(poses, mode=mode)
    assert waypoints.start_heading is None and len(waypoints.points) == len(poses)
    t, pose, u = sampled(reference, 0.005)
    for a, b in zip(THETA_STAR[:-1], THETA_STAR[1:]):
        # the reference passes each vertex within the tolerance
        assert np.min(np.hypot(pose.x - a[0], pose.y - a[1])) <= TOLERANCE
        # mid-straight the heading is the straight's direction
        middle = np.argmin(np.hypot(pose.x - (a[0] + b[0]) / 2, pose.y - (a[1] + b[1]) / 2))
        assert wrap_angle(pose.theta[middle] - math.atan2(b[1] - a[1], b[0] - a[0])) == (
            pytest.approx(0.0, abs=1e-9))
    assert within_tolerance(poses, reference) <= TOLERANCE + 1e-9
    end = reference.pose(reference.period + 1.0)  # Theta* ends short of its last vertex
    assert (end.x, end.y) == pytest.approx(poses[-1][:2], abs=1e-9)
    assert wrap_angle(end.theta - GOAL_YAW) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('smoothed', [False, True])
@pytest.mark.parametrize('mode', ['smooth', 'stop'])
def test_a_reversing_segment_is_backed_up_where_reversing_is_allowed(smoothed, mode):
    """Smac Hybrid-A* with reversing: the orientation against the travel is backed up."""
    poses = planners.hybrid((0.0, 0.0, 0.0), MANOEUVRE, smoothed=smoothed)
    waypoints, reference = timed(poses, reversing=True, mode=mode)
    assert waypoints.backward.tolist() == [step < 0 for step in STEPS]
    t, pose, u = sampled(reference, 0.005)
    assert np.min(u.v) < -0.1 and np.max(u.v) > 0.1
    # the heading is the vehicle's (the pose's orientation) all along, forward or backing up
    # (the stop timing's chords: within acos(1 - tolerance / r) = 0.16 rad of it, r 0.8 m);
    # a pose is looked for among those reached the way the reference moves (they overlap)
    points, steps = positions(poses)[1:], np.array(STEPS)
    for k in np.flatnonzero(np.abs(u.v) > 0.05)[::20]:
        mine = np.flatnonzero(steps == np.sign(u.v[k]))
        nearest = mine[np.argmin(np.hypot(*(points[mine] - [pose.x[k], pose.y[k]]).T))]
        assert abs(wrap_angle(pose.theta[k] - poses[nearest + 1][2])) < 0.2
    if mode == 'smooth':  # at each cusp a stop, and hardly a turn: the heading is continuous
        turned = np.sum(np.abs(u.omega[u.v == 0.0])) * 0.005
        assert turned < 0.1
    assert within_tolerance(poses, reference) <= TOLERANCE + 1e-9
    end = reference.pose(reference.period + 1.0)
    assert (end.x, end.y, wrap_angle(end.theta - poses[-1][2])) == pytest.approx(
        (*poses[-1][:2], 0.0), abs=1e-9)


def test_without_reversing_a_reversing_segment_is_driven_forward_turning_at_its_cusps():
    """allow_reversing false: forward all the way, a turn in place at each cusp, the goal yaw."""
    poses = planners.hybrid((0.0, 0.0, 0.0), MANOEUVRE)
    waypoints, reference = timed(poses, reversing=False)
    assert waypoints.backward is None
    t, pose, u = sampled(reference, 0.005)
    assert np.min(u.v) >= 0.0
    turned = np.sum(np.abs(u.omega[u.v == 0.0])) * 0.005
    assert turned == pytest.approx(2 * math.pi, abs=0.3)  # turned round at both cusps
    end = reference.pose(reference.period + 1.0)
    assert (end.x, end.y, wrap_angle(end.theta - poses[-1][2])) == pytest.approx(
        (*poses[-1][:2], 0.0), abs=1e-9)


def test_a_replan_while_backing_up_takes_over_at_speed_and_goes_on_backing_up():
    """
    At its speed, slowing only where its join turns, then on at the plan's speed.

    The join's turn onto the arc (r 0.8 m) is rounded tighter than the arc, and taken at
    the speed its step of curvature allows (STEP_LAG, smooth_timing).
    """
    poses = planners.hybrid((0.0, 0.0, 0.0), MANOEUVRE)
    waypoints, reference = timed(poses, reversing=True)
    t, _, u = sampled(reference)
    k = int(np.flatnonzero(u.v <= 0.9 * np.min(u.v))[0])  # speeding up backwards
    here, speed = reference.pose(t[k]), float(u.v[k])
    points = waypoints.points
    nearest = int(np.argmin(np.hypot(*(points - [here.x, here.y]).T)))
    again = takeover(here, speed, points[nearest:], LIMITS, 0.9, waypoints.end_heading,
                     TOLERANCE, waypoints.backward[nearest:])
    assert float(again.control_input(0.0).v) == pytest.approx(speed, abs=1e-9)
    assert again.pose(0.0) == pytest.approx(tuple(here), abs=1e-9)
    assert np.all(again.control_input(np.arange(0.0, 1.5, 0.005)).v < 0.0)  # on backing up
    after = again.control_input(np.arange(0.5, 1.5, 0.005)).v
    assert float(np.min(after)) == pytest.approx(-LIMITS.max_linear_speed)  # the plan's again


def test_repeated_points_are_dropped_and_an_in_place_turn_of_state_lattice_is_kept():
    """Check NavFn's two equal last poses, State Lattice's turn in place (one position)."""
    poses = list(navfn())
    doubled = poses + [poses[-1]]
    waypoints, reference = timed(doubled)
    assert len(waypoints.points) == len(set(map(tuple, waypoints.points.tolist())))
    assert (reference.pose(reference.period + 1.0).x, reference.pose(reference.period).y) == (
        pytest.approx(GOAL, abs=1e-9))
    lattice = planners.hybrid((0.0, 0.0, 0.0), [(0.5, 0.0, 1)]) + [
        (0.5, 0.0, 0.4), (0.5, 0.0, 0.8), (0.5, 0.0, math.pi / 2)] + planners.hybrid(
        (0.5, 0.0, math.pi / 2), [(0.5, 0.0, 1)])[1:]
    waypoints, reference = timed(lattice, reversing=True)
    assert not np.any(waypoints.backward)  # arriving at 0, leaving at pi/2: both forward
    assert within_tolerance(lattice, reference) <= TOLERANCE + 1e-9


@pytest.mark.parametrize('mode', ['smooth', 'stop'])
@pytest.mark.parametrize('copies', [1, 3])
def test_one_pose_is_a_turn_in_place_to_its_yaw(mode, copies):
    """Check the plan of NavFn (and Theta*, Smac) when start and goal share x, y."""
    waypoints, reference = timed([(0.4, -0.2, 2.0)] * copies, mode=mode, robot=-0.5)
    assert waypoints.points.tolist() == [[0.4, -0.2]]
    assert _end_pose(waypoints) == pytest.approx((0.4, -0.2, 2.0), abs=1e-12)
    t, pose, u = sampled(reference)
    assert np.max(np.abs(u.v)) == 0.0 and np.max(np.abs(u.omega)) > 0.5
    assert np.all(pose.x == 0.4) and np.all(pose.y == -0.2)
    assert wrap_angle(pose.theta[0] + 0.5) == pytest.approx(0.0, abs=1e-9)
    end = reference.pose(reference.period + 1.0)
    assert wrap_angle(end.theta - 2.0) == pytest.approx(0.0, abs=1e-9)
    assert np.max(np.abs(u.omega)) <= LIMITS.max_angular_speed + 1e-12


def test_one_pose_while_moving_brakes_and_turns_to_its_yaw():
    """A replan answered with one pose at the robot (Theta*, Smac: start and goal one cell)."""
    here = Pose(1.0, 0.0, 0.0)
    reference = takeover(here, 0.3, np.array([[1.0, 0.0]]), LIMITS, 0.9, 1.0, TOLERANCE)
    end = reference.pose(reference.period + 1.0)
    stop = 0.3 ** 2 / (2 * LIMITS.max_linear_acceleration)
    assert (end.x, end.y) == pytest.approx((1.0 + stop, 0.0), abs=1e-3)
    assert wrap_angle(end.theta - 1.0) == pytest.approx(0.0, abs=1e-9)
    assert float(reference.control_input(0.0).v) == pytest.approx(0.3, abs=1e-9)


def test_a_pose_without_a_usable_orientation_at_one_point_is_refused():
    from unicycle_tracking.ros.conversions import BadMessage
    msg = planners.path_msg([(0.0, 0.0, 1.0)])
    msg.poses[0].pose.orientation.z = msg.poses[0].pose.orientation.w = 0.0
    with pytest.raises(BadMessage, match='usable orientation'):
        read_path(msg, 'map')


@pytest.mark.parametrize('offset, turns', [(0.0, False), (0.5 * ALIGNED, False), (0.3, True)])
def test_a_robot_facing_along_the_path_starts_without_a_turn_in_place(offset, turns):
    poses = planners.theta_star(THETA_STAR, GOAL_YAW)
    first = math.atan2(THETA_STAR[1][1] - THETA_STAR[0][1], THETA_STAR[1][0] - THETA_STAR[0][0])
    _, reference = timed(poses, robot=first + offset)
    t, pose, u = sampled(reference, 0.005)
    assert (u.v[1] == 0.0) == turns
    assert wrap_angle(pose.theta[0] - first - offset) == pytest.approx(0.0, abs=1e-9)
    assert within_tolerance(poses, reference) <= TOLERANCE + 1e-9


def test_what_is_left_of_a_path_keeps_its_reversing_segments():
    poses = planners.hybrid((0.0, 0.0, 0.0), MANOEUVRE)
    waypoints = read_path(planners.path_msg(poses), 'map', True)
    k = int(np.flatnonzero(waypoints.backward)[5])  # a robot on the reversing segment
    x, y = waypoints.points[k] + 0.4 * (waypoints.points[k + 1] - waypoints.points[k])
    rest = waypoints.rest_from(Pose(x, y, poses[k][2]))
    assert rest.backward.tolist() == [True] + waypoints.backward[k + 1:].tolist()
    assert _end_pose(rest) == pytest.approx(_end_pose(waypoints))
