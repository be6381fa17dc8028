# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The simulator's three time modes, without ROS: when to step, by how much, when done.

* :class:`RealTimeClock`: a stand-in for a robot; each tick integrates over
  the wall time since the last one. Its ticks are due on a grid of
  ``period``; a tick that comes a whole period or more after its instant has
  lost the instants in between (``lost``: odometry a real base would have
  sent), and the grid moves on to the next instant still ahead.
* :class:`SimulatedClock`: the simulator owns time; each tick advances it by
  one step (``step_ns``), at whatever pace the caller ticks.
* :class:`LockstepClock`: a simulated clock that advances only when the
  command answering the current instant arrives: with a stamp, the one
  stamped with the current instant; without (plain Twist), the first command
  after the instant was sent. While nobody answers, the instant is re-sent
  every ``resend_after`` seconds of wall time (a controller that starts late
  still gets it).

:class:`RealTimePace` is real time for a simulation of fixed steps (the
physics base): how many steps the wall clock asks for, and whether the
machine keeps up with them.

A simulated clock starts at ``start_ns`` (0 unless the odometry it stamps is
older than the clock: a base whose odometry lags ``start_ns`` behind) and is
``finished`` once it has run ``duration_ns`` (0: never).
"""

from __future__ import annotations

from collections import deque
import math

PACE_WINDOW = 2.0  # s of wall time the achieved step rate is reported over
MAX_LATE = 1.0  # s the stepped time may trail the wall clock before real time has failed


class RealTimeClock:
    """Steps as long as the wall time between ticks, due every ``period`` (s)."""

    simulated = False  # time is ROS time (wall or another /clock); no /clock of its own
    lockstep = False  # steps on its timer, not on answers
    finished = False  # runs until stopped
    ends_run = False

    def sent(self, wall: float) -> None:
        """Note that an instant went out (nothing to remember in real time)."""

    def __init__(self, wall: float, period: float) -> None:
        if period <= 0.0:
            raise ValueError('period must be > 0')
        self.period = period
        self.last_tick = wall
        self.due = wall + period  # the next grid instant
        self.lost = 0  # grid instants that passed without a tick

    def tick(self, wall: float) -> float:
        """Return the step (s) since the last tick; count the grid instants it was too late for."""
        dt, self.last_tick = wall - self.last_tick, wall
        passed = max(0, math.floor((wall - self.due) / self.period))
        self.lost += passed
        self.due += (passed + 1) * self.period
        return dt

    def until_next(self, wall: float) -> float:
        """Return the wall time (s) until the next tick is due (0 when overdue)."""
        return max(0.0, self.due - wall)


class RealTimePace:
    """
    Fixed steps of ``dt`` due as the wall clock moves, and whether they keep up with it.

    Step k is due at ``start + k dt`` (wall time): :meth:`due` returns the
    steps that have come due since the last call, all of them, however late.
    :meth:`judge`, after they are stepped, compares the time stepped with
    the wall clock: the stepped time trails it by the stepping itself (and
    less than a step), which a machine that keeps up does within a tick; a
    machine that steps slower than ``1 / dt`` trails by more each tick, each
    tick longer than the one before, without bound. Past ``max_late``
    (``MAX_LATE``, 1 s) real time has failed, and :meth:`judge` says so with
    the step rate achieved over the last ``window`` of wall time
    (``PACE_WINDOW``). A rate below ``1 / dt`` by however little fails in
    the end (no tolerance on the rate to choose), one far below it within
    seconds; a stall whose steps are caught up within a tick does not (the
    base ran on through it, as a real one would, until its command timeout
    stopped it). Time stands still (:meth:`hold`) until the simulation
    starts.
    """

    def __init__(self, dt: float, wall: float, max_late: float = MAX_LATE,
                 window: float = PACE_WINDOW) -> None:
        if not (dt > 0.0 and max_late > 0.0 and window > 0.0):
            raise ValueError('dt, max_late and window must be > 0')
        self.dt = dt
        self.max_late = max_late
        self.window = window
        self.hold(wall)

    def hold(self, wall: float) -> None:
        """Let time stand still until ``wall``: step 1 is due a step later."""
        self.start = wall
        self.steps = 0  # steps due (and handed out) since start
        self._done: deque[tuple[float, int]] = deque([(wall, 0)])  # (wall, steps) when judged

    def due(self, wall: float) -> int:
        """Return the steps that have come due by ``wall`` since the last call."""
        total = math.floor((wall - self.start) / self.dt)
        count, self.steps = max(0, total - self.steps), max(total, self.steps)
        return count

    def late(self, wall: float) -> float:
        """Return how far (s) the time stepped trails the wall clock at ``wall``."""
        return wall - self.start - self.steps * self.dt

    def judge(self, wall: float) -> str | None:
        """After stepping what was due: None while keeping up, else why real time failed."""
        done = self._done
        done.append((wall, self.steps))
        while len(done) > 2 and wall - done[1][0] >= self.window:
            done.popleft()  # keep one sample at least a window old
        late = self.late(wall)
        if late <= self.max_late:
            return None
        then, steps = done[0]
        rate = (self.steps - steps) / (wall - then) if wall > then else 0.0
        return (f'real time lost: {late:.1f} s behind the wall clock, {rate:.0f} steps a second '
                f'over the last {wall - then:.1f} s against the {1.0 / self.dt:g} asked')


class PhasedClock:
    """Real-time clocks for groups of robots, their grids spread evenly over one period."""

    def __init__(self, wall: float, period: float, phases: int) -> None:
        if phases < 1:
            raise ValueError('phases must be >= 1')
        self.groups = [RealTimeClock(wall + period * (j / phases - 1.0), period)
                       for j in range(phases)]

    def next_group(self) -> int:
        """Return the group due first (the earliest, and the lowest of a tie)."""
        return min(range(len(self.groups)), key=lambda j: self.groups[j].due)

    @property
    def lost(self) -> int:
        """Return the grid instants that passed without a tick, over every group."""
        return sum(clock.lost for clock in self.groups)


class SimulatedClock:
    """Simulated time in integer nanoseconds, advanced one step at a time."""

    simulated = True  # the simulator owns /clock and publishes it
    lockstep = False

    def __init__(self, step_ns: int, duration_ns: int = 0, start_ns: int = 0) -> None:
        if step_ns <= 0 or duration_ns < 0 or start_ns < 0:
            raise ValueError('step must be > 0, duration and start >= 0')
        self.step_ns = step_ns
        self.duration_ns = duration_ns
        self.start_ns = start_ns
        self.now_ns = start_ns

    @property
    def step(self) -> float:
        """Return the step in seconds."""
        return self.step_ns * 1e-9

    def advance(self) -> float:
        """Move on by one step; return the time (s) the step started at."""
        start = self.now_ns * 1e-9
        self.now_ns += self.step_ns
        return start

    @property
    def finished(self) -> bool:
        """Return True once the duration has been simulated."""
        return self.duration_ns > 0 and self.now_ns - self.start_ns >= self.duration_ns

    @property
    def ends_run(self) -> bool:
        """Return True when publishing this instant ends the run (its duration reached)."""
        return self.finished

    def sent(self, wall: float) -> None:
        """Note that the current instant went out (a free-running clock does not wait)."""


class LockstepClock(SimulatedClock):
    """A simulated clock that waits for the answer to its current instant."""

    lockstep = True

    def __init__(self, step_ns: int, duration_ns: int = 0, resend_after: float = 1.0,
                 start_ns: int = 0) -> None:
        super().__init__(step_ns, duration_ns, start_ns)
        self.resend_after = resend_after
        self.last_sent = -math.inf

    @property
    def ends_run(self) -> bool:
        """Return False: lockstep ends once the last instant is answered, not when sent."""
        return False

    def answers(self, stamp_ns: int | None) -> bool:
        """Return True when a command stamped ``stamp_ns`` (None: unstamped) answers now."""
        return stamp_ns is None or stamp_ns == self.now_ns

    def sent(self, wall: float) -> None:
        """Note that the current instant went out at ``wall``."""
        self.last_sent = wall

    def resend_due(self, wall: float) -> bool:
        """Return True when the current instant has waited ``resend_after`` for an answer."""
        return wall - self.last_sent > self.resend_after
