# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
What the two simulated bases (unicycle_simulator, physics_base) share: their time and topics.

:class:`SimulatedBaseConfig` holds the settings of a simulated base's time
mode, odometry topic and command type, and :func:`start_clock` makes the
clock of that mode (:mod:`unicycle_tracking.core.sim.sim_clock`) with the
timer that drives it: lockstep (re-send an unanswered instant), simulated
time (advance one step a tick at ``real_time_factor``) or real time.

:class:`SimulatedBaseNode` is the node both bases are: the time modes it
refuses, the ``odom``, ``ground_truth``, ``cmd_vel`` and ``/clock`` topics,
an instant published (the clock, the odometry and the ground truth), a
command read and, in lockstep, taken only as the answer to the instant sent,
that instant re-sent while unanswered, and the acknowledgements awaited at
exit. A subclass gives the motion: its model's odometry, ground truth and
commands, and how simulated and real time step it.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Callable

from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.subscription import Subscription
from rosgraph_msgs.msg import Clock as ClockMsg

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.sim.sim_clock import LockstepClock, RealTimeClock, SimulatedClock
from unicycle_tracking.ros.cdr import (
    encode_clock, encode_odometry_fields, OdometryFields, TwistFields)
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.conversions import BadMessage, command_from, report_dropped
from unicycle_tracking.ros.graph import matched_subscriptions, SubscriberWait, SubscriberWaitConfig
from unicycle_tracking.ros.intra_process import EncodingPublisher, in_process, LocalTopics
from unicycle_tracking.ros.messages import ODOMETRY_QOS, per_step_depth
from unicycle_tracking.ros.parameters import declare, ParameterError
from unicycle_tracking.ros.runner import ManagedNode

ACK_TIMEOUT = 2.0  # s to wait at exit for subscribers to acknowledge the last messages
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


class SimulatedBaseNode(ManagedNode):
    """
    A simulated base on its topics, in its time mode; the subclass gives the motion.

    The subclass builds its model, then calls :meth:`create_base_topics` and
    :meth:`start_time`. It gives :meth:`odometry` and :meth:`ground_truth`
    (of the current instant), :meth:`hold_command`,
    :meth:`step_to_next_odometry` (what a lockstep answer steps), and the
    timers' :meth:`advance` (simulated time) and :meth:`tick_real_time`.
    The odometry is stamped ``odometry_delay_ns`` before the instant it is
    published at: with the time it describes, as a ROS driver stamps it (a
    simulated clock starts that late, so that the first stamp is 0).
    """

    config: SimulatedBaseConfig
    clock: SimClock
    odometry_delay_ns = 0

    def __init__(self, name: str, config_type: type[SimulatedBaseConfig], role: str) -> None:
        """Declare ``config_type``'s parameters; refuse the time modes the ``role`` cannot run."""
        super().__init__(name)
        p = self.config = declare(self, config_type)
        if p.lockstep and not p.publish_clock:
            raise ParameterError("parameter 'lockstep': got True, allowed: only with "
                                 'publish_clock: true')
        if self.get_parameter('use_sim_time').value:
            raise ParameterError("parameter 'use_sim_time': got True, allowed: false (the "
                                 f'{role} is the clock; set publish_clock instead)')

    def create_base_topics(self, local: LocalTopics | None) -> Subscription:
        """
        Create ``odom`` and ``ground_truth`` and subscribe ``cmd_vel``; return that subscription.

        With ``local`` the odometry and ground truth go to the process's own
        subscribers without DDS while nobody else subscribes.
        """
        p = self.config
        depth = per_step_depth(p.publish_clock)
        odom_publisher = self.create_publisher(
            Odometry, 'odom', ODOMETRY_QOS if p.best_effort_odometry else depth)
        self.odom_publisher = in_process(local, odom_publisher, encode_odometry_fields)
        self.truth_publisher = in_process(local, self.create_publisher(
            Odometry, 'ground_truth', depth), encode_odometry_fields)
        self.subscribers = SubscriberWait(odom_publisher, p.wait_for_subscribers)
        command_type = TwistStamped if p.stamped_cmd_vel else Twist
        return self.create_subscription(command_type, 'cmd_vel', self.on_command, 10, raw=True)

    def start_time(self, step_ns: int, period: float, odometry_delay_ns: int = 0) -> None:
        """
        Start the clock of the time mode and its timer (:func:`start_clock`).

        ``step_ns`` and ``period`` are one clock step; the odometry is
        stamped ``odometry_delay_ns`` late. In simulated time create
        ``/clock`` and publish the first instant if the subscribers are there.
        """
        p = self.config
        self.odometry_delay_ns = odometry_delay_ns
        self.clock = start_clock(self, p, step_ns, period, self.advance,
                                 self.resend_if_unanswered, self.tick_real_time,
                                 odometry_delay_ns)
        if p.publish_clock:
            self.clock_publisher = self.create_publisher(
                ClockMsg, '/clock', per_step_depth(p.publish_clock))
            if self.subscribers.check():
                self.publish_state()

    # --- what the subclass gives ------------------------------------------
    def odometry(self) -> tuple[Pose, UnicycleInput]:
        """Return the pose and body twist the base reports at this instant."""
        raise NotImplementedError

    def ground_truth(self) -> tuple[Pose, UnicycleInput]:
        """Return the true pose and body twist at this instant."""
        raise NotImplementedError

    def hold_command(self, command: UnicycleInput) -> None:
        """Hold ``command`` from now on."""
        raise NotImplementedError

    def step_to_next_odometry(self) -> None:
        """Lockstep: step to the next odometry instant and publish it (an answer came)."""
        raise NotImplementedError

    def advance(self) -> None:
        """Step once in simulated time and publish what is due (the timer's tick)."""
        raise NotImplementedError

    def tick_real_time(self) -> None:
        """Real time: step over the wall time since the last tick and publish what is due."""
        raise NotImplementedError

    # --- time -------------------------------------------------------------
    def now_ns(self) -> int:
        """Return the simulated time, or the wall-clock ROS time in real-time mode."""
        return self.clock.now_ns if self.clock.simulated else clock_ns(self.get_clock())

    def publish_state(self) -> None:
        """Publish /clock (simulated time) and the odometry and ground truth of this instant."""
        stamp = self.now_ns()
        if self.clock.simulated:
            self.clock_publisher.publish(encode_clock(stamp))  # raw: no message objects
            self.finished = self.clock.ends_run  # lockstep: once answered (on_command)
        self.clock.sent(time.monotonic())
        frame, child = self.config.frame_id, self.config.child_frame_id
        pose, twist = self.odometry()
        self.send(self.odom_publisher, OdometryFields.from_planar(
            stamp - self.odometry_delay_ns, frame, child, pose, twist))
        if matched_subscriptions(self.truth_publisher.publisher):  # volatile: unheard, not missed
            pose, twist = self.ground_truth()
            self.send(self.truth_publisher,
                      OdometryFields.from_planar(stamp, frame, child, pose, twist))

    def send(self, publisher: EncodingPublisher, fields: OdometryFields) -> None:
        """Publish ``fields`` on ``publisher`` now."""
        publisher.publish(fields)

    def resend_if_unanswered(self) -> None:
        """Lockstep: re-send the current instant when nobody answered it (or send it first)."""
        if self.finished:
            return  # the run ended (its last instant, or a problem): nothing more to send
        if self.subscribers.check() and self.clock.resend_due(time.monotonic()):
            if self.clock.finished:
                self.finished = True  # the last instant went unanswered: end anyway
            else:
                self.publish_state()

    # --- commands ---------------------------------------------------------
    def on_command(self, data: bytes | TwistFields) -> None:
        """Hold a new command (raw or in process); in lockstep, step if it answers the instant."""
        try:
            command, stamp = command_from(data, self.config.stamped_cmd_vel)
        except BadMessage as error:
            report_dropped(self, 'cmd_vel', error)
            return
        if not self.clock.lockstep:
            self.hold_command(command)
        elif self.answers_instant(stamp):
            self.hold_command(command)
            self.step_to_next_odometry()

    def answers_instant(self, stamp: int | None) -> bool:
        """
        Lockstep: return True when a command stamped ``stamp`` answers the instant sent.

        ``stamp`` is that of the odometry it answers (None: a plain Twist,
        the first after the instant went out). The answer to the last
        instant ends the run instead.
        """
        answered = None if stamp is None else stamp + self.odometry_delay_ns
        if not self.subscribers.ready or not self.clock.answers(answered):
            return False  # nothing sent yet, or it answers another instant
        if self.clock.finished:
            self.finished = True  # the answer to the last instant: done
            return False
        return True

    def on_exit(self) -> None:
        """Let reliable subscribers (a recorder) acknowledge the last odometry and clock."""
        publishers = [self.odom_publisher.publisher]
        if self.config.publish_clock:
            publishers.append(self.clock_publisher)
        for publisher in publishers:
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))
