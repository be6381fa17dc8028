# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
nav_msgs/Odometry as CDR bytes, without building rclpy message objects.

rclpy builds a Python object tree for every Odometry it takes or is given
(eleven nested messages, each constructor importing its field types): about
45 us a message here, the largest per-robot cost of a fleet in one process.
The layout is fixed but for the two frame strings, so this module reads and
writes it with :mod:`struct` directly -- the same bytes as rclpy's
``serialize_message`` (tested), published and taken raw. Decoded messages
are light objects with the attribute paths of an Odometry
(``msg.header.stamp.sec``, ``msg.pose.pose.position.x``, ...), so
:func:`unicycle_tracking.ros.conversions.read_odometry` checks them
unchanged; the covariances are not read (nothing here uses them).

Layout (plain CDR, little endian, alignment counted from after the 4-byte
encapsulation header): stamp (int32 sec, uint32 nanosec), frame_id and
child_frame_id (uint32 length with the NUL, bytes), then 8-aligned doubles:
pose (x, y, z, qx, qy, qz, qw), 36 covariance, twist (linear x, y, z,
angular x, y, z), 36 covariance.
"""

from __future__ import annotations

import struct
from types import SimpleNamespace

from unicycle_tracking.core import se2
from unicycle_tracking.core.se2 import Pose, UnicycleInput

HEADER = b'\x00\x01\x00\x00'  # CDR, little endian
_STAMP = struct.Struct('<iI')
_LENGTH = struct.Struct('<I')
_POSE = struct.Struct('<7d')
_TWIST = struct.Struct('<6d')
_COVARIANCE = bytes(36 * 8)


def _string(text: str, offset: int) -> tuple[bytes, int]:
    """Return a CDR string starting at payload ``offset`` (4-aligned), and the offset after."""
    pad = -offset % 4
    data = text.encode() + b'\x00'
    return bytes(pad) + _LENGTH.pack(len(data)) + data, offset + pad + 4 + len(data)


def encode_odometry(stamp_ns: int, frame_id: str, child_frame_id: str, pose: Pose,
                    control_input: UnicycleInput) -> bytes:
    """Return the CDR bytes of the Odometry :func:`conversions.odometry_msg` would build."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    parts = [HEADER, _STAMP.pack(sec, nanosec)]
    offset = 8
    for text in (frame_id, child_frame_id):
        data, offset = _string(text, offset)
        parts.append(data)
    parts.append(bytes(-offset % 8))
    qx, qy, qz, qw = se2.quaternion_from_yaw(pose.theta)
    parts += [_POSE.pack(float(pose.x), float(pose.y), 0.0, float(qx), float(qy), float(qz),
                         float(qw)), _COVARIANCE,
              _TWIST.pack(float(control_input.v), 0.0, 0.0, 0.0, 0.0,
                          float(control_input.omega)), _COVARIANCE]
    return b''.join(parts)


def decode_odometry(data: bytes) -> SimpleNamespace:
    """
    Return an Odometry's fields from its CDR bytes, as attributes like the message's.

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
        x, y, z, qx, qy, qz, qw = _POSE.unpack_from(data, 4 + offset)
        lx, ly, lz, ax, ay, az = _TWIST.unpack_from(data, 4 + offset + 7 * 8 + 36 * 8)
    except (struct.error, UnicodeDecodeError) as error:
        raise ValueError(f'truncated or malformed Odometry: {error}') from None
    ns = SimpleNamespace
    return ns(header=ns(stamp=ns(sec=sec, nanosec=nanosec), frame_id=frames[0]),
              child_frame_id=frames[1],
              pose=ns(pose=ns(position=ns(x=x, y=y, z=z),
                              orientation=ns(x=qx, y=qy, z=qz, w=qw))),
              twist=ns(twist=ns(linear=ns(x=lx, y=ly, z=lz), angular=ns(x=ax, y=ay, z=az))))
