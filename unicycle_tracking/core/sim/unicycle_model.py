# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The simulated robot: a kinematic unicycle that holds its latest command.

Each step integrates exactly on SE(2), X <- X exp(dt (B u)^wedge) (paper eq.
(lie_group_dynamics)), with u the latest command after the optional speed and
acceleration limits, or zero when no command came within ``cmd_timeout``.

A real base does not do precisely what it is told, at once. Every
:class:`Impairments` field is off by default (the exact unicycle); in order
of the command's path:

1. ``latency``: a command takes effect this long after it was received;
2. the speed and acceleration limits (:class:`~limits.CommandLimits`);
3. wheels (``wheel_radius`` > 0): the command becomes left/right wheel speeds
   on the nominal ``track``, each limited in speed and acceleration;
4. ``lag``: a first-order actuator with this time constant;
5. mismatch: the base turns at Omega / ``track_scale`` (skid steering turns
   less than commanded: ``track_scale`` > 1) and drives at v x
   ``speed_scale``.

What the robot reports (its wheel odometry) is the nominal twist of step 4,
plus ``twist_noise_std``; its pose is the truth plus ``noise_std``, or, with
``odometry_drift``, dead reckoning of the reported twist from the start, which
drifts from the truth by the mismatch and the noise, as wheel odometry does.
Deterministic for a given ``seed``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import math

import numpy as np

from unicycle_tracking.core.control.limits import CommandLimits, limit_command, ZERO
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput


@dataclass(frozen=True)
class Impairments:
    """How a simulated base departs from the exact unicycle (all off by default)."""

    latency: float = 0.0  # s
    lag: float = 0.0  # s, first-order time constant
    wheel_radius: float = 0.0  # m; 0: no wheel model
    track: float = 0.5  # m, nominal distance between the wheels
    max_wheel_speed: float = math.inf  # rad/s
    max_wheel_acceleration: float = math.inf  # rad/s^2
    track_scale: float = 1.0  # effective / nominal track (> 1: turns less)
    speed_scale: float = 1.0  # actual / commanded forward speed
    twist_noise_std: tuple[float, float] = (0.0, 0.0)  # (Omega rad/s, v m/s) reported
    odometry_drift: bool = False  # report dead reckoning instead of truth + noise


def _clip(value: float, bound: float) -> float:
    return min(max(value, -bound), bound)


class UnicycleModel:
    """State, held command and the step of the simulated unicycle."""

    def __init__(self, initial_pose: Pose, cmd_timeout: float = 0.5,
                 limits: CommandLimits = CommandLimits(),
                 noise_std: tuple[float, float, float] = (0.0, 0.0, 0.0), seed: int = 0,
                 impairments: Impairments = Impairments()) -> None:
        self.pose = Pose(*(float(c) for c in initial_pose))
        self.cmd_timeout = cmd_timeout
        self.limits = limits
        self.noise_std = noise_std
        self.impairments = impairments
        self._rng = np.random.default_rng(seed)
        self._pending: deque[tuple[float, UnicycleInput]] = deque()  # (effective at, command)
        self._command = ZERO
        self._command_time = -math.inf  # when the held command took effect
        self._limited = ZERO  # after the limits (their acceleration state)
        self._wheels = (0.0, 0.0)  # left, right wheel speeds (rad/s)
        self._lagged = ZERO  # the nominal twist after the lag (its state)
        self.applied = ZERO  # what the base really does
        self.reported = ZERO  # what its odometry says it does
        self._odometry_pose = self.pose

    def set_command(self, command: UnicycleInput, t: float) -> None:
        """Hold ``command`` from time t on (from t + latency with a latency)."""
        self._pending.append((t + self.impairments.latency, command))

    def _take_effective(self, t: float) -> None:
        while self._pending and self._pending[0][0] <= t + 1e-12:
            self._command_time, self._command = self._pending.popleft()

    def command_is_fresh(self, t: float) -> bool:
        """Return True when the held command is younger than ``cmd_timeout`` at t."""
        self._take_effective(t)
        return t - self._command_time <= self.cmd_timeout

    def step(self, t: float, dt: float) -> Pose:
        """Advance from time t by dt with the held (or zero) command; return the pose."""
        wanted = self._command if self.command_is_fresh(t) else ZERO
        self._limited = limit_command(wanted, self._limited, dt, self.limits)
        nominal = self._through_wheels(self._limited, dt)
        imp = self.impairments
        if imp.lag > 0.0:  # first-order response, exact at the end of each step
            keep = math.exp(-dt / imp.lag)
            nominal = UnicycleInput(nominal.omega + (self._lagged.omega - nominal.omega) * keep,
                                    nominal.v + (self._lagged.v - nominal.v) * keep)
        self._lagged = nominal
        self.applied = UnicycleInput(nominal.omega / imp.track_scale, nominal.v * imp.speed_scale)
        self.pose = se2.plus(self.pose, (dt * self.applied.omega, dt * self.applied.v, 0.0))
        noise = imp.twist_noise_std
        self.reported = nominal if not any(noise) else UnicycleInput(
            nominal.omega + self._rng.normal(0.0, noise[0]),
            nominal.v + self._rng.normal(0.0, noise[1]))
        if imp.odometry_drift:
            self._odometry_pose = se2.plus(self._odometry_pose, (dt * self.reported.omega,
                                                                 dt * self.reported.v, 0.0))
        return self.pose

    def _through_wheels(self, command: UnicycleInput, dt: float) -> UnicycleInput:
        """Return the command as the wheels execute it (unchanged without a wheel model)."""
        imp = self.impairments
        if imp.wheel_radius <= 0.0:
            return command
        half = 0.5 * imp.track * command.omega
        left_prev, right_prev = self._wheels
        step = imp.max_wheel_acceleration * dt
        left = _clip((command.v - half) / imp.wheel_radius, imp.max_wheel_speed)
        right = _clip((command.v + half) / imp.wheel_radius, imp.max_wheel_speed)
        left = left_prev + _clip(left - left_prev, step)
        right = right_prev + _clip(right - right_prev, step)
        self._wheels = (left, right)
        return UnicycleInput(imp.wheel_radius * (right - left) / imp.track,
                             imp.wheel_radius * (right + left) / 2.0)

    def measured_pose(self) -> Pose:
        """Return the pose as odometry reports it (noise, or dead reckoning with drift)."""
        base = self._odometry_pose if self.impairments.odometry_drift else self.pose
        if not any(self.noise_std):
            return base
        noise = self._rng.normal(0.0, self.noise_std)
        return Pose(base.x + noise[0], base.y + noise[1], base.theta + noise[2])
