# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The simulator's time modes, without ROS (core.sim_clock)."""

import pytest

from unicycle_tracking.core.sim_clock import LockstepClock, RealTimeClock, SimulatedClock

MS = 1_000_000


def test_real_time_steps_by_the_wall_time_between_ticks():
    clock = RealTimeClock(10.0)
    assert clock.tick(10.01) == pytest.approx(0.01)
    assert clock.tick(10.05) == pytest.approx(0.04)  # a late tick integrates what passed


def test_simulated_time_advances_one_step_and_finishes_at_the_duration():
    clock = SimulatedClock(10 * MS, duration_ns=30 * MS)
    assert (clock.now_ns, clock.finished) == (0, False)
    assert clock.advance() == 0.0 and clock.now_ns == 10 * MS
    clock.advance()
    assert not clock.finished
    clock.advance()
    assert clock.finished
    assert not SimulatedClock(10 * MS).finished  # duration 0: runs on


def test_lockstep_takes_only_the_answer_to_its_instant():
    clock = LockstepClock(10 * MS)
    clock.advance()
    assert clock.answers(10 * MS)
    assert not clock.answers(0)  # a late answer to the step before
    assert not clock.answers(20 * MS)
    assert clock.answers(None)  # plain Twist: the first command after the instant


def test_lockstep_resends_an_unanswered_instant_after_a_second():
    clock = LockstepClock(10 * MS, resend_after=1.0)
    assert clock.resend_due(0.0)  # nothing sent yet
    clock.sent(5.0)
    assert not clock.resend_due(5.5)  # a clock that stands still, briefly
    assert clock.resend_due(6.01)


def test_bad_clocks_are_refused():
    with pytest.raises(ValueError):
        SimulatedClock(0)
