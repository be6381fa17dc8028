# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
unicycle_simulator: a kinematic unicycle that integrates exactly on SE(2).

Subscribes ``cmd_vel`` (geometry_msgs/Twist, or TwistStamped with
``stamped_cmd_vel``); publishes ``odom`` (nav_msgs/Odometry: pose in
``frame_id``, body twist in ``child_frame_id``) at ``odom_rate_hz`` (default:
every integration step, ``rate_hz``), holding the latest command, zero when
none came within ``cmd_timeout``, and ``ground_truth`` (the same, the true
pose and twist) with it while anyone subscribes (volatile: a subscriber gets
the messages from its matching on either way).

A base that misbehaves like a real one (every option off by default, so
exact runs stay exact; :class:`unicycle_tracking.core.sim.unicycle_model.Impairments`):
command ``latency``, a first-order ``actuator_lag``, wheels (``wheel_radius``,
``track``) with speed and acceleration limits, skid (``track_scale`` > 1 turns
less than commanded) and a ``speed_scale`` error, noise on the reported pose
and twist, odometry dead-reckoned from the noisy wheels (``odometry_drift``),
best-effort odometry as many drivers publish it, all deterministic for a
``noise_seed``.

Time modes:

* real time (``publish_clock: false``): the wall clock, a stand-in for a robot;
* simulated time (``publish_clock: true``): the node owns ``/clock`` and
  advances it by 1/rate_hz per step, at ``real_time_factor`` times real time;
  the other nodes run with ``use_sim_time: true``;
* lockstep (``publish_clock`` and ``lockstep``): step k publishes ``/clock`` =
  t_k and odometry stamped t_k, then waits for the command that answers it and
  only then integrates to t_{k+1}. With TwistStamped the answer is the command
  stamped t_k. With plain Twist it is the first Twist received after the
  odometry went out: that is right when one controller answers each odometry
  once and nothing else publishes on cmd_vel (the odometry is re-sent after
  a second without an answer, e.g. while the controller starts, and a late
  answer to a re-sent message can then be taken for the next step's;
  use TwistStamped where that matters). Runs are deterministic and as fast as
  the nodes answer.

The time modes are :mod:`unicycle_tracking.core.sim.sim_clock`'s clocks; this node
wires them to the timers and topics.

With ``wait_for_subscribers`` = n the first odometry (and, in simulated
time, the clock's start) waits until ``odom`` has n matched subscriptions:
a script starts a recorder and a controller with the simulator and loses
nothing of t = 0, without reading logs.

With ``duration`` > 0 the node exits 0 once that much time has been simulated
(in lockstep: once the last instant is answered, or after 1 s without),
after reliable subscribers have acknowledged the last odometry (at most 2 s),
so a recorder has the final step.
"""

from __future__ import annotations

from dataclasses import dataclass
import sys
import time

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting, settings_of
from unicycle_tracking.core.control.limits import CommandLimits, from_parameter
from unicycle_tracking.core.geometry.plausibility import (
    MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED, MAX_POSITION)
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.sim.unicycle_model import Impairments, UnicycleModel
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.cdr import encode_clock, OdometryFields
from unicycle_tracking.ros.intra_process import EncodingPublisher, LocalTopics, TaskDelivery
from unicycle_tracking.ros.runner import run
from unicycle_tracking.ros.simulated_time import SimulatedBaseConfig, SimulatedBaseNode


@dataclass(frozen=True)
class SimulatorConfig(SimulatedBaseConfig):
    """The simulated robot, its base, its odometry and its time."""

    initial_pose: list[float] = setting(
        [0.0, 0.0, 0.0], '[x (m), y (m), theta (rad)] at start',
        validation.bounded_array(3, -MAX_POSITION, MAX_POSITION))
    rate_hz: float = setting(
        100.0, 'integration and odometry rate (Hz)',
        validation.bounded(0.0, 2000.0, low_open=True))
    cmd_timeout: float = setting(
        0.5, 'hold a command this long (s), then stop',
        validation.bounded(0.0, 10.0, low_open=True))
    max_linear_speed: float = setting(
        0.0, '|v| limit (m/s), 0 = none', validation.bounded(0.0, MAX_LINEAR_SPEED))
    max_angular_speed: float = setting(
        0.0, '|Omega| limit (rad/s), 0 = none', validation.bounded(0.0, MAX_ANGULAR_SPEED))
    max_linear_acceleration: float = setting(
        0.0, '|dv/dt| limit (m/s^2), 0 = none', validation.bounded(0.0, 1000.0))
    max_angular_acceleration: float = setting(
        0.0, '|dOmega/dt| limit (rad/s^2), 0 = none', validation.bounded(0.0, 1000.0))
    odom_noise_std: list[float] = setting(
        [0.0, 0.0, 0.0], 'std of the noise on the reported pose [x (m), y (m), theta (rad)]',
        validation.bounded_array(3, 0.0, 10.0))
    noise_seed: int = setting(
        0, 'seed of the odometry noise', validation.bounded_integer(0, 2**31 - 1))
    odom_rate_hz: float = setting(
        0.0, 'odometry rate (Hz), 0 = every step (rate_hz); in lockstep each answer then advances '
        'rate_hz / odom_rate_hz steps', validation.bounded(0.0, 2000.0))
    latency: float = setting(0.0, 'command latency (s)', validation.bounded(0.0, 2.0))
    actuator_lag: float = setting(
        0.0, 'first-order actuator time constant (s), 0 = none', validation.bounded(0.0, 10.0))
    wheel_radius: float = setting(
        0.0, 'wheel radius (m), 0 = no wheel model', validation.bounded(0.0, 10.0))
    track: float = setting(
        0.5, 'distance between the wheels (m)', validation.bounded(0.0, 20.0, low_open=True))
    max_wheel_speed: float = setting(
        0.0, 'wheel speed limit (rad/s), 0 = none', validation.bounded(0.0, 1e4))
    max_wheel_acceleration: float = setting(
        0.0, 'wheel acceleration limit (rad/s^2), 0 = none', validation.bounded(0.0, 1e5))
    track_scale: float = setting(
        1.0, 'effective / nominal track: > 1 turns less than commanded (skid steering)',
        validation.bounded(0.1, 10.0))
    speed_scale: float = setting(
        1.0, 'actual / commanded forward speed', validation.bounded(0.1, 10.0))
    twist_noise_std: list[float] = setting(
        [0.0, 0.0], 'std of the noise on the reported twist [Omega (rad/s), v (m/s)]',
        validation.bounded_array(2, 0.0, 10.0))
    odometry_drift: bool = setting(
        False, 'report odometry dead-reckoned from the noisy wheel twist (it drifts from the '
        'truth) instead of truth + pose noise', validation.boolean)


SETTINGS = settings_of(SimulatorConfig)


class UnicycleSimulator(SimulatedBaseNode):
    """Wire the unicycle model to cmd_vel, odom and /clock."""

    config: SimulatorConfig

    def __init__(self, local: LocalTopics | None = None) -> None:
        """
        Declare the parameters and build the model and its topics.

        With ``local`` (a ``stack``) the odometry, ground truth and commands go
        to and from the process's own nodes without DDS while nobody else
        subscribes (:mod:`unicycle_tracking.ros.intra_process`); the
        odometry is handed over as a task of the executor's, after what this
        step published on DDS (/clock), never inside the answer that stepped it.
        """
        super().__init__('unicycle_simulator', SimulatorConfig, 'simulator')
        p = self.config
        self.model = build_model(p)
        self.steps_per_odometry = (1 if p.odom_rate_hz == 0.0
                                   else max(1, round(p.rate_hz / p.odom_rate_hz)))
        self.steps_since_odometry = 0
        self.delivery = TaskDelivery()  # the odometry, after this step's /clock
        self.local = local
        command_subscription = self.create_base_topics(local)
        if local is not None:
            local.subscribe(command_subscription, self.on_command)
        self.start_time(round(1e9 / p.rate_hz), 1.0 / p.rate_hz)

    # --- the model --------------------------------------------------------
    def odometry(self) -> tuple[Pose, UnicycleInput]:
        """Return the reported pose (noise, drift) and twist."""
        return self.model.measured_pose(), self.model.reported

    def ground_truth(self) -> tuple[Pose, UnicycleInput]:
        """Return the true pose and the twist applied."""
        return self.model.pose, self.model.applied

    def hold_command(self, command: UnicycleInput) -> None:
        """Hold ``command`` from now on (from now + latency with a latency)."""
        self.model.set_command(command, self.now_ns() * 1e-9)

    def step_to_next_odometry(self) -> None:
        """Lockstep: integrate the steps to the next odometry instant, publishing what is due."""
        for _ in range(self.steps_per_odometry):
            self.advance()

    # --- time -------------------------------------------------------------
    def publish_state(self) -> None:
        """Publish /clock (simulated time), then hand over the odometry and ground truth."""
        self.steps_since_odometry = 0
        super().publish_state()
        if self.executor is not None:  # in process: kept until the executor spins
            self.delivery.post(self.executor)

    def send(self, publisher: EncodingPublisher, fields: OdometryFields) -> None:
        """Keep ``fields`` for the process's own subscribers, or publish them on DDS now."""
        self.delivery.publish(publisher, fields)

    def step_and_publish(self, t: float, dt: float) -> None:
        """Integrate one step; publish the odometry when its rate says so (/clock always)."""
        self.model.step(t, dt)
        self.steps_since_odometry += 1
        if self.steps_since_odometry >= self.steps_per_odometry or self.finished_now():
            self.publish_state()
        elif self.clock.simulated:
            self.clock_publisher.publish(encode_clock(self.now_ns()))

    def finished_now(self) -> bool:
        """Return True when a simulated clock has reached its duration."""
        return self.clock.finished

    def advance(self) -> None:
        """Integrate one simulated step with the held command and publish what is due."""
        if not self.subscribers.check() or self.clock.finished:
            return  # not started, or done (in one process with others, spun on at exit)
        self.step_and_publish(self.clock.advance(), self.clock.step)

    def tick_real_time(self) -> None:
        """Real-time mode: integrate over the wall time since the last tick."""
        if not self.subscribers.check():
            self.clock.tick(time.monotonic())  # time starts with the first publication
            return
        self.step_and_publish(self.now_ns() * 1e-9, self.clock.tick(time.monotonic()))

    def on_exit(self) -> None:
        """Leave the process's own topics; let reliable subscribers acknowledge the last ones."""
        if self.local is not None:  # as a node that left the executor: no more commands
            self.local.leave(self)
        super().on_exit()


def build_model(p: SimulatorConfig) -> UnicycleModel:
    """Return the unicycle of ``p``: its start, command limits, impairments and noise."""
    limits = CommandLimits(*(from_parameter(value) for value in (
        p.max_angular_speed, p.max_linear_speed, p.max_angular_acceleration,
        p.max_linear_acceleration)))
    impairments = Impairments(
        p.latency, p.actuator_lag, p.wheel_radius, p.track,
        from_parameter(p.max_wheel_speed), from_parameter(p.max_wheel_acceleration),
        p.track_scale, p.speed_scale, tuple(p.twist_noise_std), p.odometry_drift)
    return UnicycleModel(Pose(*p.initial_pose), p.cmd_timeout, limits,
                         tuple(p.odom_noise_std), p.noise_seed, impairments)


def main(argv: list[str] | None = None) -> int:
    return run('unicycle_simulator', UnicycleSimulator, __doc__, SETTINGS, argv,
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
