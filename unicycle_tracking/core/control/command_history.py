# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The commands sent to a base, each held until the next and acting ``delay`` after it was sent.

A base acts on a command late: the odometry stamped t describes the pose
before the commands sent over [t - delay, t) have taken effect (its latency
plus its lag time constant, the ``base_delay`` of the controller). This
history answers the two questions asked of it: how far the base was
commanded to turn and drive over an interval of acting time
(:meth:`CommandHistory.totals`, for the estimator and the integral action),
and where those commands take a pose (:meth:`CommandHistory.motion`: the
zero-order-hold unicycle steps X exp(dt (B k u)^wedge), paper eq.
(lie_group_dynamics), with u scaled by the base's estimated scale k).

The totals are differences of running sums kept at each command's start, so
a window of any length costs a binary search, not a pass over its commands:
at 1 kHz odometry a one-second window holds a thousand. The motion steps
through each command while there are at most ``MAX_STEPS``; over more (a
long delay at a high rate) it steps through ``MAX_STEPS`` equal intervals,
each with the mean command over it (its totals): the heading within an
interval then turns evenly instead of piecewise, an error of second order
in the interval's length.
"""

from __future__ import annotations

from bisect import bisect_right
from typing import Iterator

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

UNIT_SCALE = UnicycleInput(1.0, 1.0)
MAX_STEPS = 64  # zero-order-hold steps of a motion; beyond, its mean over equal intervals


class CommandHistory:
    """Commands (t, u), u held from t + delay until the next one takes effect."""

    def __init__(self, delay: float = 0.0) -> None:
        if not delay >= 0.0:
            raise ValueError(f'delay: got {delay!r}, allowed: >= 0')
        self.delay = delay
        self._starts: list[float] = []  # when each command starts acting: t + delay
        self._commands: list[UnicycleInput] = []
        self._sums: list[tuple[float, float]] = []  # rotation, distance commanded before each
        self._first = 0  # the commands before it were forgotten

    def __bool__(self) -> bool:
        return len(self._starts) > self._first

    def add(self, t: float, command: UnicycleInput) -> None:
        """Note the command sent at t (an earlier t than the last one's restarts the history)."""
        start = t + self.delay
        if self and start < self._starts[-1]:
            self.clear()
        rotation = distance = 0.0
        if self:
            held, before = self._starts[-1], self._commands[-1]
            rotation, distance = self._sums[-1]
            rotation += (start - held) * before.omega
            distance += (start - held) * before.v
        self._starts.append(start)
        self._commands.append(command)
        self._sums.append((rotation, distance))

    def clear(self) -> None:
        """Forget every command."""
        self._starts.clear()
        self._commands.clear()
        self._sums.clear()
        self._first = 0

    def forget_before(self, t: float) -> None:
        """Drop the commands that stopped acting before t (keep the one acting at t)."""
        first = self._acting(t)
        if first > 64 and 2 * first > len(self._starts):  # compact now and then
            del self._starts[:first], self._commands[:first], self._sums[:first]
            first = 0
        self._first = first

    def _acting(self, t: float) -> int:
        """Return the index of the command acting at t (the first kept one before it)."""
        return max(self._first, bisect_right(self._starts, t, self._first) - 1)

    def _sum_at(self, t: float) -> tuple[float, float]:
        """Return the rotation and distance commanded from the first kept command's start to t."""
        j = self._acting(t)
        held = max(t - self._starts[j], 0.0)
        rotation, distance = self._sums[j]
        command = self._commands[j]
        return rotation + held * command.omega, distance + held * command.v

    def pieces(self, t0: float, t1: float) -> Iterator[tuple[float, UnicycleInput]]:
        """Yield (duration, command) of the commands acting over [t0, t1], in order."""
        if not self:
            return
        last = len(self._starts) - 1
        for j in range(self._acting(t0), last + 1):
            begin = max(self._starts[j], t0)
            end = min(self._starts[j + 1] if j < last else t1, t1)
            if begin >= t1:
                return
            if end > begin:
                yield end - begin, self._commands[j]

    def totals(self, t0: float, t1: float,
               scale: UnicycleInput = UNIT_SCALE) -> tuple[float, float]:
        """Return the rotation (rad) and distance (m) commanded over [t0, t1], times ``scale``."""
        if not self or t1 <= t0:
            return 0.0, 0.0
        (r0, d0), (r1, d1) = self._sum_at(t0), self._sum_at(t1)
        return scale.omega * (r1 - r0), scale.v * (d1 - d0)

    def motion(self, pose: Pose, t0: float, t1: float,
               scale: UnicycleInput = UNIT_SCALE) -> Pose:
        """Return ``pose`` at t0 moved by the commands acting over [t0, t1], times ``scale``."""
        if self and bisect_right(self._starts, t1) - self._acting(t0) > MAX_STEPS:
            edges = [t0 + (t1 - t0) * i / MAX_STEPS for i in range(MAX_STEPS + 1)]
            for begin, end in zip(edges, edges[1:]):
                pose = se2.plus(pose, (*self.totals(begin, end, scale), 0.0))
            return pose
        for duration, command in self.pieces(t0, t1):
            pose = se2.plus(pose, (duration * scale.omega * command.omega,
                                   duration * scale.v * command.v, 0.0))
        return pose
