# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Panteley, Lefeber, Loria, Nijmeijer (1998), cascaded exponential tracking.

With the robot-frame error (x_e, y_e, theta_e) (:func:`robot_frame_error`):

    Omega = Omega_r + c_1 theta_e
    v     = v_r + c_2 x_e - c_3 Omega_r y_e.

theta_e -> 0 exponentially; with theta_e = 0 the position error obeys
x_e' = -c_2 x_e + (1 + c_3) Omega_r y_e, y_e' = -Omega_r x_e, for which
V = x_e^2 + (1 + c_3) y_e^2 gives V' = -2 c_2 x_e^2: it converges when Omega_r
is persistently exciting, as the paper's law needs an exciting reference.
c_1 > 0, c_2 > 0, c_3 > -1.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from unicycle_tracking.core.control.controllers.base import Controller, gain, register
from unicycle_tracking.core.geometry.group_error import robot_frame_error
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput


@register
@dataclasses.dataclass(frozen=True)
class PanteleyController(Controller):
    """The cascaded linear law of Panteley et al."""

    name = 'panteley'
    c1: float = gain(2.0, 'c_1 (1/s), heading gain')
    c2: float = gain(2.0, 'c_2 (1/s), longitudinal gain')
    c3: float = gain(1.0, 'c_3 (1), lateral gain scaled by Omega_r; must exceed -1', above=-1.0)

    def command(self, state: Pose, reference: Pose, reference_input: UnicycleInput,
                m: Any = math) -> UnicycleInput:
        e = robot_frame_error(state, reference, m)
        return UnicycleInput(reference_input.omega + self.c1 * e.theta,
                             reference_input.v + self.c2 * e.x
                             - self.c3 * reference_input.omega * e.y)
