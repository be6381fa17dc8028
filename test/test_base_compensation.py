# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""compensate_mismatch: the integral action on the rates, and the pose predicted over the delay."""

import math

import pytest

from unicycle_tracking.core.control.base_compensation import BaseCompensation
from unicycle_tracking.core.control.rate_integral import MAX_CORRECTION, RateIntegral
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.sim.unicycle_model import Impairments, UnicycleModel

DT = 0.02
K = 0.7  # the base turns at 0.7 of its command
MOVING = UnicycleInput(0.3, 0.4)  # a reference input: the reference moves


def drive_integral(integral, model, wanted, seconds, start=0.0):
    """Send wanted + z; the integral is told ``wanted`` was meant and sees the model's poses."""
    for k in range(round(seconds / DT)):
        t = start + k * DT
        integral.observe(t, model.measured_pose())
        z = integral.correction
        command = UnicycleInput(wanted.omega + z.omega, wanted.v + z.v)
        integral.note_intended(t, wanted)
        model.set_command(command, t)
        model.step(t, DT)


def test_the_integral_makes_a_base_that_turns_less_turn_as_asked():
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=1.0,
                          impairments=Impairments(track_scale=1.0 / K, speed_scale=0.9))
    integral = RateIntegral(gain=2.0)
    wanted = UnicycleInput(0.4, 0.5)
    drive_integral(integral, model, wanted, 20.0)
    # exact odometry: z_{n+1} = z_n + gain dt (u - k (u + z_n)), whose fixed point is
    # z = u (1 - k) / k, reached as (1 - gain k dt)^n: after 20 s less than 1e-9 is left
    assert integral.correction.omega == pytest.approx(0.4 * (1.0 - K) / K, abs=1e-9)
    assert integral.correction.v == pytest.approx(0.5 * (1.0 - 0.9) / 0.9, abs=1e-9)
    assert model.applied == pytest.approx((0.4, 0.5), abs=1e-9)  # realised = asked


def test_the_integral_does_not_grow_the_way_the_limits_clip_and_is_bounded():
    integral = RateIntegral(gain=2.0)
    integral.observe(0.0, Pose(0.0, 0.0, 0.0))
    integral.note_intended(0.0, UnicycleInput(1.0, 1.0), clipped=UnicycleInput(0.5, 0.0))
    integral.observe(0.02, Pose(0.0, 0.0, 0.0))  # the base did nothing of it
    # turning was cut down by the limits: more could not have been sent; driving was not
    assert integral.correction == pytest.approx((0.0, 2.0 * 0.02 * 1.0), abs=1e-15)
    integral.note_intended(0.02, UnicycleInput(0.0, 0.0), clipped=UnicycleInput(0.5, 0.5))
    integral.observe(0.04, Pose(0.0, 0.0, 0.1))  # it turned 0.1 rad that nobody asked for
    # still cut down: z may shrink (it unwinds), not grow
    assert integral.correction == pytest.approx((-2.0 * 0.1, 2.0 * 0.02), abs=1e-15)
    for k in range(1, 2000):  # a base that never moves, the commands unclipped
        integral.note_intended(k * DT, UnicycleInput(1.0, 1.0))
        integral.observe((k + 1) * DT, Pose(0.0, 0.0, 0.0))
    assert integral.correction == MAX_CORRECTION
    integral.interrupted()
    assert integral.correction == (0.0, 0.0)


def test_a_stuck_base_gets_no_integral_push():
    compensation = BaseCompensation(window=1.0, time_constant=3.0, integral_gain=2.0)
    for k in range(200):  # commanded at (0.3, 0.4) for 4 s, odometry standing still
        t = k * DT
        compensation.observe(t, Pose(1.0, 1.0, 0.0))
        compensation.note_sent(t, compensation.compensate(UnicycleInput(0.3, 0.4), MOVING))
    assert compensation.fault is not None
    assert compensation.correction == (0.0, 0.0)
    assert compensation.compensate(UnicycleInput(0.3, 0.4), MOVING) == (0.3, 0.4)


def test_a_standing_reference_gets_no_integral():
    """A base at rest realises a zero command: what z learnt while moving must not turn it."""
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=1.0,
                          impairments=Impairments(track_scale=1.0 / K))
    compensation = BaseCompensation(window=1.0, time_constant=3.0, integral_gain=2.0)
    for k in range(500):
        t = k * DT
        compensation.observe(t, model.measured_pose())
        command = compensation.compensate(UnicycleInput(0.4, 0.3), MOVING)
        compensation.note_sent(t, command)
        model.set_command(command, t)
        model.step(t, DT)
    assert compensation.correction != (0.0, 0.0)
    assert compensation.compensate(UnicycleInput(0.0, 0.0), UnicycleInput(0.0, 0.0)) == (0, 0)
    assert compensation.correction == (0.0, 0.0)


@pytest.mark.parametrize('latency', [0.04, 0.1])
def test_the_prediction_is_where_the_base_is_when_the_command_acts(latency):
    """On an exact base with latency d, the pose predicted d ahead is the pose then."""
    model = UnicycleModel(Pose(0.5, -0.5, 1.0), cmd_timeout=1.0,
                          impairments=Impairments(latency=latency))
    compensation = BaseCompensation(delay=latency, integral_gain=0.0)
    predicted, checked = {}, 0
    for k in range(250):
        t = k * DT
        pose = model.measured_pose()
        if t in predicted:
            # the zero-order-hold steps are exact: only rounding is left
            assert pose == pytest.approx(predicted.pop(t), abs=1e-12)
            checked += 1
        compensation.observe(t, pose)
        ahead = compensation.predict(t, pose, latency)
        if k % 5 == 0 and k < 240:
            predicted[round((t + latency) / DT) * DT] = ahead
        command = UnicycleInput(0.8 * math.sin(0.3 * t), 0.4 + 0.1 * math.cos(t))
        compensation.note_sent(t, compensation.compensate(command, command))
        model.set_command(command, t)
        model.step(t, DT)
    assert checked == 48 and not predicted


def loop_with(delay, integral_gain=1.0, controller='kanayama'):
    from unicycle_tracking.core.control.controllers import make_controller
    from unicycle_tracking.core.control.limits import CommandLimits
    from unicycle_tracking.core.loop.tracking import TrackingLoop
    limits = CommandLimits(max_angular_speed=1.5, max_linear_speed=0.6,
                           max_angular_acceleration=4.0, max_linear_acceleration=1.0,
                           allow_reversing=False)
    return TrackingLoop(make_controller(controller), feedforward='discrete', limits=limits,
                        reference_timeout=0.25,
                        mismatch=BaseCompensation(delay=delay, integral_gain=integral_gain))


def test_a_parked_robot_gets_exact_zeros():
    """A reference that drives, then stands: once parked, every command is exactly zero."""
    from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
    loop = loop_with(0.05)
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=1.0,
                          impairments=Impairments(latency=0.04, lag=0.1, track_scale=1.2))
    end = 4.0  # s: the reference drives an arc until then and stands after

    def reference(t):
        moving = min(t, end)
        pose = Pose(0.0, 0.0, 0.0)
        for _ in range(round(moving / DT)):
            pose = se2_plus(pose, DT)
        u = UnicycleInput(0.3, 0.4) if t < end else UnicycleInput(0.0, 0.0)
        return ReferenceSample(t, pose, u)
    poses = [reference(k * DT) for k in range(0, round(12.0 / DT) + 6)]
    commands = []
    for k in range(round(12.0 / DT)):
        t = k * DT
        for sample in poses[k:k + 6]:
            loop.add_reference(sample)
        command = loop.step(t, model.measured_pose()).command
        commands.append((t, command))
        model.set_command(command, t)
        model.step(t, DT)
    parked = [c for t, c in commands if t > end + 3.0]
    assert all(c == (0.0, 0.0) for c in parked), parked[-1]


def se2_plus(pose, dt):
    from unicycle_tracking.core.geometry import se2
    return se2.plus(pose, (dt * 0.3, dt * 0.4, 0.0))


def test_on_noisy_odometry_it_still_helps():
    """1 cm / 0.01 rad of pose noise a message, a base that turns 1/1.2 of its command."""
    from unicycle_tracking.study import robustness
    base = robustness.Base(Impairments(latency=0.04, lag=0.1, track_scale=1.2),
                           (0.01, 0.01, 0.01), robustness.TYPICAL_BASE.limits)
    for controller in ('spatial', 'kanayama'):
        plain = robustness.run(controller, base)
        compensated = robustness.run(controller, base, compensate=True)
        assert compensated.rms_position < 0.75 * plain.rms_position, controller


def test_the_prediction_goes_no_further_than_the_reference():
    """base_delay 2 s against a publisher 0.1 s ahead: the reference is never extrapolated."""
    from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
    loop = loop_with(2.0, integral_gain=0.1)  # gain x delay within 1/e
    model = UnicycleModel(Pose(0.1, -0.1, 0.2), cmd_timeout=1.0,
                          impairments=Impairments(latency=0.1))
    asked_beyond = []
    take = loop.references.at

    def spy(t):
        asked_beyond.append(t - loop.references.latest.t)
        return take(t)
    loop.references.at = spy
    for k in range(round(5.0 / DT)):
        t = k * DT
        for when in [(k + i) * DT for i in range(6)]:
            loop.add_reference(ReferenceSample(when, se2_plus(Pose(0.0, 0.0, 0.0), when),
                                               UnicycleInput(0.3, 0.4)))
        output = loop.step(t, model.measured_pose())
        model.set_command(output.command, t)
        model.step(t, DT)
    assert max(asked_beyond) <= 1e-12  # stamps are sums of 0.02 s steps: rounding only


def test_a_non_finite_stamp_is_a_zero_not_an_exception():
    from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
    loop = loop_with(0.05)
    for k in range(10):
        loop.add_reference(ReferenceSample(k * DT, Pose(0.4 * k * DT, 0.0, 0.0),
                                           UnicycleInput(0.0, 0.4)))
        loop.step(k * DT, Pose(0.4 * k * DT, 0.0, 0.0))
    assert loop.step(math.nan, Pose(0.0, 0.0, 0.0)).command == (0.0, 0.0)


@pytest.mark.parametrize('bad', [Pose(0.0, 0.0, math.inf), Pose(math.nan, 0.0, 0.0)])
def test_a_non_finite_pose_is_a_zero_not_an_exception(bad):
    from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
    from unicycle_tracking.core.loop.tracking import Status
    for compensated in (True, False):
        loop = loop_with(0.05)
        if not compensated:
            loop.mismatch = None
        for k in range(10):
            loop.add_reference(ReferenceSample(k * DT, Pose(0.4 * k * DT, 0.0, 0.0),
                                               UnicycleInput(0.0, 0.4)))
            loop.step(k * DT, Pose(0.4 * k * DT, 0.0, 0.0))
        output = loop.step(10 * DT, bad)
        assert (output.status, output.command) == (Status.NON_FINITE_ODOMETRY, (0.0, 0.0))
        # the next good odometry ramps from the zero within the limits
        assert abs(loop.step(11 * DT, Pose(0.44, 0.0, 0.0)).command.v) <= 1.0 * DT + 1e-12


def test_the_integral_works_on_odometry_at_3_hz():
    """Steps of 0.33 s are the odometry's rate, not gaps: z reaches its fixed point."""
    dt, gain = 1.0 / 3.0, 1.0
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=1.0,
                          impairments=Impairments(track_scale=1.0 / K))
    integral = RateIntegral(gain=gain)
    wanted = UnicycleInput(0.4, 0.5)
    for k in range(90):
        t = k * dt
        integral.observe(t, model.measured_pose())
        z = integral.correction
        integral.note_intended(t, wanted)
        model.set_command(UnicycleInput(wanted.omega + z.omega, wanted.v + z.v), t)
        model.step(t, dt)
    # as at 50 Hz: the error shrinks as (1 - gain k dt)^n = 0.77^n, below 1e-9 after 90 steps
    assert integral.correction.omega == pytest.approx(0.4 * (1.0 - K) / K, abs=1e-9)


def test_after_a_gap_in_the_odometry_the_commands_in_flight_are_still_predicted():
    """The base held its last command through 0.5 s without odometry: the prediction knows it."""
    latency = 0.1
    model = UnicycleModel(Pose(0.5, -0.5, 1.0), cmd_timeout=1.0,
                          impairments=Impairments(latency=latency))
    compensation = BaseCompensation(delay=latency, integral_gain=0.0)
    command = UnicycleInput(0.5, 0.4)
    for k in range(100):
        t = k * DT
        compensation.observe(t, model.measured_pose())
        compensation.note_sent(t, compensation.compensate(command, command))
        model.set_command(command, t)
        model.step(t, DT)
    for k in range(100, 125):  # 0.5 s: the base moves, no odometry reaches the controller
        model.step(k * DT, DT)
    t = 125 * DT
    pose = model.measured_pose()
    compensation.observe(t, pose)
    ahead = compensation.predict(t, pose, latency)
    for k in range(125, 130):
        model.step(k * DT, DT)
    assert ahead == pytest.approx(model.measured_pose(), abs=1e-12)


def test_an_integral_gain_that_would_ring_against_the_delay_is_refused():
    """The loop z' = -gain z(t - delay) oscillates once gain x delay > 1/e: refused, says why."""
    from unicycle_tracking.core.control.rate_integral import MAX_GAIN_DELAY
    assert BaseCompensation(delay=0.3, integral_gain=MAX_GAIN_DELAY / 0.3).integral is not None
    with pytest.raises(ValueError, match='oscillates against the delay'):
        BaseCompensation(delay=0.3, integral_gain=1.3 * MAX_GAIN_DELAY / 0.3)
    assert BaseCompensation(delay=2.0, integral_gain=0.0).integral is None  # none: any delay


def test_on_slow_odometry_the_integral_gain_of_a_step_is_capped_by_delay_plus_step():
    """At 3 Hz with a 0.2 s delay the loop's delay is 0.53 s: gain 1 becomes (1/e) / 0.53."""
    from unicycle_tracking.core.control.rate_integral import MAX_GAIN_DELAY
    step, delay = 1.0 / 3.0, 0.2
    integral = RateIntegral(gain=1.0, delay=delay)
    integral.note_intended(0.0, UnicycleInput(0.3, 0.0))  # held; the base does not turn at all
    for k in range(3):  # the first step has no step before it: above the floor, a gap
        integral.observe(k * step, Pose(0.0, 0.0, 0.0))
    commanded = 0.3 * step  # over [1/3, 2/3], all of it acting (from 0.2 s on)
    assert integral.correction.omega == pytest.approx(
        MAX_GAIN_DELAY / (delay + step) * commanded, rel=1e-12)
