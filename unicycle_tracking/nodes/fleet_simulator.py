# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
fleet_simulator: N kinematic unicycles stepped as one batch, in real time.

Robot i lives in the namespace ``<namespace_prefix><i>`` (from
``first_robot``), as the ``fleet`` executable's stacks do: it publishes
``/robotI/odom`` at ``rate_hz`` and holds ``/robotI/cmd_vel`` (Twist, or
TwistStamped with ``stamped_cmd_vel``), zero after ``cmd_timeout``; every
robot starts at ``initial_pose``. It stands in for N real bases, so it runs
beside the controllers, in a process of its own, or inside ``fleet``
(``simulate``, the default there) for a one-command demo.

The steps run in a thread of their own, on the wall clock's grid of the
period, as N bases' odometry comes on their own clocks whatever the
controllers' process is doing: not in a timer of the executor, which a busy
fleet in the same process serves late, so that the odometry would wait for
the controllers and hide their overload. The commands arrive through the
executor; a lock keeps them apart from a step. Inside a fleet the odometry
and the commands go from node to node without DDS while nobody outside
subscribes (:mod:`unicycle_tracking.ros.intra_process`): a tick's odometry is
handed to the executor's thread as one task. Robot i is in group i mod
``odometry_phases``, each group on its own grid, the grids spread evenly
over the period (:class:`PhasedClock`; default 1: every robot at one instant,
as one simulated world steps them, the worst case for the controllers). A
group's tick integrates over the wall time since its last one; a tick a whole
period late has lost the instants in between.

Every second ``/diagnostics`` gets ``fleet_simulator: cycles``
(:mod:`unicycle_tracking.core.loop.answer_tally`): the odometry sent, how much of
it was answered within its cycle (exactly with TwistStamped: the command
stamped like the odometry, before the robot's next odometry), what was
not, and the simulator's own lost ticks -- totals since start -- and the
slowest answer of that second; WARN when something was lost in it.
"""

from __future__ import annotations

from dataclasses import dataclass
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting, settings_of
from unicycle_tracking.core.geometry.plausibility import MAX_POSITION
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.loop.answer_tally import FleetTally
from unicycle_tracking.core.loop.health import HealthReport
from unicycle_tracking.core.sim.sim_clock import PhasedClock
from unicycle_tracking.core.sim.unicycle_model import UnicycleModel
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.cdr import encode_odometry_fields, OdometryFields, TwistFields
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.conversions import BadMessage, command_from, report_dropped
from unicycle_tracking.ros.diagnostics import diagnostic_array, DIAGNOSTICS_TOPIC
from unicycle_tracking.ros.intra_process import in_process, LocalTopics, TaskDelivery
from unicycle_tracking.ros.parameters import declare
from unicycle_tracking.ros.runner import ManagedNode, run

DIAGNOSTICS_PERIOD = 1.0  # s of wall time


@dataclass(frozen=True)
class RobotsConfig:
    """Which robots: how many, their namespaces, their rate."""

    robots: int = setting(1, 'number of robots', validation.bounded_integer(1, 500))
    first_robot: int = setting(
        0, 'index of the first robot (several processes can share the robots: one Python process '
        'uses one core)', validation.bounded_integer(0, 100000))
    namespace_prefix: str = setting(
        'robot', 'robot i runs in namespace <prefix><i>', validation.text)
    rate_hz: float = setting(
        100.0, "rate (Hz) of the simulated odometry, and (fleet) at which the robots' reference "
        'publishers are polled', validation.bounded(0.0, 2000.0, low_open=True))


@dataclass(frozen=True)
class SimulatorConfig:
    """The simulated robots: start, command timeout, odometry phases."""

    cmd_timeout: float = setting(
        0.5, 'a simulated robot holds a command this long (s)',
        validation.bounded(0.0, 10.0, low_open=True))
    initial_pose: list[float] = setting(
        [3.5, -0.3, 1.5707963267948966], 'every simulated robot starts here [x (m), y (m), theta '
        "(rad)] (default: off the default ellipse's start by (0.5, -0.3))",
        validation.bounded_array(3, -MAX_POSITION, MAX_POSITION))
    stamped_cmd_vel: bool = setting(
        False, 'cmd_vel is TwistStamped (the controllers read the same parameter): each answer is '
        'then matched to its odometry exactly', validation.boolean)
    odometry_phases: int = setting(
        1, "the simulated robots' odometry comes in this many groups, spread evenly over the "
        'period (1: all robots at one instant)', validation.bounded_integer(1, 100))


@dataclass(frozen=True)
class FleetSimulatorConfig(SimulatorConfig, RobotsConfig):
    """The fleet simulator's parameters: the robots, then how they are simulated."""


SIMULATOR_SETTINGS = settings_of(SimulatorConfig)  # a fleet declares them for its simulator
SETTINGS = settings_of(FleetSimulatorConfig)


def robot_namespaces(robots: RobotsConfig) -> list[str]:
    """Return the robots' namespaces: ``<namespace_prefix><i>`` from ``first_robot``."""
    first = robots.first_robot
    return [f'{robots.namespace_prefix}{i}' for i in range(first, first + robots.robots)]


class FleetSimulator(ManagedNode):
    """Wire N unicycle models, their phase groups and their tally to odom and cmd_vel."""

    def __init__(self, local: LocalTopics | None = None) -> None:
        """Declare the parameters; with ``local`` (a fleet) odometry and commands in process."""
        super().__init__('fleet_simulator')
        p = declare(self, FleetSimulatorConfig)
        namespaces = robot_namespaces(p)
        self.span = f'{namespaces[0]} ... {namespaces[-1]}'  # several processes: which robots
        self.stamped = p.stamped_cmd_vel
        self.models = [UnicycleModel(Pose(*p.initial_pose), p.cmd_timeout)
                       for _ in namespaces]
        self.tally = FleetTally(len(namespaces))
        self.delivery = TaskDelivery()  # to this process's controllers, in their thread
        self.odom_publishers = [in_process(local, self.create_publisher(
            Odometry, f'/{ns}/odom', 10), encode_odometry_fields) for ns in namespaces]
        for i, ns in enumerate(namespaces):
            def on_command(data: bytes | TwistFields, i: int = i) -> None:
                self.on_command(i, data)
            subscription = self.create_subscription(
                TwistStamped if self.stamped else Twist, f'/{ns}/cmd_vel', on_command, 10,
                raw=True)
            if local is not None:
                local.subscribe(subscription, on_command)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(DIAGNOSTICS_PERIOD, self.publish_cycles, clock=steady)
        self.phases = min(p.odometry_phases, len(namespaces))
        self.period = 1.0 / p.rate_hz
        self.clock = PhasedClock(time.monotonic(), self.period, self.phases)
        self.lock = threading.Lock()  # commands (the executor) against steps (the thread)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run_steps, name='fleet_simulator',
                                       daemon=True)

    def on_spin(self) -> None:
        """Start stepping, on a grid from now (the executor is about to spin)."""
        self.clock = PhasedClock(time.monotonic(), self.period, self.phases)
        self.thread.start()

    def run_steps(self) -> None:
        """Tick each group at its instant until stopped."""
        while True:
            group = self.clock.next_group()
            if self.stop.wait(self.clock.groups[group].until_next(time.monotonic())):
                return
            with self.lock:
                self.tick(group, time.monotonic())

    def on_exit(self) -> None:
        """Stop stepping."""
        self.stop.set()
        if self.thread.is_alive():
            self.thread.join()

    def on_command(self, robot: int, data: bytes | TwistFields) -> None:
        """Hold a robot's new command (taken raw, or in process) and count what it answers."""
        try:
            command, stamp = command_from(data, self.stamped)
        except BadMessage as error:
            report_dropped(self, 'cmd_vel', error)
            return
        with self.lock:
            wall = time.monotonic()
            self.models[robot].set_command(command, wall)
            self.tally.robots[robot].command(stamp, wall)

    def tick(self, group: int, now: float) -> None:
        """Step a group's robots over the wall time since its last tick; publish odometry."""
        dt = self.clock.groups[group].tick(now)
        stamp = clock_ns(self.get_clock())
        robots = slice(group, None, self.phases)
        for model, tally, publisher in zip(self.models[robots], self.tally.robots[robots],
                                           self.odom_publishers[robots]):
            model.step(now - dt, dt)
            self.delivery.publish(publisher, OdometryFields.from_planar(
                stamp, 'odom', 'base_link', model.pose, model.applied))
            tally.odometry(stamp, time.monotonic())
        self.delivery.post(self.executor)

    def publish_cycles(self) -> None:
        """Publish /diagnostics: how the robots' cycles were answered."""
        with self.lock:
            report = self.tally.report(self.clock.lost)
        self.diagnostics_publisher.publish(diagnostic_array(self, 'cycles', HealthReport(
            report.level, report.message, {'namespaces': self.span, **report.values})))


def main(argv: list[str] | None = None) -> int:
    return run('fleet_simulator', FleetSimulator, __doc__, SETTINGS, argv, executor='events',
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
