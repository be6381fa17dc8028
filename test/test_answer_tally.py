# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""Cycle-by-cycle accounting of odometry and its answers (core.answer_tally)."""

from unicycle_tracking.core.answer_tally import AnswerTally, FleetTally
from unicycle_tracking.core.health import Level

MS = 1_000_000


def counts(tally: AnswerTally) -> tuple[int, int, int, int]:
    return tally.sent, tally.answered, tally.unanswered, tally.other


def test_a_stamped_answer_closes_only_its_own_cycle():
    tally = AnswerTally()
    tally.odometry(0)
    tally.command(0)
    assert counts(tally) == (1, 1, 0, 0)
    tally.odometry(10 * MS)
    tally.odometry(20 * MS)  # the cycle of 10 ms ended unanswered
    tally.command(10 * MS)  # its answer, too late: it answers nothing open
    assert counts(tally) == (3, 1, 1, 1)
    tally.command(20 * MS)
    tally.command(20 * MS)  # a second answer to a closed cycle
    assert counts(tally) == (3, 2, 1, 2)


def test_an_unstamped_command_answers_whatever_cycle_is_open():
    tally = AnswerTally()
    tally.command(None)  # before any odometry: a stop, not an answer
    tally.odometry(0)
    tally.command(None)
    tally.command(None)  # a second command in the cycle
    tally.odometry(10 * MS)
    assert counts(tally) == (2, 1, 0, 2)


def test_a_stamp_from_another_cycle_does_not_answer_the_open_one():
    tally = AnswerTally()
    tally.odometry(10 * MS)
    tally.command(0)
    tally.command(20 * MS)
    assert counts(tally) == (1, 0, 0, 2)


def test_the_fleet_report_warns_only_for_losses_since_the_last_report():
    fleet = FleetTally(2)
    for tally in fleet.robots:
        tally.odometry(0)
        tally.command(0)
    first = fleet.report(lost_ticks=0)
    assert (first.level, first.message) == (Level.OK, 'every cycle answered')
    assert first.values['odometry sent'] == '2' and first.values['answered in cycle'] == '2'
    fleet.robots[1].odometry(10 * MS)
    fleet.robots[1].odometry(20 * MS)
    second = fleet.report(lost_ticks=3)
    assert second.level is Level.WARN
    assert second.message == ('1 odometry unanswered within its cycle; '
                              '3 simulator ticks lost (the simulator was late)')
    assert (second.values['unanswered'], second.values['robots with unanswered'],
            second.values['simulator ticks lost']) == ('1', '1', '3')
    third = fleet.report(lost_ticks=3)  # nothing new: the totals stay, the warning goes
    assert third.level is Level.OK and third.values['unanswered'] == '1'
