# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Two readings of the paper's Figure 6 claim, each a reproducible configuration.

The paper says the spatial law converges *slower* with the ellipse centred
at (3, 3) than at (0, 0) (Section 6.3). On the printed ellipse with unit
gains our runs, and the linearisation, say faster. Two readings of the
paper would give its claim:

* ``printed-inputs``: the reference is what the printed inputs produce when
  integrated -- Omega_d = h, v_d = |p_d'| = sqrt(9 cos^2 ht + 25 sin^2 ht)
  (Section 6.2), from X_d(0) = (theta = h * 0 = 0, p = c + (a, 0)), as
  "theta_d(t) = ht" states. That is a feasible closed curve (v_d has half
  the period and the right symmetry, so a lap closes), but not the printed
  ellipse: an oval of about 8.8 x 7.5 m whose position relative to the
  error origin differs between the two centres. :class:`PrintedInputs`.
* ``high-gains``: the printed ellipse, with the gains K = k I raised
  (k = 4 here; the exploration found k >~ 3.75 makes (3, 3) the slower
  case). The Omega correction grows with |p_d|^2, so the (3, 3) run needs
  a small step: at 100 Hz it does not converge, at 1 kHz it does.

:func:`reading` returns each as a list of runs to simulate; docs/paper_notes.md and
``reproduce_paper --reading`` report which reproduce the claim.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import math
from typing import Any

import numpy as np

from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.trajectory.references import (
    Ellipse, PAPER_ANGULAR_FREQUENCY, PAPER_SEMI_AXES)
from unicycle_tracking.study.paper import INITIAL_OFFSET, PAPER_ORIGINS

READINGS = ('printed-inputs', 'high-gains')
HIGH_GAIN = 4.0
INTEGRATION_STEP = 1e-4  # s: the printed inputs integrated on this grid (pose error ~1e-9 m)


@dataclass(frozen=True)
class PrintedInputs:
    """X_d(t) from Omega_d = h, v_d = sqrt((a cos ht)^2 + (b sin ht)^2), from (0, c + (a, 0))."""

    centre: tuple[float, float] = (0.0, 0.0)
    semi_axes: tuple[float, float] = PAPER_SEMI_AXES
    angular_frequency: float = PAPER_ANGULAR_FREQUENCY

    @property
    def period(self) -> float:
        """Return 2 pi / h: one lap (theta turns once, v_d twice)."""
        return 2.0 * math.pi / self.angular_frequency

    def _speed(self, t: Any) -> Any:
        a, b = self.semi_axes
        phase = self.angular_frequency * np.asarray(t, dtype=float)
        return np.sqrt((a * np.cos(phase)) ** 2 + (b * np.sin(phase)) ** 2)

    @functools.cached_property
    def _lap(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return one lap of (t, x, y), integrated by the trapezoid rule on a fine grid."""
        t = np.linspace(0.0, self.period, int(round(self.period / INTEGRATION_STEP)) + 1)
        speed, heading = self._speed(t), self.angular_frequency * t
        dt = t[1] - t[0]
        x = np.concatenate(([0.0], np.cumsum(0.5 * dt * np.diff(speed * np.cos(heading))
                                             + dt * (speed * np.cos(heading))[:-1])))
        y = np.concatenate(([0.0], np.cumsum(0.5 * dt * np.diff(speed * np.sin(heading))
                                             + dt * (speed * np.sin(heading))[:-1])))
        return t, x + self.centre[0] + self.semi_axes[0], y + self.centre[1]

    def pose(self, t: Any) -> Pose:
        """Return X_d(t): theta = h t, the position integrated (periodic: the lap closes)."""
        lap_t, x, y = self._lap
        local = np.mod(np.asarray(t, dtype=float), self.period)
        pose = Pose(np.interp(local, lap_t, x), np.interp(local, lap_t, y),
                    self.angular_frequency * np.asarray(t, dtype=float))
        return pose if np.ndim(t) else Pose(*(float(c) for c in pose))

    def control_input(self, t: Any) -> UnicycleInput:
        """Return the printed u_d(t) = (h, |p_d'(t)|)."""
        speed = self._speed(t)
        u = UnicycleInput(np.full(np.shape(speed), self.angular_frequency), speed)
        return u if np.ndim(t) else UnicycleInput(float(u.omega), float(u.v))


@dataclass(frozen=True)
class ReadingRun:
    """One run of a reading: the reference, the start, the gains and the step."""

    label: str
    reference: Any
    initial_pose: Pose
    gain: float
    dt: float


def _perturbed(reference: Any) -> Pose:
    """p(0) = p_d(0) + (3, -2), theta(0) = theta_d(0) + pi/2, as in the paper."""
    start = reference.pose(0.0)
    return Pose(start.x + INITIAL_OFFSET.x, start.y + INITIAL_OFFSET.y,
                start.theta + INITIAL_OFFSET.theta)


def reading(name: str) -> list[ReadingRun]:
    """Return the runs of a reading, both centres (ValueError for an unknown name)."""
    if name == 'printed-inputs':
        references = [(c, PrintedInputs(c)) for c in PAPER_ORIGINS]
        return [ReadingRun(f'origin_{c[0]:g}_{c[1]:g}', r, _perturbed(r), 1.0, 0.01)
                for c, r in references]
    if name == 'high-gains':
        runs = []
        for dt in (1e-3, 1e-2):
            for c in PAPER_ORIGINS:
                reference = Ellipse(origin=c)
                runs.append(ReadingRun(f'origin_{c[0]:g}_{c[1]:g}_dt_{dt:g}', reference,
                                       _perturbed(reference), HIGH_GAIN, dt))
        return runs
    raise ValueError(f'unknown reading {name!r}; allowed: {", ".join(READINGS)}')
