# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The reference publisher's sample grid, without ROS (core.reference_grid)."""

import pytest

from unicycle_tracking.core.trajectory.reference_grid import SampleGrid

MS = 1_000_000


def test_due_stamps_start_at_the_first_call_and_each_goes_once():
    grid = SampleGrid(10 * MS)
    assert grid.due(500 * MS) == [500 * MS]
    assert grid.time_of(500 * MS) == 0.0
    assert grid.due(505 * MS) == []  # nothing new on the grid yet
    assert grid.due(510 * MS) == [510 * MS]


def test_a_late_timer_leaves_no_gap_and_lookahead_publishes_ahead():
    grid = SampleGrid(10 * MS, lookahead_ns=20 * MS, start_ns=0)
    assert grid.due(0) == [0, 10 * MS, 20 * MS]
    assert grid.due(45 * MS) == [30 * MS, 40 * MS, 50 * MS, 60 * MS]  # 35 ms late: all of them


def test_the_grid_restarts_after_the_clock_goes_back_or_jumps():
    grid = SampleGrid(10 * MS, start_ns=0)
    grid.due(100 * MS)
    assert grid.due(20 * MS) == [20 * MS]  # back: restart at now
    assert grid.due(5_000 * MS) == [5_000 * MS]  # 5 s ahead: no burst of 498 stale samples


def test_repeat_resends_what_was_sent_from_now_on_while_the_clock_stands():
    grid = SampleGrid(10 * MS, lookahead_ns=10 * MS, start_ns=0)
    assert grid.due(0) == [0, 10 * MS]
    assert grid.due(0) == []
    assert grid.repeat(0) == [0, 10 * MS]
    assert SampleGrid(10 * MS).repeat(0) == []  # nothing sent yet


def test_pause_holds_the_reference_time_and_resume_continues_it():
    grid = SampleGrid(10 * MS, start_ns=0)
    grid.due(1_000 * MS)
    grid.pause(1_000 * MS)
    assert grid.due(1_500 * MS) == [] and grid.repeat(1_500 * MS) == []
    grid.resume(4_000 * MS)
    (stamp,) = grid.due(4_000 * MS)
    # the sample of t = 1.0 went out before the pause; the next one continues from it
    assert stamp == 4_000 * MS and grid.time_of(stamp) == pytest.approx(1.01)


def test_a_pause_never_reuses_a_stamp_sent_ahead_with_another_time():
    """Lifecycle at 20 Hz: one timeline of stamps and times, both increasing."""
    grid = SampleGrid(10 * MS, lookahead_ns=100 * MS, start_ns=0)
    sent = {}
    now = 0
    for cycle in range(40):
        for _ in range(3):
            for stamp in grid.due(now):
                assert stamp not in sent
                sent[stamp] = grid.time_of(stamp)
            now += 10 * MS
        grid.pause(now)
        now += 25 * MS if cycle % 2 else 500 * MS  # shorter and longer than the lookahead
        grid.resume(now)
    stamps = sorted(sent)
    times = [sent[s] for s in stamps]
    assert all(b > a for a, b in zip(times, times[1:]))
    # a pause within the lookahead moves nothing: consecutive stamps, consecutive times
    steps = {round((b - a) / MS) for a, b in zip(stamps, stamps[1:])
             if round((sent[b] - sent[a]) * 1e3) == 10}
    assert 10 in steps


def test_bad_grids_are_refused():
    with pytest.raises(ValueError):
        SampleGrid(0)
