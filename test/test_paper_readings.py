# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The two readings of the paper's Figure 6 claim: each makes (3, 3) the slower case."""

import math

import numpy as np
import pytest

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.sim.simulation import simulate
from unicycle_tracking.study.metrics import tracking_metrics
from unicycle_tracking.study.paper_readings import PrintedInputs, reading


def spatial_metrics(run, duration):
    result = simulate(make_controller('spatial', k_omega=run.gain, k_v=run.gain),
                      run.reference, run.initial_pose, duration, run.dt)
    return tracking_metrics(result.t, result.state, result.reference, result.command)


def test_the_printed_inputs_close_a_lap_that_is_not_the_printed_ellipse():
    reference = PrintedInputs()
    t = np.linspace(0.0, reference.period, 2001)
    lap = reference.pose(t)
    # v_d has half the period and the symmetry that closes the lap; the trapezoid rule on
    # a 1e-4 s grid leaves rounding-level closure
    assert math.hypot(lap.x[-1] - lap.x[0], lap.y[-1] - lap.y[0]) < 1e-9
    width, height = np.ptp(lap.x), np.ptp(lap.y)
    assert width == pytest.approx(5.946, abs=1e-3) and height == pytest.approx(6.999, abs=1e-3)
    # the inputs are the printed ones
    u = reference.control_input(1.0)
    assert u.omega == pytest.approx(2 * math.pi / 5)
    assert u.v == pytest.approx(math.hypot(3 * math.cos(2 * math.pi / 5), 5 * math.sin(
        2 * math.pi / 5)))


def test_printed_inputs_reading_makes_the_3_3_run_slower():
    """Measured: (0, 0) settles in 38.3 s; (3, 3) not within 60 s (0.97 m left)."""
    centred, offset = (spatial_metrics(run, 60.0) for run in reading('printed-inputs'))
    assert centred.settling_time < 60.0 and offset.settling_time == math.inf
    assert offset.iae_position > 2 * centred.iae_position


def test_high_gains_reading_makes_the_3_3_run_slower_and_needs_a_small_step():
    """
    Measured with k = 4: at 1 kHz (0, 0) settles in 10.7 s, (3, 3) in 12.3 s.

    At 100 Hz (3, 3) does not converge (2.6 m left after 30 s).
    """
    runs = {run.label: run for run in reading('high-gains')}
    fine = {c: spatial_metrics(runs[f'origin_{c}_dt_0.001'], 30.0) for c in ('0_0', '3_3')}
    assert fine['3_3'].settling_time > fine['0_0'].settling_time
    coarse = spatial_metrics(runs['origin_3_3_dt_0.01'], 30.0)
    assert coarse.settling_time == math.inf and coarse.final_position_error > 1.0
