# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
What a pose, a twist and a quaternion from a wheeled robot may physically be.

The nodes drop a message that fails these checks (with a throttled error
naming the reason) instead of acting on it: a value beyond them is a broken
driver or a corrupt message, not a state of a wheeled robot, and acting on
it commands nonsense (odometry at 1e9 m gave |v| = 1e9 m/s).

* position: within ``MAX_POSITION`` (1000 km) of the frame origin; beyond it
  float64 keeps 0.1 um steps, but no odometry frame of a ground robot is
  that large;
* body twist: |v| <= ``MAX_LINEAR_SPEED`` (100 m/s), |Omega| <=
  ``MAX_ANGULAR_SPEED`` (100 rad/s), each far above what any wheeled robot
  reaches (the paper's runs peak at 42 m/s and 59 rad/s without limits);
* orientation: a quaternion whose norm is within ``QUATERNION_NORM_TOLERANCE``
  (1 %) of 1. The yaw is scale-invariant, so a slightly unnormalised one
  (float32 drivers) reads correctly; (0, 0, 2, 0) does not come from any
  rotation and is refused rather than read as a heading of pi.
"""

from __future__ import annotations

import math

MAX_POSITION = 1.0e6  # m
MAX_LINEAR_SPEED = 100.0  # m/s
MAX_ANGULAR_SPEED = 100.0  # rad/s
QUATERNION_NORM_TOLERANCE = 0.01


def check_position(x: float, y: float) -> None:
    """Raise ValueError unless (x, y) is finite and within MAX_POSITION of the origin."""
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f'non-finite position ({x}, {y})')
    if math.hypot(x, y) > MAX_POSITION:
        raise ValueError(f'position ({x:.6g}, {y:.6g}) m is beyond {MAX_POSITION:.0f} m of the '
                         'frame origin')


def check_twist(v: float, omega: float) -> None:
    """Raise ValueError unless |v| and |Omega| are finite and physically possible."""
    if not (math.isfinite(v) and math.isfinite(omega)):
        raise ValueError('non-finite twist')
    if abs(v) > MAX_LINEAR_SPEED or abs(omega) > MAX_ANGULAR_SPEED:
        raise ValueError(f'twist v = {v:.6g} m/s, Omega = {omega:.6g} rad/s is beyond '
                         f'{MAX_LINEAR_SPEED:.0f} m/s or {MAX_ANGULAR_SPEED:.0f} rad/s')


def check_quaternion(qx: float, qy: float, qz: float, qw: float) -> None:
    """Raise ValueError unless the quaternion is finite and of unit norm within 1 %."""
    if not (math.isfinite(qx) and math.isfinite(qy) and math.isfinite(qz)
            and math.isfinite(qw)):
        raise ValueError(f'non-finite quaternion {(qx, qy, qz, qw)}')
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise ValueError(f'quaternion {(qx, qy, qz, qw)} has norm {norm:.6g}, not 1')
