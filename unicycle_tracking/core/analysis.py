# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Excitation, linearisation and per-run metrics (paper Sections 5 and 6.1).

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
printed scaling differs (README, "Notes on the paper").
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import math
from typing import Any

import numpy as np

from unicycle_tracking.core import se2
from unicycle_tracking.core.errors import heading_error, position_error
from unicycle_tracking.core.references import CurveReference
from unicycle_tracking.core.se2 import FloatArray, Pose, UnicycleInput


def excitation_matrix(reference_pose: Pose) -> FloatArray:
    """Return A = B^T Ad_{X_d}^vee^T S, shape (..., 2, 3)."""
    ad = se2.adjoint_matrix(se2.from_pose(*reference_pose))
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


def linearisation(reference_pose: Pose) -> FloatArray:
    """Return F(t) = Ad^vee B B^T Ad^vee^T S, with d(eps)/dt = -F eps near E = I."""
    ad_b = se2.adjoint_matrix(se2.from_pose(*reference_pose)) @ se2.B
    return ad_b @ np.swapaxes(ad_b, -1, -2) @ se2.S


def floquet_decay_rate(reference: CurveReference, steps: int = 4000) -> float:
    """
    Return the exponential rate lambda of the linearisation over one period.

    The monodromy Phi(T) of d(eps)/dt = -F(t) eps is integrated with RK4 and
    lambda = -ln(spectral radius of Phi(T)) / T: eps decays like
    exp(-lambda t) and L like exp(-2 lambda t).
    """
    period = reference.period
    h = period / steps
    F = linearisation(reference.pose(np.arange(2 * steps + 1) * (h / 2.0)))
    phi = np.eye(3)
    for k in range(steps):
        f0, f_half, f1 = F[2 * k], F[2 * k + 1], F[2 * k + 2]
        k1 = -f0 @ phi
        k2 = -f_half @ (phi + 0.5 * h * k1)
        k3 = -f_half @ (phi + 0.5 * h * k2)
        k4 = -f1 @ (phi + h * k3)
        phi = phi + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return -math.log(max(abs(np.linalg.eigvals(phi)))) / period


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
