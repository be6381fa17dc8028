# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Speed and acceleration limits on a unicycle command u = (Omega, v).

A limit of ``math.inf`` is no limit. The speed-limit parameters use 0 for
"off" (:func:`from_parameter`); the controller's acceleration parameters use
NaN for "off", as diff_drive_controller does (:func:`from_optional`), and
refuse 0, which would freeze the command.

Two ways to saturate (``keep_curvature``):

* per component (default): |Omega| and |v| are clipped separately, and each
  moves from the previous command by at most its acceleration x dt -- the
  simulator's base does this, like a wheel-speed limiter;
* keeping the curvature: the command is scaled by one factor, the largest
  s in [0, 1] with every speed limit met, so Omega / v is unchanged and a
  clipped command stays on the commanded arc; the step from the previous
  command is likewise shortened by one factor along its direction
  (previous + lambda (wanted - previous)).

With ``allow_reversing`` false a command to back up (v < 0) becomes v = 0
(it may still turn in place): a base with no eyes behind it.

Deceleration (|v| decreasing) has its own bound, ``max_linear_deceleration``
(None: the same as ``max_linear_acceleration``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from unicycle_tracking.core.geometry.se2 import UnicycleInput

ZERO = UnicycleInput(0.0, 0.0)


def from_parameter(value: float) -> float:
    """Map a limit parameter to a bound: 0 (off) -> inf; must be >= 0."""
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f'got {value!r}, allowed: a finite number >= 0 (0 = no limit)')
    return math.inf if value == 0.0 else value


def from_optional(value: float) -> float:
    """Map an optional limit parameter to a bound: NaN (off) -> inf; else must be > 0."""
    if math.isnan(value):
        return math.inf
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f'got {value!r}, allowed: a finite number > 0, or NaN (no limit)')
    return value


@dataclass(frozen=True)
class CommandLimits:
    """Bounds on |Omega|, |v| and on their rates of change (inf: none)."""

    max_angular_speed: float = math.inf
    max_linear_speed: float = math.inf
    max_angular_acceleration: float = math.inf
    max_linear_acceleration: float = math.inf
    max_linear_deceleration: float | None = None  # None: max_linear_acceleration
    keep_curvature: bool = False
    allow_reversing: bool = True  # False: v is never below 0 (a base that must not back up)

    def __post_init__(self) -> None:
        """Refuse a bound that no command could meet (ValueError naming it)."""
        rates = {'max_angular_acceleration': self.max_angular_acceleration,
                 'max_linear_acceleration': self.max_linear_acceleration,
                 'max_linear_deceleration': self.linear_deceleration}
        speeds = {'max_angular_speed': self.max_angular_speed,
                  'max_linear_speed': self.max_linear_speed}
        for name, value in rates.items():
            if not value > 0.0:
                raise ValueError(f'{name}: got {value!r}, allowed: > 0 (inf: none)')
        for name, value in speeds.items():
            if not value >= 0.0:
                raise ValueError(f'{name}: got {value!r}, allowed: >= 0 (inf: none)')

    @property
    def limits_rates(self) -> bool:
        """Return True when any acceleration bound is finite."""
        return not all(math.isinf(b) for b in (
            self.max_angular_acceleration, self.max_linear_acceleration,
            self.linear_deceleration))

    @property
    def linear_deceleration(self) -> float:
        """Return the bound on a decreasing |v|."""
        return (self.max_linear_acceleration if self.max_linear_deceleration is None
                else self.max_linear_deceleration)


def _clip(value: float, bound: float) -> float:
    return min(max(value, -bound), bound)


def _share(change: float, bound: float) -> float:
    """Return the fraction of ``change`` that ``bound`` allows (1 when it is within)."""
    return 1.0 if abs(change) <= bound else bound / abs(change)


def _step_bound(acceleration: float, dt: float) -> float:
    """Return the largest change in dt (inf for no limit, also when dt is 0)."""
    return math.inf if math.isinf(acceleration) else acceleration * dt


def _reachable_change(v: float, change: float, limits: CommandLimits, dt: float) -> float:
    """
    Return how far v can move in dt the way ``change`` goes (its size; inf for no limit).

    Away from zero: the acceleration bound. Towards zero: the deceleration
    bound, and past zero what is left of dt at the acceleration bound (the
    speed grows again there).
    """
    accelerate, decelerate = limits.max_linear_acceleration, limits.linear_deceleration
    if not v * change < 0.0:
        return _step_bound(accelerate, dt)
    to_zero = abs(v) / decelerate  # 0 without a deceleration bound
    if to_zero > dt:
        return decelerate * dt
    return abs(v) + _step_bound(accelerate, dt - to_zero)


def saturate(command: UnicycleInput, limits: CommandLimits) -> UnicycleInput:
    """Bring |Omega| and |v| within the speed limits (per component or one scale); no reverse."""
    if not limits.allow_reversing and command.v < 0.0:
        command = UnicycleInput(command.omega, 0.0)
    if limits.keep_curvature:
        scale = min(_share(command.omega, limits.max_angular_speed),
                    _share(command.v, limits.max_linear_speed))
        command = UnicycleInput(command.omega * scale, command.v * scale)
    # the clip also takes off the rounding of the scaled component (an ulp over its bound)
    return UnicycleInput(_clip(command.omega, limits.max_angular_speed),
                         _clip(command.v, limits.max_linear_speed))


def limit_command(command: UnicycleInput, previous: UnicycleInput, dt: float,
                  limits: CommandLimits) -> UnicycleInput:
    """
    Saturate speeds, then move from ``previous`` by at most acceleration x dt.

    A change of v towards zero (previous.v and the change of opposite signs)
    is a deceleration and uses ``linear_deceleration``; one through zero
    decelerates to zero first and accelerates with the rest of dt
    (:func:`_reachable_change`). ``dt`` <= 0 or NaN (no interval known yet)
    allows no change while a rate is limited. The speed limits and
    ``allow_reversing`` hold for every command: a ``previous`` outside them
    (the limits changed live) is brought within them at once, a stop-like
    step beyond the rate limits.
    """
    wanted = saturate(command, limits)
    if not limits.limits_rates:
        return wanted
    dt = dt if dt > 0.0 else 0.0  # also NaN
    d_omega, d_v = wanted.omega - previous.omega, wanted.v - previous.v
    v_bound = _reachable_change(previous.v, d_v, limits, dt)
    omega_bound = _step_bound(limits.max_angular_acceleration, dt)
    if limits.keep_curvature:
        share = min(_share(d_omega, omega_bound), _share(d_v, v_bound))
        ramped = UnicycleInput(previous.omega + share * d_omega, previous.v + share * d_v)
    else:
        ramped = UnicycleInput(previous.omega + _clip(d_omega, omega_bound),
                               previous.v + _clip(d_v, v_bound))
    return saturate(ramped, limits)


def is_finite(command: UnicycleInput) -> bool:
    """Return True when both components are finite numbers."""
    return math.isfinite(command.omega) and math.isfinite(command.v)
