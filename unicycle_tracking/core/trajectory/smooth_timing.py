# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A dense path (a planner's plan) driven as a unicycle along it: on its tangent, without stops.

A planner's nav_msgs/Path is a point every few centimetres along straights
and curves. Driven straight with a turn in place at each vertex
(:mod:`path_timing`) it stops every few centimetres; here it becomes one
unicycle motion (paper eq. (desired_trajectory_dynamics): Xdot_d = X_d u_d^)
that slows only where the curvature or the goal asks for it:

* **Geometry.** The polyline is first simplified within SIMPLIFIED x
  ``tolerance`` (:func:`~path_timing.simplify`, segments up to ``CHORD``,
  the segments either side of a change between forward and backing up kept):
  a grid planner's kinks, a few cm each, go, and a densely sampled curve
  keeps its shape. Each vertex kept is rounded by the circular arc
  tangent to its two segments, its tangent points at L_k = min(l_{k-1}/2,
  l_k/2, tol / tan(|D_k|/4)) from the vertex (D_k the turn there, l the
  segment lengths, tol the rest of ``tolerance``): the arc passes
  L_k tan(|D_k|/4) <= tol inside the vertex, and neighbouring arcs never
  overlap; the reference keeps within ``tolerance`` of the points. The
  result is lines and arcs with a continuous heading: the heading is the tangent everywhere, a
  densely sampled curve becomes arcs of (nearly) its own radius. A turn of
  more than ``CUSP`` at a vertex (the path reverses) is a cusp: the robot
  stops there and turns in place, as at a start or goal heading that needs
  it. A stretch flagged ``backward`` (:class:`~path_timing.Waypoints`, a
  planner's reversing segment) is driven backing up: heading along the
  tangent + pi, v_d = -v, Omega_d = kappa v (its own part, stops at both
  ends). One distinct point is a turn in place to the end heading.
* **Speed.** Along the arc length s, on a grid of ``SPACING``, v(s) is the
  largest profile with v <= max_linear_speed, |Omega| = v |kappa| <=
  max_angular_speed, the lateral acceleration v^2 |kappa| <=
  ``lateral_acceleration``, |dv/dt| <= max_linear_acceleration and, on an
  arc, |dOmega/dt| = |kappa dv/dt| <= max_angular_acceleration; it starts at
  ``start_speed`` and ends at rest. The forward and backward passes
  u_j = min(cap_j, u_{j-1} + 2 a_j ds) on u = v^2 have the closed form of a
  running minimum (numpy's ``minimum.accumulate``): linear in the path's
  length. Where the curvature steps (a straight meets an arc) Omega = v kappa
  steps with it, by at most sqrt(2 max_angular_acceleration STEP_LAG): the
  heading lag of a robot ramping its Omega there is then STEP_LAG. A takeover
  that cannot brake for such a cap in time is timed without them: its speed
  stays continuous.
* **Time.** Between grid points the acceleration is constant, so v is
  continuous and piecewise linear in t (t_{j+1} - t_j = 2 ds / (v_j +
  v_{j+1})); the pose is the path's at s(t) and u_d = (kappa v, v): an exact
  unicycle motion (:class:`SmoothReference`).

:func:`takeover` replaces a moving reference by a new plan at its current
speed (a replan), backing up too: the new plan is joined at the point
nearest the current reference, the join rounded like any vertex, so pose,
heading and speed continue; only a new plan that turns back (a cusp at the
join) or drives the join the other way brakes first; a plan beside the
reference is joined no closer than its distance / tan(JOIN_ANGLE). A plan
from rest at the robot's heading is joined the same way, turning in place
first only when that heading is more than ``ALIGNED`` off the join.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput, wrap_angle
from unicycle_tracking.core.trajectory.path_timing import (
    distances_to, distinct, heading_of, MIN_LENGTH, MotionLimits, simplified)

CUSP = math.pi / 2  # rad: a sharper turn at a vertex is a stop and a turn in place
SPACING = 0.01  # m between rows of the reference (the speed profile's grid)
MAX_ROWS = 400_000  # grid points of one drive: 4 km of path on the SPACING grid
MAX_CUSPS = 1_000  # stops and turns in place in one path
MIN_TURN = 1e-9  # rad: a smaller heading change needs no turn
JOIN_DISTANCE = 0.05  # m: a takeover joins the new plan no closer than this ...
JOIN_TIME = 0.5  # s: ... nor than this long at the current speed, unless it travels along it:
JOIN_SLOPE = 0.1  # rad: a vertex within this of the travel, JOIN_DISTANCE on, is joined
# rad: a plan beside the reference is joined no closer than its distance / tan(JOIN_ANGLE), so
# the join turns by about this much, not across at the speed it has (a plan from a robot off the
# reference, Nav2's once a second: joined a few cm on, each join slower than the last)
JOIN_ANGLE = 0.2
# rad: where the curvature steps (a line meets an arc) Omega steps by v |dkappa|; a robot that
# ramps its Omega at max_angular_acceleration a falls behind the reference's heading by
# (v |dkappa|)^2 / (2 a) there, so v is capped at sqrt(2 a STEP_LAG) / |dkappa| (NavFn's rounded
# corners taken at the angular speed limit put a robot 10-15 cm off them)
STEP_LAG = 0.1
# rad: a start heading this close to the direction of the join (a takeover at rest) needs no
# turn in place first; a larger difference is turned in place first: the join's
# tight rounded corner is then tracked worse (offline, RAMSETE, the 10.5 m plan of
# test_smooth_timing, max distance to it: 9.0 mm joined / 10.6 mm turned at 0.05 rad,
# 11.4 / 10.9 mm at 0.1 rad)
ALIGNED = 0.05
# the share of the tolerance taken by the plan's simplification (the points dropped); the
# rounding of the vertices kept takes the rest: the reference keeps within the tolerance
SIMPLIFIED = 0.5
CHORD = 0.1  # m: the longest segment the simplification makes (a chord of a curve: fed straight)


def _thinned(table: np.ndarray, flags: np.ndarray, tolerance: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return a plan's distinct points simplified within SIMPLIFIED x ``tolerance``, and flags.

    Segments up to CHORD long; the segments either side of a change between
    forward and backing up kept, so the headings at a planner's cusp are its own.
    """
    return simplified(table, flags, SIMPLIFIED * tolerance, CHORD, ends=True)


def _directions(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    steps = np.diff(points, axis=0)
    return np.arctan2(steps[:, 1], steps[:, 0]), np.hypot(steps[:, 0], steps[:, 1])


class RoundedPath:
    """A polyline without cusps, its vertices rounded by tangent arcs: lines and arcs."""

    def __init__(self, points: np.ndarray, tolerance: float) -> None:
        theta, length = _directions(points)
        turn = wrap_angle(np.diff(theta)) if len(theta) > 1 else np.zeros(0)
        bent = np.abs(turn) > MIN_TURN
        with np.errstate(divide='ignore'):
            by_tolerance = np.where(bent, tolerance / np.tan(np.abs(turn) / 4.0), 0.0)
        tangent = np.where(bent, np.minimum(np.minimum(length[:-1], length[1:]) / 2.0,
                                            by_tolerance), 0.0)
        radius = np.where(bent, tangent / np.tan(np.abs(turn) / 2.0 + (~bent)), np.inf)
        into = np.concatenate(([0.0], tangent))  # along segment k: cut at its start
        out = np.concatenate((tangent, [0.0]))  # and at its end
        m = len(theta)
        # pieces: line k, then arc at vertex k + 1 (zero length where unbent)
        self.x0 = np.empty(2 * m - 1)
        self.y0 = np.empty(2 * m - 1)
        self.theta0 = np.empty(2 * m - 1)
        self.length = np.empty(2 * m - 1)
        self.curvature = np.zeros(2 * m - 1)
        start = points[:-1] + into[:, None] * np.column_stack((np.cos(theta), np.sin(theta)))
        self.x0[0::2], self.y0[0::2] = start[:, 0], start[:, 1]
        self.theta0[0::2] = np.concatenate(([theta[0]], theta[0] + np.cumsum(turn)))
        self.length[0::2] = np.maximum(length - into - out, 0.0)
        if m > 1:  # (inf x 0 where unbent is masked)
            arc_start = points[1:-1] - tangent[:, None] * np.column_stack(
                (np.cos(theta[:-1]), np.sin(theta[:-1])))
            self.x0[1::2], self.y0[1::2] = arc_start[:, 0], arc_start[:, 1]
            self.theta0[1::2] = self.theta0[0::2][:-1]
            with np.errstate(invalid='ignore'):
                self.length[1::2] = np.where(bent, radius * np.abs(turn), 0.0)
            self.curvature[1::2] = np.where(bent, np.sign(turn) / np.where(bent, radius, 1.0),
                                            0.0)
        self.start = np.concatenate(([0.0], np.cumsum(self.length)[:-1]))
        self.total = float(np.sum(self.length))

    def _piece(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.start, s, side='right') - 1, 0, len(self.start) - 1)

    def pose(self, s: np.ndarray) -> Pose:
        """Return the poses at arc lengths ``s`` (an array)."""
        k = self._piece(s)
        u = np.clip(s - self.start[k], 0.0, self.length[k])
        half = 0.5 * self.curvature[k] * u
        chord = u * np.sinc(half / np.pi)  # sin(half) / half, 1 on a line
        heading = self.theta0[k] + half
        return Pose(self.x0[k] + chord * np.cos(heading), self.y0[k] + chord * np.sin(heading),
                    self.theta0[k] + 2.0 * half)

    def curvature_at(self, s: np.ndarray) -> np.ndarray:
        """Return |kappa| of the piece each arc length ``s`` falls in."""
        return np.abs(self.curvature[self._piece(s)])

    def signed_curvature_at(self, s: np.ndarray) -> np.ndarray:
        """Return kappa (positive: turning left) of the piece each arc length ``s`` falls in."""
        return self.curvature[self._piece(s)]


def _step_omega(limits: MotionLimits) -> float:
    """Return the largest step of Omega where the curvature steps (STEP_LAG)."""
    return math.sqrt(2.0 * limits.max_angular_acceleration * STEP_LAG)


def _speed_profile(path: RoundedPath, s: np.ndarray, limits: MotionLimits, lateral: float,
                   start_speed: float) -> np.ndarray:
    """Return v at the grid ``s``: the largest within every limit, from start_speed to rest."""
    ds = float(s[1] - s[0])
    middle = 0.5 * (s[:-1] + s[1:])
    kappa_step = np.maximum(path.curvature_at(middle),
                            np.maximum(path.curvature_at(s[:-1]), path.curvature_at(s[1:])))
    with np.errstate(divide='ignore'):
        cap_step = np.minimum.reduce([
            np.full_like(kappa_step, limits.max_linear_speed),
            limits.max_angular_speed / kappa_step, np.sqrt(lateral / kappa_step)])
        accel = np.minimum(limits.max_linear_acceleration,
                           limits.max_angular_acceleration / kappa_step)
    cap = np.concatenate(([cap_step[0]], np.minimum(cap_step[:-1], cap_step[1:]),
                          [cap_step[-1]])) ** 2
    cap[0] = start_speed ** 2  # the speed it already has
    cap[-1] = 0.0  # at rest at the end
    gain = np.concatenate(([0.0], np.cumsum(2.0 * accel * ds)))
    back_gain = np.concatenate(([0.0], np.cumsum((2.0 * accel * ds)[::-1])))

    def within(cap: np.ndarray) -> np.ndarray:  # the forward and backward passes on v^2
        forward = gain + np.minimum.accumulate(cap - gain)
        backward = (back_gain + np.minimum.accumulate(cap[::-1] - back_gain))[::-1]
        return np.sqrt(np.maximum(np.minimum(forward, backward), 0.0))
    # a step of the curvature, seen between two grid intervals (a piece shorter than SPACING,
    # a line between two arcs, is no step), caps v (STEP_LAG) unless the start speed cannot
    # brake for it in time (a takeover's join at speed): the reference's speed is continuous
    jump = np.concatenate(([0.0], np.abs(np.diff(path.signed_curvature_at(middle))), [0.0]))
    with np.errstate(divide='ignore'):
        stepped = np.minimum(cap, (_step_omega(limits) / jump) ** 2)
    v = within(stepped)
    return v if v[0] >= start_speed * (1.0 - 1e-12) else within(cap)


class _Drive:
    """A drive along a rounded path, v piecewise linear in t; ``backward``: backing up it."""

    def __init__(self, path: RoundedPath, s: np.ndarray, v: np.ndarray,
                 backward: bool = False) -> None:
        self.path, self.s, self.v = path, s, v
        self.backward = backward
        ds = np.diff(s)
        self.accel = (v[1:] ** 2 - v[:-1] ** 2) / (2.0 * ds)  # constant on each step
        mean = v[:-1] + v[1:]
        dt = np.where(mean > 0.0, 2.0 * ds / np.where(mean > 0.0, mean, 1.0), 0.0)
        self.t = np.concatenate(([0.0], np.cumsum(dt)))
        self.duration = float(self.t[-1])

    def _state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (s, v) at times ``t`` within the drive."""
        k = np.clip(np.searchsorted(self.t, t, side='right') - 1, 0, len(self.t) - 2)
        tau = np.clip(t - self.t[k], 0.0, self.t[k + 1] - self.t[k])
        v = self.v[k] + self.accel[k] * tau
        return np.minimum(self.s[k] + self.v[k] * tau + 0.5 * self.accel[k] * tau ** 2,
                          self.s[k + 1]), v

    def pose(self, t: np.ndarray) -> Pose:
        pose = self.path.pose(self._state(t)[0])
        return Pose(pose.x, pose.y, pose.theta + math.pi) if self.backward else pose

    def control_input(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s, v = self._state(t)  # backing up: the heading turns as the tangent does
        return self.path.signed_curvature_at(s) * v, -v if self.backward else v


class _Turn:
    """A turn in place by ``turn`` (trapezoidal rate, rest to rest)."""

    def __init__(self, x: float, y: float, theta: float, turn: float,
                 limits: MotionLimits) -> None:
        self.x, self.y, self.theta, self.sign = x, y, theta, math.copysign(1.0, turn)
        self.magnitude = abs(turn)
        self.peak, self.accel = limits.max_angular_speed, limits.max_angular_acceleration
        if self.magnitude * self.accel >= self.peak ** 2:
            self.duration = self.magnitude / self.peak + self.peak / self.accel
        else:
            self.peak = math.sqrt(self.magnitude * self.accel)
            self.duration = 2.0 * self.peak / self.accel

    def _angle_rate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = np.clip(t, 0.0, self.duration)
        ramp, total, a = self.peak / self.accel, self.duration, self.accel
        angle = np.where(t < ramp, 0.5 * a * t ** 2,
                         np.where(t > total - ramp, self.magnitude - 0.5 * a * (total - t) ** 2,
                                  0.5 * a * ramp ** 2 + self.peak * (t - ramp)))
        rate = np.where(t < ramp, a * t, np.where(t > total - ramp, a * (total - t), self.peak))
        return self.sign * angle, self.sign * rate

    def pose(self, t: np.ndarray) -> Pose:
        ones = np.ones_like(t)
        return Pose(self.x * ones, self.y * ones, self.theta + self._angle_rate(t)[0])

    def control_input(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._angle_rate(t)[1], np.zeros_like(t)


class SmoothReference:
    """
    Drives and turns in place, one after the other: the reference interface.

    ``pose(t)`` and ``control_input(t)`` take a time or an array of times
    (reference time, 0 at the start); after ``period`` the reference stands
    at the last pose with zero input. The speed is continuous and piecewise
    linear in time: |dv/dt| is within the limits between any two instants.
    """

    def __init__(self, legs: list[_Drive | _Turn]) -> None:
        self.legs = legs
        self.start = np.concatenate(([0.0], np.cumsum([leg.duration for leg in legs])))
        self.period = float(self.start[-1])

    def _legs(self, t: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.start, t, side='right') - 1, 0, len(self.legs) - 1)

    def _evaluate(self, t: object, what: str) -> tuple[np.ndarray, ...]:
        times = np.atleast_1d(np.asarray(t, dtype=float))
        index = self._legs(times)
        out = None
        for k in np.unique(index).tolist():
            mask = index == k
            values = getattr(self.legs[k], what)(np.minimum(times[mask] - self.start[k],
                                                            self.legs[k].duration))
            if out is None:
                out = [np.empty_like(times) for _ in values]
            for column, value in zip(out, values):
                column[mask] = value
        return tuple(out)

    def pose(self, t: object) -> Pose:
        """Return X_d(t)."""
        x, y, theta = self._evaluate(t, 'pose')
        if np.ndim(t):
            return Pose(x, y, theta)
        return Pose(float(x[0]), float(y[0]), float(theta[0]))

    def control_input(self, t: object) -> UnicycleInput:
        """Return u_d(t) = (Omega_d, v_d); zero after the end."""
        omega, v = self._evaluate(t, 'control_input')
        after = np.atleast_1d(np.asarray(t, dtype=float)) >= self.period
        omega, v = np.where(after, 0.0, omega), np.where(after, 0.0, v)
        return (UnicycleInput(omega, v) if np.ndim(t)
                else UnicycleInput(float(omega[0]), float(v[0])))


def _drive_leg(path: RoundedPath, limits: MotionLimits, lateral: float, start_speed: float,
               backward: bool = False) -> _Drive:
    """Return the drive along ``path`` to its end, at rest there (``backward``: backing up)."""
    steps = max(1, math.ceil(path.total / SPACING))
    s = np.linspace(0.0, path.total, steps + 1)
    return _Drive(path, s, _speed_profile(path, s, limits, lateral, start_speed), backward)


Part = tuple[np.ndarray, bool]  # a polyline without cusps, and whether it is driven backward


def _parts(points: np.ndarray, backward: np.ndarray) -> list[Part]:
    """
    Split a polyline at its cusps (turns sharper than CUSP) and where ``backward`` changes.

    ValueError (one line) for a path longer than MAX_ROWS rows of SPACING or
    with more than MAX_CUSPS cusps: its timing would take minutes and its
    rows gigabytes (the stop-and-go timing takes any length).
    """
    theta, length = _directions(points)
    total = float(np.sum(length))
    if total > MAX_ROWS * SPACING:
        raise ValueError(f'the path is {total:.6g} m long: path_timing smooth takes up to '
                         f'{MAX_ROWS * SPACING:g} m (path_timing stop takes any)')
    turn = np.abs(wrap_angle(np.diff(theta))) if len(theta) > 1 else np.zeros(0)
    cusps = np.flatnonzero(turn > CUSP) + 1  # vertex indices
    changes = np.flatnonzero(np.diff(backward.astype(int))) + 1
    bounds = sorted({0, *cusps.tolist(), *changes.tolist(), len(points) - 1})
    if len(bounds) - 2 > MAX_CUSPS:
        raise ValueError(f'the path turns back {len(bounds) - 2} times: path_timing smooth takes '
                         f'up to {MAX_CUSPS} cusps (path_timing stop takes any)')
    return [(points[a:b + 1], bool(backward[a])) for a, b in zip(bounds[:-1], bounds[1:])]


class _Legs:
    """Legs of a reference appended one by one, each starting where the last ended."""

    def __init__(self, limits: MotionLimits, start: Pose) -> None:
        self.limits, self.legs, self.end = limits, [], start

    def add(self, leg: _Drive | _Turn) -> None:
        self.legs.append(leg)
        self.end = leg.pose(np.array([leg.duration]))
        self.end = Pose(float(self.end.x[0]), float(self.end.y[0]), float(self.end.theta[0]))

    def turn_to(self, heading: float) -> None:
        turn = float(wrap_angle(heading - self.end.theta))
        if abs(turn) > MIN_TURN:
            self.add(_Turn(self.end.x, self.end.y, self.end.theta, turn, self.limits))

    def timed(self) -> SmoothReference:
        if not self.legs:  # nothing to do: stand where it is
            self.add(_Turn(self.end.x, self.end.y, self.end.theta, MIN_TURN, self.limits))
        return SmoothReference(self.legs)


def _check(limits: MotionLimits, lateral: float, tolerance: float) -> None:
    if not (math.isfinite(lateral) and lateral > 0.0):
        raise ValueError(f'lateral acceleration: got {lateral!r}, allowed: a finite number > 0')
    if not (math.isfinite(tolerance) and tolerance > 0.0):
        raise ValueError(f'tolerance: got {tolerance!r}, allowed: a finite number > 0')


def _drive(legs: _Legs, parts: list[Part], lateral: float, tolerance: float,
           start_speed: float = 0.0) -> None:
    """Append the legs driving ``parts`` (:func:`_parts`), a stop and a turn in place between."""
    for index, (part, backward) in enumerate(parts):
        path = RoundedPath(part, tolerance)
        if index > 0:
            legs.turn_to(heading_of(float(path.theta0[0]), backward))
        legs.add(_drive_leg(path, legs.limits, lateral, start_speed if index == 0 else 0.0,
                            backward))


def _first_heading(parts: list[Part]) -> float:
    """Return the heading the first part starts at (against its travel when backward)."""
    points, backward = parts[0]
    return heading_of(math.atan2(*(points[1] - points[0])[::-1]), backward)


def time_smooth(points: Sequence[Sequence[float]], limits: MotionLimits, lateral: float,
                start_heading: float | None = None, end_heading: float | None = None,
                tolerance: float = 0.01, backward: Sequence[bool] | None = None
                ) -> SmoothReference:
    """
    Return the reference driving the polyline ``points`` along its tangent, from rest to rest.

    ``start_heading`` (the robot's): the path is joined from it as a
    :func:`takeover` at rest joins it, at its first vertex JOIN_DISTANCE or
    more ahead (a planner's first point is the robot's cell, its first step
    a kink), after a turn in place to that vertex unless the heading is
    within ALIGNED of it; without one the reference starts along the first
    segment;
    ``end_heading``: turn to it at the end; ``backward``: per segment, backing
    up. One distinct point: a turn in place from ``start_heading`` to
    ``end_heading``. ValueError (one line) on a path that cannot be driven.
    """
    _check(limits, lateral, tolerance)
    table, flags = distinct(points, backward)
    if len(table) < 2:
        if end_heading is None:
            raise ValueError('a path needs at least 2 distinct points, got 1 (and no end '
                             'heading to turn to)')
        legs = _Legs(limits, Pose(float(table[0, 0]), float(table[0, 1]),
                                  end_heading if start_heading is None else start_heading))
        legs.turn_to(end_heading)
        return legs.timed()
    head, backward = _parts(table, flags)[0]
    reach = np.flatnonzero(np.hypot(*(head[1:] - head[0]).T) >= JOIN_DISTANCE)
    start = (float(table[0, 0]), float(table[0, 1]))
    if start_heading is None or not len(reach):
        parts = _parts(*_thinned(table, flags, tolerance))
        first = _first_heading(parts)
        legs = _Legs(limits, Pose(*start, first if start_heading is None else start_heading))
        legs.turn_to(first)
        _drive(legs, parts, lateral, (1.0 - SIMPLIFIED) * tolerance)
    else:  # from the robot's heading: join the path as a takeover at rest does
        legs = _Legs(limits, Pose(*start, start_heading))
        join = heading_of(math.atan2(*(head[reach[0] + 1] - head[0])[::-1]), backward)
        if abs(wrap_angle(join - start_heading)) > ALIGNED:
            legs.turn_to(join)
        _join(legs, table, flags, backward, 0.0, lateral, tolerance)
    if end_heading is not None:
        legs.turn_to(end_heading)
    return legs.timed()


def _lead_in(here: np.ndarray, heading: np.ndarray, speed: float, target: np.ndarray,
             limits: MotionLimits, lateral: float, tolerance: float) -> float:
    """
    Return how far to go on along the current heading before turning towards ``target``.

    Far enough for the rounded turn to be taken at ``speed`` (its radius at
    least speed / max_angular_speed, speed^2 / lateral and speed over the
    step of Omega STEP_LAG allows where the turn starts), or, where the
    tolerance allows only a tighter turn, to brake to that turn's speed first.
    """
    lead = 2.0 * tolerance
    for _ in range(3):  # the turn depends on the lead: a few rounds settle it
        corner = here + heading * lead
        turn = abs(float(wrap_angle(math.atan2(*(target - corner)[::-1])
                                    - math.atan2(heading[1], heading[0]))))
        if turn <= MIN_TURN:
            return lead
        radius = max(speed / limits.max_angular_speed, speed * speed / lateral,
                     speed / _step_omega(limits))
        needed = radius * math.tan(turn / 2.0)
        allowed = tolerance / math.tan(turn / 4.0)
        if needed <= allowed:
            lead = max(2.0 * needed, 2.0 * tolerance)
        else:
            tight = allowed / math.tan(turn / 2.0)
            slow = min(limits.max_angular_speed * tight, math.sqrt(lateral * tight),
                       _step_omega(limits) * tight)
            lead = 2.0 * allowed + max(speed * speed - slow * slow, 0.0) / (
                2.0 * limits.max_linear_acceleration)
        lead = min(lead, 0.5 * float(np.hypot(*(target - here))))
    return lead


def _joined(ahead: np.ndarray, here: np.ndarray, heading: np.ndarray, speed: float,
            limits: MotionLimits, lateral: float, tolerance: float, near: bool,
            aside: float = 0.0) -> int:
    """
    Return the index in ``ahead`` (the plan from its vertex nearest on) of the vertex joined.

    The first at least JOIN_TIME ahead at the current speed -- a vertex
    millimetres ahead and beside the reference would make a tight turn of the
    join (and a stop) -- or, ``near``, before it the first at least
    JOIN_DISTANCE ahead, within JOIN_SLOPE of the reference's travel and far
    enough for the lead-in's turn at the current speed (:func:`_lead_in`
    within half the way): a replan of the path the reference follows (Nav2's,
    once a second) then joins it a few cm on, not after a lead-in along the
    tangent at every replan (at JOIN_TIME, one a second cut a 1.5 m arc's
    curvature by a sixth: 8 cm off the path). :func:`takeover` joins far
    where the near join would start below the current speed (a curve soon
    after the join). ``aside``: the reference's distance from the plan; the
    join is no closer than aside / tan(JOIN_ANGLE).
    """
    offset = ahead - here
    distance = np.hypot(*offset.T)
    along = np.einsum('ij,j->i', offset, heading) / np.maximum(distance, 1e-12)
    far = max(JOIN_DISTANCE, JOIN_TIME * speed, aside / math.tan(JOIN_ANGLE))
    for index, (way, cosine) in enumerate(zip(distance, along)):
        if way >= far:
            return index
        if near and way >= JOIN_DISTANCE and cosine >= math.cos(JOIN_SLOPE) and _lead_in(
                here, heading, speed, ahead[index], limits, lateral, tolerance) < 0.5 * way:
            return index
    return len(ahead) - 1


def takeover(current: Pose, speed: float, points: Sequence[Sequence[float]],
             limits: MotionLimits, lateral: float, end_heading: float | None = None,
             tolerance: float = 0.01, backward: Sequence[bool] | None = None
             ) -> SmoothReference:
    """
    Return the reference that takes over from one at ``current`` moving at ``speed``.

    ``speed`` < 0: the reference is backing up (travelling against its
    heading). The new plan is joined at its vertex nearest ``current``
    (after it, when that vertex is already behind): the reference goes on
    along its travel for the lead-in (:func:`_lead_in`), then turns onto the
    plan, rounded as every vertex; pose, heading and speed continue. A join
    sharper than CUSP (the plan turns back), or one the plan drives the other
    way (forward against backing up), brakes along the travel first and turns
    in place. ``backward``: the plan's segments driven backing up.
    """
    _check(limits, lateral, tolerance)
    plan, flags = distinct(points, backward)
    start = min(abs(speed), limits.max_linear_speed)
    for near in (True, False):  # the near join only where it keeps the speed
        legs = _Legs(limits, current)
        _join(legs, plan, flags, speed < 0.0, start, lateral, tolerance, near)
        if end_heading is not None:
            legs.turn_to(end_heading)
        reference = legs.timed()
        if abs(float(reference.control_input(0.0).v)) >= start * (1.0 - 1e-9):
            break
    return reference


def _join(legs: _Legs, plan: np.ndarray, flags: np.ndarray, reversing: bool, speed: float,
          lateral: float, tolerance: float, near: bool = False) -> None:
    """
    Append the legs from ``legs.end`` at ``speed`` (>= 0) onto ``plan`` (:func:`takeover`).

    ``near``: the join may be a vertex a few cm on (:func:`_joined`). The
    plan is joined at one of its own vertices; what follows the join is
    simplified within SIMPLIFIED x ``tolerance`` and rounded within the rest.
    """
    rounding = (1.0 - SIMPLIFIED) * tolerance
    current = legs.end
    travel = current.theta + (math.pi if reversing else 0.0)
    here = np.array([current.x, current.y])
    heading = np.array([math.cos(travel), math.sin(travel)])
    nearest = int(np.argmin(np.hypot(*(plan - here).T)))
    # the nearest vertex is joined unless it is already behind (or at) the reference
    behind = float(np.dot(plan[nearest] - here, heading)) <= rounding
    first = nearest + 1 if behind else nearest
    if first < len(plan):
        aside = float(distances_to(here[None], plan)[0][0]) if len(plan) > 1 else 0.0
        first += _joined(plan[first:], here, heading, speed, legs.limits, lateral, rounding,
                         near, aside)
    ahead, ahead_flags = plan[first:], flags[first:]
    stop = speed * speed / (2.0 * legs.limits.max_linear_acceleration)
    if len(ahead) == 0:  # at the plan's end already: brake where it goes
        ahead, ahead_flags, into = (here + heading * (stop + 1e-6))[None], flags[:0], reversing
    else:  # driven as the plan's segment into its first vertex (one point: as it travels)
        into = bool(flags[max(first - 1, 0)]) if len(flags) else reversing
        ahead, ahead_flags = _thinned(ahead, ahead_flags, tolerance)
    join = math.atan2(*(ahead[0] - here)[::-1])
    if abs(wrap_angle(join - travel)) > CUSP or into != reversing:
        if stop > MIN_LENGTH:
            _drive(legs, [(np.array([here, here + heading * stop]), reversing)], lateral,
                   rounding, speed)
            here = here + heading * stop
        table, table_flags = distinct(np.vstack(([here], ahead)),
                                      np.concatenate(([into], ahead_flags)))
        if len(table) > 1:
            parts = _parts(table, table_flags)
            legs.turn_to(_first_heading(parts))
            _drive(legs, parts, lateral, rounding)
    else:
        lead = _lead_in(here, heading, speed, ahead[0], legs.limits, lateral, rounding)
        joined = np.vstack(([here, here + heading * lead], ahead))
        parts = _parts(joined, np.concatenate(([into, into], ahead_flags)))
        _drive(legs, parts, lateral, rounding, speed)
