# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""A reference from a file of timed poses (core.timed_poses), and the reference publisher."""

import math

import numpy as np
import pytest
from ros_harness import NodeProcess

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.trajectory.references import circle
from unicycle_tracking.core.trajectory.timed_poses import load_timed_poses, TimedPoses


def circle_rows(count=41, period_fraction=0.5):
    reference = circle(2.0, angular_frequency=0.5)
    t = np.linspace(0.0, period_fraction * reference.period, count)
    pose = reference.pose(t)
    return reference, [[float(a), float(b), float(c), float(d)]
                       for a, b, c, d in zip(t + 100.0, pose.x, pose.y, pose.theta)]


def test_rows_of_a_unicycle_motion_give_its_poses_and_inputs_exactly():
    reference, rows = circle_rows()
    poses = TimedPoses.from_rows(rows)
    assert poses.period == pytest.approx(0.5 * reference.period)
    # a circle is a constant twist: the geodesic between rows is the circle itself
    for t in (0.0, 0.37, 2.5, 6.0):
        got, want = poses.pose(t), reference.pose(t)
        assert got.x == pytest.approx(float(want.x), abs=1e-9)
        assert got.y == pytest.approx(float(want.y), abs=1e-9)
        assert se2.wrap_angle(got.theta - float(want.theta)) == pytest.approx(0.0, abs=1e-9)
        assert poses.control_input(t) == pytest.approx(
            tuple(map(float, reference.control_input(t))), abs=1e-9)
    after = poses.pose(poses.period + 5.0)  # stands at the last pose, input zero
    assert after == pytest.approx(poses.pose(poses.period))
    assert poses.control_input(poses.period + 5.0) == (0.0, 0.0)
    batch = poses.pose(np.array([0.0, 1.0]))
    assert batch.x[1] == pytest.approx(poses.pose(1.0).x)


@pytest.mark.parametrize('rows, reason', [
    ([[0.0, 0.0, 0.0, 0.0]], 'at least 2'),
    ([[0.0, 0.0, 0.0, 0.0], [1.0, math.nan, 0.0, 0.0]], 'row 2 is not finite'),
    ([[0.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]], 'times must increase'),
    ([[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 1.0, 0.0]], 'sideways'),  # slides left, facing +x
])
def test_bad_rows_are_refused_with_one_line(rows, reason):
    with pytest.raises(ValueError, match=reason):
        TimedPoses.from_rows(rows)


def test_csv_and_yaml_files(tmp_path):
    _, rows = circle_rows(5)
    csv_file = tmp_path / 'poses.csv'
    csv_file.write_text('t,x,y,theta\n' + '\n'.join(','.join(map(repr, r)) for r in rows))
    yaml_file = tmp_path / 'poses.yaml'
    yaml_file.write_text('\n'.join(f'- {{t: {a!r}, x: {b!r}, y: {c!r}, theta: {d!r}}}'
                                   for a, b, c, d in rows))
    a, b = load_timed_poses(csv_file), load_timed_poses(yaml_file)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.t, b.t)
    (tmp_path / 'bad.csv').write_text('t,x,y,theta\n0,0,zero,0\n')
    with pytest.raises(ValueError, match='does not parse'):
        load_timed_poses(tmp_path / 'bad.csv')
    with pytest.raises(ValueError, match='cannot read'):
        load_timed_poses(tmp_path / 'missing.csv')


@pytest.mark.dds
def test_the_reference_publisher_refuses_a_bad_file_with_one_line(tmp_path):
    (tmp_path / 'empty.csv').write_text('')
    with NodeProcess('reference_publisher', '-p', 'trajectory:=file', '-p',
                     f'trajectory_file:={tmp_path / "empty.csv"}') as node:
        assert node.wait(timeout=30) == 2
        assert node.log().strip().splitlines() == [
            f"reference_publisher: parameter 'trajectory_file': {tmp_path / 'empty.csv'}: "
            'needs at least 2 timed poses, got 0']


@pytest.mark.dds
def test_a_robot_tracks_a_file_of_timed_poses_in_lockstep(tmp_path):
    from test_closed_loop_dds import lockstep_run
    _, rows = circle_rows(41, period_fraction=0.8)  # 10 s of a 2 m circle at 1 m/s
    path = tmp_path / 'poses.csv'
    path.write_text('\n'.join(','.join(map(repr, r)) for r in rows))
    poses = load_timed_poses(path)
    start = poses.pose(0.0)
    duration = 10.0
    stamps, ros = lockstep_run(
        ['-p', 'use_sim_time:=true', '-p', 'trajectory:=file', '-p', f'trajectory_file:={path}',
         '-p', 'start_time:=0.0'],
        ['-p', 'publish_clock:=true', '-p', 'lockstep:=true', '-p', f'duration:={duration}',
         '-p', f'initial_pose:=[{start.x + 0.3}, {start.y - 0.2}, {start.theta}]'],
        ['-p', 'use_sim_time:=true', '-p', 'controller:=kanayama'], int(duration * 100))
    want = poses.pose(stamps[-1])
    assert math.hypot(ros.x[-1] - want.x, ros.y[-1] - want.y) < 0.01


@pytest.mark.parametrize('name', ['spatial', 'kanayama', 'ramsete', 'panteley'])
def test_every_law_retraces_a_recorded_run_within_2_cm(name):
    """
    A 50 Hz run's poses as timed poses, retraced by the node's loop offline from 0.22 m off.

    Measured (max after 20 s): spatial 4 mm, Kanayama 0.1 mm, RAMSETE < 0.1 mm, Panteley
    12 mm; the lockstep DDS test (test_retrace_dds.py) shows the node does the same.
    """
    from unicycle_tracking.core.control.controllers import make_controller
    from unicycle_tracking.core.control.error_origin import FollowingOrigin
    from unicycle_tracking.core.geometry.se2 import Pose
    from unicycle_tracking.core.loop.tracking import TrackingLoop
    from unicycle_tracking.core.sim.simulation import run_node_loop, simulate
    from unicycle_tracking.core.sim.unicycle_model import UnicycleModel
    from unicycle_tracking.core.trajectory.references import Ellipse
    reference = Ellipse((1.0, 1.5), 0.3)
    recorded = simulate(make_controller('kanayama'), reference,
                        se2.plus(reference.pose(0.0), (0.3, -0.2, 0.3)), 40.0, 0.02)
    poses = TimedPoses.from_rows(list(zip(recorded.t, *recorded.state)))
    first = poses.pose(0.0)
    loop = TrackingLoop(make_controller(name), feedforward='discrete', origin=FollowingOrigin())
    robot = UnicycleModel(Pose(first.x + 0.2, first.y - 0.1, first.theta + 0.2), 1.0)
    run = run_node_loop(loop, robot, poses, 40.0, 0.02)
    errors = np.hypot(run.state.x - run.reference.x, run.state.y - run.reference.y)
    assert errors[0] == pytest.approx(math.hypot(0.2, 0.1))
    assert np.max(errors[run.t > 20.0]) < 0.02
