# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Excitation and linearisation of the spatial law, and the error origin with the fastest decay.

Paper Section 5 and the open question of Section 6.

The excitation matrix is A(t) = B^T Ad_{X_d(t)}^vee^T S (proof of Theorem
5.1); the Gramian over a window is the integral of A^T A, and the reference is
persistently exciting (eq. (persistent_excitation)) when its smallest
eigenvalue is bounded away from zero.

Linearisation: near E = I write E = exp(eps^wedge), eps = (theta_E, p_E).
Then d(eps)/dt = -F(t) eps with F = Ad^vee B B^T Ad^vee^T S (first order in
eps of eq. (error_dynamics) under eq. (u_tilde)), and L = eps^T S eps / 2 to
second order. In mu = S^(1/2) eps the system matrix S^(1/2) M S^(1/2) is
symmetric positive semi-definite (M = Ad^vee B B^T Ad^vee^T), which is the
form the paper's Proposition A.2 needs; the paper's printed P(t) is M and its
printed scaling differs (docs/paper_notes.md).
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import FloatArray, Pose
from unicycle_tracking.core.trajectory.references import CurveReference


def excitation_matrix(reference_pose: Pose) -> FloatArray:
    """Return A = B^T Ad_{X_d}^vee^T S, shape (..., 2, 3)."""
    ad = se2.adjoint_matrix(se2.from_xy_theta(*reference_pose))
    return se2.B.T @ np.swapaxes(ad, -1, -2) @ se2.S


def excitation_gramian(reference: CurveReference, start: float, window: float,
                       samples: int = 4097) -> FloatArray:
    """Integrate A^T A over [start, start + window] (composite Simpson)."""
    if samples < 3 or samples % 2 == 0:
        raise ValueError('samples must be odd and >= 3')
    t = np.linspace(start, start + window, samples)
    A = excitation_matrix(reference.pose(t))
    integrand = np.swapaxes(A, -1, -2) @ A
    weights = np.ones(samples)
    weights[1:-1:2] = 4.0
    weights[2:-1:2] = 2.0
    return np.einsum('k,kij->ij', weights, integrand) * (window / (samples - 1)) / 3.0


def smallest_eigenvalue(symmetric: FloatArray) -> float:
    """Return the smallest eigenvalue of a symmetric matrix (the excitation level)."""
    return float(np.linalg.eigvalsh(symmetric)[0])


def linearisation(reference_pose: Pose, gains: tuple[float, float] = (1.0, 1.0)) -> FloatArray:
    """
    Return F(t) = Ad^vee B K B^T Ad^vee^T S, with d(eps)/dt = -F eps near E = I.

    In components: Ad^vee B has the columns a = (1, y_d, -x_d) and
    b = (0, cos theta_d, sin theta_d) (:func:`se2.adjoint_matrix`), so
    F_ij = (k_Omega a_i a_j + k_v b_i b_j) S_jj -- elementwise, for any
    array shape of the pose (no stacked 3 x 3 products).
    """
    x, y, theta = np.broadcast_arrays(*(np.asarray(c, dtype=float) for c in reference_pose))
    a, b = (1.0, y, -x), (0.0, np.cos(theta), np.sin(theta))
    k_omega, k_v = gains
    F = np.empty(x.shape + (3, 3))
    for i in range(3):
        for j in range(i, 3):
            F[..., i, j] = F[..., j, i] = k_omega * a[i] * a[j] + k_v * b[i] * b[j]
    return F * np.diag(se2.S)


def floquet_decay_rates(reference: CurveReference, origins: Any,
                        gains: tuple[float, float] = (1.0, 1.0), steps: int = 4000,
                        cancelled: Callable[[], bool] = lambda: False) -> FloatArray:
    """
    Return the linearised decay rate lambda of the spatial law for each error origin.

    ``origins`` has shape (G, 2): E computed in a frame at origin o sees the
    reference at X_d translated by -o. For each, the monodromy Phi(T) of
    d(eps)/dt = -F(t) eps over one period is integrated with RK4 (all origins
    at once) and lambda = -ln(spectral radius of Phi(T)) / T: eps decays
    like exp(-lambda t) and L like exp(-2 lambda t). F grows with |p_d - o|^2,
    so ``steps`` is raised until h * max ||F|| <= 1/2, where RK4 is stable.

    The equation is linear, so an RK4 step is a matrix, Phi_{k+1} = R_k Phi_k
    with R_k = I + h/6 (K1 + 2 K2 + 2 K3 + K4), K1 = -F_k, K2 = -F_{k+1/2}
    (I + h/2 K1), K3 = -F_{k+1/2} (I + h/2 K2), K4 = -F_{k+1} (I + h K3): the
    steps of a chunk are formed at once and multiplied in a tree (the same
    products, in another order). ``cancelled`` is asked between chunks; True
    ends it with TimeoutError.
    """
    origins = np.atleast_2d(np.asarray(origins, dtype=float))
    if origins.size == 0:
        return np.empty(0)
    period = reference.period
    probe = reference.pose(np.linspace(0.0, period, 257))
    reach = np.max(np.hypot(probe.x[:, None] - origins[None, :, 0],
                            probe.y[:, None] - origins[None, :, 1]))
    stiffness = max(gains) * (2.0 + (1.0 + reach) ** 2)  # a bound on ||F|| (Frobenius, loose)
    steps = max(steps, math.ceil(2.0 * period * stiffness))
    h = period / steps
    phi = np.broadcast_to(np.eye(3), (len(origins), 3, 3)).copy()
    for first in range(0, steps, CHUNK_STEPS):
        if cancelled():
            raise TimeoutError('cancelled')
        count = min(CHUNK_STEPS, steps - first)
        phi = _ordered_product(_rk4_steps(reference, origins, gains, h, first, count)) @ phi
    radius = np.max(np.abs(np.linalg.eigvals(phi)), axis=-1)
    return -np.log(radius) / period


CHUNK_STEPS = 128  # RK4 steps formed at once: (128 x 2 + 1) F's for every origin


def _rk4_steps(reference: CurveReference, origins: FloatArray, gains: tuple[float, float],
               h: float, first: int, count: int) -> FloatArray:
    """Return R_k of steps first .. first + count - 1, shape (count, G, 3, 3)."""
    t = (first + 0.5 * np.arange(2 * count + 1)) * h  # t_k, t_k + h/2, t_k+1, ...
    pose = reference.pose(t)
    shape = (len(t), len(origins))
    F = linearisation(Pose(np.asarray(pose.x)[:, None] - origins[None, :, 0],
                           np.asarray(pose.y)[:, None] - origins[None, :, 1],
                           np.broadcast_to(np.asarray(pose.theta)[:, None], shape)), gains)
    f0, f_half, f1 = F[0:-1:2], F[1::2], F[2::2]
    eye = np.eye(3)
    k1 = -f0
    k2 = -f_half @ (eye + 0.5 * h * k1)
    k3 = -f_half @ (eye + 0.5 * h * k2)
    k4 = -f1 @ (eye + h * k3)
    return eye + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _ordered_product(matrices: FloatArray) -> FloatArray:
    """Return M_{n-1} ... M_1 M_0 of matrices (n, ..., 3, 3), pairing neighbours in a tree."""
    while len(matrices) > 1:
        odd = matrices[-1:] if len(matrices) % 2 else matrices[:0]
        paired = matrices[1:len(matrices) - len(odd):2] @ matrices[0:len(matrices) - len(odd):2]
        matrices = np.concatenate([paired, odd])
    return matrices[0]


def best_error_origin(reference: CurveReference, gains: tuple[float, float] = (1.0, 1.0),
                      cells: int = 13, rounds: int = 3, keep: int = 3, steps: int = 400,
                      cancelled: Callable[[], bool] = lambda: False
                      ) -> tuple[tuple[float, float], float]:
    """
    Return the error origin with the fastest linearised decay, and its rate.

    A ``cells`` x ``cells`` grid over the path's bounding box (10 % margin: the
    fast origins lie on or near the path, far ones are slow), then ``rounds``
    of a 7 x 7 grid a third as wide around each of the ``keep`` best so far.
    The rate is periodic-reference only (one period of the curve).
    """
    lap = reference.pose(np.linspace(0.0, reference.period, 400))
    low = np.array([lap.x.min(), lap.y.min()])
    high = np.array([lap.x.max(), lap.y.max()])
    low, high = low - 0.1 * (high - low).max(), high + 0.1 * (high - low).max()
    xs, ys = np.linspace(low[0], high[0], cells), np.linspace(low[1], high[1], cells)
    origins = np.stack([a.ravel() for a in np.meshgrid(xs, ys)], -1)
    rates = floquet_decay_rates(reference, origins, gains, steps, cancelled)
    spacing = (high - low) / (cells - 1)
    for _ in range(rounds):
        best = origins[np.argsort(rates)[-keep:]]
        unit = np.linspace(-1.0, 1.0, 7)
        offsets = np.stack([a.ravel() for a in np.meshgrid(unit, unit)], -1)
        candidates = (best[:, None, :] + offsets[None] * spacing).reshape(-1, 2)
        origins = np.concatenate([best, candidates])
        rates = floquet_decay_rates(reference, origins, gains, steps, cancelled)
        spacing = spacing / 3.0
    index = int(np.argmax(rates))
    return (float(origins[index, 0]), float(origins[index, 1])), float(rates[index])


def floquet_decay_rate(reference: CurveReference, steps: int = 4000) -> float:
    """Return the decay rate lambda with the error origin at the frame's origin (the paper's)."""
    return float(floquet_decay_rates(reference, [[0.0, 0.0]], steps=steps)[0])
