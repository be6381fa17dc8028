# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The node that commands a base: one command path, whatever feeds it the reference.

:class:`CommandingNode` is the managed (lifecycle) node both commanding
executables are: ``tracking_controller`` (the reference from a topic) and
``path_follower`` (the reference from a followed path). It wires one
:class:`~unicycle_tracking.core.loop.gate.CommandGate` -- where every
timing and safety rule lives (docs/safety.md) -- to the ROS side:

* ``odom`` (raw CDR, sensor-data QoS) checked and handed to the gate;
* the watchdog (steady clock), the fixed-rate timer (``rate_hz``) and the
  count of ``cmd_vel``'s publishers;
* the gate's events carried out: notices logged, commands published on
  ``cmd_vel`` (Twist or TwistStamped, CDR bytes) with the tracking errors,
  or held until ``cmd_vel`` is subscribed;
* a zero from the signal's thread (:meth:`emergency_stop`) and one at exit;
* live parameters checked as at configure and applied, or refused with the
  reason; ``/diagnostics`` at 1 Hz.

A subclass gives the parameters it declares, :meth:`setup` (what checked
values make: at least the loop's :class:`TrackingConfig` and loop, the same
at configure and live), and the reference's source (:meth:`configure_source`,
:meth:`reconfigure_source`, :meth:`watch`).
"""

from __future__ import annotations

import functools
import time
from typing import Any, Mapping, Protocol, Sequence

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.lifecycle import TransitionCallbackReturn

from unicycle_tracking.core.config.settings import Setting
from unicycle_tracking.core.control.limits import ZERO
from unicycle_tracking.core.geometry.se2 import UnicycleInput
from unicycle_tracking.core.loop.gate import (
    CommandGate, Event, HoldUntilSubscribed, Notice, Publish)
from unicycle_tracking.core.loop.health import GraphFacts, HealthReport, TrackingHealth
from unicycle_tracking.core.loop.loop_config import gate_config, TrackingConfig
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop, TrackingOutput
from unicycle_tracking.ros.cdr import (
    encode_pose_stamped, encode_twist_fields, encode_vector3_stamped, OdometryFields, stop_fields,
    TwistFields)
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.conversions import odometry_for_gate
from unicycle_tracking.ros.diagnostics import diagnostic_array, DIAGNOSTICS_TOPIC
from unicycle_tracking.ros.graph import matched_subscriptions, SubscriberWait
from unicycle_tracking.ros.intra_process import in_process, LocalTopics
from unicycle_tracking.ros.messages import ODOMETRY_QOS, per_step_depth
from unicycle_tracking.ros.parameters import live_update_callback, ParameterError, read_declared
from unicycle_tracking.ros.runner import ManagedLifecycleNode

WATCHDOG_PERIOD = 0.05  # s of wall time
DIAGNOSTICS_PERIOD = 1.0  # s of wall time
GRAPH_PERIOD = 5.0  # s of wall time between two counts of cmd_vel's publishers
ACK_TIMEOUT = 1.0  # s the last zero may wait at exit for the subscribers to acknowledge it


class Setup(Protocol):
    """What a commanding node's checked parameters make: at least the loop and its settings."""

    tracking: TrackingConfig
    loop: TrackingLoop


class CommandingNode(ManagedLifecycleNode):
    """Odometry in, commands out, through the gate; the reference source is the subclass's."""

    def __init__(self, name: str, settings: Sequence[Setting], polled: bool = False,
                 local: LocalTopics | None = None, **node_options: Any) -> None:
        """
        Declare ``settings`` (``polled``: no timers, a fleet calls the periodic methods).

        Those are :meth:`watchdog`, :meth:`publish_health` and
        :meth:`count_cmd_vel_publishers`. With ``local`` (a fleet) the
        messages go to and from the process's own nodes without DDS while
        nobody else subscribes (:mod:`unicycle_tracking.ros.intra_process`).
        """
        super().__init__(name, **node_options)
        self.settings, self.polled, self.local = tuple(settings), polled, local
        self.declare_settings(self.settings)
        self.values: dict[str, Any] = {}
        self.gate: CommandGate | None = None
        self.last_command: UnicycleInput = ZERO
        self.last_output: TrackingOutput | None = None  # of the last command (None: a stop)
        self.add_on_set_parameters_callback(
            live_update_callback(self.settings, self.values, self.apply_parameters))
        self.health = TrackingHealth('', time.monotonic())
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        if not polled:
            self.create_timer(DIAGNOSTICS_PERIOD, self.publish_health, clock=self.steady())

    # --- what a subclass gives --------------------------------------------
    def setup(self, values: Mapping[str, Any]) -> Setup:
        """Return what checked parameter values make; ValueError (one line) if they cannot run."""
        raise NotImplementedError

    def configure_source(self, made: Setup) -> None:
        """Create the reference's source (topics, servers) once the command path exists."""

    def reconfigure_source(self, made: Setup) -> None:
        """Take a live change in the reference's source."""

    def watch(self) -> None:
        """Look at the reference's source at every watchdog tick, before the gate's watchdog."""

    # --- lifecycle --------------------------------------------------------
    def configure(self) -> None:
        """Read and check every parameter; create the command path and the source (inactive)."""
        values = read_declared(self, self.settings)
        try:
            made = self.setup(values)
        except ValueError as error:
            raise ParameterError(str(error)) from None
        self.values.clear()
        self.values.update(values)
        self.tracking = made.tracking
        self.gate = CommandGate(made.loop, gate_config(made.tracking, self.sim_time()),
                                active=False)
        self.health = TrackingHealth(made.tracking.controller, time.monotonic())
        self.last_command, self.last_output = ZERO, None
        self.create_command_path(made.tracking)
        self.configure_source(made)

    def create_command_path(self, tracking: TrackingConfig) -> None:
        """Create cmd_vel, the tracking errors, odom and the timers."""
        depth = per_step_depth(self.sim_time())
        command_type = TwistStamped if tracking.stamped_cmd_vel else Twist
        self.cmd_publisher = self.create_publisher(command_type, 'cmd_vel', depth)
        self.commands = in_process(self.local, self.cmd_publisher, functools.partial(
            encode_twist_fields, frame_id=tracking.base_frame_id))
        self.subscribers = SubscriberWait(self.cmd_publisher,
                                          tracking.wait_for_cmd_vel_subscribers)
        self.hold = HoldUntilSubscribed()
        self.error_publisher = self.create_publisher(PoseStamped, 'tracking_error', depth)
        self.metrics_publisher = self.create_publisher(Vector3Stamped,
                                                       'tracking_error_metrics', depth)
        # already bytes: in process only a recorder takes them (a stack)
        self.errors = in_process(self.local, self.error_publisher, bytes)
        self.metrics = in_process(self.local, self.metrics_publisher, bytes)
        # raw: an rclpy Odometry object costs about 40 us to build, ros.cdr reads it in 4
        self.odom_subscription = self.create_subscription(Odometry, 'odom', self.on_odometry,
                                                          ODOMETRY_QOS, raw=True)
        if self.local is not None:
            self.local.subscribe(self.odom_subscription, self.on_odometry)
        self.entities = [self.cmd_publisher, self.error_publisher, self.metrics_publisher,
                         self.odom_subscription]
        if not self.polled:
            self.entities += [
                self.create_timer(WATCHDOG_PERIOD, self.watchdog, clock=self.steady()),
                self.create_timer(GRAPH_PERIOD, self.count_cmd_vel_publishers,
                                  clock=self.steady())]
        if tracking.rate_hz > 0.0:
            self.entities.append(self.create_timer(1.0 / tracking.rate_hz, self.on_rate_timer))

    def on_activate(self, state: object) -> TransitionCallbackReturn:
        """Start commanding from the next odometry."""
        self.gate.activate()
        return super().on_activate(state)

    def on_deactivate(self, state: object) -> TransitionCallbackReturn:
        """One zero command, then silence."""
        self.carry_out(self.gate.deactivate(clock_ns(self.get_clock())))
        return super().on_deactivate(state)

    def on_cleanup(self, state: object) -> TransitionCallbackReturn:
        """Destroy the topics and timers; forget the configuration."""
        self.forget()
        return super().on_cleanup(state)

    def on_shutdown(self, state: object) -> TransitionCallbackReturn:
        """Leave the robot stopped and end the process."""
        self.on_exit()
        self.forget()
        return super().on_shutdown(state)

    def forget(self) -> None:
        """Forget the configuration and the in-process subscriptions it made."""
        if self.local is not None:
            self.local.leave(self)
        self.gate = None

    def apply_parameters(self, values: dict[str, Any]) -> None:
        """Take a live parameter change, checked as at configure (raises ValueError to refuse)."""
        if self.gate is None:
            return  # checked one by one; configure reads them all
        made = self.setup(values)
        self.gate.loop.reconfigure(made.loop)
        self.gate.config = gate_config(made.tracking, self.sim_time())
        self.health.controller = made.tracking.controller
        self.tracking = made.tracking
        self.reconfigure_source(made)

    def sim_time(self) -> bool:
        """Return True when the node runs on /clock (use_sim_time)."""
        return bool(self.get_parameter('use_sim_time').value)

    @staticmethod
    def steady() -> Clock:
        """Return a steady clock: for the timers that must run whatever /clock does."""
        return Clock(clock_type=ClockType.STEADY_TIME)

    # --- input ------------------------------------------------------------
    def on_odometry(self, data: bytes | OdometryFields) -> None:
        """Hand an odometry message (raw, decoded by ros.cdr; or its fields) to the gate."""
        if self.gate is None:
            return
        odometry = odometry_for_gate(self, data, self.tracking.odom_frame_id,
                                     self.tracking.base_frame_id)
        if odometry is not None:
            self.carry_out(self.gate.on_odometry(*odometry, time.monotonic(),
                                                 clock_ns(self.get_clock())))

    def on_rate_timer(self) -> None:
        """Fixed-rate mode (``rate_hz``): command from the latest odometry."""
        if self.gate is not None:
            self.carry_out(self.gate.on_rate_tick(time.monotonic(), clock_ns(self.get_clock())))

    def watchdog(self) -> None:
        """Once configured: look at the source, release a held answer, run the gate's watchdog."""
        if self.gate is None:
            return
        self.watch()
        for held in self.hold.release(self.subscribers.check()):
            self.send(held)
        self.carry_out(self.gate.on_watchdog(time.monotonic(), clock_ns(self.get_clock())))

    # --- output -----------------------------------------------------------
    def carry_out(self, events: list[Event]) -> None:
        """Carry out the gate's events: log notices; send commands, or hold until subscribed."""
        for event in events:
            if isinstance(event, Notice):
                self.get_logger().warn(event.text)
            else:
                for publish in self.hold.offer(event, self.subscribers.check()):
                    self.send(publish)

    def send(self, event: Publish) -> None:
        """Publish a command and its tracking errors; record it for the diagnostics."""
        self.last_command, self.last_output = event.command, event.output
        self.commands.publish(TwistFields.of(
            event.command, event.stamp_ns if self.tracking.stamped_cmd_vel else None))
        self.health.record(event.output)
        if (event.output is not None and event.output.status is Status.OK
                and self.tracking.publish_tracking_error):
            self.publish_errors(event.output, event.stamp_ns)

    def publish_errors(self, output: TrackingOutput, stamp_ns: int) -> None:
        """
        Publish the spatial error and L, |p - p_d|, theta - theta_d, to whoever listens.

        Nothing is built for a topic nobody subscribes to (a fleet's robots
        unobserved): with volatile QoS a subscriber that comes later gets
        only later messages either way.
        """
        frame = self.tracking.odom_frame_id
        if matched_subscriptions(self.error_publisher):
            self.errors.publish(encode_pose_stamped(output.spatial_error, stamp_ns, frame))
        if matched_subscriptions(self.metrics_publisher):
            self.metrics.publish(encode_vector3_stamped(
                (output.lyapunov, output.position_error, output.heading_error), stamp_ns, frame))

    def count_cmd_vel_publishers(self) -> None:
        """Count the publishers on cmd_vel (ours included) from the ROS graph, once configured."""
        if self.gate is not None:
            self.gate.cmd_vel_publishers = self.count_publishers(self.cmd_publisher.topic_name)

    def graph_facts(self) -> GraphFacts:
        """Return what the ROS graph says around the node (the gate's counts)."""
        return GraphFacts(self.gate.reference_publishers, self.gate.cmd_vel_publishers)

    def health_report(self) -> HealthReport:
        """Return the health of the last period (what /diagnostics publishes)."""
        wall, gate = time.monotonic(), self.gate
        if gate is None:
            return self.health.report(wall, active=False, odometry_seen=False,
                                      odometry_stale=False)
        return self.health.report(
            wall, active=gate.active, odometry_seen=gate.latest is not None,
            odometry_stale=gate.active and gate.odometry_stale(
                wall, self.get_clock().now().nanoseconds),
            graph=self.graph_facts(), released=gate.released(), loop=gate.loop)

    def publish_health(self) -> None:
        """Publish /diagnostics: the health of the last period."""
        self.diagnostics_publisher.publish(diagnostic_array(
            self, 'tracking', self.health_report()))

    def emergency_stop(self) -> None:
        """Publish a zero command from the signal's thread: the process ends at once."""
        if self.gate is not None and self.gate.active:
            self.commands.publish_on_dds(stop_fields(self.tracking.stamped_cmd_vel))

    def on_exit(self) -> None:
        """Leave the robot stopped (when this node was commanding it); hear no more."""
        if self.gate is not None and self.gate.active:
            self.carry_out(self.gate.stop(clock_ns(self.get_clock())))
            # the zero must reach the base before the process (and its writer) is gone
            self.cmd_publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))
        if self.local is not None:
            self.local.leave(self)
