# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Integral action on the base's rates: what it was meant to turn and drive, against what it did.

The scale estimate (:mod:`mismatch`) is deliberately slow, so what it
leaves -- a turning loss that changes with the speed, the turn rate or the
ground, a wheel that drags -- is a steady error no unicycle law removes: it
is in the plant, not in the pose. :class:`RateIntegral` removes it. Its
state z = (z_Omega, z_v) is added to the command, and integrates

    dz/dt = gain (u_intended(t - delay) - u_realised(t)),

where u_intended is the twist the command sent was meant to realise (the
law's, through the scale estimate) and u_realised the base's. Integrated
between two odometry stamps, the right side is the commanded rotation and
distance (:class:`~command_history.CommandHistory`) minus the heading change
and the forward part of the geodesic between the two poses
(:func:`~se2.minus`): no pose is differentiated, and the odometry noise
enters each step once and cancels over the next.

With a base that realises k (u / k_hat + z), the loop z' = gain (u - k (u /
k_hat + z)) has the time constant 1 / (gain k); ``gain`` 2 / s on a base
with k 0.5 settles in a second, slow enough beside a base delay of a few
tens of milliseconds (gain k delay << 1). |z| is bounded by
``MAX_CORRECTION`` so that a base that cannot follow cannot wind it up
without bound; while the limits clip the command z is held (more of it could
not be sent: no wind-up on saturation); every stop sets z back to zero.
"""

from __future__ import annotations

import math

from unicycle_tracking.core.control.command_history import CommandHistory
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

MAX_CORRECTION = UnicycleInput(1.0, 0.5)  # rad/s, m/s: the most z may add to a command
MAX_GAP = 0.25  # s between two odometry stamps: a longer gap restarts the integration


class RateIntegral:
    """z, added to the command: the integral of intended minus realised rotation and distance."""

    def __init__(self, gain: float = 2.0, delay: float = 0.0) -> None:
        if not (gain > 0.0 and delay >= 0.0):
            raise ValueError('gain must be > 0 and delay >= 0')
        self.gain = gain
        self.intended = CommandHistory(delay)  # the twists the sent commands were meant to realise
        self.correction = UnicycleInput(0.0, 0.0)  # z
        self._last: tuple[float, Pose] | None = None
        self._held = False  # the last command was clipped: z does not integrate

    def interrupted(self) -> None:
        """Forget the history and set z back to zero (a stop was sent)."""
        self.intended.clear()
        self.correction = UnicycleInput(0.0, 0.0)
        self._last = None

    def intend(self, t: float, twist: UnicycleInput, limited: bool = False) -> None:
        """
        Note the twist the command sent at t was meant to realise.

        ``limited``: the speed or rate limits clipped the command, so z is held
        until a command goes out unclipped (conditional integration).
        """
        self.intended.add(t, twist)
        self._held = limited

    def observe(self, t: float, pose: Pose) -> None:
        """Take the odometry pose at t: integrate intended minus realised since the last one."""
        last, self._last = self._last, (t, pose)
        if last is None or not 0.0 < t - last[0] <= MAX_GAP or not self.intended:
            return
        if self._held:
            self.intended.forget_before(t)
            return
        rotation, distance = self.intended.totals(last[0], t)
        real_rotation, real_distance, _ = se2.minus(pose, last[1])
        omega = self.correction.omega + self.gain * (rotation - real_rotation)
        v = self.correction.v + self.gain * (distance - real_distance)
        self.correction = UnicycleInput(_bounded(omega, MAX_CORRECTION.omega),
                                        _bounded(v, MAX_CORRECTION.v))
        self.intended.forget_before(t)


def _bounded(value: float, bound: float) -> float:
    """Return ``value`` clipped to [-bound, bound] (0 for NaN: nothing is learnt from it)."""
    return max(-bound, min(bound, value)) if math.isfinite(value) else 0.0
