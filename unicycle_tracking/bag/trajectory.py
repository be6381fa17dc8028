# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A closed-loop run read back from a bag, as a :class:`Trajectory`.

Works on any bag with an odometry and a reference topic (nav_msgs/Odometry),
recorded here or on a robot. Messages are taken by their header stamps;
repeated stamps (a lockstep simulator re-sends its first step until
answered) count once. The reference at each odometry stamp comes from the
recorded reference samples (exact, interpolated or propagated, as the
controller does it), and the command of step k is the body twist the
odometry reports at step k + 1.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from unicycle_tracking.bag.reader import BagError, read_topics
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.reference_buffer import ReferenceBuffer, ReferenceSample
from unicycle_tracking.core.sim.simulation import Trajectory
from unicycle_tracking.core.trajectory.timed_poses import TimedPoses

ODOMETRY = 'nav_msgs/msg/Odometry'


def _sample(msg: object) -> tuple[int, ReferenceSample]:
    stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    twist = msg.twist.twist
    values = (p.x, p.y, q.x, q.y, q.z, q.w, twist.linear.x, twist.angular.z)
    if not all(math.isfinite(v) for v in values):
        raise ValueError('non-finite odometry')
    theta = se2.yaw_from_quaternion(q.x, q.y, q.z, q.w)
    return stamp, ReferenceSample(stamp * 1e-9, Pose(p.x, p.y, theta),
                                  UnicycleInput(twist.angular.z, twist.linear.x))


def _unique_by_stamp(messages: list) -> list[tuple[int, ReferenceSample]]:
    samples = {}
    for _, msg in messages:
        try:
            stamp, sample = _sample(msg)
        except ValueError:
            continue  # what a controller would drop
        samples.setdefault(stamp, sample)
    return sorted(samples.items())


def trajectory_from_bag(path: Path, odom_topic: str = '/odom',
                        reference_topic: str = '/reference') -> Trajectory:
    """Read a run; BagError if the bag or its topics are unusable."""
    messages = read_topics(path, [odom_topic, reference_topic], ODOMETRY)
    odometry = _unique_by_stamp(messages[odom_topic])
    references = _unique_by_stamp(messages[reference_topic])
    if len(odometry) < 2 or not references:
        raise BagError(f'bag {path}: needs at least 2 odometry and 1 reference messages, has '
                       f'{len(odometry)} and {len(references)}')
    buffer = ReferenceBuffer(horizon=math.inf)
    for _, sample in references:
        buffer.add(sample)
    t = np.array([s.t for _, s in odometry])
    state = Pose(*(np.array(f) for f in zip(*(s.pose for _, s in odometry))))
    reference = Pose(*(np.array(f) for f in zip(*(buffer.at(s.t).pose for _, s in odometry))))
    applied = [s.control_input for _, s in odometry[1:]]
    command = UnicycleInput(np.array([u.omega for u in applied]), np.array([u.v for u in applied]))
    return Trajectory(t - t[0], state, reference, command)


def timed_poses_from_bag(path: Path, topic: str = '/odom') -> TimedPoses:
    """
    Return a recorded run's poses on ``topic`` as timed poses, t = 0 at its first stamp.

    The robot's odometry (or a recorded reference) becomes a reference to
    retrace; like a file of timed poses it must be a unicycle motion. BagError
    (one line) if the bag, the topic or the motion is unusable.
    """
    samples = _unique_by_stamp(read_topics(path, [topic], ODOMETRY)[topic])
    rows = [(s.t, s.pose.x, s.pose.y, s.pose.theta) for _, s in samples]
    try:
        return TimedPoses.from_rows(rows)
    except ValueError as error:
        raise BagError(f'bag {path}, topic {topic}: {error}') from None
