# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""Cycle-by-cycle accounting of odometry and its answers (core.answer_tally)."""

from unicycle_tracking.core.loop.answer_tally import AnswerTally, FleetTally
from unicycle_tracking.core.loop.health import Level

MS = 1_000_000


def counts(tally: AnswerTally) -> tuple[int, int, int, int]:
    return tally.sent, tally.answered, tally.unanswered, tally.other


def test_a_stamped_answer_closes_only_its_own_cycle():
    tally = AnswerTally()
    tally.odometry(0, 0.0)
    tally.command(0, 0.25)
    assert counts(tally) == (1, 1, 0, 0)
    tally.odometry(10 * MS, 1.0)
    tally.odometry(20 * MS, 2.0)  # the cycle of 10 ms ended unanswered
    tally.command(10 * MS, 2.5)  # its answer, too late: it answers nothing open
    assert counts(tally) == (3, 1, 1, 1)
    tally.command(20 * MS, 2.125)
    tally.command(20 * MS, 2.75)  # a second answer to a closed cycle
    assert counts(tally) == (3, 2, 1, 2)
    assert tally.slowest == 0.25  # the answers that closed a cycle: 0.25 s and 0.125 s


def test_an_unstamped_command_answers_whatever_cycle_is_open():
    tally = AnswerTally()
    tally.command(None, 0.0)  # before any odometry: a stop, not an answer
    tally.odometry(0, 1.0)
    tally.command(None, 1.5)
    tally.command(None, 1.75)  # a second command in the cycle
    tally.odometry(10 * MS, 2.0)
    assert counts(tally) == (2, 1, 0, 2)
    assert tally.slowest == 0.5


def test_a_stamp_from_another_cycle_does_not_answer_the_open_one():
    tally = AnswerTally()
    tally.odometry(10 * MS, 0.0)
    tally.command(0, 0.5)
    tally.command(20 * MS, 0.5)
    assert counts(tally) == (1, 0, 0, 2)
    assert tally.slowest == 0.0  # nothing answered


def test_the_fleet_report_warns_only_for_losses_since_the_last_report():
    fleet = FleetTally(2)
    for tally, delay in zip(fleet.robots, (0.001, 0.004)):
        tally.odometry(0, 0.0)
        tally.command(0, delay)
    first = fleet.report(lost_ticks=0)
    assert (first.level, first.message) == (Level.OK, 'every cycle answered')
    assert first.values['odometry sent'] == '2' and first.values['answered in cycle'] == '2'
    assert first.values['slowest answer since the last report (ms)'] == '4.00'
    fleet.robots[1].odometry(10 * MS, 1.0)
    fleet.robots[1].odometry(20 * MS, 2.0)
    second = fleet.report(lost_ticks=3)
    assert second.level is Level.WARN
    assert second.message == ('1 odometry unanswered within its cycle; '
                              '3 simulator ticks lost (the simulator was late)')
    assert (second.values['unanswered'], second.values['robots with unanswered'],
            second.values['simulator ticks lost']) == ('1', '1', '3')
    assert second.values['slowest answer since the last report (ms)'] == '0.00'  # none
    third = fleet.report(lost_ticks=3)  # nothing new: the totals stay, the warning goes
    assert third.level is Level.OK and third.values['unanswered'] == '1'
