# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The controller's timing and safety decisions, without ROS (core.gate, core.tracking).

Every case the DDS tests of the node cover, and the edges they cannot reach:
a reference exactly at, before and after the odometry stamp, a clock that
jumps, a watchdog tick before any odometry, a reference whose clock runs an
hour ahead, two reference publishers, a reference that jumps.
"""

import math

import pytest

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.limits import CommandLimits, ZERO
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.gate import (
    CommandGate, GateConfig, HoldUntilSubscribed, Notice, Publish, STILL_CLOCK_WAIT)
from unicycle_tracking.core.loop.health import GraphFacts, Level, TrackingHealth
from unicycle_tracking.core.loop.reference_buffer import (
    Continuity, ReferenceBuffer, ReferenceSample)
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop
from unicycle_tracking.core.trajectory.references import circle

REFERENCE = Pose(1.0, 2.0, 0.4)
REFERENCE_INPUT = UnicycleInput(0.3, 1.5)
STATE = Pose(1.6, 1.7, 1.0)
LAW = make_controller('spatial').command(STATE, REFERENCE, REFERENCE_INPUT)
NS = 1_000_000_000


def reference_at(t, pose=REFERENCE):
    return ReferenceSample(t, pose, REFERENCE_INPUT)


def commands(events):
    return [e for e in events if isinstance(e, Publish)]


def notices(events):
    return [e for e in events if isinstance(e, Notice)]


def make_gate(**config):
    loop = TrackingLoop(make_controller('spatial'), continuity=Continuity(0.5, 0.5, 0.5))
    return CommandGate(loop, GateConfig(**config))


def test_one_command_per_odometry_for_the_reference_at_its_stamp():
    gate = make_gate()
    assert gate.on_reference(reference_at(10.0), 0.0) == []
    (publish,) = commands(gate.on_odometry(10.0, 10 * NS, STATE, 0.0))
    assert publish.command == pytest.approx(LAW, abs=1e-15) and publish.stamp_ns == 10 * NS
    assert publish.output.status is Status.OK


@pytest.mark.parametrize('offset', [-0.05, 0.0, 0.05])
def test_reference_before_at_and_after_the_stamp(offset):
    """A sample within reference_timeout is propagated (exactly, with its held twist)."""
    reference = circle(2.0, angular_frequency=0.5)
    pose = reference.pose(10.0 + offset)
    gate = make_gate()
    gate.on_reference(ReferenceSample(10.0 + offset, Pose(*map(float, pose)),
                                      UnicycleInput(*map(float, reference.control_input(10.0)))),
                      0.0)
    (publish,) = commands(gate.on_odometry(10.0, 10 * NS, STATE, 0.0))
    want = Pose(*map(float, reference.pose(10.0)))
    assert publish.output.reference.pose == pytest.approx(want, abs=1e-12)


def test_a_reference_clock_an_hour_ahead_gives_zero_and_names_the_skew():
    # Before: propagated back by an hour, v = -1799 m/s with default parameters.
    gate = make_gate()
    gate.on_reference(reference_at(3610.0), 0.0)
    events = gate.on_odometry(10.0, 10 * NS, STATE, 0.0)
    (publish,) = commands(events)
    assert publish.command == ZERO and publish.output.status is Status.REFERENCE_AHEAD
    assert publish.output.reference_offset == pytest.approx(-3600.0)
    (notice,) = notices(events)
    assert 'ahead of the odometry' in notice.text and '-3600.000 s' in notice.text


def test_stale_reference_and_a_gap_give_zero():
    gate = make_gate()
    gate.on_reference(reference_at(10.0), 0.0)
    (publish,) = commands(gate.on_odometry(11.0, 11 * NS, STATE, 0.0))
    assert publish.command == ZERO and publish.output.status is Status.STALE_REFERENCE
    gate = make_gate()
    gate.on_reference(reference_at(10.0), 0.0)
    gate.on_reference(reference_at(11.5), 0.0)  # a 1.5 s hole in the stream
    (publish,) = commands(gate.on_odometry(10.75, 10 * NS + 3 * NS // 4, STATE, 0.0))
    assert publish.output.status is Status.REFERENCE_GAP


def test_a_jumping_reference_stops_until_it_continues():
    gate = make_gate()
    gate.on_reference(reference_at(10.0), 0.0)
    events = gate.on_reference(reference_at(10.01, Pose(5.0, 2.0, 0.4)), 0.0)  # 4 m away
    assert 'jumps by 3.99 m' in notices(events)[0].text
    (publish,) = commands(gate.on_odometry(10.01, 10 * NS + 10**7, STATE, 0.0))
    assert publish.command == ZERO and publish.output.status is Status.REFERENCE_JUMP
    # the next sample continues the new one: tracking resumes, never across the jump
    follows = ReferenceSample(10.02, Pose(5.0 + 0.01 * 1.5 * math.cos(0.4),
                                          2.0 + 0.01 * 1.5 * math.sin(0.4), 0.403),
                              REFERENCE_INPUT)
    gate.on_reference(follows, 0.0)
    (publish,) = commands(gate.on_odometry(10.02, 10 * NS + 2 * 10**7, STATE, 0.0))
    assert publish.output.status is Status.OK and publish.output.reference.pose.x > 4.9


def test_alternating_publishers_are_a_jump_every_sample():
    gate = make_gate()
    for k in range(10):
        pose = REFERENCE if k % 2 else Pose(-3.0, 0.0, 2.0)
        gate.on_reference(reference_at(10.0 + 0.01 * k, pose), 0.0)
        (publish,) = commands(gate.on_odometry(10.0 + 0.01 * k, 10 * NS + k * 10**7, STATE,
                                               0.0))
        if k:
            assert publish.command == ZERO, k


def test_two_reference_publishers_stop_the_robot():
    gate = make_gate()
    gate.reference_publishers = 2
    gate.on_reference(reference_at(10.0), 0.0)
    events = gate.on_odometry(10.0, 10 * NS, STATE, 0.0)
    assert commands(events)[0].command == ZERO
    assert 'more than one publisher on reference' in notices(events)[0].text
    gate.reference_publishers = 1
    assert commands(gate.on_odometry(10.01, 10 * NS + 10**7, STATE, 0.0))[0].command != ZERO


def test_a_second_cmd_vel_publisher_is_a_throttled_warning_only():
    gate = make_gate()
    gate.on_reference(reference_at(10.0), 0.0)
    gate.on_odometry(10.0, 10 * NS, STATE, 0.0)
    gate.cmd_vel_publishers = 2
    (notice,) = notices(gate.on_watchdog(0.1, 0))
    assert '2 publishers on cmd_vel' in notice.text
    assert gate.on_watchdog(0.15, 0) == []  # throttled
    assert commands(gate.on_odometry(10.01, 10 * NS + 10**7, STATE, 0.2))[0].command != ZERO


def test_wait_for_reference_holds_the_odometry_until_the_sample_arrives():
    gate = make_gate(wait_for_reference=True)
    assert gate.on_odometry(10.0, 10 * NS, STATE, 0.0) == []  # nothing yet: a lockstep start
    assert gate.on_watchdog(100.0, 0) == []  # it waits on for the first reference
    (publish,) = commands(gate.on_reference(reference_at(10.0), 100.0))
    assert publish.command == pytest.approx(LAW, abs=1e-15)
    # once a reference was seen, the wait ends after reference_wait with what there is
    assert gate.on_odometry(10.01, 10 * NS + 10**7, STATE, 100.0) == []
    assert gate.on_watchdog(100.1, 0) == []
    assert gate.on_watchdog(100.1, 0) == []
    (publish,) = commands(gate.on_watchdog(100.25, 0))
    assert publish.stamp_ns == 10 * NS + 10**7 and publish.output.status is Status.OK


def test_on_a_clock_that_stands_still_the_reference_is_waited_for_longer():
    """Lockstep: the simulation waits for this answer; a late reference costs it nothing."""
    gate = make_gate(wait_for_reference=True, sim_time=True)
    gate.on_reference(reference_at(10.0), 0.0)
    assert commands(gate.on_odometry(10.0, 10 * NS, STATE, 0.0, now_ns=10 * NS))
    clock = 10 * NS + 10**7  # the next step's /clock, and its odometry
    assert gate.on_odometry(10.01, clock, STATE, 1.0, now_ns=clock) == []
    assert gate.on_watchdog(1.0 + STILL_CLOCK_WAIT - 0.05, clock) == []  # way past 0.2 s
    (publish,) = commands(gate.on_reference(reference_at(10.01), 1.0 + STILL_CLOCK_WAIT - 0.01))
    assert publish.command == pytest.approx(LAW, abs=1e-15)  # the exact sample, at last
    # the odometry taken before its /clock: the clock then stands at the odometry's stamp
    clock += 10**7
    assert gate.on_odometry(10.02, clock, STATE, 6.0, now_ns=clock - 10**7) == []
    assert gate.on_watchdog(6.0 + STILL_CLOCK_WAIT - 0.05, clock) == []
    (publish,) = commands(gate.on_reference(reference_at(10.02), 6.0 + STILL_CLOCK_WAIT - 0.01))
    assert publish.command == pytest.approx(LAW, abs=1e-15)
    # a reference that never comes: answered after STILL_CLOCK_WAIT with what there is
    clock += 10**7
    assert gate.on_odometry(10.03, clock, STATE, 12.0, now_ns=clock) == []
    (publish,) = commands(gate.on_watchdog(12.0 + STILL_CLOCK_WAIT + 0.01, clock))
    assert publish.stamp_ns == clock
    # the clock moving meanwhile (a simulation in real time): reference_wait as without /clock
    clock += 10**7
    assert gate.on_odometry(10.04, clock, STATE, 20.0, now_ns=clock) == []
    assert gate.on_watchdog(20.1, clock + 10**7) == []
    assert commands(gate.on_watchdog(20.25, clock + 2 * 10**7))


def test_the_reference_wait_counts_from_the_first_reference():
    """An odometry that waited long for a slow-starting reference still gets its full wait."""
    gate = make_gate(wait_for_reference=True)
    gate.loop.feedforward = 'discrete'  # needs the sample after the stamp too
    assert gate.on_odometry(0.0, 0, STATE, 0.0) == []
    assert gate.on_reference(reference_at(0.0), 50.0) == []  # 50 s later, and only t = 0
    assert gate.on_watchdog(50.1, 0) == []  # not 50 s of waiting: 0.1 s since the reference
    (publish,) = commands(gate.on_reference(reference_at(0.01), 50.15))
    assert publish.output.status is Status.OK


def test_watchdog_zero_on_stale_odometry_never_before_the_first():
    gate = make_gate(odom_timeout=0.5)
    assert gate.on_watchdog(5.0, 0) == []  # no odometry yet: publish nothing
    gate.on_reference(reference_at(10.0), 0.0)
    gate.on_odometry(10.0, 10 * NS, STATE, 0.0)
    assert gate.on_watchdog(0.4, 0) == []
    events = gate.on_watchdog(0.6, 7)
    assert commands(events) == [Publish(ZERO, 7, None)]
    assert notices(events)[0].key == 'watchdog'
    assert commands(gate.on_watchdog(0.65, 8)) == [Publish(ZERO, 8, None)]  # every tick
    assert notices(gate.on_watchdog(0.7, 9)) == []  # the warning is throttled


def test_on_a_clock_that_stands_still_odometry_is_never_stale():
    # lockstep: the simulator's clock waits for this controller's answer; a zero sent on a
    # stalled machine would be taken for that answer (and the run diverge)
    gate = make_gate(odom_timeout=0.5, sim_time=True)
    gate.on_reference(reference_at(10.0), 0.0)
    gate.on_odometry(10.0, 10 * NS, STATE, 0.0)
    assert gate.on_watchdog(3.0, 10 * NS) == []  # 3 s of wall time, the clock still at 10 s
    assert not gate.odometry_stale(3.0, 10 * NS + NS // 2)  # moved by exactly odom_timeout
    events = gate.on_watchdog(3.05, 10 * NS + 600_000_000)  # the clock ran on without odometry
    assert commands(events) == [Publish(ZERO, 10 * NS + 600_000_000, None)]
    assert gate.odometry_stale(3.05)  # without the clock's time: wall time alone


def test_answers_wait_for_the_subscribers_only_the_latest_and_stops_are_dropped():
    gate, hold = make_gate(), HoldUntilSubscribed()
    first, last = (commands(gate.on_reference(reference_at(t), 0.0) + gate.on_odometry(
        t, round(t * NS), STATE, 0.0))[0] for t in (1.0, 2.0))
    stop = Publish(ZERO, 3 * NS, None)
    assert hold.offer(first, ready=False) == []
    assert hold.offer(last, ready=False) == []
    assert hold.offer(stop, ready=False) == []  # nothing was published: a stop is moot
    assert hold.release(ready=False) == []
    assert hold.release(ready=True) == [last]  # the latest answer, once
    assert hold.release(ready=True) == []
    assert hold.offer(first, ready=True) == [first]  # then every event passes


def test_fixed_rate_commands_from_the_latest_odometry_while_fresh():
    gate = make_gate(command_period=0.02, odom_timeout=0.5)
    gate.on_reference(reference_at(10.0), 0.0)
    assert gate.on_odometry(10.0, 10 * NS, STATE, 0.0) == []  # the rate tick commands
    for wall in (0.02, 0.04, 0.06):
        (tick,) = commands(gate.on_rate_tick(wall, round(wall * NS)))
        assert tick.command == pytest.approx(LAW, abs=1e-15)
    assert gate.on_rate_tick(0.6, round(0.6 * NS)) == []  # stale: the watchdog's business


@pytest.mark.parametrize('tick_period', [0.01, 0.005])
def test_fixed_rate_ticks_ramp_over_their_own_period_not_the_odometry_step(tick_period):
    """Ticks at 100-200 Hz on 20 Hz odometry: each command within one tick's acceleration."""
    accel = 0.5
    limits = CommandLimits(max_linear_acceleration=accel, max_angular_acceleration=accel)
    loop = TrackingLoop(make_controller('spatial'), limits=limits)
    gate = CommandGate(loop, GateConfig(command_period=tick_period, odom_timeout=0.5))
    previous, ticks = ZERO, round(0.05 / tick_period)
    for k in range(40):  # 2 s: the law asks for more than the limits all along
        t = 10.0 + 0.05 * k
        gate.on_reference(reference_at(t), t)
        gate.on_odometry(t, round(t * NS), STATE, t)
        for j in range(ticks):
            wall = t + tick_period * j
            (publish,) = commands(gate.on_rate_tick(wall, round(wall * NS)))
            change = publish.command.v - previous.v, publish.command.omega - previous.omega
            # the bound is accel x period, rounded once in previous + bound
            assert max(map(abs, change)) <= accel * tick_period + 1e-15, (k, j)
            previous = publish.command
    assert previous.v == pytest.approx(min(LAW.v, accel * 2.0), rel=1e-9)


def fixed_rate_gate(period, accel):
    """Return a fixed-rate gate with a linear acceleration limit, given odometry at 10 s."""
    loop = TrackingLoop(make_controller('spatial'),
                        limits=CommandLimits(max_linear_acceleration=accel))
    gate = CommandGate(loop, GateConfig(command_period=period, odom_timeout=0.5))
    gate.on_reference(reference_at(10.0), 0.0)
    gate.on_odometry(10.0, 10 * NS, STATE, 0.0)
    return gate


def test_fixed_rate_ticks_that_bunch_up_ramp_over_the_time_between_them():
    """A late tick and the one right after it: together one period's ramp, not two."""
    accel, gate = 0.5, fixed_rate_gate(0.01, 0.5)
    first = commands(gate.on_rate_tick(0.01, 10**7))[0].command  # the first tick: one period
    second = commands(gate.on_rate_tick(0.0101, 10_100_000))[0].command  # 0.1 ms later
    assert first.v == pytest.approx(accel * 0.01, rel=1e-12)
    assert second.v - first.v == pytest.approx(accel * 0.0001, rel=1e-6)


def test_fixed_rate_ticks_ramp_over_the_node_clock_a_simulation_runs_fast():
    """On /clock at ten times real time: 10 ms ticks of the clock, 1 ms of wall apart."""
    accel, gate = 0.5, fixed_rate_gate(0.01, 0.5)
    previous = ZERO
    for k in range(1, 6):
        (tick,) = commands(gate.on_rate_tick(0.001 * k, k * 10**7))
        assert tick.command.v - previous.v == pytest.approx(accel * 0.01, rel=1e-9)
        previous = tick.command


def test_a_fixed_rate_tick_right_after_a_watchdog_zero_ramps_over_the_time_since():
    """The watchdog stops the robot; odometry returns and a tick 2 ms later ramps 2 ms."""
    accel, gate = 0.5, fixed_rate_gate(0.1, 0.5)
    assert commands(gate.on_rate_tick(0.1, 10**8))[0].command.v > 0.0
    (stop,) = commands(gate.on_watchdog(0.7, 7 * 10**8))  # no odometry for 0.6 s
    assert stop.command == ZERO
    gate.on_reference(reference_at(10.7), 0.701)
    gate.on_odometry(10.7, round(10.7 * NS), STATE, 0.701)
    (tick,) = commands(gate.on_rate_tick(0.702, 702_000_000))
    assert tick.command.v == pytest.approx(accel * 0.002, rel=1e-9)


def test_a_reset_ramps_from_the_command_the_base_still_holds():
    """Time going back restarts the loop's timing; its commands ramp on from the last one sent."""
    accel = 0.5
    loop = TrackingLoop(make_controller('spatial'),
                        limits=CommandLimits(max_linear_acceleration=accel))
    for k in range(221):
        loop.add_reference(reference_at(0.05 * k))  # 0 to 11 s
    for k in range(20):
        last = loop.step(10.0 + 0.05 * k, STATE).command
    assert 0.0 < last.v < LAW.v  # still ramping
    after = loop.step(10.5, STATE)  # 0.45 s back: the reference's spacing stands in for a step
    assert after.status is Status.OK
    assert after.command.v == pytest.approx(last.v + accel * 0.05, rel=1e-12)


def test_odometry_back_by_less_than_a_gap_after_the_gap_is_a_restart_not_late():
    """50 Hz, a 5 s gap, then 8 s back: two steps of 20 ms, not of 5 s, tell late from restart."""
    gate = make_gate()
    for k in range(5):
        t = 10.0 + 0.02 * k
        gate.on_reference(reference_at(t), t)
        gate.on_odometry(t, round(t * NS), STATE, t)
    t = 15.08
    gate.on_reference(reference_at(t), t)
    gate.on_odometry(t, round(t * NS), STATE, t)
    late = gate.on_odometry(15.07, round(15.07 * NS), STATE, t + 0.001)
    assert [e.key for e in notices(late)] == ['late']  # 10 ms back: jitter
    restart = gate.on_odometry(7.08, round(7.08 * NS), STATE, t + 0.02)
    assert 'reset' in [e.key for e in notices(restart)]


def test_after_two_gaps_the_command_ramps_one_step_from_the_watchdog_zero():
    """20 Hz, 0.45 s without odometry, one message, 2 s without: then one step's ramp."""
    accel = 0.5
    loop = TrackingLoop(make_controller('spatial'),
                        limits=CommandLimits(max_linear_acceleration=accel))
    gate = CommandGate(loop, GateConfig(odom_timeout=0.5))
    for t in (10.0, 10.05, 10.1, 10.55):
        gate.on_reference(reference_at(t), t)
        gate.on_odometry(t, round(t * NS), STATE, t)
    (stop,) = commands(gate.on_watchdog(12.55, round(12.55 * NS)))
    assert stop.command == ZERO
    gate.on_reference(reference_at(12.551), 12.551)
    (back,) = commands(gate.on_odometry(12.551, round(12.551 * NS), STATE, 12.551))
    assert back.command.v == pytest.approx(accel * 0.05, rel=1e-9)  # not 0.45 s of ramp


def test_after_a_stop_with_only_gaps_known_the_command_ramps_one_reference_step():
    """One odometry, 3 s of watchdog zeros, odometry back: not 3 s of ramp from rest."""
    accel = 0.2
    loop = TrackingLoop(make_controller('spatial'),
                        limits=CommandLimits(max_linear_acceleration=accel))
    gate = CommandGate(loop, GateConfig(odom_timeout=0.5))
    for k in range(81):  # the reference on a 50 ms grid, 10 s to 14 s
        gate.on_reference(reference_at(10.0 + 0.05 * k), 0.0)
    gate.on_odometry(10.0, 10 * NS, STATE, 10.0)
    commands(gate.on_watchdog(12.99, round(12.99 * NS)))  # a zero, 10 ms before
    (back,) = commands(gate.on_odometry(13.0, 13 * NS, STATE, 13.0))
    # the only step known is the 3 s gap; the reference's 50 ms stands in for a step
    assert back.command.v == pytest.approx(accel * 0.05, rel=1e-9)


def test_a_clock_that_went_back_leaves_the_watchdog_to_wall_time():
    """Odometry came at 110 s of /clock; the simulation restarts at 0 and odometry stops."""
    gate = make_gate(odom_timeout=0.5, sim_time=True)
    gate.on_reference(reference_at(110.0), 0.0)
    gate.on_odometry(110.0, 110 * NS, STATE, 0.0, 110 * NS)
    (stop,) = commands(gate.on_watchdog(0.6, 10**8))  # 0.1 s of the restarted clock
    assert stop.command == ZERO


def test_fixed_rate_ticks_on_a_slow_clock_go_on_while_the_clock_has_not_moved_on():
    """A simulation at a tenth of real time: 0.6 s of wall is 0.06 s of clock, still fresh."""
    gate = make_gate(command_period=0.05, odom_timeout=0.5, sim_time=True)
    gate.on_reference(reference_at(10.0), 0.0)
    gate.on_odometry(10.0, 10 * NS, STATE, 0.0, 10 * NS)
    assert commands(gate.on_rate_tick(0.6, 10 * NS + 6 * 10**7))


def test_on_clock_odometry_stamped_ahead_of_it_is_still_stopped_for():
    """Stamps 1000 s ahead of /clock: staleness counts from the odometry's arrival."""
    gate = make_gate(odom_timeout=0.5, sim_time=True)
    clock = 50 * NS
    gate.on_reference(reference_at(1050.0), 0.0)
    gate.on_odometry(1050.0, 1050 * NS, STATE, 0.0, clock)
    assert gate.on_watchdog(0.4, clock + 4 * 10**8) == []  # fresh yet
    (stop,) = commands(gate.on_watchdog(0.6, clock + 6 * 10**8))
    assert stop.command == ZERO
    # a clock that stands still (lockstep waiting for an answer) still has no stale odometry
    gate.on_odometry(1050.1, round(1050.1 * NS), STATE, 1.0, clock + 10**9)
    assert gate.on_watchdog(5.0, clock + 10**9) == []


def test_time_going_backwards_resets_once_and_the_warning_is_throttled():
    gate = make_gate()
    gate.on_reference(reference_at(200.0), 0.0)
    gate.on_odometry(200.0, 200 * NS, STATE, 0.0)
    warnings = []
    for k in range(150):  # 100 Hz for 1.5 s of a clock that keeps going back
        wall = 0.01 * k
        stamp = 100.0 - k
        warnings += notices(gate.on_reference(reference_at(stamp), wall))
        warnings += notices(gate.on_odometry(stamp, round(stamp * NS), STATE, wall))
    assert len(warnings) == 1 and 'went backwards' in warnings[0].text


def test_deactivate_sends_one_zero_then_nothing_and_activate_resumes():
    gate = make_gate(odom_timeout=0.5)
    gate.on_reference(reference_at(10.0), 0.0)
    gate.on_odometry(10.0, 10 * NS, STATE, 0.0)
    assert gate.deactivate(5) == [Publish(ZERO, 5, None)]
    assert gate.deactivate(6) == []  # already inactive
    assert gate.on_odometry(10.01, 10 * NS + 10**7, STATE, 0.1) == []
    assert gate.on_watchdog(5.0, 0) == [] and gate.on_rate_tick(5.0, 5 * NS) == []
    gate.activate()
    assert commands(gate.on_odometry(10.02, 10 * NS + 2 * 10**7, STATE, 5.0))


def test_speed_limits_saturate_and_say_so():
    loop = TrackingLoop(make_controller('spatial'), limits=CommandLimits(0.05, 0.1))
    loop.add_reference(reference_at(10.0))
    output = loop.step(10.0, STATE)
    assert abs(output.command.omega) <= 0.05 and abs(output.command.v) <= 0.1
    assert output.saturated
    loop = TrackingLoop(make_controller('spatial'))
    loop.add_reference(reference_at(10.0))
    assert not loop.step(10.0, STATE).saturated


def test_buffer_offset_and_continuity():
    buffer = ReferenceBuffer(continuity=Continuity(0.1, 0.1, 0.5))
    for t in (1.0, 1.1, 1.2):
        step = (t - 1.0) * 1.5
        buffer.add(ReferenceSample(t, Pose(step, 0.0, 0.0), UnicycleInput(0.0, 1.5)))
    assert buffer.discontinuity is None
    assert buffer.offset(1.26) == pytest.approx(0.06)
    assert buffer.offset(0.9) == pytest.approx(-0.1)
    assert buffer.offset(1.14) == pytest.approx(0.04)
    assert buffer.offset(1.16) == pytest.approx(-0.04)
    buffer.add(ReferenceSample(1.3, Pose(9.0, 0.0, 0.0), UnicycleInput(0.0, 1.5)))
    assert buffer.discontinuity == pytest.approx((9.0 - 0.45, 0.0))
    assert len(buffer) == 1  # nothing older is kept: never interpolated across
    # samples further apart than the window (a pause) are not compared
    buffer.add(ReferenceSample(2.0, Pose(-5.0, 0.0, 0.0), UnicycleInput(0.0, 1.5)))
    assert len(buffer) == 2 and buffer.discontinuity == pytest.approx((8.55, 0.0))


def test_health_levels_and_values():
    health = TrackingHealth('spatial', 0.0)
    report = health.report(1.0, active=False, odometry_seen=False, odometry_stale=False)
    assert report.level is Level.WARN and report.message.startswith('inactive')
    loop = TrackingLoop(make_controller('spatial'), limits=CommandLimits(0.05, 0.1))
    loop.add_reference(reference_at(10.0))
    for _ in range(50):
        health.record(loop.step(10.0, STATE))
    report = health.report(2.0, active=True, odometry_seen=True, odometry_stale=False)
    assert report.level is Level.WARN and 'commands saturated (50 of 50)' in report.message
    assert report.values['command rate (Hz)'] == '50.0'
    assert report.values['controller'] == 'spatial'
    assert float(report.values['lyapunov L']) > 0.0
    health.record(None)
    report = health.report(3.0, active=True, odometry_seen=True, odometry_stale=True,
                           graph=GraphFacts(reference_publishers=2))
    assert report.level is Level.ERROR
    assert 'odometry stale' in report.message and '2 publishers on reference' in report.message
    assert report.values['lyapunov L'] == 'nan'  # nothing tracked in this period
    loop = TrackingLoop(make_controller('spatial'))
    loop.add_reference(reference_at(10.0))
    health.record(loop.step(10.0, STATE))
    report = health.report(4.0, active=True, odometry_seen=True, odometry_stale=False)
    assert (report.level, report.message) == (Level.OK, 'tracking')
