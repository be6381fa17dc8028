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

from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting, settings_of
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.sim.physics import (
    check_initial_pose, ODOMETRY_SOURCES, PhysicsBase, ROBOTS)
from unicycle_tracking.core.sim.sim_clock import RealTimePace
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.cdr import (
    encode_clock, encode_odometry_fields, OdometryFields, TwistFields)
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.conversions import BadMessage, command_from, report_dropped
from unicycle_tracking.ros.graph import matched_subscriptions, SubscriberWait
from unicycle_tracking.ros.intra_process import in_process
from unicycle_tracking.ros.messages import ODOMETRY_QOS, per_step_depth
from unicycle_tracking.ros.parameters import declare, ParameterError
from unicycle_tracking.ros.runner import ManagedNode, run, StartupError
from unicycle_tracking.ros.simulated_time import SimulatedBaseConfig, start_clock

ACK_TIMEOUT = 2.0  # s to wait at exit for subscribers to acknowledge the last messages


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


class PhysicsBaseNode(ManagedNode):
    """Wire a physics base to cmd_vel, odom, ground_truth and /clock."""

    def __init__(self) -> None:
        """Declare the parameters, build the world and the topics."""
        super().__init__('physics_base')
        p = self.config = declare(self, PhysicsBaseConfig)
        if p.lockstep and not p.publish_clock:
            raise ParameterError("parameter 'lockstep': got True, allowed: only with "
                                 'publish_clock: true')
        if self.get_parameter('use_sim_time').value:
            raise ParameterError("parameter 'use_sim_time': got True, allowed: false (the "
                                 'physics base is the clock; set publish_clock instead)')
        overrides = {name: value for name, value in (
            ('wheel_friction', p.wheel_friction), ('max_wheel_torque', p.max_wheel_torque),
            ('max_wheel_speed', p.max_wheel_speed)) if value > 0.0}
        try:
            self.bench = PhysicsBase(
                p.robot, 1.0 / p.physics_rate_hz, p.odom_rate_hz, Pose(*p.initial_pose),
                p.cmd_timeout, odom_delay=p.odom_delay, cmd_delay=p.cmd_delay,
                odometry_source=p.odometry_source, ground_friction=p.ground_friction,
                cone_friction=p.cone_friction, body_friction_axes=p.body_friction_axes,
                **overrides)
        except ValueError as error:
            raise ParameterError(f"parameter 'odom_rate_hz': {error}") from None
        except ImportError as error:
            raise StartupError(f'pybullet is not installed ({error})') from None
        step_ns = round(self.bench.odometry_period * 1e9)
        depth = per_step_depth(p.publish_clock)
        odom_publisher = self.create_publisher(
            Odometry, 'odom', ODOMETRY_QOS if p.best_effort_odometry else depth)
        self.odom_publisher = in_process(None, odom_publisher, encode_odometry_fields)
        self.truth_publisher = in_process(None, self.create_publisher(
            Odometry, 'ground_truth', depth), encode_odometry_fields)
        self.subscribers = SubscriberWait(odom_publisher, p.wait_for_subscribers)
        command_type = TwistStamped if p.stamped_cmd_vel else Twist
        self.create_subscription(command_type, 'cmd_vel', self.on_command, 10, raw=True)
        self.pace = RealTimePace(self.bench.dt, time.monotonic())  # real time
        # the odometry is stamped with the time it describes, as a ROS driver stamps it; a
        # simulated clock starts that much late, so that the first stamp is 0
        self.odometry_delay_ns = round(self.bench.odometry_delay * 1e9)
        self.clock = start_clock(self, p, step_ns, self.bench.odometry_period, self.advance,
                                 self.resend_if_unanswered, self.tick_real_time,
                                 self.odometry_delay_ns)
        if p.publish_clock:
            self.clock_publisher = self.create_publisher(ClockMsg, '/clock', depth)
            if self.subscribers.check():
                self.publish_state()

    # --- time -------------------------------------------------------------
    def now_ns(self) -> int:
        """Return the simulated time, or the wall-clock ROS time in real-time mode."""
        return self.clock.now_ns if self.clock.simulated else clock_ns(self.get_clock())

    def publish_state(self) -> None:
        """Publish /clock (simulated time) and the odometry and ground truth of this instant."""
        stamp = self.now_ns()
        if self.clock.simulated:
            self.clock_publisher.publish(encode_clock(stamp))
            self.finished = self.clock.ends_run  # lockstep: once answered (on_command)
        self.clock.sent(time.monotonic())
        frame, child = self.config.frame_id, self.config.child_frame_id
        pose, twist = self.bench.odometry()
        self.odom_publisher.publish(OdometryFields.from_planar(
            stamp - self.odometry_delay_ns, frame, child, pose, twist))
        if matched_subscriptions(self.truth_publisher.publisher):  # volatile: unheard, not missed
            pose, twist = self.bench.ground_truth()
            self.truth_publisher.publish(
                OdometryFields.from_planar(stamp, frame, child, pose, twist))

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

    # --- commands ---------------------------------------------------------
    def on_command(self, data: bytes | TwistFields) -> None:
        """Hold a new command; in lockstep, step when it answers the current instant."""
        try:
            command, stamp = command_from(data, self.config.stamped_cmd_vel)
        except BadMessage as error:
            report_dropped(self, 'cmd_vel', error)
            return
        if self.clock.lockstep:
            answered = None if stamp is None else stamp + self.odometry_delay_ns
            if not self.subscribers.ready or not self.clock.answers(answered):
                return  # nothing sent yet, or it answers another instant
            if self.clock.finished:  # the answer to the last instant: done
                self.finished = True
                return
            self.bench.set_command(command.v, command.omega)
            self.advance()
        else:
            self.bench.set_command(command.v, command.omega)

    def resend_if_unanswered(self) -> None:
        """Lockstep: re-send the current instant when nobody answered it (or send it first)."""
        if self.finished:
            return  # the run ended (its last instant, or a problem): nothing more to send
        if self.subscribers.check() and self.clock.resend_due(time.monotonic()):
            if self.clock.finished:
                self.finished = True  # the last instant went unanswered: end anyway
            else:
                self.publish_state()

    def on_exit(self) -> None:
        """Let reliable subscribers acknowledge the last odometry and clock; close the world."""
        publishers = [self.odom_publisher.publisher]
        if self.config.publish_clock:
            publishers.append(self.clock_publisher)
        for publisher in publishers:
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))
        self.bench.close()


def main(argv: list[str] | None = None) -> int:
    return run('physics_base', PhysicsBaseNode, __doc__, SETTINGS, argv,
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
