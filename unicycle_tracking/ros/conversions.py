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
from unicycle_tracking.core.trajectory.path_timing import MIN_LENGTH, Waypoints
from unicycle_tracking.core.trajectory.smooth_timing import CUSP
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


def read_path(msg: Path, frame_id: str, reversing: bool = False) -> Waypoints:
    """
    Return a nav_msgs/Path as waypoints, or raise BadMessage.

    The path must be in ``frame_id`` (no tf here to move it) and every
    position plausible; a position closer than MIN_LENGTH to the one before
    it repeats it and is dropped (NavFn may end on two equal poses). Headings
    come from the positions; an orientation is read only where it carries
    one, as Nav2's planners fill them:

    * the last pose's orientation is the goal yaw, the identity included
      (NavFn, Smac and Theta* write the goal's orientation there, and an
      identity there is a goal facing the frame's x; Nav2's goal checker
      compares with it too); an unusable quaternion (zero norm, NaN) leaves
      the end heading free (the last direction);
    * the others count only when the path carries orientations: some pose
      before the last has one other than the identity. NavFn, Theta* and
      Smac 2D with its smoother off leave the identity on all of them; read
      as headings they would turn the robot toward the frame's x. Such a
      path has no start heading (``path_follower`` uses the robot's own) and
      is driven forward;
    * carried (Smac 2D smoothed: the tangent; Smac Hybrid-A*, State Lattice:
      the vehicle's heading), the first pose's is the start heading, and with
      ``reversing`` each part between cusps (a turn of more than
      :data:`~unicycle_tracking.core.trajectory.smooth_timing.CUSP` at a
      vertex, Nav2's path inversion) whose orientations face against its
      travel on average (mean cosine of orientation minus direction below 0,
      unusable ones not counted) is driven backing up: a planner's reversing
      segment. Without ``reversing`` every part is driven forward, turning
      in place at its cusps (what a robot that must not back up can do).

    All poses at one point (one pose: a planner's answer when start and goal
    share x, y) make a turn in place to the last pose's yaw; without a usable
    one there is nothing to do, and the path is refused.
    """
    if msg.header.frame_id != frame_id:
        raise BadMessage(f"path in frame '{msg.header.frame_id}', expected '{frame_id}'")
    if not msg.poses:
        raise BadMessage('a path needs at least 1 pose, got 0')
    points, quaternions = [], []
    for index, stamped in enumerate(msg.poses):
        position, q = stamped.pose.position, stamped.pose.orientation
        try:
            plausibility.check_position(position.x, position.y)
        except ValueError as error:
            raise BadMessage(f'pose {index + 1}: {error}') from None
        points.append((position.x, position.y))
        quaternions.append((q.x, q.y, q.z, q.w))
    table, q = np.asarray(points, dtype=float), np.asarray(quaternions, dtype=float)
    moved = np.hypot(*np.diff(table, axis=0).T) >= MIN_LENGTH
    keep = np.concatenate(([True], moved))
    yaw, usable = _yaws(q)
    end_heading = float(yaw[-1]) if usable[-1] else None
    if not np.any(moved):
        if end_heading is None:
            raise BadMessage('a path at one point needs a usable orientation on its last pose '
                             'to turn to')
        return Waypoints(table[:1], None, end_heading)
    carried = bool(np.any(np.any(q[:-1, :3] != 0.0, axis=1) & usable[:-1]))
    if not carried:
        return Waypoints(table[keep], None, end_heading)
    start_heading = float(yaw[0]) if usable[0] else None
    if not reversing:
        return Waypoints(table[keep], start_heading, end_heading)
    # a distinct point's orientation as the path arrives (its first repeat) and as it
    # leaves (its last): a turn in place between them (State Lattice) is both
    arrive = np.flatnonzero(keep)
    leave = np.concatenate((arrive[1:] - 1, [len(table) - 1]))
    backward = _backing_up(table[keep], (yaw[arrive], usable[arrive]),
                           (yaw[leave], usable[leave]))
    return Waypoints(table[keep], start_heading, end_heading, backward)


def _yaws(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return each quaternion's yaw and whether it is usable (as se2.yaw_from_quaternion)."""
    with np.errstate(invalid='ignore', over='ignore'):
        norm = np.sum(q * q, axis=1)
        usable = np.isfinite(norm) & (norm >= 1e-12)
        yaw = np.arctan2(2.0 * (q[:, 3] * q[:, 2] + q[:, 0] * q[:, 1]),
                         norm - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2))
    return np.where(usable, yaw, 0.0), usable


def _backing_up(points: np.ndarray, arrive: tuple[np.ndarray, np.ndarray],
                leave: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Return per segment whether its part (between cusps) faces against its travel."""
    steps = np.diff(points, axis=0)
    direction = np.arctan2(steps[:, 1], steps[:, 0])
    cusps = np.flatnonzero(np.abs(se2.wrap_angle(np.diff(direction))) > CUSP) + 1
    # each segment votes with the usable orientations at its two ends
    (arrive_yaw, arrive_usable), (leave_yaw, leave_usable) = arrive, leave
    votes = (np.where(leave_usable[:-1], np.cos(leave_yaw[:-1] - direction), 0.0)
             + np.where(arrive_usable[1:], np.cos(arrive_yaw[1:] - direction), 0.0))
    counted = leave_usable[:-1].astype(int) + arrive_usable[1:].astype(int)
    backward = np.zeros(len(direction), dtype=bool)
    bounds = [0, *cusps.tolist(), len(direction)]
    for a, b in zip(bounds[:-1], bounds[1:]):
        if np.sum(counted[a:b]):
            backward[a:b] = np.sum(votes[a:b]) / np.sum(counted[a:b]) < 0.0
    return backward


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
