# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
When the time between two odometry messages is a gap, not the odometry's rate.

Over a gap the controller sent no command (it sends one per odometry
message) and the base may have stopped on its own command timeout, so what
it realised over the gap says nothing of its scale or of what is left of it
(:mod:`mismatch`, :mod:`rate_integral`). A step is a gap when it is longer
than a floor (a fraction of the estimator's window, a quarter of a second)
*and* more than ``GAP_STEPS`` times the step before it: odometry that comes
at 3 Hz has steps of 0.33 s, none of them a gap, and a second's silence
within 50 Hz odometry is one.
"""

from __future__ import annotations

GAP_STEPS = 2.0  # a step longer than this many times the one before is a gap (above the floor)


def is_gap(step: float, step_before: float, floor: float) -> bool:
    """Return True if ``step`` (s) after ``step_before`` (NaN: none yet) is a gap."""
    return step > floor and not step <= GAP_STEPS * step_before
