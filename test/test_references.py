# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
References are feasible: integrating u_d from X_d(0) reproduces X_d(t).

The integrator holds u_d at each step's midpoint and steps exactly on SE(2),
a second-order method: the error over a lap is C dt^2, so halving dt must
divide it by about 4, and at dt = 1e-3 it is below 1e-4 m (C < 100 here).
The paper's printed Omega_d = h gives an O(1) error: it is not a feasible input.
"""

import math

import numpy as np
import pytest

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.trajectory.references import (
    circle, Ellipse, FigureEight, make_reference, PAPER_ANGULAR_FREQUENCY)

REFERENCES = {
    'paper ellipse': Ellipse(),
    'ellipse (3,3)': Ellipse(origin=(3.0, 3.0)),
    'clockwise, phased': Ellipse(semi_axes=(2.0, 1.0), angular_frequency=0.9, phase=1.0,
                                 direction=-1),
    'circle': circle(2.0, origin=(-1.0, 4.0)),
    'figure eight': FigureEight(semi_axes=(4.0, 3.0), angular_frequency=0.5),
}


def integrate_lap(reference, dt, omega_of=None):
    """Worst position and heading error over one lap of integrating u_d."""
    steps = int(round(reference.period / dt))
    t_mid = (np.arange(steps) + 0.5) * dt
    u = reference.control_input(t_mid)
    omega = u.omega if omega_of is None else omega_of(t_mid)
    start = reference.pose(0.0)
    pose = Pose(float(start.x), float(start.y), float(start.theta))
    worst_position = worst_heading = 0.0
    for k in range(steps):
        pose = se2.plus(pose, (dt * omega[k], dt * u.v[k], 0.0))
        target = reference.pose((k + 1) * dt)
        worst_position = max(worst_position, math.hypot(pose.x - target.x, pose.y - target.y))
        worst_heading = max(worst_heading, abs(se2.wrap_angle(pose.theta - target.theta)))
    return worst_position, worst_heading


@pytest.mark.parametrize('name', REFERENCES)
def test_integrated_input_reproduces_pose(name):
    reference = REFERENCES[name]
    coarse = integrate_lap(reference, 2e-3)
    fine = integrate_lap(reference, 1e-3)
    assert fine[0] < 1e-4 and fine[1] < 1e-4
    for c, f in zip(coarse, fine):
        if c > 1e-9:  # above rounding, the error must shrink as dt^2
            assert 3.0 < c / f < 5.0


def test_paper_printed_inputs_are_not_feasible():
    reference = Ellipse()
    position, heading = integrate_lap(reference, 1e-3, lambda t: np.full_like(
        t, PAPER_ANGULAR_FREQUENCY))
    assert position > 0.1


def test_heading_is_tangent_and_speed_positive():
    reference = FigureEight()
    t = np.linspace(0.0, reference.period, 1001)
    h = 1e-6
    pose, ahead = reference.pose(t), reference.pose(t + h)
    tangent = np.arctan2(ahead.y - pose.y, ahead.x - pose.x)
    np.testing.assert_allclose(se2.wrap_angle(tangent - pose.theta), 0.0, atol=1e-5)
    assert np.all(reference.control_input(t).v > 0.0)


def test_make_reference_by_name_and_validation():
    assert make_reference('circle', semi_axes=(2.0, 9.0)).semi_axes == (2.0, 2.0)
    with pytest.raises(ValueError, match='unknown trajectory'):
        make_reference('spiral')
    with pytest.raises(ValueError, match='positive'):
        Ellipse(semi_axes=(-1.0, 2.0))
    with pytest.raises(ValueError, match='finite'):
        Ellipse(origin=(math.nan, 0.0))
