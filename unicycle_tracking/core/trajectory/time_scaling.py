# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Pause instead of sprint: a time-scaling of the reference, without ROS.

The reference publisher describes X_d(tau), where the reference's own time
tau advances at a rate s in [0, 1] per second of its clock t:

    dtau/dt = s(t),   X_r(t) = X_d(tau(t)),   u_r(t) = s(t) u_d(tau(t)).

X_r is the same path as X_d, driven slower, so it is still a unicycle motion
(paper eq. (desired_trajectory_dynamics) with u_r = s u_d). s moves towards a
target -- 1 to run, 0 to hold, or the lowest of the caps its callers set
for their reasons -- by at most 1 / ``ramp`` per second, so the reference
slows to a stand and speeds up again gradually (its acceleration is
s' v_d + s^2 dv_d/dtau: at most v_max / ramp more than the plan's). A robot
that lost its odometry is then never asked to catch up at full speed.

A *wait* is a cap on the pose's time alone: the reference's pose waits for a
robot that falls behind (slowed downstream, a heavy base) while its input
stays the plan's, u_r = q u_d with q the rate under the other caps only
(q >= s). The law then keeps asking for the plan's speed at the robot's
place on the path, instead of the slower speed of a reference that runs
away from it: with a waiting reference whose input were s u_d, a law whose
gains scale with the reference's speed (RAMSETE) needs an along-track error
that does not shrink with s to make up a base that realises a share a of
the command -- (1/a - 1) / (2 zeta sqrt(kappa^2 + b)), 1.1-1.2 m at a = 0.3 --
and cuts the curves chasing it.

Decisions take effect from the first stamp not yet computed (samples
published ahead stay valid); a stamp computed before returns the same tau
and s again (re-sent samples agree), and a time between two computed
stamps is interpolated between them (the odometry's stamps, to compare
the robot with the reference at the same instant). Stamps are the
publisher's grid: non-decreasing clock times in seconds from the
reference's start.
"""

from __future__ import annotations

import bisect
from typing import NamedTuple

REMEMBERED = 4096  # stamps kept for re-sending and for looking back (far more than a lookahead)


class Scaled(NamedTuple):
    """The reference's own time tau at a clock time, its rate s and its input's rate q."""

    tau: float
    rate: float
    input_rate: float


class TimeScaling:
    """tau(t), s(t) and q(t) of one reference, held, waited or run by its callers."""

    def __init__(self, ramp: float = 1.0, rate: float = 1.0) -> None:
        if not ramp > 0.0:
            raise ValueError(f'ramp: got {ramp!r}, allowed: a number > 0 (s)')
        self.ramp = ramp
        self.caps: dict[str, float] = {}  # reason -> the highest rate it allows (0: a hold)
        self.waits: set[str] = set()  # the reasons among caps that leave the input alone
        self._times: list[float] = []  # the stamps computed, increasing
        self._values: list[Scaled] = []  # at each
        self._latest = Scaled(0.0, rate, rate)
        self.restart()

    @property
    def target(self) -> float:
        """Return the rate s moves towards: the lowest cap, 1 without any."""
        return min(self.caps.values(), default=1.0)

    @property
    def input_target(self) -> float:
        """Return the rate q moves towards: the lowest cap but the waits, 1 without any."""
        return min((cap for reason, cap in self.caps.items() if reason not in self.waits),
                   default=1.0)

    @property
    def holds(self) -> set[str]:
        """Return the reasons that hold the reference (a cap of 0)."""
        return {reason for reason, cap in self.caps.items() if cap == 0.0}

    @property
    def rate(self) -> float:
        """Return s at the latest stamp computed."""
        return self._latest.rate

    @property
    def input_rate(self) -> float:
        """Return q at the latest stamp computed."""
        return self._latest.input_rate

    def hold(self, reason: str) -> None:
        """Slow the reference to a stand for ``reason`` (until :meth:`release`)."""
        self.cap(reason, 0.0)

    def cap(self, reason: str, rate: float) -> None:
        """Slow the reference to at most ``rate`` (in [0, 1]) for ``reason``."""
        if not 0.0 <= rate <= 1.0:
            raise ValueError(f'rate cap: got {rate!r}, allowed: 0 to 1')
        self.caps[reason] = rate
        self.waits.discard(reason)

    def wait(self, reason: str, rate: float) -> None:
        """Slow the reference's pose to at most ``rate`` (in [0, 1]), its input left as is."""
        self.cap(reason, rate)
        self.waits.add(reason)

    def release(self, reason: str) -> None:
        """Drop ``reason``; the reference runs at full rate once no reason is left."""
        self.caps.pop(reason, None)
        self.waits.discard(reason)

    def restart(self, rate: float | None = None, input_rate: float | None = None) -> None:
        """Start a new reference: tau = 0 at t = 0, keeping the rates unless given (q = s)."""
        self._t = 0.0
        latest = self._latest
        if rate is None:
            rate, input_rate = latest.rate, latest.input_rate
        self._latest = Scaled(0.0, rate, rate if input_rate is None else input_rate)
        self._times[:] = [0.0]
        self._values[:] = [self._latest]

    def _advance(self, dt: float) -> Scaled:
        """Return tau, s and q dt after the latest stamp computed, under the current targets."""
        gained, rate = _ramped(self._latest.rate, self.target, dt, self.ramp)
        _, input_rate = _ramped(self._latest.input_rate, self.input_target, dt, self.ramp)
        return Scaled(self._latest.tau + gained, rate, input_rate)

    def at(self, t: float) -> Scaled:
        """
        Return tau, s and q at clock time t (s since the reference's start).

        A t after the latest stamp computed is computed (and remembered);
        one before it is read back from what was computed (interpolated
        between two stamps; the oldest remembered before them all), so a
        stamp computed before returns the same tau and s again.
        """
        if t >= self._t:
            if t > self._t:
                self._latest = self._advance(t - self._t)
                self._t = t
                self._times.append(t)
                self._values.append(self._latest)
                if len(self._times) > 2 * REMEMBERED:
                    del self._times[:REMEMBERED], self._values[:REMEMBERED]
            return self._latest
        return self._looked_up(t)

    def peek(self, t: float) -> Scaled:
        """Return tau, s and q at t without computing it for good (a look changes nothing)."""
        return self._advance(t - self._t) if t > self._t else self._looked_up(t)

    def _looked_up(self, t: float) -> Scaled:
        index = bisect.bisect_left(self._times, t)
        if index == 0:
            return self._values[0]
        if self._times[index] == t:
            return self._values[index]
        (t0, t1), (a, b) = self._times[index - 1:index + 1], self._values[index - 1:index + 1]
        share = (t - t0) / (t1 - t0)
        return Scaled(*(p + share * (q - p) for p, q in zip(a, b)))


def _ramped(rate: float, target: float, dt: float, ramp: float) -> tuple[float, float]:
    """
    Return the integral of a rate over dt, and its value then, moving to target at 1 / ramp.

    The rate is linear during the ramp, then constant: integrated exactly.
    """
    change = target - rate
    ramp_time = min(dt, abs(change) * ramp)
    slope = (1.0 if change > 0 else -1.0) / ramp
    end_rate = rate + slope * ramp_time if ramp_time > 0.0 else rate
    gained = 0.5 * (rate + end_rate) * ramp_time + end_rate * (dt - ramp_time)
    return gained, (target if ramp_time < dt else end_rate)
