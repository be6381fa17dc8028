# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The spatial law far from the odometry origin, through the tracking loop.

The closed loop here is what the controller node runs: the tracking loop with
exact reference samples at every odometry stamp, the unicycle integrated
exactly under zero-order hold. The reference is ``config/real_robot.yaml``'s
ellipse (1 x 1.5 m, h = 0.3 rad/s, 50 Hz), the robot starts off it by
(0.3, -0.2, 0.3).
"""

import math

import numpy as np
import pytest

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.error_origin import FollowingOrigin
from unicycle_tracking.core.control.limits import CommandLimits
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop
from unicycle_tracking.core.trajectory.references import circle, Ellipse

DT = 0.02
REAL_ROBOT_LIMITS = CommandLimits(max_angular_speed=1.5, max_linear_speed=0.6)


def sample(reference, t):
    p, u = reference.pose(t), reference.control_input(t)
    return ReferenceSample(t, Pose(float(p.x), float(p.y), float(p.theta)),
                           UnicycleInput(float(u.omega), float(u.v)))


def closed_loop(reference, loop, duration=30.0, offset=(0.3, -0.2, 0.3), allowed=(Status.OK,)):
    """
    Return [(t, position error, |Omega|, error origin, status)] of a run of the tracking loop.

    ``allowed``: the statuses a step may have (a law asking for more than any
    robot can do is a zero command: Status.IMPLAUSIBLE_COMMAND).
    """
    start = sample(reference, 0.0).pose
    pose = Pose(start.x + offset[0], start.y + offset[1], start.theta + offset[2])
    rows = []
    for k in range(int(round(duration / DT)) + 1):
        t = k * DT
        loop.add_reference(sample(reference, t))
        output = loop.step(t, pose)
        assert output.status in allowed
        wanted = sample(reference, t).pose
        rows.append((t, math.hypot(pose.x - wanted.x, pose.y - wanted.y),
                     abs(output.command.omega),
                     getattr(loop.controller, 'error_origin', None), output.status))
        pose = se2.plus(pose, (DT * output.command.omega, DT * output.command.v, 0.0))
    return rows


def real_robot_ellipse(centre):
    return Ellipse(semi_axes=(1.0, 1.5), angular_frequency=0.3, origin=centre)


def late_error(rows, after=25.0):
    return max(e for t, e, *_ in rows if t >= after)


@pytest.mark.parametrize('limits', [CommandLimits(), REAL_ROBOT_LIMITS], ids=['free', 'limited'])
@pytest.mark.parametrize('centre', [(100.0, 100.0), (1e4, -1e4)], ids=['100m', '10km'])
def test_following_origin_tracks_far_away_as_at_the_origin(centre, limits):
    near = closed_loop(real_robot_ellipse((0.0, 0.0)),
                       TrackingLoop(make_controller('spatial'), limits=limits,
                                    origin=FollowingOrigin()))
    far = closed_loop(real_robot_ellipse(centre),
                      TrackingLoop(make_controller('spatial'), limits=limits,
                                   origin=FollowingOrigin()))
    assert late_error(far) < 0.01  # 7.5 mm: the (0, 0)-centred run's
    assert max(w for _, _, w, *_ in far) < 1.0  # rad/s, no saturation needed
    # The rule is translation invariant: the same run, up to float64 rounding of
    # coordinates 1e4 m large (1e-12 m an operation, over 1500 steps).
    for a, b in zip(near, far):
        assert b[1] == pytest.approx(a[1], abs=1e-6) and b[2] == pytest.approx(a[2], abs=1e-6)
    assert far[0][3] == pytest.approx(tuple(sample(real_robot_ellipse(centre), 0.0).pose[:2]))


@pytest.mark.parametrize('limits', [CommandLimits(), REAL_ROBOT_LIMITS], ids=['free', 'limited'])
def test_the_fixed_origin_fails_far_away_which_is_why_follow_is_the_default(limits):
    far = closed_loop(real_robot_ellipse((100.0, 100.0)),
                      TrackingLoop(make_controller('spatial'), limits=limits),
                      allowed=(Status.OK, Status.IMPLAUSIBLE_COMMAND))
    assert late_error(far) > 1.0  # metres off after 25 s (4 to 6 m here)
    near = closed_loop(real_robot_ellipse((0.0, 0.0)),
                       TrackingLoop(make_controller('spatial'), limits=limits))
    assert late_error(near) < 0.01


def test_on_a_long_reference_the_moving_origin_bounds_the_command_but_not_the_error():
    """
    A 30 m circle at 1.5 m/s: beyond what the spatial law (unit gains) tracks.

    With the origin fixed at the start the reference goes 60 m from it and the
    law commands over 1000 rad/s; moved every 10 m, the command stays a few
    rad/s -- but the robot does not converge either way (measured: 20 m off
    after 100 s; Kanayama tracks it to 1e-6 m). docs/controllers.md
    says so: the spatial law is for references a few metres across.
    """
    reference = circle(30.0, angular_frequency=0.05)
    moving = closed_loop(reference, TrackingLoop(make_controller('spatial'),
                                                 origin=FollowingOrigin(radius=10.0)),
                         duration=60.0)
    origins = [o for *_, o, _ in moving]
    moves = [k for k in range(1, len(moving)) if origins[k] != origins[k - 1]]
    assert len(moves) >= 3
    for k in moves:  # each move goes to the reference, more than 10 m from the last origin
        assert math.dist(origins[k], origins[k - 1]) > 10.0
    assert max(w for _, _, w, *_ in moving) < 5.0
    fixed = closed_loop(reference, TrackingLoop(make_controller('spatial'),
                                                origin=FollowingOrigin(radius=1e4)),
                        duration=60.0, allowed=(Status.OK, Status.IMPLAUSIBLE_COMMAND))
    # the law asks for more than 100 rad/s: refused, a zero instead, never sent
    assert any(status is Status.IMPLAUSIBLE_COMMAND for *_, status in fixed)
    assert max(w for _, _, w, *_ in fixed) <= 100.0
    assert late_error(moving, after=50.0) > 1.0  # not tracked: the limit stated above
    body_fixed = closed_loop(reference, TrackingLoop(make_controller('kanayama')), duration=60.0)
    assert late_error(body_fixed, after=50.0) < 1e-3


def test_reset_forgets_the_followed_origin():
    loop = TrackingLoop(make_controller('spatial'), origin=FollowingOrigin())
    loop.add_reference(ReferenceSample(1.0, Pose(50.0, 60.0, 0.0), UnicycleInput(0.0, 1.0)))
    loop.step(1.0, Pose(50.0, 60.0, 0.0))
    assert loop.controller.error_origin == (50.0, 60.0)
    loop.reset()
    loop.add_reference(ReferenceSample(0.5, Pose(-3.0, 2.0, 0.0), UnicycleInput(0.0, 1.0)))
    loop.step(0.5, Pose(-3.0, 2.0, 0.0))
    assert loop.controller.error_origin == (-3.0, 2.0)


def test_body_fixed_laws_are_untouched_by_the_rule():
    loop = TrackingLoop(make_controller('kanayama'), origin=FollowingOrigin())
    loop.add_reference(ReferenceSample(1.0, Pose(50.0, 60.0, 0.0), UnicycleInput(0.0, 1.0)))
    state = Pose(50.5, 59.0, 0.2)
    output = loop.step(1.0, state)
    assert output.command == make_controller('kanayama').command(
        state, Pose(50.0, 60.0, 0.0), UnicycleInput(0.0, 1.0))


def test_the_rate_map_centre_is_slowest_the_path_fastest_far_away_slow_again():
    """
    The linearised decay rate of the spatial law by error origin.

    On the paper's ellipse (centred at 0): 0.157 /s at the centre (the paper's
    (0, 0) run), 0.69 /s on the path at the ends of the short axis, 0.48 at
    the ends of the long one, and 0.0014 /s 30 m away. The paper's (3, 3) run is
    the origin at (-3, -3) from the centre: 0.325 /s, which is why it converged
    faster than the (0, 0) run in our simulations.
    """
    from unicycle_tracking.core.control.linearisation import floquet_decay_rates
    from unicycle_tracking.study.paper import PAPER_CASES
    reference = PAPER_CASES[0].reference
    rates = floquet_decay_rates(reference, [[0.0, 0.0], [3.0, 0.0], [-3.0, 0.0], [0.0, 5.0],
                                            [-3.0, -3.0], [30.0, 0.0]])
    centre, short_end, other_short_end, long_end, paper_3_3, far = rates
    assert centre == pytest.approx(0.1565, abs=5e-4)
    assert short_end == pytest.approx(other_short_end, rel=1e-9)  # the ellipse's symmetry
    assert short_end > 4 * centre and long_end > 3 * centre
    assert paper_3_3 == pytest.approx(0.3252, abs=5e-4)
    assert far < 0.01
    assert floquet_decay_rates(reference, np.empty((0, 2))).shape == (0,)  # no origin, no rate


def test_the_best_origin_is_found_and_tracks_at_least_as_fast_as_the_centre():
    """
    ``linearisation.best_error_origin`` on the paper's ellipse.

    Its rate is within 5 % of the best of a fine 31 x 31 grid over the same box
    (it beats it: the fast origins lie on a thin ridge along the path), and in
    closed loop from the paper's initial error it settles in 7.8 s against the
    centre's 27.7 s.
    """
    import numpy as np

    from unicycle_tracking.core.control.linearisation import best_error_origin, floquet_decay_rates

    from unicycle_tracking.core.sim.simulation import simulate
    from unicycle_tracking.study.metrics import tracking_metrics
    from unicycle_tracking.study.paper import PAPER_CASES, PAPER_DURATION
    case = PAPER_CASES[0]
    origin, rate = best_error_origin(case.reference)
    xs, ys = np.linspace(-3.6, 3.6, 31), np.linspace(-6.0, 6.0, 31)
    grid = np.stack([a.ravel() for a in np.meshgrid(xs, ys)], -1)
    fine = floquet_decay_rates(case.reference, grid, steps=1000).max()
    assert floquet_decay_rates(case.reference, [origin], steps=1000)[0] >= 0.95 * fine
    settling = {}
    for label, where in (('centre', case.origin), ('best', origin)):
        run = simulate(make_controller('spatial', error_origin=where), case.reference,
                       case.initial_pose, PAPER_DURATION, 0.01)
        settling[label] = tracking_metrics(run.t, run.state, run.reference,
                                           run.command).settling_time
    assert settling['best'] <= settling['centre']
    assert settling['best'] < 10.0 < 25.0 < settling['centre']


def test_auto_converges_at_least_as_fast_as_the_centre_from_the_papers_start():
    """
    The paper's ellipse and initial error, the spatial law at three origins.

    Measured (30 s at 100 Hz): the centre settles in 27.7 s (IAE 38.2), the paper's (3, 3)
    geometry in 8.0 s (12.4), the auto origin in 7.8 s (13.2): the linear rate (0.16,
    0.33, 0.80 /s) orders them near E = I, not from the large initial error.
    """
    import numpy as np
    from unicycle_tracking.core.control.error_origin import auto_error_origin
    from unicycle_tracking.core.sim.simulation import simulate
    from unicycle_tracking.study.metrics import tracking_metrics
    from unicycle_tracking.study.paper import PAPER_CASES
    case = PAPER_CASES[0]
    t = np.linspace(0.0, case.reference.period, 401)
    chosen, _ = auto_error_origin(t, case.reference.pose(t))
    metrics = {}
    for label, origin in (('centre', (0.0, 0.0)), ('auto', chosen)):
        run = simulate(make_controller('spatial', error_origin=origin), case.reference,
                       case.initial_pose, 30.0, 0.01)
        metrics[label] = tracking_metrics(run.t, run.state, run.reference, run.command)
    assert metrics['auto'].settling_time <= metrics['centre'].settling_time
    assert metrics['auto'].iae_position <= metrics['centre'].iae_position
    assert metrics['auto'].final_position_error <= metrics['centre'].final_position_error
