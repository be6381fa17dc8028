# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
When a transform (map -> odom) is too old to follow a path with: ``transform_tolerance``.

tf2's ``transform(..., timeout)``, as Nav2's controllers call it, waits up
to the tolerance for a transform at the time it needs, and fails only when
none comes. A localiser publishes its transform at its own rate, stamped
on time (robot_localization, a SLAM node: 5-50 Hz) or post-dated (AMCL, by
its own tolerance), so between two of them the latest is up to one of its
periods old before the next is even due. :class:`TransformWatch` judges the
latest stamp the same way without blocking: the next transform is due one
period (the median of the recent steps between the stamps seen) after the
latest, and it may be ``tolerance`` late on top; only a transform older
than that is stale -- a localiser that stopped. Until two stamps have been
seen the period is unknown and ``first_wait`` stands in for it (a goal's
first transform may still be on its way). A static transform (stamp 0)
never ages.
"""

from __future__ import annotations

from collections import deque
import statistics

STEPS = 16  # recent steps between stamps: the period is their median


class TransformWatch:
    """The age a transform may reach: its publisher's period plus ``tolerance`` (s)."""

    def __init__(self, tolerance: float, first_wait: float = 1.0) -> None:
        if not (tolerance > 0.0 and first_wait >= 0.0):
            raise ValueError('tolerance must be > 0 and first_wait >= 0')
        self.tolerance, self.first_wait = tolerance, first_wait
        self.last_stamp_ns: int | None = None
        self.steps: deque[int] = deque(maxlen=STEPS)

    def allowed_age(self) -> float:
        """Return the age (s) the latest transform may have: the period plus the tolerance."""
        if not self.steps:
            return self.first_wait + self.tolerance
        return statistics.median(self.steps) * 1e-9 + self.tolerance

    def age_error(self, stamp_ns: int, now_ns: int) -> str | None:
        """Return why the transform stamped ``stamp_ns`` is stale at ``now_ns``, or None."""
        if stamp_ns == 0:
            return None  # a static transform
        if self.last_stamp_ns is None or stamp_ns > self.last_stamp_ns:
            if self.last_stamp_ns is not None:
                self.steps.append(stamp_ns - self.last_stamp_ns)
            self.last_stamp_ns = stamp_ns
        age = (now_ns - stamp_ns) * 1e-9
        allowed = self.allowed_age()
        if age <= allowed:
            return None
        return (f'{age:.3g} s old: none newer within its period and transform_tolerance '
                f'({allowed:.3g} s)')
