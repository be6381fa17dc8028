# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A recorded run as the reference: a robot retraces it, in lockstep over DDS.

The run is written as a bag here (the odometry of an offline run on the
real-robot ellipse, 50 Hz), then ``reference_publisher trajectory:=bag``
retraces its ``/odom``, re-timed to start now: moved to the robot with
``start_at_robot``, or where it was, with the robot starting elsewhere.
"""

import math

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from ros_harness import NodeProcess
from test_closed_loop_dds import lockstep_run

from unicycle_tracking.bag.errors import BagError
from unicycle_tracking.bag.metadata import TopicRecord
from unicycle_tracking.bag.trajectory import timed_poses_from_bag
from unicycle_tracking.bag.writer import BagWriter
from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.sim.simulation import simulate
from unicycle_tracking.core.trajectory.references import Ellipse
from unicycle_tracking.ros.conversions import odometry_msg

pytestmark = pytest.mark.dds
RUN = 12.0  # s recorded


@pytest.fixture(scope='module')
def recorded_run(tmp_path_factory):
    """Write the odometry of a 50 Hz offline Kanayama run as a bag; return its directory."""
    reference = Ellipse((1.0, 1.5), 0.3)
    start = se2.plus(reference.pose(0.0), (0.3, -0.2, 0.3))
    run = simulate(make_controller('kanayama'), reference, start, RUN, 0.02)
    directory = tmp_path_factory.mktemp('recorded') / 'bag'
    with BagWriter(directory) as writer:
        topic = writer.add_topic(TopicRecord('/odom', 'nav_msgs/msg/Odometry'))
        for k, t in enumerate(run.t):
            stamp = 1_000_000_000 + round(t * 1e9)  # recorded at some earlier time
            j = min(k, len(run.command.v) - 1)  # the command applied from this step on
            twist = se2.UnicycleInput(float(run.command.omega[j]), float(run.command.v[j]))
            msg = odometry_msg(stamp, 'odom', 'base_link',
                               Pose(*(float(f[k]) for f in run.state)), twist)
            writer.write(topic, serialize_message(msg), stamp)
    return directory


def test_a_recorded_run_reads_as_timed_poses_and_a_missing_topic_is_one_line(recorded_run):
    poses = timed_poses_from_bag(recorded_run)
    assert poses.period == pytest.approx(RUN)
    with pytest.raises(BagError, match='has no topic /missing'):
        timed_poses_from_bag(recorded_run, '/missing')


def test_a_missing_bag_topic_refuses_to_start(recorded_run):
    with NodeProcess('reference_publisher', '-p', 'trajectory:=bag', '-p',
                     f'trajectory_file:={recorded_run}', '-p', 'bag_topic:=/nothing') as node:
        assert node.wait(timeout=30) == 2
        (line,) = node.log().strip().splitlines()
    assert line.startswith("reference_publisher: parameter 'trajectory_file': bag ")
    assert 'has no topic /nothing' in line


@pytest.mark.parametrize('anchored', [True, False], ids=['start_at_robot', 'where_recorded'])
def test_a_robot_retraces_a_recorded_run(recorded_run, anchored):
    recorded = timed_poses_from_bag(recorded_run)
    first = recorded.pose(0.0)
    # a different place and heading for the robot; anchored, the run is moved to it
    robot = Pose(first.x + 2.0, first.y - 1.0, first.theta + 0.5) if anchored else Pose(
        first.x + 0.2, first.y - 0.1, first.theta + 0.2)
    duration = RUN - 1.0
    stamps, ros = lockstep_run(
        ['-p', 'use_sim_time:=true', '-p', 'trajectory:=bag', '-p',
         f'trajectory_file:={recorded_run}', '-p', 'rate_hz:=50.0',
         '-p', f'start_at_robot:={str(anchored).lower()}',
         *([] if anchored else ['-p', 'start_time:=0.0'])],
        ['-p', 'publish_clock:=true', '-p', 'lockstep:=true', '-p', 'rate_hz:=50.0',
         '-p', f'duration:={duration}',
         '-p', f'initial_pose:=[{robot.x}, {robot.y}, {robot.theta}]'],
        ['-p', 'use_sim_time:=true', '-p', 'controller:=kanayama'], int(duration * 50))
    # the recorded run, moved as the node moves it, at the run's own time
    start = stamps[0]
    if anchored:
        c, s = math.cos(robot.theta - first.theta), math.sin(robot.theta - first.theta)
    errors = []
    for t, x, y in zip(stamps, ros.x, ros.y):
        want = recorded.pose(t - start)
        if anchored:
            dx, dy = want.x - first.x, want.y - first.y
            want = Pose(robot.x + c * dx - s * dy, robot.y + s * dx + c * dy, 0.0)
        errors.append(math.hypot(x - want.x, y - want.y))
    errors = np.array(errors)
    if anchored:  # starts on it and stays: the discrete feed-forward retraces exactly
        assert np.max(errors) < 1e-6
    else:  # converges from 0.22 m off, then within 2 cm
        assert errors[0] > 0.2 and np.max(errors[stamps - start > 6.0]) < 0.02
