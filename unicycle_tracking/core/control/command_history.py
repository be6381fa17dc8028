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
"""

from __future__ import annotations

from collections import deque
import math
from typing import Iterator

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

UNIT_SCALE = UnicycleInput(1.0, 1.0)


class CommandHistory:
    """Commands (t, u), u held from t + delay until the next one takes effect."""

    def __init__(self, delay: float = 0.0) -> None:
        if not delay >= 0.0:
            raise ValueError(f'delay: got {delay!r}, allowed: >= 0')
        self.delay = delay
        self._items: deque[tuple[float, UnicycleInput]] = deque()

    def __bool__(self) -> bool:
        return bool(self._items)

    def add(self, t: float, command: UnicycleInput) -> None:
        """Note the command sent at t."""
        self._items.append((t, command))

    def clear(self) -> None:
        """Forget every command."""
        self._items.clear()

    def forget_before(self, t: float) -> None:
        """Drop the commands that stopped acting before t (keep the one acting at t)."""
        while len(self._items) > 1 and self._items[1][0] + self.delay <= t:
            self._items.popleft()

    def pieces(self, t0: float, t1: float) -> Iterator[tuple[float, UnicycleInput]]:
        """Yield (duration, command) of the commands acting over [t0, t1], in order."""
        items = list(self._items)
        for (when, command), (after, _) in zip(items, [*items[1:], (math.inf, None)]):
            begin, end = max(when + self.delay, t0), min(after + self.delay, t1)
            if end > begin:
                yield end - begin, command

    def totals(self, t0: float, t1: float,
               scale: UnicycleInput = UNIT_SCALE) -> tuple[float, float]:
        """Return the rotation (rad) and distance (m) commanded over [t0, t1], times ``scale``."""
        rotation = distance = 0.0
        for duration, command in self.pieces(t0, t1):
            rotation += duration * scale.omega * command.omega
            distance += duration * scale.v * command.v
        return rotation, distance

    def motion(self, pose: Pose, t0: float, t1: float,
               scale: UnicycleInput = UNIT_SCALE) -> Pose:
        """Return ``pose`` at t0 moved by the commands acting over [t0, t1], times ``scale``."""
        for duration, command in self.pieces(t0, t1):
            pose = se2.plus(pose, (duration * scale.omega * command.omega,
                                   duration * scale.v * command.v, 0.0))
        return pose
