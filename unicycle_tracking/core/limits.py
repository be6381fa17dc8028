# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Speed and acceleration limits on a unicycle command u = (Omega, v).

A limit of ``math.inf`` is no limit; ROS parameters use 0 for "off" and
:func:`from_parameter` turns that into inf.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from unicycle_tracking.core.se2 import UnicycleInput

ZERO = UnicycleInput(0.0, 0.0)


def from_parameter(value: float) -> float:
    """Map a limit parameter to a bound: 0 (off) -> inf; must be >= 0."""
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f'got {value!r}, allowed: a finite number >= 0 (0 = no limit)')
    return math.inf if value == 0.0 else value


@dataclass(frozen=True)
class CommandLimits:
    """Bounds on |Omega|, |v| and on their rates of change (inf: none)."""

    max_angular_speed: float = math.inf
    max_linear_speed: float = math.inf
    max_angular_acceleration: float = math.inf
    max_linear_acceleration: float = math.inf


def _clip(value: float, bound: float) -> float:
    return min(max(value, -bound), bound)


def saturate(command: UnicycleInput, limits: CommandLimits) -> UnicycleInput:
    """Clip |Omega| and |v| to the speed limits."""
    return UnicycleInput(_clip(command.omega, limits.max_angular_speed),
                         _clip(command.v, limits.max_linear_speed))


def limit_command(command: UnicycleInput, previous: UnicycleInput, dt: float,
                  limits: CommandLimits) -> UnicycleInput:
    """Saturate speeds, then move from ``previous`` by at most acceleration x dt."""
    wanted = saturate(command, limits)
    return UnicycleInput(
        previous.omega + _clip(wanted.omega - previous.omega,
                               limits.max_angular_acceleration * dt),
        previous.v + _clip(wanted.v - previous.v, limits.max_linear_acceleration * dt))


def is_finite(command: UnicycleInput) -> bool:
    """Return True when both components are finite numbers."""
    return math.isfinite(command.omega) and math.isfinite(command.v)
