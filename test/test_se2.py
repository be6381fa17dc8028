# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Property tests of the SE(2) module.

Tolerances are a few hundred ulps of the values involved (|p| <= 10 m).
"""

import math

import numpy as np
import pytest

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose

RNG = np.random.default_rng(20261213)
TOL = 1e-12


def random_poses(n=200):
    return se2.from_xy_theta(RNG.uniform(-10, 10, n), RNG.uniform(-10, 10, n),
                             RNG.uniform(-math.pi, math.pi, n))


def test_wedge_vee_round_trip_in_paper_order():
    xi = np.array([0.3, 1.5, -2.0])
    hat = se2.wedge(xi)
    np.testing.assert_array_equal(hat, [[0, -0.3, 1.5], [0.3, 0, -2.0], [0, 0, 0]])
    np.testing.assert_array_equal(se2.vee(hat), xi)


def test_exp_log_round_trip():
    X = random_poses()
    np.testing.assert_allclose(se2.exp(se2.log(X)), X, atol=TOL)


def test_log_exp_round_trip_including_small_angles():
    xi = RNG.uniform(-3, 3, (300, 3))
    xi[:100, 0] *= 1e-9
    xi[100:110, 0] = 0.0
    np.testing.assert_allclose(se2.log(se2.exp(xi)), xi, atol=TOL)


def test_exp_small_angle_limit():
    # exp's translation is V(Omega) v = v + Omega/2 1^x v + O(Omega^2)
    omega, v = 1e-8, np.array([2.0, -1.0])
    X = se2.exp([omega, *v])
    expected = v + 0.5 * omega * np.array([-v[1], v[0]])
    np.testing.assert_allclose(X[:2, 2], expected, atol=1e-15)
    np.testing.assert_allclose(se2.exp([0.0, *v])[:2, 2], v, atol=0)


def test_exp_matches_series():
    xi = np.array([0.7, 1.2, -0.4])
    series, term = np.eye(3), np.eye(3)
    for k in range(1, 30):
        term = term @ se2.wedge(xi) / k
        series = series + term
    np.testing.assert_allclose(se2.exp(xi), series, atol=TOL)


def test_inverse_and_compose():
    X = random_poses()
    np.testing.assert_allclose(se2.compose(X, se2.inverse(X)), np.broadcast_to(np.eye(3), X.shape),
                               atol=TOL)


def test_adjoint_matrix_is_conjugation():
    X = random_poses()
    xi = RNG.normal(size=(len(X), 3))
    by_conjugation = se2.vee(se2.adjoint(X, se2.wedge(xi)))
    by_matrix = np.einsum('nij,nj->ni', se2.adjoint_matrix(X), xi)
    np.testing.assert_allclose(by_matrix, by_conjugation, atol=TOL)


def test_project_se2_keeps_se2_and_drops_the_rest():
    xi_hat = se2.wedge(RNG.normal(size=3))
    np.testing.assert_allclose(se2.project_se2(xi_hat), xi_hat, atol=0)
    np.testing.assert_allclose(se2.project_se2(np.diag([1.0, 2.0, 3.0])), np.zeros((3, 3)))


def test_plus_is_right_multiplication_by_exp():
    X = random_poses(50)
    xi = RNG.normal(size=(50, 3))
    xi[:10, 0] = 0.0
    pose = se2.pose_from_matrix(X)
    moved = se2.plus(pose, tuple(xi.T), np)
    expected = se2.pose_from_matrix(se2.compose(X, se2.exp(xi)))
    np.testing.assert_allclose(moved.x, expected.x, atol=TOL)
    np.testing.assert_allclose(moved.y, expected.y, atol=TOL)
    np.testing.assert_allclose(se2.wrap_angle(moved.theta - expected.theta), 0.0, atol=TOL)
    scalar = se2.plus(Pose(*(float(f[0]) for f in pose)), tuple(float(v) for v in xi[0]))
    assert scalar == pytest.approx(tuple(f[0] for f in moved), abs=TOL)


def test_wrap_angle():
    angles = RNG.uniform(-50, 50, 1000)
    wrapped = se2.wrap_angle(angles)
    assert np.all(wrapped >= -math.pi) and np.all(wrapped < math.pi)
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), atol=1e-12)
    np.testing.assert_allclose(np.sin(wrapped), np.sin(angles), atol=1e-12)
    assert se2.wrap_angle(math.pi) == -math.pi
    assert se2.wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


def test_pose_matrix_round_trip():
    pose = Pose(1.0, -2.0, 3.0)
    assert se2.pose_from_matrix(se2.from_xy_theta(*pose)) == pytest.approx(pose)


@pytest.mark.parametrize('theta', [0.0, 0.5, -2.5, math.pi - 1e-9])
def test_quaternion_round_trip(theta):
    q = se2.quaternion_from_yaw(theta)
    assert se2.yaw_from_quaternion(*q) == pytest.approx(theta, abs=1e-12)
    assert se2.yaw_from_quaternion(*(3.0 * c for c in q)) == pytest.approx(theta, abs=1e-12)


@pytest.mark.parametrize('q', [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, math.nan, 1.0),
                               (0.0, 0.0, math.inf, 1.0)])
def test_unusable_quaternion_is_rejected(q):
    with pytest.raises(ValueError, match='quaternion'):
        se2.yaw_from_quaternion(*q)


def test_minus_is_the_log_of_the_relative_pose_and_inverts_plus():
    rng = np.random.default_rng(7)
    for _ in range(200):
        a = se2.Pose(*rng.uniform(-50, 50, 2), rng.uniform(-4, 4))
        b = se2.Pose(*rng.uniform(-50, 50, 2), rng.uniform(-4, 4))
        want = se2.log(se2.compose(se2.inverse(se2.from_xy_theta(*a)), se2.from_xy_theta(*b)))
        got = se2.minus(b, a)
        # the same closed forms in another arrangement: rounding of 100 m coordinates
        np.testing.assert_allclose(got, want, atol=1e-9)
        back = se2.plus(a, got)
        assert back.x == pytest.approx(b.x, abs=1e-9) and back.y == pytest.approx(b.y, abs=1e-9)
        assert se2.wrap_angle(back.theta - b.theta) == pytest.approx(0.0, abs=1e-12)
    batch = se2.minus(se2.Pose(np.ones(3), np.zeros(3), np.full(3, 0.5)),
                      se2.Pose(np.zeros(3), np.zeros(3), np.zeros(3)), np)
    np.testing.assert_allclose(batch[0], 0.5)
