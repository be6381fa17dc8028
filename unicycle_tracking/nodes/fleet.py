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
watchdogs and the publishers' re-sends run at their own periods. While the
simulator's odometry waits in the executor's queue these bursts go behind it
(:meth:`TaskDelivery.after`): the answers first. The slow
jobs (each controller's /diagnostics every second, its count of cmd_vel's
publishers every 5 s, a graph query of about 1 ms) go round the robots one
at a time over their period, so that they never come as one burst. With
``simulate`` (default true) a ``fleet_simulator`` node
(:mod:`unicycle_tracking.nodes.fleet_simulator`, whose parameters the fleet
takes too) simulates the N robots in this process; without it the stacks
wait for the robots' odometry: real robots', or a ``fleet_simulator`` in a
process of its own, as benchmark 7 runs it (the robots' time is then not
taken from the controllers' core).

With ``use_intra_process_comms`` (default true; rclcpp's name for its own
such path, which rclpy lacks) a robot's reference samples, its commands and,
with ``simulate``, its odometry go from node to node inside this process
without DDS while nobody outside the process subscribes to that topic
(:mod:`unicycle_tracking.ros.intra_process`): they were about half of a
fleet's CPU. Whoever subscribes from outside -- a recorder, ``ros2 topic
echo`` -- gets that topic's messages on DDS from then on, as without it.

Every ``FREEZE_PERIOD`` (0.1 s) the fleet moves what Python's garbage
collector tracks into its permanent generation (``gc.freeze``), so that a
collection walks only what the last 0.1 s made. Every robot's reference
buffer keeps 2 s of samples, tracked objects that live long enough to reach
the collector's older generations: at 25 robots each generation-1 collection
(about one a second) took 5-7 ms, a pause that made the whole process's
answers late, and frozen it takes about 0.4 ms. The cost would be garbage
in reference cycles frozen before it is collected, never freed (a frozen
object still goes when its last reference does): in steady state a fleet
makes none, frozen or not (every collection of a 75 s run of 25 robots
found 0).

Several fleet processes (``first_robot``) each have a ``fleet`` and a
``fleet_simulator`` node of their own: name them apart with node-targeted
remaps, ``-r fleet:__node:=fleet_b -r fleet_simulator:__node:=fleet_simulator_b``
(``-r __node:=`` alone would rename every robot's nodes too). A fleet warns
once when it finds its own names elsewhere in the graph (checked every 5 s).
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import gc
import itertools
import sys
from typing import Any, Callable

from rclpy.clock import Clock, ClockType

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting, settings_of
from unicycle_tracking.nodes.fleet_simulator import (
    FleetSimulator, robot_namespaces, RobotsConfig, SIMULATOR_SETTINGS)
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.nodes.reference_publisher import ReferencePublisher, RESEND_AFTER
from unicycle_tracking.nodes.tracking_controller import TrackingController
from unicycle_tracking.ros.commanding_node import DIAGNOSTICS_PERIOD, GRAPH_PERIOD, WATCHDOG_PERIOD
from unicycle_tracking.ros.graph import named_more_than_once
from unicycle_tracking.ros.intra_process import intra_process_setting, LocalTopics
from unicycle_tracking.ros.parameters import declare
from unicycle_tracking.ros.runner import Managed, ManagedNode, run


@dataclass(frozen=True)
class FleetConfig(RobotsConfig):
    """The fleet's own parameters: the robots, and whether it simulates them."""

    simulate: bool = setting(True, 'also simulate the robots (a fleet_simulator node in this '
                             'process)', validation.boolean)
    use_intra_process_comms: bool = intra_process_setting(
        'the reference samples, commands and (simulate) odometry')


SETTINGS = settings_of(FleetConfig) + SIMULATOR_SETTINGS  # its simulator reads them from /**
FREEZE_PERIOD = 0.1  # s: how young the objects a garbage collection walks are kept


class Fleet(ManagedNode):
    """The fleet's own parameters; it builds the robots' nodes."""

    def __init__(self) -> None:
        super().__init__('fleet')
        self.config = declare(self, FleetConfig)

    def nodes(self) -> list[Managed]:
        """Return every robot's reference publisher and controller (and the simulator)."""
        p = self.config
        namespaces = robot_namespaces(p)
        local = LocalTopics() if p.use_intra_process_comms else None
        references = [ReferencePublisher(polled=True, local=local, namespace=ns)
                      for ns in namespaces]
        controllers = [TrackingController(polled=True, local=local, namespace=ns)
                       for ns in namespaces]
        simulator = [FleetSimulator(local)] if p.simulate else []
        self.delivery = simulator[0].delivery if simulator else None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        for period, calls, clock in (
                (1.0 / p.rate_hz, [r.publish_due for r in references], None),
                (RESEND_AFTER, [r.resend_if_quiet for r in references], steady),
                (WATCHDOG_PERIOD, [c.watchdog for c in controllers], steady)):
            job = functools.partial(_call_each, calls)
            self.create_timer(period, lambda job=job: self.after_odometry(job), clock=clock)
        for period, calls in ((DIAGNOSTICS_PERIOD, [c.publish_health for c in controllers]),
                              (GRAPH_PERIOD, [c.count_cmd_vel_publishers for c in controllers])):
            turns = itertools.cycle(calls)
            self.create_timer(period / len(calls), lambda turns=turns: next(turns)(),
                              clock=steady)
        nodes: list[Any] = [node for pair in zip(references, controllers) for node in pair]
        self.own_names = [node.get_fully_qualified_name() for node in (self, *simulator)]
        self.named_twice: set[str] = set()
        self.create_timer(GRAPH_PERIOD, self.check_names, clock=steady)
        self.create_timer(FREEZE_PERIOD, gc.freeze, clock=steady)
        self.get_logger().info(f'{len(namespaces)} robots: {namespaces[0]} ... '
                               f'{namespaces[-1]}')
        return nodes + simulator

    def after_odometry(self, job: Callable[[], None]) -> None:
        """
        Run a burst of every robot's periodic calls, behind the simulator's odometry if it waits.

        The reference publications and watchdogs of all robots are one burst
        (about a quarter of a robot-step each: 2 ms and more at 20 robots);
        run while the simulator's odometry waited in the executor's queue,
        they made every answer that much later, and the batch's last answer
        is what meets the cycle's deadline or misses it. Nothing in them is
        due within a cycle (the samples go out ``lookahead`` ahead).
        """
        if self.delivery is None:
            job()
        else:
            self.delivery.after(self.executor, job)

    def check_names(self) -> None:
        """Warn once for each of this process's own node names another process uses too."""
        for name in named_more_than_once(self.get_node_names_and_namespaces(), self.own_names):
            if name not in self.named_twice:
                self.named_twice.add(name)
                node = name.rsplit('/', 1)[1]
                self.get_logger().warn(
                    f'another node is named {name} (another fleet process?): ROS tools that '
                    f'address it by name reach either; give each process its own names, e.g. '
                    f'-r {node}:__node:={node}_b')


def _call_each(calls: list[Callable[[], object]]) -> None:
    """Make each call in turn (one timer's burst over the robots)."""
    for call in calls:
        call()


def build() -> list[Managed]:
    """Build the fleet node and the nodes it describes."""
    fleet = Fleet()
    return [fleet, *fleet.nodes()]


def main(argv: list[str] | None = None) -> int:
    return run('fleet', build, __doc__, SETTINGS, argv, executor='events',
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
