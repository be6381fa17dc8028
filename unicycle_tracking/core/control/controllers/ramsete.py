# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The nonlinear law of Samson and of de Luca, Oriolo, Vendittelli ("RAMSETE").

With the robot-frame error (e_x, e_y, e_theta) (:func:`robot_frame_error`):

    k     = 2 zeta sqrt(Omega_r^2 + b v_r^2)
    v     = v_r cos e_theta + k e_x
    Omega = Omega_r + k e_theta + b v_r sinc(e_theta) e_y,

b > 0 (1/m^2, like a proportional term) and 0 < zeta < 1 (damping);
b = 2, zeta = 0.7 are the customary values.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from unicycle_tracking.core.control.controllers.base import Controller, gain, register
from unicycle_tracking.core.geometry.group_error import robot_frame_error
from unicycle_tracking.core.geometry.se2 import Pose, sinc, UnicycleInput


@register
@dataclasses.dataclass(frozen=True)
class RamseteController(Controller):
    """The RAMSETE nonlinear tracking law."""

    name = 'ramsete'
    b: float = gain(2.0, 'b (1/m^2), aggressiveness')
    zeta: float = gain(0.7, 'zeta (1), damping', below=1.0)

    def command(self, state: Pose, reference: Pose, reference_input: UnicycleInput,
                m: Any = math) -> UnicycleInput:
        e = robot_frame_error(state, reference, m)
        v_r, omega_r = reference_input.v, reference_input.omega
        k = 2.0 * self.zeta * m.sqrt(omega_r * omega_r + self.b * v_r * v_r)
        return UnicycleInput(omega_r + k * e.theta + self.b * v_r * sinc(e.theta, m) * e.y,
                             v_r * m.cos(e.theta) + k * e.x)
