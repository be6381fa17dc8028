# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""Spatial-error trajectory tracking for the kinematic unicycle on SE(2)."""
