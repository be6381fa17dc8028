# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Feed-forward inputs for a sampled controller.

``continuous`` feeds u_d(t), the paper's choice. Under zero-order hold over
a step dt the robot then moves by exp(dt U_d(t)) while the reference moves by
X_d(t)^-1 X_d(t + dt) = exp(dt U_d(t) + O(dt^2)), so even with no correction
the spatial error drifts by O(dt^2) a step: an O(dt) floor over a lap.

``discrete`` feeds the twist that carries X_d(t) to X_d(t + dt) in one held
step, log(X_d(t)^-1 X_d(t + dt)) / dt. Its lateral part v_y is not
actuated and is dropped; for a unicycle reference it is O(dt^2) (the first
Magnus commutator of two unicycle twists), so the remaining drift is O(dt^3)
a step and O(dt^2) over a lap, and zero for constant-input references
(circles), where E_{k+1} = E_k holds to rounding.
"""

from __future__ import annotations

from typing import Any

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import UnicycleInput
from unicycle_tracking.core.trajectory.references import CurveReference

FEEDFORWARD_MODES = ('continuous', 'discrete')


def discrete_input_from_poses(start: se2.Pose, end: se2.Pose, dt: float) -> UnicycleInput:
    """
    Return the held input (Omega, v) that best carries ``start`` to ``end`` in dt.

    log(X_start^-1 X_end) / dt without its unactuated lateral part.
    """
    omega, v_x, _ = se2.minus(end, start, se2.module_of(start.x))
    return UnicycleInput(omega / dt, v_x / dt)


def reference_input(reference: CurveReference, t: Any, dt: float, mode: str) -> UnicycleInput:
    """Return the feed-forward input at time(s) t for a controller running at step dt."""
    if mode == 'continuous':
        return reference.control_input(t)
    if mode == 'discrete':
        return discrete_input_from_poses(reference.pose(t), reference.pose(t + dt), dt)
    raise ValueError(f'unknown feedforward {mode!r}; allowed: {", ".join(FEEDFORWARD_MODES)}')
