# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The simulator's time modes, without ROS (core.sim_clock)."""

import re

import pytest

from unicycle_tracking.core.sim.sim_clock import (
    LockstepClock, MAX_LATE, PhasedClock, RealTimeClock, RealTimePace, SimulatedClock)

MS = 1_000_000


def test_real_time_steps_by_the_wall_time_between_ticks():
    clock = RealTimeClock(10.0, 0.01)
    assert clock.tick(10.01) == pytest.approx(0.01)
    assert clock.tick(10.05) == pytest.approx(0.04)  # a late tick integrates what passed


def test_real_time_ticks_are_due_on_a_grid_of_the_period():
    clock = RealTimeClock(10.0, 0.25)  # binary fractions: the grid is exact
    assert clock.until_next(10.0) == 0.25
    clock.tick(10.375)  # late by half a period: nothing lost
    assert (clock.lost, clock.until_next(10.375)) == (0, 0.125)  # the grid, not now + period
    clock.tick(10.5)
    assert (clock.lost, clock.until_next(10.5)) == (0, 0.25)
    assert clock.until_next(11.0) == 0.0  # overdue


def test_a_tick_a_period_or_more_late_has_lost_the_instants_in_between():
    clock = RealTimeClock(10.0, 0.25)
    clock.tick(10.25)
    clock.tick(10.75)  # exactly one period late: the instant 10.5 had no tick
    assert clock.lost == 1
    assert clock.until_next(10.75) == 0.25  # the grid moves on to the next instant ahead
    clock.tick(11.875)  # 11.0, 11.25, 11.5 passed; 11.75 is this tick's
    assert (clock.lost, clock.until_next(11.875)) == (4, 0.125)
    clock.tick(12.0)  # on time again
    assert clock.lost == 4
    with pytest.raises(ValueError):
        RealTimeClock(0.0, 0.0)


def test_simulated_time_advances_one_step_and_finishes_at_the_duration():
    clock = SimulatedClock(10 * MS, duration_ns=30 * MS)
    assert (clock.now_ns, clock.finished) == (0, False)
    assert clock.advance() == 0.0 and clock.now_ns == 10 * MS
    clock.advance()
    assert not clock.finished
    clock.advance()
    assert clock.finished
    assert not SimulatedClock(10 * MS).finished  # duration 0: runs on


def test_a_clock_started_late_runs_its_duration_from_its_start():
    clock = LockstepClock(10 * MS, duration_ns=20 * MS, start_ns=100 * MS)
    assert clock.now_ns == 100 * MS and clock.answers(100 * MS)
    assert clock.advance() == pytest.approx(0.1, abs=1e-15)
    assert not clock.finished
    clock.advance()
    assert clock.finished and clock.now_ns == 120 * MS
    with pytest.raises(ValueError, match='start'):
        SimulatedClock(10 * MS, start_ns=-1)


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


def test_phased_groups_are_due_spread_evenly_over_the_period():
    clock = PhasedClock(10.0, 1.0, phases=4)  # binary fractions: the grids are exact
    assert [group.due for group in clock.groups] == [10.0, 10.25, 10.5, 10.75]
    order = []
    for wall in (10.0, 10.25, 10.5, 10.75, 11.0):
        j = clock.next_group()
        assert clock.groups[j].until_next(wall) == 0.0
        assert clock.groups[j].tick(wall) == 1.0  # a whole period since the group's last tick
        order.append(j)
    assert order == [0, 1, 2, 3, 0]
    assert clock.lost == 0


def test_phased_groups_count_their_lost_instants_together():
    clock = PhasedClock(10.0, 1.0, phases=2)
    clock.groups[0].tick(11.0)  # late by a whole period: 10.0 had no tick
    clock.groups[1].tick(12.5)  # 10.5 and 11.5 passed
    assert clock.lost == 3
    assert clock.next_group() == 0  # due at 12.0, group 1 at 13.5
    with pytest.raises(ValueError):
        PhasedClock(0.0, 1.0, phases=0)


def test_each_clock_says_what_the_simulator_asks_of_it():
    from unicycle_tracking.core.sim.sim_clock import LockstepClock, RealTimeClock, SimulatedClock
    real, free, lockstep = RealTimeClock(0.0, 0.01), SimulatedClock(10, 20), LockstepClock(10, 20)
    assert (real.simulated, free.simulated, lockstep.simulated) == (False, True, True)
    assert (real.lockstep, free.lockstep, lockstep.lockstep) == (False, False, True)
    for clock in (free, lockstep):
        clock.advance()
        clock.advance()
    assert free.finished and free.ends_run  # its duration reached: publishing it ends the run
    assert lockstep.finished and not lockstep.ends_run  # ends when the last instant is answered
    assert not real.finished and not real.ends_run
    lockstep.sent(5.0)
    assert not lockstep.resend_due(5.5) and lockstep.resend_due(6.5)


def paced(pace, capability, period, until, stall=None):
    """
    Run ``pace`` on a machine that steps ``capability`` steps a second, ticking every ``period``.

    A tick comes on its grid, or at once when the last one ended late (as a
    timer does); ``stall`` = (at, seconds) stops the process once. Return
    (wall, judgement) at the first failure, or (wall, None) at ``until``.
    """
    wall = tick = pace.start
    while wall < until:
        tick += period
        wall = max(wall, tick)
        if stall is not None and wall >= stall[0]:
            wall, stall = wall + stall[1], None
        wall += pace.due(wall) / capability
        judgement = pace.judge(wall)
        if judgement is not None:
            return wall, judgement
    return wall, None


def achieved(judgement):
    """Return the step rate a failed real-time judgement reports."""
    return float(re.search(r'(\d+) steps a second', judgement).group(1))


def test_real_time_steps_hand_out_every_step_due_however_late():
    pace = RealTimePace(0.25, 10.0)
    assert [pace.due(wall) for wall in (10.0, 10.6, 10.6, 11.5)] == [0, 2, 0, 4]
    assert pace.late(11.5) == pytest.approx(0.0)
    pace.hold(20.0)  # time stood still until 20: step 1 is due at 20.25
    assert (pace.due(20.2), pace.due(20.25)) == (0, 1)
    with pytest.raises(ValueError):
        RealTimePace(0.0, 0.0)


def test_a_machine_that_keeps_up_is_never_judged_behind():
    pace = RealTimePace(1.0 / 240.0, 0.0)
    wall, judgement = paced(pace, 1.1 * 240.0, 1.0 / 48.0, 120.0)  # 91 % of its time stepping
    assert judgement is None
    assert pace.late(wall) < 2.0 / 48.0  # by the last tick's stepping and part of a step


def test_a_stall_that_is_caught_up_is_not_a_failure():
    pace = RealTimePace(1.0 / 240.0, 0.0)
    assert paced(pace, 20 * 240.0, 1.0 / 48.0, 30.0, stall=(10.0, 3.0))[1] is None


@pytest.mark.parametrize('rate, capability, within', [
    (10000.0, 2000.0, 5.0),  # the rate on a machine five times too slow
    (240.0, 0.97 * 240.0, 60.0),  # 3 % short: ever further behind all the same
])
def test_a_machine_too_slow_for_the_rate_is_judged_behind_with_the_rate_it_achieved(
        rate, capability, within):
    pace = RealTimePace(1.0 / rate, 0.0)
    wall, judgement = paced(pace, capability, 0.02, 600.0)
    assert judgement is not None and wall < within, (wall, judgement)
    assert pace.late(wall) > MAX_LATE
    assert achieved(judgement) == pytest.approx(capability, rel=0.05)
    assert f'against the {rate:g} asked' in judgement
