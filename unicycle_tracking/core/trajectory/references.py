# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Feasible, time-parametrised unicycle references X_d(t), u_d(t).

A reference is a planar curve p_d(t). Its pose and input follow from the
curve's derivatives, so that dX_d/dt = X_d (B u_d)^wedge holds exactly
(paper eq. (desired_trajectory_dynamics)):

    theta_d = atan2(y', x'),  v_d = |p'|,  Omega_d = (x' y'' - y' x'') / |p'|^2.

The paper's Section 6 prints Omega_d = h and theta_d = h t for its ellipse;
that is only true for a circle (a = b), so it is not used here
(docs/paper_notes.md).

All methods accept a float or an array of times; a float is computed with
:mod:`math` (the reference publisher's one sample a step: a third of the
cost of numpy on scalars), an array with numpy, by the same code.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
import math
from typing import Any, Callable

import numpy as np

from unicycle_tracking.core.geometry.se2 import module_of, Pose, UnicycleInput

#: The ellipse of the paper's Section 6: a = 3 m, b = 5 m, h = 2 pi / 5 rad/s.
PAPER_SEMI_AXES = (3.0, 5.0)
PAPER_ANGULAR_FREQUENCY = 2.0 * math.pi / 5.0


@dataclass(frozen=True)
class CurveReference(ABC):
    """
    A closed curve traversed at phase rate h: phi(t) = direction h t + phase.

    ``origin`` is the curve's centre c, ``direction`` +1 (anticlockwise) or
    -1 (clockwise).
    """

    semi_axes: tuple[float, float] = PAPER_SEMI_AXES
    angular_frequency: float = PAPER_ANGULAR_FREQUENCY
    origin: tuple[float, float] = (0.0, 0.0)
    phase: float = 0.0
    direction: int = 1

    def __post_init__(self) -> None:
        values = (*self.semi_axes, self.angular_frequency, *self.origin, self.phase)
        if len(self.semi_axes) != 2 or len(self.origin) != 2:
            raise ValueError('semi_axes and origin need two values each')
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f'reference parameters must be finite, got {values}')
        if min(self.semi_axes) <= 0.0 or self.angular_frequency <= 0.0:
            raise ValueError('semi_axes and angular_frequency must be positive')
        if self.direction not in (1, -1):
            raise ValueError(f'direction must be 1 or -1, got {self.direction}')

    @property
    def period(self) -> float:
        """Return the time of one lap, 2 pi / h."""
        return 2.0 * math.pi / self.angular_frequency

    @abstractmethod
    def _shape(self, phi: Any, m: Any) -> tuple[Any, Any, Any, Any, Any, Any]:
        """Return (x, y, dx/dphi, dy/dphi, d2x/dphi2, d2y/dphi2) about the origin, with ``m``."""

    def _derivatives(self, t: Any, m: Any) -> tuple[Any, Any, Any, Any, Any, Any]:
        rate = self.direction * self.angular_frequency
        phi = rate * (t if m is math else np.asarray(t, dtype=float)) + self.phase
        x, y, dx, dy, ddx, ddy = self._shape(phi, m)
        return (x + self.origin[0], y + self.origin[1], rate * dx, rate * dy,
                rate * rate * ddx, rate * rate * ddy)

    def pose(self, t: Any) -> Pose:
        """X_d(t) as (x_d, y_d, theta_d) with theta_d = atan2(y', x')."""
        m = module_of(t)
        x, y, dx, dy, _, _ = self._derivatives(t, m)
        return Pose(x, y, math.atan2(dy, dx) if m is math else np.arctan2(dy, dx))

    def control_input(self, t: Any) -> UnicycleInput:
        """u_d(t) = (Omega_d, v_d) from the curve's first and second derivatives."""
        m = module_of(t)
        _, _, dx, dy, ddx, ddy = self._derivatives(t, m)
        speed_sq = dx * dx + dy * dy
        return UnicycleInput((dx * ddy - dy * ddx) / speed_sq, m.sqrt(speed_sq))


@dataclass(frozen=True)
class Ellipse(CurveReference):
    """p_d = c + (a cos phi, b sin phi), the paper's eq. (ellipse)."""

    def _shape(self, phi: Any, m: Any) -> tuple[Any, Any, Any, Any, Any, Any]:
        a, b = self.semi_axes
        c, s = m.cos(phi), m.sin(phi)
        return a * c, b * s, -a * s, b * c, -a * c, -b * s


@dataclass(frozen=True)
class FigureEight(CurveReference):
    """
    A lemniscate of Gerono, p_d = c + (a sin phi, b sin phi cos phi).

    Its speed never vanishes: x' and y' are never zero together.
    """

    def _shape(self, phi: Any, m: Any) -> tuple[Any, Any, Any, Any, Any, Any]:
        a, b = self.semi_axes
        s, s2 = m.sin(phi), m.sin(2.0 * phi)
        return (a * s, 0.5 * b * s2, a * m.cos(phi), b * m.cos(2.0 * phi),
                -a * s, -2.0 * b * s2)


@dataclass(frozen=True)
class Anchored:
    """
    A reference moved rigidly by the SE(2) transform ``anchor``: T X_d(t).

    The unicycle's dynamics are left-invariant, so T X_d(t) is feasible with
    the same input u_d(t). :func:`anchored_at` picks T so that the reference
    starts at a given pose (a robot's pose when it starts).
    """

    reference: CurveReference
    anchor: Pose

    @property
    def period(self) -> float:
        """Return the period of the moved reference (unchanged)."""
        return self.reference.period

    def pose(self, t: Any) -> Pose:
        """Return T X_d(t)."""
        pose = self.reference.pose(t)
        c, s = math.cos(self.anchor.theta), math.sin(self.anchor.theta)
        return Pose(self.anchor.x + c * pose.x - s * pose.y,
                    self.anchor.y + s * pose.x + c * pose.y, pose.theta + self.anchor.theta)

    def control_input(self, t: Any) -> UnicycleInput:
        """Return u_d(t), unchanged by the move."""
        return self.reference.control_input(t)


def anchored_at(reference: CurveReference, start: Pose) -> Anchored:
    """Move ``reference`` rigidly so that its pose at t = 0 is ``start``."""
    initial = reference.pose(0.0)
    theta = start.theta - float(initial.theta)
    c, s = math.cos(theta), math.sin(theta)
    return Anchored(reference, Pose(start.x - (c * float(initial.x) - s * float(initial.y)),
                                    start.y - (s * float(initial.x) + c * float(initial.y)),
                                    theta))


def circle(radius: float = PAPER_SEMI_AXES[0], **kwargs: Any) -> Ellipse:
    """Return a circle of the given radius: an ellipse with a = b."""
    return Ellipse(semi_axes=(radius, radius), **kwargs)


def _circle_from_semi_axes(semi_axes: tuple[float, float] = PAPER_SEMI_AXES,
                           **kwargs: Any) -> Ellipse:
    return circle(semi_axes[0], **kwargs)


#: Reference shapes by name; ``circle`` takes its radius from semi_axes[0].
REFERENCES: dict[str, Callable[..., CurveReference]] = {
    'ellipse': Ellipse,
    'circle': _circle_from_semi_axes,
    'figure_eight': FigureEight,
}


def make_reference(name: str, **kwargs: Any) -> CurveReference:
    """Build a reference by name (see :data:`REFERENCES`); ValueError if unknown."""
    try:
        factory = REFERENCES[name]
    except KeyError:
        raise ValueError(
            f'unknown trajectory {name!r}; allowed: {", ".join(REFERENCES)}') from None
    return factory(**kwargs)
