# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The ROS-free core: SE(2), references, controllers, simulation, analysis.

Nothing under this package imports rclpy; the nodes in
:mod:`unicycle_tracking.nodes` only wire it to topics, parameters and timers.
"""
