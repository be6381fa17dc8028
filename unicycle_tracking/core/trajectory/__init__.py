# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
References X_d(t), u_d(t) and their timing.

references: the curves; timed_poses: a file of timed poses; path_timing and
smooth_timing: a path without times driven stop-and-go or along its tangent;
time_scaling: pause instead of sprint; reference_grid: which stamps are sent;
timeline: the reference publisher's decisions.
"""
