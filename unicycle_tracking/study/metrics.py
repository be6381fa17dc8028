# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""Per-run tracking metrics (paper Section 6.1): settling, IAE / ISE, peaks, final errors."""

from __future__ import annotations

from dataclasses import asdict, dataclass
import math
from typing import Any

import numpy as np

from unicycle_tracking.core.geometry.group_error import heading_error, position_error
from unicycle_tracking.core.geometry.se2 import FloatArray, Pose, UnicycleInput


@dataclass(frozen=True)
class Metrics:
    """Per-run tracking metrics; errors in m and rad, times in s."""

    settling_time: float
    iae_position: float
    ise_position: float
    iae_heading: float
    ise_heading: float
    peak_linear_speed: float
    peak_angular_speed: float
    final_position_error: float
    final_heading_error: float

    def as_dict(self) -> dict[str, float]:
        """Return the metrics as a flat name -> value mapping."""
        return asdict(self)


def settling_time(t: FloatArray, inside: Any) -> float:
    """First time after which ``inside`` stays true to the end; inf if never."""
    inside = np.asarray(inside, dtype=bool)
    if not inside[-1]:
        return math.inf
    outside = np.flatnonzero(~inside)
    return float(t[0] if outside.size == 0 else t[outside[-1] + 1])


def tracking_metrics(t: FloatArray, state: Pose, reference: Pose, command: UnicycleInput,
                     position_tolerance: float = 0.05,
                     heading_tolerance: float = 0.05) -> Metrics:
    """Metrics of one run (1-D arrays): settling within both tolerances, IAE, ISE, peaks."""
    pos = position_error(state, reference, np)
    head = np.abs(heading_error(state, reference))
    return Metrics(
        settling_time=settling_time(t, (pos <= position_tolerance) & (head <= heading_tolerance)),
        iae_position=float(np.trapezoid(pos, t)),
        ise_position=float(np.trapezoid(pos * pos, t)),
        iae_heading=float(np.trapezoid(head, t)),
        ise_heading=float(np.trapezoid(head * head, t)),
        peak_linear_speed=float(np.max(np.abs(command.v))),
        peak_angular_speed=float(np.max(np.abs(command.omega))),
        final_position_error=float(pos[-1]),
        final_heading_error=float(head[-1]),
    )
