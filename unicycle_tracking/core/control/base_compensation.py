# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
What ``compensate_mismatch`` does: command a real base so that it does what the law asks.

Three parts, each for what a base does and the unicycle model does not:

1. its scale (:class:`~mismatch.ScaleEstimator`): it realises (k_Omega Omega,
   k_v v) of a command; the command goes out as (Omega / k_Omega, v / k_v);
2. what the scale leaves (:class:`~rate_integral.RateIntegral`): z, added to
   the command, integrates intended minus realised rotation and distance;
3. its delay ``delay`` (latency plus lag time constant): the odometry at t
   describes the base before the commands in flight -- those sent over
   [t - delay, t) -- act, and the command sent now acts from t + delay. So
   the law is evaluated on the pose predicted over the commands in flight
   with the estimated scale (:meth:`BaseCompensation.predict`: the
   zero-order-hold steps X exp(dt (B k u)^wedge) of paper eq.
   (lie_group_dynamics)) against the reference at t + delay: a Smith
   predictor on SE(2). The loop shortens the horizon to the newest
   reference sample it has (a publisher's lookahead), so that the reference
   is never extrapolated for it.

The command sent is u / k + z for the law's u (:meth:`compensate`); what it
was meant to realise, (c - z) k for the command c actually sent after the
limits, is what the integral compares with the odometry, and while the speed
limits clip the command z does not grow their way: more could not be sent (no
wind-up). While the reference stands, z is zero. A stop
(:meth:`interrupted`) breaks the estimator's windows and sets z to zero, and
so does a base the estimator finds not following its commands (stuck against
a wall, wheels in the air): the integral does not push a stuck robot harder.
"""

from __future__ import annotations

from unicycle_tracking.core.control.limits import CommandLimits, saturate
from unicycle_tracking.core.control.mismatch import ScaleEstimator
from unicycle_tracking.core.control.rate_integral import RateIntegral
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput


class BaseCompensation:
    """Scale estimate, integral action and delay prediction of one base."""

    def __init__(self, window: float = 1.0, time_constant: float = 10.0, delay: float = 0.0,
                 integral_gain: float = 1.0) -> None:
        """``integral_gain`` 0: no integral action (the scale and the prediction only)."""
        if not integral_gain >= 0.0:
            raise ValueError(f'integral_gain: got {integral_gain!r}, allowed: >= 0')
        self.estimator = ScaleEstimator(window, time_constant, delay)
        self.integral = RateIntegral(integral_gain, delay) if integral_gain > 0.0 else None
        self.delay = delay
        self._asked: UnicycleInput | None = None  # the last command compensate() returned

    @property
    def scale(self) -> UnicycleInput:
        """Return the estimated (k_Omega, k_v)."""
        return self.estimator.scale

    @property
    def correction(self) -> UnicycleInput:
        """Return the integral action z (zero without it)."""
        return self.integral.correction if self.integral is not None else UnicycleInput(0.0, 0.0)

    @property
    def fault(self) -> str | None:
        """Return what the estimator saw of a base not following its commands, or None."""
        return self.estimator.fault

    def interrupted(self) -> None:
        """Forget the windows and restart z at zero (a stop was sent, or time went back)."""
        self.estimator.interrupted()
        if self.integral is not None:
            self.integral.interrupted()

    reset = interrupted  # time went backwards: the same; the scale is kept either way

    def observe(self, t: float, pose: Pose) -> None:
        """Take the odometry pose at t (finite: the loop answers any other with a stop)."""
        self.estimator.observe(t, pose)
        if self.integral is not None:
            if self.estimator.fault is None:
                self.integral.observe(t, pose)
            else:  # stuck, or carried: pushing harder is not the answer
                self.integral.interrupted()

    def predict(self, t: float, pose: Pose, horizon: float) -> Pose:
        """Return the pose at t + horizon: ``pose`` (at t) moved by the commands in flight."""
        return self.estimator.history.motion(pose, t, t + horizon, self.scale)

    def compensate(self, command: UnicycleInput, reference_input: UnicycleInput
                   ) -> UnicycleInput:
        """
        Return what to send for the base to realise ``command``: u / k + z.

        While the reference stands (``reference_input`` zero: parked, held, at
        a path's end) z is set to zero: a base at rest realises a zero
        command whatever its scale, and what the integral learnt while moving
        would only turn or creep it.
        """
        if self.integral is not None and reference_input == (0.0, 0.0):
            self.integral.interrupted()
        scaled, z = self.estimator.compensate(command), self.correction
        self._asked = UnicycleInput(scaled.omega + z.omega, scaled.v + z.v)
        return self._asked

    def note_sent(self, t: float, command: UnicycleInput,
                  limits: CommandLimits = CommandLimits()) -> None:
        """
        Note the command sent at t (after ``limits``).

        What the speed limits took off the command asked for is the integral's
        clamp; the rate limits' share is not (it is transient, and on noisy
        odometry it comes and goes every step: a clamp on it would ratchet z).
        """
        self.estimator.note_sent(t, command)
        if self.integral is not None:
            k, z = self.scale, self.correction
            asked = self._asked if self._asked is not None else command
            allowed = saturate(asked, limits)
            self.integral.note_intended(
                t, UnicycleInput((command.omega - z.omega) * k.omega, (command.v - z.v) * k.v),
                UnicycleInput(asked.omega - allowed.omega, asked.v - allowed.v))
