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
for their reasons (a robot falling behind: the reference waits for it) --
by at most 1 / ``ramp`` per second, so the
reference slows to a stand and speeds up again gradually (its acceleration
is s' v_d + s^2 dv_d/dtau: at most v_max / ramp more than the plan's). A
robot that lost its odometry or fell behind is then never asked to catch up
at full speed: the reference waits for it.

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

REMEMBERED = 4096  # stamps kept for re-sending and for looking back (far more than a lookahead)


class TimeScaling:
    """tau(t) and s(t) of one reference, held or run by its callers."""

    def __init__(self, ramp: float = 1.0, rate: float = 1.0) -> None:
        if not ramp > 0.0:
            raise ValueError(f'ramp: got {ramp!r}, allowed: a number > 0 (s)')
        self.ramp = ramp
        self.caps: dict[str, float] = {}  # reason -> the highest rate it allows (0: a hold)
        self._times: list[float] = []  # the stamps computed, increasing
        self._values: list[tuple[float, float]] = []  # (tau, s) at each
        self._rate = rate
        self.restart()

    @property
    def target(self) -> float:
        """Return the rate s moves towards: the lowest cap, 1 without any."""
        return min(self.caps.values(), default=1.0)

    @property
    def holds(self) -> set[str]:
        """Return the reasons that hold the reference (a cap of 0)."""
        return {reason for reason, cap in self.caps.items() if cap == 0.0}

    @property
    def rate(self) -> float:
        """Return s at the latest stamp computed."""
        return self._rate

    def hold(self, reason: str) -> None:
        """Slow the reference to a stand for ``reason`` (until :meth:`release`)."""
        self.caps[reason] = 0.0

    def cap(self, reason: str, rate: float) -> None:
        """Slow the reference to at most ``rate`` (in [0, 1]) for ``reason``."""
        if not 0.0 <= rate <= 1.0:
            raise ValueError(f'rate cap: got {rate!r}, allowed: 0 to 1')
        self.caps[reason] = rate

    def release(self, reason: str) -> None:
        """Drop ``reason``; the reference runs at full rate once no reason is left."""
        self.caps.pop(reason, None)

    def restart(self, rate: float | None = None) -> None:
        """Start a new reference: tau = 0 at t = 0, keeping the rate unless given."""
        self._t, self._tau = 0.0, 0.0
        self._rate = self._rate if rate is None else rate
        self._times[:] = [0.0]
        self._values[:] = [(0.0, self._rate)]

    def _advance(self, dt: float) -> tuple[float, float]:
        """Return (tau, s) dt after the latest stamp computed, under the current target."""
        change = self.target - self._rate
        ramp_time = min(dt, abs(change) * self.ramp)
        slope = (1.0 if change > 0 else -1.0) / self.ramp
        # s is linear during the ramp, then constant: integrate it exactly
        end_rate = self._rate + slope * ramp_time if ramp_time > 0.0 else self._rate
        tau = self._tau + 0.5 * (self._rate + end_rate) * ramp_time + end_rate * (dt - ramp_time)
        return tau, (self.target if ramp_time < dt else end_rate)

    def at(self, t: float) -> tuple[float, float]:
        """
        Return (tau, s) at clock time t (s since the reference's start).

        A t after the latest stamp computed is computed (and remembered);
        one before it is read back from what was computed (interpolated
        between two stamps; the oldest remembered before them all), so a
        stamp computed before returns the same tau and s again.
        """
        if t >= self._t:
            if t > self._t:
                self._tau, self._rate = self._advance(t - self._t)
                self._t = t
                self._times.append(t)
                self._values.append((self._tau, self._rate))
                if len(self._times) > 2 * REMEMBERED:
                    del self._times[:REMEMBERED], self._values[:REMEMBERED]
            return self._tau, self._rate
        return self._looked_up(t)

    def peek(self, t: float) -> tuple[float, float]:
        """Return (tau, s) at t without computing it for good (a look ahead changes nothing)."""
        return self._advance(t - self._t) if t > self._t else self._looked_up(t)

    def _looked_up(self, t: float) -> tuple[float, float]:
        index = bisect.bisect_left(self._times, t)
        if index == 0:
            return self._values[0]
        if self._times[index] == t:
            return self._values[index]
        (t0, t1), (a, b) = self._times[index - 1:index + 1], self._values[index - 1:index + 1]
        share = (t - t0) / (t1 - t0)
        return a[0] + share * (b[0] - a[0]), a[1] + share * (b[1] - a[1])
