# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""ros.cdr: the per-step messages written and read without rclpy messages, as rclpy does."""

import math

from geometry_msgs.msg import PoseStamped, Twist, TwistStamped, Vector3Stamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.ros.cdr import (
    decode_odometry, decode_twist, encode_clock, encode_odometry, encode_odometry_fields,
    encode_pose_stamped, encode_twist, encode_twist_fields, encode_twist_stamped,
    encode_vector3_stamped, OdometryFields, TwistFields)
from unicycle_tracking.ros.conversions import (
    BadMessage, check_odometry, command_from, odometry_fields, odometry_from, odometry_msg,
    read_odometry, to_stamp)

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
def test_the_fields_handed_over_in_process_are_what_decoding_the_bytes_reads(stamp, frame, child):
    # numpy scalars, as a model or a reference may give them: the same values, Python floats
    pose = Pose(np.float64(1.5), -2.25, np.float64(-3.1))
    twist = UnicycleInput(np.float64(0.3), -1.2)
    fields = OdometryFields.from_planar(stamp, frame, child, pose, twist)
    decoded = decode_odometry(encode_odometry_fields(fields))
    assert decoded == fields
    assert [type(value) for value in decoded] == [type(value) for value in fields]
    assert [type(q) for q in fields.orientation] == [float] * 4
    assert encode_odometry_fields(fields) == encode_odometry(stamp, frame, child, pose, twist)
    assert odometry_from(fields) is fields  # in process: nothing to decode
    command = TwistFields.of(UnicycleInput(np.float64(-0.4), 0.25), stamp)
    for stamped in (command, TwistFields.of(command.command, None)):
        data = encode_twist_fields(stamped, frame)
        assert decode_twist(data, stamped.stamp_ns is not None) == stamped
        assert command_from(stamped, stamped.stamp_ns is not None) == command_from(
            data, stamped.stamp_ns is not None) == stamped
        assert type(stamped.command.omega) is float


def test_non_finite_fields_handed_over_in_process_are_refused_as_bytes_are():
    with pytest.raises(BadMessage, match='non-finite'):
        command_from(TwistFields.of(UnicycleInput(math.nan, 0.0), None), stamped=False)
    fields = OdometryFields.from_planar(5, 'odom', 'base_link', Pose(math.inf, 0.0, 0.0),
                                        UnicycleInput(0.0, 0.0))
    with pytest.raises(BadMessage, match='non-finite'):
        check_odometry(odometry_from(fields), 'odom', 'base_link')


@pytest.mark.parametrize('stamp, frame, child', CASES)
def test_decoded_bytes_read_as_the_message(stamp, frame, child):
    message = odometry_msg(stamp, frame, child, Pose(-3.0, 4.0, -2.9), UnicycleInput(0.1, 0.2))
    message.pose.pose.orientation.z *= 1.001  # what was sent is read, not a re-normalised yaw
    message.twist.twist.linear.y = 0.5  # fields nothing reads do not disturb the others
    decoded = decode_odometry(serialize_message(message))
    assert decoded == odometry_fields(message)
    assert check_odometry(decoded, frame, child) == read_odometry(message, frame, child)
    assert decoded.stamp_ns == stamp


def test_implausible_values_are_still_refused_by_the_same_checks():
    message = odometry_msg(5, 'odom', 'base_link', Pose(0.0, 0.0, 0.0), UnicycleInput(0.0, 0.0))
    message.pose.pose.position.x = math.nan
    with pytest.raises(BadMessage, match='non-finite'):
        check_odometry(decode_odometry(serialize_message(message)), 'odom', 'base_link')
    message.pose.pose.position.x = 0.0
    message.twist.twist.angular.z = 1e6
    with pytest.raises(BadMessage, match='beyond'):
        check_odometry(decode_odometry(serialize_message(message)), 'odom', 'base_link')
    with pytest.raises(BadMessage, match="frames 'odom'/'base_link'"):
        check_odometry(decode_odometry(serialize_message(message)), 'map', 'base_link')


@pytest.mark.parametrize('data', [b'', b'\x00\x01\x00\x00', b'\x01\x00\x00\x00' + bytes(100),
                                  serialize_message(Odometry())[:40]])
def test_malformed_bytes_are_one_line(data):
    with pytest.raises(BadMessage) as raised:
        odometry_from(data)
    assert '\n' not in str(raised.value)


def _twist(command):
    msg = Twist()
    msg.linear.x, msg.angular.z = command.v, command.omega
    return msg


def _header(msg, stamp, frame):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10**9)
    msg.header.frame_id = frame
    return msg


FRAMES = [(stamp, frame) for stamp in (0, 999_999_999, 1_234_567_890_123)
          for frame in ('', 'x', 'odom', 'base_link', 'a' * 7, 'robot3/base_link')]


@pytest.mark.parametrize('stamp, frame', FRAMES)
def test_the_controllers_other_messages_are_what_rclpy_would_send(stamp, frame):
    command = UnicycleInput(0.3, -1.2)
    assert deserialize_message(encode_twist(command), Twist) == _twist(command)
    stamped = _header(TwistStamped(), stamp, frame)
    stamped.twist = _twist(command)
    assert deserialize_message(encode_twist_stamped(command, stamp, frame),
                               TwistStamped) == stamped
    pose = _header(PoseStamped(), stamp, frame)
    pose.pose = odometry_msg(0, '', '', Pose(1.5, -2.25, 0.7), command).pose.pose
    assert deserialize_message(encode_pose_stamped(Pose(1.5, -2.25, 0.7), stamp, frame),
                               PoseStamped) == pose
    vector = _header(Vector3Stamped(), stamp, frame)
    vector.vector.x, vector.vector.y, vector.vector.z = 1e-9, 2.5, -3.0
    assert deserialize_message(encode_vector3_stamped((1e-9, 2.5, -3.0), stamp, frame),
                               Vector3Stamped) == vector


@pytest.mark.parametrize('stamp', [0, 999_999_999, 1_000_000_000, 1_234_567_890_123])
def test_the_simulators_clock_is_what_rclpy_would_send(stamp):
    msg = Clock(clock=to_stamp(stamp))
    assert encode_clock(stamp) == serialize_message(msg)
    assert deserialize_message(encode_clock(stamp), Clock) == msg


@pytest.mark.parametrize('stamp, frame', FRAMES)
def test_commands_taken_raw_read_as_the_message(stamp, frame):
    plain = _twist(UnicycleInput(-0.4, 0.25))
    assert command_from(serialize_message(plain), stamped=False) == ((-0.4, 0.25), None)
    stamped = _header(TwistStamped(), stamp, frame)
    stamped.twist = plain
    assert command_from(serialize_message(stamped), stamped=True) == ((-0.4, 0.25), stamp)


@pytest.mark.parametrize('data, stamped', [
    (b'', False), (b'\x00\x01\x00\x00' + bytes(40), False), (b'\x00\x01\x00\x00' + bytes(8), True),
    (serialize_message(TwistStamped())[:20], True)])
def test_malformed_commands_are_one_line(data, stamped):
    with pytest.raises(BadMessage) as raised:
        command_from(data, stamped)
    assert '\n' not in str(raised.value)


def test_a_non_finite_command_taken_raw_is_refused():
    with pytest.raises(BadMessage, match='non-finite'):
        command_from(encode_twist(UnicycleInput(math.nan, 0.0)), stamped=False)
