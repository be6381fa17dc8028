# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The reference's time-scaling: run, hold gradually, release, re-sent stamps agree."""

import pytest

from unicycle_tracking.core.trajectory.time_scaling import TimeScaling


def test_running_is_the_identity():
    scaling = TimeScaling()
    for k in range(1, 101):
        assert scaling.at(k * 0.01) == pytest.approx((k * 0.01, 1.0, 1.0), abs=1e-12)


def test_a_hold_ramps_the_rate_down_then_the_reference_stands():
    scaling = TimeScaling(ramp=1.0)
    scaling.at(1.0)
    scaling.hold('robot behind')
    tau, rate, _ = scaling.at(1.5)
    assert rate == pytest.approx(0.5)
    assert tau == pytest.approx(1.0 + 0.5 * (1.0 + 0.5) * 0.5)  # s linear: a trapezoid
    tau, rate, _ = scaling.at(3.0)  # ramp over at 2.0: tau stands from then on
    assert rate == 0.0 and tau == pytest.approx(1.5)
    assert scaling.at(10.0) == pytest.approx((1.5, 0.0, 0.0))
    scaling.release('robot behind')
    tau, rate, _ = scaling.at(10.25)
    assert rate == pytest.approx(0.25) and tau == pytest.approx(1.5 + 0.5 * 0.25 * 0.25)


def test_every_reason_must_be_released():
    scaling = TimeScaling(ramp=0.1)
    scaling.hold('stop service')
    scaling.hold('odometry lost')
    scaling.release('odometry lost')
    assert scaling.at(1.0)[1] == 0.0
    scaling.release('stop service')
    assert scaling.at(2.0)[1] == 1.0


def test_the_rate_changes_at_most_one_over_ramp_per_second():
    scaling = TimeScaling(ramp=2.0)
    rates = []
    for k in range(1, 600):
        if k == 100:
            scaling.hold('x')
        if k == 300:
            scaling.release('x')
        rates.append(scaling.at(k * 0.01)[1])
    steps = [abs(b - a) for a, b in zip(rates, rates[1:])]
    assert max(steps) <= 0.01 / 2.0 + 1e-12


def test_a_stamp_computed_before_gives_the_same_values_and_restart_keeps_the_rate():
    scaling = TimeScaling(ramp=1.0)
    first = scaling.at(0.5)
    scaling.hold('x')
    scaling.at(0.8)
    assert scaling.at(0.5) == first  # a re-sent sample agrees with the one sent
    scaling.restart()
    tau, rate, _ = scaling.at(0.0)
    assert tau == 0.0 and rate == pytest.approx(0.7)


def test_bad_ramp_is_refused():
    with pytest.raises(ValueError, match='ramp'):
        TimeScaling(0.0)


def test_a_wait_slows_the_pose_alone_and_a_cap_or_hold_slows_both():
    scaling = TimeScaling(ramp=1.0)
    scaling.wait('robot behind', 0.2)
    assert scaling.at(0.5) == pytest.approx((0.5 * (1.0 + 0.5) * 0.5, 0.5, 1.0), abs=1e-12)
    tau, rate, input_rate = scaling.at(2.0)  # the ramp to 0.2 is over at 0.8 s
    assert (rate, input_rate) == (0.2, 1.0) and tau == pytest.approx(0.8 * 0.6 + 1.2 * 0.2)
    scaling.cap('speed limit', 0.5)
    assert (scaling.target, scaling.input_target) == (0.2, 0.5)
    scaling.hold('stop service')
    assert scaling.at(4.0)[1:] == (0.0, 0.0)
    scaling.release('stop service')
    scaling.release('speed limit')
    scaling.cap('robot behind', 0.2)  # the same reason as a cap: the input slows too
    assert scaling.waits == set() and scaling.input_target == 0.2
    scaling.release('robot behind')
    assert (scaling.target, scaling.input_target) == (1.0, 1.0)


def test_a_restart_takes_the_pose_rate_and_the_input_rate_given():
    scaling = TimeScaling(ramp=1.0)
    scaling.wait('robot behind', 0.0)
    scaling.at(3.0)
    scaling.restart()  # kept
    assert scaling.at(0.0) == (0.0, 0.0, 1.0)
    scaling.restart(0.25, 1.0)  # a takeover at the input's speed, the pose waiting as before
    assert scaling.at(0.0) == (0.0, 0.25, 1.0)
    scaling.restart(1.0)  # one rate: both
    assert scaling.at(0.0) == (0.0, 1.0, 1.0)
