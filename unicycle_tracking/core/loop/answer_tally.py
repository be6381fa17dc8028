# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Cycle by cycle: was a base's odometry answered before its next one went out.

A control cycle is one odometry message and the command that answers it. It
is *missed* when the base sends its next odometry before the answer came: the
base then moves on an old command. The base (a simulator) counts, per robot:

* ``sent``: odometry messages sent;
* ``answered``: those answered within their cycle. With TwistStamped the
  answer is the command stamped like the odometry (exact); with plain Twist,
  the first command after it (an answer late by a whole cycle is then taken
  for the next cycle's, so use TwistStamped to measure);
* ``unanswered``: cycles that ended without their answer (missed);
* ``other``: commands that answered no open cycle (late answers, a
  watchdog's stop, a second command in a cycle);
* ``slowest``: the longest wait (s) from an odometry to its answer since the
  report before: how close the answers come to the end of their cycle.

:meth:`FleetTally.report` sums a fleet's tallies into one diagnostic status:
the totals since start (a reader takes differences over any window), and a
warning when a cycle was missed, or the base itself lost a tick, since the
last report.
"""

from __future__ import annotations

from unicycle_tracking.core.loop.health import HealthReport, Level


class AnswerTally:
    """One robot's odometry and the commands that answered it."""

    def __init__(self) -> None:
        self.sent = 0
        self.answered = 0
        self.unanswered = 0
        self.other = 0
        self.slowest = 0.0
        self._open: int | None = None  # the stamp (ns) of the odometry awaiting its answer
        self._sent_at = 0.0  # when it went out (s, the caller's clock)

    def odometry(self, stamp_ns: int, wall: float) -> None:
        """Count an odometry stamped ``stamp_ns`` sent at ``wall``; the cycle before it ends."""
        if self._open is not None:
            self.unanswered += 1
        self._open, self._sent_at = stamp_ns, wall
        self.sent += 1

    def command(self, stamp_ns: int | None, wall: float) -> None:
        """Count a command, stamped (TwistStamped) or not (None), that arrived at ``wall``."""
        if self._open is not None and stamp_ns in (None, self._open):
            self.answered += 1
            self.slowest = max(self.slowest, wall - self._sent_at)
            self._open = None
        else:
            self.other += 1


class FleetTally:
    """Every robot's tally, and the reports made from them."""

    def __init__(self, robots: int) -> None:
        self.robots = [AnswerTally() for _ in range(robots)]
        self._reported = (0, 0)  # unanswered and lost ticks at the last report

    def report(self, lost_ticks: int) -> HealthReport:
        """Return the totals since start; WARN when a cycle or a tick was lost since the last."""
        unanswered = sum(t.unanswered for t in self.robots)
        new_unanswered = unanswered - self._reported[0]
        new_lost = lost_ticks - self._reported[1]
        self._reported = (unanswered, lost_ticks)
        problems = []
        if new_unanswered:
            problems.append(f'{new_unanswered} odometry unanswered within its cycle')
        if new_lost:
            problems.append(f'{new_lost} simulator ticks lost (the simulator was late)')
        tallies = self.robots
        slowest = max(t.slowest for t in tallies)
        for tally in tallies:
            tally.slowest = 0.0
        return HealthReport(
            Level.WARN if problems else Level.OK, '; '.join(problems) or 'every cycle answered',
            {'robots': str(len(tallies)),
             'odometry sent': str(sum(t.sent for t in tallies)),
             'answered in cycle': str(sum(t.answered for t in tallies)),
             'unanswered': str(unanswered),
             'other commands': str(sum(t.other for t in tallies)),
             'robots with unanswered': str(sum(t.unanswered > 0 for t in tallies)),
             'simulator ticks lost': str(lost_ticks),
             'slowest answer since the last report (ms)': f'{1e3 * slowest:.2f}'})
