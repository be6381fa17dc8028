# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The ROS-free pieces the nodes wrap: reference sampling, tracking loop, model.

Tolerances are rounding of the values involved unless stated.
"""

import math

import numpy as np
import pytest

from unicycle_tracking.core.config import validation

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.limits import (
    CommandLimits, from_optional, from_parameter, limit_command, saturate, ZERO)
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.reference_buffer import ReferenceBuffer, ReferenceSample
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop
from unicycle_tracking.core.sim.unicycle_model import UnicycleModel
from unicycle_tracking.core.trajectory.references import anchored_at, circle, Ellipse


def sample(reference, t):
    pose = reference.pose(t)
    u = reference.control_input(t)
    return ReferenceSample(t, Pose(*(float(c) for c in pose)),
                           UnicycleInput(float(u.omega), float(u.v)))


def test_buffer_exact_sample_interpolation_and_propagation():
    reference = circle(2.0, angular_frequency=0.5)
    buffer = ReferenceBuffer()
    for t in (0.0, 0.1, 0.2):
        assert buffer.add(sample(reference, t))
    assert buffer.at(0.1) == sample(reference, 0.1)
    # A circle is a one-parameter subgroup orbit: geodesic interpolation and
    # propagation with the held twist are exact for it.
    for t in (0.05, 0.17, 0.35, -0.1):
        got, want = buffer.at(t), sample(reference, t)
        assert got.pose == pytest.approx(want.pose, abs=1e-12)
        assert got.control_input == pytest.approx(want.control_input, abs=1e-12)
    assert buffer.add(sample(reference, 0.15))  # late, within the span: put in its place
    assert [s.t for s in buffer._samples] == [0.0, 0.1, 0.15, 0.2]
    assert buffer.add(sample(reference, 0.1)) and len(buffer) == 4  # a re-sent one replaces
    assert not buffer.add(sample(reference, -0.5))  # older than all: time went backwards
    buffer.clear()
    assert buffer.at(0.0) is None


def test_buffer_interpolation_on_the_ellipse_is_second_order():
    reference = Ellipse()
    errors = []
    for dt in (0.02, 0.01):
        buffer = ReferenceBuffer()
        buffer.add(sample(reference, 1.0))
        buffer.add(sample(reference, 1.0 + dt))
        got, want = buffer.at(1.0 + dt / 2), reference.pose(1.0 + dt / 2)
        errors.append(math.hypot(got.pose.x - want.x, got.pose.y - want.y))
    assert 3.0 < errors[0] / errors[1] < 5.0


def test_tracking_loop_equals_the_law_and_reports_diagnostics():
    reference = Ellipse()
    controller = make_controller('kanayama')
    loop = TrackingLoop(controller)
    ref = sample(reference, 2.0)
    loop.add_reference(ref)
    state = Pose(ref.pose.x + 0.5, ref.pose.y - 0.2, ref.pose.theta + 0.3)
    out = loop.step(2.0, state)
    assert out.status is Status.OK
    assert out.command == controller.command(state, ref.pose, ref.control_input)
    assert out.position_error == pytest.approx(math.hypot(0.5, 0.2))
    assert out.heading_error == pytest.approx(0.3)
    assert out.lyapunov > 0.0


def test_tracking_loop_safe_outcomes():
    reference = Ellipse()
    loop = TrackingLoop(make_controller('spatial'), reference_timeout=0.5)
    state = Pose(1.0, 2.0, 0.0)
    assert loop.step(1.0, state).status is Status.NO_REFERENCE
    loop.add_reference(sample(reference, 1.0))
    assert loop.step(1.4, state).status is Status.OK
    huge = Pose(1e308, 1e308, 0.0)
    bad = loop.step(1.45, huge)
    assert bad.status is Status.NON_FINITE and bad.command == ZERO
    stale = loop.step(1.6, state)
    assert stale.status is Status.STALE_REFERENCE and stale.command == ZERO
    assert loop.odometry_goes_back(1.0)


def test_tracking_loop_saturates_and_rejects_unknown_feedforward():
    reference = Ellipse()
    limits = CommandLimits(max_angular_speed=0.1, max_linear_speed=0.2)
    loop = TrackingLoop(make_controller('spatial'), limits=limits)
    loop.add_reference(sample(reference, 0.0))
    out = loop.step(0.0, Pose(10.0, 10.0, 2.0))
    assert abs(out.command.omega) <= 0.1 and abs(out.command.v) <= 0.2
    with pytest.raises(ValueError, match='feedforward'):
        TrackingLoop(make_controller('spatial'), feedforward='magic')


def test_discrete_feedforward_in_the_loop_uses_the_next_sample():
    reference = Ellipse()
    loop = TrackingLoop(make_controller('spatial'), feedforward='discrete')
    for t in (0.0, 0.01, 0.02):
        loop.add_reference(sample(reference, t))
    on_reference = Pose(*sample(reference, 0.0).pose)
    loop.step(0.0, on_reference)  # first step: no odometry period yet
    assert loop.reference_needed_until(0.01) == pytest.approx(0.02)
    exact = Pose(*sample(reference, 0.01).pose)
    out = loop.step(0.01, exact)
    moved = se2.plus(exact, (0.01 * out.command.omega, 0.01 * out.command.v, 0.0))
    target = reference.pose(0.02)
    # With no error the held twist carries X_d(t) to X_d(t + dt) up to its
    # dropped lateral part, O(dt^3) (core.feedforward).
    assert math.hypot(moved.x - target.x, moved.y - target.y) < 1e-5


@pytest.mark.parametrize('waiting', [False, True])
def test_a_waiting_reference_is_fed_forward_as_sent_in_the_discrete_mode(waiting):
    """A pose that stands for the robot, its input the plan's: the input, not the motion."""
    loop = TrackingLoop(make_controller('ramsete'), feedforward='discrete')
    standing = Pose(1.0, 0.0, 0.0)
    for t in (0.0, 0.02, 0.04, 0.06):
        loop.add_reference(ReferenceSample(t, standing, UnicycleInput(0.0, 0.4), waiting))
    loop.step(0.0, standing)
    out = loop.step(0.02, standing)  # on the pose: the law returns its feed-forward
    assert out.command.v == (pytest.approx(0.4, abs=1e-12) if waiting else 0.0)


def test_limits():
    limits = CommandLimits(1.0, 2.0, 10.0, 100.0)
    assert saturate(UnicycleInput(5.0, -9.0), limits) == (1.0, -2.0)
    assert limit_command(UnicycleInput(1.0, 2.0), ZERO, 0.01, limits) == pytest.approx(
        (0.1, 1.0))
    assert from_parameter(0.0) == math.inf and from_parameter(3.0) == 3.0
    with pytest.raises(ValueError):
        from_parameter(-1.0)


def test_optional_limits_are_nan_for_off_and_refuse_zero():
    assert from_optional(math.nan) == math.inf and from_optional(0.5) == 0.5
    for bad in (0.0, -1.0, math.inf):
        with pytest.raises(ValueError, match='NaN'):
            from_optional(bad)


def test_deceleration_has_its_own_bound():
    limits = CommandLimits(max_linear_acceleration=0.5, max_linear_deceleration=2.0)
    moving = UnicycleInput(0.0, 1.0)
    # speeding up: 0.5 m/s^2 x 0.1 s; slowing down: 2 m/s^2 x 0.1 s
    assert limit_command(UnicycleInput(0.0, 3.0), moving, 0.1, limits).v == pytest.approx(1.05)
    assert limit_command(ZERO, moving, 0.1, limits).v == pytest.approx(0.8)
    # reversing from +1 m/s is first a deceleration
    assert limit_command(UnicycleInput(0.0, -1.0), moving, 0.1, limits).v == pytest.approx(0.8)
    # unset deceleration is the acceleration bound (the simulated base's symmetric limit)
    symmetric = CommandLimits(max_linear_acceleration=0.5)
    assert limit_command(ZERO, moving, 0.1, symmetric).v == pytest.approx(0.95)


@pytest.mark.parametrize('keep_curvature', [False, True])
def test_a_change_through_zero_decelerates_then_accelerates(keep_curvature):
    """From -0.025 m/s at 1 m/s^2 down and 0.5 up: zero after 0.025 s, then 0.5 x 0.075 s."""
    limits = CommandLimits(max_linear_acceleration=0.5, max_linear_deceleration=1.0,
                           keep_curvature=keep_curvature)
    step = limit_command(UnicycleInput(0.0, 0.075), UnicycleInput(0.0, -0.025), 0.1, limits)
    assert step.v == pytest.approx(0.5 * 0.075, abs=1e-15)
    # without a deceleration bound the zero is reached at once, then 0.5 x 0.1 s
    no_brake = CommandLimits(max_linear_acceleration=0.5, max_linear_deceleration=math.inf)
    step = limit_command(UnicycleInput(0.0, 1.0), UnicycleInput(0.0, -0.3), 0.1, no_brake)
    assert step.v == pytest.approx(0.05, abs=1e-15)
    # not reaching zero: the deceleration bound alone
    step = limit_command(UnicycleInput(0.0, 1.0), UnicycleInput(0.0, -0.3), 0.1, limits)
    assert step.v == pytest.approx(-0.2, abs=1e-15)


def test_without_a_deceleration_bound_a_reversal_stops_at_once_then_accelerates():
    """Decelerating is free, accelerating 0.2 m/s^2: over dt = 0 only the zero is reachable."""
    limits = CommandLimits(max_linear_acceleration=0.2, max_linear_deceleration=math.inf)
    moving, back = UnicycleInput(0.0, 0.3), UnicycleInput(0.0, -0.6)
    assert limit_command(back, moving, 0.0, limits).v == 0.0
    assert limit_command(back, moving, 0.02, limits).v == pytest.approx(-0.2 * 0.02, abs=1e-15)


@pytest.mark.parametrize('keep_curvature', [False, True])
def test_limits_changed_live_hold_at_once_for_the_speeds_and_the_reversing_ban(keep_curvature):
    """Backing up at 0.3 m/s when reversing is banned and the speed capped: within them now."""
    limits = CommandLimits(max_linear_speed=0.1, max_angular_speed=0.5,
                           max_linear_acceleration=0.5, max_angular_acceleration=1.0,
                           keep_curvature=keep_curvature, allow_reversing=False)
    step = limit_command(UnicycleInput(0.2, 0.05), UnicycleInput(0.0, -0.3), 0.02, limits)
    assert step.v >= 0.0
    fast = limit_command(UnicycleInput(0.0, 0.1), UnicycleInput(2.0, 0.5), 0.02, limits)
    assert abs(fast.v) <= 0.1 and abs(fast.omega) <= 0.5


@pytest.mark.parametrize('name', ['max_linear_acceleration', 'max_linear_deceleration',
                                  'max_angular_acceleration', 'max_linear_speed'])
def test_limits_no_command_could_meet_are_refused(name):
    with pytest.raises(ValueError, match=name):
        CommandLimits(**{name: -1.0 if 'speed' in name else 0.0})


def test_keeping_the_curvature_never_rounds_a_speed_over_its_bound():
    """0.79419... x (0.05 / 0.79419...) rounds to 0.05 + 1 ulp: the bound is kept exactly."""
    wanted = UnicycleInput(0.010230582096372641, 0.7941910919286586)
    limits = CommandLimits(max_linear_speed=0.05, keep_curvature=True)
    command = saturate(wanted, limits)
    assert command.v <= 0.05
    assert command.omega / command.v == pytest.approx(wanted.omega / wanted.v, rel=1e-15)


def test_no_interval_yet_allows_no_change_while_a_rate_is_limited():
    limits = CommandLimits(max_angular_acceleration=1.0)
    previous = UnicycleInput(0.2, 0.3)
    assert limit_command(UnicycleInput(5.0, 1.0), previous, math.nan, limits) == (0.2, 1.0)
    # an unlimited rate is not turned into 0 x inf = NaN
    assert limit_command(UnicycleInput(5.0, 1.0), previous, 0.0, CommandLimits()) == (5.0, 1.0)


def test_keep_curvature_scales_both_components_by_one_factor():
    limits = CommandLimits(max_angular_speed=1.0, max_linear_speed=0.5, keep_curvature=True)
    wanted = UnicycleInput(0.8, 1.0)  # v binds: scale 0.5
    clipped = saturate(wanted, limits)
    assert clipped == pytest.approx((0.4, 0.5))
    assert clipped.omega / clipped.v == pytest.approx(wanted.omega / wanted.v, rel=1e-15)
    both = saturate(UnicycleInput(-4.0, 1.0), limits)  # Omega binds harder: scale 0.25
    assert both == pytest.approx((-1.0, 0.25))
    per_component = saturate(UnicycleInput(-4.0, 1.0), CommandLimits(1.0, 0.5))
    assert per_component == (-1.0, 0.5)  # curvature -2, not the asked -4
    # rate limits: one share of the step along its direction
    rates = CommandLimits(max_angular_acceleration=1.0, max_linear_acceleration=1.0,
                          keep_curvature=True)
    step = limit_command(UnicycleInput(2.0, 0.5), ZERO, 0.1, rates)
    assert step == pytest.approx((0.1, 0.025))  # Omega binds: 0.1 / 2.0 of the step
    assert step.omega / step.v == pytest.approx(4.0, rel=1e-15)


@pytest.mark.parametrize('keep_curvature', [False, True])
def test_loop_commands_respect_the_acceleration_limits_from_rest(keep_curvature):
    """Offline closed loop on the real-robot ellipse: every command within the limits."""
    reference = Ellipse((1.0, 1.5), 0.3)
    limits = CommandLimits(1.5, 0.6, 2.0, 0.5, 1.0, keep_curvature)
    dt = 0.02
    for name in ('spatial', 'kanayama', 'ramsete', 'panteley'):
        loop = TrackingLoop(make_controller(name), feedforward='discrete', limits=limits)
        state = se2.plus(reference.pose(0.0), (0.3, -0.2, 0.3))
        previous, error = ZERO, []
        for k in range(int(30.0 / dt)):
            t = k * dt
            for s_t in (t, t + dt):
                loop.add_reference(sample(reference, s_t))
            out = loop.step(t, state)
            assert out.status is Status.OK, (name, t, out.status)
            command = out.command
            # the rounding of previous + bound: a few ulps of the speeds
            assert abs(command.omega) <= 1.5 + 1e-12 and abs(command.v) <= 0.6 + 1e-12
            assert abs(command.omega - previous.omega) <= 2.0 * dt + 1e-12, (name, t)
            bound = 1.0 if previous.v * (command.v - previous.v) < 0.0 else 0.5
            assert abs(command.v - previous.v) <= bound * dt + 1e-12, (name, t)
            state = se2.plus(state, (dt * command.omega, dt * command.v, 0.0))
            previous = command
            error.append(math.hypot(state.x - reference.pose(t + dt).x,
                                    state.y - reference.pose(t + dt).y))
        # still converging within the limits: the last second's error below that of
        # 25 s (the unit-gain laws differ tenfold in speed, so no common number)
        second = int(1.0 / dt)
        assert max(error[-second:]) < max(error[-5 * second:-4 * second]), name


def test_repeated_odometry_does_not_ramp_the_command_twice():
    """Odometry with the last one's stamp again: no time passed, so the command stays."""
    reference = circle(1.0)
    limits = CommandLimits(max_linear_acceleration=0.5)
    loop = TrackingLoop(make_controller('spatial'), limits=limits)
    state = se2.plus(reference.pose(0.0), (0.0, -1.0, 0.0))  # far behind: the law wants more
    for k in range(11):
        loop.add_reference(sample(reference, 0.05 * k))
    first = loop.step(0.0, state).command
    ramped = loop.step(0.05, state).command
    again = loop.step(0.05, state).command
    assert ramped.v - first.v == pytest.approx(0.5 * 0.05, rel=1e-12)
    assert again == ramped
    assert loop.step(0.1, state).command.v - ramped.v == pytest.approx(0.5 * 0.05, rel=1e-12)


def test_model_holds_command_then_stops_after_timeout():
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=0.1)
    model.set_command(UnicycleInput(0.0, 1.0), 0.0)
    for k in range(10):
        model.step(k * 0.01, 0.01)
    assert model.pose.x == pytest.approx(0.1, abs=1e-12)
    for k in range(10, 30):
        model.step(k * 0.01, 0.01)
    assert model.pose.x == pytest.approx(0.11, abs=1e-12)  # the step at t = 0.10 still moves
    assert model.applied == ZERO


def test_model_noise_only_in_the_measurement():
    model = UnicycleModel(Pose(1.0, 2.0, 0.5), noise_std=(0.1, 0.1, 0.01), seed=3)
    measured = model.measured_pose()
    assert model.pose == Pose(1.0, 2.0, 0.5) and measured != model.pose


def test_anchored_reference_starts_at_the_pose_and_keeps_its_input():
    reference = Ellipse()
    start = Pose(-4.0, 7.0, 2.0)
    moved = anchored_at(reference, start)
    assert moved.pose(0.0) == pytest.approx(start)
    t = np.linspace(0.0, 5.0, 11)
    assert np.allclose(moved.control_input(t).v, reference.control_input(t).v)
    # rigid: distances between poses are preserved
    a, b = moved.pose(t), reference.pose(t)
    np.testing.assert_allclose(np.hypot(np.diff(a.x), np.diff(a.y)),
                               np.hypot(np.diff(b.x), np.diff(b.y)), atol=1e-12)


@pytest.mark.parametrize('check, value, ok', [
    (validation.bounded(0, 9, low_open=True), 1, 1.0),
    (validation.bounded(0, 9, low_open=True), 0.0, None),
    (validation.bounded(0, 9), math.inf, None),
    (validation.bounded_array(2, -9, 9), [1, 2], [1.0, 2.0]),
    (validation.bounded_array(2, -9, 9), [1.0], None),
    (validation.bounded_array(2, -9, 9), 'ab', None),
    (validation.boolean, 1, None), (validation.one_of(('a', 'b')), 'c', None),
    (validation.direction, -1, -1), (validation.direction, 2, None),
    (validation.bounded_array(3, 0, 9), [0, 1, 2], [0.0, 1.0, 2.0]),
])
def test_validation(check, value, ok):
    if ok is None:
        with pytest.raises(ValueError, match='allowed'):
            check(value)
    else:
        assert check(value) == ok


def test_reconfigure_takes_the_new_settings_and_keeps_what_the_loop_learnt():
    from unicycle_tracking.core.control.error_origin import FollowingOrigin
    loop = TrackingLoop(make_controller('spatial'), feedforward='discrete',
                        limits=CommandLimits(), origin=FollowingOrigin(radius=10.0))
    reference = circle(2.0, angular_frequency=0.5)
    for t in (0.0, 0.02, 0.04):
        loop.add_reference(sample(reference, t))
    state = Pose(2.1, 0.1, 1.6)
    first = loop.step(0.0, state)
    followed = loop.origin.origin
    loop.reconfigure(TrackingLoop(make_controller('kanayama'), feedforward='continuous',
                                  limits=CommandLimits(max_linear_speed=0.1),
                                  origin=FollowingOrigin(radius=3.0)))
    assert loop.controller.name == 'kanayama' and loop.feedforward == 'continuous'
    assert loop.origin.radius == 3.0 and loop.origin.origin == followed  # still followed
    assert len(loop.references) == 3 and loop._previous == first.command
    assert abs(loop.step(0.02, state).command.v) <= 0.1


def test_without_reversing_a_command_to_back_up_is_a_stop_that_may_turn():
    limits = CommandLimits(allow_reversing=False)
    assert saturate(UnicycleInput(0.4, -0.3), limits) == (0.4, 0.0)
    assert saturate(UnicycleInput(0.4, 0.3), limits) == (0.4, 0.3)
