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
    """Return F(t) = Ad^vee B K B^T Ad^vee^T S, with d(eps)/dt = -F eps near E = I."""
    ad_b = se2.adjoint_matrix(se2.from_xy_theta(*reference_pose)) @ se2.B
    return ad_b @ np.diag(gains) @ np.swapaxes(ad_b, -1, -2) @ se2.S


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
    ``cancelled`` is asked every 100 steps; True ends it with TimeoutError.
    """
    origins = np.atleast_2d(np.asarray(origins, dtype=float))
    period = reference.period
    probe = reference.pose(np.linspace(0.0, period, 257))
    reach = np.max(np.hypot(probe.x[:, None] - origins[None, :, 0],
                            probe.y[:, None] - origins[None, :, 1]))
    stiffness = max(gains) * (2.0 + (1.0 + reach) ** 2)  # a bound on ||F|| (Frobenius, loose)
    steps = max(steps, math.ceil(2.0 * period * stiffness))
    h = period / steps

    def F(t: float) -> FloatArray:
        pose = reference.pose(t)
        return linearisation(Pose(float(pose.x) - origins[:, 0], float(pose.y) - origins[:, 1],
                                  np.full(len(origins), float(pose.theta))), gains)
    phi = np.broadcast_to(np.eye(3), (len(origins), 3, 3)).copy()
    f0 = F(0.0)
    for k in range(steps):
        if k % 100 == 0 and cancelled():
            raise TimeoutError('cancelled')
        f_half, f1 = F((k + 0.5) * h), F((k + 1) * h)
        k1 = -f0 @ phi
        k2 = -f_half @ (phi + 0.5 * h * k1)
        k3 = -f_half @ (phi + 0.5 * h * k2)
        k4 = -f1 @ (phi + h * k3)
        phi = phi + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        f0 = f1
    radius = np.max(np.abs(np.linalg.eigvals(phi)), axis=-1)
    return -np.log(radius) / period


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
