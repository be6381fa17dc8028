# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The controllers: the paper's two forms agree, laws reduce to u_d at zero error."""

import math

import numpy as np
import pytest

from unicycle_tracking.core.control.controllers import CONTROLLERS, make_controller
from unicycle_tracking.core.control.controllers.spatial import (
    spatial_correction, spatial_correction_matrix)
from unicycle_tracking.core.geometry import group_error, se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

RNG = np.random.default_rng(3)


def random_pose_arrays(n=200):
    return Pose(RNG.uniform(-8, 8, n), RNG.uniform(-8, 8, n), RNG.uniform(-4, 4, n))


def test_component_form_equals_matrix_form():
    state, reference = random_pose_arrays(), random_pose_arrays()
    components = np.stack(spatial_correction(state, reference, np), axis=-1)
    matrix = spatial_correction_matrix(se2.from_xy_theta(*state), se2.from_xy_theta(*reference))
    # |u_tilde| is up to ~200 here; the two forms round differently at ~1e-16 relative.
    np.testing.assert_allclose(components, matrix, rtol=1e-12, atol=1e-12)


def test_lyapunov_derivative_is_minus_gain_weighted_gradient_norm():
    # dL/dt = <E - I, E Ad_{X_d} (B u_tilde)^wedge>_F = -g^T K g (proof of Theorem 5.1)
    controller = make_controller('spatial', k_omega=0.5, k_v=3.0)
    state, reference = random_pose_arrays(), random_pose_arrays()
    zero = UnicycleInput(np.zeros(200), np.zeros(200))
    u_tilde = np.stack(controller.command(state, reference, zero, np), axis=-1)
    X_d = se2.from_xy_theta(*reference)
    E = group_error.spatial_error(se2.from_xy_theta(*state), X_d)
    twist = np.einsum('ij,nj->ni', se2.B, u_tilde)
    E_dot = E @ se2.adjoint(X_d, se2.wedge(twist))
    l_dot = np.sum((E - np.eye(3)) * E_dot, axis=(-2, -1))
    g = -np.stack(spatial_correction(state, reference, np), axis=-1)
    np.testing.assert_allclose(l_dot, -(0.5 * g[:, 0] ** 2 + 3.0 * g[:, 1] ** 2),
                               rtol=1e-9, atol=1e-9)
    assert np.all(l_dot <= 1e-9)


@pytest.mark.parametrize('name', sorted(CONTROLLERS))
def test_zero_error_gives_reference_input(name):
    reference = Pose(1.0, -2.0, 0.4)
    u_d = UnicycleInput(0.3, 2.5)
    assert make_controller(name).command(reference, reference, u_d) == pytest.approx(u_d)


@pytest.mark.parametrize('name', sorted(CONTROLLERS))
def test_batch_equals_scalar(name):
    controller = make_controller(name)
    state, reference = random_pose_arrays(20), random_pose_arrays(20)
    u_d = UnicycleInput(RNG.uniform(-1, 1, 20), RNG.uniform(0.5, 5, 20))
    batch = controller.command(state, reference, u_d, np)
    for i in range(20):
        scalar = controller.command(Pose(*(float(f[i]) for f in state)),
                                    Pose(*(float(f[i]) for f in reference)),
                                    UnicycleInput(float(u_d.omega[i]), float(u_d.v[i])))
        assert scalar == pytest.approx((batch.omega[i], batch.v[i]), rel=1e-12, abs=1e-12)


def test_error_origin_is_a_change_of_frame():
    offset = (3.0, -1.5)
    shifted = make_controller('spatial', error_origin=offset)
    plain = make_controller('spatial')
    state, reference = Pose(1.0, 2.0, 0.3), Pose(-0.5, 1.0, 1.2)
    u_d = UnicycleInput(0.4, 1.0)
    moved = [Pose(p.x + offset[0], p.y + offset[1], p.theta) for p in (state, reference)]
    assert shifted.command(*moved, u_d) == pytest.approx(plain.command(state, reference, u_d))
    assert plain.command(*moved, u_d) != pytest.approx(plain.command(state, reference, u_d))


@pytest.mark.parametrize('name, gains, message', [
    ('spatial', {'k_omega': -1.0},
     r"'spatial.k_omega': got -1.0, allowed: a number in \(0, 100\]"),
    ('kanayama', {'k_x': math.nan}, r"'kanayama.k_x': got nan"),
    ('panteley', {'c3': -1.0}, r"'panteley.c3': got -1.0, allowed: a number in \(-1, 100\]"),
    ('ramsete', {'zeta': 1.5}, r"'ramsete.zeta': got 1.5, allowed: a number in \(0, 1\)"),
    ('spatial', {'error_origin': (1.0,)}, r'spatial.error_origin'),
    ('kanayama', {'k_z': 1.0}, r'unknown gains'),
    ('pid', {}, r"controller: got 'pid', allowed: kanayama, panteley, ramsete, spatial"),
])
def test_invalid_gains_are_rejected_with_reason(name, gains, message):
    with pytest.raises(ValueError, match=message):
        make_controller(name, **gains)
