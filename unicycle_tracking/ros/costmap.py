# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The local costmap's messages to and from the core's types (:mod:`core.loop.collision`).

Nav2's costmap node (``nav2_costmap_2d``, or the one a controller server
hosts) publishes, under its namespace (``local_costmap/``):

* ``costmap`` (nav_msgs/OccupancyGrid: 0 to 100, -1 unknown) and
  ``costmap_raw`` (nav2_msgs/Costmap: the raw costs 0 to 255), both whole,
  transient-local, reliable, depth 1 -- sent when the grid moved or was
  resized (a rolling window follows the robot), or every cycle with
  ``always_send_full_costmap``;
* ``costmap_updates`` (map_msgs/OccupancyGridUpdate) and
  ``costmap_raw_updates`` (nav2_msgs/CostmapUpdate): the cells that changed
  since, otherwise (only while someone subscribes);
* ``published_footprint`` (geometry_msgs/PolygonStamped): the padded
  footprint at the robot's pose in the costmap's global frame, stamped as
  that pose.

:func:`read_grid` takes either whole message, :func:`read_update` either
update (raw costs translated as costmap_2d's publisher translates them),
each a :class:`BadMessage` for what cannot be a costmap; :func:`footprint_msg`
builds ``published_footprint``.
"""

from __future__ import annotations

from typing import Any, Sequence

from geometry_msgs.msg import Point32, PolygonStamped
import numpy as np

from unicycle_tracking.core.loop.collision import (
    CostmapGrid, GridPatch, LETHAL, OCCUPANCY_OF_COST, UNKNOWN)
from unicycle_tracking.ros.conversions import (
    BadMessage, pose_from_msg, to_nanoseconds, to_stamp)


def read_grid(msg: Any) -> CostmapGrid:
    """
    Return a nav_msgs/OccupancyGrid or nav2_msgs/Costmap as a CostmapGrid (OccupancyGrid values).

    BadMessage for no frame, a size that does not match the data, a
    resolution that is not a positive number, an implausible origin, or
    OccupancyGrid values outside -1..100.
    """
    raw = hasattr(msg, 'metadata')  # nav2_msgs/Costmap; else nav_msgs/OccupancyGrid
    info = msg.metadata if raw else msg.info
    width, height = (info.size_x, info.size_y) if raw else (info.width, info.height)
    if not msg.header.frame_id:
        raise BadMessage('a costmap without a frame_id')
    if len(msg.data) != width * height:
        raise BadMessage(f'a costmap of {width} x {height} cells with {len(msg.data)} values')
    data = _values(msg.data, raw).reshape(height, width)
    try:
        return CostmapGrid(msg.header.frame_id, to_nanoseconds(msg.header.stamp),
                           float(info.resolution), pose_from_msg(info.origin), data)
    except ValueError as error:
        raise BadMessage(f'a costmap with {error}') from None


def read_update(msg: Any) -> GridPatch:
    """
    Return a map_msgs/OccupancyGridUpdate or nav2_msgs/CostmapUpdate as a GridPatch.

    BadMessage when its size does not match its data, or for values outside
    OccupancyGrid's -1..100.
    """
    raw = hasattr(msg, 'size_x')  # nav2_msgs/CostmapUpdate; else map_msgs/OccupancyGridUpdate
    width, height = (msg.size_x, msg.size_y) if raw else (msg.width, msg.height)
    if len(msg.data) != width * height:
        raise BadMessage(f'a costmap update of {width} x {height} cells with '
                         f'{len(msg.data)} values')
    return GridPatch(msg.header.frame_id, to_nanoseconds(msg.header.stamp), int(msg.x),
                     int(msg.y), _values(msg.data, raw).reshape(height, width))


def _values(data: Any, raw: bool) -> np.ndarray:
    """Return the cells as OccupancyGrid values (int8): raw costs through costmap_2d's table."""
    dtype = np.uint8 if raw else np.int8
    if hasattr(data, 'typecode') or isinstance(data, (bytes, bytearray)):  # rclpy's arrays
        values = np.frombuffer(data, dtype=dtype)
    else:
        values = np.asarray(data, dtype=dtype)
    if raw:
        return OCCUPANCY_OF_COST[values]
    if values.size and (values.min() < UNKNOWN or values.max() > LETHAL):
        raise BadMessage(f'a costmap value outside {UNKNOWN}..{LETHAL}')
    return values.copy()


def footprint_msg(points: Sequence[tuple[float, float]], frame_id: str,
                  stamp_ns: int) -> PolygonStamped:
    """Return the footprint's polygon (Footprint.at) as published_footprint: a PolygonStamped."""
    msg = PolygonStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = to_stamp(stamp_ns)
    msg.polygon.points = [Point32(x=float(x), y=float(y), z=0.0) for x, y in points]
    return msg
