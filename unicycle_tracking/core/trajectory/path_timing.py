# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A geometric path (waypoints without times) turned into a feasible unicycle reference.

The user's path -- a planner's nav_msgs/Path, a file of waypoints -- has no
times and, at its vertices, no tangent. It becomes a reference X_d(t), u_d(t)
(paper eq. (desired_trajectory_dynamics): Xdot_d = X_d u_d^, u_d = (Omega_d,
v_d, 0)) by **driving straight and turning in place**:

* the polyline is first simplified to within ``tolerance`` of the given
  points (:func:`simplify`, linear in their number), so a densely sampled
  straight stretch is one segment and a curve is a few chords no further
  than ``tolerance`` from it;
* each segment is driven along its direction with a trapezoidal speed
  profile from rest to rest (|v| <= max_linear_speed, |dv/dt| <=
  max_linear_acceleration), Omega_d = 0;
* at each vertex, and at the start and the end when a heading is given, the
  reference turns in place with a trapezoidal rate profile (|Omega| <=
  max_angular_speed, |dOmega/dt| <= max_angular_acceleration), v_d = 0.

Why this and not smoothing the corners: it is exactly a unicycle motion
that passes through every kept vertex, it starts and ends at rest, and
every limit holds by construction -- including any limit on the lateral
acceleration v * Omega, which is zero everywhere -- where a smoothed corner
cuts it (by how much depends on speed) and an arc makes Omega jump unless
clothoids are fitted. The price is time: the robot stops at every vertex,
so a curve sampled densely is driven as chords with a stop at each (coarser
``tolerance``, fewer stops). A new path replacing a moving one first brakes
along the current heading (:func:`replan_from`).

A segment flagged ``backward`` (:class:`Waypoints`, a planner's reversing
segment) is driven backing up: the heading is its direction + pi and v_d < 0.
A path of one distinct point is a turn in place to its end heading.

Every problem is one :class:`ValueError` line: no point, one point and no end
heading, a non-finite coordinate, a limit that is not a positive finite number.

Waypoint files (:func:`load_waypoints`): CSV ``x,y`` or ``x,y,theta`` (an
optional header), or YAML, a list of ``{x, y[, theta]}`` or of lists. Only
the first and last theta are used (the start and end headings): between
them the heading is the direction of travel.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Sequence

import numpy as np

from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput, wrap_angle
from unicycle_tracking.core.trajectory.timed_poses import read_rows, require_finite

LINE, TURN, BRAKE = 0, 1, 2  # BRAKE: a line from speed ``peak`` down to rest
MIN_TURN = 1e-9  # rad: a smaller heading change needs no turn
MIN_LENGTH = 1e-9  # m: consecutive points closer than this are one point
CHUNK = 128  # points compared with a polyline at once (distances_to)


@dataclass(frozen=True)
class MotionLimits:
    """Bounds the reference keeps: v, dv/dt, Omega, dOmega/dt (all > 0, finite)."""

    max_linear_speed: float
    max_linear_acceleration: float
    max_angular_speed: float
    max_angular_acceleration: float

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name}: got {value!r}, allowed: a finite number > 0')


def _trapezoid_duration(length: float, peak: float, accel: float) -> tuple[float, float]:
    """Return (duration, reached peak) of a rest-to-rest move of ``length`` >= 0."""
    if length * accel >= peak * peak:
        return length / peak + peak / accel, peak
    reached = math.sqrt(length * accel)
    return 2.0 * reached / accel, reached


@dataclass(frozen=True)
class TimedPath:
    """
    Pieces (a line or a turn in place), each rest to rest; the reference interface.

    ``pose(t)`` and ``control_input(t)`` take a time or an array of times
    (reference time, 0 at the start); after ``period`` the reference stands
    at the last pose with zero input.
    """

    start: np.ndarray  # s: each piece's start time
    duration: np.ndarray  # s
    kind: np.ndarray  # LINE, TURN or BRAKE
    x: np.ndarray  # the pose at each piece's start
    y: np.ndarray
    theta: np.ndarray
    length: np.ndarray  # signed: m along theta (LINE) or rad (TURN)
    peak: np.ndarray  # the rate reached (m/s or rad/s)
    accel: np.ndarray
    end: Pose

    @property
    def period(self) -> float:
        """Return the time (s) from the start to standing at the end."""
        return float(self.start[-1] + self.duration[-1]) if len(self.start) else 0.0

    def _progress(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return (piece, done, distance along, rate) at t; done is True after the end."""
        t = np.asarray(t, dtype=float)
        k = np.clip(np.searchsorted(self.start, t, side='right') - 1, 0, len(self.start) - 1)
        tau = np.clip(t - self.start[k], 0.0, self.duration[k])
        total, peak, accel = self.duration[k], self.peak[k], self.accel[k]
        ramp = peak / accel
        magnitude = np.abs(self.length[k])
        rising = 0.5 * accel * tau ** 2
        falling = magnitude - 0.5 * accel * (total - tau) ** 2
        cruising = 0.5 * accel * ramp ** 2 + peak * (tau - ramp)
        s = np.where(tau < ramp, rising, np.where(tau > total - ramp, falling, cruising))
        rate = np.where(tau < ramp, accel * tau,
                        np.where(tau > total - ramp, accel * (total - tau), peak))
        brake = self.kind[k] == BRAKE
        s = np.where(brake, peak * tau - 0.5 * accel * tau ** 2, s)
        rate = np.where(brake, peak - accel * tau, rate)
        sign = np.sign(self.length[k])
        return k, t >= self.period, sign * s, sign * rate

    def pose(self, t: Any) -> Pose:
        """Return X_d(t)."""
        k, done, s, _ = self._progress(t)
        line = self.kind[k] != TURN
        theta0 = self.theta[k]
        x = np.where(line, self.x[k] + s * np.cos(theta0), self.x[k])
        y = np.where(line, self.y[k] + s * np.sin(theta0), self.y[k])
        theta = np.where(line, theta0, wrap_angle(theta0 + s))
        x, y, theta = (np.where(done, e, c) for e, c in zip(self.end, (x, y, theta)))
        return Pose(x, y, theta) if np.ndim(t) else Pose(float(x), float(y), float(theta))

    def control_input(self, t: Any) -> UnicycleInput:
        """Return u_d(t) = (Omega_d, v_d): one of them zero at every instant."""
        k, done, _, rate = self._progress(t)
        rate = np.where(done, 0.0, rate)
        line = self.kind[k] != TURN
        u = UnicycleInput(np.where(line, 0.0, rate), np.where(line, rate, 0.0))
        return u if np.ndim(t) else UnicycleInput(float(u.omega), float(u.v))


def simplify(points: np.ndarray, tolerance: float, longest: float = math.inf) -> np.ndarray:
    """
    Return the vertices kept: every dropped point within ``tolerance`` of its segment.

    One pass, linear in the number of points (a sleeve, or cone, fit): from
    each kept vertex the next segment is extended point by point while its
    direction stays inside every earlier point's cone of directions within
    ``tolerance`` of it, and no earlier point lies further out than the end
    (by more than ``tolerance``): a path that turns back (0 -> 4 -> 2 m) keeps
    its far point, and a zig-zag costs no more than a straight line. No
    segment kept is longer than ``longest`` unless two points are.
    """
    count = len(points)
    xs, ys = points[:, 0].tolist(), points[:, 1].tolist()
    keep = [0]
    anchor = 0
    while anchor < count - 1:
        ax, ay = xs[anchor], ys[anchor]
        low, high, bearing, reach = -math.inf, math.inf, None, 0.0
        end = anchor + 1
        for k in range(anchor + 1, count):
            distance = math.hypot(xs[k] - ax, ys[k] - ay)
            if distance + tolerance < reach or (distance > longest and k > anchor + 1):
                break  # it came back: the far point must stay; or the segment is long enough
            if distance > tolerance:
                direction = math.atan2(ys[k] - ay, xs[k] - ax)
                if bearing is None:
                    bearing = direction
                relative = (direction - bearing + math.pi) % (2.0 * math.pi) - math.pi
                if not low <= relative <= high:
                    break
                half = math.asin(tolerance / distance)
                low, high = max(low, relative - half), min(high, relative + half)
            reach = max(reach, distance)
            end = k
        keep.append(end)
        anchor = end
    return points[keep]


def distances_to(points: np.ndarray, polyline: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return each point's distance to ``polyline``, and whether it lies behind its start.

    Behind: its nearest place on the polyline is the start, approached from
    before it (the projection on the first segment falls before the segment).
    Computed CHUNK points at a time (a chunk's arrays are chunk x segments).
    """
    a, d = polyline[:-1], np.diff(polyline, axis=0)
    length2 = np.einsum('ij,ij->i', d, d)
    gaps, behind = [], []
    for start in range(0, len(points), CHUNK):
        rel = points[start:start + CHUNK, None, :] - a[None, :, :]
        raw = np.einsum('pij,ij->pi', rel, d) / np.where(length2 > 0.0, length2, 1.0)
        share = np.clip(raw, 0.0, 1.0)
        gap = np.hypot(*(rel - share[:, :, None] * d[None, :, :]).transpose(2, 0, 1))
        nearest = np.argmin(gap, axis=1)
        rows = np.arange(len(gap))
        gaps.append(gap[rows, nearest])
        behind.append((nearest == 0) & (raw[rows, 0] < 0.0))
    return np.concatenate(gaps), np.concatenate(behind)


def distinct(points: Sequence[Sequence[float]], backward: Sequence[bool] | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the (N x 2) points without repeats and each segment's backward flag; ValueError.

    A point closer than MIN_LENGTH to the one kept before it is a repeat; a
    segment kept is flagged as the last of those it stands for (the one that
    reaches its end). ``backward`` None: every segment is driven forward.
    """
    table = np.asarray(points, dtype=float)
    if table.ndim != 2 or table.shape[1] != 2:
        raise ValueError('a path is a list of [x, y] points')
    require_finite(table, 'point')
    if len(table) == 0:
        raise ValueError('a path needs at least 1 point, got 0')
    flags = (np.zeros(len(table) - 1, dtype=bool) if backward is None
             else np.asarray(backward, dtype=bool).reshape(-1))
    if len(flags) != len(table) - 1:
        raise ValueError(f'{len(flags)} backward flags for {len(table) - 1} segments')
    moved = np.hypot(*np.diff(table, axis=0).T) >= MIN_LENGTH
    return table[np.concatenate(([True], moved))], flags[moved]


def runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """Return the (first, last) vertex indices of each run of segments driven one way."""
    changes = np.flatnonzero(np.diff(flags.astype(int))) + 1
    bounds = [0, *changes.tolist(), len(flags)]
    return list(zip(bounds[:-1], bounds[1:])) if len(flags) else []


def simplified(table: np.ndarray, flags: np.ndarray, tolerance: float,
               longest: float = math.inf, ends: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """
    Return :func:`distinct`'s points simplified within ``tolerance``, and their flags.

    Each run of segments driven one way is simplified on its own
    (:func:`simplify`, segments up to ``longest``), so every segment kept is
    driven one way and the vertices where the way changes stay; ``ends``:
    the segments on either side of such a vertex stay as they are too
    (their directions are the headings there, a planner's at a cusp).
    """
    vertices, kept = [table[:1]], []
    bounds = runs(flags)
    for index, (first, last) in enumerate(bounds):
        head = first + 1 if ends and index > 0 else first
        tail = last - 1 if ends and index < len(bounds) - 1 else last
        if tail - head < 2:
            part = table[first:last + 1]
        else:
            part = np.vstack((table[first:head], simplify(table[head:tail + 1], tolerance,
                                                          longest), table[tail + 1:last + 1]))
        vertices.append(part[1:])
        kept.extend([bool(flags[first])] * (len(part) - 1))
    return np.vstack(vertices), np.array(kept, dtype=bool)


def heading_of(direction: float, backward: bool) -> float:
    """Return the heading of a segment of ``direction``: against it when driven backward."""
    return float(wrap_angle(direction + math.pi)) if backward else direction


def time_path(points: Sequence[Sequence[float]], limits: MotionLimits,
              start_heading: float | None = None, end_heading: float | None = None,
              tolerance: float = 0.01, backward: Sequence[bool] | None = None) -> TimedPath:
    """
    Return the reference driving the polyline ``points`` (N x 2) under ``limits``.

    ``start_heading``: turn from it to the first segment before moving (the
    robot's or the path's first orientation); ``end_heading``: turn to it at
    the end; ``backward``: per segment, driven backing up. Each run of
    segments driven one way is simplified on its own. One distinct point is a
    turn in place from ``start_heading`` to ``end_heading``. ValueError (one
    line) on a path that cannot be driven.
    """
    if not (math.isfinite(tolerance) and tolerance >= 0.0):
        raise ValueError(f'tolerance: got {tolerance!r}, allowed: a finite number >= 0')
    for heading in (start_heading, end_heading):
        if heading is not None and not math.isfinite(heading):
            raise ValueError(f'heading: got {heading!r}, allowed: a finite angle')
    table, flags = distinct(points, backward)
    if len(table) < 2 and end_heading is None:
        raise ValueError(f'a path needs at least 2 distinct points, got {len(table)} (and no '
                         'end heading to turn to)')
    vertices, kept = simplified(table, flags, tolerance)
    moves = []  # (kind, x, y, theta, signed length)
    heading = start_heading if start_heading is not None or len(vertices) > 1 else end_heading
    for a, b, back in zip(vertices[:-1], vertices[1:], kept):
        direction = heading_of(math.atan2(b[1] - a[1], b[0] - a[0]), back)
        if heading is not None and abs(wrap_angle(direction - heading)) > MIN_TURN:
            moves.append((TURN, a[0], a[1], heading, float(wrap_angle(direction - heading))))
        length = math.hypot(*(b - a))
        moves.append((LINE, a[0], a[1], direction, -length if back else length))
        heading = direction
    x_end, y_end = vertices[-1]
    if end_heading is not None and abs(wrap_angle(end_heading - heading)) > MIN_TURN:
        moves.append((TURN, x_end, y_end, heading, float(wrap_angle(end_heading - heading))))
        heading = end_heading
    if not moves:  # one point, facing its end heading already: stand there
        moves.append((TURN, x_end, y_end, heading, MIN_TURN))
    return _timed(moves, limits, Pose(float(x_end), float(y_end), float(wrap_angle(heading))))


def _timed(moves: list[tuple[int, float, float, float, float]], limits: MotionLimits,
           end: Pose) -> TimedPath:
    kind, x, y, theta, length = (np.array(c, dtype=float) for c in zip(*moves))
    kind = kind.astype(int)
    peak_limit = np.where(kind == LINE, limits.max_linear_speed, limits.max_angular_speed)
    accel = np.where(kind == LINE, limits.max_linear_acceleration,
                     limits.max_angular_acceleration)
    timing = [_trapezoid_duration(abs(L), p, a) for L, p, a in zip(length, peak_limit, accel)]
    duration = np.array([d for d, _ in timing])
    peak = np.array([p for _, p in timing])
    start = np.concatenate(([0.0], np.cumsum(duration)[:-1]))
    return TimedPath(start, duration, kind, x, y, theta, length, peak, accel, end)


def replan_from(current: Pose, speed: float, points: Sequence[Sequence[float]],
                limits: MotionLimits, end_heading: float | None = None,
                tolerance: float = 0.01, backward: Sequence[bool] | None = None) -> TimedPath:
    """
    Return the reference that takes over from one moving at ``speed`` along ``current``.

    It first brakes along the current heading at max_linear_acceleration
    (v^2 / 2a of road; a speed beyond the limit counts as the limit), so the
    reference's v is continuous, then drives from where it stops to the new
    path's first point (driven as the path's first segment, forward or
    backward) and along the path.
    """
    speed = max(-limits.max_linear_speed, min(limits.max_linear_speed, speed))
    accel = limits.max_linear_acceleration
    distance = speed * abs(speed) / (2.0 * accel)  # signed, along the heading
    rest = Pose(current.x + distance * math.cos(current.theta),
                current.y + distance * math.sin(current.theta), current.theta)
    table = np.asarray(points, dtype=float).reshape(-1, 2)
    flags = None
    if backward is not None:  # the stretch to the path's first point: as its first segment
        flags = np.asarray(backward, dtype=bool).reshape(-1)
        flags = np.concatenate((flags[:1] if len(flags) else [False], flags))
    ahead = time_path(np.vstack(([[rest.x, rest.y]], table)), limits, rest.theta,
                      end_heading, tolerance, flags)
    if speed == 0.0:
        return ahead
    duration = abs(speed) / accel
    return TimedPath(
        np.concatenate(([0.0], ahead.start + duration)),
        np.concatenate(([duration], ahead.duration)),
        np.concatenate(([BRAKE], ahead.kind)),
        np.concatenate(([current.x], ahead.x)), np.concatenate(([current.y], ahead.y)),
        np.concatenate(([current.theta], ahead.theta)),
        np.concatenate(([distance], ahead.length)),
        np.concatenate(([abs(speed)], ahead.peak)),
        np.concatenate(([accel], ahead.accel)), ahead.end)


@dataclass(frozen=True)
class Waypoints:
    """
    A path's points and, when given, its start and end headings and its reversing segments.

    ``backward``: one flag per segment (None: all forward); a flagged segment
    is driven backing up, the robot facing against its travel (a planner's
    reversing segment: :func:`unicycle_tracking.ros.conversions.read_path`).
    One point (or all at one place) is a turn in place to ``end_heading``.
    """

    points: np.ndarray
    start_heading: float | None = None
    end_heading: float | None = None
    backward: np.ndarray | None = None

    def timed(self, limits: MotionLimits, tolerance: float = 0.01) -> TimedPath:
        """Return the reference driving these waypoints (:func:`time_path`)."""
        return time_path(self.points, limits, self.start_heading, self.end_heading, tolerance,
                         self.backward)

    def rest_from(self, pose: Pose) -> Waypoints:
        """
        Return what is left of these waypoints for a robot at ``pose``: from it to the same end.

        The path goes on from the vertex nearest the robot (the one after it
        when that one lies behind), starting at the robot's own heading; the
        stretch from the robot to it is driven as the segment it replaces.
        """
        here = np.array([pose.x, pose.y])
        nearest = int(np.argmin(np.hypot(*(self.points - here).T)))
        if nearest + 1 < len(self.points):
            travel = self.points[nearest + 1] - self.points[nearest]
            if float(np.dot(self.points[nearest] - here, travel)) < 0.0:
                nearest += 1  # the nearest vertex is behind the robot
        backward = None
        if self.backward is not None and len(self.backward):
            into = self.backward[max(nearest - 1, 0)]
            backward = np.concatenate(([into], self.backward[nearest:]))
        return Waypoints(np.vstack(([here], self.points[nearest:])), pose.theta,
                         self.end_heading, backward)


def load_waypoints(path: Any) -> Waypoints:
    """Read a CSV or YAML file of waypoints; ValueError (one line) on any problem."""
    rows = read_rows(path, ('x', 'y', 'theta'), 'waypoints')
    widths = {len(row) for row in rows}
    if not rows or not widths <= {2, 3} or len(widths) != 1:
        raise ValueError(f'{path}: every row needs x, y or x, y, theta (all rows alike)')
    table = np.asarray(rows, dtype=float)
    try:
        require_finite(table, 'row')
    except ValueError as error:
        raise ValueError(f'{path}: {error}') from None
    if table.shape[1] == 3:
        return Waypoints(table[:, :2], float(table[0, 2]), float(table[-1, 2]))
    return Waypoints(table)
