# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The tracking laws and what shapes their command.

controllers: the laws; feedforward; limits: speed and rate limits; mismatch:
the base's turning and speed scale; rate_integral: integral action on the
rates the base did not realise; command_history: the commands in flight;
base_compensation: the three together with the prediction over the base's
delay (compensate_mismatch); odometry_gap: when a step between two odometry
messages is a gap, which mismatch and rate_integral do not learn from;
error_origin: where the spatial error is taken; linearisation: its
linearised decay rate (paper Section 5).
"""
