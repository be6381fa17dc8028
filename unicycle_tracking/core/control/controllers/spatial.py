# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The paper's spatial-error gradient law (Theorem 5.1, eq. (u_tilde)).

u = u_d + u_tilde with, for E = X X_d^-1 = (R_E, p_E),

    u_tilde = -K B^T Ad_{X_d}^vee^T S P_se(2)(E^T E - E^T)^vee,

in components (w = R_E^T p_E = R_E^T p - p_d):

    Omega_tilde = -k_omega (2 sin theta_E + p_d^T 1^x w)
    v_tilde     = -k_v e_1^T R_d^T w.

With K = diag(k_omega, k_v) > 0, dL/dt = -g^T K g <= 0 for the gradient
g = B^T Ad^vee^T S P(...)^vee; K = I (the defaults) is the paper's law.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from unicycle_tracking.core.control.controllers.base import Controller, gain, register
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.group_error import spatial_error
from unicycle_tracking.core.geometry.se2 import FloatArray, Pose, UnicycleInput


def spatial_correction(state: Pose, reference: Pose, m: Any = math) -> UnicycleInput:
    """Return u_tilde of eq. (u_tilde) with K = I, component form (floats or arrays)."""
    return SpatialController().command(state, reference, UnicycleInput(0.0, 0.0), m)


def spatial_correction_matrix(X: Any, X_d: Any) -> FloatArray:
    """
    u_tilde of eq. (u_tilde) with K = I, transcribed in matrices.

    ``-B^T Ad_{X_d}^vee^T S P_se(2)(E^T E - E^T)^vee``; returns (Omega, v).
    """
    E = spatial_error(X, X_d)
    E_t = np.swapaxes(E, -1, -2)
    gradient = se2.vee(se2.project_se2(E_t @ E - E_t))
    ad_t = np.swapaxes(se2.adjoint_matrix(X_d), -1, -2)
    return -np.einsum('ij,...jk,kl,...l->...i', se2.B.T, ad_t, se2.S, gradient)


@register
@dataclasses.dataclass(frozen=True)
class SpatialController(Controller):
    """The paper's controller, with optional gains and error-frame origin."""

    name = 'spatial'
    k_omega: float = gain(1.0, 'gain on the angular correction Omega_tilde (1 = paper)')
    k_v: float = gain(1.0, 'gain on the forward correction v_tilde (1 = paper)')
    error_origin: tuple[float, float] = dataclasses.field(
        default=(0.0, 0.0),
        metadata={'description': 'origin [x, y] (m) of the frame in which E = X X_d^-1 is '
                                 'computed; the paper uses the odometry frame origin'})

    has_error_frame = True

    @property
    def frame_origin(self) -> tuple[float, float]:
        """Return ``error_origin``."""
        return self.error_origin

    def with_frame_origin(self, origin: tuple[float, float]) -> 'SpatialController':
        """Return the law with ``error_origin`` = ``origin``."""
        return self if origin == self.error_origin else dataclasses.replace(
            self, error_origin=origin)

    def linearisation_gains(self) -> tuple[float, float]:
        """Return (k_omega, k_v): K of eq. (u_tilde) linearised about E = I."""
        return (self.k_omega, self.k_v)

    def __post_init__(self) -> None:
        super().__post_init__()
        if len(self.error_origin) != 2 or not all(math.isfinite(c) for c in self.error_origin):
            raise ValueError(f"parameter 'spatial.error_origin': got {self.error_origin!r}, "
                             'allowed: two finite numbers [x, y]')

    def command(self, state: Pose, reference: Pose, reference_input: UnicycleInput,
                m: Any = math) -> UnicycleInput:
        # Component form of eq. (u_tilde), written out here: this is the hot path
        # of the controller node (benchmark 1 holds it near bare arithmetic).
        ox, oy = self.error_origin
        x, y, theta = state
        x_d, y_d, theta_d = reference
        x, y, x_d, y_d = x - ox, y - oy, x_d - ox, y_d - oy
        theta_e = theta - theta_d
        c, s = m.cos(theta_e), m.sin(theta_e)
        w_x = c * x + s * y - x_d  # w = R_E^T p_E = R_E^T p - p_d
        w_y = -s * x + c * y - y_d
        return UnicycleInput(
            reference_input[0] - self.k_omega * (2.0 * s + y_d * w_x - x_d * w_y),
            reference_input[1] - self.k_v * (m.cos(theta_d) * w_x + m.sin(theta_d) * w_y))
