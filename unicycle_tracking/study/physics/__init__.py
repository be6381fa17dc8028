# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The controllers on physically simulated bases (pybullet), offline.

measure: the constant-command probe (the base's realised / commanded ratios)
and the real-robot configuration tracking its ellipse on each base of
:mod:`unicycle_tracking.core.sim.physics`, with and without the turning and
speed-scale estimate.
"""
