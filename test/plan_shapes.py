# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The tests' planner-like plan and its cross-track error, without ROS."""

import math

import numpy as np


def curve(step=0.05):
    """Return a plan in map as a planner makes it: a point every 5 cm, line, arc, line."""
    points, x, y, theta = [(0.0, 0.0)], 0.0, 0.0, 0.0
    for kind, a, b in (('line', 1.5, 0), ('arc', 1.5, math.pi / 2), ('line', 1.5, 0)):
        if kind == 'line':
            for _ in range(round(a / step)):
                x, y = x + step * math.cos(theta), y + step * math.sin(theta)
                points.append((x, y))
        else:
            cx, cy = x - a * math.sin(theta), y + a * math.cos(theta)
            n = round(a * b / step)
            for _ in range(n):
                theta += b / n
                x, y = cx + a * math.sin(theta), cy - a * math.cos(theta)
                points.append((x, y))
    return points


def cross_track(points, position):
    """Return the distance (m) from ``position`` to the polyline ``points``."""
    a, d = points[:-1], np.diff(points, axis=0)
    share = np.clip(np.einsum('ij,ij->i', position - a, d) / np.einsum('ij,ij->i', d, d), 0, 1)
    return float(np.min(np.hypot(*(a + share[:, None] * d - position).T)))
