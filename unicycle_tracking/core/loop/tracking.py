# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
One tracking step as the controller node runs it, without ROS.

Given odometry (stamp t, pose X) and the reference samples received so far,
:class:`TrackingLoop` takes the reference at t (:mod:`reference_buffer`),
the feed-forward, the control law and the speed limits, and returns the
command with the diagnostics, or a zero command with the reason when it
cannot act safely:

* no reference yet;
* no sample within ``reference_timeout`` of t, in either direction: the
  newest is older (stale), or the oldest is newer (the reference's clock runs
  ahead of the odometry's: a sample is never propagated back over more than
  ``reference_timeout``), or t falls in a gap of the stream;
* the reference jumped (:class:`~reference_buffer.Continuity`) and no sample
  has continued it yet;
* a non-finite odometry stamp or pose (the nodes drop such messages first);
* a non-finite law output, or one beyond what any wheeled robot can do
  (:mod:`plausibility`'s bounds on a twist, limits configured or not: the
  loop has diverged, e.g. on odometry that runs backwards).

The rate limits ramp from the command last *sent* (:meth:`TrackingLoop.note_stop`:
the gate's own zeros -- a watchdog stop, a deactivation -- included) over the
time the previous command was held: the step since the last odometry, at
most the control step (the median of the recent steps:
:meth:`TrackingLoop._typical_step`; neither a stop nor a gap in the odometry
lets the next command jump, and a short step among them does not slow the
ramps); none for odometry with the last one's stamp (a repeated message); or
what the caller says (``held``: a fixed-rate tick commands from the same
odometry several times).

``TrackingOutput.reference_offset`` is t minus the nearest sample's stamp,
the clock skew when the reference is ahead.

With ``mismatch`` (:class:`~base_compensation.BaseCompensation`) the law
acts on the pose predicted over the commands in flight against the
reference when the command acts (t plus the base's delay, at most the newest
sample's stamp), and its output
goes out through the base's estimated scale plus the integral action; the
diagnostics compare the odometry with the reference at t.

With an ``origin`` rule (:class:`~error_origin.FollowingOrigin`) the
controller's error origin (a law that has one: the spatial law) is the
rule's, placed and moved at the reference; without one it is the
controller's own, fixed.
"""

from __future__ import annotations

from collections import deque
import enum
import math
import statistics
from typing import NamedTuple

from unicycle_tracking.core.control.base_compensation import BaseCompensation
from unicycle_tracking.core.control.controllers.base import Controller
from unicycle_tracking.core.control.error_origin import FollowingOrigin
from unicycle_tracking.core.control.feedforward import discrete_input_from_poses, FEEDFORWARD_MODES
from unicycle_tracking.core.control.limits import CommandLimits, is_finite, limit_command, ZERO
from unicycle_tracking.core.geometry.group_error import (
    heading_error, lyapunov_pose, position_error, spatial_error_pose)
from unicycle_tracking.core.geometry.plausibility import MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.reference_buffer import (
    Continuity, ReferenceBuffer, ReferenceSample)


OUT_OF_ORDER_STEPS = 2.0  # odometry back by less than this many steps is late, not a restart
RECENT_STEPS = 16  # odometry steps remembered: their median is the control step


class Status(enum.Enum):
    """Why a command is what it is."""

    OK = 'ok'
    NO_REFERENCE = 'no reference received yet'
    STALE_REFERENCE = 'reference older than reference_timeout'
    REFERENCE_AHEAD = 'reference ahead of the odometry by more than reference_timeout'
    REFERENCE_GAP = 'no reference sample within reference_timeout of the odometry'
    REFERENCE_JUMP = 'the reference jumped and has not continued since'
    REFERENCE_PUBLISHERS = 'more than one publisher on reference'
    NON_FINITE_ODOMETRY = 'the odometry stamp or pose is not finite'
    NON_FINITE = 'the law gave a non-finite command'
    IMPLAUSIBLE_COMMAND = 'the law asked for more than any wheeled robot can do'


#: the statuses of a step whose law gave no valid command (the rest are the reference's)
LAW_FAILURES = frozenset({Status.NON_FINITE, Status.IMPLAUSIBLE_COMMAND})


class TrackingOutput(NamedTuple):
    """A command and what it was computed from (diagnostics are NaN unless OK)."""

    status: Status
    command: UnicycleInput
    reference: ReferenceSample | None = None
    spatial_error: Pose = Pose(math.nan, math.nan, math.nan)  # E, in the law's error frame
    lyapunov: float = math.nan
    position_error: float = math.nan
    heading_error: float = math.nan
    reference_offset: float = math.nan  # s: odometry stamp minus the nearest sample's
    saturated: bool = False  # the law asked for more than the speed or rate limits allow


class TrackingLoop:
    """Controller, feed-forward, limits and reference buffer of one robot."""

    def __init__(self, controller: Controller, *, feedforward: str = 'continuous',
                 limits: CommandLimits = CommandLimits(), reference_timeout: float = 0.5,
                 continuity: Continuity = Continuity(),
                 origin: FollowingOrigin | None = None,
                 mismatch: BaseCompensation | None = None) -> None:
        if feedforward not in FEEDFORWARD_MODES:
            raise ValueError(f'feedforward: got {feedforward!r}, allowed: '
                             f'{", ".join(FEEDFORWARD_MODES)}')
        self.controller = controller
        self.feedforward = feedforward
        self.limits = limits
        self.reference_timeout = reference_timeout
        self.references = ReferenceBuffer(continuity=continuity)
        self.origin = origin
        self.mismatch = mismatch  # the base's scale, steady error and delay, commanded through
        self._last_odometry_time: float | None = None
        self._last_step = math.nan
        self._steps: deque[float] = deque(maxlen=RECENT_STEPS)  # the last odometry steps
        self._previous = ZERO  # the last command sent: the rate limits start from it

    def reconfigure(self, new: 'TrackingLoop') -> None:
        """
        Take the law, feed-forward, limits, timeouts and origin rule of ``new`` (a live change).

        What this loop has learnt stays: the reference samples, the control
        step, the last command sent (the limits ramp from it), the base's
        scale, and the origin a rule of the same kind already follows.
        """
        self.controller, self.feedforward = new.controller, new.feedforward
        self.limits = new.limits
        self.reference_timeout = new.reference_timeout
        self.references.continuity = new.references.continuity
        if self.origin is not None and type(new.origin) is type(self.origin):
            self.origin.radius = new.origin.radius
        else:
            self.origin = new.origin

    def note_stop(self, command: UnicycleInput) -> None:
        """Note a command sent that :meth:`step` did not return (a stop): limits ramp from it."""
        self._previous = command
        if self.mismatch is not None:
            self.mismatch.interrupted()

    def reset(self) -> None:
        """Forget references and timing (time went backwards)."""
        self.references.clear()
        if self.origin is not None:
            self.origin.reset()
        self._restart_odometry()

    def _restart_odometry(self) -> None:
        """
        Forget the odometry's timing and the base's windows.

        The last command sent stays: the base still holds it, so the next
        commands ramp from it (the first over the reference's spacing, as at
        a start: :meth:`_step_at`).
        """
        self._last_odometry_time = None
        self._last_step = math.nan
        self._steps.clear()
        if self.mismatch is not None:
            self.mismatch.reset()

    def add_reference(self, sample: ReferenceSample) -> bool:
        """Store a reference sample; False if it is older than every stored one."""
        return self.references.add(sample)

    def odometry_goes_back(self, t: float) -> bool:
        """Return True if odometry stamped t is older than the last one."""
        return self._last_odometry_time is not None and t < self._last_odometry_time

    def odometry_out_of_order(self, t: float) -> bool:
        """
        Return True if odometry stamped t is older than the last one by less than two steps.

        Such a message is late (stamps with jitter, a reordering), not a
        clock that restarted: a replayed bag or a restarted simulation goes
        back by far more. The step is :meth:`_typical_step` (a gap does not
        widen it). Before a step is known every step back is a restart.
        """
        return (self.odometry_goes_back(t)  # only then the median: not on every message
                and self._last_odometry_time - t < OUT_OF_ORDER_STEPS * self._typical_step(t))

    def reference_needed_until(self, t: float) -> float:
        """
        Return the latest stamp the reference must reach to act on odometry at t.

        The discrete feed-forward needs the sample one step on: at t + dt, or,
        before dt is known, any sample after t (its spacing gives dt).
        """
        if self.feedforward != 'discrete':
            return t
        step = self._step_at(t)
        return t + step if step > 0.0 else math.nextafter(t, math.inf)

    def _step_at(self, t: float) -> float:
        """
        Return the control step dt at odometry stamp t: the time since the last odometry.

        Before two odometry stamps have given it, the spacing of the reference
        samples after t stands in (a lockstep run's first step: the reference
        is published on the controller's grid), else NaN (no discrete step).
        """
        if self._last_odometry_time is None or t <= self._last_odometry_time:
            if math.isnan(self._last_step):
                return self.references.spacing_after(t)
            return self._last_step
        return t - self._last_odometry_time

    def _typical_step(self, t: float) -> float:
        """
        Return the control step: the median of the last ``RECENT_STEPS`` odometry steps.

        A median, not the last step: a gap among them (a stop may have gone
        out in it) and a short step (a late message, then one on time) leave
        it alone. Before three steps are known (one of them may be a gap), the
        reference's spacing stands in; NaN when it has none.
        """
        if len(self._steps) >= 3:
            return statistics.median(self._steps)
        return self.references.spacing_after(t)

    def step(self, t: float, state: Pose, held: float | None = None) -> TrackingOutput:
        """
        Compute the command for odometry (t, X).

        ``held`` (s): how long the previous command was held before this one
        goes out, when the caller knows it (a fixed-rate tick); the rate
        limits ramp over it. None: the odometry step, as the module says.

        A zero command for a reference or law problem is a stop and is not
        rate-limited (the base's own limiter applies); the next command
        ramps from it within the acceleration limits.
        """
        if not (math.isfinite(t) and all(map(math.isfinite, state))):
            # nothing to compute from (the nodes drop such odometry before it gets here)
            output = TrackingOutput(Status.NON_FINITE_ODOMETRY, ZERO)
            self.note_stop(ZERO)
            return output
        if self.odometry_goes_back(t):
            # the gate resets first (and drops a message merely out of order); on its
            # own the loop keeps the references, whose buffer sees their own clock
            self._restart_odometry()
        if self.mismatch is not None and (self._last_odometry_time is None
                                          or t > self._last_odometry_time):
            self.mismatch.observe(t, state)
        output = self._compute(t, state, held)
        self._previous = output.command
        if self.mismatch is not None:
            if output.status is Status.OK:
                self.mismatch.note_sent(t, output.command, self.limits)
            else:
                self.mismatch.interrupted()
        return output

    def _compute(self, t: float, state: Pose, held: float | None) -> TrackingOutput:
        dt = self._step_at(t)
        if held is not None:
            rate_dt = held
        elif t == self._last_odometry_time:
            rate_dt = 0.0  # the same odometry again: no time has passed for the base
        else:
            # at most the control step: after a gap the base got the last command
            # (a watchdog's zero, say) about one step ago, not a gap ago
            typical = self._typical_step(t)
            rate_dt = min(dt, typical) if typical == typical else 0.0  # unknown: hold
        if self._last_odometry_time is None or t > self._last_odometry_time:
            self._last_step, self._last_odometry_time = dt, t
            if dt == dt:
                self._steps.append(dt)
        references = self.references
        if references.latest is None:
            return TrackingOutput(Status.NO_REFERENCE, ZERO)
        offset = references.offset(t)
        if abs(offset) > self.reference_timeout:
            status = (Status.STALE_REFERENCE if t > references.latest.t else
                      Status.REFERENCE_AHEAD if t < references.oldest.t else
                      Status.REFERENCE_GAP)
            return TrackingOutput(status, ZERO, reference_offset=offset)
        if references.discontinuity is not None:
            return TrackingOutput(Status.REFERENCE_JUMP, ZERO, reference_offset=offset)
        reference = references.at(t)
        if self.origin is not None and self.controller.has_error_frame:
            self.controller = self.controller.with_frame_origin(
                self.origin.update(reference.pose))
        # the reference and the robot's pose when the command acts
        reference_then, pose_then = reference, state
        if self.mismatch is not None and self.mismatch.delay > 0.0:
            # no further than the reference reaches (with the discrete feed-forward's step
            # after it): it is not extrapolated for the prediction
            reach = references.latest.t - t - (dt if self.feedforward == 'discrete' else 0.0)
            horizon = min(self.mismatch.delay, max(0.0, reach))
            reference_then = references.at(t + horizon)
            pose_then = self.mismatch.predict(t, state, horizon)
        u_d = reference_then.control_input
        if self.feedforward == 'discrete' and dt > 0.0 and not reference_then.waiting:
            u_d = discrete_input_from_poses(reference_then.pose,
                                            references.at(reference_then.t + dt).pose, dt)
            u_d = UnicycleInput(float(u_d.omega), float(u_d.v))
        wanted = self.controller.command(pose_then, reference_then.pose, u_d)
        if self.mismatch is not None:
            wanted = self.mismatch.compensate(wanted, u_d)
        if not is_finite(wanted):
            return TrackingOutput(Status.NON_FINITE, ZERO, reference, reference_offset=offset)
        if abs(wanted.v) > MAX_LINEAR_SPEED or abs(wanted.omega) > MAX_ANGULAR_SPEED:
            return TrackingOutput(Status.IMPLAUSIBLE_COMMAND, ZERO, reference,
                                  reference_offset=offset)
        command = limit_command(wanted, self._previous, rate_dt, self.limits)
        error = spatial_error_pose(*_in_error_frame(self.controller, state, reference.pose))
        return TrackingOutput(Status.OK, command, reference, error, lyapunov_pose(error),
                              position_error(state, reference.pose),
                              heading_error(state, reference.pose), offset, command != wanted)


def _in_error_frame(controller: Controller, *poses: Pose) -> list[Pose]:
    """Return poses relative to the controller's error origin ((0, 0) for a law without one)."""
    ox, oy = controller.frame_origin
    return [Pose(p.x - ox, p.y - oy, p.theta) for p in poses]
