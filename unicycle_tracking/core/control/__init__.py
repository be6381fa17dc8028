# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The tracking laws and what shapes their command.

controllers: the laws; feedforward; limits: speed and rate limits; mismatch:
the base's turning and speed scale; error_origin: where the spatial error is
taken; linearisation: its linearised decay rate (paper Section 5).
"""
