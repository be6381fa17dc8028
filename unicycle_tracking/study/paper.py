# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The experiments of the paper's Section 6.2 as configurations.

The ellipse p_d = c + (3 cos(2 pi t / 5), 5 sin(2 pi t / 5)) with centre c at
(0, 0) and at (3, 3); the robot starts at p(0) = p_d(0) + (3, -2),
theta(0) = theta_d(0) + pi/2; 30 s at 100 Hz (the paper gives no rate).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.trajectory.references import Ellipse

PAPER_ORIGINS = ((0.0, 0.0), (3.0, 3.0))
PAPER_DURATION = 30.0
PAPER_RATE_HZ = 100.0
INITIAL_OFFSET = Pose(3.0, -2.0, math.pi / 2.0)


@dataclass(frozen=True)
class PaperCase:
    """One ellipse origin of Section 6.2."""

    origin: tuple[float, float]

    @property
    def reference(self) -> Ellipse:
        """Return the paper's ellipse about this origin."""
        return Ellipse(origin=self.origin)

    @property
    def initial_pose(self) -> Pose:
        """p_d(0) + (3, -2), theta_d(0) + pi/2."""
        start = self.reference.pose(0.0)
        return Pose(float(start.x) + INITIAL_OFFSET.x, float(start.y) + INITIAL_OFFSET.y,
                    float(start.theta) + INITIAL_OFFSET.theta)

    @property
    def label(self) -> str:
        """Return a file-name friendly label such as ``origin_3_3``."""
        return 'origin_{:g}_{:g}'.format(*self.origin)


PAPER_CASES = tuple(PaperCase(origin) for origin in PAPER_ORIGINS)
