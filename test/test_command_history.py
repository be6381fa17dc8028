# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The commands sent to a base, acting a delay after they were sent."""

import pytest

from unicycle_tracking.core.control.command_history import CommandHistory
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput


def history(delay=0.0):
    commands = CommandHistory(delay)
    commands.add(0.0, UnicycleInput(0.5, 1.0))
    commands.add(1.0, UnicycleInput(-0.2, 0.4))
    commands.add(1.5, UnicycleInput(0.0, 0.0))
    return commands


def test_totals_are_the_held_commands_over_the_acting_time():
    # acting 0.25 s late: [0.25, 1.25) the first, [1.25, 1.75) the second, then zero
    rotation, distance = history(0.25).totals(0.5, 1.5)
    assert rotation == pytest.approx(0.75 * 0.5 + 0.25 * -0.2, abs=1e-15)
    assert distance == pytest.approx(0.75 * 1.0 + 0.25 * 0.4, abs=1e-15)
    assert history(0.25).totals(0.0, 0.25) == (0.0, 0.0)  # nothing acts before its delay
    scaled = history(0.25).totals(0.5, 1.5, UnicycleInput(0.5, 2.0))
    assert scaled == pytest.approx((0.5 * rotation, 2.0 * distance), abs=1e-15)


def test_motion_is_the_zero_order_hold_unicycle_steps():
    start = Pose(1.0, -2.0, 0.3)
    expected = se2.plus(se2.plus(start, (0.75 * 0.5, 0.75 * 1.0, 0.0)),
                        (0.25 * -0.2, 0.25 * 0.4, 0.0))
    assert history(0.25).motion(start, 0.5, 1.5) == pytest.approx(expected, abs=1e-15)
    assert history(0.25).motion(start, 2.0, 2.0) == start


def test_forgetting_keeps_the_command_still_acting():
    commands = history(0.25)
    commands.forget_before(1.3)  # the second acts from 1.25: the first goes
    assert commands.totals(0.0, 2.0) == pytest.approx((0.5 * -0.2, 0.5 * 0.4), abs=1e-15)
    commands.clear()
    assert not commands and commands.totals(0.0, 2.0) == (0.0, 0.0)


def test_a_negative_delay_is_refused():
    with pytest.raises(ValueError, match='delay'):
        CommandHistory(-0.1)


def test_totals_from_running_sums_equal_the_sum_over_pieces():
    """The running sums give what summing the pieces gives, to rounding, for any interval."""
    import random
    rng = random.Random(7)
    commands = CommandHistory(0.03)
    t = 0.0
    for _ in range(3000):  # 3 s at 1 kHz
        commands.add(t, UnicycleInput(rng.uniform(-1.0, 1.0), rng.uniform(0.0, 0.6)))
        t += 0.001
    commands.forget_before(0.7)  # with some forgotten (and compacted)
    for _ in range(200):
        t0 = rng.uniform(0.7, 3.1)
        t1 = t0 + rng.uniform(0.0, 1.0)
        pieces = list(commands.pieces(t0, t1))
        rotation = sum(duration * command.omega for duration, command in pieces)
        distance = sum(duration * command.v for duration, command in pieces)
        # the sums run over up to 3000 terms of |u dt| <= 1e-3: rounding well below 1e-12
        assert commands.totals(t0, t1) == pytest.approx((rotation, distance), abs=1e-12)


def test_a_command_sent_earlier_than_the_last_restarts_the_history():
    commands = history()
    commands.add(0.5, UnicycleInput(1.0, 1.0))  # time went back
    assert commands.totals(0.0, 2.0) == pytest.approx((1.5, 1.5), abs=1e-15)


def test_a_motion_over_many_commands_steps_through_their_means_over_equal_intervals():
    """
    2 s of 1 kHz commands: MAX_STEPS steps of h = 2 s / MAX_STEPS, each its mean command.

    Within an interval the exact heading departs from the even turn by at most
    h^2 max|Omega'| / 8, so the position by at most v h^3 max|Omega'| / 8 per
    interval: T v h^2 max|Omega'| / 8 over the motion; a constant command is exact.
    """
    import math
    from unicycle_tracking.core.control.command_history import MAX_STEPS

    def exact(commands, pose, t0, t1):
        for duration, command in commands.pieces(t0, t1):
            pose = se2.plus(pose, (duration * command.omega, duration * command.v, 0.0))
        return pose

    start, T, rate = Pose(0.5, -0.5, 1.0), 2.0, 1000
    steady, varying = CommandHistory(0.1), CommandHistory(0.1)
    for k in range(round(T * rate) + 1):
        t = k / rate
        steady.add(t, UnicycleInput(0.7, 0.5))
        varying.add(t, UnicycleInput(1.5 * math.sin(3.0 * t), 0.5))
    assert steady.motion(start, 0.1, 0.1 + T) == pytest.approx(exact(steady, start, 0.1, 0.1 + T),
                                                               abs=1e-12)
    h = T / MAX_STEPS
    bound = T * 0.5 * h ** 2 * 4.5 / 8  # max|Omega'| = 1.5 x 3 rad/s^2
    moved, truth = varying.motion(start, 0.1, 0.1 + T), exact(varying, start, 0.1, 0.1 + T)
    assert math.hypot(moved.x - truth.x, moved.y - truth.y) <= bound
    assert abs(moved.theta - truth.theta) <= 1e-12  # the total rotation is the same
