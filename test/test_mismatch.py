# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The base's turning and speed scale, estimated from odometry and commanded through."""

import pytest

from unicycle_tracking.core.control.mismatch import MAX_SCALE, MIN_SCALE, ScaleEstimator
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.sim.unicycle_model import Impairments, UnicycleModel


def drive(estimator, model, command, seconds, dt=0.02, start=0.0):
    """Send ``command`` through the estimator to the model; it observes the model's poses."""
    for k in range(int(round(seconds / dt))):
        t = start + k * dt
        estimator.observe(t, model.measured_pose())
        sent = estimator.compensate(command)
        estimator.note_sent(t, sent)
        model.set_command(sent, t)
        model.step(t, dt)


def test_a_skidding_slow_base_is_measured_and_then_does_what_was_asked():
    base = Impairments(track_scale=1.0 / 0.7, speed_scale=0.9)
    estimator = ScaleEstimator(window=1.0, time_constant=1.0)
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=1.0, impairments=base)
    drive(estimator, model, UnicycleInput(0.5, 0.4), 15.0)
    # noise-free: the window ratios are exact, and the estimate approaches them as
    # exp(-t / time_constant); after 15 time constants less than 1e-6 is left
    assert estimator.scale == pytest.approx((0.7, 0.9), abs=1e-6)
    assert model.applied == pytest.approx((0.5, 0.4), abs=1e-6)  # realised = asked


def test_with_the_base_delay_known_latency_does_not_bias_it():
    base = Impairments(latency=0.1, track_scale=1.0 / 0.7)
    estimator = ScaleEstimator(window=1.0, time_constant=1.0, delay=0.1)
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=1.0, impairments=base)
    # the windows straddling the start see commands still in the pipe: a slower approach
    drive(estimator, model, UnicycleInput(0.5, 0.4), 30.0)
    assert estimator.scale == pytest.approx((0.7, 1.0), abs=1e-6)


def test_an_exact_base_leaves_it_neutral_and_standing_still_teaches_nothing():
    estimator = ScaleEstimator()
    model = UnicycleModel(Pose(1.0, 2.0, 0.3), cmd_timeout=1.0)
    drive(estimator, model, UnicycleInput(0.0, 0.0), 5.0)
    assert estimator.scale == (1.0, 1.0)
    drive(estimator, model, UnicycleInput(0.4, 0.3), 10.0, start=5.0)
    assert estimator.scale == pytest.approx((1.0, 1.0), abs=1e-12)


def test_a_base_moved_by_hand_is_a_fault_not_a_scale():
    """Ratios beyond [MIN_SCALE, MAX_SCALE] are not learned: the estimate stays within them."""
    estimator = ScaleEstimator(time_constant=0.1)
    # the robot was moved by hand a long way while commanded slowly
    for k in range(100):
        t = k * 0.02
        estimator.observe(t, Pose(10.0 * t, 0.0, 5.0 * t))
        estimator.note_sent(t, UnicycleInput(0.1, 0.1))
    assert estimator.scale == (1.0, 1.0)
    assert 'does not follow its commands' in estimator.fault
    assert MIN_SCALE <= 1.0 <= MAX_SCALE


def test_compensation_on_the_typical_base_meets_issue_10s_goal():
    """RMS < 3 cm, max < 6 cm, heading < 0.05 rad for the spatial and Kanayama laws."""
    from unicycle_tracking.study import robustness
    for controller in ('spatial', 'kanayama'):
        plain = robustness.run(controller, robustness.TYPICAL_BASE)
        outcome = robustness.run(controller, robustness.TYPICAL_BASE, compensate=True)
        assert plain.rms_position > 0.05  # what the 30 % turning loss does without it
        assert outcome.rms_position < 0.03 and outcome.max_position < 0.06, controller
        assert outcome.max_heading < 0.05, controller
        assert outcome.peak_linear_speed <= 0.6 and outcome.peak_angular_speed <= 1.5


def test_on_the_typical_base_the_estimate_finds_the_base_and_stays_there():
    """Its turning scale 0.7 and speed scale 1, through 5 mm odometry noise, latency and lag."""
    import numpy as np
    from unicycle_tracking.study import robustness
    period = robustness.real_robot_ellipse().period
    table = scales_on_the_real_robot_ellipse(robustness.TYPICAL_BASE, 0.05, 3.0 * period)
    last, after = table[:, 0] >= table[-1, 0] - period, table[:, 0] >= period
    for column, true in ((1, 0.7), (2, 1.0)):
        converged = table[last, column].mean()
        assert converged == pytest.approx(true, rel=0.01)  # noise 5 mm over 1 s windows
        assert np.abs(table[after, column] / converged - 1.0).max() < 0.05


def test_a_start_from_rest_on_a_base_with_its_own_acceleration_limit_is_not_a_scale():
    """
    The base ramps at 0.5 m/s^2 while the command jumps: the ramp is a transient, not k_v.

    Windows over the ramp realise 0.4 of the command (what counting them
    taught); their halves disagree (0.2 against 0.6), so they do not count.
    Windows across the ramp's end may (their halves within MAX_UNSTEADY), so
    the estimate may dip, but it stays nearer the truth, 1, than the
    transient's 0.4.
    """
    from unicycle_tracking.core.control.limits import CommandLimits
    from unicycle_tracking.study.robustness import Base
    base = Base(Impairments(latency=0.04, lag=0.1),
                limits=CommandLimits(max_linear_acceleration=0.5, max_angular_acceleration=2.0))
    speed_scales = scales_on_the_real_robot_ellipse(base, 0.14, 30.0)[:, 2]
    assert speed_scales.min() > 0.7
    assert speed_scales[-1] == pytest.approx(1.0, abs=0.01)


def test_a_base_spinning_faster_than_pi_per_window_is_measured_not_a_fault():
    """5 rad/s commanded, 3.5 realised: 3.5 rad per 1 s window, more than pi."""
    base = Impairments(track_scale=1.0 / 0.7)
    estimator = ScaleEstimator(window=1.0, time_constant=1.0)
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=1.0, impairments=base)
    drive(estimator, model, UnicycleInput(5.0, 0.0), 15.0, dt=0.01)
    assert estimator.fault is None
    # noise-free: as the skidding base above, 14 time constants after the first window
    assert estimator.scale.omega == pytest.approx(0.7 / 1.0, abs=1e-5)


def test_odometry_at_3_hz_still_teaches_the_scale():
    """0.33 s between odometry messages is the odometry's rate, not a gap in it."""
    base = Impairments(track_scale=1.0 / 0.7, speed_scale=0.9)
    estimator = ScaleEstimator(window=1.0, time_constant=1.0)
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=1.0, impairments=base)
    drive(estimator, model, UnicycleInput(0.5, 0.4), 15.0, dt=1.0 / 3.0)
    assert estimator.scale == pytest.approx((0.7, 0.9), abs=1e-5)


def scales_on_the_real_robot_ellipse(base, delay, seconds, dt=0.02):
    """
    Track the real-robot ellipse from off it, compensating ``base`` with ``delay``.

    Return the estimate at each step, rows (t, k_Omega, k_v).
    """
    import numpy as np
    from unicycle_tracking.core.control.base_compensation import BaseCompensation
    from unicycle_tracking.core.control.controllers import make_controller
    from unicycle_tracking.core.control.error_origin import FollowingOrigin
    from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
    from unicycle_tracking.core.loop.tracking import TrackingLoop
    from unicycle_tracking.study import robustness
    reference = robustness.real_robot_ellipse()
    start = reference.pose(0.0)
    model = UnicycleModel(Pose(float(start.x) + 0.3, float(start.y) - 0.2,
                               float(start.theta) + 0.3), cmd_timeout=0.5, limits=base.limits,
                          noise_std=base.pose_noise, seed=0, impairments=base.impairments)
    loop = TrackingLoop(make_controller('spatial'), feedforward='discrete',
                        limits=robustness.REAL_ROBOT_LIMITS, origin=FollowingOrigin(),
                        mismatch=BaseCompensation(delay=delay))
    scales = []
    for k in range(round(seconds / dt)):
        t = k * dt
        for when in (t, t + dt, t + 0.1):
            pose, u = reference.pose(when), reference.control_input(when)
            loop.add_reference(ReferenceSample(when, Pose(*map(float, pose)),
                                               UnicycleInput(*map(float, u))))
        command = loop.step(t, model.measured_pose()).command
        model.set_command(command, t)
        model.step(t, dt)
        scales.append((t, *loop.mismatch.scale))
    return np.array(scales)
