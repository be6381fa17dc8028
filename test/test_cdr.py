# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""ros.cdr: Odometry bytes written and read without rclpy messages, as rclpy does."""

import math

from nav_msgs.msg import Odometry
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from unicycle_tracking.core.se2 import Pose, UnicycleInput
from unicycle_tracking.ros.cdr import decode_odometry, encode_odometry
from unicycle_tracking.ros.conversions import (
    BadMessage, odometry_from_cdr, odometry_msg, read_odometry)

CASES = [(stamp, frame, child) for stamp in (0, 1, 999_999_999, 1_234_567_890_123)
         for frame, child in (('odom', 'base_link'), ('', 'x'), ('abc', 'reference'),
                              ('a' * 7, ''), ('robot3/odom', 'robot3/base_link'))]


@pytest.mark.parametrize('stamp, frame, child', CASES)
def test_encoded_bytes_are_the_message_rclpy_would_send(stamp, frame, child):
    pose, twist = Pose(1.5, -2.25, 0.7), UnicycleInput(0.3, -1.2)
    # rclpy leaves its padding bytes uninitialised, so compare what the bytes mean
    assert deserialize_message(encode_odometry(stamp, frame, child, pose, twist), Odometry) == \
        odometry_msg(stamp, frame, child, pose, twist)


@pytest.mark.parametrize('stamp, frame, child', CASES)
def test_decoded_bytes_read_as_the_message(stamp, frame, child):
    message = odometry_msg(stamp, frame, child, Pose(-3.0, 4.0, -2.9), UnicycleInput(0.1, 0.2))
    message.twist.twist.linear.y = 0.5  # fields the encoder leaves zero are read too
    decoded = decode_odometry(serialize_message(message))
    assert read_odometry(decoded, frame, child) == read_odometry(message, frame, child)
    assert decoded.twist.twist.linear.y == 0.5
    assert decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec == stamp


def test_implausible_values_are_still_refused_by_the_same_checks():
    message = odometry_msg(5, 'odom', 'base_link', Pose(0.0, 0.0, 0.0), UnicycleInput(0.0, 0.0))
    message.pose.pose.position.x = math.nan
    with pytest.raises(BadMessage, match='non-finite'):
        read_odometry(decode_odometry(serialize_message(message)), 'odom', 'base_link')


@pytest.mark.parametrize('data', [b'', b'\x00\x01\x00\x00', b'\x01\x00\x00\x00' + bytes(100),
                                  serialize_message(Odometry())[:40]])
def test_malformed_bytes_are_one_line(data):
    with pytest.raises(BadMessage) as raised:
        odometry_from_cdr(data)
    assert '\n' not in str(raised.value)
