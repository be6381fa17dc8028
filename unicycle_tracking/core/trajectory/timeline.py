# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
What a reference publisher sends, and when, without ROS: the counterpart of :mod:`gate`.

:class:`ReferenceTimeline` takes what reaches the publisher -- a clock tick,
an odometry message, the start and stop services, a new plan, lifecycle
pause and resume -- each with its clock time (ns), and returns the samples
to publish (:class:`Sample`) and the lines to log. The node only wires
topics, services and timers to it. Its parts:

* the sample grid (:class:`~reference_grid.SampleGrid`): which stamps are
  due, re-sent while the clock stands still (``resend_after`` of wall time
  without a publication), paused and resumed on one timeline;
* the time-scaling (:class:`~time_scaling.TimeScaling`): ``stop`` holds the
  reference (it slows to a stand over the ramp), ``start`` runs it; while
  held nothing restarts it -- a new plan included -- until ``start``;
* the lag watch (``max_lag``): odometry further than max_lag from the
  reference *at the odometry's own stamp*, or none within
  ``odom_timeout``, holds it; within half of max_lag releases it;
* the wait for the robot (:class:`WaitRule`, a followed path): the further
  the robot is behind the reference along its travel at its odometry's
  stamp (in a turn in place, the heading left to turn at TURN_LEVER m/rad),
  the slower the reference's pose runs -- at full rate within
  ``near``, at ``floor`` from ``far`` on, linear between -- while its input
  stays the plan's (:meth:`~time_scaling.TimeScaling.wait`), so a robot
  slowed downstream (a collision monitor's slowdown zone, a velocity
  smoother, a heavy load) is asked for the plan's speed where it is on the
  path, and never chases a reference across its curves;
* a speed limit (:meth:`ReferenceTimeline.limit_speed`, Nav2's
  ``speed_limit``): the rest of the reference is driven at no more than it,
  by a rate cap of the limit over the fastest reference speed within the
  ramp and the look-ahead ahead (u_r = s u_d: the path is the same, every
  speed on it scaled down, curvature kept); lifted, s ramps back to 1;
* ``start_at_robot``: the first odometry moves the curve rigidly to the
  robot and sets t = 0 there;
* plans (:class:`PlanTiming`): the first one starts from rest (held if
  stopped); a later one takes over at the first stamp not yet sent, at the
  reference's pose and speed there (:func:`~smooth_timing.takeover`, or,
  with the stop-and-go timing, :func:`~path_timing.replan_from`), so the
  samples already sent stay valid and the controller sees no jump.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import NamedTuple, Protocol

import numpy as np

from unicycle_tracking.core.geometry import plausibility
from unicycle_tracking.core.geometry.se2 import compose_poses, Pose, UnicycleInput, wrap_angle
from unicycle_tracking.core.trajectory.path_timing import (
    distances_to, MotionLimits, replan_from, Waypoints)
from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
from unicycle_tracking.core.trajectory.references import anchored_at
from unicycle_tracking.core.trajectory.smooth_timing import ALIGNED, takeover, time_smooth
from unicycle_tracking.core.trajectory.time_scaling import TimeScaling

PATH_TIMINGS = ('smooth', 'stop')
CHECKED_SAMPLES = 2000  # poses of a new reference checked against the plausible range
WAITING = 'waiting for the robot'  # the wait rule's reason to slow the reference
SPEED_LIMIT = 'speed limit'  # the speed limit's reason to slow the reference
SPEED_LOOKS = 9  # reference speeds looked at over the horizon of the speed limit
REMEMBERED_SAMPLES = 256  # samples kept for re-sending (2.5 s at 100 Hz: many windows)
TURN_LEVER = 1.0  # m/rad: a turn in place's heading lag as a lag (the wait's 3 cm: 0.03 rad)
FOLLOWED_SLACK = 1.0  # path tolerances: a plan this close to the rest of the reference is it
FOLLOWED_POSES = 1000  # a longer plan is taken over without the comparison
FOLLOWED_STEP = 0.02  # s of the reference between two of its poses compared


class Reference(Protocol):
    """A reference X_d(t), u_d(t): curves, timed poses, timed paths."""

    period: float

    def pose(self, t: float) -> Pose:
        """Return X_d(t)."""

    def control_input(self, t: float) -> UnicycleInput:
        """Return u_d(t) = (Omega_d, v_d)."""


class Sample(NamedTuple):
    """
    One reference sample: its stamp (clock ns), pose and input (already time-scaled).

    ``waiting``: the pose waits for the robot, the input is the plan's (not
    the pose's motion).
    """

    stamp_ns: int
    pose: Pose
    control_input: UnicycleInput
    waiting: bool = False


@dataclass(frozen=True)
class PlanTiming:
    """How a path without times becomes a reference (``mode`` one of PATH_TIMINGS)."""

    limits: MotionLimits
    lateral_acceleration: float = 1.0
    tolerance: float = 0.01
    mode: str = 'smooth'

    def timed(self, waypoints: Waypoints) -> Reference:
        """Return the reference driving ``waypoints`` from rest to rest (one point: a turn)."""
        if self.mode == 'stop':
            return waypoints.timed(self.limits, self.tolerance)
        return time_smooth(waypoints.points, self.limits, self.lateral_acceleration,
                           waypoints.start_heading, waypoints.end_heading, self.tolerance,
                           waypoints.backward)

    def takeover(self, current: Pose, speed: float, waypoints: Waypoints) -> Reference:
        """Return the reference that drives ``waypoints`` on from ``current`` at ``speed``."""
        if self.mode == 'stop':
            return replan_from(current, speed, waypoints.points, self.limits,
                               waypoints.end_heading, self.tolerance, waypoints.backward)
        return takeover(current, speed, waypoints.points, self.limits,
                        self.lateral_acceleration, waypoints.end_heading, self.tolerance,
                        waypoints.backward)


def check_plausible(reference: Reference) -> None:
    """Raise ValueError unless the reference stays where a controller accepts it (sampled)."""
    t = np.linspace(0.0, reference.period, CHECKED_SAMPLES)
    poses, inputs = reference.pose(t), reference.control_input(t)
    far = int(np.argmax(np.hypot(poses.x, poses.y)))
    try:
        plausibility.check_position(float(poses.x[far]), float(poses.y[far]))
        plausibility.check_twist(float(np.max(np.abs(inputs.v))),
                                 float(np.max(np.abs(inputs.omega))))
    except ValueError as error:
        raise ValueError(f'the reference leaves what a controller accepts: {error}') from None


@dataclass(frozen=True)
class LagRule:
    """Hold the reference while the robot is further than ``max_lag`` (m) or its odom is old."""

    max_lag: float
    odom_timeout: float  # s of the clock


@dataclass(frozen=True)
class WaitRule:
    """
    Wait for a robot that falls behind: the pose's rate at ``behind`` metres along the travel.

    The input stays the plan's while the pose waits, so the lag a slowed
    base settles at lies in the band: where the pose's rate equals what the
    base realises of the law's command. With RAMSETE (k = 2 zeta sqrt(b) v_d
    on a straight) at v_d = 0.45 m/s and a share a of the command realised,
    a (1 + k e / v_d) = rate(e) gives e = 0.044 m at a = 0.5 and 0.051 m at
    a = 0.3. The lag bends the law's path on a curve (the reference's
    heading is e kappa ahead of the robot's place), so the band is narrow;
    an unslowed run's lag (1.5 cm at 10 ms of latency, 2.9 cm at 40 ms in
    the core simulation of test_wait_for_robot) slows the pose little if at
    all. The floor lets the pose creep on to the plan's end, where the
    plan's speed, and with it the law's push, vanishes: the robot left
    short is then started again from where it is (path_follower). A robot
    that stands (a collision monitor's stop zone) finds the pose ahead by
    the band, the ramp's overshoot and the floor's creep (11 cm in 5 s at
    0.45 m/s): 27 cm after a stop of 5 s in the core simulation.
    """

    near: float = 0.03  # m: full rate within this
    far: float = 0.06  # m: the floor from this on
    floor: float = 0.05  # the lowest rate: the pose creeps on to its end

    def rate(self, behind: float) -> float:
        """Return the rate cap ``behind`` m behind: 1 to ``near``, linear to ``floor`` at far."""
        share = (self.far - behind) / (self.far - self.near)
        return min(1.0, max(self.floor, self.floor + share * (1.0 - self.floor)))


class ReferenceTimeline:
    """The publisher's decisions: samples, holds, lag, plans, pause and resume."""

    def __init__(self, reference: Reference | None, grid: SampleGrid, scaling: TimeScaling,
                 lag: LagRule | None = None, plans: PlanTiming | None = None,
                 start_at_robot: bool = False, resend_after: float = 0.1,
                 wait: WaitRule | None = None) -> None:
        self.reference = reference  # None: a path reference before its first plan
        self.grid = grid
        self.scaling = scaling
        self.lag = lag
        self.wait = wait
        self.plans = plans
        self.waiting_for_robot = start_at_robot
        self.resend_after = resend_after
        self.paused = True  # until resume (lifecycle activate)
        self.last_odometry_ns: int | None = None
        self.last_publication = -math.inf  # wall time (s)
        self.path_changed = True  # the lap to publish on reference_path is new
        self.speed_limit: float | None = None  # m/s the reference may drive at most
        self._remembered: dict[int, Sample] = {}  # the samples computed, by stamp
        self._remembered_for: tuple[Reference, int | None] | None = None  # (reference, start)

    # --- lifecycle --------------------------------------------------------
    def resume(self, now_ns: int) -> None:
        """Run (lifecycle activate): continue after the last sample sent."""
        self.grid.resume(now_ns)
        self.paused = False

    def pause(self, now_ns: int) -> None:
        """Stop publishing (lifecycle deactivate); the reference's time stands."""
        self.paused = True
        self.grid.pause(now_ns)

    # --- services ---------------------------------------------------------
    def start(self) -> str:
        """Release the stop hold: the reference speeds up over the ramp."""
        self.scaling.release('stop service')
        return self.state()

    def stop(self) -> str:
        """Hold the reference: it slows to a stand where it is, and stays until start."""
        self.scaling.hold('stop service')
        return self.state()

    def state(self) -> str:
        """Return 'running' or what holds the reference."""
        holds = self.scaling.holds
        return 'running' if not holds else 'holding: ' + ', '.join(sorted(holds))

    def limit_speed(self, speed: float | None) -> None:
        """Drive the rest of the reference at no more than ``speed`` (m/s); None lifts it."""
        if speed is not None and not speed > 0.0:
            raise ValueError(f'speed limit: got {speed!r}, allowed: a number > 0 (m/s) or none')
        self.speed_limit = speed
        if speed is None:
            self.scaling.release(SPEED_LIMIT)

    def _cap_speed(self, now_ns: int) -> None:
        """Cap the rate so that no speed due within the ramp and look-ahead exceeds the limit."""
        if self.speed_limit is None or self.reference is None:
            return
        tau = self._tau_at(now_ns)
        horizon = self.scaling.ramp + self.grid.lookahead_ns * 1e-9
        ahead = np.linspace(tau, min(tau + horizon, self.reference.period), SPEED_LOOKS)
        fastest = max(abs(float(self.reference.control_input(float(k)).v)) for k in ahead)
        self.scaling.cap(SPEED_LIMIT, min(1.0, self.speed_limit / fastest) if fastest > 0.0
                         else 1.0)

    # --- input ------------------------------------------------------------
    def on_odometry(self, stamp_ns: int, pose: Pose) -> list[str]:
        """Anchor the curve at the robot (start_at_robot); hold or slow it while the robot lags."""
        lines = []
        if self.waiting_for_robot and self.reference is not None:
            self.reference = anchored_at(self.reference, pose)
            self.grid.start_ns = stamp_ns
            self.waiting_for_robot = False
            self.path_changed = True
            lines.append(f'reference starts at the robot: {pose}')
        if self.lag is None and self.wait is None:
            return lines
        self.last_odometry_ns = stamp_ns
        if self.wait is not None:
            behind = self.behind_of(stamp_ns, pose)
            if behind is not None:
                self.scaling.wait(WAITING, self.wait.rate(behind))
        lag = self.lag_of(stamp_ns, pose) if self.lag is not None else None
        if lag is None:
            return lines
        if lag > self.lag.max_lag:
            if 'robot behind' not in self.scaling.holds:
                lines.append(f'robot {lag:.2f} m behind the reference: holding it')
            self.scaling.hold('robot behind')
        elif lag < 0.5 * self.lag.max_lag:
            self.scaling.release('robot behind')
        return lines

    def lag_of(self, stamp_ns: int, pose: Pose) -> float | None:
        """Return how far (m) ``pose`` is from the reference at ``stamp_ns``; None before one."""
        if self.reference is None or self.grid.start_ns is None or self.grid.next_ns is None:
            return None
        want = self.reference.pose(self._tau_at(stamp_ns))  # the reference then
        return math.hypot(pose.x - want.x, pose.y - want.y)

    def behind_of(self, stamp_ns: int, pose: Pose) -> float | None:
        """
        Return how far (m) ``pose`` is behind the reference at ``stamp_ns`` along its travel.

        The reference's position minus the robot's, on the reference's heading
        signed by its speed (a reference backing up travels against it); at a
        reference that turns in place, the heading the robot has still to turn
        at TURN_LEVER m/rad (a slowed base's turn is waited for too, and a goal's
        yaw is reached within the band: 0.03-0.06 rad); 0 at one that stands;
        negative for a robot ahead; None before a reference.
        """
        if self.reference is None or self.grid.start_ns is None or self.grid.next_ns is None:
            return None
        tau = self._tau_at(stamp_ns)
        want, u = self.reference.pose(tau), self.reference.control_input(tau)
        speed, turn = float(u.v), float(u.omega)
        if speed == 0.0:  # a turn in place: the heading left to turn, at TURN_LEVER m/rad
            return float(wrap_angle(float(want.theta) - pose.theta) * np.sign(turn) * TURN_LEVER)
        along = (math.cos(want.theta) * (want.x - pose.x)
                 + math.sin(want.theta) * (want.y - pose.y))
        return float(along * np.sign(speed))

    def new_plan(self, waypoints: Waypoints, moved: Pose | None = None) -> str:
        """
        Drive a new plan; return the line to log. ValueError (one line) leaves the old one.

        From rest if nothing was sent yet (held, if stopped); else taking
        over at the first stamp not yet sent, at the pose and speed the
        reference has there -- moved by ``moved`` (the old plan's frame in
        the new one's) when the new plan comes in another frame.
        """
        if self.plans is None:
            raise ValueError('this reference takes no plans')
        if self.reference is None or self.grid.next_ns is None:
            reference = self.plans.timed(waypoints)
            check_plausible(reference)
            self.reference = reference
            self.grid.start_ns = None  # t = 0 at the next publication
            self.scaling.restart(rate=0.0 if self.scaling.holds else 1.0)
        else:
            switch_ns = self.grid.next_ns
            then = self.scaling.at(self.grid.time_of(switch_ns))
            if moved is None and self.follows(waypoints, then.tau):
                return f'new plan: {len(waypoints.points)} poses, the path followed: kept'
            speed = then.input_rate * float(self.reference.control_input(then.tau).v)
            here = Pose(*map(float, self.reference.pose(then.tau)))
            if moved is not None:
                here = compose_poses(moved, here)
            reference = self.plans.takeover(here, speed, waypoints)
            check_plausible(reference)
            self.reference = reference
            self.grid.start_ns = switch_ns
            # the new reference starts at the speed asked (input rate 1 carries it), its
            # pose waiting as the old one's did; at rest and held it stays until start
            if speed != 0.0:
                self.scaling.restart(then.rate / then.input_rate, 1.0)
            else:
                self.scaling.restart(0.0 if self.scaling.holds else 1.0)
        self.path_changed = True
        return f'new plan: {len(waypoints.points)} poses, {self.reference.period:.1f} s'

    def follows(self, waypoints: Waypoints, tau: float) -> bool:
        """
        Return True when ``waypoints`` is the path the reference drives on from ``tau``.

        A planner replanning from the robot's pose (Nav2's bt_navigator, once
        a second) sends the path being followed again; taking it over would
        join it anew each time (a lead-in and a rounding: a kink of the fed
        curvature at every replan). It is the same path when it ends where
        the reference ends (and with its end heading, when it has one), has
        no reversing segments, every vertex ahead of the reference lies within
        FOLLOWED_SLACK path tolerances of the reference's rest, and every pose
        of that rest within as much of the plan; the vertices behind the
        reference (the robot's own place, a planner's first point) are not
        compared.
        """
        points, reference = waypoints.points, self.reference
        if len(points) < 2 or len(points) > FOLLOWED_POSES or (
                waypoints.backward is not None and bool(np.any(waypoints.backward))):
            return False
        slack = FOLLOWED_SLACK * self.plans.tolerance
        end = reference.pose(reference.period)
        if math.hypot(points[-1][0] - end.x, points[-1][1] - end.y) > slack or (
                waypoints.end_heading is not None
                and abs(wrap_angle(waypoints.end_heading - end.theta)) > ALIGNED):
            return False
        count = max(2, min(FOLLOWED_POSES,
                           math.ceil((reference.period - tau) / FOLLOWED_STEP)))
        rest = reference.pose(np.linspace(tau, reference.period, count))
        ahead = np.column_stack((rest.x, rest.y))
        off, behind = distances_to(points, ahead)
        if np.all(behind) or np.any(off[~behind] > slack):
            return False
        back, _ = distances_to(ahead, points[max(0, int(np.argmax(~behind)) - 1):])
        return bool(np.all(back <= slack))

    def restart(self, waypoints: Waypoints) -> str:
        """
        Drive ``waypoints`` from rest, from the next publication on (:meth:`new_plan`).

        For a robot left behind by a reference at rest (it arrived first): a
        law whose gains scale with the reference's speed commands nothing
        then, so the reference starts again where the robot is, its samples
        from the clock's next stamp on (those already sent ahead are
        replaced). ValueError (one line) leaves the old reference.
        """
        old, self.reference = self.reference, None
        sent, self.grid.next_ns = self.grid.next_ns, None  # its samples from now on
        try:
            line = self.new_plan(waypoints)
        except ValueError:
            self.reference, self.grid.next_ns = old, sent
            raise
        self.scaling.release(WAITING)  # it starts where the robot is
        return line

    def arrived(self, now_ns: int) -> bool:
        """Return True once the reference's time has reached its end at clock time ``now_ns``."""
        return self._tau_at(now_ns) >= self.reference.period

    def turns_in_place(self, now_ns: int) -> bool:
        """Return True while the plan itself turns in place (v = 0 before its end)."""
        tau = self._tau_at(now_ns)
        return tau < self.reference.period and float(self.reference.control_input(tau).v) == 0.0

    def _tau_at(self, stamp_ns: int) -> float:
        """
        Return the reference's own time at clock time ``stamp_ns`` (computing nothing).

        0 for a reference that starts at the next publication (a new plan from
        rest, a restart: its clock has no start yet).
        """
        if self.grid.start_ns is None:
            return 0.0
        return self.scaling.peek(self.grid.time_of(stamp_ns)).tau

    # --- output -----------------------------------------------------------
    def ready(self) -> bool:
        """Return True when there is something to publish (active, a reference, anchored)."""
        return not self.paused and not self.waiting_for_robot and self.reference is not None

    def due(self, now_ns: int, wall: float) -> list[Sample]:
        """Return the samples due at clock time ``now_ns`` (``wall``: s, monotonic)."""
        if not self.ready():
            return []
        if self.lag is not None:
            timeout_ns = self.lag.odom_timeout * 1e9
            if self.last_odometry_ns is None or now_ns - self.last_odometry_ns > timeout_ns:
                self.scaling.hold('odometry lost')
            else:
                self.scaling.release('odometry lost')
        self._cap_speed(now_ns)
        return self._samples(self.grid.due(now_ns), wall)

    def resend(self, now_ns: int, wall: float) -> list[Sample]:
        """Return what to send when the timer finds nothing new: the current samples again."""
        if not self.ready() or wall - self.last_publication <= self.resend_after:
            return []
        return self.due(now_ns, wall) or self._samples(self.grid.repeat(now_ns), wall)

    def window(self, now_ns: int, wall: float) -> list[Sample]:
        """Return the samples due, and those of this plan already sent from ``now_ns`` on."""
        if not self.ready():
            return []
        due = self.due(now_ns, wall)
        start = self.grid.start_ns  # a plan taken over: the stamps before it were the old one's
        return due + self._samples([k for k in self.grid.repeat(now_ns) if k >= start], wall)

    def _samples(self, stamps: list[int], wall: float) -> list[Sample]:
        """
        Return the samples at ``stamps``; a stamp computed before gives the same sample again.

        The new stamps are looked up on the reference at once (one look-up
        of a timed path costs about 0.15 ms, whatever its length); a sample
        is remembered by its stamp for the reference and start it was
        computed for, so a re-sent window costs no look-up at all (the
        newest REMEMBERED_SAMPLES are kept).
        """
        made_for = self._remembered_for
        if made_for is None or made_for[0] is not self.reference \
                or made_for[1] != self.grid.start_ns:
            self._remembered_for, self._remembered = (self.reference, self.grid.start_ns), {}
        new = [k for k in stamps if k not in self._remembered]
        if new:  # one look-up of the reference for all of them
            tau, rate, input_rate = np.array([self.scaling.at(self.grid.time_of(k))
                                              for k in new]).T
            pose, u = self.reference.pose(tau), self.reference.control_input(tau)
            x, y, theta, omega, v = (np.broadcast_to(np.asarray(c, dtype=float), tau.shape)
                                     for c in (*pose, u.omega * input_rate, u.v * input_rate))
            for j, stamp_ns in enumerate(new):
                self._remembered[stamp_ns] = Sample(
                    stamp_ns, Pose(float(x[j]), float(y[j]), float(theta[j])),
                    UnicycleInput(float(omega[j]), float(v[j])),
                    bool(input_rate[j] != rate[j]))
        samples = [self._remembered[k] for k in stamps]
        if len(self._remembered) > 2 * REMEMBERED_SAMPLES:
            for stamp_ns in sorted(self._remembered)[:REMEMBERED_SAMPLES]:
                del self._remembered[stamp_ns]
        if samples:
            self.last_publication = wall
        return samples
