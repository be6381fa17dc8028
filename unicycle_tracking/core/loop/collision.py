# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Obstacles on the path ahead, without ROS: the local costmap's part of Nav2's controller server.

Nav2's ``controller_server`` hosts the local costmap; its controllers check
the robot's footprint against it along the motion ahead (Regulated Pure
Pursuit's ``use_collision_detection`` and
``max_allowed_time_to_collision_up_to_carrot``), and the costmap publishes
the footprint (``local_costmap/published_footprint``) that the collision
monitor's footprint polygon reads. Taking the server's place, this module
does both from a costmap published by Nav2's standalone costmap node.

* **The footprint** (:class:`Footprint`) is costmap_2d's: the ``footprint``
  parameter, a string ``"[[x1, y1], [x2, y2], ...]"`` of at least three
  points in ``base_link`` (m), or, when it is ``"[]"`` (Nav2's default) or
  empty, a circle of ``robot_radius`` (default 0.1 m) as the 16-point
  polygon of ``makeFootprintFromRadius``; every point moved
  ``footprint_padding`` (default 0.01 m) away from each axis
  (``padFootprint``). Nav2 falls back to the radius, with an error, on a
  footprint it cannot read; here such a value is refused (ValueError in one
  line; :func:`footprint_setting` is the setting's check).
  :meth:`Footprint.at` is the padded polygon at a pose, as costmap_2d_ros
  publishes it on ``published_footprint``: in the costmap's global frame
  (``odom``) at the robot's pose, stamped as that pose; the collision
  monitor's ``FootprintSubscriber`` moves it back into the base frame with
  TF at that stamp.
* **The grid** (:class:`CostmapGrid`) is a ``nav_msgs/OccupancyGrid`` as
  costmap_2d's publisher writes it: 0 free, 1 to 98 the scaled costs, 99
  inscribed, 100 lethal, -1 unknown (``nav2_msgs/Costmap``'s raw costs map
  onto these by the same table, :data:`OCCUPANCY_OF_COST`), row-major from
  cell (0, 0) at ``origin``. A footprint collides where it covers a lethal
  cell (100), as RPP's collision checker (a footprint cost >= LETHAL): the
  inscribed cost (99) marks centres whose inscribed circle touches an
  obstacle, which the polygon itself checks exactly. Unknown (-1) is free:
  with Nav2's default ``track_unknown_space: false`` a local costmap has no
  unknown cells, and with it true RPP counts an unknown footprint as no
  collision. Points off the grid are free too, as in RPP (which warns that
  the costmap is too small to check as far ahead; :meth:`FootprintCheck.covers`).
  Updates (``costmap_updates`` / ``costmap_raw_updates``: the cells that
  changed, which is all the publisher sends while the grid has not moved
  unless ``always_send_full_costmap`` is set) patch it
  (:meth:`CostmapGrid.patched`).
* **The check** (:meth:`FootprintCheck.first_collision`): the reference's
  poses from the last sample sent on (:func:`committed_tau`), for
  ``max_allowed_time_to_collision`` seconds of its own (planned) time --
  RPP projects the current command as far -- and at least as far as the
  reference needs to stop short from the plan's top speed
  (:func:`reference_ahead`: half a cell apart, also where it turns in
  place); the footprint sampled half a cell apart (its outline at every
  pose, its inside at the first) and looked up on the grid at once
  (numpy); the first pose that covers a lethal cell, its time and distance
  along the reference, or None.
* **The guard** (:class:`CollisionGuard`) turns that into a rate cap of the
  reference's time scaling (``core/trajectory/time_scaling``), reason
  :data:`OBSTACLE`: the highest rate from which the scaling can still bring
  the reference to a stand ``margin`` short of the last free pose, one
  control tick after the decision, ramping down no faster than the
  scaling's ``ramp`` allows nor than ``deceleration`` at the plan's speed
  ahead -- the reference stops short of the obstacle rather than enter it.
  Where the cap falls below :data:`BLOCKED_RATE` it is 0 and the reference
  is *blocked*; blocked for ``collision_patience`` seconds (a replan does
  not restart the clock) the goal aborts with NO_VALID_CONTROL (106: the
  error RPP's "collision ahead" gives; Nav2's server, given a
  ``failure_tolerance``, waits that long with zeros, then answers
  PATIENCE_EXCEEDED); once the cells clear the cap is lifted and the
  scaling ramps back by itself.
* **A stale costmap** -- none newer within its publisher's period (the
  median of its recent stamp steps; 1 s before two were seen) plus
  ``costmap_update_timeout`` (Nav2's controller-server name, 0.3 s) -- holds
  the reference (reason :data:`STALE`) with a warning: the obstacles are
  unknown. Nav2's controller server fails the goal at once
  (CONTROLLER_TIMED_OUT, "Costmap timed out waiting for update"); here it
  waits ``collision_patience`` first, then fails with the same code, so a
  costmap node that hiccups does not end the goal.
* **Without a costmap** nothing is checked and the reference runs as
  before (:class:`CollisionWatch` says so once), as controller_server with
  RPP's ``use_collision_detection: false``.

:class:`CollisionWatch` puts the pieces together for ``path_follower``
(:class:`CollisionConfig`: the settings).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
import re
from typing import Any, NamedTuple, Protocol

import numpy as np

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.transform_watch import TransformWatch

LETHAL = 100  # OccupancyGrid value of costmap_2d's LETHAL_OBSTACLE (254)
INSCRIBED = 99  # ... of INSCRIBED_INFLATED_OBSTACLE (253)
UNKNOWN = -1  # ... of NO_INFORMATION (255)
RADIUS_POINTS = 16  # makeFootprintFromRadius: a circle as a 16-point polygon
NO_FOOTPRINT = '[]'  # Nav2's default footprint: use robot_radius
MAX_FOOTPRINT_EXTENT = 100.0  # m from base_link: no ground robot is larger
MAX_POSES = 400  # poses checked ahead at most (1 s at 10 m/s on a 5 cm grid)
MAX_STRETCH = 10.0  # the horizon is stretched at most this much to cover a distance
SPEED_LOOKS = 33  # speeds read over the horizon to choose the spacing of the poses
MAX_CELLS = 25_000_000  # cells of a grid taken (5,000 x 5,000: a local costmap is far smaller)
FIRST_WAIT = 1.0  # s the first costmap may be old while its publisher's period is unknown
STOP_MARGIN = 0.05  # m the reference stops short of the last free pose
BLOCKED_RATE = 0.05  # a rate cap below this is a stand: the reference is blocked
OBSTACLE = 'obstacle ahead'  # the guard's reason to cap the reference's rate
STALE = 'costmap stale'  # ... to hold it while the costmap is old
NO_VALID_CONTROL = 106  # nav2_msgs/action/FollowPath.Result: a collision ahead (RPP)
CONTROLLER_TIMED_OUT = 107  # ... the costmap was not current in time

# costmap_2d's cost_translation_table: raw cost (0..255) -> OccupancyGrid value
OCCUPANCY_OF_COST = np.array(
    [0] + [1 + (97 * (i - 1)) // 251 for i in range(1, 253)] + [INSCRIBED, LETHAL, UNKNOWN],
    dtype=np.int8)


# --- the footprint ---------------------------------------------------------------------------
_TOKENS = re.compile(r'\s*(\[|\]|,|[^\[\],\s]+)')


def parse_footprint(text: str) -> np.ndarray | None:
    """
    Return Nav2's ``footprint`` string as an (N, 2) array (m, base_link); None for "[]" or "".

    None means a circle of ``robot_radius`` (a blank string or "[ ]" too).

    The syntax is nav2_util's ``parseVVF``: ``[[x1, y1], [x2, y2], ...]``,
    commas and blanks between the items. ValueError (one line) unless there
    are at least three points of two finite numbers each, within
    MAX_FOOTPRINT_EXTENT, enclosing an area.
    """
    if not isinstance(text, str):
        raise ValueError('a string')
    if text.strip() in ('', NO_FOOTPRINT):
        return None
    points: list[list[float]] = []
    depth, position = 0, 0
    for match in _TOKENS.finditer(text):
        if match.start() != position:
            break
        position = match.end()
        token = match.group(1)
        if token == '[':
            depth += 1
            if depth > 2:
                raise ValueError('arrays nested deeper than [[x, y], ...]')
            if depth == 2:
                points.append([])
        elif token == ']':
            depth -= 1
            if depth < 0:
                raise ValueError('more ] than [')
        elif token != ',':
            if depth != 2:
                raise ValueError(f'a number outside a point: {token!r}')
            try:
                points[-1].append(float(token))
            except ValueError:
                raise ValueError(f'not a number: {token!r}') from None
    if text[position:].strip():
        raise ValueError(f'cannot read {text[position:].strip()[:20]!r}')
    if depth != 0:
        raise ValueError('an unterminated array')
    if not points:
        return None  # "[ ]": no footprint either
    if len(points) < 3:
        raise ValueError(f'{len(points)} points: a footprint has at least 3')
    if any(len(point) != 2 for point in points):
        raise ValueError('each point is a pair [x, y]')
    polygon = np.array(points, dtype=float)
    if not np.all(np.isfinite(polygon)) or np.max(np.abs(polygon)) > MAX_FOOTPRINT_EXTENT:
        raise ValueError(f'a point not finite or beyond {MAX_FOOTPRINT_EXTENT:g} m')
    if abs(_area(polygon)) < 1e-9:
        raise ValueError('the points enclose no area')
    return polygon


def footprint_setting(value: Any) -> str:
    """Accept Nav2's ``footprint``: "[]" (a circle of robot_radius) or "[[x, y], ...]" (m)."""
    try:
        parse_footprint(value)
    except ValueError as error:
        raise ValueError(f'allowed: "[]" (use robot_radius) or "[[x1, y1], [x2, y2], ...]" '
                         f'of at least 3 points in base_link (m); {error}') from None
    return value


def _area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Return which of ``points`` (M, 2) lie inside ``polygon`` (N, 2): even-odd rule."""
    x, y = points[:, :1], points[:, 1:]
    x1, y1 = polygon[:, 0], polygon[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    crosses = (y1 > y) != (y2 > y)
    with np.errstate(divide='ignore', invalid='ignore'):
        at = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
    return np.count_nonzero(crosses & (x < at), axis=1) % 2 == 1


@dataclass(frozen=True, eq=False)
class Footprint:
    """The robot's padded footprint: a polygon (N, 2) in base_link (m), as costmap_2d pads it."""

    points: np.ndarray

    @classmethod
    def from_parameters(cls, footprint: str = NO_FOOTPRINT, robot_radius: float = 0.1,
                        padding: float = 0.01) -> Footprint:
        """Return costmap_2d's footprint of its parameters: the polygon, else the radius."""
        polygon = parse_footprint(footprint)
        if polygon is None:
            if not (math.isfinite(robot_radius) and robot_radius > 0.0):
                raise ValueError(f'robot_radius: got {robot_radius!r}, allowed: a number > 0')
            angle = np.arange(RADIUS_POINTS) * 2.0 * math.pi / RADIUS_POINTS
            polygon = robot_radius * np.column_stack((np.cos(angle), np.sin(angle)))
        if not (math.isfinite(padding) and padding >= 0.0):
            raise ValueError(f'footprint_padding: got {padding!r}, allowed: a number >= 0')
        return cls(polygon + np.sign(polygon) * padding)  # padFootprint: sign0(x) * padding

    @property
    def circumscribed_radius(self) -> float:
        """Return the largest distance (m) of the polygon from base_link."""
        return float(np.max(np.hypot(self.points[:, 0], self.points[:, 1])))

    def at(self, pose: Pose) -> list[tuple[float, float]]:
        """Return the polygon at ``pose`` (costmap_2d's transformFootprint), to publish."""
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        return [(float(pose.x + c * x - s * y), float(pose.y + s * x + c * y))
                for x, y in self.points]

    def outline(self, spacing: float) -> np.ndarray:
        """Return points (M, 2) along the polygon's edges, at most ``spacing`` apart."""
        a, b = self.points, np.roll(self.points, -1, axis=0)
        edges = []
        for start, end in zip(a, b):
            count = max(1, math.ceil(float(np.hypot(*(end - start))) / spacing))
            edges.append(start + (np.arange(count)[:, None] / count) * (end - start))
        return np.vstack(edges)

    def inside(self, spacing: float) -> np.ndarray:
        """Return points (M, 2) of a grid ``spacing`` apart that lie inside the polygon."""
        low, high = self.points.min(axis=0), self.points.max(axis=0)
        xs = np.arange(low[0] + 0.5 * spacing, high[0], spacing)
        ys = np.arange(low[1] + 0.5 * spacing, high[1], spacing)
        grid = np.column_stack([g.ravel() for g in np.meshgrid(xs, ys)])
        return grid[_inside(grid, self.points)] if len(grid) else grid.reshape(0, 2)


# --- the grid --------------------------------------------------------------------------------
class GridPatch(NamedTuple):
    """Cells of a costmap that changed (OccupancyGridUpdate): at column x, row y."""

    frame_id: str
    stamp_ns: int
    x: int
    y: int
    data: np.ndarray  # (height, width) int8, OccupancyGrid values


@dataclass(frozen=True, eq=False)
class CostmapGrid:
    """
    A costmap as an OccupancyGrid: values (height, width) int8, cell (0, 0)'s corner at ``origin``.

    ``origin`` is that corner's pose in ``frame_id`` (Nav2: the costmap's
    global frame, yaw 0); ``stamp_ns`` the clock time it was published
    (costmap_2d stamps the message when it sends it). Row ``j``, column
    ``i`` covers [i, i + 1) x [j, j + 1) cells of ``resolution`` m from it.
    """

    frame_id: str
    stamp_ns: int
    resolution: float
    origin: Pose
    data: np.ndarray
    lethal: np.ndarray = field(init=False, repr=False)  # (height, width) bool

    def __post_init__(self) -> None:
        if not (math.isfinite(self.resolution) and self.resolution > 0.0):
            raise ValueError(f'resolution {self.resolution!r}: a number > 0 (m)')
        if self.data.ndim != 2 or self.data.size == 0 or self.data.size > MAX_CELLS:
            raise ValueError(f'a grid of {self.data.shape} cells: rows x columns, 1 to '
                             f'{MAX_CELLS} cells')
        if self.data.dtype != np.int8:
            raise ValueError(f'values of type {self.data.dtype}: int8, as OccupancyGrid')
        object.__setattr__(self, 'lethal', self.data == LETHAL)

    @property
    def width(self) -> int:
        """Return the number of columns (cells along the origin's x)."""
        return int(self.data.shape[1])

    @property
    def height(self) -> int:
        """Return the number of rows (cells along the origin's y)."""
        return int(self.data.shape[0])

    def patched(self, patch: GridPatch) -> CostmapGrid:
        """
        Return the grid with ``patch``'s cells written in, stamped with the patch.

        ValueError (one line) for a patch in another frame, older than the
        grid, or not inside it (an update for a grid that moved since).
        """
        rows, columns = patch.data.shape
        if patch.frame_id and patch.frame_id != self.frame_id:
            raise ValueError(f'an update in {patch.frame_id!r} for a costmap in '
                             f'{self.frame_id!r}')
        if patch.stamp_ns < self.stamp_ns:
            raise ValueError('an update older than the costmap')
        if not (0 <= patch.x and 0 <= patch.y and patch.x + columns <= self.width
                and patch.y + rows <= self.height):
            raise ValueError(f'an update of {columns} x {rows} cells at ({patch.x}, {patch.y}) '
                             f'outside the {self.width} x {self.height} costmap')
        data = self.data.copy()
        data[patch.y:patch.y + rows, patch.x:patch.x + columns] = patch.data
        return replace(self, stamp_ns=patch.stamp_ns, data=data)

    def to_grid(self, x: Any, y: Any) -> tuple[Any, Any]:
        """Return points of ``frame_id`` in the grid's own axes, in cells (floats)."""
        c, s = math.cos(self.origin.theta), math.sin(self.origin.theta)
        dx, dy = x - self.origin.x, y - self.origin.y
        return (c * dx + s * dy) / self.resolution, (c * dy - s * dx) / self.resolution


# --- the poses ahead -------------------------------------------------------------------------
class Reference(Protocol):
    """A reference X_d(t), u_d(t) that takes arrays of times (core/trajectory)."""

    period: float

    def pose(self, t: Any) -> Pose:
        """Return X_d(t)."""

    def control_input(self, t: Any) -> UnicycleInput:
        """Return u_d(t) = (Omega_d, v_d)."""


class Ahead(NamedTuple):
    """Poses of the reference ahead, in the costmap's frame, from the last sample sent on."""

    times: np.ndarray  # s of the reference's own time after the first pose (0 first)
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    distance: np.ndarray  # m along the reference from the first pose
    speed: np.ndarray  # |v_d| (m/s) at the plan's rate

    def time_at(self, distance: float, last: int) -> float:
        """Return the reference time at which it has gone ``distance`` (m), in poses 0..last."""
        along = self.distance[:last + 1]
        k = int(np.searchsorted(along, distance, side='right')) - 1
        if k < 0:
            return 0.0
        if k >= last or along[k + 1] <= along[k]:
            return float(self.times[k])
        share = (distance - along[k]) / (along[k + 1] - along[k])
        return float(self.times[k] + share * (self.times[k + 1] - self.times[k]))


def reference_ahead(reference: Reference, tau: float, horizon: float,
                    into: Pose = Pose(0.0, 0.0, 0.0), spacing: float = 0.025,
                    reach: float = 0.0, min_distance: float = 0.0,
                    max_poses: int = MAX_POSES) -> Ahead:
    """
    Return the reference's poses from its time ``tau`` on, for ``horizon`` s of its own time.

    ``into`` is the reference's frame in the costmap's (the path frame's pose
    in odom, when the costmap is in odom). The horizon is stretched (up to
    MAX_STRETCH times) until the reference covers ``min_distance`` (m), so a
    slow reference is still looked at as far as it needs to stop short. The
    poses are evenly spaced in time, so that none moves more than
    ``spacing`` (m) from the last -- nor turns a point ``reach`` (m) from the
    centre (the footprint's circumscribed radius) further -- at the fastest
    speed read ahead, up to ``max_poses``. A reference that ends within the
    horizon stands at its end from there on (the end is checked too). The
    speeds are read at SPEED_LOOKS times and interpolated (one evaluation
    of the reference for them, one for the poses).
    """
    period = max(float(reference.period), tau)
    end = min(tau + horizon, period)
    looks = np.linspace(tau, end, SPEED_LOOKS)
    u = reference.control_input(looks)
    v, omega = np.abs(np.asarray(u.v, dtype=float)), np.abs(np.asarray(u.omega, dtype=float))
    if end < period and _covered(looks, v)[-1] < min_distance:
        looks = np.linspace(tau, min(tau + MAX_STRETCH * horizon, period), SPEED_LOOKS)
        u = reference.control_input(looks)
        v, omega = np.abs(np.asarray(u.v, dtype=float)), np.abs(np.asarray(u.omega, dtype=float))
        far = int(np.searchsorted(_covered(looks, v), min_distance))
        end = max(end, float(looks[min(far, SPEED_LOOKS - 1)]))
    span = end - tau
    within = looks <= end + 1e-12
    fastest = max(float(np.max(v[within])), reach * float(np.max(omega[within])))
    count = min(max_poses, max(2, math.ceil(1.5 * fastest * span / spacing) + 1))
    t = np.linspace(tau, end, count)
    pose = reference.pose(t)
    c, s = math.cos(into.theta), math.sin(into.theta)
    x = into.x + c * pose.x - s * pose.y
    y = into.y + s * pose.x + c * pose.y
    steps = np.hypot(np.diff(x), np.diff(y))
    return Ahead(t - tau, x, y, np.asarray(pose.theta) + into.theta,
                 np.concatenate(([0.0], np.cumsum(steps))), np.interp(t, looks, v))


def _covered(t: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Return the distance covered from t[0] to each t (trapezoids of the speeds)."""
    return np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))))


def committed_tau(timeline: Any) -> float | None:
    """
    Return the reference time of the last sample a ReferenceTimeline has sent; None before one.

    A rate cap set now changes the samples from the next one on (those
    sent ahead stay valid), so the check starts here.
    """
    grid = timeline.grid
    if timeline.reference is None or grid.start_ns is None or grid.next_ns is None:
        return None
    return float(timeline.scaling.peek(grid.time_of(grid.next_ns - grid.period_ns)).tau)


# --- the check -------------------------------------------------------------------------------
class Collision(NamedTuple):
    """The first pose ahead whose footprint covers a lethal cell, and the last free one before."""

    index: int
    time: float  # s of reference time from the first pose ahead
    distance: float  # m along the reference from it
    free_time: float  # the last free pose's (0 when the first pose collides)
    free_distance: float
    x: float  # the colliding pose's position (costmap frame)
    y: float


class FootprintCheck:
    """
    The footprint along poses ahead on a costmap: where it first covers a lethal cell.

    The footprint is sampled half a cell apart: its outline at every pose,
    and its inside at the first one too. That covers every cell the
    footprint covers whole and every cell its edges cross by more than a
    sliver; and, the poses ahead being half a cell apart (:func:`reference_ahead`),
    a lethal cell can be inside the footprint at a later pose only after
    its outline crossed it at a pose between. Only poses with a lethal cell
    within the footprint's circumscribed square are looked at (a summed
    table of the lethal cells under the sweep).
    """

    def __init__(self, footprint: Footprint) -> None:
        self.footprint = footprint
        self.reach = footprint.circumscribed_radius
        self._points: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def points(self, resolution: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the footprint's outline and inside points for a grid of ``resolution`` (m)."""
        if resolution not in self._points:
            spacing = 0.5 * resolution
            self._points[resolution] = (self.footprint.outline(spacing),
                                        self.footprint.inside(spacing))
        return self._points[resolution]

    def first_collision(self, grid: CostmapGrid, ahead: Ahead) -> Collision | None:
        """Return the first pose of ``ahead`` whose footprint covers a lethal cell, or None."""
        gx, gy = grid.to_grid(np.asarray(ahead.x, dtype=float), np.asarray(ahead.y, dtype=float))
        near = self._near_lethal(grid, gx, gy)
        if not near.any():
            return None
        outline, inside = self.points(grid.resolution)
        poses = np.flatnonzero(near)
        hit = self._covers_lethal(grid, gx[poses], gy[poses],
                                  np.asarray(ahead.theta)[poses] - grid.origin.theta, outline)
        if poses[0] == 0 and not hit[0]:
            hit[0] = self._covers_lethal(grid, gx[:1], gy[:1],
                                         np.asarray(ahead.theta)[:1] - grid.origin.theta,
                                         inside)[0]
        if not hit.any():
            return None
        k = int(poses[np.argmax(hit)])
        free = max(k - 1, 0)
        return Collision(k, float(ahead.times[k]), float(ahead.distance[k]),
                         float(ahead.times[free]) if k else 0.0,
                         float(ahead.distance[free]) if k else 0.0,
                         float(ahead.x[k]), float(ahead.y[k]))

    def _near_lethal(self, grid: CostmapGrid, gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
        """Return which poses have a lethal cell within reach (their circumscribed square)."""
        reach = self.reach / grid.resolution
        x0 = min(max(0, math.floor(float(np.min(gx)) - reach)), grid.width)
        y0 = min(max(0, math.floor(float(np.min(gy)) - reach)), grid.height)
        x1 = max(min(grid.width, math.floor(float(np.max(gx)) + reach) + 1), x0)
        y1 = max(min(grid.height, math.floor(float(np.max(gy)) + reach) + 1), y0)
        under = grid.lethal[y0:y1, x0:x1]
        if not under.any():
            return np.zeros(len(gx), dtype=bool)
        table = np.zeros((y1 - y0 + 1, x1 - x0 + 1), dtype=np.int32)
        table[1:, 1:] = under.cumsum(axis=0).cumsum(axis=1)
        low_x = np.clip(np.floor(gx - reach).astype(np.intp) - x0, 0, x1 - x0)
        high_x = np.clip(np.floor(gx + reach).astype(np.intp) + 1 - x0, 0, x1 - x0)
        low_y = np.clip(np.floor(gy - reach).astype(np.intp) - y0, 0, y1 - y0)
        high_y = np.clip(np.floor(gy + reach).astype(np.intp) + 1 - y0, 0, y1 - y0)
        return (table[high_y, high_x] - table[low_y, high_x] - table[high_y, low_x]
                + table[low_y, low_x]) > 0

    @staticmethod
    def _covers_lethal(grid: CostmapGrid, gx: np.ndarray, gy: np.ndarray,
                       heading: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Return which poses (grid cells, grid axes) put one of ``points`` on a lethal cell."""
        if not len(points):
            return np.zeros(len(gx), dtype=bool)
        scaled = points / grid.resolution
        c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
        px, py = scaled[:, 0], scaled[:, 1]
        column = np.floor(gx[:, None] + c * px - s * py).astype(np.intp)
        row = np.floor(gy[:, None] + s * px + c * py).astype(np.intp)
        on = (column >= 0) & (column < grid.width) & (row >= 0) & (row < grid.height)
        cells = np.where(on, row * grid.width + column, 0)
        return np.any(grid.lethal.ravel()[cells] & on, axis=1)

    def covers(self, grid: CostmapGrid, ahead: Ahead) -> bool:
        """Return True when the footprint at every pose ahead lies on the grid."""
        gx, gy = grid.to_grid(ahead.x, ahead.y)
        reach = self.reach / grid.resolution
        return bool(np.min(gx) - reach >= 0.0 and np.min(gy) - reach >= 0.0
                    and np.max(gx) + reach <= grid.width and np.max(gy) + reach <= grid.height)


# --- the decision ----------------------------------------------------------------------------
class Abort(NamedTuple):
    """A goal to abort: the FollowPath.Result constant's name and value, and why."""

    error: str
    code: int
    message: str


class Decision(NamedTuple):
    """What the guard decided this tick: the rate cap (None: none) for ``reason``, and more."""

    cap: float | None
    reason: str | None
    blocked: bool
    abort: Abort | None = None
    lines: tuple[str, ...] = ()

    def apply(self, scaling: Any) -> None:
        """Set the cap on a TimeScaling (``cap`` / ``release``): only the guard's own reasons."""
        for reason in (OBSTACLE, STALE):
            if reason != self.reason or self.cap is None:
                scaling.release(reason)
        if self.cap is not None:
            scaling.cap(self.reason, self.cap)


CLEAR = Decision(None, None, False)


class CollisionGuard:
    """
    From each tick's check, the reference's rate cap, and the verdict after ``patience``.

    ``ramp`` is the time scaling's (s from rate 1 to 0), ``tick`` the time
    (s) between two decisions (1 / controller_frequency), ``deceleration``
    (m/s^2) the braking the plan may ask of the robot, ``margin`` (m) how
    far short of the last free pose the reference stops.
    """

    def __init__(self, patience: float, ramp: float, tick: float,
                 deceleration: float = math.inf, margin: float = STOP_MARGIN) -> None:
        if not (patience >= 0.0 and ramp > 0.0 and tick > 0.0 and deceleration > 0.0
                and margin >= 0.0):
            raise ValueError('patience and margin must be >= 0; ramp, tick, deceleration > 0')
        self.patience, self.ramp, self.tick = patience, ramp, tick
        self.deceleration, self.margin = deceleration, margin
        self.reset()

    def reset(self) -> None:
        """Forget the blocked time and the state (a goal ended; not on a replan)."""
        self.blocked_since: float | None = None
        self.state = 'clear'  # clear, slowing, blocked or stale

    def rate_cap(self, hit: Collision, ahead: Ahead) -> float:
        """
        Return the highest rate from which the reference stops ``margin`` short of the free pose.

        The scaling brings a rate s to 0 over s R seconds (R: the ramp, or
        longer where the plan's speed v ahead would brake harder than the
        deceleration, R = v / deceleration), the reference's time
        advancing s^2 R / 2 meanwhile; the cap holds for one tick first. So
        with T the reference time left to the stop point, s h + s^2 R / 2 = T
        gives s. Below BLOCKED_RATE: 0.
        """
        stop = hit.free_distance - self.margin
        left = ahead.time_at(stop, max(hit.index - 1, 0)) if stop > 0.0 else 0.0
        fastest = float(np.max(ahead.speed[:hit.index + 1]))
        braking = max(self.ramp, fastest / self.deceleration)
        h = self.tick
        rate = (math.sqrt(h * h + 2.0 * braking * left) - h) / braking
        return 0.0 if rate < BLOCKED_RATE else min(rate, 1.0)

    def update(self, now: float, hit: Collision | None, ahead: Ahead | None,
               stale: str | None = None) -> Decision:
        """
        Return this tick's decision at clock time ``now`` (s).

        ``hit`` and ``ahead`` are the check's (None: the path ahead is
        clear); ``stale`` says why the costmap is too old (it is then not
        checked: the reference is held).
        """
        lines = []
        if stale is not None:
            if self.state != 'stale':
                lines.append(f'the costmap is {stale}: holding the reference until a current one')
            return self._blocked(now, STALE, 'stale', lines, Abort(
                'CONTROLLER_TIMED_OUT', CONTROLLER_TIMED_OUT,
                f'the costmap timed out waiting for an update: stale for '
                f'{self.patience:g} s (collision_patience), {stale}'))
        if hit is None:
            if self.state != 'clear':
                lines.append('the path ahead is clear: the reference runs on')
            self.state, self.blocked_since = 'clear', None
            return CLEAR._replace(lines=tuple(lines))
        cap = self.rate_cap(hit, ahead)
        if cap > 0.0:
            if self.state in ('clear', 'stale'):
                lines.append(f'obstacle {hit.distance:.2f} m ahead on the path '
                             f'({hit.time:.2f} s): slowing to stop {self.margin:g} m short')
            self.state, self.blocked_since = 'slowing', None
            return Decision(cap, OBSTACLE, False, None, tuple(lines))
        if self.state != 'blocked':
            lines.append(f'blocked by an obstacle {hit.distance:.2f} m ahead on the path: '
                         f'waiting up to {self.patience:g} s for it to clear')
        return self._blocked(now, OBSTACLE, 'blocked', lines, Abort(
            'NO_VALID_CONTROL', NO_VALID_CONTROL,
            f'blocked by an obstacle {hit.distance:.2f} m ahead on the path for '
            f'{self.patience:g} s (collision_patience)'))

    def _blocked(self, now: float, reason: str, state: str, lines: list[str],
                 abort: Abort) -> Decision:
        if self.state not in ('blocked', 'stale') or self.blocked_since is None:
            self.blocked_since = now
        self.state = state
        waited = now - self.blocked_since
        return Decision(0.0, reason, True, abort if waited >= self.patience else None,
                        tuple(lines))


# --- the settings and the whole --------------------------------------------------------------
@dataclass(frozen=True)
class CollisionConfig:
    """The local costmap's and RPP's collision settings, by Nav2's names."""

    use_collision_detection: bool = setting(
        True, 'check the footprint along the path on the local costmap (when one is '
        'published) and stop short of lethal cells (RPP)', validation.boolean)
    footprint: str = setting(
        NO_FOOTPRINT, 'the robot\'s footprint in base_link: "[[x1, y1], [x2, y2], ...]" (m), '
        'or "[]" for a circle of robot_radius (costmap_2d)', footprint_setting)
    robot_radius: float = setting(
        0.1, 'the robot\'s radius (m), when footprint is "[]" (costmap_2d)',
        validation.bounded(0.0, MAX_FOOTPRINT_EXTENT, low_open=True))
    footprint_padding: float = setting(
        0.01, 'the footprint is moved this far (m) away from each axis (costmap_2d)',
        validation.bounded(0.0, 1.0))
    max_allowed_time_to_collision: float = setting(
        1.0, 'how far ahead (s of the reference at its planned speed) the footprint is '
        'checked (RPP)', validation.bounded(0.0, 60.0, low_open=True))
    collision_patience: float = setting(
        5.0, 'the reference may be held by an obstacle (or a stale costmap) this long (s) '
        'before the goal aborts (NO_VALID_CONTROL; CONTROLLER_TIMED_OUT)',
        validation.bounded(0.0, 3600.0))
    costmap_update_timeout: float = setting(
        0.3, "the costmap may be this much (s) later than its publisher's period before "
        'it is stale: the reference is held (controller_server)',
        validation.bounded(0.0, 60.0, low_open=True))


class CollisionWatch:
    """
    The costmap, the footprint check and the guard of one follower: what path_follower calls.

    ``ramp``, ``tick``, ``deceleration`` and ``margin`` are the guard's
    (:class:`CollisionGuard`); ``max_speed`` (m/s) the plan's top speed: the
    check looks ``max_allowed_time_to_collision`` ahead, and at least as far
    as the reference needs to stop from it ``margin`` short, plus a cell.
    :meth:`on_grid` / :meth:`on_update` take the costmap's messages (read
    by ``ros.costmap``), :meth:`check` each control tick returns the
    :class:`Decision` to apply to the reference's time scaling, with the
    lines to log and, after ``collision_patience``, the goal's abort.
    """

    def __init__(self, config: CollisionConfig, *, ramp: float, tick: float,
                 deceleration: float = math.inf, max_speed: float = 0.0,
                 margin: float = STOP_MARGIN) -> None:
        self.config = config
        # how far ahead at least: the stopping distance at max_speed, the margin and a cell
        braking = max(ramp, max_speed / deceleration)
        self.stopping = max_speed * (0.5 * braking + tick) + margin
        self.footprint = Footprint.from_parameters(config.footprint, config.robot_radius,
                                                   config.footprint_padding)
        self.check_footprint = FootprintCheck(self.footprint)
        self.guard = CollisionGuard(config.collision_patience, ramp, tick, deceleration, margin)
        self.age = TransformWatch(config.costmap_update_timeout, FIRST_WAIT)
        self.grid: CostmapGrid | None = None
        self.said_none = False
        self.said_beyond = False

    def on_grid(self, grid: CostmapGrid) -> list[str]:
        """Take a whole costmap; return the line to log for the first one."""
        first, self.grid = self.grid is None, grid
        self.age.age_error(grid.stamp_ns, grid.stamp_ns)  # learn the publisher's period
        if not first:
            return []
        return [f'costmap received ({grid.width} x {grid.height} cells of {grid.resolution:g} m '
                f'in {grid.frame_id}): the footprint is checked '
                f'{self.config.max_allowed_time_to_collision:g} s ahead on the path']

    def on_update(self, patch: GridPatch) -> None:
        """Write a costmap update in; ValueError (one line) for one that does not fit."""
        if self.grid is None:
            raise ValueError('an update before any costmap')
        self.grid = self.grid.patched(patch)
        self.age.age_error(patch.stamp_ns, patch.stamp_ns)

    def reset(self) -> None:
        """Forget the guard's state: call when a goal ends (not on a replan)."""
        self.guard.reset()
        self.said_beyond = False

    def check(self, now_ns: int, reference: Reference, tau: float,
              into: Pose = Pose(0.0, 0.0, 0.0)) -> Decision:
        """
        Return this tick's decision for the reference from its time ``tau`` on.

        ``tau``: :func:`committed_tau`; ``into``: the reference's frame in
        the costmap's frame (``grid.frame_id``). Without a costmap, or with
        use_collision_detection false, no cap (said once).
        """
        grid = self.grid
        if grid is None or not self.config.use_collision_detection:
            lines = () if self.said_none else (
                'no collision check along the path: ' + (
                    'use_collision_detection is false' if grid is not None else
                    'no costmap received (as without a local costmap)'),)
            self.said_none = True
            return CLEAR._replace(lines=lines)
        if self.age.age_error(grid.stamp_ns, now_ns) is not None:
            stale = (f'{(now_ns - grid.stamp_ns) * 1e-9:.3g} s old: none newer within its '
                     f'period and costmap_update_timeout ({self.age.allowed_age():.3g} s)')
            return self.guard.update(now_ns * 1e-9, None, None, stale)
        ahead = reference_ahead(reference, tau, self.config.max_allowed_time_to_collision, into,
                                0.5 * grid.resolution, self.check_footprint.reach,
                                self.stopping + grid.resolution)
        decision = self.guard.update(now_ns * 1e-9, self.check_footprint.first_collision(
            grid, ahead), ahead)
        if not self.said_beyond and not self.check_footprint.covers(grid, ahead):
            self.said_beyond = True
            decision = decision._replace(lines=decision.lines + (
                'the path ahead leaves the costmap: not checked beyond it (as RPP)',))
        return decision
