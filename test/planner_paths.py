# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Paths shaped as Nav2 Jazzy's stock planners publish them, for the tests.

Each builder follows its planner's code for where the points lie, how far
apart, and what orientation each pose carries; a pose is (x, y, yaw), yaw
None for the identity quaternion a planner leaves ((0, 0, 0, 1) exactly):

* :func:`navfn` (nav2_navfn_planner navfn.cpp, navfn_planner.cpp): the
  potential spread from the robot's cell with NavFn's quadratic update and
  priority blocks, the path by its gradient descent (steps of half a cell,
  bilinear gradient, grid moves near high potential or on oscillation),
  ``mapToWorld`` without the half cell, the goal replacing or following the
  last point (``smoothApproachToGoal``); the identity on every pose but the
  last, which has the goal's orientation;
* :func:`smac_2d` (smac_planner_2d.cpp, smoother.cpp): A* on cell centres,
  8-connected, then Smac's smoother (w_data 0.2, w_smooth 0.3, 1000
  iterations, 2 refinements) and its approximate orientations (the
  direction to the next pose; a repeated point keeps the identity), or no
  smoother (the identity everywhere); the last pose has the goal's
  orientation;
* :func:`theta_star` (theta_star_planner.cpp ``linearInterpolation``):
  any-angle vertices joined by points a resolution apart, the last vertex
  itself left out, the identity everywhere but the last pose (the goal's);
* :func:`hybrid` (Smac Hybrid-A* / State Lattice): motion primitives
  integrated as a car moves, forward or reversing, each pose with the
  vehicle's heading (against the travel when reversing), optionally as
  Smac's smoother leaves them (per directional segment, the direction to
  the next pose, flipped on a reversing one).
"""

from __future__ import annotations

import heapq
import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import numpy as np

COST_NEUTRAL, COST_FACTOR, COST_OBS, COST_OBS_ROS = 50, 0.8, 254, 253
POT_HIGH = 1.0e10
PRIORITY_INCREMENT = 2 * COST_NEUTRAL
INVSQRT2 = 0.707106781


class Costmap:
    """A ROS costmap: boxes (x0, y0, x1, y1) lethal, inflated as Nav2's InflationLayer."""

    def __init__(self, size, resolution, origin, boxes, inscribed=0.22, radius=0.55,
                 scaling=3.0):
        self.nx, self.ny = size
        self.resolution, self.origin = resolution, origin
        xs = origin[0] + np.arange(self.nx) * resolution
        ys = origin[1] + np.arange(self.ny) * resolution
        x, y = np.meshgrid(xs, ys)
        distance = np.full(x.shape, np.inf)
        for x0, y0, x1, y1 in boxes:
            dx = np.maximum(np.maximum(x0 - x, x - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - y, y - y1), 0.0)
            distance = np.minimum(distance, np.hypot(dx, dy))
        cost = np.zeros(x.shape, dtype=int)
        ring = (distance > inscribed) & (distance <= radius)
        cost[ring] = np.floor(252 * np.exp(-scaling * (distance[ring] - inscribed)))
        cost[distance <= inscribed] = COST_OBS_ROS
        cost[distance == 0.0] = COST_OBS
        self.cost = cost  # [my, mx]

    def cell(self, point):
        """Return the cell of a point, (mx, my) rounded as NavFn's ``worldToMap`` does."""
        return (int(round((point[0] - self.origin[0]) / self.resolution)),
                int(round((point[1] - self.origin[1]) / self.resolution)))


def navfn(costmap, start, goal, goal_yaw):
    """Return NavFn's plan from ``start`` to ``goal`` (Dijkstra, its default)."""
    nx, ns = costmap.nx, costmap.nx * costmap.ny
    flat = costmap.cost.reshape(-1)
    cost = np.where(flat < COST_OBS_ROS, np.minimum(COST_NEUTRAL + (COST_FACTOR * flat).astype(
        int), COST_OBS - 1), COST_OBS).astype(float).reshape(costmap.ny, nx)
    cost[0, :] = cost[-1, :] = cost[:, 0] = cost[:, -1] = COST_OBS
    cost = cost.reshape(-1)
    robot, target = costmap.cell(start), costmap.cell(goal)
    potential = np.full(ns, POT_HIGH)
    pending = np.zeros(ns, dtype=bool)
    origin_cell = robot[0] + robot[1] * nx  # NavFn's "goal": the potential is 0 at the robot
    goal_cell = target[0] + target[1] * nx

    def push(block, n):
        if 0 <= n < ns and not pending[n] and cost[n] < COST_OBS:
            block.append(n)
            pending[n] = True
    potential[origin_cell] = 0.0
    current, following, overflow = [], [], []
    for n in (origin_cell + 1, origin_cell - 1, origin_cell - nx, origin_cell + nx):
        push(current, n)
    threshold = COST_OBS
    for _ in range(max(ns // 20, nx + costmap.ny)):
        if not current and not following:
            break
        for n in current:
            pending[n] = False
        for n in current:
            _update_cell(n, nx, cost, potential, threshold, following, overflow, push)
        current, following = following, []
        if not current:
            threshold += PRIORITY_INCREMENT
            current, overflow = overflow, []
        if potential[goal_cell] < POT_HIGH:
            break
    xs, ys = _descend(potential, nx, ns, goal_cell, robot)
    points = [(costmap.origin[0] + x * costmap.resolution,
               costmap.origin[1] + y * costmap.resolution) for x, y in zip(xs, ys)][::-1]
    if len(points) >= 2 and math.dist(points[-1], points[-2]) > math.dist(goal, points[-2]):
        points[-1] = tuple(goal)  # smoothApproachToGoal
    else:
        points.append(tuple(goal))
    return [(x, y, None) for x, y in points[:-1]] + [(*points[-1], goal_yaw)]


def _update_cell(n, nx, cost, potential, threshold, following, overflow, push):
    """Update a cell's potential from its two lowest neighbours (NavFn's ``updateCell``)."""
    left, right, up, down = potential[n - 1], potential[n + 1], potential[n - nx], \
        potential[n + nx]
    tc = min(left, right)
    ta = min(up, down)
    if cost[n] >= COST_OBS:
        return
    hf = cost[n]
    dc = tc - ta
    if dc < 0:
        dc, ta = -dc, tc
    if dc >= hf:
        value = ta + hf
    else:
        share = dc / hf
        value = ta + hf * (-0.2301 * share * share + 0.5307 * share + 0.7040)
    value = float(np.float32(value))
    if value >= potential[n]:
        return
    potential[n] = value
    block = following if value < threshold else overflow
    for m, neighbour in ((n - 1, left), (n + 1, right), (n - nx, up), (n + nx, down)):
        if neighbour > value + INVSQRT2 * cost[m]:
            push(block, m)


def _descend(potential, nx, ns, start, robot):
    """Descend the potential from the goal cell to the robot's (NavFn's ``calcPath``)."""
    grad_x, grad_y = np.zeros(ns, np.float32), np.zeros(ns, np.float32)

    def gradient(n):
        if grad_x[n] + grad_y[n] > 0.0:
            return
        value, dx, dy = potential[n], 0.0, 0.0
        if value >= POT_HIGH:
            dx = -COST_OBS if potential[n - 1] < POT_HIGH else (
                COST_OBS if potential[n + 1] < POT_HIGH else 0.0)
            dy = -COST_OBS if potential[n - nx] < POT_HIGH else (
                COST_OBS if potential[n + nx] < POT_HIGH else 0.0)
        else:
            for m, sign, axis in ((n - 1, 1, 0), (n + 1, -1, 0), (n - nx, 1, 1),
                                  (n + nx, -1, 1)):
                if potential[m] < POT_HIGH:
                    step = sign * (potential[m] - value)
                    dx, dy = (dx + step, dy) if axis == 0 else (dx, dy + step)
        norm = math.hypot(dx, dy)
        if norm > 0:
            grad_x[n], grad_y[n] = dx / norm, dy / norm
    cell, dx, dy = start, np.float32(0.0), np.float32(0.0)
    xs, ys = [], []
    for _ in range(4 * nx):
        nearest = max(0, min(ns - 1, cell + int(round(dx)) + nx * int(round(dy))))
        if potential[nearest] < COST_NEUTRAL:
            xs.append(float(robot[0]))
            ys.append(float(robot[1]))
            return xs, ys
        xs.append(float(np.float32(cell % nx + dx)))
        ys.append(float(np.float32(cell // nx + dy)))
        oscillation = len(xs) > 2 and xs[-1] == xs[-3] and ys[-1] == ys[-3]
        around = [cell + i + j * nx for j in (-1, 0, 1) for i in (-1, 0, 1)]
        if oscillation or any(potential[m] >= POT_HIGH for m in around):
            lowest = min((m for m in around if m != cell), key=lambda m: potential[m])
            if potential[lowest] < potential[cell]:
                cell = lowest
            dx = dy = np.float32(0.0)
            continue
        for m in (cell, cell + 1, cell + nx, cell + nx + 1):
            gradient(m)
        x = (1 - dy) * ((1 - dx) * grad_x[cell] + dx * grad_x[cell + 1]) + dy * (
            (1 - dx) * grad_x[cell + nx] + dx * grad_x[cell + nx + 1])
        y = (1 - dy) * ((1 - dx) * grad_y[cell] + dx * grad_y[cell + 1]) + dy * (
            (1 - dx) * grad_y[cell + nx] + dx * grad_y[cell + nx + 1])
        step = np.float32(0.5 / math.hypot(x, y))  # pathStep: half a cell
        dx, dy = np.float32(dx + x * step), np.float32(dy + y * step)
        if dx > 1.0:
            cell, dx = cell + 1, np.float32(dx - 1)
        if dx < -1.0:
            cell, dx = cell - 1, np.float32(dx + 1)
        if dy > 1.0:
            cell, dy = cell + nx, np.float32(dy - 1)
        if dy < -1.0:
            cell, dy = cell - nx, np.float32(dy + 1)
    raise AssertionError('NavFn found no path')


def smac_2d(costmap, start, goal, goal_yaw, smooth=True):
    """Return Smac 2D's plan: A* on cell centres, smoothed (or not), approximate orientations."""
    nx, ny = costmap.nx, costmap.ny
    begin, end = costmap.cell(start), costmap.cell(goal)
    best = {begin: 0.0}
    came = {}
    frontier = [(0.0, begin)]
    while frontier:
        _, here = heapq.heappop(frontier)
        if here == end:
            break
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                there = (here[0] + di, here[1] + dj)
                if (di, dj) == (0, 0) or not (0 <= there[0] < nx and 0 <= there[1] < ny):
                    continue
                cost = costmap.cost[there[1], there[0]]
                if cost >= COST_OBS_ROS:
                    continue
                # Smac 2D's travel cost: the step, more where the costmap is higher
                g = best[here] + math.hypot(di, dj) * (1.0 + 2.0 * cost / 252.0)
                if g < best.get(there, math.inf):
                    best[there], came[there] = g, here
                    heapq.heappush(frontier, (g + math.dist(there, end), there))
    cells = [end]
    while cells[-1] != begin:
        cells.append(came[cells[-1]])
    points = np.array([(costmap.origin[0] + (i + 0.5) * costmap.resolution,
                        costmap.origin[1] + (j + 0.5) * costmap.resolution)
                       for i, j in cells[::-1]])
    if not smooth or len(points) <= 11:  # Smac smooths segments of more than 10 poses
        return [(x, y, None) for x, y in points[:-1]] + [(*points[-1], goal_yaw)]
    smoothed = points.copy()
    for _ in range(3):  # the smoothing, then its 2 refinements (each from the last result)
        smoothed = _smac_smooth(smoothed)
    yaws = [None] * len(smoothed)
    for i in range(len(smoothed) - 1):
        dx, dy = smoothed[i + 1] - smoothed[i]
        if abs(dx) >= 1e-4 or abs(dy) >= 1e-4:  # overlapping points keep their orientation
            yaws[i] = math.atan2(dy, dx)
    yaws[-1] = goal_yaw
    return [(float(x), float(y), yaw) for (x, y), yaw in zip(smoothed, yaws)]


def _smac_smooth(data, w_data=0.2, w_smooth=0.3, tolerance=1e-10, iterations=1000):
    """Smac's ``smoothImpl``: Gauss-Seidel steps towards the neighbours and the data."""
    path = data.copy()
    for _ in range(iterations - 1):
        change = 0.0
        for i in range(1, len(path) - 1):
            before = path[i].copy()
            path[i] += w_data * (data[i] - path[i]) + w_smooth * (
                path[i + 1] + path[i - 1] - 2.0 * path[i])
            change += float(np.sum(np.abs(path[i] - before)))
        if change < tolerance:
            break
    return path


def theta_star(vertices, goal_yaw, resolution=0.05):
    """Return Theta*'s plan through ``vertices``: points a resolution apart, the last left out."""
    poses = []
    for a, b in zip(vertices[:-1], vertices[1:]):
        poses.append((float(a[0]), float(a[1]), None))
        distance = math.dist(a, b)
        cos_a, sin_a = (b[0] - a[0]) / distance, (b[1] - a[1]) / distance
        for k in range(1, int(distance / resolution)):
            poses.append((a[0] + k * resolution * cos_a, a[1] + k * resolution * sin_a, None))
    poses[-1] = (*poses[-1][:2], goal_yaw)
    return poses


def hybrid(start, primitives, spacing=0.025, smoothed=False):
    """
    Return a Smac Hybrid-A* / State Lattice plan: ``primitives`` of (length m, curvature, +-1).

    Each primitive is driven forward (+1) or reversing (-1) from where the
    last ended; every pose carries the vehicle's heading. ``smoothed``: the
    orientations as Smac's smoother leaves them instead.
    """
    x, y, theta = start
    poses, directions = [(x, y, theta)], []
    for length, curvature, direction in primitives:
        steps = max(1, round(length / spacing))
        ds = length / steps
        for _ in range(steps):
            half = theta + 0.5 * direction * ds * curvature
            x, y = x + direction * ds * math.cos(half), y + direction * ds * math.sin(half)
            theta += direction * ds * curvature
            poses.append((x, y, theta))
            directions.append(direction)
    if not smoothed:
        return poses
    out = list(poses)
    for i in range(len(poses) - 1):  # updateApproximatePathOrientations, per segment
        dx, dy = poses[i + 1][0] - poses[i][0], poses[i + 1][1] - poses[i][1]
        flip = math.pi if directions[i] < 0 else 0.0
        out[i] = (poses[i][0], poses[i][1], math.atan2(dy, dx) + flip)
    return out


def with_tangents(poses):
    """Return the same positions, every pose but the last oriented along the path (central)."""
    out = []
    for k, (x, y, _) in enumerate(poses[:-1]):
        a, b = poses[max(k - 1, 0)], poses[k + 1]
        out.append((x, y, math.atan2(b[1] - a[1], b[0] - a[0])))
    return out + [poses[-1]]


def path_msg(poses, frame='map'):
    """Return ``poses`` as a nav_msgs/Path: yaw None is the identity, as a planner leaves it."""
    msg = Path()
    msg.header.frame_id = frame
    for x, y, yaw in poses:
        stamped = PoseStamped()
        stamped.header.frame_id = frame
        stamped.pose.position.x, stamped.pose.position.y = float(x), float(y)
        if yaw is None:
            stamped.pose.orientation.w = 1.0
        else:
            stamped.pose.orientation.z = math.sin(yaw / 2.0)
            stamped.pose.orientation.w = math.cos(yaw / 2.0)
        msg.poses.append(stamped)
    return msg


def distance_to(points, x, y):
    """Return the distance from (x, y) to the polyline ``points`` (N x 2)."""
    a, b = points[:-1], points[1:]
    d = b - a
    length2 = np.maximum(np.sum(d * d, axis=1), 1e-18)
    share = np.clip(((x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]) / length2, 0.0, 1.0)
    return float(np.min(np.hypot(a[:, 0] + share * d[:, 0] - x, a[:, 1] + share * d[:, 1] - y)))


def tangent_at(points, x, y, span=0.1):
    """Return the path's direction at its point nearest (x, y): over ``span`` m around it."""
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    k = int(np.argmin(np.hypot(points[:, 0] - x, points[:, 1] - y)))
    a = points[int(np.searchsorted(s, s[k] - span / 2))]
    b = points[min(int(np.searchsorted(s, s[k] + span / 2)), len(points) - 1)]
    return math.atan2(b[1] - a[1], b[0] - a[0])
