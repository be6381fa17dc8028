# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The ROS-free core, in the order its sub-packages build on each other.

geometry (SE(2), the group error) <- config (settings and checks) <-
trajectory (references and their timing) <- control (laws, limits, error
origin) <- loop (one tracking step, the command gate) <- sim (simulated
bases and clocks). Nothing under this package imports rclpy, or the offline
study (:mod:`unicycle_tracking.study`); the nodes in
:mod:`unicycle_tracking.nodes` only wire it to topics, parameters and timers.
"""
