# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""Group errors and the Lyapunov function against their matrix definitions."""

import math

import numpy as np

from unicycle_tracking.core.geometry import group_error, se2

RNG = np.random.default_rng(7)
TOL = 1e-12


def random_pose_arrays(n=100):
    return se2.Pose(RNG.uniform(-8, 8, n), RNG.uniform(-8, 8, n), RNG.uniform(-4, 4, n))


def test_spatial_error_pose_matches_matrix():
    state, reference = random_pose_arrays(), random_pose_arrays()
    E = group_error.spatial_error(se2.from_xy_theta(*state), se2.from_xy_theta(*reference))
    pose = group_error.spatial_error_pose(state, reference, np)
    np.testing.assert_allclose(se2.from_xy_theta(*pose), E, atol=TOL)


def test_body_error_is_expressed_in_the_reference_frame():
    state, reference = random_pose_arrays(), random_pose_arrays()
    E = group_error.body_error(se2.from_xy_theta(*state), se2.from_xy_theta(*reference))
    c, s = np.cos(reference.theta), np.sin(reference.theta)
    dx, dy = state.x - reference.x, state.y - reference.y
    np.testing.assert_allclose(E[:, 0, 2], c * dx + s * dy, atol=TOL)
    np.testing.assert_allclose(E[:, 1, 2], -s * dx + c * dy, atol=TOL)


def test_robot_frame_error_is_inverse_body_error():
    state, reference = random_pose_arrays(), random_pose_arrays()
    E_inv = se2.inverse(group_error.body_error(se2.from_xy_theta(*state),
                                               se2.from_xy_theta(*reference)))
    e = group_error.robot_frame_error(state, reference, np)
    np.testing.assert_allclose(se2.from_xy_theta(*e), E_inv, atol=TOL)
    assert np.all(np.abs(e.theta) <= math.pi)


def test_lyapunov_closed_form_equals_frobenius():
    state, reference = random_pose_arrays(), random_pose_arrays()
    E = group_error.spatial_error(se2.from_xy_theta(*state), se2.from_xy_theta(*reference))
    closed = group_error.lyapunov_pose(group_error.spatial_error_pose(state, reference, np), np)
    np.testing.assert_allclose(closed, group_error.lyapunov(E), rtol=1e-12)
    assert group_error.lyapunov(np.eye(3)) == 0.0
    assert group_error.lyapunov(se2.from_xy_theta(0.0, 0.0, math.pi)) == 4.0
