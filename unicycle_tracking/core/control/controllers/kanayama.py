# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Kanayama, Kimura, Miyazaki, Noguchi (1990), "A stable tracking control method".

With the robot-frame error (x_e, y_e, theta_e) (:func:`robot_frame_error`):

    v     = v_r cos theta_e + K_x x_e
    Omega = Omega_r + v_r (K_y y_e + K_theta sin theta_e).

Linearised about zero error at constant v_r, the lateral loop has the
characteristic polynomial s^2 + v_r K_theta s + v_r^2 K_y, critically damped
when K_y = K_theta^2 / 4 (Kanayama's own example: K_x = 10 1/s, K_y = 64 1/m^2,
K_theta = 16 1/m). Those gains assume a slow robot; at the paper's speeds
(3 to 5 m/s) and 100 Hz they would ask for hundreds of rad/s, so the defaults
here are K_x = 1 1/s, K_theta = 2 1/m and K_y = K_theta^2 / 4 = 1 1/m^2.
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
class KanayamaController(Controller):
    """Kanayama's body-fixed law."""

    name = 'kanayama'
    k_x: float = gain(1.0, 'K_x (1/s), longitudinal gain')
    k_y: float = gain(1.0, 'K_y (1/m^2), lateral gain; critical damping at K_theta^2/4')
    k_theta: float = gain(2.0, 'K_theta (1/m), heading gain')

    def command(self, state: Pose, reference: Pose, reference_input: UnicycleInput,
                m: Any = math) -> UnicycleInput:
        e = robot_frame_error(state, reference, m)
        v_r = reference_input.v
        return UnicycleInput(
            reference_input.omega + v_r * (self.k_y * e.y + self.k_theta * m.sin(e.theta)),
            v_r * m.cos(e.theta) + self.k_x * e.x)
