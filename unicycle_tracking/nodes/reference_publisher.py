# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
reference_publisher: publishes a feasible unicycle reference X_d(t), u_d(t).

Topics (relative names; remap or push into a namespace with ``-r __ns:=/robot1``):

* ``reference`` (nav_msgs/Odometry): pose X_d(t) in ``frame_id``, body twist
  (v_d, 0, Omega_d) in ``child_frame_id``, stamped with the time it describes;
* ``reference_path`` (nav_msgs/Path, transient local): one whole lap, for
  RViz and Foxglove, each pose stamped with its time along the lap.

A managed (lifecycle) node: configure reads and checks the parameters and
builds the curve; activate starts the reference's clock (t = 0 at the first
publication after activation); deactivate pauses it (nothing is published;
activated again, the reference continues from where it stopped); cleanup
forgets it; shutdown ends the process. With ``autostart`` (default) it
configures and activates itself.

Start and stop on command: the ``start`` and ``stop`` services
(std_srvs/Trigger) run and hold the reference, which slows to a stand (or
speeds up) over ``pause_ramp`` seconds where it is, by a time-scaling of the
reference (:mod:`unicycle_tracking.core.trajectory.time_scaling`): the path stays the
same, driven slower. Pause instead of sprint: with ``max_lag`` the same
happens while the robot's ``odom`` is further than ``max_lag`` from the
reference or older than ``odom_timeout``, so a robot that fell behind is
never asked to catch up at full speed. (Lifecycle deactivate is the other
way to stop: the reference is then not published at all.)

With ``start_at_robot`` the node, once active, first waits for one ``odom``
message (sensor-data QoS: best-effort and reliable drivers alike) and moves
the whole curve rigidly so that it starts at the robot's pose (for a real
robot, wherever it stands); t = 0 is then that odometry's stamp. Otherwise
t = 0 is the first publication unless ``start_time`` (node-clock seconds)
says otherwise; with ``use_sim_time`` the node follows ``/clock`` and
publishes nothing before it has heard ``/clock`` once (ROS time reads 0
until then; a /clock reader that discovery matches late would miss the
first steps of a lockstep simulator, whose controller waits for the first
reference sample however long it takes, and only ``reference_wait`` for
each one after it). While the
clock stands still (a lockstep simulator waiting for its first command) the
current samples are re-sent every 0.1 s of wall time, so a controller that
starts late still gets the sample it waits for. With ``wait_for_subscribers``
= n nothing is published (and t = 0 does not start) until ``reference`` has n
matched subscriptions. Which samples go out when, the holds, the lag and the
plans are :class:`unicycle_tracking.core.trajectory.timeline.ReferenceTimeline`'s
decisions; this node wires topics, services and timers to it.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import pathlib
import sys
import time
from typing import Any

from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from unicycle_tracking.bag.errors import BagError
from unicycle_tracking.bag.trajectory import timed_poses_from_bag
from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting, settings_of
from unicycle_tracking.core.geometry.plausibility import MAX_POSITION
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.trajectory.path_timing import load_waypoints, MotionLimits
from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
from unicycle_tracking.core.trajectory.references import (
    make_reference, PAPER_ANGULAR_FREQUENCY, PAPER_SEMI_AXES, REFERENCES)
from unicycle_tracking.core.trajectory.time_scaling import TimeScaling
from unicycle_tracking.core.trajectory.timed_poses import load_timed_poses
from unicycle_tracking.core.trajectory.timeline import (
    check_plausible, LagRule, PATH_TIMINGS, PlanTiming, Reference, ReferenceTimeline, Sample)
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.cdr import encode_odometry_fields, OdometryFields
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.conversions import (
    BadMessage, pose_stamped_msg, read_odometry, read_path, report_dropped, to_nanoseconds,
    to_stamp)
from unicycle_tracking.ros.graph import SubscriberWait, SubscriberWaitConfig
from unicycle_tracking.ros.intra_process import in_process, LocalTopics
from unicycle_tracking.ros.messages import CLOCK_QOS, ODOMETRY_QOS, per_step_depth
from unicycle_tracking.ros.parameters import ParameterError, read_config
from unicycle_tracking.ros.runner import AUTOSTART, ManagedLifecycleNode, run

PATH_SAMPLES = 400
FILE_TRAJECTORIES = ('file', 'waypoints', 'bag')
RESEND_AFTER = 0.1  # s of wall time without a publication
MAX_CATCH_UP_NS = 1_000_000_000  # a longer gap restarts the grid instead of a burst
LOOKAHEAD = 0.1  # s: ten steps of a 100 Hz loop


@dataclass(frozen=True)
class ReferenceConfig(SubscriberWaitConfig):
    """The reference: its curve or plan, its timing, when it starts and pauses."""

    trajectory: str = setting(
        'ellipse', 'shape of the reference curve; file: the timed poses of trajectory_file; '
        'waypoints: the x,y[,theta] points of trajectory_file; bag: a recorded run in '
        'trajectory_file; path: each nav_msgs/Path on plan (waypoints and path are timed by '
        'path_timing, under path_limits)',
        validation.one_of((*REFERENCES, *FILE_TRAJECTORIES, 'path')))
    trajectory_file: str = setting(
        '', 'with trajectory file: a CSV (t,x,y,theta) or YAML file of timed poses of a unicycle '
        'motion (t = 0 is its first row); with waypoints: a CSV (x,y or x,y,theta) or YAML file '
        'of points (the first and last theta are the start and end headings); with bag: a '
        'recorded bag directory whose bag_topic is retraced, re-timed to start now (with '
        'start_at_robot: moved to the robot); after its end the reference stands still',
        validation.optional_text)
    bag_topic: str = setting(
        '/odom', 'with trajectory bag: the recorded topic (nav_msgs/Odometry) whose poses are '
        'retraced', validation.text)
    path_limits: list[float] = setting(
        [0.5, 0.5, 1.0, 1.0], 'limits of a waypoints or path reference: [v (m/s), dv/dt (m/s^2), '
        'Omega (rad/s), dOmega/dt (rad/s^2)]',
        validation.bounded_array(4, 0.0, 100.0, low_open=True))
    path_tolerance: float = setting(
        0.01, 'a waypoints or path reference keeps within this (m) of the given points (smooth: '
        'half for the points dropped, half for the rounding of each vertex; stop: the points '
        'dropped)',
        validation.bounded(0.0, 10.0, low_open=True))
    path_timing: str = setting(
        'smooth', 'how waypoints and paths are driven: smooth = along the tangent, slowing only '
        'for curvature, cusps and the goal, a new plan taken over at speed; stop = straight '
        'segments with a turn in place at every vertex left after simplifying',
        validation.one_of(PATH_TIMINGS))
    path_lateral_acceleration: float = setting(
        1.0, 'with path_timing smooth: bound on v^2 kappa (m/s^2)',
        validation.bounded(0.01, 100.0))
    semi_axes: list[float] = setting(
        list(PAPER_SEMI_AXES), '[a, b] in m (a circle uses a as its radius)',
        validation.bounded_array(2, 0.0, 1e4, low_open=True))
    angular_frequency: float = setting(
        PAPER_ANGULAR_FREQUENCY, 'h in rad/s: the curve parameter is direction * h * t + phase',
        validation.bounded(0.0, 100.0, low_open=True))
    origin: list[float] = setting(
        [0.0, 0.0], 'centre [x, y] of the curve in frame_id (m)',
        validation.bounded_array(2, -MAX_POSITION, MAX_POSITION))
    phase: float = setting(
        0.0, 'curve parameter at t = 0 (rad)', validation.bounded(-2 * math.pi, 2 * math.pi))
    direction: int = setting(1, 'sense of travel', validation.direction)
    rate_hz: float = setting(
        100.0, 'publication rate (Hz)', validation.bounded(0.0, 1000.0, low_open=True))
    frame_id: str = setting('odom', 'frame of the reference pose', validation.text)
    child_frame_id: str = setting('reference', 'frame of the reference twist', validation.text)
    start_time: float = setting(
        -1.0, 'node-clock time (s) at which t = 0; negative: at the first publication',
        validation.bounded(-1.0, 1e10))
    wait_for_start: bool = setting(
        False, 'start held: the reference stands at its start until the start service (then '
        'speeds up over pause_ramp)', validation.boolean)
    start_at_robot: bool = setting(
        False, 'wait for odom and start the curve at the robot', validation.boolean)
    lookahead: float = setting(
        LOOKAHEAD, 'publish each sample this far ahead of the clock (s): a reference is a plan, '
        'known ahead; the controller then always has the exact sample at its odometry stamp and '
        'the one after (discrete feed-forward)', validation.bounded(0.0, 10.0))
    max_lag: float = setting(
        math.nan, 'pause instead of sprint: when the robot is further than this (m) from the '
        "reference, or its odom is older than odom_timeout, the reference's time slows to a hold "
        'and runs on once the robot is within half of it; NaN = off (odom is then not needed)',
        validation.optional_bounded(1e3))
    odom_timeout: float = setting(
        0.5, 'with max_lag: odometry older than this (s, node clock) holds the reference',
        validation.bounded(0.0, 10.0, low_open=True))
    pause_ramp: float = setting(
        1.0, 'seconds over which the reference slows from full speed to a hold (start/stop '
        'services, max_lag), and speeds up again', validation.bounded(0.0, 60.0, low_open=True))


SETTINGS = AUTOSTART + settings_of(ReferenceConfig)


class ReferencePublisher(ManagedLifecycleNode):
    """Publish the reference and its path."""

    def __init__(self, polled: bool = False, local: LocalTopics | None = None,
                 **node_options: Any) -> None:
        """
        Declare the parameters (``polled``: a fleet calls the periodic methods, no timers).

        A fleet polls all its robots' :meth:`publish_due` and
        :meth:`resend_if_quiet` from one timer each: one timer event a step
        instead of one per robot (rclpy's timers cost a fleet of 40 robots a
        fifth of its core). The grid says what is due, so the samples are
        the same. With ``local`` the samples go to the process's own
        controller without DDS while nobody else subscribes
        (:mod:`unicycle_tracking.ros.intra_process`).
        """
        super().__init__('reference_publisher', **node_options)
        self.polled = polled
        self.local = local
        self.declare_settings(settings_of(ReferenceConfig))
        self.timeline: ReferenceTimeline | None = None

    # --- lifecycle --------------------------------------------------------
    def configure(self) -> None:
        """Read the parameters, build the curve, create the topics (nothing sent yet)."""
        p = self.config = read_config(self, ReferenceConfig)
        if p.trajectory == 'path' and p.start_at_robot:
            raise ParameterError("parameter 'start_at_robot': got True, allowed: false with "
                                 "trajectory 'path' (a plan is already where it is to be driven)")
        self.timeline = build_timeline(p)
        sim_time = bool(self.get_parameter('use_sim_time').value)
        self.create_outputs(p, sim_time)
        if not self.polled:
            self.create_timers(p)
        self.create_inputs(p, sim_time)

    def create_outputs(self, p: ReferenceConfig, sim_time: bool) -> None:
        """Create ``reference`` (its samples) and the latched ``reference_path`` (the lap)."""
        # keep a whole lookahead burst (11 samples by default) until acknowledged: with the
        # default depth of 10 a fast burst overwrote its own first sample
        burst = int(p.lookahead * p.rate_hz) + 1
        depth = per_step_depth(sim_time)
        self.publisher = self.create_publisher(Odometry, 'reference', max(depth, 2 * burst))
        self.samples = in_process(self.local, self.publisher, encode_odometry_fields)
        self.subscribers = SubscriberWait(self.publisher, p.wait_for_subscribers)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)
        self.path_publisher = self.create_publisher(Path, 'reference_path', latched)
        self.entities = [self.publisher, self.path_publisher]

    def create_timers(self, p: ReferenceConfig) -> None:
        """Publish what is due every 1 / rate_hz; re-send every RESEND_AFTER of wall time."""
        self.entities += [self.create_timer(1.0 / p.rate_hz, self.publish_due),
                          self.create_timer(RESEND_AFTER, self.resend_if_quiet,
                                            clock=Clock(clock_type=ClockType.STEADY_TIME))]

    def create_inputs(self, p: ReferenceConfig, sim_time: bool) -> None:
        """Subscribe what the reference listens to (odom, /clock, plan); serve start and stop."""
        if p.start_at_robot or self.timeline.lag is not None:
            self.entities.append(self.create_subscription(
                Odometry, 'odom', self.on_odometry, ODOMETRY_QOS))
        self.clock_heard = not sim_time
        if sim_time:
            self.entities.append(self.create_subscription(
                ClockMsg, '/clock', self.on_clock, CLOCK_QOS, raw=True))
        self.entities += [self.create_service(Trigger, 'start', self.on_start),
                          self.create_service(Trigger, 'stop', self.on_stop)]
        if p.trajectory == 'path':
            self.entities.append(self.create_subscription(Path, 'plan', self.on_plan, 10))

    def on_activate(self, state: object) -> TransitionCallbackReturn:
        """Start (or continue) the reference's clock."""
        self.timeline.resume(self.get_clock().now().nanoseconds)
        return super().on_activate(state)

    def on_deactivate(self, state: object) -> TransitionCallbackReturn:
        """Pause the reference: nothing is published until activated again."""
        self.timeline.pause(self.get_clock().now().nanoseconds)
        return super().on_deactivate(state)

    def on_cleanup(self, state: object) -> TransitionCallbackReturn:
        """Destroy the topics and timers; forget the curve and its clock."""
        self.timeline = None
        return super().on_cleanup(state)

    def on_shutdown(self, state: object) -> TransitionCallbackReturn:
        """Stop publishing and end the process."""
        self.timeline = None
        return super().on_shutdown(state)

    # --- input ------------------------------------------------------------
    def on_clock(self, _: bytes) -> None:
        """Note that /clock has been heard (simulated time)."""
        self.clock_heard = True

    def on_odometry(self, msg: Odometry) -> None:
        """Hand the robot's pose to the timeline (start_at_robot, max_lag)."""
        if self.timeline is None or self.timeline.paused:
            return
        try:
            _, pose, _ = read_odometry(msg, self.config.frame_id, None)
        except BadMessage as error:
            report_dropped(self, 'odometry', error)
            return
        for line in self.timeline.on_odometry(to_nanoseconds(msg.header.stamp), pose):
            self.get_logger().info(line)

    def on_start(self, request: Trigger.Request, response: Trigger.Response
                 ) -> Trigger.Response:
        """Trigger start: the reference runs (speeding up over pause_ramp)."""
        return self._trigger(response, self.timeline.start if self.timeline else None)

    def on_stop(self, request: Trigger.Request, response: Trigger.Response
                ) -> Trigger.Response:
        """Trigger stop: the reference slows to a hold over pause_ramp, where it is."""
        return self._trigger(response, self.timeline.stop if self.timeline else None)

    def _trigger(self, response: Trigger.Response, action: Any) -> Trigger.Response:
        if action is None or self.timeline.paused:
            response.success, response.message = False, 'inactive: activate the node first'
            return response
        response.success, response.message = True, action()
        return response

    def on_plan(self, msg: Path) -> None:
        """
        Drive a new plan (:meth:`ReferenceTimeline.new_plan`: taken over at speed).

        A plan in another frame, with an implausible pose or fewer than 2
        distinct points is dropped with one line; the reference goes on.
        """
        try:
            line = self.timeline.new_plan(read_path(msg, self.config.frame_id))
        except (BadMessage, ValueError) as error:
            report_dropped(self, 'plan', error)
            return
        self.get_logger().info(line)

    # --- output -----------------------------------------------------------
    def ready(self) -> bool:
        """Return True when the timeline may publish (clock heard, subscribers there)."""
        return (self.timeline is not None and self.clock_heard and self.timeline.ready()
                and self.subscribers.check())

    def publish_due(self) -> bool:
        """Publish every sample the timeline says is due; return whether anything was sent."""
        if not self.ready():
            return False
        now_ns = clock_ns(self.get_clock())
        samples = self.timeline.due(now_ns, time.monotonic())
        self.publish(samples, now_ns)
        return bool(samples)

    def resend_if_quiet(self) -> None:
        """Re-send the samples from now to now + lookahead while the clock stands still."""
        if self.ready():
            now_ns = clock_ns(self.get_clock())
            self.publish(self.timeline.resend(now_ns, time.monotonic()), now_ns)

    def publish(self, samples: list[Sample], now_ns: int) -> None:
        """Publish the lap if it is new, then the samples (their fields: no message object)."""
        if self.timeline.path_changed:
            self.publish_path(now_ns)
        frame, child = self.config.frame_id, self.config.child_frame_id
        for sample in samples:
            self.samples.publish(OdometryFields.from_planar(
                sample.stamp_ns, frame, child, sample.pose, sample.control_input))

    def publish_path(self, now_ns: int) -> None:
        """
        Publish one lap as a latched nav_msgs/Path, each pose stamped with its time.

        Pose i is stamped now + t_i, t_i its time along the lap: the path
        carries the reference's timing and period, which is what a
        controller with ``error_origin_mode: auto`` needs.
        """
        reference = self.timeline.reference
        t = np.linspace(0.0, reference.period, PATH_SAMPLES + 1)
        poses = reference.pose(t)
        path = Path()
        path.header.frame_id = self.config.frame_id
        path.header.stamp = to_stamp(now_ns)
        path.poses = [pose_stamped_msg(Pose(x, y, theta), now_ns + round(t_i * 1e9),
                                       self.config.frame_id)
                      for t_i, x, y, theta in zip(t.tolist(), *(f.tolist() for f in poses))]
        self.path_publisher.publish(path)
        self.timeline.path_changed = False


def build_timeline(p: ReferenceConfig) -> ReferenceTimeline:
    """
    Return the timeline of ``p``: its reference, grid, time-scaling, lag rule and plans.

    With ``wait_for_start`` it starts held.
    """
    plans = PlanTiming(MotionLimits(*p.path_limits), p.path_lateral_acceleration,
                       p.path_tolerance, p.path_timing)
    reference = load_reference(p, plans)
    grid = SampleGrid(round(1e9 / p.rate_hz), round(p.lookahead * 1e9), MAX_CATCH_UP_NS,
                      None if p.start_time < 0.0 else round(p.start_time * 1e9))
    lag = None if math.isnan(p.max_lag) else LagRule(p.max_lag, p.odom_timeout)
    timeline = ReferenceTimeline(
        reference, grid, TimeScaling(p.pause_ramp, 0.0 if p.wait_for_start else 1.0), lag,
        plans if p.trajectory == 'path' else None, p.start_at_robot, RESEND_AFTER)
    if p.wait_for_start:
        timeline.stop()
    return timeline


def load_reference(p: ReferenceConfig, plans: PlanTiming) -> Reference | None:
    """
    Return the reference ``p`` names, checked plausible; None for ``path`` (until a plan).

    A file's timed poses, a bag's recorded run, waypoints timed by ``plans``,
    or a curve; one that cannot be read or is implausible is a ParameterError.
    """
    reference = None
    try:
        if p.trajectory in FILE_TRAJECTORIES:
            file = pathlib.Path(p.trajectory_file)
            if p.trajectory == 'file':
                reference = load_timed_poses(file)
            elif p.trajectory == 'bag':
                reference = timed_poses_from_bag(file, p.bag_topic)
            else:
                reference = plans.timed(load_waypoints(file))
        elif p.trajectory != 'path':
            reference = make_reference(
                p.trajectory, semi_axes=tuple(p.semi_axes),
                angular_frequency=p.angular_frequency, origin=tuple(p.origin),
                phase=p.phase, direction=p.direction)
        if reference is not None:
            check_plausible(reference)
    except (ValueError, BagError) as error:
        name = 'trajectory_file' if p.trajectory in FILE_TRAJECTORIES else 'trajectory'
        raise ParameterError(f"parameter '{name}': {error}") from None
    return reference


def main(argv: list[str] | None = None) -> int:
    return run('reference_publisher', ReferencePublisher, __doc__, SETTINGS, argv,
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
