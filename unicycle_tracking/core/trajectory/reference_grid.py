# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Which reference samples a publisher sends, and when: the sample grid, without ROS.

Samples are stamped on the grid ``start + k * period`` (clock nanoseconds)
and describe the reference at t = stamp - start. At clock time ``now``,
:meth:`SampleGrid.due` returns every grid stamp not yet sent up to ``now +
lookahead``: a late timer callback (the clock moved on meanwhile) leaves no
gap, since a controller asks for the reference at every odometry stamp. The
grid restarts at ``now`` after the clock went backwards or jumped ahead by
more than ``max_catch_up`` (a burst of stale samples helps nobody).
:meth:`SampleGrid.repeat` gives the samples from ``now`` to the last one sent,
for re-sending while the clock stands still (a lockstep start).
:meth:`pause` and :meth:`resume` hold the reference's own time: after a pause
the reference continues from the last sample sent, on later stamps.
"""

from __future__ import annotations


class SampleGrid:
    """The grid of reference stamps of one publisher."""

    def __init__(self, period_ns: int, lookahead_ns: int = 0,
                 max_catch_up_ns: int = 1_000_000_000, start_ns: int | None = None) -> None:
        if period_ns <= 0 or lookahead_ns < 0:
            raise ValueError('period must be > 0 and lookahead >= 0')
        self.period_ns = period_ns
        self.lookahead_ns = lookahead_ns
        self.max_catch_up_ns = max_catch_up_ns
        self.start_ns = start_ns  # clock time of t = 0; None: the first due()
        self.next_ns: int | None = None  # the next grid stamp to send
        self.paused_at: int | None = None

    def time_of(self, stamp_ns: int) -> float:
        """Return the reference's own time t (s) of a grid stamp."""
        return (stamp_ns - self.start_ns) * 1e-9

    def at_or_after(self, stamp_ns: int) -> int:
        """Return the first grid stamp at or after ``stamp_ns``."""
        steps = -(-(stamp_ns - self.start_ns) // self.period_ns)
        return self.start_ns + steps * self.period_ns

    def due(self, now_ns: int) -> list[int]:
        """Return the stamps to send now (each once), up to now + lookahead."""
        if self.paused_at is not None:
            return []
        if self.start_ns is None:
            self.start_ns = now_ns
        horizon = now_ns + self.lookahead_ns
        if (self.next_ns is None or self.next_ns > horizon + self.period_ns
                or horizon - self.next_ns > self.max_catch_up_ns):
            self.next_ns = self.at_or_after(now_ns)
        stamps = list(range(self.next_ns, horizon + 1, self.period_ns))
        if stamps:
            self.next_ns = stamps[-1] + self.period_ns
        return stamps

    def repeat(self, now_ns: int) -> list[int]:
        """Return the stamps already sent from ``now`` on (to re-send while the clock stands)."""
        if self.next_ns is None or self.paused_at is not None:
            return []
        return list(range(self.at_or_after(now_ns), self.next_ns, self.period_ns))

    def pause(self, now_ns: int) -> None:
        """Hold the reference's time at ``now`` (nothing is due until :meth:`resume`)."""
        if self.paused_at is None:
            self.paused_at = now_ns

    def resume(self, now_ns: int) -> None:
        """
        Continue the reference's time from where it stood when :meth:`pause` held it.

        Where it stood is the last sample sent, which may lie up to a
        lookahead after the pause: the next sample continues from it, on a
        stamp no earlier than ``now`` (the grid moves on by whole periods),
        and never on a stamp already sent, so a receiver never sees two
        timelines. A pause shorter than the lookahead moves nothing.
        """
        if self.paused_at is None:
            return
        paused_at, self.paused_at = self.paused_at, None
        if self.start_ns is None:
            return
        if self.next_ns is None:  # nothing sent yet: t = 0 moves by the pause
            self.start_ns += now_ns - paused_at
            return
        first = self.at_or_after(now_ns)
        if first > self.next_ns:
            shift = first - self.next_ns
            self.start_ns += shift
            self.next_ns += shift
