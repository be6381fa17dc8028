# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The reference at an arbitrary time, from a stream of stamped samples.

A sample is (t, X_d, u_d) as a reference message carries it. The reference at
time t is:

* the sample itself when one is stamped exactly t;
* between two samples, the SE(2) geodesic X_a exp(s log(X_a^-1 X_b)) with
  s = (t - t_a) / (t_b - t_a), and u_d linear in s;
* outside the samples, the nearest one propagated exactly with its own twist,
  X_s exp((t - t_s) (B u_s)^wedge) (the reference's own dynamics, eq.
  (desired_trajectory_dynamics), with u_d held).

How far from the samples the reference may be taken is the caller's decision:
:meth:`ReferenceBuffer.offset` says how far t lies from the nearest sample.

A sample that does not continue its predecessor (it lies further from the
predecessor propagated to its stamp than :class:`Continuity` allows: two
publishers, a reference that jumps) is a *discontinuity*: the samples before
it are dropped, so nothing is ever interpolated across it, and
:attr:`ReferenceBuffer.discontinuity` reports it until a sample continues the
new one.
"""

from __future__ import annotations

from bisect import bisect_left
from dataclasses import dataclass
import math
from typing import NamedTuple

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput


class ReferenceSample(NamedTuple):
    """
    One reference message: stamp (s), pose X_d and input u_d.

    ``waiting``: the pose waits for the robot while the input stays the
    plan's (:meth:`~unicycle_tracking.core.trajectory.time_scaling.TimeScaling.wait`),
    so u_d is not the pose's motion and is fed forward as it is in either
    feed-forward mode.
    """

    t: float
    pose: Pose
    control_input: UnicycleInput
    waiting: bool = False


def propagate(sample: ReferenceSample, t: float) -> ReferenceSample:
    """Move a sample to time t along its own (held) twist."""
    dt = t - sample.t
    u = sample.control_input
    return ReferenceSample(t, se2.plus(sample.pose, (dt * u.omega, dt * u.v, 0.0)), u,
                           sample.waiting)


def interpolate(a: ReferenceSample, b: ReferenceSample, t: float) -> ReferenceSample:
    """Return the geodesic between two samples at time t (t_a <= t <= t_b)."""
    s = (t - a.t) / (b.t - a.t)
    omega, v_x, v_y = se2.minus(b.pose, a.pose)
    pose = se2.plus(a.pose, (s * omega, s * v_x, s * v_y))
    return ReferenceSample(t, pose, UnicycleInput(
        a.control_input.omega + s * (b.control_input.omega - a.control_input.omega),
        a.control_input.v + s * (b.control_input.v - a.control_input.v)), a.waiting or b.waiting)


@dataclass(frozen=True)
class Continuity:
    """
    How far a sample may lie from its predecessor propagated to its stamp.

    Samples more than ``window`` seconds apart are not compared (a pause, a
    restart). The defaults accept everything.
    """

    position: float = math.inf  # m
    heading: float = math.inf  # rad
    window: float = 0.5  # s


def departure(previous: ReferenceSample, sample: ReferenceSample,
              continuity: Continuity) -> tuple[float, float] | None:
    """
    Return (position m, heading rad) of ``sample`` from ``previous`` propagated to its stamp.

    None when the two are not compared (further apart than the window).
    """
    if not 0.0 < sample.t - previous.t <= continuity.window:
        return None
    expected = propagate(previous, sample.t).pose
    return (math.hypot(sample.pose.x - expected.x, sample.pose.y - expected.y),
            abs(se2.wrap_angle(sample.pose.theta - expected.theta)))


class ReferenceBuffer:
    """The latest reference samples, in stamp order, covering ``horizon`` seconds."""

    def __init__(self, horizon: float = 2.0, continuity: Continuity = Continuity()) -> None:
        self.horizon = horizon
        self.continuity = continuity
        self._samples: list[ReferenceSample] = []
        self._stamps: list[float] = []  # the samples' stamps: bisected without a key
        self.discontinuity: tuple[float, float] | None = None  # until a sample continues it

    def __len__(self) -> int:
        return len(self._samples)

    def clear(self) -> None:
        """Forget every sample (after time went backwards)."""
        self._samples.clear()
        self._stamps.clear()
        self.discontinuity = None

    @property
    def latest(self) -> ReferenceSample | None:
        """Return the newest sample, if any."""
        return self._samples[-1] if self._samples else None

    @property
    def oldest(self) -> ReferenceSample | None:
        """Return the oldest sample kept, if any."""
        return self._samples[0] if self._samples else None

    def add(self, sample: ReferenceSample) -> bool:
        """
        Store a sample in stamp order; False (nothing kept) if it is older than them all.

        A sample within the stored span (a re-sent or late one) takes its place,
        replacing one with the same stamp; only a sample older than the oldest
        one means that time went backwards. A sample with a non-finite stamp,
        pose or input is refused (ValueError): the nodes drop such messages
        before they get here, and nothing could be propagated from one.
        """
        if not all(map(math.isfinite, (sample.t, *sample.pose, *sample.control_input))):
            raise ValueError(f'reference sample: not finite: {sample}')
        samples, stamps = self._samples, self._stamps
        if samples and sample.t < stamps[0]:
            return False
        if not samples or sample.t > stamps[-1]:
            index = len(samples)
            samples.append(sample)
            stamps.append(sample.t)
        else:
            index = bisect_left(stamps, sample.t)
            if stamps[index] == sample.t:
                samples[index] = sample
            else:
                samples.insert(index, sample)
                stamps.insert(index, sample.t)
        size = departure(samples[index - 1], sample, self.continuity) if index > 0 else None
        if size is not None and (size[0] > self.continuity.position
                                 or size[1] > self.continuity.heading):
            self._drop(index)
            self.discontinuity = size
        elif size is not None and index == len(samples) - 1:
            self.discontinuity = None  # the newest sample continues the one before
        old = 0
        while stamps[-1] - stamps[old] > self.horizon:
            old += 1
        self._drop(old)
        return True

    def _drop(self, count: int) -> None:
        """Forget the ``count`` oldest samples."""
        del self._samples[:count]
        del self._stamps[:count]

    def spacing_after(self, t: float) -> float:
        """Return the stamp distance from a sample at t to the next one (NaN if none)."""
        stamps = self._stamps
        index = bisect_left(stamps, t)
        if index < len(stamps) and stamps[index] == t and index + 1 < len(stamps):
            return stamps[index + 1] - t
        return math.nan

    def offset(self, t: float) -> float:
        """Return t minus the stamp of the nearest sample (> 0: the samples are older)."""
        stamps = self._stamps
        if t >= stamps[-1]:
            return t - stamps[-1]
        if t <= stamps[0]:
            return t - stamps[0]
        index = bisect_left(stamps, t)
        before, after = t - stamps[index - 1], t - stamps[index]
        return before if before <= -after else after

    def at(self, t: float) -> ReferenceSample | None:
        """Return the reference at time t (None without samples)."""
        samples, stamps = self._samples, self._stamps
        if not samples:
            return None
        if t >= stamps[-1]:  # odometry at or after the newest sample
            return samples[-1] if t == stamps[-1] else propagate(samples[-1], t)
        index = bisect_left(stamps, t)
        if stamps[index] == t:
            return samples[index]
        if index == 0:
            return propagate(samples[0], t)
        return interpolate(samples[index - 1], samples[index], t)
