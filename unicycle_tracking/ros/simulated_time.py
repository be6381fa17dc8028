# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
What the two simulated bases (unicycle_simulator, physics_base) share: their time and topics.

:class:`SimulatedBaseConfig` holds the settings of a simulated base's time
mode, odometry topic and command type, and :func:`start_clock` makes the
clock of that mode (:mod:`unicycle_tracking.core.sim.sim_clock`) with the
timer that drives it: lockstep (re-send an unanswered instant), simulated
time (advance one step a tick at ``real_time_factor``) or real time.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Callable

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting
from unicycle_tracking.core.sim.sim_clock import LockstepClock, RealTimeClock, SimulatedClock
from unicycle_tracking.ros.graph import SubscriberWaitConfig

RESEND_AFTER = 1.0  # s of wall time without an answer in lockstep
RESEND_CHECK = 0.1  # s between checks for an unanswered instant

SimClock = LockstepClock | SimulatedClock | RealTimeClock


@dataclass(frozen=True)
class SimulatedBaseConfig(SubscriberWaitConfig):
    """The time mode, odometry and command settings of a simulated base."""

    best_effort_odometry: bool = setting(
        False, 'publish odom best effort (sensor-data QoS), as many drivers do',
        validation.boolean)
    publish_clock: bool = setting(False, 'own /clock (simulated time)', validation.boolean)
    lockstep: bool = setting(
        False, 'advance /clock only once the controller answered', validation.boolean)
    real_time_factor: float = setting(
        1.0, 'simulated seconds per wall second (not lockstep)',
        validation.bounded(0.0, 1000.0, low_open=True))
    stamped_cmd_vel: bool = setting(False, 'cmd_vel is TwistStamped', validation.boolean)
    frame_id: str = setting('odom', 'odometry frame', validation.text)
    child_frame_id: str = setting('base_link', 'robot body frame', validation.text)
    duration: float = setting(
        0.0, 'exit after this much simulated time (s), 0 = run on', validation.bounded(0.0, 1e7))


def start_clock(node: Node, config: SimulatedBaseConfig, step_ns: int, period: float,
                advance: Callable[[], None], resend: Callable[[], None],
                tick_real_time: Callable[[], None], start_ns: int = 0) -> SimClock:
    """
    Return the clock of ``config``'s time mode, its timer started on ``node``.

    ``step_ns`` is one simulated step, ``period`` the same in seconds (the
    real-time grid); lockstep calls ``resend`` every RESEND_CHECK s of wall
    time, simulated time ``advance`` every ``period / real_time_factor``,
    real time ``tick_real_time`` every ``period`` of ROS time. A simulated
    clock starts at ``start_ns``.
    """
    steady = Clock(clock_type=ClockType.STEADY_TIME)
    duration_ns = round(config.duration * 1e9)
    if config.lockstep:
        node.create_timer(RESEND_CHECK, resend, clock=steady)
        return LockstepClock(step_ns, duration_ns, RESEND_AFTER, start_ns)
    if config.publish_clock:
        node.create_timer(period / config.real_time_factor, advance, clock=steady)
        return SimulatedClock(step_ns, duration_ns, start_ns)
    node.create_timer(period, tick_real_time)
    return RealTimeClock(time.monotonic(), period)
