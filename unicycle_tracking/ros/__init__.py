# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The rclpy side: parameters, message conversions (conversions, cdr, costmap), the node runner."""
