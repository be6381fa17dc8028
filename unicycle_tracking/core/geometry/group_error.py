# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Group errors on SE(2) and the paper's Lyapunov function (Sections 4 and 5).

Matrix forms take stacks of SE(2) matrices; pose forms take :class:`Pose`
fields as floats (``m=math``) or arrays (``m=numpy``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import FloatArray, Pose


def body_error(X: Any, X_d: Any) -> FloatArray:
    """Body-fixed (left-invariant) error E_L = X_d^-1 X (paper eq. (EL_components))."""
    return se2.compose(se2.inverse(X_d), X)


def spatial_error(X: Any, X_d: Any) -> FloatArray:
    """Spatial (right-invariant) error E_R = X X_d^-1 (paper eq. (error_definition))."""
    return se2.compose(X, se2.inverse(X_d))


def lyapunov(E: Any) -> Any:
    """L(E) = 1/2 ||E - I||_F^2 (paper eq. (lyapunov_function), with the 1/2)."""
    diff = np.asarray(E, dtype=float) - np.eye(3)
    return 0.5 * np.sum(diff * diff, axis=(-2, -1))


def spatial_error_pose(state: Pose, reference: Pose, m: Any = math) -> Pose:
    """
    E_R as a pose: theta_E = theta - theta_d, p_E = p - R(theta_E) p_d.

    theta_E is not wrapped: everything downstream uses its sine and cosine.
    """
    theta_e = state.theta - reference.theta
    c, s = m.cos(theta_e), m.sin(theta_e)
    return Pose(state.x - (c * reference.x - s * reference.y),
                state.y - (s * reference.x + c * reference.y),
                theta_e)


def lyapunov_pose(error: Pose, m: Any = math) -> Any:
    """L(E) = 2 (1 - cos theta_E) + 1/2 ||p_E||^2 (proof of Theorem 5.1)."""
    return 2.0 * (1.0 - m.cos(error.theta)) + 0.5 * (error.x * error.x + error.y * error.y)


def robot_frame_error(state: Pose, reference: Pose, m: Any = math) -> Pose:
    """
    Kanayama's error (x_e, y_e, theta_e): the reference seen from the robot.

    ``(x_e, y_e) = R(theta)^T (p_d - p)`` and ``theta_e = wrap(theta_d - theta)``,
    i.e. the pose of E_L^-1 = X^-1 X_d. The three body-fixed laws use it.
    """
    c, s = m.cos(state.theta), m.sin(state.theta)
    dx, dy = reference.x - state.x, reference.y - state.y
    return Pose(c * dx + s * dy, -s * dx + c * dy, se2.wrap_angle(reference.theta - state.theta))


def position_error(state: Pose, reference: Pose, m: Any = math) -> Any:
    """Euclidean distance ||p - p_d|| in metres."""
    return m.hypot(state.x - reference.x, state.y - reference.y)


def heading_error(state: Pose, reference: Pose) -> Any:
    """Heading error wrap(theta - theta_d) in radians, in [-pi, pi)."""
    return se2.wrap_angle(state.theta - reference.theta)
