# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""A path without times becomes a feasible reference: limits, rest, vertices, bad input."""

import math

import numpy as np
import pytest

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.trajectory.path_timing import (
    MotionLimits, replan_from, simplify, time_path)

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


def _track(name, reference, initial, limits, dt=0.01):
    """Offline closed loop as the node runs it (discrete feed-forward, following origin)."""
    from unicycle_tracking.core.control.controllers import make_controller
    from unicycle_tracking.core.control.error_origin import FollowingOrigin
    from unicycle_tracking.core.loop.tracking import TrackingLoop
    from unicycle_tracking.core.sim.simulation import run_node_loop
    from unicycle_tracking.core.sim.unicycle_model import UnicycleModel
    loop = TrackingLoop(make_controller(name), feedforward='discrete', limits=limits,
                        origin=FollowingOrigin())
    run = run_node_loop(loop, UnicycleModel(initial, cmd_timeout=1.0), reference,
                        reference.period + 2.0, dt)
    errors = np.hypot(run.state.x - run.reference.x, run.state.y - run.reference.y)
    return run.t, errors, np.column_stack(run.command)


# The base's limits (the issue's: v <= 0.5 m/s, |dv/dt| <= 0.5 m/s^2, Omega <= 1 rad/s);
# the plan keeps 80 % of them so that the controller has room to correct.
BASE = {'max_angular_speed': 1.0, 'max_linear_speed': 0.5, 'max_angular_acceleration': 2.0,
        'max_linear_acceleration': 0.5, 'max_linear_deceleration': 0.5}
PLAN_LIMITS = MotionLimits(0.4, 0.4, 0.8, 0.8)


@pytest.mark.parametrize('name', ['spatial', 'kanayama', 'ramsete', 'panteley'])
def test_a_robot_at_the_plan_start_tracks_it_within_the_base_limits(name):
    from unicycle_tracking.core.control.limits import CommandLimits
    reference = time_path(PLANNER_PATH, PLAN_LIMITS, start_heading=0.0)
    dt = 0.01
    t, errors, commands = _track(name, reference, reference.pose(0.0), CommandLimits(**BASE),
                                 dt)
    assert np.all(np.abs(commands[:, 1]) <= BASE['max_linear_speed'])
    assert np.all(np.abs(commands[:, 0]) <= BASE['max_angular_speed'])
    previous = np.vstack(([[0.0, 0.0]], commands[:-1]))  # from rest
    assert np.all(np.abs(np.diff(commands[:, 1], prepend=0.0))
                  <= BASE['max_linear_acceleration'] * dt * (1 + 1e-9))
    assert np.all(np.abs(commands[:, 0] - previous[:, 0])
                  <= BASE['max_angular_acceleration'] * dt * (1 + 1e-9))
    # the reference is exactly a unicycle motion and the discrete feed-forward carries
    # it exactly: the robot stays on it to rounding, far below the 5 cm
    assert np.max(errors[t > 2.0]) < 1e-9


@pytest.mark.parametrize('name', ['kanayama', 'ramsete', 'panteley'])
def test_a_robot_off_the_plan_start_by_2_cm_stays_within_5_cm(name):
    """Measured: 2.1-2.4 cm for these laws; the spatial law (unit gains) reaches 8.8 cm."""
    from unicycle_tracking.core.control.limits import CommandLimits
    reference = time_path(PLANNER_PATH, PLAN_LIMITS, start_heading=0.0)
    t, errors, _ = _track(name, reference, Pose(0.0, 0.02, 0.02), CommandLimits(**BASE))
    assert np.max(errors[t > 2.0]) < 0.05


def test_waypoint_files_csv_and_yaml(tmp_path):
    from unicycle_tracking.core.trajectory.path_timing import load_waypoints
    csv_file = tmp_path / 'w.csv'
    csv_file.write_text('x,y,theta\n0,0,0.5\n1,0,9\n1,1,1.5\n')
    loaded = load_waypoints(csv_file)
    assert loaded.points.tolist() == [[0, 0], [1, 0], [1, 1]]
    assert (loaded.start_heading, loaded.end_heading) == (0.5, 1.5)  # middle theta unused
    yaml_file = tmp_path / 'w.yaml'
    yaml_file.write_text('- {x: 0, y: 0}\n- {x: 2, y: 0}\n')
    loaded = load_waypoints(yaml_file)
    assert loaded.start_heading is None and loaded.timed(LIMITS).pose(100.0) == (2, 0, 0)


@pytest.mark.parametrize('text, message', [
    ('0,0\n1,0,0\n', 'every row needs x, y or x, y, theta (all rows alike)'),
    ('0,0\nnan,1\n', 'row 2 is not finite'),
    ('0,zero\n', 'does not parse as waypoints'),
    ('', 'every row needs x, y'),
])
def test_bad_waypoint_files_are_one_line(tmp_path, text, message):
    from unicycle_tracking.core.trajectory.path_timing import load_waypoints
    path = tmp_path / 'w.csv'
    path.write_text(text)
    with pytest.raises(ValueError) as raised:
        load_waypoints(path)
    assert message in str(raised.value) and '\n' not in str(raised.value)


def test_a_path_message_is_read_with_its_end_headings_or_refused():
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    from unicycle_tracking.ros.conversions import BadMessage, read_path

    def message(points, frame='odom', w=1.0):
        msg = Path()
        msg.header.frame_id = frame
        for x, y in points:
            stamped = PoseStamped()
            stamped.pose.position.x, stamped.pose.position.y = x, y
            stamped.pose.orientation.w = w
            msg.poses.append(stamped)
        return msg
    read = read_path(message([(0.0, 0.0), (1.0, 0.0)]), 'odom')
    assert read.points.tolist() == [[0.0, 0.0], [1.0, 0.0]] and read.end_heading == 0.0
    assert read_path(message([(0.0, 0.0), (1.0, 0.0)], w=0.0), 'odom').start_heading is None
    assert read_path(message([(0.0, 0.0)]), 'odom').points.tolist() == [[0.0, 0.0]]  # a turn
    for msg, reason in [(message([(0.0, 0.0), (1.0, 0.0)], 'map'), "frame 'map'"),
                        (message([]), 'at least 1 pose, got 0'),
                        (message([(0.0, 0.0)], w=0.0), 'needs a usable orientation'),
                        (message([(0.0, 0.0), (math.inf, 0.0)]), 'pose 2: non-finite')]:
        with pytest.raises(BadMessage, match=reason):
            read_path(msg, 'odom')
