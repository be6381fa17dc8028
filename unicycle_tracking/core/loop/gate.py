# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
When the tracking controller commands, and what: its timing, without ROS.

:class:`CommandGate` takes what reaches the controller node -- a reference
sample, an odometry message, a watchdog tick, a fixed-rate tick, lifecycle
activation -- each with the wall time (s, monotonic) it happened at, and
returns the :class:`Publish` and :class:`Notice` events the node carries
out. The node only wires topics and timers to it.

The rules:

* one command per odometry message, for the reference at its stamp
  (:class:`~tracking.TrackingLoop`); with a ``command_period`` instead one
  per rate tick from the latest odometry, its rate limits ramping over the
  time since the last tick or watchdog zero on the node's clock (at most
  the period): a command held for one tick changes by at most one tick's
  acceleration, however seldom the odometry comes;
* with ``wait_for_reference``, odometry newer than the reference waits for
  it: until the reference catches up, or ``reference_wait`` of wall time
  counted from the later of the odometry's arrival and the first reference
  sample's (until the first one, a lockstep start, it waits on); on /clock,
  while the clock has stood still since the odometry came (lockstep: the
  simulation waits for this answer, so waiting costs it nothing), up to
  ``STILL_CLOCK_WAIT`` instead: a reference publisher that a loaded machine
  holds up for longer than ``reference_wait`` no longer makes the run
  inexact, and a dead one still gets an answer;
* odometry that stops for ``odom_timeout`` while the robot may be moving:
  a zero command at each watchdog tick until it returns; before any odometry
  nothing is published (a base never commanded stands still, and in
  lockstep a zero would be taken for an answer);
* time going backwards (odometry, or a reference older than all samples):
  every time-dependent state is reset; odometry older than the last by less
  than two control steps is late (stamp jitter, a reordering) and is
  dropped instead, as a message filter would;
* more than one publisher on ``reference``: a zero command instead of the
  law, whatever the samples say (two sources cannot both be right); more
  than one on ``cmd_vel``: a warning (the other is not ours to stop);
* inactive (lifecycle): no command at all; deactivation sends one zero;
* with ``idle_zeros`` = n > 0, once the reference is gone (none, or stale)
  n zero commands go out and then nothing -- cmd_vel is released for
  teleop, a mux or another controller, as Nav2's controller server does
  when a goal ends -- until the reference is back (the watchdog is silent
  then too: the base has had its zeros);
* every zero the gate sends itself (watchdog, deactivation, two reference
  publishers) is told to the loop, whose rate limits then ramp from it.

Notices repeat at most once per ``throttle`` seconds each (a clock going
backwards must not print 70 lines a second).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import NamedTuple

from unicycle_tracking.core.control.limits import ZERO
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop, TrackingOutput

THROTTLE = 2.0  # s between repeats of the same notice
STILL_CLOCK_WAIT = 5.0  # s (wall): the longest wait for the reference while the clock stands still


@dataclass(frozen=True, kw_only=True)
class GateConfig:
    """The timing parameters of the controller (s of wall time unless said)."""

    odom_timeout: float = 0.5
    wait_for_reference: bool = False
    reference_wait: float = 0.2
    command_period: float = 0.0  # s between fixed-rate commands; 0: one per odometry
    sim_time: bool = False  # the node runs on /clock: staleness needs the clock to move too
    idle_zeros: int = 0  # zeros sent once the reference is gone, then silence; 0: never silent


class Publish(NamedTuple):
    """Publish ``command`` stamped ``stamp_ns``; ``output`` is None for a stop (no law)."""

    command: UnicycleInput
    stamp_ns: int
    output: TrackingOutput | None = None


class HoldUntilSubscribed:
    """
    Hold the answers until the command topic is subscribed (``wait_for_cmd_vel_subscribers``).

    Only the latest answer waits (the one a lockstep simulator waits on); a
    stop, with no law output behind it, is dropped: nothing was published
    yet, so nothing moves, and a held zero would be taken for an answer.
    """

    def __init__(self) -> None:
        self.held: Publish | None = None

    def offer(self, event: Publish, ready: bool) -> list[Publish]:
        """Return what of ``event`` to publish now (``ready``: the subscribers are there)."""
        if ready:
            return [event]
        if event.output is not None:
            self.held = event
        return []

    def release(self, ready: bool) -> list[Publish]:
        """Return the held answer once ``ready``."""
        if not ready or self.held is None:
            return []
        held, self.held = self.held, None
        return [held]


class Notice(NamedTuple):
    """Something the node should log (a warning), keyed by what it is about."""

    key: str
    text: str


Event = Publish | Notice


class Odometry(NamedTuple):
    """The latest good odometry: stamp (s and ns), pose, and the node's clock when it came."""

    t: float
    stamp_ns: int
    pose: Pose
    arrived_ns: int | None = None  # None: not told (the stamp stands in)


class Throttle:
    """Say yes at most once per ``period`` seconds for each key."""

    def __init__(self, period: float = THROTTLE) -> None:
        self.period = period
        self._last: dict[str, float] = {}

    def due(self, key: str, wall: float) -> bool:
        """Return True (and remember it) if ``key`` was not said within the period."""
        if wall - self._last.get(key, -math.inf) < self.period:
            return False
        self._last[key] = wall
        return True


class CommandGate:
    """The controller's timing decisions around one :class:`TrackingLoop`."""

    def __init__(self, loop: TrackingLoop, config: GateConfig = GateConfig(),
                 active: bool = True) -> None:
        self.loop = loop
        self.config = config
        self.active = active
        self.reference_publishers = 1  # from the ROS graph; > 1 stops the robot
        self.cmd_vel_publishers = 1  # from the ROS graph, ours included; > 1 is a warning
        self.latest: Odometry | None = None
        self.last_odometry_wall = -math.inf
        self.pending_since: float | None = None  # odometry waiting for the reference
        self.first_reference_at: float | None = None  # wall time, since the last reset
        self.moving = False  # the last command published was not zero
        self.idle = 0  # zeros sent in a row because the reference is gone
        self.last_sent_ns: int | None = None  # clock: the last fixed-rate command or watchdog zero
        self.throttle = Throttle()

    # --- inputs -----------------------------------------------------------
    def on_reference(self, sample: ReferenceSample, wall: float) -> list[Event]:
        """Store a sample (reset if time went backwards); act on odometry waiting for it."""
        events = []
        if not self.loop.add_reference(sample):
            events += self._notice('reset', 'reference time went backwards: state reset', wall)
            self.reset()
            self.loop.add_reference(sample)
        if self.first_reference_at is None:
            self.first_reference_at = wall
        broken = self.loop.references.discontinuity
        if broken is not None:
            events += self._notice('jump', f'the reference jumps by {broken[0]:.3g} m / '
                                   f'{broken[1]:.3g} rad between samples: zero command until '
                                   'it continues', wall)
        if self.pending_since is not None and self.reference_caught_up():
            events += self._act(wall)
        return events

    def on_odometry(self, t: float, stamp_ns: int, pose: Pose, wall: float,
                    now_ns: int | None = None) -> list[Event]:
        """Command for this odometry, or hold it for the reference (``now_ns``: node clock)."""
        events = []
        if self.loop.odometry_out_of_order(t):
            return self._notice('late', 'odometry older than the last one: dropped', wall)
        if self.loop.odometry_goes_back(t):
            events += self._notice('reset', 'odometry time went backwards: state reset', wall)
            self.reset()
        self.last_odometry_wall = wall
        self.latest = Odometry(t, stamp_ns, pose, now_ns)
        if self.config.command_period > 0.0 or not self.active:
            return events
        if self.config.wait_for_reference and not self.reference_caught_up():
            if self.pending_since is None:
                self.pending_since = wall
            return events
        return events + self._act(wall)

    def on_rate_tick(self, wall: float, now_ns: int) -> list[Event]:
        """
        Fixed-rate mode: command from the latest odometry while it is fresh.

        ``now_ns`` is the node's clock, the one its rate timer runs on (on
        /clock: the simulation's): the command ramps over the time on it since
        the last tick or watchdog zero, at most the period.
        """
        if self.active and self.latest is not None and not self.odometry_stale(wall, now_ns):
            since = (math.inf if self.last_sent_ns is None
                     else max(now_ns - self.last_sent_ns, 0) * 1e-9)
            self.last_sent_ns = now_ns
            return self._act(wall, min(self.config.command_period, since))
        return []

    def on_watchdog(self, wall: float, now_ns: int) -> list[Event]:
        """
        Stop the robot on stale odometry; end an over-long wait for the reference.

        A robot standing still (last command zero) that waits for its first
        reference is left alone: in lockstep a zero here would be taken for
        the answer to the pending odometry.
        """
        if not self.active:
            return []
        events: list[Event] = []
        if self.cmd_vel_publishers > 1:
            events += self._notice('cmd_vel', f'{self.cmd_vel_publishers} publishers on cmd_vel: '
                                   'another node commands this robot too', wall)
        idle_wait = self.pending_since is not None and not self.moving
        if self.odometry_stale(wall, now_ns) and not idle_wait and not self.released():
            self.last_sent_ns = now_ns
            return [*events, *self._notice('watchdog', 'zero command: no odometry within '
                                           'odom_timeout', wall), self._publish(ZERO, now_ns)]
        if (self.pending_since is not None
                and (self.moving or self.first_reference_at is not None)
                and wall - max(self.pending_since, self.first_reference_at or -math.inf)
                > (STILL_CLOCK_WAIT if self.clock_stands_still(now_ns)
                   else self.config.reference_wait)):
            return events + self._act(wall)
        return events

    def clock_stands_still(self, now_ns: int) -> bool:
        """
        Return True when on /clock and the clock stands where the latest odometry found it.

        That is its arrival's clock or its stamp: a lockstep simulator's clock
        stands at the instant it stamped, whether /clock or the odometry was
        taken first.
        """
        latest = self.latest
        return (self.config.sim_time and latest is not None and latest.arrived_ns is not None
                and now_ns in (latest.arrived_ns, latest.stamp_ns))

    # --- lifecycle --------------------------------------------------------
    def activate(self) -> None:
        """Start commanding (from the next odometry)."""
        self.active = True

    def deactivate(self, now_ns: int) -> list[Event]:
        """Stop commanding: one zero command, then silence."""
        events = [self._publish(ZERO, now_ns)] if self.active else []
        self.active = False
        self.pending_since = None
        return events

    def stop(self, now_ns: int) -> list[Event]:
        """Return the last command before the process exits: zero."""
        return [self._publish(ZERO, now_ns)]

    def end_reference(self, now_ns: int) -> list[Event]:
        """
        Forget the reference (a followed path ended): a zero now, the first of ``idle_zeros``.

        The rest follow one per odometry message (the reference is gone),
        then cmd_vel is released; with ``idle_zeros`` 0 a zero answers every
        odometry until a reference comes back. Inactive: nothing.
        """
        self.loop.references.clear()
        if not self.active:
            return []
        self.idle = 1
        return [] if self.released() else [self._publish(ZERO, now_ns)]

    # --- state ------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything time-dependent."""
        self.loop.reset()
        self.pending_since = None
        self.first_reference_at = None

    def odometry_stale(self, wall: float, now_ns: int | None = None) -> bool:
        """
        Return True when odometry came once but not within odom_timeout.

        On /clock (``sim_time``, given the clock's ``now_ns``) the clock must
        also have moved odom_timeout past the odometry's arrival (its stamp,
        when the arrival's clock was not told): a simulation whose clock
        stands still (lockstep, waiting for this controller's answer, or a
        stalled machine) has no stale odometry, and a zero sent then would be
        taken for the answer to the pending step. The arrival, not the stamp:
        odometry stamped on another time source than /clock (ahead of it) is
        still stopped for; and a clock gone back behind the arrival (a
        restarted simulation) leaves wall time to decide.
        """
        if self.latest is None or wall - self.last_odometry_wall <= self.config.odom_timeout:
            return False
        if not self.config.sim_time or now_ns is None:
            return True
        arrived = self.latest.arrived_ns
        since = now_ns - (self.latest.stamp_ns if arrived is None else arrived)
        # a clock behind the odometry's arrival restarted (a clock standing still never
        # goes back): wall time decides alone
        return since < 0 or since * 1e-9 > self.config.odom_timeout

    def reference_caught_up(self) -> bool:
        """Return True when the reference reaches what the latest odometry needs."""
        latest = self.loop.references.latest
        return latest is not None and self.latest is not None and (
            latest.t >= self.loop.reference_needed_until(self.latest.t))

    def release(self) -> None:
        """Leave cmd_vel released until a reference comes (with idle_zeros > 0): no zeros."""
        if self.config.idle_zeros > 0:
            self.idle = self.config.idle_zeros + 1

    def released(self) -> bool:
        """Return True once cmd_vel is released: idle_zeros zeros went out for a gone reference."""
        return 0 < self.config.idle_zeros < self.idle

    # --- output -----------------------------------------------------------
    def _act(self, wall: float, held: float | None = None) -> list[Event]:
        """Compute and publish the command for the latest odometry (``held``: see the loop)."""
        self.pending_since = None
        odometry = self.latest
        if self.reference_publishers > 1:
            output = TrackingOutput(Status.REFERENCE_PUBLISHERS, ZERO)
            self.loop.note_stop(ZERO)
        else:
            output = self.loop.step(odometry.t, odometry.pose, held)
        events = []
        mismatch = self.loop.mismatch
        if mismatch is not None and mismatch.fault is not None:
            events += self._notice('base', mismatch.fault, wall)
        gone = output.status in (Status.NO_REFERENCE, Status.STALE_REFERENCE)
        self.idle = self.idle + 1 if gone else 0
        if self.released():
            return events  # cmd_vel released: its zeros went out
        if output.status is not Status.OK:
            text = f'zero command: {output.status.value}'
            if math.isfinite(output.reference_offset):
                text += f' (odometry stamp - reference stamp = {output.reference_offset:+.3f} s)'
            events += self._notice(output.status.name, text, wall)
        return events + [self._publish(output.command, odometry.stamp_ns, output)]

    def _publish(self, command: UnicycleInput, stamp_ns: int,
                 output: TrackingOutput | None = None) -> Publish:
        """Return the event; tell the loop of a stop it did not compute (limits ramp from it)."""
        if output is None:
            self.loop.note_stop(command)
        self.moving = command != ZERO
        return Publish(command, stamp_ns, output)

    def _notice(self, key: str, text: str, wall: float) -> list[Notice]:
        return [Notice(key, text)] if self.throttle.due(key, wall) else []
