# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A dense path (a planner's plan) driven as a unicycle along it: on its tangent, without stops.

A planner's nav_msgs/Path is a point every few centimetres along straights
and curves. Driven straight with a turn in place at each vertex
(:mod:`path_timing`) it stops every few centimetres; here it becomes one
unicycle motion (paper eq. (desired_trajectory_dynamics): Xdot_d = X_d u_d^)
that slows only where the curvature or the goal asks for it:

* **Geometry.** Each vertex of the polyline is rounded by the circular arc
  tangent to its two segments, its tangent points at L_k = min(l_{k-1}/2,
  l_k/2, tol / tan(|D_k|/4)) from the vertex (D_k the turn there, l the
  segment lengths): the arc passes L_k tan(|D_k|/4) <= ``tolerance`` inside
  the vertex, and neighbouring arcs never overlap. The result is lines and
  arcs with a continuous heading: the heading is the tangent everywhere, a
  densely sampled curve becomes arcs of (nearly) its own radius. A turn of
  more than ``CUSP`` at a vertex (the path reverses) is a cusp: the robot
  stops there and turns in place, as at a start or goal heading that needs
  it.
* **Speed.** Along the arc length s, on a grid of ``SPACING``, v(s) is the
  largest profile with v <= max_linear_speed, |Omega| = v |kappa| <=
  max_angular_speed, the lateral acceleration v^2 |kappa| <=
  ``lateral_acceleration``, |dv/dt| <= max_linear_acceleration and, on an
  arc, |dOmega/dt| = |kappa dv/dt| <= max_angular_acceleration; it starts at
  ``start_speed`` and ends at rest. The forward and backward passes
  u_j = min(cap_j, u_{j-1} + 2 a_j ds) on u = v^2 have the closed form of a
  running minimum (numpy's ``minimum.accumulate``): linear in the path's
  length. Where the curvature steps (a straight meets an arc) Omega = v kappa
  steps with it; the controller's own rate limits bound the command there.
* **Time.** t_{j+1} - t_j = 2 ds / (v_j + v_{j+1}); the rows (t, x, y, theta)
  are a :class:`~timed_poses.TimedPoses` reference (geodesic between rows:
  exact on lines and arcs).

:func:`takeover` replaces a moving reference by a new plan at its current
speed (a replan): the new plan is joined at the point nearest the current
reference, the join rounded like any vertex, so pose, heading and speed
continue; only a new plan that turns back (a cusp at the join) brakes first.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from unicycle_tracking.core.path_timing import MotionLimits
from unicycle_tracking.core.se2 import Pose, wrap_angle
from unicycle_tracking.core.timed_poses import require_finite, TimedPoses

CUSP = math.pi / 2  # rad: a sharper turn at a vertex is a stop and a turn in place
SPACING = 0.01  # m between rows of the reference (the speed profile's grid)
TURN_STEP = 0.01  # s between rows of a turn in place
MAX_ROWS = 400_000  # a longer path gets a coarser grid
MIN_LENGTH = 1e-9  # m: closer points are one
MIN_TURN = 1e-9  # rad: a smaller heading change needs no turn
LEAD_IN = 1.0  # m of the current heading behind a takeover point: it rounds the join


def _directions(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    steps = np.diff(points, axis=0)
    return np.arctan2(steps[:, 1], steps[:, 0]), np.hypot(steps[:, 0], steps[:, 1])


def distinct_points(points: Sequence[Sequence[float]]) -> np.ndarray:
    """Return the (N x 2) points with repeats (closer than MIN_LENGTH) dropped; ValueError."""
    table = np.asarray(points, dtype=float)
    if table.ndim != 2 or table.shape[1] != 2:
        raise ValueError('a path is a list of [x, y] points')
    require_finite(table, 'point')
    if len(table) == 0:
        raise ValueError('a path needs at least 2 distinct points, got 0')
    keep = np.concatenate(([True], np.hypot(*np.diff(table, axis=0).T) >= MIN_LENGTH))
    distinct = table[keep]
    if len(distinct) < 2:
        raise ValueError(f'a path needs at least 2 distinct points, got {len(distinct)}')
    return distinct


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
    forward = gain + np.minimum.accumulate(cap - gain)
    back_gain = np.concatenate(([0.0], np.cumsum((2.0 * accel * ds)[::-1])))
    backward = (back_gain + np.minimum.accumulate(cap[::-1] - back_gain))[::-1]
    return np.sqrt(np.maximum(np.minimum(forward, backward), 0.0))


def _drive_rows(path: RoundedPath, limits: MotionLimits, lateral: float, start_speed: float,
                begin: float = 0.0) -> tuple[np.ndarray, Pose]:
    """Return the times and poses driving ``path`` from arc length ``begin`` to its end."""
    length = path.total - begin
    steps = max(1, min(MAX_ROWS, math.ceil(length / SPACING)))
    s = np.linspace(begin, path.total, steps + 1)
    v = _speed_profile(path, s, limits, lateral, start_speed)
    mean = v[:-1] + v[1:]
    dt = np.where(mean > 0.0, 2.0 * (s[1] - s[0]) / np.where(mean > 0.0, mean, 1.0), 0.0)
    return np.concatenate(([0.0], np.cumsum(dt))), path.pose(s)


def _turn_rows(x: float, y: float, theta: float, turn: float,
               limits: MotionLimits) -> tuple[np.ndarray, Pose]:
    """Return times and poses of a turn in place by ``turn`` (trapezoidal rate, rest to rest)."""
    magnitude = abs(turn)
    peak, accel = limits.max_angular_speed, limits.max_angular_acceleration
    if magnitude * accel >= peak * peak:
        duration, reached = magnitude / peak + peak / accel, peak
    else:
        reached = math.sqrt(magnitude * accel)
        duration = 2.0 * reached / accel
    t = np.linspace(0.0, duration, max(2, math.ceil(duration / TURN_STEP) + 1))
    ramp = reached / accel
    angle = np.where(t < ramp, 0.5 * accel * t ** 2,
                     np.where(t > duration - ramp, magnitude - 0.5 * accel * (duration - t) ** 2,
                              0.5 * accel * ramp ** 2 + reached * (t - ramp)))
    ones = np.ones_like(t)
    return t, Pose(x * ones, y * ones, theta + math.copysign(1.0, turn) * angle)


def _parts(points: np.ndarray) -> list[np.ndarray]:
    """Split a polyline at its cusps (turns sharper than CUSP): each part is driven forward."""
    theta, _ = _directions(points)
    turn = np.abs(wrap_angle(np.diff(theta))) if len(theta) > 1 else np.zeros(0)
    cusps = np.flatnonzero(turn > CUSP) + 1  # vertex indices
    bounds = [0, *cusps.tolist(), len(points) - 1]
    return [points[a:b + 1] for a, b in zip(bounds[:-1], bounds[1:])]


class _Rows:
    """Rows of a reference, appended piece by piece with continuous times."""

    def __init__(self) -> None:
        self.t: list[np.ndarray] = []
        self.poses: list[Pose] = []
        self.end_t = 0.0

    def add(self, t: np.ndarray, poses: Pose) -> None:
        first = 1 if self.t else 0  # a piece starts where the last ended
        self.t.append(self.end_t + t[first:])
        self.poses.append(Pose(*(np.asarray(c)[first:] for c in poses)))
        self.end_t = float(self.end_t + t[-1])

    def heading(self) -> float:
        return float(self.poses[-1].theta[-1])

    def turn_to(self, heading: float, limits: MotionLimits) -> None:
        turn = float(wrap_angle(heading - self.heading()))
        if abs(turn) > MIN_TURN:
            last = self.poses[-1]
            self.add(*_turn_rows(float(last.x[-1]), float(last.y[-1]), self.heading(), turn,
                                 limits))

    def timed(self) -> TimedPoses:
        t = np.concatenate(self.t)
        x, y, theta = (np.concatenate([getattr(p, c) for p in self.poses])
                       for c in ('x', 'y', 'theta'))
        keep = np.concatenate(([True], np.diff(t) > 0.0))  # rows of no duration are one
        return TimedPoses(t[keep], x[keep], y[keep], theta[keep])


def _check(limits: MotionLimits, lateral: float, tolerance: float) -> None:
    if not (math.isfinite(lateral) and lateral > 0.0):
        raise ValueError(f'lateral acceleration: got {lateral!r}, allowed: a finite number > 0')
    if not (math.isfinite(tolerance) and tolerance > 0.0):
        raise ValueError(f'tolerance: got {tolerance!r}, allowed: a finite number > 0')


def _drive(rows: _Rows, points: np.ndarray, limits: MotionLimits, lateral: float,
           tolerance: float, start_speed: float = 0.0, begin: float = 0.0) -> None:
    """Append the rows driving ``points``, stopping and turning in place at each cusp."""
    for index, part in enumerate(_parts(points)):
        path = RoundedPath(part, tolerance)
        if rows.t:
            rows.turn_to(float(path.theta0[0]), limits)
        rows.add(*_drive_rows(path, limits, lateral, start_speed if index == 0 else 0.0,
                              begin if index == 0 else 0.0))


def time_smooth(points: Sequence[Sequence[float]], limits: MotionLimits, lateral: float,
                start_heading: float | None = None, end_heading: float | None = None,
                tolerance: float = 0.01) -> TimedPoses:
    """
    Return the reference driving the polyline ``points`` along its tangent, from rest to rest.

    ``start_heading``: turn from it in place before moving when the path
    starts elsewhere; ``end_heading``: turn to it at the end. ValueError (one
    line) on a path that cannot be driven.
    """
    _check(limits, lateral, tolerance)
    distinct = distinct_points(points)
    rows = _Rows()
    if start_heading is not None:
        first = math.atan2(*(distinct[1] - distinct[0])[::-1])
        rows.add(*_turn_rows(float(distinct[0, 0]), float(distinct[0, 1]), start_heading,
                             float(wrap_angle(first - start_heading)), limits))
    _drive(rows, distinct, limits, lateral, tolerance)
    if end_heading is not None:
        rows.turn_to(end_heading, limits)
    return rows.timed()


def takeover(current: Pose, speed: float, points: Sequence[Sequence[float]],
             limits: MotionLimits, lateral: float, end_heading: float | None = None,
             tolerance: float = 0.01) -> TimedPoses:
    """
    Return the reference that takes over from one at ``current`` moving at ``speed`` (>= 0).

    The new plan is joined after its vertex nearest ``current``: the
    polyline (current - LEAD_IN along its heading), current, the plan's
    following points, rounded as everywhere, is driven from the point
    nearest ``current`` (within ``tolerance`` of it, on a heading between
    the old and the new) at ``speed``. A join sharper than CUSP (the plan
    turns back) brakes along the current heading first and turns in place.
    """
    _check(limits, lateral, tolerance)
    plan = distinct_points(points) if len(points) >= 2 else np.asarray(points, dtype=float)
    here = np.array([current.x, current.y])
    nearest = int(np.argmin(np.hypot(*(plan - here).T)))
    ahead = plan[nearest + 1:] if nearest + 1 < len(plan) else plan[-1:]
    if np.hypot(*(ahead[0] - here)) < MIN_LENGTH:
        ahead = ahead[1:]
    rows = _Rows()
    heading = np.array([math.cos(current.theta), math.sin(current.theta)])
    if len(ahead) == 0:  # at the plan's end already: brake where it goes
        ahead = (here + heading * (speed * speed / (2.0 * limits.max_linear_acceleration)
                                   + MIN_LENGTH))[None]
    join = math.atan2(*(ahead[0] - here)[::-1])
    speed = min(max(speed, 0.0), limits.max_linear_speed)
    if abs(wrap_angle(join - current.theta)) > CUSP:
        stop = speed * speed / (2.0 * limits.max_linear_acceleration)
        if stop > MIN_LENGTH:
            _drive(rows, np.array([here, here + heading * stop]), limits, lateral, tolerance,
                   speed)
            here = here + heading * stop
        else:
            rows.add(np.zeros(1), Pose(*(np.array([c]) for c in current)))
        _drive(rows, np.vstack(([here], ahead)), limits, lateral, tolerance)
    else:
        lead = np.vstack(([here - heading * LEAD_IN, here], ahead))
        path = RoundedPath(_parts(lead)[0], tolerance)
        s = np.linspace(0.0, min(path.total, 2.0 * LEAD_IN),
                        math.ceil(2.0 * LEAD_IN / (0.1 * tolerance)) + 1)
        poses = path.pose(s)
        begin = float(s[np.argmin(np.hypot(poses.x - here[0], poses.y - here[1]))])
        _drive(rows, lead, limits, lateral, tolerance, speed, begin)
    if end_heading is not None:
        rows.turn_to(end_heading, limits)
    return rows.timed()
