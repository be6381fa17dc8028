# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""A path without times becomes a feasible reference: limits, rest, vertices, bad input."""

import math

import numpy as np
import pytest

from unicycle_tracking.core import se2
from unicycle_tracking.core.path_timing import MotionLimits, replan_from, simplify, time_path
from unicycle_tracking.core.se2 import Pose

LIMITS = MotionLimits(0.5, 0.5, 1.0, 2.0)
# A planner-style path: straight segments joined by 90 degree corners, 20 m long.
PLANNER_PATH = [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0], [0.0, 0.0]]


def sampled(path, dt=1e-3):
    t = np.arange(0.0, path.period + 1.0, dt)
    return t, path.pose(t), path.control_input(t)


def test_every_limit_holds_and_lateral_acceleration_is_zero():
    path = time_path(PLANNER_PATH, LIMITS, start_heading=0.0)
    dt = 1e-3
    _, _, u = sampled(path, dt)
    assert np.max(np.abs(u.v)) <= LIMITS.max_linear_speed
    assert np.max(np.abs(u.omega)) <= LIMITS.max_angular_speed
    # the profiles are piecewise linear: differences over dt are exact up to rounding
    assert np.max(np.abs(np.diff(u.v))) <= LIMITS.max_linear_acceleration * dt * (1 + 1e-9)
    assert np.max(np.abs(np.diff(u.omega))) <= LIMITS.max_angular_acceleration * dt * (1 + 1e-9)
    assert np.max(np.abs(u.v * u.omega)) == 0.0  # v Omega: never both at once


def test_starts_and_ends_at_rest_and_passes_every_vertex():
    path = time_path(PLANNER_PATH, LIMITS, start_heading=0.0, end_heading=math.pi / 2)
    assert path.control_input(0.0) == (0.0, 0.0)
    assert path.control_input(path.period) == (0.0, 0.0)
    assert path.control_input(path.period + 5.0) == (0.0, 0.0)
    ends = [path.pose(float(s + d)) for s, d in zip(path.start, path.duration)]
    reached = {(round(p.x, 9), round(p.y, 9)) for p in ends}
    assert {(x, y) for x, y in PLANNER_PATH} <= reached
    assert path.pose(path.period + 1.0) == pytest.approx((0.0, 0.0, math.pi / 2))
    # 20 m of road; three 90 degree corners, then from south to north at the end (none at
    # the start: it is along the start heading)
    lines = path.length[path.kind == 0]
    assert np.sum(lines) == pytest.approx(20.0, abs=1e-12)
    assert np.sum(np.abs(path.length[path.kind == 1])) == pytest.approx(
        3 * math.pi / 2 + math.pi, abs=1e-12)


def test_the_reference_is_a_unicycle_motion():
    """Integrating u_d from X_d(0) gives X_d(t): the pose and the input agree (eq. 4)."""
    path = time_path(PLANNER_PATH, LIMITS, start_heading=1.0)
    dt = 1e-3
    t, poses, u = sampled(path, dt)
    state = path.pose(0.0)
    worst = 0.0
    for k in range(len(t) - 1):
        # midpoint input over each step: second order in dt
        mid = path.control_input(t[k] + 0.5 * dt)
        state = se2.plus(state, (dt * mid.omega, dt * mid.v, 0.0))
        worst = max(worst, math.hypot(state.x - poses.x[k + 1], state.y - poses.y[k + 1]))
    # midpoint rule on piecewise-linear rates: exact within a piece, O(a dt^2) at each of the
    # ~30 profile kinks, accumulated
    assert worst < 30 * LIMITS.max_linear_acceleration * dt ** 2 * 10


def test_dense_collinear_points_are_one_segment_and_curves_chords_within_tolerance():
    dense = [[x, 0.0] for x in np.linspace(0.0, 5.0, 101)]
    assert len(time_path(dense, LIMITS).start) == 1
    angle = np.linspace(0.0, math.pi / 2, 200)
    arc = np.column_stack((np.cos(angle), np.sin(angle)))
    kept = simplify(arc, 0.01)
    assert 2 < len(kept) < 20
    for a, b in zip(kept[:-1], kept[1:]):  # every original point near its chord
        inner = arc[(angle >= math.atan2(a[1], a[0])) & (angle <= math.atan2(b[1], b[0]))]
        chord = b - a
        distance = np.abs(chord[0] * (inner[:, 1] - a[1]) - chord[1] * (inner[:, 0] - a[0]))
        assert np.max(distance / math.hypot(*chord)) <= 0.01


@pytest.mark.parametrize('points, message', [
    ([[0.0, 0.0]], 'at least 2 distinct points, got 1'),
    ([[1.0, 1.0], [1.0, 1.0]], 'at least 2 distinct points, got 1'),
    ([[0.0, 0.0], [math.nan, 1.0]], 'point 2 is not finite'),
    ([[0.0, 0.0, 1.0]], 'a list of [x, y] points'),
    ([], 'a list of [x, y] points'),
])
def test_bad_paths_are_one_line(points, message):
    with pytest.raises(ValueError) as raised:
        time_path(points, LIMITS)
    assert message in str(raised.value) and '\n' not in str(raised.value)


def test_bad_limits_are_refused():
    with pytest.raises(ValueError, match='max_linear_speed: got 0.0'):
        MotionLimits(0.0, 1.0, 1.0, 1.0)


def test_a_new_path_brakes_from_the_current_speed_first():
    current = Pose(2.0, 1.0, 0.0)
    path = replan_from(current, 0.4, [[3.0, 3.0], [5.0, 3.0]], LIMITS)
    assert path.control_input(0.0).v == pytest.approx(0.4)  # v continuous at the switch
    assert path.pose(0.0) == pytest.approx(current)
    braking = 0.4 ** 2 / (2 * LIMITS.max_linear_acceleration)
    stop = path.pose(float(path.duration[0]))
    assert stop == pytest.approx((2.0 + braking, 1.0, 0.0))
    assert path.control_input(float(path.duration[0])).v == pytest.approx(0.0, abs=1e-12)
    _, _, u = sampled(path, 1e-3)
    assert np.max(np.abs(np.diff(u.v))) <= LIMITS.max_linear_acceleration * 1e-3 * (1 + 1e-9)
    assert path.pose(path.period) == pytest.approx((5.0, 3.0, 0.0))
