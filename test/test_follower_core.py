# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The core decisions behind path_follower's goals: waiting for the robot, TF age, endings."""

import math

import numpy as np
import pytest

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.limits import ZERO
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.gate import CommandGate, GateConfig, Publish
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.loop.tracking import TrackingLoop
from unicycle_tracking.core.loop.transform_watch import TransformWatch
from unicycle_tracking.core.trajectory.time_scaling import TimeScaling
from unicycle_tracking.core.trajectory.timeline import WaitRule

MS = 1_000_000


def test_the_wait_rule_is_full_rate_near_the_reference_and_the_floor_far_behind_it():
    rule = WaitRule(near=0.03, far=0.06, floor=0.05)
    assert rule.rate(-1.0) == rule.rate(0.0) == rule.rate(0.03) == 1.0  # ahead, near
    assert rule.rate(0.045) == pytest.approx(0.525, abs=1e-12)  # half way: (1 + 0.05) / 2
    assert rule.rate(0.06) == rule.rate(5.0) == 0.05


def test_a_cap_ramps_the_rate_to_it_and_a_hold_wins_over_it():
    scaling = TimeScaling(ramp=0.5)
    scaling.cap('robot behind', 0.4)
    tau, rate, _ = scaling.at(0.3)  # 1 -> 0.4 takes 0.6 * 0.5 = 0.3 s, s linear: tau = 0.3 * 0.7
    assert rate == pytest.approx(0.4, abs=1e-12) and tau == pytest.approx(0.21, abs=1e-12)
    scaling.hold('stop service')
    assert scaling.target == 0.0 and scaling.holds == {'stop service'}
    scaling.release('stop service')
    assert scaling.target == 0.4
    scaling.release('robot behind')
    assert scaling.target == 1.0
    with pytest.raises(ValueError):
        scaling.cap('x', 1.5)


def test_a_transform_may_be_one_period_plus_the_tolerance_old():
    watch = TransformWatch(tolerance=0.1, first_wait=1.0)
    assert watch.age_error(0, 10**12) is None  # static
    # the first one: the period is unknown, first_wait stands in
    assert watch.age_error(1000 * MS, 2000 * MS) is None
    assert watch.age_error(1000 * MS, 2101 * MS) is not None
    for k in range(1, 6):  # on time at 5 Hz
        assert watch.age_error((1000 + 200 * k) * MS, (1000 + 200 * k + 5) * MS) is None
    assert watch.allowed_age() == pytest.approx(0.3, abs=1e-12)
    last = 2000 * MS
    assert watch.age_error(last, last + 299 * MS) is None  # the next one is due, not late yet
    assert 'old' in watch.age_error(last, last + 301 * MS)  # none came: stale


def loop():
    return TrackingLoop(make_controller('kanayama'))


def test_a_path_ending_sends_a_zero_at_once_and_idle_zeros_in_all_then_silence():
    gate = CommandGate(loop(), GateConfig(idle_zeros=3))
    for k in range(5):
        gate.on_reference(ReferenceSample(0.1 * k, Pose(0.1 * k, 0.0, 0.0),
                                          UnicycleInput(0.0, 1.0)), 0.0)
    events = gate.on_odometry(0.2, 200 * MS, Pose(0.2, 0.0, 0.0), 0.0)
    assert [e for e in events if isinstance(e, Publish)][0].command != ZERO
    ended = gate.end_reference(250 * MS)
    assert [e.command for e in ended] == [ZERO]
    later = []
    for k in range(3, 10):
        events = gate.on_odometry(0.1 * k, k * 100 * MS, Pose(0.1 * k, 0.0, 0.0), 0.0)
        later += [e.command for e in events if isinstance(e, Publish)]
    assert later == [ZERO, ZERO]  # three zeros in all, then cmd_vel is free


def test_inverting_a_pose_undoes_it():
    a = Pose(1.0, -2.0, 2.5)
    b = se2.compose_poses(se2.invert_pose(a), se2.compose_poses(a, Pose(0.3, 0.4, -1.0)))
    assert max(abs(u - v) for u, v in zip(b, (0.3, 0.4, -1.0))) < 1e-12
    assert math.isclose(se2.invert_pose(Pose(0.0, 0.0, 0.0)).theta, 0.0, abs_tol=0.0)


def test_the_timeline_slows_its_reference_for_a_robot_held_back_and_runs_on_when_it_follows():
    from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
    from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
    from unicycle_tracking.core.trajectory.timeline import PlanTiming, ReferenceTimeline
    plans = PlanTiming(MotionLimits(0.5, 0.5, 1.0, 1.0))
    line = ReferenceTimeline(None, SampleGrid(10 * MS, 100 * MS), TimeScaling(0.5),
                             plans=plans, wait=WaitRule())
    line.resume(0)
    line.new_plan(Waypoints(np.array([[0.0, 0.0], [20.0, 0.0]])))
    now = 0
    for _ in range(600):  # 6 s: the robot within a lookahead (4.5 cm) of the reference
        samples = line.due(now, now * 1e-9)
        if samples:
            line.on_odometry(now, samples[0].pose)
        now += 10 * MS
    assert line.scaling.rate == 1.0
    for _ in range(300):  # 3 s held where it stands: the pose creeps, the input is the plan's
        line.on_odometry(now, Pose(2.0, 0.0, 0.0))
        samples = line.due(now, now * 1e-9)
        now += 10 * MS
    assert line.scaling.rate == WaitRule().floor and line.scaling.input_rate == 1.0
    standing = samples[-1]
    assert standing.waiting and standing.control_input.v == pytest.approx(0.5, abs=1e-12)
    for _ in range(200):  # 2 s: the robot back with the reference, where it is at each stamp
        line.due(now, now * 1e-9)
        tau = line.scaling.peek(line.grid.time_of(now)).tau
        line.on_odometry(now, Pose(*map(float, line.reference.pose(tau))))
        now += 10 * MS
    assert line.scaling.rate == 1.0 and line.scaling.input_rate == 1.0
    assert not line.due(now, now * 1e-9)[-1].waiting


def test_what_is_left_of_a_path_starts_at_the_robot_and_goes_on_from_the_vertex_ahead():
    from unicycle_tracking.core.trajectory.path_timing import Waypoints
    path = Waypoints(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0]]), None, 1.0)
    rest = path.rest_from(Pose(1.2, 0.1, 0.3))  # nearest vertex (1, 0) is behind: from (2, 0)
    assert rest.points.tolist() == [[1.2, 0.1], [2.0, 0.0], [2.0, 1.0]]
    assert (rest.start_heading, rest.end_heading) == (0.3, 1.0)
    assert path.rest_from(Pose(0.9, 0.0, 0.0)).points.tolist()[1] == [1.0, 0.0]  # ahead


def test_a_restart_drives_from_rest_at_the_robot_and_an_impossible_one_keeps_the_old():
    from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
    from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
    from unicycle_tracking.core.trajectory.timeline import PlanTiming, ReferenceTimeline
    line = ReferenceTimeline(None, SampleGrid(10 * MS, 100 * MS), TimeScaling(0.5),
                             plans=PlanTiming(MotionLimits(0.5, 0.5, 1.0, 1.0)), wait=WaitRule())
    line.resume(0)
    line.new_plan(Waypoints(np.array([[0.0, 0.0], [1.0, 0.0]])))
    for k in range(500):  # 5 s: the reference arrives; the robot stays at 0.8 m
        line.due(k * 10 * MS, 0.0)
        line.on_odometry(k * 10 * MS, Pose(0.8, 0.0, 0.0))
    old = line.reference
    line.restart(Waypoints(np.array([[0.8, 0.0], [1.0, 0.0]]), 0.0))
    first = line.due(5000 * MS, 5.0)[0]
    assert line.reference is not old and line.scaling.target == 1.0  # the wait is over
    assert abs(first.pose.x - 0.8) < 1e-3 and first.control_input.v < 0.05  # at rest there
    with pytest.raises(ValueError):
        line.restart(Waypoints(np.array([[1.0, 0.0], [1.0, 0.0]])))
    assert line.reference is not old  # the restarted one stays


def test_a_speed_limit_slows_the_rest_of_the_reference_and_lifted_it_ramps_back():
    from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
    from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
    from unicycle_tracking.core.trajectory.timeline import PlanTiming, ReferenceTimeline
    limits = MotionLimits(0.5, 0.5, 1.0, 1.0)
    line = ReferenceTimeline(None, SampleGrid(10 * MS, 100 * MS), TimeScaling(0.5),
                             plans=PlanTiming(limits))
    line.resume(0)
    line.new_plan(Waypoints(np.array([[0.0, 0.0], [20.0, 0.0]])))
    sent = {}
    for k in range(1500):  # 15 s of 10 ms ticks; the limit from 4 s to 10 s
        if k == 400:
            line.limit_speed(0.2)
        if k == 1000:
            line.limit_speed(None)
        for sample in line.due(k * 10 * MS, k * 0.01):
            sent[sample.stamp_ns] = sample
    stamps = sorted(sent)
    v = np.array([sent[t].control_input.v for t in stamps])
    t = np.array(stamps) * 1e-9
    assert v[(t > 3.0) & (t < 4.0)].min() == pytest.approx(0.5, abs=1e-9)  # cruising
    # within the ramp (0.5 s) and the samples sent ahead (0.1 s) the limit holds
    limited = (t > 4.0 + 0.5 + 0.1) & (t < 10.0)
    assert v[limited].max() <= 0.2 + 1e-9 and v[limited].min() == pytest.approx(0.2, abs=1e-6)
    # lifted: back to 0.5 no faster than the ramp (1 / 0.5 s of the rate) allows
    assert v[t > 11.0].max() == pytest.approx(0.5, abs=1e-9)
    assert np.diff(v[t > 10.0]).max() <= 0.5 / 0.5 * 0.01 + 1e-9
    y = np.array([sent[s].pose.y for s in stamps])
    assert np.abs(y).max() < 1e-9  # the same path, driven slower
    with pytest.raises(ValueError):
        line.limit_speed(0.0)


def test_a_speed_limit_is_nav2s_percentage_or_absolute_never_above_the_maximum():
    from unicycle_tracking.core.loop.speed_limit import allowed_speed
    assert allowed_speed(0.0, True, 0.5) is None and allowed_speed(0.0, False, 0.5) is None
    assert allowed_speed(40.0, True, 0.5) == pytest.approx(0.2, abs=1e-12)
    assert allowed_speed(0.3, False, 0.5) == 0.3
    assert allowed_speed(150.0, True, 0.5) == 0.5 and allowed_speed(2.0, False, 0.5) == 0.5
    for bad in (math.nan, math.inf, -1.0):
        with pytest.raises(ValueError):
            allowed_speed(bad, False, 0.5)


def test_the_distance_to_goal_is_the_path_length_left_from_the_robot():
    from unicycle_tracking.core.loop.goal_checks import PathLength
    # an L: 2 m along x, then 1 m along y; the robot beside the first leg, then the second
    points = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    length = PathLength(points)
    assert length.left(0.5, 0.2) == pytest.approx(2.5, abs=1e-12)
    assert length.left(2.1, 0.4) == pytest.approx(0.6, abs=1e-12)
    assert length.left(2.0, 1.5) == pytest.approx(0.0, abs=1e-12)  # past the end
    # out 30 m and back 10 cm beside: a robot on the way out, nearer the way back (4 cm
    # against 6), is on the way out: the projection goes on from where it was
    out = [[0.05 * k, 0.0] for k in range(601)]
    length = PathLength(np.array(out + [[x, 0.1] for x, _ in reversed(out)]))
    total = 30.0 + 0.1 + 30.0
    assert length.left(0.0, 0.0) == pytest.approx(total, abs=1e-9)
    assert length.left(1.0, 0.06) == pytest.approx(total - 1.0, abs=1e-9)


@pytest.mark.parametrize('tolerance, ends_at', [(0.0, 1.0), (0.3, 1.3), (-1.0, None)])
def test_failures_in_a_row_are_tolerated_as_nav2s_failure_tolerance(tolerance, ends_at):
    from unicycle_tracking.core.loop.goal_checks import FailureTolerance
    failures = FailureTolerance(tolerance)
    assert not failures.exceeded(0.5, True) or tolerance == 0.0
    assert not failures.exceeded(0.9, False)  # a success starts the count again
    ended = [t for t in np.arange(1.0, 3.0, 0.05) if failures.exceeded(t, True)]
    assert (ended[0] if ended else None) == (None if ends_at is None
                                             else pytest.approx(ends_at, abs=1e-9))
    with pytest.raises(ValueError):
        FailureTolerance(-0.5)


def test_the_timeline_says_when_its_plan_turns_in_place_and_when_it_has_arrived():
    from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
    from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
    from unicycle_tracking.core.trajectory.timeline import PlanTiming, ReferenceTimeline
    line = ReferenceTimeline(None, SampleGrid(10 * MS, 100 * MS), TimeScaling(0.5),
                             plans=PlanTiming(MotionLimits(0.5, 0.5, 1.0, 1.0), mode='stop'))
    line.resume(0)
    line.new_plan(Waypoints(np.array([[0.0, 0.0], [0.0, 1.0]]), 0.0))  # a turn, then 1 m
    turning, arrived, now = [], [], 0
    while now < 10_000 * MS:
        line.due(now, now * 1e-9)
        turning.append(line.turns_in_place(now))
        arrived.append(line.arrived(now))
        now += 10 * MS
    assert turning[1] and not turning[-1]  # it starts with the turn toward +y
    first = arrived.index(True)
    assert not any(arrived[:first]) and all(arrived[first:])
    assert not any(turning[first:])
    assert first * 10 * MS * 1e-9 == pytest.approx(line.reference.period, abs=0.011)


def test_a_plan_is_the_path_followed_only_when_it_keeps_to_the_rest_of_the_reference():
    from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
    from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
    from unicycle_tracking.core.trajectory.timeline import PlanTiming, ReferenceTimeline
    line = ReferenceTimeline(None, SampleGrid(10 * MS, 100 * MS), TimeScaling(0.5),
                             plans=PlanTiming(MotionLimits(0.5, 0.5, 1.0, 1.0)))
    line.resume(0)
    x = np.linspace(0.0, 4.0, 81)
    plan = Waypoints(np.column_stack((x, 0.1 * np.sin(x))))
    line.new_plan(plan)
    for k in range(300):  # 3 s on, about 1 m along
        line.due(k * 10 * MS, 0.0)
    tau = line.scaling.peek(line.grid.time_of(300 * MS)).tau
    robot = line.reference.pose(tau - 0.2)  # the robot a little behind
    again = plan.rest_from(Pose(float(robot.x), float(robot.y) + 0.005, float(robot.theta)))
    assert line.follows(again, tau)  # the planner's path from the robot: the same
    assert line.follows(Waypoints(plan.points[::2]), tau)  # coarser, the same shape
    detour = again.points.copy()
    detour[-20:-15, 1] += 0.05  # 5 cm aside near the end (an obstacle ahead)
    assert not line.follows(Waypoints(detour), tau)
    assert not line.follows(Waypoints(again.points[:-5]), tau)  # another end
    assert not line.follows(Waypoints(again.points, end_heading=1.0), tau)  # another yaw
    shortcut = np.delete(again.points, range(10, 40), axis=0)  # a chord across the bends
    assert not line.follows(Waypoints(shortcut), tau)
    line.new_plan(again)
    assert line.reference is not None and line.grid.start_ns == 0  # kept: not taken over


def test_a_turn_in_place_waits_for_a_robot_that_turns_slower():
    """The heading left to turn is TURN_LEVER m/rad of lag: the pose waits, its input does not."""
    from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
    from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
    from unicycle_tracking.core.trajectory.timeline import (
        PlanTiming, ReferenceTimeline, TURN_LEVER)
    line = ReferenceTimeline(None, SampleGrid(10 * MS, 100 * MS), TimeScaling(0.5),
                             plans=PlanTiming(MotionLimits(0.5, 0.5, 1.0, 1.0)), wait=WaitRule())
    line.resume(0)
    line.new_plan(Waypoints(np.array([[0.0, 0.0]]), 0.0, math.pi))  # a turn to face back
    now = 0
    for _ in range(100):  # 1 s into the turn, the robot still facing 0
        samples = line.due(now, now * 1e-9)
        line.on_odometry(now, Pose(0.0, 0.0, 0.0))
        now += 10 * MS
    tau = line.scaling.peek(line.grid.time_of(now)).tau
    heading = float(line.reference.pose(tau).theta)
    assert line.behind_of(now, Pose(0.0, 0.0, 0.0)) == pytest.approx(abs(heading) * TURN_LEVER)
    further = Pose(0.0, 0.0, heading + math.copysign(0.1, heading))
    assert line.behind_of(now, further) < 0.0  # turned further than the pose: ahead
    assert line.scaling.rate == WaitRule().floor and line.scaling.input_rate == 1.0
    assert samples[-1].waiting and samples[-1].control_input.omega * heading > 0.0


def test_a_restarted_reference_is_asked_at_tau_0_before_its_start():
    """Asked in the same tick as a restart (path_follower's goal check): no clock yet, tau 0."""
    from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
    from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
    from unicycle_tracking.core.trajectory.timeline import PlanTiming, ReferenceTimeline
    line = ReferenceTimeline(None, SampleGrid(10 * MS, 100 * MS), TimeScaling(0.5),
                             plans=PlanTiming(MotionLimits(0.5, 0.5, 1.0, 1.0)), wait=WaitRule())
    line.resume(0)
    line.new_plan(Waypoints(np.array([[0.0, 0.0], [1.0, 0.0]])))
    for k in range(500):
        line.due(k * 10 * MS, 0.0)
    assert line.arrived(5000 * MS)
    line.restart(Waypoints(np.array([[0.8, 0.0], [1.0, 0.0]]), 0.0))
    assert line.grid.start_ns is None  # from the next publication on
    assert not line.arrived(5000 * MS)
    assert line.turns_in_place(5000 * MS)  # at rest at tau 0, as a plan from rest starts
    assert line.behind_of(5000 * MS, Pose(0.8, 0.0, 0.0)) is None
