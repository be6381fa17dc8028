# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A base that turns less (or drives slower) than commanded: estimate it, command through it.

A skid-steer base turns by less than commanded (its effective track is
wider than the nominal), and wheel wear or tyre pressure scale its forward
speed: the base realises (k_Omega Omega, k_v v) for a command (Omega, v).
No unicycle law sees that -- it is not an error in the pose but in the
plant -- and the robustness study measured 0.1-0.25 m of steady error for
every law on a 30 % turning loss.

:class:`ScaleEstimator` estimates k = (k_Omega, k_v) from what the robot did:
over a sliding ``window`` of odometry, the rotation and distance it really
made (heading change and chord from X_0 to X_1), against those the
current estimate predicts for the commands it was sent, each taking effect
``delay`` later (the base's latency plus its lag time constant), integrated
on SE(2). Over a window the pose noise enters only at its two
ends, so the ratios are far less noisy than a differentiated pose; each
ratio is folded into the estimate with time constant ``time_constant`` and
only when the commanded rotation (distance) was large enough to be
measured. The loop then sends (Omega / k_Omega, v / k_v): what the base
realises is what the law asked for. Neutral (k = 1, nothing sent
differently) until the robot has moved; bounded to [``MIN_SCALE``,
``MAX_SCALE``] so that a wrong estimate cannot ask for unbounded commands
(the speed limits apply after it anyway).

Only windows of uninterrupted tracking count: a stop (a zero the controller
sent for a watchdog, a deactivation or a reference problem: :meth:`interrupted`)
or a gap in the odometry longer than ``MAX_GAP`` of a window forgets the
history, so a pause is never read as a base that does not move. A window
whose ratio falls outside [``MIN_SCALE``, ``MAX_SCALE``] -- a robot stuck
against a wall, wheels in the air -- is not a scale to learn: it is not
folded in, and :attr:`ScaleEstimator.fault` says what was seen until a
window in range clears it.
"""

from __future__ import annotations

from collections import deque
import math

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

MIN_SCALE, MAX_SCALE = 0.4, 2.5  # a skid-steer base turns at about half its command
MAX_GAP = 0.25  # of a window: a longer gap between two odometry stamps breaks the window
MIN_ROTATION = 0.05  # rad commanded over a window before its k_Omega counts
MIN_DISTANCE = 0.02  # m commanded over a window before its k_v counts


class ScaleEstimator:
    """The base's realised / commanded (Omega, v), from odometry and the commands sent."""

    def __init__(self, window: float = 1.0, time_constant: float = 3.0,
                 delay: float = 0.0) -> None:
        if not (window > 0.0 and time_constant > 0.0 and delay >= 0.0):
            raise ValueError('window and time_constant must be > 0 and delay >= 0')
        self.window, self.time_constant, self.delay = window, time_constant, delay
        self.scale = UnicycleInput(1.0, 1.0)
        self._poses: deque[tuple[float, Pose]] = deque()
        self._sent: deque[tuple[float, UnicycleInput]] = deque()
        self._last_update: float | None = None
        self.fault: str | None = None  # the base does not follow its commands (not learned)

    def reset(self) -> None:
        """Forget the history (time went backwards); keep the estimate."""
        self._poses.clear()
        self._sent.clear()
        self._last_update = None

    def interrupted(self) -> None:
        """Forget the windows so far: a stop was sent, they do not describe tracking."""
        self.reset()

    def sent(self, t: float, command: UnicycleInput) -> None:
        """Note the command sent at t (held until the next one)."""
        self._sent.append((t, command))

    def observe(self, t: float, pose: Pose) -> None:
        """Take the odometry pose at t and update the estimate from the last window."""
        if self._poses and t - self._poses[-1][0] > MAX_GAP * self.window:
            self.reset()  # a gap: what the base did meanwhile is unknown
        self._poses.append((t, pose))
        while len(self._poses) > 1 and self._poses[1][0] <= t - self.window:
            self._poses.popleft()
        while len(self._sent) > 1 and self._sent[1][0] <= t - self.window - self.delay:
            self._sent.popleft()
        t0, start = self._poses[0]
        if t - t0 < 0.5 * self.window or not self._sent:
            return
        rotation, distance = self._predicted(t0, t)
        real_rotation = se2.wrap_angle(pose.theta - start.theta)  # |Omega| window < pi
        real_distance = math.hypot(pose.x - start.x, pose.y - start.y)  # the chord, as below
        gain = 1.0 if self._last_update is None else min(
            1.0, (t - self._last_update) / self.time_constant)
        omega, v = self.scale
        measured_omega = (omega * real_rotation / rotation
                          if abs(rotation) > MIN_ROTATION * omega else math.nan)
        measured_v = v * real_distance / distance if abs(distance) > MIN_DISTANCE * v else math.nan
        faults = [f'{name} {value:.2g}' for name, value in (
            ('turning', measured_omega), ('speed', measured_v))
            if math.isfinite(value) and not MIN_SCALE <= value <= MAX_SCALE]
        if faults:
            seen = ' and '.join(faults)
            self.fault = (f'the base does not follow its commands: it realises {seen} of what '
                          f'it is sent (allowed: {MIN_SCALE:g} to {MAX_SCALE:g}); '
                          'not learned')
            return
        if math.isfinite(measured_omega) or math.isfinite(measured_v):
            self.fault = None
        omega = _toward(omega, measured_omega, gain)
        v = _toward(v, measured_v, gain)
        self.scale = UnicycleInput(omega, v)
        self._last_update = t

    def _predicted(self, t0: float, t1: float) -> tuple[float, float]:
        """
        Return the rotation and the chord the estimate predicts for the sent commands.

        The base is modelled as realising (k_Omega Omega, k_v v) of each command
        sent, from ``delay`` after it was sent; the model is right when its
        prediction matches the odometry, and each ratio real / predicted
        corrects its scale. (Comparing with the commands alone would bias k_v:
        a chord depends on the curvature, which the turning scale changes.)
        """
        k = self.scale
        pose = Pose(0.0, 0.0, 0.0)
        rotation = 0.0
        sent = list(self._sent)
        for (when, u), (after, _) in zip(sent, [*sent[1:], (math.inf, None)]):
            begin, end = max(when + self.delay, t0), min(after + self.delay, t1)
            if end > begin:
                step = end - begin
                pose = se2.plus(pose, (step * k.omega * u.omega, step * k.v * u.v, 0.0))
                rotation += step * k.omega * u.omega
        return rotation, math.hypot(pose.x, pose.y)

    def compensate(self, command: UnicycleInput) -> UnicycleInput:
        """Return the command the base must get to realise ``command``."""
        return UnicycleInput(command.omega / self.scale.omega, command.v / self.scale.v)


def _toward(value: float, measured: float, gain: float) -> float:
    """Return ``value`` moved by ``gain`` towards ``measured`` (unchanged for NaN)."""
    if not math.isfinite(measured):
        return value
    return value + gain * (measured - value)
