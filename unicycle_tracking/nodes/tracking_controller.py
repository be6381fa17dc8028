# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
tracking_controller: the trajectory-tracking controller, safe to put on cmd_vel.

Subscribes ``odom`` and ``reference`` (nav_msgs/Odometry); publishes
``cmd_vel`` (geometry_msgs/Twist, or TwistStamped stamped with the odometry's
stamp when ``stamped_cmd_vel``), one command per odometry message (or at
``rate_hz`` from the latest odometry), with the reference taken at the
odometry's stamp (exact sample, SE(2) interpolation, or propagation).

Diagnostics (stamped like the odometry): ``tracking_error``
(geometry_msgs/PoseStamped, the spatial error E = X X_d^-1 as a pose) and
``tracking_error_metrics`` (geometry_msgs/Vector3Stamped: x = Lyapunov value
L(E), y = position error |p - p_d| in m, z = heading error theta - theta_d in rad).

Safety: never a non-finite command. Odometry that stops for ``odom_timeout``
(wall time): zero velocity at 20 Hz and a throttled warning until it
returns; before the first odometry nothing is published (a base that was never
commanded is standing still). Reference missing or older than
``reference_timeout`` at an odometry stamp: a zero command for that odometry.
Messages with NaN/Inf, a zero quaternion or an unexpected frame_id: dropped
with a throttled error. Time going backwards: state reset. SIGINT/SIGTERM:
a zero command, then exit 0. Gains, limits and the controller itself can be
changed live with ``ros2 param set``; an invalid value is refused with its
reason and the old one stays.

With ``wait_for_reference`` an odometry message newer than the newest
reference waits for the reference to catch up, so lockstep runs use the exact
reference sample: at most ``reference_wait`` of wall time once a reference has
been seen, and until the first one arrives (a lockstep start).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from typing import Any

from geometry_msgs.msg import PoseStamped, Twist, TwistStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.qos import qos_profile_sensor_data

from unicycle_tracking.core import validation
from unicycle_tracking.core.controllers import CONTROLLERS, make_controller
from unicycle_tracking.core.feedforward import FEEDFORWARD_MODES
from unicycle_tracking.core.limits import CommandLimits, from_parameter, ZERO
from unicycle_tracking.core.se2 import Pose, UnicycleInput
from unicycle_tracking.core.tracking import Status, TrackingLoop, TrackingOutput
from unicycle_tracking.ros.conversions import (
    BadMessage, pose_stamped_msg, read_odometry, read_reference, to_nanoseconds, to_stamp,
    twist_msg, twist_stamped_msg)
from unicycle_tracking.ros.parameters import (
    declare, live_update_callback, ParameterError, ParameterSpec)
from unicycle_tracking.ros.runner import ManagedNode, run

THROTTLE = 2.0  # s between repeats of the same complaint
WATCHDOG_PERIOD = 0.05  # s of wall time


def _gain_specs() -> list[ParameterSpec]:
    """One live parameter per gain of every registered controller, ``<name>.<gain>``."""
    specs = []
    for name, cls in sorted(CONTROLLERS.items()):
        for field in dataclasses.fields(cls):
            if 'above' in field.metadata:
                above = field.metadata['above']
                specs.append(ParameterSpec(
                    f'{name}.{field.name}', field.default, field.metadata['description'],
                    validation.positive if above == 0.0 else validation.finite, live=True))
    return specs


SPECS = (
    ParameterSpec('controller', 'spatial', 'the tracking law',
                  validation.one_of(tuple(sorted(CONTROLLERS))), live=True),
    *_gain_specs(),
    ParameterSpec('feedforward', 'continuous', 'u_d(t), or the held twist between samples '
                  '(needs reference samples ahead: reference_publisher lookahead)',
                  validation.one_of(FEEDFORWARD_MODES), live=True),
    ParameterSpec('error_origin', [0.0, 0.0], 'origin [x, y] (m) of the frame of the spatial '
                  'error (spatial controller)', validation.finite_array(2), live=True),
    ParameterSpec('max_linear_speed', 0.0, '|v| saturation (m/s), 0 = none',
                  validation.non_negative, live=True),
    ParameterSpec('max_angular_speed', 0.0, '|Omega| saturation (rad/s), 0 = none',
                  validation.non_negative, live=True),
    ParameterSpec('odom_timeout', 0.5, 'odometry older than this (s, wall) stops the robot',
                  validation.positive, live=True),
    ParameterSpec('reference_timeout', 0.5, 'reference older than the odometry by this (s) '
                  'stops the robot', validation.positive, live=True),
    ParameterSpec('stamped_cmd_vel', False, 'publish TwistStamped (Jazzy diff_drive_controller)',
                  validation.boolean),
    ParameterSpec('odom_frame_id', 'odom', 'expected frame_id of odometry and reference',
                  validation.text),
    ParameterSpec('base_frame_id', 'base_link', 'expected child_frame_id of odometry',
                  validation.text),
    ParameterSpec('rate_hz', 0.0, 'command rate (Hz); 0 = one command per odometry message',
                  validation.non_negative),
    ParameterSpec('wait_for_reference', False, 'hold odometry until the reference reaches its '
                  'stamp (lockstep)', validation.boolean),
    ParameterSpec('reference_wait', 0.2, 'longest wait for the reference (s, wall)',
                  validation.positive),
    ParameterSpec('best_effort_odometry', False, 'subscribe odom with sensor-data QoS '
                  '(best effort), as many drivers publish it', validation.boolean),
)


def build_loop(values: dict[str, Any]) -> TrackingLoop:
    """Return the tracking loop a configuration describes; ValueError naming a bad value."""
    name = values['controller']
    for other in CONTROLLERS:  # every declared gain must be valid, not only the active ones
        gains = {field.name: values[f'{other}.{field.name}']
                 for field in dataclasses.fields(CONTROLLERS[other]) if 'above' in field.metadata}
        if other == 'spatial':
            gains['error_origin'] = tuple(values['error_origin'])
        controller = make_controller(other, **gains)
        if other == name:
            chosen = controller
    limits = CommandLimits(max_angular_speed=from_parameter(values['max_angular_speed']),
                           max_linear_speed=from_parameter(values['max_linear_speed']))
    return TrackingLoop(chosen, values['feedforward'], limits, values['reference_timeout'])


class TrackingController(ManagedNode):
    """Wire the tracking loop to odom, reference, cmd_vel and the diagnostics."""

    def __init__(self) -> None:
        super().__init__('tracking_controller')
        self.values = declare(self, SPECS)
        try:
            self.loop = build_loop(self.values)
        except ValueError as error:
            raise ParameterError(f'parameter {error}') from None
        self.add_on_set_parameters_callback(
            live_update_callback(SPECS, self.values, self.apply_parameters))
        p = self.values
        if p['stamped_cmd_vel']:
            self.cmd_publisher = self.create_publisher(TwistStamped, 'cmd_vel', 10)
        else:
            self.cmd_publisher = self.create_publisher(Twist, 'cmd_vel', 10)
        self.error_publisher = self.create_publisher(PoseStamped, 'tracking_error', 10)
        self.metrics_publisher = self.create_publisher(Vector3Stamped,
                                                       'tracking_error_metrics', 10)
        odom_qos = qos_profile_sensor_data if p['best_effort_odometry'] else 10
        self.create_subscription(Odometry, 'odom', self.on_odometry, odom_qos)
        self.create_subscription(Odometry, 'reference', self.on_reference, 10)
        self.last_odometry_wall = -math.inf  # time.monotonic() of the last good odometry
        self.latest_odometry: tuple[float, int, Pose] | None = None
        self.pending_since: float | None = None
        self.moving = False  # the last command published was not zero
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(WATCHDOG_PERIOD, self.watchdog, clock=steady)
        if p['rate_hz'] > 0.0:
            self.create_timer(1.0 / p['rate_hz'], self.on_rate_timer)
        self.get_logger().info(f"controller {p['controller']} ({self.loop.controller}), "
                               f"feedforward {p['feedforward']}")

    def apply_parameters(self, values: dict[str, Any]) -> None:
        """Take a live parameter change (raises ValueError to refuse it)."""
        try:
            loop = build_loop(values)
        except ValueError as error:
            raise ValueError(f'parameter {error}') from None
        self.loop.controller, self.loop.limits = loop.controller, loop.limits
        self.loop.feedforward, self.loop.reference_timeout = (loop.feedforward,
                                                              loop.reference_timeout)

    # --- input ------------------------------------------------------------
    def on_reference(self, msg: Odometry) -> None:
        """Store a reference sample; reset if time went backwards."""
        try:
            sample = read_reference(msg, self.values['odom_frame_id'])
        except BadMessage as error:
            self.get_logger().error(f'dropped reference: {error}', throttle_duration_sec=THROTTLE)
            return
        if not self.loop.add_reference(sample):
            self.get_logger().warn('reference time went backwards: state reset')
            self.reset()
            self.loop.add_reference(sample)
        if self.pending_since is not None and self.reference_caught_up():
            self.act_on_latest()

    def on_odometry(self, msg: Odometry) -> None:
        """Command for this odometry (or hold it for the reference)."""
        try:
            t, pose, _ = read_odometry(msg, self.values['odom_frame_id'],
                                       self.values['base_frame_id'])
        except BadMessage as error:
            self.get_logger().error(f'dropped odometry: {error}', throttle_duration_sec=THROTTLE)
            return
        if self.loop.odometry_goes_back(t):
            self.get_logger().warn('odometry time went backwards: state reset')
            self.reset()
        self.last_odometry_wall = time.monotonic()
        stamp_ns = to_nanoseconds(msg.header.stamp)
        self.latest_odometry = (t, stamp_ns, pose)
        if self.values['rate_hz'] > 0.0:
            return
        if self.values['wait_for_reference'] and not self.reference_caught_up():
            if self.pending_since is None:
                self.pending_since = time.monotonic()
            return
        self.act_on_latest()

    def reference_caught_up(self) -> bool:
        """Return True when the reference reaches what the latest odometry needs."""
        latest = self.loop.references.latest
        return latest is not None and self.latest_odometry is not None and (
            latest.t >= self.loop.reference_needed_until(self.latest_odometry[0]))

    def reset(self) -> None:
        """Forget everything time-dependent."""
        self.loop.reset()
        self.pending_since = None

    # --- output -----------------------------------------------------------
    def act_on_latest(self) -> None:
        """Compute and publish the command for the latest odometry."""
        self.pending_since = None
        t, stamp_ns, pose = self.latest_odometry
        output = self.loop.step(t, pose)
        if output.status is not Status.OK:
            self.get_logger().warn(f'zero command: {output.status.value}',
                                   throttle_duration_sec=THROTTLE)
        self.publish_command(output.command, stamp_ns)
        if output.status is Status.OK:
            self.publish_diagnostics(output, stamp_ns)

    def publish_command(self, command: UnicycleInput, stamp_ns: int) -> None:
        """Publish a (finite) command on cmd_vel."""
        self.moving = command != ZERO
        if self.values['stamped_cmd_vel']:
            self.cmd_publisher.publish(twist_stamped_msg(command, stamp_ns,
                                                         self.values['base_frame_id']))
        else:
            self.cmd_publisher.publish(twist_msg(command))

    def publish_diagnostics(self, output: TrackingOutput, stamp_ns: int) -> None:
        """Publish the spatial error and L, |p - p_d|, theta - theta_d."""
        frame = self.values['odom_frame_id']
        self.error_publisher.publish(pose_stamped_msg(output.spatial_error, stamp_ns, frame))
        metrics = Vector3Stamped()
        metrics.header.stamp = to_stamp(stamp_ns)
        metrics.header.frame_id = frame
        metrics.vector.x = float(output.lyapunov)
        metrics.vector.y = float(output.position_error)
        metrics.vector.z = float(output.heading_error)
        self.metrics_publisher.publish(metrics)

    def on_rate_timer(self) -> None:
        """Fixed-rate mode: command from the latest odometry."""
        if self.latest_odometry is not None and not self.odometry_stale():
            self.act_on_latest()

    def odometry_stale(self) -> bool:
        """Return True when odometry came once but not within odom_timeout (wall time)."""
        return (self.latest_odometry is not None
                and time.monotonic() - self.last_odometry_wall > self.values['odom_timeout'])

    def watchdog(self) -> None:
        """
        Stop the robot on stale odometry; end an over-long wait for the reference.

        A robot standing still (last command zero) that waits for its first
        reference is left alone: in lockstep a zero here would be taken for
        the answer to the pending odometry.
        """
        idle_wait = self.pending_since is not None and not self.moving
        if self.odometry_stale() and not idle_wait:
            self.get_logger().warn('zero command: no odometry within odom_timeout',
                                   throttle_duration_sec=THROTTLE)
            self.publish_command(ZERO, self.get_clock().now().nanoseconds)
        elif (self.pending_since is not None
              and (self.moving or self.loop.references.latest is not None)
              and time.monotonic() - self.pending_since > self.values['reference_wait']):
            self.act_on_latest()

    def on_shutdown(self) -> None:
        """Leave the robot stopped."""
        self.publish_command(ZERO, self.get_clock().now().nanoseconds)


def main(argv: list[str] | None = None) -> int:
    return run('tracking_controller', TrackingController, __doc__, SPECS, argv,
               executor='events')


if __name__ == '__main__':
    sys.exit(main())
