# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The speed a Nav2 speed limit allows, as Nav2's controller server applies it.

Nav2's speed filter (and anything else) publishes ``nav2_msgs/SpeedLimit``
on ``speed_limit``: ``speed_limit`` in m/s, or in percent of the robot's
maximum speed with ``percentage``; 0 means no limit (``NO_SPEED_LIMIT``).
The controller server hands it to its controller (RPP's ``setSpeedLimit``:
the desired speed becomes the base one times the percentage, or the
absolute value). :func:`allowed_speed` is that rule, bounded by the
configured ``max_linear_speed``: a limit never raises the speed above it (a
percentage above 100, an absolute value above the maximum). A message that
is not finite or negative is refused (ValueError, one line): the limit in
force stays.
"""

from __future__ import annotations

import math

NO_SPEED_LIMIT = 0.0  # nav2_msgs/SpeedLimit: no limit


def allowed_speed(limit: float, percentage: bool, max_linear_speed: float) -> float | None:
    """
    Return the linear speed (m/s) a SpeedLimit allows, or None for no limit.

    ``max_linear_speed`` (m/s, finite and > 0) is the configured maximum:
    the base of a percentage and the bound of the result.
    """
    if not math.isfinite(limit) or limit < 0.0:
        raise ValueError(f'speed limit {limit!r} refused: a finite number >= 0 (0 = none)')
    if limit == NO_SPEED_LIMIT:
        return None
    speed = max_linear_speed * limit / 100.0 if percentage else limit
    return min(speed, max_linear_speed)
