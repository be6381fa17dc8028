# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
When a followed path is done, and when it is not getting anywhere: Nav2's two checkers.

:class:`GoalChecker` is Nav2's ``SimpleGoalChecker``: the goal is reached
when the robot is within ``xy_goal_tolerance`` (m) of the goal's position
and ``yaw_goal_tolerance`` (rad) of its heading -- here also only once the
reference itself has arrived (a robot that passes the goal early on a path
that comes back to it is not done). :class:`ProgressChecker` is Nav2's
``SimpleProgressChecker``: the robot must move ``required_movement_radius``
(m) from where it last made progress within ``movement_time_allowance`` (s),
else the goal fails (FAILED_TO_MAKE_PROGRESS). The clock runs whenever the
goal is not reached -- while the reference waits for a robot held back (a
person in the way), and once the reference has arrived with the robot
short of the goal -- and stops only while the plan itself keeps the robot
where it is (a turn in place), so a robot that turns as asked is not
blamed.

:class:`PathLength` is the feedback's ``distance_to_goal`` as Nav2 reports
it: the length of the path left from the robot (its projection on the
path) to the end, not the straight line. :class:`FailureTolerance` is the
controller server's ``failure_tolerance``: how long (s) the controller may
fail in a row (-1: for ever; 0: not at all) before the goal is aborted.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from unicycle_tracking.core.geometry.se2 import FloatArray, Pose, wrap_angle

SEARCH_BEHIND = 20  # segments behind the last projection searched (a localisation step back)
SEARCH_AHEAD = 400  # segments ahead searched: 20 m at 5 cm, far more than a tick moves


@dataclass(frozen=True)
class GoalChecker:
    """The goal is reached within ``xy_tolerance`` (m) and ``yaw_tolerance`` (rad)."""

    xy_tolerance: float = 0.25
    yaw_tolerance: float = 0.25

    def reached(self, robot: Pose, goal: Pose, reference_done: bool) -> bool:
        """Return True when the reference is at its end and the robot within both tolerances."""
        return (reference_done
                and math.hypot(robot.x - goal.x, robot.y - goal.y) <= self.xy_tolerance
                and abs(wrap_angle(robot.theta - goal.theta)) <= self.yaw_tolerance)


class ProgressChecker:
    """The robot moves ``radius`` (m) within ``allowance`` (s) of its goal's time, or fails."""

    def __init__(self, radius: float = 0.5, allowance: float = 10.0) -> None:
        if not (radius > 0.0 and allowance > 0.0):
            raise ValueError('radius and allowance must be > 0')
        self.radius, self.allowance = radius, allowance
        self.anchor: Pose | None = None
        self.waited = 0.0  # s of the goal's time since the robot last made progress
        self.last_t: float | None = None

    def reset(self) -> None:
        """Start again (a new goal)."""
        self.anchor, self.waited, self.last_t = None, 0.0, None

    def progressing(self, t: float, robot: Pose, excused: bool = False) -> bool:
        """
        Return False once the robot stayed within ``radius`` for ``allowance`` seconds.

        ``excused``: the plan itself keeps the robot in place now (a turn):
        that time does not count.
        """
        if self.anchor is None or math.hypot(robot.x - self.anchor.x,
                                             robot.y - self.anchor.y) > self.radius:
            self.anchor, self.waited, self.last_t = robot, 0.0, t
            return True
        if not excused and self.last_t is not None and t > self.last_t:
            self.waited += t - self.last_t
        self.last_t = t
        return self.waited <= self.allowance


class PathLength:
    """The length (m) of a polyline path left from a robot's position to its end."""

    def __init__(self, points: FloatArray) -> None:
        self.points = np.asarray(points, dtype=float)
        steps = np.hypot(*np.diff(self.points, axis=0).T)
        self.after = np.concatenate((np.cumsum(steps[::-1])[::-1], [0.0]))  # from each vertex
        self.segment: int | None = None  # the segment the robot was projected on last

    def left(self, x: float, y: float) -> float:
        """
        Return the path length from the robot's projection on the path to its end.

        The projection is searched on every segment the first time, then
        from a few segments behind the last one to SEARCH_AHEAD segments
        ahead (a path that comes back near itself is not cut short).
        """
        count = len(self.points) - 1
        if count < 1:
            return math.hypot(x - self.points[0][0], y - self.points[0][1])
        first, last = (0, count) if self.segment is None else (
            max(0, self.segment - SEARCH_BEHIND), min(count, self.segment + SEARCH_AHEAD))
        a, b = self.points[first:last], self.points[first + 1:last + 1]
        d = b - a
        length2 = np.einsum('ij,ij->i', d, d)
        share = np.clip(np.einsum('ij,ij->i', np.array([x, y]) - a, d)
                        / np.where(length2 > 0.0, length2, 1.0), 0.0, 1.0)
        nearest = a + share[:, None] * d
        k = int(np.argmin(np.hypot(*(nearest - [x, y]).T)))
        self.segment = first + k
        return float(self.after[self.segment + 1] + (1.0 - share[k]) * math.sqrt(length2[k]))


class FailureTolerance:
    """Failures in a row are tolerated for ``tolerance`` s (-1: for ever; 0: none)."""

    def __init__(self, tolerance: float) -> None:
        if not (tolerance == -1.0 or tolerance >= 0.0):
            raise ValueError(f'failure tolerance: got {tolerance!r}, allowed: -1 or >= 0 (s)')
        self.tolerance = tolerance
        self.since: float | None = None  # when the failures in a row began

    def exceeded(self, t: float, failed: bool) -> bool:
        """Note whether the controller failed at t; return True once beyond the tolerance."""
        if not failed:
            self.since = None
            return False
        if self.since is None:
            self.since = t
        return self.tolerance != -1.0 and t - self.since >= self.tolerance
