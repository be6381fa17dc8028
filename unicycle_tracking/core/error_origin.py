# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Where the spatial error E = X X_d^-1 is computed: the error origin's rule.

The spatial law depends on the frame in which E is taken (the paper's
Section 6 and its open question). Written in a frame with origin o, its
correction Omega_tilde carries p_d^T 1^x w with p_d measured from o (eq.
(u_tilde) in components): the heading correction grows with |p_d - o|^2.
With o at the odometry origin, a reference tens of metres away (any real
robot, and every curve ``start_at_robot`` moves there) saturates or diverges
(offline, on the real-robot ellipse centred at (20, 20): 11.8 m of error and
984 rad/s).

Modes (the ``error_origin_mode`` parameter):

* ``fixed``: o is the configured ``error_origin`` -- the paper's Section 6
  runs keep (0, 0), the odometry frame's origin;
* ``follow`` (the default): o is the position of the first reference
  sample the controller uses (on the path, wherever the reference was
  moved), and moves to the current reference position whenever the
  reference is further than ``radius`` from it. Within each stretch the
  origin is fixed, so the error dynamics stay synchronous and L never rises
  (Theorem 5.1 holds for any fixed frame); a move conjugates E by a
  translation, which leaves E = I at I -- a robot on its reference sees no
  jump in its command.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from unicycle_tracking.core.se2 import Pose

ERROR_ORIGIN_MODES = ('follow', 'fixed')
DEFAULT_RADIUS = 10.0  # m: a lap of the paper's ellipse (and of the real-robot one) stays within


@dataclass
class FollowingOrigin:
    """The ``follow`` rule: the origin at the reference, moved when it is ``radius`` away."""

    radius: float = DEFAULT_RADIUS
    origin: tuple[float, float] | None = None

    def update(self, reference: Pose) -> tuple[float, float]:
        """Return the origin for a reference pose (placing or moving it as the rule says)."""
        if self.origin is None or math.hypot(reference.x - self.origin[0],
                                             reference.y - self.origin[1]) > self.radius:
            self.origin = (float(reference.x), float(reference.y))
        return self.origin

    def reset(self) -> None:
        """Forget the origin (time went backwards: a new reference)."""
        self.origin = None
