# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
reference_publisher: publishes a feasible unicycle reference X_d(t), u_d(t).

Topics (relative names; remap or push into a namespace with ``-r __ns:=/robot1``):

* ``reference`` (nav_msgs/Odometry): pose X_d(t) in ``frame_id``, body twist
  (v_d, 0, Omega_d) in ``child_frame_id``, stamped with the time it describes;
* ``reference_path`` (nav_msgs/Path, transient local): one whole lap, for
  RViz and Foxglove.

With ``start_at_robot`` the node first waits for one ``odom`` message and
moves the whole curve rigidly so that it starts at the robot's pose (for a
real robot, wherever it stands); t = 0 is then that odometry's stamp.
Otherwise t = 0 is the first publication unless ``start_time`` (node-clock seconds)
says otherwise; with ``use_sim_time`` the node follows ``/clock``. While the
clock stands still (a lockstep simulator waiting for its first command) the
current sample is re-sent every 0.1 s of wall time, so a controller that
starts late still gets the sample it waits for.
"""

from __future__ import annotations

import math
import sys
import time

from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from unicycle_tracking.core import validation
from unicycle_tracking.core.references import (
    anchored_at, make_reference, PAPER_ANGULAR_FREQUENCY, PAPER_SEMI_AXES, REFERENCES)
from unicycle_tracking.core.se2 import Pose
from unicycle_tracking.ros.conversions import (
    BadMessage, odometry_msg, pose_stamped_msg, read_odometry, to_nanoseconds, to_stamp)
from unicycle_tracking.ros.messages import ODOMETRY_QOS
from unicycle_tracking.ros.parameters import declare, ParameterError, ParameterSpec
from unicycle_tracking.ros.runner import ManagedNode, run

PATH_SAMPLES = 400
RESEND_AFTER = 0.1  # s of wall time without a publication
MAX_CATCH_UP_NS = 1_000_000_000  # a longer gap restarts the grid instead of a burst

SPECS = (
    ParameterSpec('trajectory', 'ellipse', 'shape of the reference curve',
                  validation.one_of(tuple(REFERENCES))),
    ParameterSpec('semi_axes', list(PAPER_SEMI_AXES),
                  '[a, b] in m (a circle uses a as its radius)', validation.positive_array(2)),
    ParameterSpec('angular_frequency', PAPER_ANGULAR_FREQUENCY,
                  'h in rad/s: the curve parameter is direction * h * t + phase',
                  validation.positive),
    ParameterSpec('origin', [0.0, 0.0], 'centre [x, y] of the curve in frame_id (m)',
                  validation.finite_array(2)),
    ParameterSpec('phase', 0.0, 'curve parameter at t = 0 (rad)', validation.finite),
    ParameterSpec('direction', 1, 'sense of travel', validation.direction),
    ParameterSpec('rate_hz', 100.0, 'publication rate (Hz)', validation.positive),
    ParameterSpec('frame_id', 'odom', 'frame of the reference pose', validation.text),
    ParameterSpec('child_frame_id', 'reference', 'frame of the reference twist',
                  validation.text),
    ParameterSpec('start_time', -1.0, 'node-clock time (s) at which t = 0; negative: at the '
                  'first publication', validation.finite),
    ParameterSpec('start_at_robot', False, 'wait for odom and start the curve at the robot',
                  validation.boolean),
    ParameterSpec('lookahead', 0.0, 'publish each sample this far ahead of the clock (s); '
                  'lets a controller use the discrete feed-forward', validation.non_negative),
)


class ReferencePublisher(ManagedNode):
    """Publish the reference and its path."""

    def __init__(self) -> None:
        super().__init__('reference_publisher')
        self.params = declare(self, SPECS)
        p = self.params
        try:
            self.reference = make_reference(
                p['trajectory'], semi_axes=tuple(p['semi_axes']),
                angular_frequency=p['angular_frequency'], origin=tuple(p['origin']),
                phase=p['phase'], direction=p['direction'])
        except ValueError as error:
            raise ParameterError(f'reference: {error}') from None
        self.start_ns = None if p['start_time'] < 0.0 else round(p['start_time'] * 1e9)
        self.waiting_for_robot = p['start_at_robot']
        if self.waiting_for_robot:
            self.create_subscription(Odometry, 'odom', self.on_first_odometry, ODOMETRY_QOS)
        self.lookahead_ns = round(p['lookahead'] * 1e9)
        self.period_ns = round(1e9 / p['rate_hz'])
        self.next_ns: int | None = None  # the next grid stamp to publish
        self.publisher = self.create_publisher(Odometry, 'reference', 10)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)
        self.path_publisher = self.create_publisher(Path, 'reference_path', latched)
        self.timer = self.create_timer(1.0 / p['rate_hz'], self.publish_sample)
        self.create_timer(RESEND_AFTER, self.resend_if_quiet,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.last_publication = -math.inf
        self.path_published = False

    def reference_time(self, stamp_ns: int) -> float:
        """Return the reference's own time t for a node-clock stamp."""
        return (stamp_ns - self.start_ns) * 1e-9

    def on_first_odometry(self, msg: Odometry) -> None:
        """Anchor the curve at the robot's first pose (start_at_robot)."""
        if not self.waiting_for_robot:
            return
        try:
            _, pose, _ = read_odometry(msg, self.params['frame_id'], None)
        except BadMessage as error:
            self.get_logger().error(f'dropped odometry: {error}', throttle_duration_sec=2.0)
            return
        self.reference = anchored_at(self.reference, pose)
        self.start_ns = to_nanoseconds(msg.header.stamp)
        self.waiting_for_robot = False
        self.get_logger().info(f'reference starts at the robot: {pose}')

    def publish_sample(self) -> bool:
        """
        Publish every sample of the grid start + k / rate_hz up to now + lookahead.

        A late timer callback (the clock moved on meanwhile) thus leaves no gap:
        a controller asks for the reference at every odometry stamp. The grid
        restarts at now after the clock went backwards or jumped by over a
        second. Return whether anything was published.
        """
        if self.waiting_for_robot:
            return False
        now_ns = self.get_clock().now().nanoseconds
        if self.start_ns is None:
            self.start_ns = now_ns
        if not self.path_published:
            self.publish_path(now_ns)
        horizon = now_ns + self.lookahead_ns
        if (self.next_ns is None or self.next_ns > horizon + self.period_ns
                or horizon - self.next_ns > MAX_CATCH_UP_NS):
            self.next_ns = self.grid_at_or_after(now_ns)
        published = self.next_ns <= horizon
        while self.next_ns <= horizon:
            self.publish_at(self.next_ns)
            self.next_ns += self.period_ns
        return published

    def grid_at_or_after(self, stamp_ns: int) -> int:
        """Return the first grid stamp start + k / rate_hz at or after ``stamp_ns``."""
        steps = -(-(stamp_ns - self.start_ns) // self.period_ns)
        return self.start_ns + steps * self.period_ns

    def publish_at(self, stamp_ns: int) -> None:
        """Publish the reference sample stamped ``stamp_ns``."""
        self.last_publication = time.monotonic()
        t = self.reference_time(stamp_ns)
        pose = self.reference.pose(t)
        self.publisher.publish(odometry_msg(
            stamp_ns, self.params['frame_id'], self.params['child_frame_id'],
            Pose(float(pose.x), float(pose.y), float(pose.theta)),
            self.reference.control_input(t)))

    def resend_if_quiet(self) -> None:
        """Re-send the samples from now to now + lookahead while the clock stands still."""
        if time.monotonic() - self.last_publication > RESEND_AFTER and not self.publish_sample():
            if self.next_ns is not None:
                now_ns = self.get_clock().now().nanoseconds
                for stamp_ns in range(self.grid_at_or_after(now_ns), self.next_ns,
                                      self.period_ns):
                    self.publish_at(stamp_ns)

    def publish_path(self, now_ns: int) -> None:
        """Publish one lap as a latched nav_msgs/Path."""
        t = np.linspace(0.0, self.reference.period, PATH_SAMPLES + 1)
        poses = self.reference.pose(t)
        path = Path()
        path.header.frame_id = self.params['frame_id']
        path.header.stamp = to_stamp(now_ns)
        path.poses = [pose_stamped_msg(Pose(x, y, theta), now_ns,
                                       self.params['frame_id'])
                      for x, y, theta in zip(*(f.tolist() for f in poses))]
        self.path_publisher.publish(path)
        self.path_published = True


def main(argv: list[str] | None = None) -> int:
    return run('reference_publisher', ReferencePublisher, __doc__, SPECS, argv)


if __name__ == '__main__':
    sys.exit(main())
