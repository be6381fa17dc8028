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
(offline, on the real-robot ellipse centred at (20, 20), the law asks for
hundreds of rad/s: a zero command instead, the robot metres off).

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
  jump in its command;
* ``auto``: ``follow`` until one lap of the reference is known (its
  ``reference_path`` with a time on every pose), then fixed at the origin
  that maximises the linearised decay rate for that lap and the law's gains
  (:func:`auto_error_origin`). A reference that is not one closed lap keeps
  ``follow``. The search is bounded -- at most ``MAX_LAP_POSES`` poses, a
  lap at most ``MAX_LAP_SIZE`` across, ``SEARCH_TIME`` of computing, and it
  can be cancelled -- and its origin is used only while the reference being
  tracked lies on that lap (within ``LAP_FIT``): a lap published for another
  reference, or one the reference has left, falls back to ``follow``.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import time
from typing import Callable

import numpy as np

from unicycle_tracking.core.control.linearisation import best_error_origin
from unicycle_tracking.core.geometry.se2 import Pose, wrap_angle
from unicycle_tracking.core.trajectory.timed_poses import TimedPoses

ERROR_ORIGIN_MODES = ('follow', 'fixed', 'auto')
MAX_LAP_POSES = 5000  # poses of a reference_path searched (the publisher sends 401)
MAX_LAP_SIZE = 50.0  # m across: the spatial law is for references a few metres across
SEARCH_TIME = 20.0  # s of the search thread's own CPU time (not wall time: load-proof)
LAP_FIT = 0.1  # m: the reference tracked must lie this close to the lap searched
CLOSURE = (0.01, 0.01)  # m, rad: a lap's last pose this close to its first closes it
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


@dataclass
class AutoOrigin(FollowingOrigin):
    """The ``auto`` rule: follow until an origin is chosen for a lap, then it, while on the lap."""

    chosen: tuple[float, float] | None = None
    lap: np.ndarray | None = None  # (N x 2) the lap ``chosen`` was found for
    outcome: str = 'searching: following meanwhile'  # what the search found, for diagnostics

    def choose(self, origin: tuple[float, float], lap: np.ndarray, outcome: str) -> None:
        """Use ``origin`` from now on, while the reference stays on ``lap``."""
        self.chosen, self.lap, self.outcome = origin, lap, outcome

    def forget(self, outcome: str) -> None:
        """Drop the chosen origin: follow again."""
        self.chosen, self.lap, self.outcome = None, None, outcome

    def update(self, reference: Pose) -> tuple[float, float]:
        """Return the chosen origin while the reference lies on its lap, else follow."""
        if self.chosen is not None and distance_to_lap(self.lap, reference) > LAP_FIT:
            self.forget('keeping follow: the reference left the lap the origin was chosen for')
        return self.chosen if self.chosen is not None else super().update(reference)


def distance_to_lap(lap: np.ndarray, pose: Pose) -> float:
    """Return the distance (m) from a pose's position to the polyline ``lap`` (N x 2)."""
    a, b = lap[:-1], lap[1:]
    chord = b - a
    length2 = np.maximum(np.sum(chord * chord, axis=1), 1e-18)
    p = np.array([pose.x, pose.y])
    share = np.clip(np.sum((p - a) * chord, axis=1) / length2, 0.0, 1.0)
    nearest = a + share[:, None] * chord
    return float(np.min(np.hypot(*(nearest - p).T)))


def auto_error_origin(t: np.ndarray, lap: Pose, gains: tuple[float, float] = (1.0, 1.0),
                      cancelled: Callable[[], bool] = lambda: False
                      ) -> tuple[tuple[float, float], float]:
    """
    Return the fastest error origin for one lap of a periodic reference, and its rate.

    ``t`` (increasing) and ``lap`` sample one period, its last pose back at
    its first (within ``CLOSURE``); between samples the reference is the SE(2)
    geodesic (:class:`TimedPoses`). The search is :func:`best_error_origin`'s:
    within 5 % of a fine grid's best on the paper's ellipse (test_error_origin).
    ValueError (one line) when the samples are not one closed lap, or the
    lap is beyond the search's bounds (MAX_LAP_POSES, MAX_LAP_SIZE,
    SEARCH_TIME); ``cancelled`` returning True ends it the same way.
    """
    t = np.asarray(t, dtype=float)
    x, y, theta = (np.asarray(f, dtype=float) for f in lap)
    if len(t) < 8:
        raise ValueError(f'a lap needs at least 8 timed poses, got {len(t)}')
    if len(t) > MAX_LAP_POSES:
        raise ValueError(f'a lap of {len(t)} poses: the search takes at most {MAX_LAP_POSES}')
    size = math.hypot(np.ptp(x), np.ptp(y))
    if size > MAX_LAP_SIZE:
        raise ValueError(f'a lap {size:.3g} m across: the search takes at most '
                         f'{MAX_LAP_SIZE:g} m (the spatial law is for references a few metres '
                         'across)')
    gap = math.hypot(x[-1] - x[0], y[-1] - y[0])
    turn = abs(float(wrap_angle(theta[-1] - theta[0])))
    if gap > CLOSURE[0] or turn > CLOSURE[1]:
        raise ValueError(f'not one closed lap: it ends {gap:.3g} m and {turn:.3g} rad from '
                         'where it starts')
    reference = TimedPoses.from_rows(np.column_stack((t - t[0], x, y, theta)))
    deadline = time.thread_time() + SEARCH_TIME
    try:
        return best_error_origin(reference, gains,
                                 cancelled=lambda: cancelled() or time.thread_time() > deadline)
    except TimeoutError:
        raise ValueError(f'the search was cancelled or took more than {SEARCH_TIME:g} s of CPU'
                         ) from None
