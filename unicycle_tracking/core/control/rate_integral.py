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
k_hat + z)) has the time constant 1 / (gain k); ``gain`` 1 / s on a base
with k 0.5 settles in two seconds, slow enough beside a base delay of a few
tens of milliseconds. Against the delay d the loop is z' = -gain z(t - d)
(the scale estimated: k / k_hat = 1), which rings once gain d exceeds 1/e
and grows beyond pi/2: a gain with gain x delay above ``MAX_GAIN_DELAY``
(1/e) is refused. Sampled, z learns what happened over a step and acts a
step, so the loop's delay is d plus the odometry step: on slow odometry the
gain of a step is at most ``MAX_GAIN_DELAY`` / (d + step). On odometry whose pose is noisy
from one message to the next, z carries gain times that noise (the
increments telescope: the noise does not accumulate); a larger gain trades
that for a faster correction. |z| is bounded by
``MAX_CORRECTION`` so that a base that cannot follow cannot wind it up
without bound; while the speed limits clip the command, z does not move
further the way they clip (clamping: more of it could not be sent, so no
wind-up on saturation) but still unwinds; every stop, and every moment the
reference stands (:mod:`base_compensation`), sets z back to zero. A gap in
the odometry (:func:`~odometry_gap.is_gap`, above ``GAP_FLOOR_S``) is not
integrated.
"""

from __future__ import annotations

import math

from unicycle_tracking.core.control.command_history import CommandHistory
from unicycle_tracking.core.control.odometry_gap import is_gap
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

MAX_GAIN_DELAY = 1.0 / math.e  # gain x delay: above it z' = -gain z(t - delay) oscillates
MAX_CORRECTION = UnicycleInput(1.0, 0.5)  # rad/s, m/s: the most z may add to a command
GAP_FLOOR_S = 0.25  # s between two odometry stamps: above it a step may be a gap (odometry_gap)


class RateIntegral:
    """z, added to the command: the integral of intended minus realised rotation and distance."""

    def __init__(self, gain: float = 1.0, delay: float = 0.0) -> None:
        if not (gain > 0.0 and delay >= 0.0):
            raise ValueError('gain must be > 0 and delay >= 0')
        if gain * delay > MAX_GAIN_DELAY:
            raise ValueError(
                "parameters 'mismatch_integral_gain' x 'base_delay': got "
                f'{gain:g} x {delay:g} s = '
                f'{gain * delay:.3g}, allowed: at most 1/e = {MAX_GAIN_DELAY:.3f} (above it '
                'the integral action oscillates against the delay): lower the gain')
        self.gain = gain
        self.intended = CommandHistory(delay)  # the twists the sent commands were meant to realise
        self.correction = UnicycleInput(0.0, 0.0)  # z
        self._last: tuple[float, Pose] | None = None
        self._step = math.nan  # s between the last two odometry stamps
        self._clipped = UnicycleInput(0.0, 0.0)  # what the limits took off the last command

    def interrupted(self) -> None:
        """Forget the history and set z back to zero (a stop was sent)."""
        self.intended.clear()
        self.correction = UnicycleInput(0.0, 0.0)
        self._last = None
        self._step = math.nan

    def note_intended(self, t: float, twist: UnicycleInput,
                      clipped: UnicycleInput = UnicycleInput(0.0, 0.0)) -> None:
        """
        Note the twist the command sent at t was meant to realise.

        ``clipped`` is, per axis, what the speed limits took off the command
        (asked minus allowed): while it is positive z may not grow on that
        axis, while negative not shrink (clamping anti-wind-up: z moves only
        the way the limits let its effect be sent).
        """
        self.intended.add(t, twist)
        self._clipped = clipped

    def observe(self, t: float, pose: Pose) -> None:
        """Take the odometry pose at t: integrate intended minus realised since the last one."""
        last, self._last = self._last, (t, pose)
        if last is None or not t > last[0]:
            return
        step, step_before, self._step = t - last[0], self._step, t - last[0]
        if is_gap(step, step_before, GAP_FLOOR_S) or not self.intended:
            return
        rotation, distance = self.intended.totals(last[0], t)
        real_rotation, real_distance, _ = se2.minus(pose, last[1])
        z, clipped = self.correction, self._clipped
        gain = min(self.gain, MAX_GAIN_DELAY / (self.intended.delay + step))
        self.correction = UnicycleInput(
            _step(z.omega, gain * (rotation - real_rotation), clipped.omega,
                  MAX_CORRECTION.omega),
            _step(z.v, gain * (distance - real_distance), clipped.v, MAX_CORRECTION.v))
        self.intended.forget_before(t)


def _step(value: float, change: float, clipped: float, bound: float) -> float:
    """
    Return ``value + change`` within [-bound, bound], unless the limits clip its way.

    ``clipped`` > 0: the limits cut the command down, so ``value`` does not grow;
    < 0: they raised it, so it does not shrink. NaN: nothing is learnt (zero).
    """
    if clipped * change > 0.0:
        change = 0.0
    value += change
    return max(-bound, min(bound, value)) if math.isfinite(value) else 0.0
