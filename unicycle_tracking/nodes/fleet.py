# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
fleet: N robots' reference publisher and tracking controller in one process.

Robot i runs under the namespace ``<namespace_prefix><i>`` (``robot0``,
``robot1``, ...; from ``first_robot``, so that several fleet processes can
share the robots, one core each) and speaks exactly the topics the separate executables speak
(``/robot3/odom``, ``/robot3/reference``, ``/robot3/cmd_vel``, ...), so the
same controllers drive real robots, one stack per namespace, unchanged. All
nodes share one executor and one DDS participant (one rclpy context): a
Python process and a participant per node is what limits the separate
executables to a few robots on two cores (benchmark 6).

Every parameter given with ``-p`` or a parameter file's ``/**`` section
reaches every robot's nodes (``-p controller:=kanayama``). The robots'
periodic work is polled by one timer each, not one timer per robot (rclpy's
timers cost a fleet of 40 robots a fifth of its core): at ``rate_hz`` every
reference publisher sends what its own grid says is due (at its own
``rate_hz``; a faster one publishes in bursts), and the controllers'
watchdogs and the publishers' re-sends run at their own periods. The slow
jobs (each controller's /diagnostics every second, its count of cmd_vel's
publishers every 5 s, a graph query of about 1 ms) go round the robots one
at a time over their period, so that they never come as one burst. With ``simulate``
(default true) one more node, ``fleet_simulator``, steps all N kinematic
unicycles in one timer at ``rate_hz`` in real time, each from
``initial_pose``, publishing ``/robotI/odom`` and holding ``/robotI/cmd_vel``
(zero after ``cmd_timeout``); without it the stacks wait for real robots'
odometry.
"""

from __future__ import annotations

import itertools
import sys
import time
from typing import Any

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType

from unicycle_tracking.core import validation
from unicycle_tracking.core.plausibility import MAX_POSITION
from unicycle_tracking.core.se2 import Pose
from unicycle_tracking.core.unicycle_model import UnicycleModel
from unicycle_tracking.nodes.reference_publisher import ReferencePublisher, RESEND_AFTER
from unicycle_tracking.nodes.tracking_controller import (
    DIAGNOSTICS_PERIOD, GRAPH_PERIOD, TrackingController, WATCHDOG_PERIOD)
from unicycle_tracking.ros.cdr import encode_odometry
from unicycle_tracking.ros.conversions import BadMessage, command_from_cdr
from unicycle_tracking.ros.parameters import declare, ParameterSpec
from unicycle_tracking.ros.runner import Managed, ManagedNode, run

SPECS = (
    ParameterSpec('robots', 1, 'number of robots', validation.bounded_integer(1, 500)),
    ParameterSpec('first_robot', 0, 'index of the first robot (several fleet processes can '
                  'share the robots: one Python process uses one core)',
                  validation.bounded_integer(0, 100000)),
    ParameterSpec('namespace_prefix', 'robot', 'robot i runs in namespace <prefix><i>',
                  validation.text),
    ParameterSpec('simulate', True, 'also simulate the robots (one batch simulator node)',
                  validation.boolean),
    ParameterSpec('rate_hz', 100.0, 'simulation and odometry rate (Hz) with simulate, and the '
                  "rate at which the robots' reference publishers are polled",
                  validation.bounded(0.0, 2000.0, low_open=True)),
    ParameterSpec('cmd_timeout', 0.5, 'a simulated robot holds a command this long (s)',
                  validation.bounded(0.0, 10.0, low_open=True)),
    ParameterSpec('initial_pose', [3.5, -0.3, 1.5707963267948966], 'every simulated robot '
                  "starts here [x (m), y (m), theta (rad)] (default: off the default ellipse's "
                  'start by (0.5, -0.3))',
                  validation.bounded_array(3, -MAX_POSITION, MAX_POSITION)),
)


class FleetSimulator(ManagedNode):
    """N kinematic unicycles stepped together in real time."""

    def __init__(self, namespaces: list[str], rate_hz: float, cmd_timeout: float,
                 initial_pose: Pose) -> None:
        super().__init__('fleet_simulator')
        self.models = [UnicycleModel(initial_pose, cmd_timeout) for _ in namespaces]
        self.odom_publishers = [self.create_publisher(Odometry, f'/{ns}/odom', 10)
                                for ns in namespaces]
        for model, ns in zip(self.models, namespaces):
            self.create_subscription(Twist, f'/{ns}/cmd_vel',
                                     lambda data, model=model: self.on_command(model, data), 10,
                                     raw=True)
        self.last_tick = time.monotonic()
        self.create_timer(1.0 / rate_hz, self.tick)

    def on_command(self, model: UnicycleModel, data: bytes) -> None:
        """Hold a robot's new command (taken raw)."""
        try:
            model.set_command(command_from_cdr(data, stamped=False)[0], time.monotonic())
        except BadMessage as error:
            self.get_logger().error(f'dropped cmd_vel: {error}', throttle_duration_sec=2.0)

    def tick(self) -> None:
        """Step every robot over the wall time since the last tick; publish its odometry."""
        now = time.monotonic()
        dt, self.last_tick = now - self.last_tick, now
        stamp = self.get_clock().now().nanoseconds
        for model, publisher in zip(self.models, self.odom_publishers):
            model.step(now - dt, dt)
            publisher.publish(encode_odometry(stamp, 'odom', 'base_link', model.pose,
                                              model.applied))


class Fleet(ManagedNode):
    """The fleet's own parameters; it builds the robots' nodes."""

    def __init__(self) -> None:
        super().__init__('fleet')
        self.params = declare(self, SPECS)

    def nodes(self) -> list[Managed]:
        """Return every robot's reference publisher and controller (and the simulator)."""
        p = self.params
        namespaces = [f'{p["namespace_prefix"]}{i}'
                      for i in range(p['first_robot'], p['first_robot'] + p['robots'])]
        references = [ReferencePublisher(polled=True, namespace=ns) for ns in namespaces]
        controllers = [TrackingController(polled=True, namespace=ns) for ns in namespaces]
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        for period, calls, clock in (
                (1.0 / p['rate_hz'], [r.publish_due for r in references], None),
                (RESEND_AFTER, [r.resend_if_quiet for r in references], steady),
                (WATCHDOG_PERIOD, [c.watchdog for c in controllers], steady)):
            self.create_timer(period, lambda calls=calls: [call() for call in calls],
                              clock=clock)
        for period, calls in ((DIAGNOSTICS_PERIOD, [c.publish_health for c in controllers]),
                              (GRAPH_PERIOD, [c.count_cmd_vel_publishers for c in controllers])):
            turns = itertools.cycle(calls)
            self.create_timer(period / len(calls), lambda turns=turns: next(turns)(),
                              clock=steady)
        nodes: list[Any] = [node for pair in zip(references, controllers) for node in pair]
        if p['simulate']:
            nodes.append(FleetSimulator(namespaces, p['rate_hz'], p['cmd_timeout'],
                                        Pose(*p['initial_pose'])))
        self.get_logger().info(f'{len(namespaces)} robots: {namespaces[0]} ... '
                               f'{namespaces[-1]}')
        return nodes


def build() -> list[Managed]:
    """Build the fleet node and the nodes it describes."""
    fleet = Fleet()
    return [fleet, *fleet.nodes()]


def main(argv: list[str] | None = None) -> int:
    return run('fleet', build, __doc__, SPECS, argv, executor='events')


if __name__ == '__main__':
    sys.exit(main())
