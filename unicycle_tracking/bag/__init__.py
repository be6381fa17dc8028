# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
rosbag2 bags in MCAP storage, without ROS: write, recover, read.

The layout is what ``ros2 bag info`` / ``ros2 bag play`` on Jazzy read: a
directory with ``metadata.yaml`` (version 9) and one ``.mcap`` file (profile
``ros2``, ``ros2msg`` schemas, ``cdr`` messages, each channel carrying its
offered QoS profiles and its RIHS01 type hash), zstd-compressed chunks.
"""
