# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
SE(2) and the group errors.

se2: poses, the group, its exponential and adjoint; group_error: the spatial
error E = X X_d^-1, L(E) = 1/2 |E - I|_F^2 and the position and heading
errors; plausibility: the poses and twists no wheeled robot has, one rule for
references and odometry.
"""
