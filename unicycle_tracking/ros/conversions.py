# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Messages to and from the core's types, with the checks the nodes need.

REP 103 / 105: poses in ``odom`` (x forward, y left, z up, radians), the body
twist of a unicycle in the child frame (``base_link``): linear.x = v,
angular.z = Omega.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose as PoseMsg, PoseStamped, Twist
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.node import Node

from unicycle_tracking import Error
from unicycle_tracking.core.geometry import plausibility, se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.trajectory.path_timing import Waypoints
from unicycle_tracking.ros.cdr import decode_odometry, decode_twist, OdometryFields, TwistFields


DROPPED_THROTTLE = 2.0  # s between repeats of the same complaint about a dropped message


class BadMessage(Error, ValueError):
    """A message that must be dropped; the text says why."""


def report_dropped(node: Node, what: str, error: BadMessage) -> None:
    """Log a dropped message once per DROPPED_THROTTLE: 'dropped <what>: <why>'."""
    node.get_logger().error(f'dropped {what}: {error}', throttle_duration_sec=DROPPED_THROTTLE)


def to_seconds(stamp: Time) -> float:
    """Return a builtin_interfaces/Time in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def to_nanoseconds(stamp: Time) -> int:
    """Return a builtin_interfaces/Time in integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def to_stamp(nanoseconds: int) -> Time:
    """Integer nanoseconds to a builtin_interfaces/Time."""
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def pose_to_msg(pose: Pose) -> PoseMsg:
    """Return a planar pose as geometry_msgs/Pose (z = 0, rotation about z)."""
    msg = PoseMsg()
    msg.position.x, msg.position.y = float(pose.x), float(pose.y)
    qx, qy, qz, qw = se2.quaternion_from_yaw(pose.theta)
    msg.orientation.x, msg.orientation.y = float(qx), float(qy)
    msg.orientation.z, msg.orientation.w = float(qz), float(qw)
    return msg


def pose_from_msg(msg: PoseMsg) -> Pose:
    """Read a planar pose; BadMessage unless it is plausible (:mod:`core.plausibility`)."""
    q = msg.orientation
    return _planar_pose(msg.position.x, msg.position.y, (q.x, q.y, q.z, q.w))


def _planar_pose(x: float, y: float, quaternion: tuple[float, float, float, float]) -> Pose:
    """Return (x, y, yaw); BadMessage unless position and quaternion are plausible."""
    try:
        plausibility.check_position(x, y)
        plausibility.check_quaternion(*quaternion)
        theta = se2.yaw_from_quaternion(*quaternion)
    except ValueError as error:
        raise BadMessage(str(error)) from None
    return Pose(x, y, theta)


def odometry_msg(stamp_ns: int, frame_id: str, child_frame_id: str, pose: Pose,
                 control_input: UnicycleInput) -> Odometry:
    """Odometry with the pose in frame_id and the body twist (v, 0, Omega) in child_frame_id."""
    msg = Odometry()
    msg.header.stamp = to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose = pose_to_msg(pose)
    msg.twist.twist.linear.x = float(control_input.v)
    msg.twist.twist.angular.z = float(control_input.omega)
    return msg


def odometry_fields(msg: Odometry) -> OdometryFields:
    """Return what the nodes read of an Odometry message (as :mod:`ros.cdr` decodes it)."""
    position, q, twist = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    return OdometryFields(to_nanoseconds(msg.header.stamp), msg.header.frame_id,
                          msg.child_frame_id, position.x, position.y, (q.x, q.y, q.z, q.w),
                          twist.linear.x, twist.angular.z)


def odometry_from(data: bytes | OdometryFields) -> OdometryFields:
    """
    Return what the nodes read of an Odometry taken raw or handed over in process; BadMessage.

    ``data`` is its CDR bytes, as DDS delivers a raw subscription's
    messages (:mod:`ros.cdr`), or already its fields, as a publisher in the
    same process hands them over (:mod:`ros.intra_process`).
    """
    if isinstance(data, OdometryFields):
        return data
    try:
        return decode_odometry(data)
    except ValueError as error:
        raise BadMessage(str(error)) from None


def check_odometry(fields: OdometryFields, frame_id: str, child_frame_id: str | None
                   ) -> tuple[float, Pose, UnicycleInput]:
    """
    Return (stamp in s, pose, body input) or raise BadMessage.

    Rejects an unexpected frame_id (and child_frame_id, unless None), and a
    pose or twist that is not physically plausible (NaN/Inf, beyond the
    bounds of :mod:`core.plausibility`, a quaternion far from unit norm).
    """
    if fields.frame_id != frame_id or child_frame_id not in (None, fields.child_frame_id):
        raise BadMessage(f"frames '{fields.frame_id}'/'{fields.child_frame_id}', expected "
                         f"'{frame_id}'/'{child_frame_id}'")
    pose = _planar_pose(fields.x, fields.y, fields.orientation)
    try:
        plausibility.check_twist(fields.v, fields.omega)
    except ValueError as error:
        raise BadMessage(str(error)) from None
    sec, nanosec = divmod(fields.stamp_ns, 1_000_000_000)  # as to_seconds reads a stamp
    return sec + nanosec * 1e-9, pose, UnicycleInput(fields.omega, fields.v)


def odometry_for_gate(node: Node, data: bytes | OdometryFields, frame_id: str,
                      child_frame_id: str) -> tuple[float, int, Pose] | None:
    """
    Return an odometry message's (stamp s, stamp ns, pose), as a gate takes it.

    None for a message to drop, reported (:func:`report_dropped`): not
    decodable, in other frames, or implausible (:func:`check_odometry`).
    """
    try:
        fields = odometry_from(data)
        t, pose, _ = check_odometry(fields, frame_id, child_frame_id)
    except BadMessage as error:
        report_dropped(node, 'odometry', error)
        return None
    return t, fields.stamp_ns, pose


def read_odometry(msg: Odometry, frame_id: str, child_frame_id: str | None
                  ) -> tuple[float, Pose, UnicycleInput]:
    """Return an Odometry message's (stamp in s, pose, body input); :func:`check_odometry`."""
    return check_odometry(odometry_fields(msg), frame_id, child_frame_id)


def check_reference(fields: OdometryFields, frame_id: str) -> ReferenceSample:
    """Return a reference Odometry as a sample; BadMessage if unusable (any child frame)."""
    return ReferenceSample(*check_odometry(fields, frame_id, None))


def read_reference(msg: Odometry, frame_id: str) -> ReferenceSample:
    """Return a reference message as a sample; BadMessage if unusable (any child frame)."""
    return check_reference(odometry_fields(msg), frame_id)


def read_twist(msg: Twist) -> UnicycleInput:
    """Read (Omega, v) off a Twist; BadMessage on NaN/Inf."""
    return _finite_command(UnicycleInput(msg.angular.z, msg.linear.x))


def _finite_command(command: UnicycleInput) -> UnicycleInput:
    """Return ``command``; BadMessage on NaN/Inf."""
    if not (math.isfinite(command.v) and math.isfinite(command.omega)):
        raise BadMessage('non-finite twist')
    return command


def command_from(data: bytes | TwistFields, stamped: bool) -> TwistFields:
    """
    Return (Omega, v) and the stamp in ns of a Twist or TwistStamped taken raw or in process.

    ``data`` is its CDR bytes or its fields (:func:`odometry_from`); the
    stamp is None for a plain Twist. BadMessage on malformed bytes or NaN/Inf
    (:mod:`ros.cdr`).
    """
    if not isinstance(data, TwistFields):
        try:
            data = decode_twist(data, stamped)
        except ValueError as error:
            raise BadMessage(str(error)) from None
    _finite_command(data.command)
    return data


def pose_stamped_msg(pose: Pose, stamp_ns: int, frame_id: str) -> PoseStamped:
    """Return a pose as geometry_msgs/PoseStamped."""
    msg = PoseStamped()
    msg.header.stamp = to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.pose = pose_to_msg(pose)
    return msg


def read_path(msg: Path, frame_id: str) -> Waypoints:
    """
    Return a nav_msgs/Path's points and end headings, or raise BadMessage.

    The path must be in ``frame_id`` (no tf here to move it) and every
    position plausible. The first and last orientations give the start and
    end headings, when usable (a zero quaternion leaves that heading free).
    """
    if msg.header.frame_id != frame_id:
        raise BadMessage(f"path in frame '{msg.header.frame_id}', expected '{frame_id}'")
    if len(msg.poses) < 2:
        raise BadMessage(f'a path needs at least 2 poses, got {len(msg.poses)}')
    points = []
    for index, stamped in enumerate(msg.poses):
        position = stamped.pose.position
        try:
            plausibility.check_position(position.x, position.y)
        except ValueError as error:
            raise BadMessage(f'pose {index + 1}: {error}') from None
        points.append((position.x, position.y))
    return Waypoints(np.asarray(points), *(_heading(msg.poses[i].pose) for i in (0, -1)))


def _heading(pose: PoseMsg) -> float | None:
    q = pose.orientation
    try:
        return se2.yaw_from_quaternion(q.x, q.y, q.z, q.w)
    except ValueError:
        return None


def read_timed_lap(msg: Path) -> tuple[np.ndarray, Pose]:
    """
    Return a Path's pose times (s from its first pose) and poses, or raise BadMessage.

    For a path whose poses are stamped with their time along it (what
    ``reference_publisher`` publishes on ``reference_path``): the stamps must
    increase, and every pose be plausible.
    """
    stamps = np.array([to_nanoseconds(p.header.stamp) for p in msg.poses], dtype=float)
    if len(stamps) < 2 or np.any(np.diff(stamps) <= 0.0):
        raise BadMessage('no time on its poses (stamps must increase along it)')
    lap = Pose(*(np.array(f) for f in zip(*(pose_from_msg(p.pose) for p in msg.poses))))
    return (stamps - stamps[0]) * 1e-9, lap
