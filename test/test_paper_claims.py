# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The paper's claims, checked on the core's simulation.

Simulations hold each command for dt and step exactly on SE(2). The
continuous-time claims hold up to discretisation terms whose order in dt is
derived in :mod:`unicycle_tracking.core.control.feedforward`; tests check those orders
by halving dt rather than with fitted tolerances.
"""

import math

import numpy as np
import pytest

from unicycle_tracking.core.control import linearisation

from unicycle_tracking.core.control.controllers import CONTROLLERS, make_controller
from unicycle_tracking.core.control.controllers.base import Controller
from unicycle_tracking.core.geometry import group_error, se2
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.sim.simulation import simulate
from unicycle_tracking.core.trajectory.references import circle, Ellipse
from unicycle_tracking.study.paper import PAPER_CASES, PAPER_DURATION


class FeedforwardOnly(Controller):
    """u = u_d: no correction."""

    name = 'feedforward_only'

    def command(self, state, reference, reference_input, m=math):
        return reference_input


def spatial_lyapunov(run):
    """L along a run; a batch run's reference is broadcast over its runs."""
    reference = Pose(*(f.reshape(f.shape + (1,) * (np.ndim(run.state.x) - 1))
                       for f in run.reference))
    return group_error.lyapunov_pose(group_error.spatial_error_pose(run.state, reference, np), np)


def open_loop_drift(reference, dt, feedforward):
    """Max over one lap of |E_R(t) - E_R(0)| and of |E_L(t) - E_L(0)| under u = u_d."""
    start = reference.pose(0.0)
    offset = Pose(float(start.x) + 1.0, float(start.y) - 0.5, float(start.theta) + 0.3)
    run = simulate(FeedforwardOnly(), reference, offset, reference.period, dt, feedforward)
    X, X_d = se2.from_xy_theta(*run.state), se2.from_xy_theta(*run.reference)
    E_r, E_l = group_error.spatial_error(X, X_d), group_error.body_error(X, X_d)
    return (np.max(np.abs(E_r - E_r[0])), np.max(np.abs(E_l - E_l[0])))


def test_synchrony_spatial_error_is_constant_under_feedforward():
    reference = Ellipse(origin=(3.0, 3.0))
    # Constant-input reference: one held step is exact, E_R is constant to rounding.
    drift_r, drift_l = open_loop_drift(circle(3.0), 0.01, 'discrete')
    assert drift_r < 1e-12
    assert drift_l > 0.5
    # Ellipse: the body error moves by O(1); the spatial error's drift is a pure
    # discretisation term, O(dt^2) per lap with the discrete feed-forward and
    # O(dt) with u_d(t) held; halving dt shows the order.
    for feedforward, order in (('discrete', 2), ('continuous', 1)):
        coarse_r, coarse_l = open_loop_drift(reference, 0.01, feedforward)
        fine_r, _ = open_loop_drift(reference, 0.005, feedforward)
        assert coarse_l > 0.5
        assert 2 ** order * 0.8 < coarse_r / fine_r < 2 ** order * 1.2
    assert open_loop_drift(reference, 0.01, 'discrete')[0] < 2e-4


@pytest.mark.parametrize('origin', [(0.0, 0.0), (3.0, 3.0)])
def test_lyapunov_never_increases_with_exact_feedforward(origin):
    # dL/dt = -|g|^2 <= 0 in continuous time (test_controllers). A held step
    # changes L by -dt g^T g (1 - O(dt |A|^2)), still <= 0 at 100 Hz, so where
    # the discrete feed-forward is exact (constant-input reference) L may
    # rise by rounding only.
    reference = circle(4.0, origin=origin, angular_frequency=1.0)
    start = reference.pose(0.0)
    initial = Pose(float(start.x) + 3.0, float(start.y) - 2.0, float(start.theta) + math.pi / 2)
    run = simulate(make_controller('spatial'), reference, initial, 60.0, 0.01, 'discrete')
    L = spatial_lyapunov(run)
    assert L[-1] < 1e-3 * L[0]
    assert np.max(np.diff(L)) <= 1e-14 * L[0]


@pytest.mark.parametrize('case', PAPER_CASES, ids=lambda c: c.label)
def test_lyapunov_increases_on_the_ellipse_only_by_the_feedforward_residual(case):
    # On the ellipse the held discrete feed-forward leaves an O(dt^3) residual
    # a step (the dropped lateral twist). What it adds to L, less the
    # controller's decrease, is tiny and vanishes at least as dt^2.
    increases = []
    for dt in (0.01, 0.005):
        run = simulate(make_controller('spatial'), case.reference, case.initial_pose,
                       PAPER_DURATION, dt, 'discrete')
        L = spatial_lyapunov(run)
        assert L[-1] < 1e-3 * L[0]
        increases.append(max(np.max(np.diff(L)), 0.0))
    assert increases[0] < 1e-9 * L[0]
    assert increases[1] <= increases[0] / 4.0


def test_almost_global_convergence_from_1000_random_errors():
    rng = np.random.default_rng(1)
    n = 1000
    reference = Ellipse()
    start = reference.pose(0.0)
    distance = 10.0 * np.sqrt(rng.uniform(0.0, 1.0, n))
    bearing = rng.uniform(-math.pi, math.pi, n)
    initial = Pose(start.x + distance * np.cos(bearing), start.y + distance * np.sin(bearing),
                   start.theta + rng.uniform(-math.pi, math.pi, n))
    run = simulate(make_controller('spatial'), reference, initial, 150.0, 0.01, 'discrete',
                   record_every=100)
    L = spatial_lyapunov(run)
    assert np.all(L[-1] < 1e-6), f'not converged: {np.count_nonzero(L[-1] >= 1e-6)} runs'


def test_unstable_equilibrium_at_rotation_by_pi():
    for reference in (circle(4.0, angular_frequency=1.0), Ellipse()):
        start = reference.pose(0.0)
        # E_u = (R(pi), 0): X = E_u X_d, i.e. p = -p_d, theta = theta_d + pi; L(E_u) = 4.
        e_u = Pose(-float(start.x), -float(start.y), float(start.theta) + math.pi)
        u = make_controller('spatial').command(e_u, Pose(*(float(f) for f in start)),
                                               se2.UnicycleInput(0.0, 0.0))
        assert u == pytest.approx((0.0, 0.0), abs=1e-14)
    # Where the held feed-forward is exact (circle) nothing but rounding moves E.
    reference = circle(4.0, angular_frequency=1.0)
    start = reference.pose(0.0)
    e_u = Pose(-float(start.x), -float(start.y), float(start.theta) + math.pi)
    stay = simulate(make_controller('spatial'), reference, e_u, 5.0, 0.01, 'discrete')
    assert np.max(np.abs(spatial_lyapunov(stay) - 4.0)) < 1e-10
    # A small perturbation leaves it and converges to the identity (paper's ellipse).
    reference = Ellipse()
    start = reference.pose(0.0)
    nudged = Pose(-float(start.x), -float(start.y), float(start.theta) + math.pi + 1e-3)
    leave = simulate(make_controller('spatial'), reference, nudged, 150.0, 0.01, 'discrete')
    assert spatial_lyapunov(leave)[-1] < 1e-6


def test_local_exponential_convergence_at_the_floquet_rate():
    # Near E = I, log L falls linearly at 2 lambda, lambda the decay rate of
    # the linearisation over one lap (its Floquet exponent).
    reference = Ellipse()
    rate = 2.0 * linearisation.floquet_decay_rate(reference)
    start = reference.pose(0.0)
    initial = Pose(float(start.x) + 0.3, float(start.y) - 0.2, float(start.theta) + 0.1)
    dt = 0.01
    run = simulate(make_controller('spatial'), reference, initial, 80.0, dt, 'discrete')
    L = spatial_lyapunov(run)
    lap = int(round(reference.period / dt))
    ends = np.arange(0, len(L), lap)
    ends = ends[(L[ends] < 1e-2) & (L[ends] > 1e-6)]  # near I, above the O(dt^2) floor
    assert len(ends) >= 5
    slope, intercept = np.polyfit(run.t[ends], np.log(L[ends]), 1)
    # Sampling moves the rate by O(dt) (about 1 % at 100 Hz, compared with 200 Hz);
    # lap-to-lap, a complex Floquet pair makes log L wobble about the line.
    assert abs(-slope - rate) < 0.05 * rate
    assert np.max(np.abs(np.log(L[ends]) - (slope * run.t[ends] + intercept))) < 0.5


def test_linearisation_matches_finite_differences():
    reference_pose = Pose(2.0, -3.0, 0.7)
    X_d = se2.from_xy_theta(*reference_pose)
    controller = make_controller('spatial')

    def eps_dot(eps):
        state = se2.pose_from_matrix(se2.exp(eps) @ X_d)
        u = controller.command(state, reference_pose, se2.UnicycleInput(0.0, 0.0))
        E = se2.exp(eps)
        E_dot = E @ se2.adjoint(X_d, se2.wedge([u.omega, u.v, 0.0]))
        return se2.vee(np.linalg.solve(E, E_dot))  # left-trivialised, = d(eps)/dt to 1st order

    h = 1e-6
    jacobian = np.column_stack([(eps_dot(h * e) - eps_dot(-h * e)) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(jacobian, -linearisation.linearisation(reference_pose), atol=1e-6)


@pytest.mark.parametrize('name', sorted(set(CONTROLLERS) - {'spatial'}))
def test_body_fixed_controllers_do_not_depend_on_the_origin(name):
    histories = []
    for case in PAPER_CASES:
        run = simulate(make_controller(name), case.reference, case.initial_pose,
                       PAPER_DURATION, 0.01)
        E = group_error.body_error(se2.from_xy_theta(*run.state),
                                   se2.from_xy_theta(*run.reference))
        histories.append(E)
    assert np.max(np.abs(histories[0] - histories[1])) < 1e-9


def test_spatial_controller_depends_on_the_origin_and_error_origin_removes_it():
    runs = {}
    for case in PAPER_CASES:
        run = simulate(make_controller('spatial'), case.reference, case.initial_pose,
                       PAPER_DURATION, 0.01)
        runs[case.origin] = group_error.body_error(se2.from_xy_theta(*run.state),
                                                   se2.from_xy_theta(*run.reference))
    assert np.max(np.abs(runs[(0.0, 0.0)] - runs[(3.0, 3.0)])) > 0.5
    offset_case = PAPER_CASES[1]
    moved = simulate(make_controller('spatial', error_origin=offset_case.origin),
                     offset_case.reference, offset_case.initial_pose, PAPER_DURATION, 0.01)
    E = group_error.body_error(se2.from_xy_theta(*moved.state),
                               se2.from_xy_theta(*moved.reference))
    assert np.max(np.abs(E - runs[(0.0, 0.0)])) < 1e-9


class PaperHeading:
    """The paper's printed heading theta_d = h t on the ellipse (not tangent if a != b)."""

    def __init__(self, reference):
        self.reference = reference

    def pose(self, t):
        pose = self.reference.pose(t)
        return Pose(pose.x, pose.y, self.reference.angular_frequency * np.asarray(t))


def test_excitation_gramian_of_the_centred_ellipse():
    reference = Ellipse()
    (a, b), h = reference.semi_axes, reference.angular_frequency
    closed_form = np.diag([8 * math.pi / h, (b * b + 1) * math.pi / h, (a * a + 1) * math.pi / h])
    # Simpson on a smooth periodic integrand: error far below 1e-9 relative.
    gramian = linearisation.excitation_gramian(reference, 0.0, reference.period)
    # Exact where the heading does not enter: the Omega row and column, and the trace.
    assert gramian[0, 0] == pytest.approx(closed_form[0, 0], rel=1e-9)
    np.testing.assert_allclose(gramian[0, 1:], 0.0, atol=1e-9)
    np.testing.assert_allclose(gramian[1, 2], 0.0, atol=1e-9)
    assert np.trace(gramian) == pytest.approx(np.trace(closed_form), rel=1e-9)
    # The v_x, v_y diagonal splits the heading's 2 pi/h unevenly: the closed
    # form assumes theta_d = h t, which holds only for a circle.
    assert gramian[1, 1] < closed_form[1, 1] - 0.5 and gramian[2, 2] > closed_form[2, 2] + 0.5
    paper_heading = linearisation.excitation_gramian(PaperHeading(reference), 0.0,
                                                     reference.period)
    np.testing.assert_allclose(paper_heading, closed_form, rtol=1e-9, atol=1e-9)
    # Persistently exciting over any one-lap window, for both origins.
    for origin in ((0.0, 0.0), (3.0, 3.0)):
        shifted = Ellipse(origin=origin)
        for start in np.linspace(0.0, shifted.period, 7):
            assert linearisation.smallest_eigenvalue(
                linearisation.excitation_gramian(shifted, start, shifted.period)) > 1.0
