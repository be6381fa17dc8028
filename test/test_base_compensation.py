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


def drive_integral(integral, model, wanted, seconds, start=0.0):
    """Send wanted + z; the integral is told ``wanted`` was meant and sees the model's poses."""
    for k in range(round(seconds / DT)):
        t = start + k * DT
        integral.observe(t, model.measured_pose())
        z = integral.correction
        command = UnicycleInput(wanted.omega + z.omega, wanted.v + z.v)
        integral.intend(t, wanted)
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


def test_the_integral_is_held_while_the_limits_clip_and_bounded():
    integral = RateIntegral(gain=2.0)
    integral.observe(0.0, Pose(0.0, 0.0, 0.0))
    integral.intend(0.0, UnicycleInput(1.0, 1.0), limited=True)
    integral.observe(0.02, Pose(0.0, 0.0, 0.0))  # the base did nothing of it
    assert integral.correction == (0.0, 0.0)  # held: more could not have been sent
    for k in range(1, 2000):  # a base that never moves, the commands unclipped
        integral.intend(k * DT, UnicycleInput(1.0, 1.0))
        integral.observe((k + 1) * DT, Pose(0.0, 0.0, 0.0))
    assert integral.correction == MAX_CORRECTION
    integral.interrupted()
    assert integral.correction == (0.0, 0.0)


def test_a_stuck_base_gets_no_integral_push():
    compensation = BaseCompensation(window=1.0, time_constant=3.0, integral_gain=2.0)
    for k in range(200):  # commanded at (0.3, 0.4) for 4 s, odometry standing still
        t = k * DT
        compensation.observe(t, Pose(1.0, 1.0, 0.0))
        compensation.sent(t, compensation.compensate(UnicycleInput(0.3, 0.4)))
    assert compensation.fault is not None
    assert compensation.correction == (0.0, 0.0)
    assert compensation.compensate(UnicycleInput(0.3, 0.4)) == (0.3, 0.4)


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
        ahead = compensation.predict(t, pose)
        if k % 5 == 0 and k < 240:
            predicted[round(compensation.law_time(t) / DT) * DT] = ahead
        command = UnicycleInput(0.8 * math.sin(0.3 * t), 0.4 + 0.1 * math.cos(t))
        compensation.sent(t, compensation.compensate(command))
        model.set_command(command, t)
        model.step(t, DT)
    assert checked == 48 and not predicted
