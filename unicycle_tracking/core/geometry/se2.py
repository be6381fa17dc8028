# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The special Euclidean group SE(2), in the paper's conventions (Section 2).

Conventions, stated once for the whole package:

* A group element is the homogeneous matrix ``X = [[R(theta), p], [0, 1]]``.
* A twist is ordered as in the paper, ``xi = (Omega, v_x, v_y)``, and
  ``wedge(xi) = [[0, -Omega, v_x], [Omega, 0, v_y], [0, 0, 0]]``.
* A unicycle input is ``u = (Omega, v)`` and ``U = (B u)^wedge`` with
  ``B = [[1, 0], [0, 1], [0, 0]]`` (paper eq. (little_u)).
* A pose is the triple ``(x, y, theta)``; angles are radians, wrapped to
  ``[-pi, pi)`` where a single value is needed (REP 103 units).

Matrix functions accept stacks of shape ``(..., 3, 3)`` / ``(..., 3)``.  The
pose-level function :func:`plus` takes any ``m`` with ``sin``/``cos``/``atan2``
(``math`` for scalars, ``numpy`` for arrays), so the scalar and the batch
simulation share one implementation.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: The input matrix B of the paper, mapping u = (Omega, v) to a twist.
B = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
#: The metric S = diag(2, 1, 1): <x^wedge, y^wedge>_F = <S x, y> (Section 2).
S = np.diag([2.0, 1.0, 1.0])


class Pose(NamedTuple):
    """A planar pose; fields are floats or equally shaped arrays."""

    x: Any
    y: Any
    theta: Any


class UnicycleInput(NamedTuple):
    """A unicycle input in the paper's order u = (Omega, v)."""

    omega: Any
    v: Any


def wrap_angle(angle: Any) -> Any:
    """Wrap an angle (float or array) to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def wedge(xi: Any) -> FloatArray:
    """Map a twist (Omega, v_x, v_y) to its se(2) matrix (Section 2)."""
    xi = np.asarray(xi, dtype=float)
    out = np.zeros(xi.shape[:-1] + (3, 3))
    out[..., 0, 1] = -xi[..., 0]
    out[..., 1, 0] = xi[..., 0]
    out[..., 0, 2] = xi[..., 1]
    out[..., 1, 2] = xi[..., 2]
    return out


def vee(xi_hat: Any) -> FloatArray:
    """Inverse of :func:`wedge`: read (Omega, v_x, v_y) off an se(2) matrix."""
    xi_hat = np.asarray(xi_hat, dtype=float)
    return np.stack([xi_hat[..., 1, 0], xi_hat[..., 0, 2], xi_hat[..., 1, 2]], axis=-1)


def sinc(a: Any, m: Any = np) -> Any:
    """sin(a)/a, exactly 1 at a = 0 (``m`` is ``math`` or ``numpy``)."""
    if m is math:
        return math.sin(a) / a if a != 0.0 else 1.0
    a = np.asarray(a, dtype=float)
    return np.divide(np.sin(a), a, out=np.ones_like(a), where=a != 0.0)


def _left_jacobian(theta: FloatArray) -> FloatArray:
    """
    V(theta) with exp(xi)'s translation = V(Omega) v.

    Written with sin(a)/a and (1 - cos a)/a = sin(a/2) sinc(a/2), which have no
    cancellation at small angles.
    """
    s = sinc(theta)
    c = np.sin(theta / 2.0) * sinc(theta / 2.0)
    out = np.empty(np.shape(theta) + (2, 2))
    out[..., 0, 0] = s
    out[..., 0, 1] = -c
    out[..., 1, 0] = c
    out[..., 1, 1] = s
    return out


def from_xy_theta(x: Any, y: Any, theta: Any) -> FloatArray:
    """Build X = [[R(theta), p], [0, 1]] (paper eq. (lie_group_state))."""
    x, y, theta = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, y, theta)))
    out = np.zeros(x.shape + (3, 3))
    c, s = np.cos(theta), np.sin(theta)
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 0, 2] = x
    out[..., 1, 2] = y
    out[..., 2, 2] = 1.0
    return out


def pose_from_matrix(X: Any) -> Pose:
    """Read (x, y, theta) off X, theta in [-pi, pi]."""
    X = np.asarray(X, dtype=float)
    return Pose(X[..., 0, 2], X[..., 1, 2], np.arctan2(X[..., 1, 0], X[..., 0, 0]))


def exp(xi: Any) -> FloatArray:
    """Closed-form exponential se(2) -> SE(2), safe at small angles."""
    xi = np.asarray(xi, dtype=float)
    theta = xi[..., 0]
    out = from_xy_theta(0.0 * theta, 0.0 * theta, theta)
    out[..., :2, 2] = np.einsum('...ij,...j->...i', _left_jacobian(theta), xi[..., 1:])
    return out


def log(X: Any) -> FloatArray:
    """Closed-form logarithm SE(2) -> se(2) as a twist, |Omega| <= pi."""
    X = np.asarray(X, dtype=float)
    theta = np.arctan2(X[..., 1, 0], X[..., 0, 0])
    v_inv = np.linalg.inv(_left_jacobian(theta))
    v = np.einsum('...ij,...j->...i', v_inv, X[..., :2, 2])
    return np.concatenate([theta[..., None], v], axis=-1)


def inverse(X: Any) -> FloatArray:
    """Group inverse [[R^T, -R^T p], [0, 1]]."""
    X = np.asarray(X, dtype=float)
    out = np.zeros_like(X)
    rt = np.swapaxes(X[..., :2, :2], -1, -2)
    out[..., :2, :2] = rt
    out[..., :2, 2] = -np.einsum('...ij,...j->...i', rt, X[..., :2, 2])
    out[..., 2, 2] = 1.0
    return out


def compose(X: Any, Y: Any) -> FloatArray:
    """Group product X Y."""
    return np.asarray(X, dtype=float) @ np.asarray(Y, dtype=float)


def adjoint(X: Any, xi_hat: Any) -> FloatArray:
    """Apply the adjoint action Ad_X(xi^wedge) = X xi^wedge X^-1 to se(2) matrices."""
    return compose(compose(X, xi_hat), inverse(X))


def project_se2(M: Any) -> FloatArray:
    """
    Project a 3x3 matrix onto se(2) with P_se(2) (Section 2).

    Keeps the skew part of the upper-left 2x2 block and the upper-right
    column; the last row becomes zero.
    """
    M = np.asarray(M, dtype=float)
    out = np.zeros_like(M)
    block = M[..., :2, :2]
    out[..., :2, :2] = 0.5 * (block - np.swapaxes(block, -1, -2))
    out[..., :2, 2] = M[..., :2, 2]
    return out


def adjoint_matrix(X: Any) -> FloatArray:
    """
    Return the matrix Ad_X^vee with Ad_X^vee xi = (Ad_X xi^wedge)^vee.

    For X = (R, p): ``[[1, 0], [-1^x p, R]]`` with ``1^x p = (-p_y, p_x)``, so
    the first column is ``(1, p_y, -p_x)``.
    """
    X = np.asarray(X, dtype=float)
    out = np.zeros_like(X)
    out[..., 0, 0] = 1.0
    out[..., 1, 0] = X[..., 1, 2]
    out[..., 2, 0] = -X[..., 0, 2]
    out[..., 1:, 1:] = X[..., :2, :2]
    return out


def plus(pose: Pose, xi: tuple[Any, Any, Any], m: Any = math) -> Pose:
    """
    Right plus on poses: the pose of X exp(xi^wedge) (manif's ``rplus``).

    With ``xi = dt (B u)`` this is the exact zero-order-hold step of the
    unicycle kinematics (paper eq. (lie_group_dynamics)). ``m`` is ``math``
    for floats and ``numpy`` for arrays.
    """
    omega, v_x, v_y = xi
    half = 0.5 * omega
    sinc_half = sinc(half, m)
    # exp's translation V(omega) v, rotated by R(theta + omega/2):
    # V(omega) = sinc(omega/2) R(omega/2), so X exp(xi) moves by
    # R(theta + omega/2) sinc(omega/2) (v_x, v_y).
    heading = pose.theta + half
    c, s = m.cos(heading), m.sin(heading)
    dx = sinc_half * (c * v_x - s * v_y)
    dy = sinc_half * (s * v_x + c * v_y)
    return Pose(pose.x + dx, pose.y + dy, pose.theta + omega)


def compose_poses(a: Pose, b: Pose) -> Pose:
    """
    Return the pose of the product X_a X_b: ``b``, given in a's frame, in the frame of ``a``.

    With ``a`` the pose of frame A in frame B (a transform's translation and
    yaw) this is ``b`` moved from A into B. The heading is wrapped.
    """
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose(a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrap_angle(a.theta + b.theta))


def invert_pose(a: Pose) -> Pose:
    """Return the pose of X_a^-1: frame B's pose in frame A when ``a`` is A's pose in B."""
    c, s = math.cos(a.theta), math.sin(a.theta)
    return Pose(-c * a.x - s * a.y, s * a.x - c * a.y, wrap_angle(-a.theta))


def minus(end: Pose, start: Pose, m: Any = math) -> tuple[Any, Any, Any]:
    """
    Right minus on poses: the twist xi = log(X_start^-1 X_end), so plus(start, xi) = end.

    manif's ``rminus``, with |Omega| <= pi, in components (the inverse of
    :func:`plus`): v = R(-(theta_start + Omega/2)) (p_end - p_start) / sinc(Omega/2),
    where sinc(Omega/2) >= 2/pi. ``m`` is ``math`` for floats and ``numpy``
    for arrays; no matrices, so the controller's per-message path stays cheap.
    """
    omega = wrap_angle(end.theta - start.theta)
    half = 0.5 * omega
    scale = 1.0 / sinc(half, m)
    heading = start.theta + half
    c, s = m.cos(heading), m.sin(heading)
    dx, dy = end.x - start.x, end.y - start.y
    return omega, scale * (c * dx + s * dy), scale * (-s * dx + c * dy)


def module_of(value: Any) -> Any:
    """
    Return :mod:`math` for one value (a float, numpy's included), numpy for an array.

    The ``m`` of the functions here: one message's pose is computed with
    floats, about three times faster than numpy on scalars.
    """
    return math if isinstance(value, (float, int)) or np.ndim(value) == 0 else np


def quaternion_from_yaw(theta: Any) -> tuple[Any, Any, Any, Any]:
    """Planar rotation by theta about z as a unit quaternion (x, y, z, w); floats for a float."""
    if module_of(theta) is math:  # one pose a message: Python floats, no arrays
        half = float(theta) / 2.0
        return 0.0, 0.0, math.sin(half), math.cos(half)
    half = np.asarray(theta, dtype=float) / 2.0
    zero = np.zeros_like(half)
    return zero, zero, np.sin(half), np.cos(half)


def yaw_from_quaternion(qx: float, qy: float, qz: float, qw: float) -> float:
    """
    Yaw of a quaternion (x, y, z, w); raises ValueError if it is not usable.

    The quaternion need not be normalised (the yaw is scale-invariant), but a
    zero or non-finite norm is rejected.
    """
    norm_sq = qx * qx + qy * qy + qz * qz + qw * qw
    if not math.isfinite(norm_sq) or norm_sq < 1e-12:
        raise ValueError(f'quaternion ({qx}, {qy}, {qz}, {qw}) has no usable norm')
    return math.atan2(2.0 * (qw * qz + qx * qy), norm_sq - 2.0 * (qy * qy + qz * qz))
