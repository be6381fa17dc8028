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
differentiated pose. The rotation is the sum of the heading changes from
one odometry pose to the next (a base spinning faster than pi per window
is measured, not wrapped). The ratios are averaged -- their mean, with
a prior of k = 1 worth a quarter of a window (``PRIOR_WINDOWS``: the first
windows do not decide the estimate alone), until they span ``time_constant``,
then an exponential average with that time constant (a skid-steer's
turning loss changes with its speed, turn rate and ground: a long time
constant averages over them, and :mod:`rate_integral` removes what is
left) -- and only over full windows whose halves were each commanded
enough rotation (distance) to be measured and *agree*: the realised /
commanded ratios of the two halves within ``MAX_UNSTEADY`` of the larger.
A scale is the same in both halves of a window, whatever the command does;
a transient is not -- a start from rest on a base whose own acceleration
limit or lag the command outruns would otherwise teach a speed scale of 0.4
on a base that has none. (A base whose scale swings with its heading, as the
physics husky's, has halves that disagree too: a tighter bound or a heavier
prior moved its estimate away from its average and cost it decimetres, see
NOTES.md.) The loop then sends
(Omega / k_Omega, v / k_v): what the base realises is what the law asked
for. Neutral (k = 1, nothing sent differently) until the robot has moved;
bounded to [``MIN_SCALE``, ``MAX_SCALE``] so that a wrong estimate cannot ask
for unbounded commands (the speed limits apply after it anyway).

Only windows of uninterrupted tracking count: a stop (a zero the controller
sent for a watchdog, a deactivation or a reference problem: :meth:`interrupted`)
forgets the history, and a gap in the odometry (:func:`~odometry_gap.is_gap`,
above ``GAP_FLOOR_FRACTION`` of a window) the poses of the window (the commands in
flight stay: the delay prediction needs them), so a pause is never read as
a base that does not move. A window
whose ratio falls outside [``MIN_SCALE``, ``MAX_SCALE``] -- a robot stuck
against a wall, wheels in the air -- is not a scale to learn: it is not
folded in, and :attr:`ScaleEstimator.fault` says what was seen until a
window in range clears it.
"""

from __future__ import annotations

from bisect import bisect_left
from collections import deque
import math

from unicycle_tracking.core.control.command_history import CommandHistory
from unicycle_tracking.core.control.odometry_gap import is_gap
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

MIN_SCALE, MAX_SCALE = 0.4, 2.5  # a skid-steer base turns at about half its command
GAP_FLOOR_FRACTION = 0.25  # of the window: above it a step of the odometry may be a gap
MAX_UNSTEADY = 0.5  # the most the halves' ratios of a window may differ, of the larger
PRIOR_WINDOWS = 0.25  # the weight of the prior k = 1, in windows of odometry
MIN_ROTATION = 0.05  # rad commanded over a window (half over each half) for k_Omega
MIN_DISTANCE = 0.02  # m commanded over a window (half over each half) for k_v


class ScaleEstimator:
    """The base's realised / commanded (Omega, v), from odometry and the commands sent."""

    def __init__(self, window: float = 1.0, time_constant: float = 10.0,
                 delay: float = 0.0) -> None:
        if not (window > 0.0 and time_constant > 0.0 and delay >= 0.0):
            raise ValueError('window and time_constant must be > 0 and delay >= 0')
        self.window, self.time_constant, self.delay = window, time_constant, delay
        self.scale = UnicycleInput(1.0, 1.0)
        # (t, pose, path length, heading change so far): the odometry of the window
        self._poses: deque[tuple[float, Pose, float, float]] = deque()
        self._step = math.nan  # s between the last two odometry stamps
        self.history = CommandHistory(delay)  # the commands sent
        self._learnt = [0.0, 0.0]  # s of odometry whose windows were folded in, per component
        self.fault: str | None = None  # the base does not follow its commands (not learned)

    def reset(self) -> None:
        """Forget the history (time went backwards); keep the estimate."""
        self._poses.clear()
        self._step = math.nan
        self.history.clear()

    def interrupted(self) -> None:
        """Forget the windows so far: a stop was sent, they do not describe tracking."""
        self.reset()

    def note_sent(self, t: float, command: UnicycleInput) -> None:
        """Note the command sent at t (held until the next one)."""
        self.history.add(t, command)

    def observe(self, t: float, pose: Pose) -> None:
        """Take the odometry pose at t and update the estimate from the last window."""
        path = turned = step = 0.0
        if self._poses:
            before, last, path, turned = self._poses[-1]
            step, step_before, self._step = t - before, self._step, t - before
            if is_gap(step, step_before, GAP_FLOOR_FRACTION * self.window):
                self._poses.clear()  # what the base did meanwhile is unknown
                path = turned = step = 0.0
            else:
                rotation, forward, _ = se2.minus(pose, last)
                path, turned = path + forward, turned + rotation
        self._poses.append((t, pose, path, turned))
        while len(self._poses) > 1 and self._poses[1][0] <= t - self.window:
            self._poses.popleft()
        t0, _, path0, turned0 = self._poses[0]
        self.history.forget_before(t0)
        if t - t0 < self.window or not self.history:
            return
        middle = self._poses[bisect_left(self._poses, 0.5 * (t0 + t), key=lambda p: p[0])]
        t_mid, _, path_mid, turned_mid = middle
        (rotation0, distance0), (rotation1, distance1) = (self.history.totals(t0, t_mid),
                                                          self.history.totals(t_mid, t))
        rotations, distances = (rotation0, rotation1), (distance0, distance1)
        measured_omega = _ratio((turned_mid - turned0, turned - turned_mid), rotations,
                                MIN_ROTATION)
        measured_v = _ratio((path_mid - path0, path - path_mid), distances, MIN_DISTANCE)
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
        # per component, the mean of its windows so far and the prior, until they span
        # time_constant; then an exponential average with that time constant (a stop keeps
        # what was learnt); a window that does not count for a component does not age it
        self.scale = UnicycleInput(*(self._fold(i, value, measured, step) for i, (value, measured)
                                     in enumerate(zip(self.scale, (measured_omega, measured_v)))))

    def _fold(self, component: int, value: float, measured: float, step: float) -> float:
        """Return the estimate of one component with the window's ratio folded in (NaN: none)."""
        if not (math.isfinite(measured) and step > 0.0):
            return value
        self._learnt[component] += step
        weight = min(self.time_constant, PRIOR_WINDOWS * self.window + self._learnt[component])
        return value + step / weight * (measured - value)

    def compensate(self, command: UnicycleInput) -> UnicycleInput:
        """Return the command the base must get to realise ``command``."""
        return UnicycleInput(command.omega / self.scale.omega, command.v / self.scale.v)


def _ratio(real: tuple[float, float], commanded: tuple[float, float], least: float) -> float:
    """
    Return realised / commanded over a window from its halves, NaN when it does not count.

    It counts when each half was commanded more than ``least`` / 2, the same
    way, and the halves' ratios agree within ``MAX_UNSTEADY`` of the larger:
    a scale is the same in both halves, a transient is not.
    """
    if not (commanded[0] * commanded[1] > 0.0
            and min(abs(commanded[0]), abs(commanded[1])) > 0.5 * least):
        return math.nan
    first, second = real[0] / commanded[0], real[1] / commanded[1]
    if abs(first - second) > MAX_UNSTEADY * max(abs(first), abs(second)):
        return math.nan
    return (real[0] + real[1]) / (commanded[0] + commanded[1])
