# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""What odometry may physically be, and parameter ranges (core.plausibility, validation)."""

import pytest

from unicycle_tracking.core.config import validation

from unicycle_tracking.core.geometry import plausibility
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.ros.conversions import BadMessage, odometry_msg, read_odometry


def odometry(pose=Pose(1.0, 2.0, 0.3), twist=UnicycleInput(0.2, 1.0)):
    return odometry_msg(10, 'odom', 'base_link', pose, twist)


@pytest.mark.parametrize('x, y', [(1e9, 0.0), (0.0, -2e6), (float('nan'), 0.0)])
def test_implausible_positions_are_refused(x, y):
    with pytest.raises(ValueError):
        plausibility.check_position(x, y)
    with pytest.raises(BadMessage):
        read_odometry(odometry(Pose(x, y, 0.0)), 'odom', 'base_link')


def test_positions_a_robot_has_are_read():
    plausibility.check_position(999_999.0, 0.0)
    t, pose, _ = read_odometry(odometry(Pose(10_000.0, -20_000.0, 0.3)), 'odom', 'base_link')
    assert pose == pytest.approx(Pose(10_000.0, -20_000.0, 0.3), abs=1e-12)


@pytest.mark.parametrize('v, omega', [(1e9, 0.0), (0.0, 150.0), (float('inf'), 0.0)])
def test_implausible_twists_are_refused(v, omega):
    with pytest.raises(BadMessage, match='twist'):
        read_odometry(odometry(twist=UnicycleInput(omega, v)), 'odom', 'base_link')


def test_a_quaternion_far_from_unit_norm_is_refused_a_near_one_is_read():
    msg = odometry()
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = 0.0, 0.0, 2.0, 0.0  # was read silently as heading pi
    with pytest.raises(BadMessage, match='norm 2'):
        read_odometry(msg, 'odom', 'base_link')
    q.z, q.w = 0.0, 1.005  # a float32 driver's rounding: yaw 0, kept
    assert read_odometry(msg, 'odom', 'base_link')[1].theta == 0.0


def test_bounded_checks_say_their_interval():
    check = validation.bounded(0.0, 5.0, low_open=True)
    assert check(5) == 5.0
    for bad in (0.0, 5.1, float('nan'), 'x', True):
        with pytest.raises(ValueError, match=r'allowed: a number in \(0, 5\]'):
            check(bad)
    array = validation.bounded_array(2, -1.0, 1.0)
    assert array([1, -1]) == [1.0, -1.0]
    with pytest.raises(ValueError, match=r'an array of 2 numbers in \[-1, 1\]'):
        array([2.0, 0.0])
    integer = validation.bounded_integer(1, 3)
    with pytest.raises(ValueError, match=r'an integer in \[1, 3\]'):
        integer(4)
