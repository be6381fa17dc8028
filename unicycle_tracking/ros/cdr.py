# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The per-step messages as CDR bytes, without building rclpy message objects.

rclpy builds a Python object tree for every Odometry it takes or is given
(eleven nested messages, each constructor importing its field types): about
45 us a message here, the largest per-robot cost of a fleet in one process.
The layout is fixed but for the two frame strings, so this module reads and
writes it with :mod:`struct` directly -- the same bytes as rclpy's
``serialize_message`` (tested), published and taken raw. A decoded Odometry
is an :class:`OdometryFields` tuple of what the nodes read of it (one tuple,
not eleven nested objects), which
:func:`unicycle_tracking.ros.conversions.check_odometry` checks as it
checks a message's; z, roll, pitch, the lateral twist and the covariances
are not read (nothing here uses them).

Layout (plain CDR, little endian, alignment counted from after the 4-byte
encapsulation header): stamp (int32 sec, uint32 nanosec), frame_id and
child_frame_id (uint32 length with the NUL, bytes), then 8-aligned doubles:
pose (x, y, z, qx, qy, qz, qw), 36 covariance, twist (linear x, y, z,
angular x, y, z), 36 covariance.

The controller's other per-step messages are written the same way:
geometry_msgs/Twist (six
doubles), TwistStamped, PoseStamped and Vector3Stamped (a header, then
8-aligned doubles), and the simulator's rosgraph_msgs/Clock (a stamp alone);
Twist and TwistStamped are also read back
(:func:`decode_twist`, a :class:`TwistFields`), for the simulators' raw
``cmd_vel``.

Inside one process the fields themselves are handed from publisher to
subscriber (:mod:`unicycle_tracking.ros.intra_process`):
:meth:`OdometryFields.from_planar` and :meth:`TwistFields.of` build what
decoding the bytes would read, the same values as Python floats (tested),
so a subscriber cannot tell which way a message came.
"""

from __future__ import annotations

import functools
import struct
from typing import NamedTuple

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

HEADER = b'\x00\x01\x00\x00'  # CDR, little endian
_STAMP = struct.Struct('<iI')
_LENGTH = struct.Struct('<I')
_POSE = struct.Struct('<7d')
_TWIST = struct.Struct('<6d')
_VECTOR3 = struct.Struct('<3d')
_COVARIANCE = bytes(36 * 8)


class OdometryFields(NamedTuple):
    """What the nodes read of a nav_msgs/Odometry: stamp, frames, planar pose, body twist."""

    stamp_ns: int
    frame_id: str
    child_frame_id: str
    x: float
    y: float
    orientation: tuple[float, float, float, float]  # quaternion (x, y, z, w)
    v: float  # twist.linear.x
    omega: float  # twist.angular.z

    @classmethod
    def from_planar(cls, stamp_ns: int, frame_id: str, child_frame_id: str, pose: Pose,
                    control_input: UnicycleInput) -> OdometryFields:
        """
        Return the fields of a planar pose and body input, as decoding their CDR bytes reads them.

        Python floats and the quaternion of the yaw, exactly what
        :func:`decode_odometry` returns for :func:`encode_odometry`'s bytes (tested):
        what a process's own subscriptions are handed instead of those bytes.
        """
        qx, qy, qz, qw = se2.quaternion_from_yaw(pose.theta)
        return cls(int(stamp_ns), frame_id, child_frame_id, float(pose.x), float(pose.y),
                   (float(qx), float(qy), float(qz), float(qw)), float(control_input.v),
                   float(control_input.omega))


class TwistFields(NamedTuple):
    """What the nodes read of a Twist or TwistStamped: (Omega, v) and the stamp (None: a Twist)."""

    command: UnicycleInput
    stamp_ns: int | None

    @classmethod
    def of(cls, command: UnicycleInput, stamp_ns: int | None) -> TwistFields:
        """Return a command's fields as decoding its CDR bytes reads them (Python floats)."""
        return cls(UnicycleInput(float(command.omega), float(command.v)),
                   None if stamp_ns is None else int(stamp_ns))


def stop_fields(stamped: bool) -> TwistFields:
    """Return a zero command's fields: a TwistStamped stamped 0, or a Twist (an emergency stop)."""
    return TwistFields(UnicycleInput(0.0, 0.0), 0 if stamped else None)


def _string(text: str, offset: int) -> tuple[bytes, int]:
    """Return a CDR string starting at payload ``offset`` (4-aligned), and the offset after."""
    pad = -offset % 4
    data = text.encode() + b'\x00'
    return bytes(pad) + _LENGTH.pack(len(data)) + data, offset + pad + 4 + len(data)


def _stamp(stamp_ns: int) -> bytes:
    """Return a builtin_interfaces/Time (int32 sec, uint32 nanosec) of integer nanoseconds."""
    return _STAMP.pack(*divmod(int(stamp_ns), 1_000_000_000))


def _stamped(stamp_ns: int, *frames: str) -> list[bytes]:
    """Return the encapsulation, stamp and frame strings, padded for the doubles after them."""
    return [HEADER, _stamp(stamp_ns), _frames(frames)]


@functools.lru_cache(maxsize=256)
def _frames(frames: tuple[str, ...]) -> bytes:
    """Return the frame strings after a stamp, padded to 8 (the same for every message)."""
    parts, offset = [], 8
    for text in frames:
        data, offset = _string(text, offset)
        parts.append(data)
    return b''.join(parts) + bytes(-offset % 8)


def _pose(pose: Pose) -> bytes:
    """Return geometry_msgs/Pose's seven doubles for a planar pose (z = 0)."""
    qx, qy, qz, qw = se2.quaternion_from_yaw(pose.theta)
    return _POSE.pack(float(pose.x), float(pose.y), 0.0, float(qx), float(qy), float(qz),
                      float(qw))


def _twist(command: UnicycleInput) -> bytes:
    """Return geometry_msgs/Twist's six doubles for a unicycle input."""
    return _TWIST.pack(float(command.v), 0.0, 0.0, 0.0, 0.0, float(command.omega))


def encode_odometry(stamp_ns: int, frame_id: str, child_frame_id: str, pose: Pose,
                    control_input: UnicycleInput) -> bytes:
    """Return the CDR bytes of the Odometry :func:`conversions.odometry_msg` would build."""
    return encode_odometry_fields(OdometryFields.from_planar(stamp_ns, frame_id, child_frame_id,
                                                             pose, control_input))


def encode_odometry_fields(fields: OdometryFields) -> bytes:
    """Return the CDR bytes of an Odometry with these fields (z, roll, pitch and the rest 0)."""
    return b''.join([*_stamped(fields.stamp_ns, fields.frame_id, fields.child_frame_id),
                     _POSE.pack(fields.x, fields.y, 0.0, *fields.orientation), _COVARIANCE,
                     _TWIST.pack(fields.v, 0.0, 0.0, 0.0, 0.0, fields.omega), _COVARIANCE])


def encode_clock(stamp_ns: int) -> bytes:
    """Return the CDR bytes of a rosgraph_msgs/Clock at ``stamp_ns``."""
    return HEADER + _stamp(stamp_ns)


def encode_twist(command: UnicycleInput) -> bytes:
    """Return the CDR bytes of a geometry_msgs/Twist: linear.x = v, angular.z = Omega."""
    return HEADER + _twist(command)


def encode_twist_stamped(command: UnicycleInput, stamp_ns: int, frame_id: str) -> bytes:
    """Return the CDR bytes of a geometry_msgs/TwistStamped (the twist as in Twist)."""
    return b''.join([*_stamped(stamp_ns, frame_id), _twist(command)])


def encode_twist_fields(fields: TwistFields, frame_id: str) -> bytes:
    """Return a TwistStamped in ``frame_id`` for stamped fields, else a Twist."""
    if fields.stamp_ns is None:
        return encode_twist(fields.command)
    return encode_twist_stamped(fields.command, fields.stamp_ns, frame_id)


def encode_pose_stamped(pose: Pose, stamp_ns: int, frame_id: str) -> bytes:
    """Return the CDR bytes of the PoseStamped :func:`conversions.pose_stamped_msg` builds."""
    return b''.join([*_stamped(stamp_ns, frame_id), _pose(pose)])


def encode_vector3_stamped(vector: tuple[float, float, float], stamp_ns: int,
                           frame_id: str) -> bytes:
    """Return the CDR bytes of a geometry_msgs/Vector3Stamped."""
    return b''.join([*_stamped(stamp_ns, frame_id), _VECTOR3.pack(*map(float, vector))])


def decode_twist(data: bytes, stamped: bool) -> TwistFields:
    """
    Return a Twist's (or TwistStamped's) fields: (Omega, v) and the stamp in ns.

    v is linear.x and Omega angular.z; the stamp is None unless ``stamped``.
    ValueError (one line) on bytes that are not a little-endian CDR message
    of that type.
    """
    if len(data) < 4 or data[:4] != HEADER:
        raise ValueError('not a little-endian CDR message')
    try:
        stamp_ns, offset = None, 0
        if stamped:
            sec, nanosec = _STAMP.unpack_from(data, 4)
            stamp_ns = sec * 1_000_000_000 + nanosec
            (length,) = _LENGTH.unpack_from(data, 4 + 8)
            offset = 8 + 4 + length
            offset += -offset % 8
        v, _, _, _, _, omega = _TWIST.unpack_from(data, 4 + offset)
    except struct.error as error:
        raise ValueError(f'truncated or malformed Twist: {error}') from None
    return TwistFields(UnicycleInput(omega, v), stamp_ns)


def decode_odometry(data: bytes) -> OdometryFields:
    """
    Return the fields the nodes read of an Odometry, from its CDR bytes.

    ValueError (one line) on bytes that are not a little-endian CDR Odometry.
    """
    if len(data) < 12 or data[:4] != HEADER:
        raise ValueError('not a little-endian CDR message')
    try:
        sec, nanosec = _STAMP.unpack_from(data, 4)
        offset = 8
        frames = []
        for _ in range(2):
            offset += -offset % 4
            (length,) = _LENGTH.unpack_from(data, 4 + offset)
            start = 4 + offset + 4
            frames.append(data[start:start + length - 1].decode())
            offset += 4 + length
        offset += -offset % 8
        x, y, _, qx, qy, qz, qw = _POSE.unpack_from(data, 4 + offset)
        v, _, _, _, _, omega = _TWIST.unpack_from(data, 4 + offset + 7 * 8 + 36 * 8)
    except (struct.error, UnicodeDecodeError) as error:
        raise ValueError(f'truncated or malformed Odometry: {error}') from None
    return OdometryFields(sec * 1_000_000_000 + nanosec, frames[0], frames[1], x, y,
                          (qx, qy, qz, qw), v, omega)
