# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
physics_base: a wheeled robot in a physics engine (pybullet), on the simulator's topics.

The physics test bench (:mod:`unicycle_tracking.core.sim.physics`): a
skid-steer ``husky`` (pybullet_data's Clearpath Husky, four wheels) or a
``diff_drive`` base (two wheels and a caster), its wheel motors limited in
speed and torque, on a ground with friction, stepped at ``physics_rate_hz``
(240 Hz) in pybullet's DIRECT mode. Subscribes ``cmd_vel``
(geometry_msgs/Twist, or TwistStamped with ``stamped_cmd_vel``), converted
to wheel speeds on the robot's track and wheel radius; a command older than
``cmd_timeout`` stops the wheels. Publishes ``odom`` (nav_msgs/Odometry in
``frame_id`` -> ``child_frame_id``: the chassis pose, or with
``odometry_source: wheels`` the wheels' dead reckoning; ``odom_delay`` late,
stamped with the time it describes, as a ROS driver stamps it) at
``odom_rate_hz`` (a divisor of the physics rate), and ``ground_truth`` (the
chassis now) with it while anyone subscribes. A command takes effect
``cmd_delay`` after it arrives.

Time modes, as ``unicycle_simulator``'s
(:mod:`unicycle_tracking.core.sim.sim_clock`'s clocks), with one clock step
per odometry instant:

* real time (``publish_clock: false``): each tick steps the physics as far
  as the wall clock has moved (:class:`~unicycle_tracking.core.sim.sim_clock.RealTimePace`);
  a machine that cannot step ``physics_rate_hz`` that fast falls ever
  further behind, and once 1 s behind the node stops with one error line
  (the rate it achieved) and exit 1 rather than run on slower than real
  time;
* simulated time (``publish_clock: true``): the node owns ``/clock`` and
  advances it by one odometry period per tick, at ``real_time_factor``
  times real time;
* lockstep (``publish_clock`` and ``lockstep``): instant k publishes
  ``/clock`` = t_k and the odometry stamped t_k - ``odom_delay`` (the clock
  starts at ``odom_delay``), then waits for the command that answers it (with
  TwistStamped: the one stamped like that odometry; with Twist: the first one
  after), and only then steps the physics to t_{k+1}. Runs are
  deterministic and as fast as the controller answers.

The bench simulates a base within 99 m of the origin on each axis
(:data:`~unicycle_tracking.core.sim.physics.MAX_POSITION`: pybullet's
ground ends at 100 m, and it is single precision): an ``initial_pose``
beyond it is refused at start-up (one line, exit 2), and a base that drives
beyond it stops the node with one error line and exit 1, in every time mode.

``wait_for_subscribers`` and ``duration`` behave as the simulator's. pybullet
is imported when the node starts (it is not a dependency of any other node).
"""

from __future__ import annotations

from dataclasses import dataclass
import sys
import time

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting, settings_of
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.sim.physics import (
    check_initial_pose, ODOMETRY_SOURCES, PhysicsBase, ROBOTS)
from unicycle_tracking.core.sim.sim_clock import RealTimePace
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.parameters import ParameterError
from unicycle_tracking.ros.runner import run, StartupError
from unicycle_tracking.ros.simulated_time import SimulatedBaseConfig, SimulatedBaseNode


@dataclass(frozen=True)
class PhysicsBaseConfig(SimulatedBaseConfig):
    """The robot, its motors and ground, its odometry and its time."""

    robot: str = setting('husky', 'the robot model', validation.one_of(tuple(ROBOTS)))
    initial_pose: list[float] = setting(
        [0.0, 0.0, 0.0], '[x (m), y (m), theta (rad)] at start', check_initial_pose)
    physics_rate_hz: float = setting(
        240.0, 'physics step rate (Hz); in real time the machine must step this fast (1 s '
        'behind the wall clock: one error line and exit 1)', validation.bounded(10.0, 10000.0))
    odom_rate_hz: float = setting(
        48.0, 'odometry rate (Hz): the physics rate divided by a whole number',
        validation.bounded(0.0, 10000.0, low_open=True))
    cmd_timeout: float = setting(
        0.5, 'hold a command this long (s), then stop the wheels; 0 = for ever',
        validation.bounded(0.0, 10.0))
    odom_delay: float = setting(
        0.0, 'the odometry reports the pose this long ago (s), stamped with that time (a '
        'simulated clock starts this late)', validation.bounded(0.0, 2.0))
    cmd_delay: float = setting(
        0.0, 'a command takes effect this long after it arrives (s): the latency of the base',
        validation.bounded(0.0, 2.0))
    odometry_source: str = setting(
        'chassis', "chassis: the chassis' pose; wheels: dead reckoning of the wheel speeds on the "
        'nominal track (a skid-steer base then turns less than its odometry says)',
        validation.one_of(ODOMETRY_SOURCES))
    ground_friction: float = setting(
        1.0, "friction coefficient of the ground (times the wheels')",
        validation.bounded(0.0, 10.0))
    wheel_friction: float = setting(
        0.0, "friction coefficient of the wheels, 0 = the robot's own",
        validation.bounded(0.0, 10.0))
    max_wheel_torque: float = setting(
        0.0, "torque limit of each wheel motor (N m), 0 = the robot's own",
        validation.bounded(0.0, 1e4))
    max_wheel_speed: float = setting(
        0.0, "speed limit of each wheel motor (rad/s), 0 = the robot's own",
        validation.bounded(0.0, 1e4))
    cone_friction: bool = setting(
        True, "Bullet's friction cone (false: its pyramid)", validation.boolean)
    body_friction_axes: bool = setting(
        False, "friction directions of the robot's own, not the world's x and y (Bullet's), so "
        'that a skid-steer base turns alike at every heading', validation.boolean)


SETTINGS = settings_of(PhysicsBaseConfig)


class PhysicsBaseNode(SimulatedBaseNode):
    """
    Wire a physics base to cmd_vel, odom, ground_truth and /clock.

    One clock step is one odometry instant of the bench; real time steps
    the physics as the wall clock asks and ends the run once it falls 1 s
    behind, and a base that leaves the bench's range ends it in every mode.
    """

    config: PhysicsBaseConfig

    def __init__(self) -> None:
        """Declare the parameters, build the world and the topics."""
        super().__init__('physics_base', PhysicsBaseConfig, 'physics base')
        self.bench = build_bench(self.config)
        self.create_base_topics(None)
        self.pace = RealTimePace(self.bench.dt, time.monotonic())  # real time
        period = self.bench.odometry_period  # one clock step per odometry instant
        self.start_time(round(period * 1e9), period, round(self.bench.odometry_delay * 1e9))

    # --- the physics ------------------------------------------------------
    def odometry(self) -> tuple[Pose, UnicycleInput]:
        """Return what the base reports: the pose and twist ``odom_delay`` ago."""
        return self.bench.odometry()

    def ground_truth(self) -> tuple[Pose, UnicycleInput]:
        """Return the chassis pose and body twist now."""
        return self.bench.ground_truth()

    def hold_command(self, command: UnicycleInput) -> None:
        """Hold ``command`` as wheel speeds (from ``cmd_delay`` on)."""
        self.bench.set_command(command.v, command.omega)

    def step_to_next_odometry(self) -> None:
        """Lockstep: step the physics to the next odometry instant and publish it."""
        self.advance()

    # --- time -------------------------------------------------------------
    def advance(self) -> None:
        """Step the physics to the next odometry instant and publish it (simulated time)."""
        if not self.subscribers.check() or self.clock.finished or self.finished:
            return
        self.clock.advance()
        self.bench.step_odometry()
        if not self.stopped(self.bench.range_problem()):
            self.publish_state()

    def tick_real_time(self) -> None:
        """Real time: step the physics as far as the wall clock moved; publish the odometry."""
        wall = time.monotonic()
        self.clock.tick(wall)
        if not self.subscribers.check():
            self.pace.hold(wall)  # time starts with the first publication
            return
        if self.finished:
            return
        self.bench.step(self.pace.due(wall))
        if not self.stopped(self.bench.range_problem() or self.falling_behind()):
            self.publish_state()

    def falling_behind(self) -> str | None:
        """Return why real time failed (the physics is 1 s behind the wall clock), or None."""
        problem = self.pace.judge(time.monotonic())
        return problem and (f'{problem}: this machine cannot step physics_rate_hz '
                            f'{self.config.physics_rate_hz:g} in real time (lower it, or run in '
                            'simulated time: publish_clock)')

    def stopped(self, problem: str | None) -> bool:
        """End the run on a problem (the runner prints it, exit 1); return True if it did."""
        if problem is not None:
            self.failure = problem
            self.finished = True
        return problem is not None

    def on_exit(self) -> None:
        """Let reliable subscribers acknowledge the last odometry and clock; close the world."""
        super().on_exit()
        self.bench.close()


def build_bench(p: PhysicsBaseConfig) -> PhysicsBase:
    """
    Return the world of ``p``: the robot on its ground, its motors' limits.

    A motor limit or wheel friction of 0 is the robot's own. A bad odometry
    rate is a ParameterError; pybullet missing, a StartupError.
    """
    overrides = {name: value for name, value in (
        ('wheel_friction', p.wheel_friction), ('max_wheel_torque', p.max_wheel_torque),
        ('max_wheel_speed', p.max_wheel_speed)) if value > 0.0}
    try:
        return PhysicsBase(
            p.robot, 1.0 / p.physics_rate_hz, p.odom_rate_hz, Pose(*p.initial_pose),
            p.cmd_timeout, odom_delay=p.odom_delay, cmd_delay=p.cmd_delay,
            odometry_source=p.odometry_source, ground_friction=p.ground_friction,
            cone_friction=p.cone_friction, body_friction_axes=p.body_friction_axes,
            **overrides)
    except ValueError as error:
        raise ParameterError(f"parameter 'odom_rate_hz': {error}") from None
    except ImportError as error:
        raise StartupError(f'pybullet is not installed ({error})') from None


def main(argv: list[str] | None = None) -> int:
    return run('physics_base', PhysicsBaseNode, __doc__, SETTINGS, argv,
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
