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
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from unicycle_tracking.core.geometry.se2 import Pose, wrap_angle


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
