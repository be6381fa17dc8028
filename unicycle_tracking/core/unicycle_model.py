# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The simulated robot: a kinematic unicycle that holds its latest command.

Each step integrates exactly on SE(2), X <- X exp(dt (B u)^wedge) (paper eq.
(lie_group_dynamics)), with u the latest command after the optional speed and
acceleration limits, or zero when no command came within ``cmd_timeout``.
Odometry noise, when asked for, is added to the reported pose only.
"""

from __future__ import annotations

import math

import numpy as np

from unicycle_tracking.core import se2
from unicycle_tracking.core.limits import CommandLimits, limit_command, ZERO
from unicycle_tracking.core.se2 import Pose, UnicycleInput


class UnicycleModel:
    """State, held command and the step of the simulated unicycle."""

    def __init__(self, initial_pose: Pose, cmd_timeout: float = 0.5,
                 limits: CommandLimits = CommandLimits(),
                 noise_std: tuple[float, float, float] = (0.0, 0.0, 0.0), seed: int = 0) -> None:
        self.pose = Pose(*(float(c) for c in initial_pose))
        self.cmd_timeout = cmd_timeout
        self.limits = limits
        self.noise_std = noise_std
        self._rng = np.random.default_rng(seed)
        self._command = ZERO
        self._command_time = -math.inf
        self.applied = ZERO

    def set_command(self, command: UnicycleInput, t: float) -> None:
        """Hold ``command`` from time t on."""
        self._command = command
        self._command_time = t

    def command_is_fresh(self, t: float) -> bool:
        """Return True when the held command is younger than ``cmd_timeout`` at t."""
        return t - self._command_time <= self.cmd_timeout

    def step(self, t: float, dt: float) -> Pose:
        """Advance from time t by dt with the held (or zero) command; return the pose."""
        wanted = self._command if self.command_is_fresh(t) else ZERO
        self.applied = limit_command(wanted, self.applied, dt, self.limits)
        self.pose = se2.plus(self.pose, (dt * self.applied.omega, dt * self.applied.v, 0.0))
        return self.pose

    def measured_pose(self) -> Pose:
        """Return the pose as odometry reports it (with noise when noise_std > 0)."""
        if not any(self.noise_std):
            return self.pose
        noise = self._rng.normal(0.0, self.noise_std)
        return Pose(self.pose.x + noise[0], self.pose.y + noise[1], self.pose.theta + noise[2])
