# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The reference publisher's decisions, without ROS (core.reference_timeline).

A clock in ns is stepped by hand; the samples the timeline returns are what
the node would publish. Bounds are the limits' own numbers.
"""

import math

import numpy as np
import pytest

from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
from unicycle_tracking.core.trajectory.references import Ellipse
from unicycle_tracking.core.trajectory.time_scaling import TimeScaling
from unicycle_tracking.core.trajectory.timeline import LagRule, PlanTiming, ReferenceTimeline

MS = 1_000_000
PERIOD = 10 * MS  # 100 Hz
LIMITS = MotionLimits(0.5, 0.5, 1.0, 1.0)


def timeline(reference=None, plans=None, lag=None, ramp=1.0):
    grid = SampleGrid(PERIOD, 100 * MS, 1_000 * MS)
    line = ReferenceTimeline(reference, grid, TimeScaling(ramp), lag, plans)
    line.resume(0)
    return line


class Clock:
    """Steps a timeline at 100 Hz, keeping every sample by stamp (a later one replaces)."""

    def __init__(self, line):
        self.line, self.now, self.sent = line, 0, {}
        self.order = []

    def run(self, seconds):
        for _ in range(round(seconds * 100)):
            for sample in self.line.due(self.now, self.now * 1e-9):
                self.sent[sample.stamp_ns] = sample
                self.order.append(sample)
            self.now += PERIOD

    def position(self):
        last = self.order[-1].pose
        return last.x, last.y


def straight(start, end=20.0):
    return Waypoints(np.array([[start, 0.0], [end, 0.0]]))


def test_stop_before_the_first_plan_holds_it_at_rest():
    line = timeline(plans=PlanTiming(LIMITS, mode='smooth'))
    line.stop()
    line.new_plan(straight(0.0))
    clock = Clock(line)
    clock.run(5.0)
    assert max(abs(s.pose.x) for s in clock.order) == 0.0
    line.start()
    clock.run(5.0)
    assert clock.position()[0] > 1.0


@pytest.mark.parametrize('mode', ['smooth', 'stop'])
def test_a_new_plan_while_stopped_does_not_restart_the_reference(mode):
    line = timeline(plans=PlanTiming(LIMITS, mode=mode), ramp=10.0)
    line.new_plan(straight(0.0))
    clock = Clock(line)
    clock.run(6.0)
    line.stop()
    clock.run(12.0)  # the ramp of 10 s brings it to a stand
    standing = clock.position()[0]
    for k in range(5):
        line.new_plan(straight(standing))
        clock.run(2.0)
    assert clock.position()[0] == pytest.approx(standing, abs=1e-9)
    assert 'stop service' in line.state()


def test_the_lag_is_measured_against_the_reference_at_the_odometry_stamp():
    """A robot 1 mm from the reference, odometry at 50 Hz off the grid: never held."""
    reference = Ellipse((1.0, 1.5), 0.3)
    line = timeline(reference, lag=LagRule(0.5, 0.5))
    clock = Clock(line)
    for k in range(4300):  # 43 s
        clock.run(0.01)
        if k % 2 == 0:
            stamp = clock.now - 3 * MS  # odometry 3 ms old, off the 10 ms grid
            tau = line.scaling.peek(line.grid.time_of(stamp)).tau
            pose = reference.pose(tau)
            line.on_odometry(stamp, Pose(float(pose.x) + 1e-3, float(pose.y), float(pose.theta)))
        assert 'robot behind' not in line.scaling.holds, k


def test_lifecycle_at_20_hz_is_one_timeline():
    line = timeline(Ellipse())
    clock = Clock(line)
    for cycle in range(200):
        clock.run(0.03)
        line.pause(clock.now)
        clock.now += 25 * MS if cycle % 2 else 200 * MS
        line.resume(clock.now)
    stamps = [s.stamp_ns for s in clock.order]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))  # never a stamp twice or back
    # between consecutive samples the reference moves at most its speed over their spacing
    speed = max(math.hypot(*Ellipse().control_input(t)[::-1]) for t in np.linspace(0, 7, 50))
    for a, b in zip(clock.order, clock.order[1:]):
        step = math.hypot(b.pose.x - a.pose.x, b.pose.y - a.pose.y)
        assert step <= speed * PERIOD * 1e-9 * 1.01


@pytest.mark.parametrize('hz', [20.0, 1.0])
def test_replans_at_any_rate_keep_the_speed(hz):
    """Nav2 replans from where the robot is: the reference keeps its speed, no braking."""
    line = timeline(plans=PlanTiming(LIMITS))
    line.new_plan(straight(0.0))
    clock = Clock(line)
    clock.run(3.0)  # up to speed: 0.5 m/s after 1 s
    for _ in range(round(10.0 * hz)):
        x, y = clock.position()
        line.new_plan(straight(x))
        clock.run(1.0 / hz)
    speeds = [s.control_input.v for s in clock.order[300:]]
    assert min(speeds) >= 0.9 * LIMITS.max_linear_speed
    assert clock.position()[0] > 3.0 * 0.5 - 0.25 + 10.0 * 0.5 * 0.99


def drive(reference, seconds=None):
    t = np.arange(0.0, (seconds or reference.period) + 1.0, 0.01)
    return reference.pose(t)


@pytest.mark.parametrize('mode', ['smooth', 'stop'])
def test_an_out_and_back_plan_goes_all_the_way_out(mode):
    plans = PlanTiming(LIMITS, mode=mode)
    plan = Waypoints(np.array([[0.0, 0.0], [1.0, 0.0], [4.0, 0.0], [3.0, 0.0], [2.0, 0.0]]),
                     0.0, math.pi)
    poses = drive(plans.timed(plan))
    assert np.max(poses.x) == pytest.approx(4.0, abs=1e-9)
    assert poses.x[-1] == pytest.approx(2.0, abs=1e-9)


def test_a_plan_whose_first_pose_faces_back_turns_first_and_drives_forwards():
    plans = PlanTiming(LIMITS)
    reference = plans.timed(Waypoints(np.array([[0.0, 0.0], [2.0, 0.0]]), math.pi, 0.0))
    t = np.arange(0.0, reference.period, 0.01)
    u = reference.control_input(t)
    assert np.min(u.v) >= 0.0  # never in reverse
    end = reference.pose(reference.period + 1.0)
    assert (end.x, end.y) == pytest.approx((2.0, 0.0), abs=1e-9)
    assert math.cos(end.theta) == pytest.approx(1.0, abs=1e-9)


def test_a_reference_that_waits_for_start_stands_until_then():
    grid = SampleGrid(PERIOD, 100 * MS, 1_000 * MS)
    line = ReferenceTimeline(Ellipse(), grid, TimeScaling(1.0, rate=0.0))
    line.stop()
    line.resume(0)
    clock = Clock(line)
    clock.run(3.0)
    assert {s.pose for s in clock.order} == {clock.order[0].pose}
    assert all(s.control_input == (0.0, 0.0) for s in clock.order)
    line.start()
    clock.run(3.0)
    assert clock.order[-1].pose != clock.order[0].pose
