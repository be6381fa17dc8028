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
over a sliding ``window`` of odometry, the rotation and the distance it
really made (its heading change, and its path length: the forward part of
the geodesic between successive odometry poses, so a turning error does not
bias the speed scale) against those commanded, each command taking effect
``delay`` later (the base's latency plus its lag time constant:
:class:`~command_history.CommandHistory`). Over a window the pose noise
enters only at its ends, so the ratios are far less noisy than a
differentiated pose. The ratios are averaged -- their mean until they span
``time_constant``, then an exponential average with that time constant (a
skid-steer's turning loss changes with its speed, turn rate and ground: a
long time constant averages over them, and :mod:`rate_integral` removes
what is left) -- and only when the commanded rotation (distance) was large
enough to be measured. The loop then sends
(Omega / k_Omega, v / k_v): what the base realises is what the law asked
for. Neutral (k = 1, nothing sent differently) until the robot has moved;
bounded to [``MIN_SCALE``, ``MAX_SCALE``] so that a wrong estimate cannot ask
for unbounded commands (the speed limits apply after it anyway).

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

from unicycle_tracking.core.control.command_history import CommandHistory
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

MIN_SCALE, MAX_SCALE = 0.4, 2.5  # a skid-steer base turns at about half its command
MAX_GAP = 0.25  # of a window: a longer gap between two odometry stamps breaks the window
MIN_ROTATION = 0.05  # rad commanded over a window before its k_Omega counts
MIN_DISTANCE = 0.02  # m commanded over a window before its k_v counts


class ScaleEstimator:
    """The base's realised / commanded (Omega, v), from odometry and the commands sent."""

    def __init__(self, window: float = 1.0, time_constant: float = 10.0,
                 delay: float = 0.0) -> None:
        if not (window > 0.0 and time_constant > 0.0 and delay >= 0.0):
            raise ValueError('window and time_constant must be > 0 and delay >= 0')
        self.window, self.time_constant, self.delay = window, time_constant, delay
        self.scale = UnicycleInput(1.0, 1.0)
        # (t, pose, path length so far): the odometry of the window
        self._poses: deque[tuple[float, Pose, float]] = deque()
        self.history = CommandHistory(delay)  # the commands sent
        self._learnt = 0.0  # s of odometry whose windows were folded in
        self.fault: str | None = None  # the base does not follow its commands (not learned)

    def reset(self) -> None:
        """Forget the history (time went backwards); keep the estimate."""
        self._poses.clear()
        self.history.clear()

    def interrupted(self) -> None:
        """Forget the windows so far: a stop was sent, they do not describe tracking."""
        self.reset()

    def sent(self, t: float, command: UnicycleInput) -> None:
        """Note the command sent at t (held until the next one)."""
        self.history.add(t, command)

    def observe(self, t: float, pose: Pose) -> None:
        """Take the odometry pose at t and update the estimate from the last window."""
        if self._poses and t - self._poses[-1][0] > MAX_GAP * self.window:
            self.reset()  # a gap: what the base did meanwhile is unknown
        path, step = 0.0, 0.0
        if self._poses:
            before, last, path = self._poses[-1]
            path += se2.minus(pose, last)[1]
            step = t - before
        self._poses.append((t, pose, path))
        while len(self._poses) > 1 and self._poses[1][0] <= t - self.window:
            self._poses.popleft()
        t0, start, path0 = self._poses[0]
        self.history.forget_before(t0)
        if t - t0 < 0.5 * self.window or not self.history:
            return
        rotation, distance = self.history.totals(t0, t)
        real_rotation = se2.wrap_angle(pose.theta - start.theta)  # |Omega| window < pi
        real_distance = path - path0
        measured_omega = (real_rotation / rotation if abs(rotation) > MIN_ROTATION
                          else math.nan)
        measured_v = real_distance / distance if abs(distance) > MIN_DISTANCE else math.nan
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
        # the mean of the windows so far, until they span time_constant; then an
        # exponential average with that time constant (a stop keeps what was learnt)
        self._learnt += step
        gain = min(1.0, step / min(self.time_constant, self._learnt)) if step > 0.0 else 0.0
        omega, v = self.scale
        self.scale = UnicycleInput(_toward(omega, measured_omega, gain),
                                   _toward(v, measured_v, gain))

    def compensate(self, command: UnicycleInput) -> UnicycleInput:
        """Return the command the base must get to realise ``command``."""
        return UnicycleInput(command.omega / self.scale.omega, command.v / self.scale.v)


def _toward(value: float, measured: float, gain: float) -> float:
    """Return ``value`` moved by ``gain`` towards ``measured`` (unchanged for NaN)."""
    if not math.isfinite(measured):
        return value
    return value + gain * (measured - value)
