# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The controller's safety after stops, gaps and a base that misbehaves, without ROS.

Each case drives the gate (core.gate) as the node does, on a reference
ellipse and a kinematic base, with limits as a robot's configuration sets
them; the bounds asserted are the limits themselves (plus rounding) or
what the case's own numbers give.
"""

import math

import numpy as np
import pytest

from unicycle_tracking.core.control.base_compensation import BaseCompensation
from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.limits import CommandLimits, ZERO
from unicycle_tracking.core.control.mismatch import MIN_SCALE
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.gate import CommandGate, GateConfig, Notice, Publish
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop
from unicycle_tracking.core.trajectory.references import Ellipse

NS = 1_000_000_000
DT = 0.02  # s: 50 Hz odometry
LIMITS = CommandLimits(max_angular_acceleration=0.5, max_linear_acceleration=0.2)
REFERENCE = Ellipse((1.0, 1.5), 0.3)


def sample(t):
    pose, u = REFERENCE.pose(t), REFERENCE.control_input(t)
    return ReferenceSample(t, Pose(*(float(c) for c in pose)),
                           UnicycleInput(float(u.omega), float(u.v)))


class Bench:
    """A gate on a kinematic base; wall time is the odometry time (a real-time run)."""

    def __init__(self, limits=LIMITS, mismatch=None, controller='spatial'):
        loop = TrackingLoop(make_controller(controller), feedforward='discrete', limits=limits,
                            mismatch=mismatch)
        self.gate = CommandGate(loop, GateConfig(odom_timeout=0.5))
        self.state = se2.plus(REFERENCE.pose(0.0), (0.2, -0.3, 0.2))
        self.t = 0.0
        self.sent: list[tuple[float, UnicycleInput]] = []  # every command the base got
        self.notices: list[str] = []

    def take(self, events, t):
        for event in events:
            if isinstance(event, Publish):
                self.sent.append((t, event.command))
            elif isinstance(event, Notice):
                self.notices.append(event.text)

    def command(self):
        return self.sent[-1][1] if self.sent else ZERO

    def run(self, seconds, odometry=True, move=True, active=True):
        """Advance: the base moves under the last command; odometry (or none) every DT."""
        for _ in range(int(round(seconds / DT))):
            self.t += DT
            if move:
                u = self.command()
                self.state = se2.plus(self.state, (DT * u.omega, DT * u.v, 0.0))
            for t in (self.t, self.t + DT):
                self.take(self.gate.on_reference(sample(t), self.t), self.t)
            if odometry and active:
                self.take(self.gate.on_odometry(self.t, round(self.t * NS), self.state,
                                                self.t), self.t)
            self.take(self.gate.on_watchdog(self.t, round(self.t * NS)), self.t)

    def steps(self):
        """Return the largest change of v and of Omega between consecutive commands sent."""
        commands = [u for _, u in self.sent]
        dv = max(abs(b.v - a.v) for a, b in zip(commands, commands[1:]))
        dw = max(abs(b.omega - a.omega) for a, b in zip(commands, commands[1:]))
        return dv, dw


def test_after_a_watchdog_stop_the_commands_ramp_from_the_zero_sent():
    bench = Bench()
    bench.run(10.0)
    assert bench.command().v > 0.3  # moving
    bench.run(1.5, odometry=False)  # odometry lost: watchdog zeros
    assert bench.command() == ZERO
    bench.run(3.0)
    dv, dw = bench.steps()
    # each command moves from the previous one sent by at most the acceleration x one
    # step; a zero after a stop is never rate limited (it is the stop)
    limit_v, limit_w = 0.2 * DT + 1e-12, 0.5 * DT + 1e-12
    commands = [u for _, u in bench.sent]
    for a, b in zip(commands, commands[1:]):
        if b != ZERO:
            assert abs(b.v - a.v) <= limit_v and abs(b.omega - a.omega) <= limit_w, (a, b)


@pytest.mark.parametrize('pause', [2.0, 0.05])
def test_after_deactivate_and_activate_the_commands_ramp_from_the_zero_sent(pause):
    bench = Bench()
    bench.run(10.0)
    for _ in range(5 if pause > 1.0 else 60):
        bench.take(bench.gate.deactivate(round(bench.t * NS)), bench.t)
        bench.run(pause, active=False)
        bench.gate.activate()
        bench.run(0.1)
    commands = [u for _, u in bench.sent]
    for a, b in zip(commands, commands[1:]):
        if b != ZERO:
            assert abs(b.v - a.v) <= 0.2 * DT + 1e-12, (a, b)
            assert abs(b.omega - a.omega) <= 0.5 * DT + 1e-12, (a, b)


def test_a_law_output_beyond_any_wheeled_robot_is_a_zero_limits_or_not():
    loop = TrackingLoop(make_controller('spatial'))
    loop.add_reference(ReferenceSample(0.0, Pose(0.0, 0.0, 0.0), UnicycleInput(0.0, 0.0)))
    # a robot 1 km from its reference: the law asks for far more than 100 m/s
    out = loop.step(0.0, Pose(1000.0, -900.0, 3.0))
    assert out.status is Status.IMPLAUSIBLE_COMMAND and out.command == ZERO


def test_odometry_running_backwards_never_gets_an_implausible_command():
    """A base whose odometry moves against its commands: the law diverges, the commands don't."""
    bench = Bench(limits=CommandLimits())
    for _ in range(int(60.0 / DT)):
        bench.t += DT
        u = bench.command()
        bench.state = se2.plus(bench.state, (-DT * u.omega, -DT * u.v, 0.0))
        for t in (bench.t, bench.t + DT):
            bench.take(bench.gate.on_reference(sample(t), bench.t), bench.t)
        bench.take(bench.gate.on_odometry(bench.t, round(bench.t * NS), bench.state, bench.t),
                   bench.t)
    assert all(abs(u.v) <= 100.0 and abs(u.omega) <= 100.0 for _, u in bench.sent)


def estimated(bench):
    return bench.gate.loop.mismatch.scale


@pytest.mark.parametrize('gap', ['deactivate', 'odometry'])
def test_compensation_after_a_pause_or_an_odometry_gap_is_what_it_was(gap):
    bench = Bench(mismatch=BaseCompensation(1.0, 3.0))
    bench.run(20.0)
    before = estimated(bench)
    commands_before = max(abs(u.v) for _, u in bench.sent[-200:])
    if gap == 'deactivate':
        bench.take(bench.gate.deactivate(round(bench.t * NS)), bench.t)
        bench.run(5.0, active=False)
        bench.gate.activate()
    else:
        bench.run(4.0, odometry=False)
    bench.run(2.0)
    # an exact base: the estimate stays neutral through the pause (rounding of the windows)
    assert estimated(bench) == pytest.approx(before, abs=1e-6)
    assert max(abs(u.v) for _, u in bench.sent[-100:]) <= max(commands_before, 0.6)


def test_a_robot_stuck_against_a_wall_is_a_fault_not_a_scale():
    bench = Bench(mismatch=BaseCompensation(1.0, 3.0), limits=CommandLimits())
    bench.run(10.0)
    before = estimated(bench)
    bench.run(20.0, move=False)  # stuck: odometry stands still whatever it is sent
    # only the windows that straddle the moment it got stuck still measure a ratio
    # >= MIN_SCALE (the share of the window it moved); they lasted (1 - MIN_SCALE) of a
    # window, each folded in with gain dt / time_constant: at most
    # (1 - MIN_SCALE)^2 window / (2 time_constant) of drift, then nothing is learned
    drift = (1.0 - MIN_SCALE) ** 2 * 1.0 / (2.0 * 3.0)
    assert estimated(bench).omega >= before.omega * (1.0 - drift) - 1e-3
    assert estimated(bench).v >= before.v * (1.0 - drift) - 1e-3
    late = estimated(bench)
    bench.run(5.0, move=False)
    assert estimated(bench) == late
    assert bench.gate.loop.mismatch.fault is not None
    assert any('does not follow its commands' in text for text in bench.notices)
    bench.run(10.0)  # free again: the fault clears
    assert bench.gate.loop.mismatch.fault is None


def test_the_auto_origin_search_is_bounded():
    import numpy as np
    from unicycle_tracking.core.control.error_origin import auto_error_origin, MAX_LAP_POSES
    t = np.linspace(0.0, 10.0, 401)
    for radius in (1e5, 30.0):  # a lap 200 km across, then 60 m
        lap = Pose(radius * np.cos(t / 10 * 2 * np.pi), radius * np.sin(t / 10 * 2 * np.pi),
                   t / 10 * 2 * np.pi + np.pi / 2)
        with pytest.raises(ValueError, match='across'):
            auto_error_origin(t, lap)
    many = np.linspace(0.0, 10.0, MAX_LAP_POSES + 1)
    with pytest.raises(ValueError, match='poses'):
        auto_error_origin(many, Pose(np.cos(many), np.sin(many), many))
    small = Pose(np.cos(t / 10 * 2 * np.pi), np.sin(t / 10 * 2 * np.pi),
                 t / 10 * 2 * np.pi + np.pi / 2)
    with pytest.raises(ValueError, match='cancelled'):
        auto_error_origin(t, small, cancelled=lambda: True)


def test_an_auto_origin_holds_only_while_the_reference_is_on_its_lap():
    import numpy as np
    from unicycle_tracking.core.control.error_origin import AutoOrigin
    rule = AutoOrigin(radius=10.0)
    angles = np.linspace(0.0, 2 * np.pi, 401)
    lap = np.column_stack((np.cos(angles), np.sin(angles)))
    rule.choose((0.2, 0.1), lap, 'chosen')
    assert rule.update(Pose(1.0, 0.0, 0.0)) == (0.2, 0.1)
    # a reference 42 m away is not the one the lap describes: follow it
    assert rule.update(Pose(42.0, 0.0, 0.0)) == (42.0, 0.0)
    assert rule.chosen is None and 'left the lap' in rule.outcome


def test_the_goal_checker_wants_the_reference_there_and_the_robot_within_both_tolerances():
    from unicycle_tracking.core.loop.goal_checks import GoalChecker
    checker = GoalChecker(0.25, 0.25)
    goal = Pose(4.0, 2.0, 0.0)
    assert checker.reached(Pose(4.2, 2.1, 0.2), goal, True)
    assert not checker.reached(Pose(4.2, 2.1, 0.2), goal, False)  # the reference is not there
    assert not checker.reached(Pose(4.3, 2.0, 0.0), goal, True)
    assert not checker.reached(Pose(4.0, 2.0, 0.3), goal, True)


def test_the_progress_checker_counts_all_but_the_plans_own_turns_in_place():
    """A reference waiting for a held robot, or arrived before it, is the robot's time."""
    from unicycle_tracking.core.loop.goal_checks import ProgressChecker
    checker = ProgressChecker(radius=0.5, allowance=10.0)
    stuck = Pose(1.0, 1.0, 0.0)
    for k in range(200):  # 20 s of turning in place, as the plan asks: no blame
        assert checker.progressing(k * 0.1, stuck, excused=True)
    # each interval counts unless excused at its end: 9.9 s of it, then 10.2 s
    assert all(checker.progressing(19.9 + k * 0.1, stuck) for k in range(1, 100))
    assert not checker.progressing(19.9 + 102 * 0.1, stuck)
    checker.reset()
    assert checker.progressing(40.0, Pose(2.0, 1.0, 0.0))  # moved: progress


def test_cmd_vel_is_released_after_a_few_zeros_once_the_reference_is_gone():
    loop = TrackingLoop(make_controller('spatial'), feedforward='continuous')
    gate = CommandGate(loop, GateConfig(odom_timeout=0.5, idle_zeros=3))
    sent = []
    for k in range(100):
        t = k * DT
        if k < 50:
            gate.on_reference(sample(t), t)
        events = gate.on_odometry(t, round(t * NS), sample(t).pose, t)
        for event in events + gate.on_watchdog(t, round(t * NS)):
            if isinstance(event, Publish):
                sent.append((k, event.command))
    # the reference goes stale reference_timeout after its last sample (the law goes on
    # with it propagated until then): then three zeros, then silence
    last_law = max(i for i, (_, u) in enumerate(sent) if u != ZERO)
    assert [u for _, u in sent[last_law + 1:]] == [ZERO] * 3
    assert sent[-1][0] < 99
    # and it comes back with the reference
    gate.on_reference(sample(2.0), 2.0)
    back = gate.on_odometry(2.0, 2 * NS, sample(2.0).pose, 2.0)
    assert any(isinstance(e, Publish) for e in back)


def test_odometry_stamps_with_jitter_are_dropped_when_late_not_a_reset():
    """1 kHz odometry stamped with 0.3 ms of jitter: a late one is dropped, nothing resets."""
    rng = np.random.default_rng(7)
    step = 0.001
    loop = TrackingLoop(make_controller('spatial'), feedforward='discrete', limits=LIMITS,
                        mismatch=BaseCompensation(1.0, 3.0))
    gate = CommandGate(loop, GateConfig(odom_timeout=0.5))
    state, events, late = REFERENCE.pose(0.0), [], 0
    newest = -math.inf
    for k in range(3000):
        t = 1.0 + k * step + rng.normal(0.0, 0.0003)
        late += t < newest
        newest = max(newest, t)
        gate.on_reference(sample(1.0 + (k + 20) * step), t)
        events += gate.on_odometry(t, round(t * NS), state, t)
    published = [e for e in events if isinstance(e, Publish)]
    texts = {e.text for e in events if isinstance(e, Notice)}
    assert late > 10  # the case happens: some stamps are older than the one before
    assert len(published) == 3000 - late  # one command per odometry in order
    assert all(p.output.status is Status.OK for p in published[1:])
    assert not any('reset' in text for text in texts)
    assert any('dropped' in text for text in texts)


def test_the_loop_on_its_own_forgets_a_stamp_from_the_future_once_time_goes_back():
    """Without the gate: odometry at 1e9 s, then the real clock; afterwards as a fresh loop."""
    def make():
        return TrackingLoop(make_controller('spatial'), feedforward='discrete', limits=LIMITS,
                            mismatch=BaseCompensation(1.0, 3.0, delay=0.1))

    jumped, fresh = make(), make()
    jumped.add_reference(sample(0.0))
    jumped.step(1e9, REFERENCE.pose(0.0))
    state = se2.plus(REFERENCE.pose(0.0), (0.2, -0.3, 0.2))
    for k in range(200):
        t = k * DT
        for loop in (jumped, fresh):
            loop.add_reference(sample(t))
            loop.add_reference(sample(t + DT))
        out, expected = jumped.step(t, state), fresh.step(t, state)
        assert out == expected, k
        state = se2.plus(state, (DT * out.command.omega, DT * out.command.v, 0.0))


@pytest.mark.parametrize('bad', [math.nan, math.inf])
def test_a_reference_sample_that_is_not_finite_is_refused_with_a_reason(bad):
    loop = TrackingLoop(make_controller('spatial'))
    with pytest.raises(ValueError, match='not finite'):
        loop.add_reference(ReferenceSample(0.0, REFERENCE.pose(0.0), UnicycleInput(bad, 0.2)))
    assert loop.references.latest is None
