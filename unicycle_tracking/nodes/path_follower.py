# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
path_follower: Nav2's controller server, with this package's laws: serves ``follow_path``.

Started instead of Nav2's ``controller_server``, under its lifecycle
manager (a lifecycle node with a bond heartbeat, as Nav2's servers have),
it serves the ``follow_path`` action (nav2_msgs/action/FollowPath) that
``bt_navigator`` sends a planner's path to, reads ``odom`` (nav_msgs/Odometry,
sensor-data QoS), TF (``/tf``, ``/tf_static``) and ``speed_limit``
(nav2_msgs/SpeedLimit, as Nav2's speed filter publishes it), and publishes
``cmd_vel`` (Twist, or TwistStamped with ``stamped_cmd_vel``).

A goal's path (any frame TF knows, e.g. ``map``) becomes a reference in its
own frame -- timed along its tangent (``path_timing`` smooth: vertices
rounded within ``path_tolerance``, speed bounded by the limits below,
slowing only for curvature, cusps and the goal) -- and every sample is moved
into ``odom_frame_id`` with the *latest* transform each time it is used, so
an AMCL correction of ``map -> odom`` moves the reference with it. A new goal
while one runs (Nav2 replans about once a second) takes over at the
reference's pose, heading and speed, without braking; the goal it replaces
ends aborted with error code NONE. A speed limit (m/s, or percent of
``max_linear_speed``; 0 lifts it) bounds the commands and drives the rest
of the reference within it (:meth:`ReferenceTimeline.limit_speed`); lifted,
the speed comes back within the acceleration limits.

Results, with Nav2's error codes (FollowPath.Result):

* NONE: the robot is within ``xy_goal_tolerance`` / ``yaw_goal_tolerance``
  of the path's last pose, with the reference there too;
* INVALID_PATH: an empty path, one pose without a usable orientation, a non-finite
  or implausible pose;
* INVALID_CONTROLLER: a ``controller_id``, ``goal_checker_id`` or
  ``progress_checker_id`` that is neither empty nor one of
  ``controller_plugins`` / ``goal_checker_plugins`` /
  ``progress_checker_plugins``;
* TF_ERROR: no transform from the path's frame to ``odom_frame_id``, or
  one older than ``transform_tolerance``, for longer than
  ``failure_tolerance`` (a new goal waits ``TF_GRACE`` for its first);
* NO_VALID_CONTROL: no valid command from the law (non-finite, beyond any
  wheeled robot) for longer than ``failure_tolerance``;
* FAILED_TO_MAKE_PROGRESS: the robot moved less than
  ``required_movement_radius`` in ``movement_time_allowance`` of moving
  reference (Nav2's SimpleProgressChecker);
* UNKNOWN: the node was deactivated or is shutting down, or following
  the path raised an error (a defect: its one line is the result's
  message and the log's error line; the traceback is logged at debug);
* a cancel: the robot is sent a zero command.

Feedback at ``controller_frequency``: ``distance_to_goal`` (m, the length
of the path left from the robot's projection on it, as Nav2's) and
``speed`` (m/s, the last command's v).
When a goal ends the controller sends ``idle_zeros`` zero commands and
then nothing: cmd_vel is free for teleop, a mux or another controller.
Every safety rule of docs/safety.md holds: the command path
(odometry, watchdog, limits, plausibility, SIGINT a zero, live parameters,
``/diagnostics``, ``tracking_error``) is
:class:`~unicycle_tracking.ros.commanding_node.CommandingNode`'s, the same
as ``tracking_controller``'s; its parameters are this node's too, with
defaults for a robot (the RAMSETE law, measured the closest on planner paths;
no reversing; limits on).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace
import math
import sys
import threading
import time
import traceback
from typing import Any, Mapping, NamedTuple

from geometry_msgs.msg import PolygonStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.action import CancelResponse, GoalResponse
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import from_values, setting, settings_of
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.loop.collision import (
    CollisionConfig, CollisionWatch, committed_tau)
from unicycle_tracking.core.loop.goal_checks import (
    FailureTolerance, GoalChecker, PathLength, ProgressChecker)
from unicycle_tracking.core.loop.health import GraphFacts
from unicycle_tracking.core.loop.loop_config import (
    build_loop, tracking_config, TRACKING_SETTINGS, TrackingConfig)
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.loop.speed_limit import allowed_speed, NO_SPEED_LIMIT
from unicycle_tracking.core.loop.tracking import LAW_FAILURES, TrackingLoop
from unicycle_tracking.core.loop.transform_watch import TransformWatch
from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
from unicycle_tracking.core.trajectory.time_scaling import TimeScaling
from unicycle_tracking.core.trajectory.timeline import (
    PATH_TIMINGS, PlanTiming, ReferenceTimeline, WaitRule)
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.action_thread import ActionThread
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.commanding_node import CommandingNode
from unicycle_tracking.ros.conversions import BadMessage, read_path, report_dropped
from unicycle_tracking.ros.costmap import footprint_msg, read_grid, read_update
from unicycle_tracking.ros.graph import matched_subscriptions
from unicycle_tracking.ros.runner import AUTOSTART, one_line, run

BOND_TOPIC = 'bond'  # Nav2's lifecycle_manager and servers: bond id = node name
BOND_HEARTBEAT_PERIOD = 0.1  # s, as nav2_util::LifecycleNode
BOND_HEARTBEAT_TIMEOUT = 4.0  # s, the manager's default bond_timeout
PERIOD_NS = 10_000_000  # the reference's sample grid: 100 Hz
LOOKAHEAD_NS = 100_000_000  # samples sent ahead of the clock (discrete feed-forward)
TF_GRACE = 1.0  # s a new goal may wait for its first transform before TF_ERROR
# poses of a path taken in: 2.5 km at 5 cm; its timing from the reference's state then
# takes at most about 60 ms between two commands (measured), its reading happens off them
MAX_PATH_POSES = 50_000
FREE_CHUNK = 10_000  # poses of a refused path freed at a time (each a short pause)
ANSWER_TIMEOUT = 1.0  # s the goals may take to be answered when the node stops
WAIT_SLICE = 0.2  # s between two looks of a waiting goal at the node's state
WAIT = WaitRule()
RAMP = 0.5  # s: the reference's rate ramps from full speed to a stand in this time


@dataclass(frozen=True)
class FollowerConfig:
    """Nav2's controller-server settings: goal, progress, TF, timing of the path."""

    xy_goal_tolerance: float = setting(
        0.25, 'goal reached within this distance (m) of the last pose',
        validation.bounded(0.0, 100.0, low_open=True))
    yaw_goal_tolerance: float = setting(
        0.25, 'goal reached within this heading (rad) of the last pose',
        validation.bounded(0.0, math.pi, low_open=True))
    required_movement_radius: float = setting(
        0.5, 'progress checker: the robot must move this far (m) ...',
        validation.bounded(0.0, 100.0, low_open=True))
    movement_time_allowance: float = setting(
        10.0, '... within this much time (s) of its goal (turns in place the plan asks for '
        'excepted), else FAILED_TO_MAKE_PROGRESS', validation.bounded(0.0, 3600.0, low_open=True))
    transform_tolerance: float = setting(
        0.1, 'the transform from the path frame to odom_frame_id may be this much (s) later '
        "than its publisher's period (TF_ERROR beyond)",
        validation.bounded(0.0, 100.0, low_open=True))
    controller_frequency: float = setting(
        20.0, 'rate (Hz) of the reference samples, TF lookups, checks and feedback (commands '
        'answer every odometry)', validation.bounded(1.0, 1000.0))
    path_timing: str = setting(
        'smooth', 'smooth: along the tangent, slowing for curvature, cusps and the goal; stop: '
        'straight segments with turns in place at every vertex',
        validation.one_of(PATH_TIMINGS))
    path_tolerance: float = setting(
        0.05, 'the reference keeps within this (m) of the path: half for simplifying it, half '
        "for rounding its vertices (a grid planner's kinks are a few cm: one cell of Nav2's "
        'default costmap)',
        validation.bounded(0.0, 10.0, low_open=True))
    max_lateral_acceleration: float = setting(
        1.0, 'bound on v^2 kappa along the path (m/s^2)', validation.bounded(0.01, 100.0))
    path_speed_fraction: float = setting(
        0.9, 'the path is timed at this fraction of each speed and acceleration limit (the '
        'law keeps the rest to correct errors)', validation.bounded(0.1, 1.0))
    failure_tolerance: float = setting(
        0.0, 'how long (s) the controller may fail in a row -- no usable transform, or no '
        'valid command from the law -- before the goal ends TF_ERROR or NO_VALID_CONTROL '
        '(Nav2: -1 for ever, 0 at the first failure); a new goal waits up to 1 s for its '
        'first transform either way', validation.duration_or_forever(3600.0))
    controller_plugins: list[str] = setting(
        ['FollowPath'], "the controller ids a goal may ask for (Nav2's controller_plugins): "
        "each is this node's law; an empty id is accepted, another is INVALID_CONTROLLER",
        validation.text_array)
    goal_checker_plugins: list[str] = setting(
        ['general_goal_checker'], 'the goal checker ids a goal may ask for (as '
        'controller_plugins)', validation.text_array)
    progress_checker_plugins: list[str] = setting(
        ['progress_checker'], 'the progress checker ids a goal may ask for (as '
        'controller_plugins)', validation.text_array)


# the tracking controller's settings, with defaults for a robot that follows plans
ROBOT_DEFAULTS = {'controller': 'ramsete', 'allow_reversing': False, 'idle_zeros': 3,
                  'max_linear_speed': 0.5, 'max_angular_speed': 1.0,
                  'max_linear_acceleration': 1.0, 'max_linear_deceleration': 1.0,
                  'max_angular_acceleration': 2.0, 'wait_for_reference': False}
TRACKING = tuple(replace(item, default=ROBOT_DEFAULTS[item.name])
                 if item.name in ROBOT_DEFAULTS else item for item in TRACKING_SETTINGS)
CONFIGURE = TRACKING + settings_of(FollowerConfig) + settings_of(CollisionConfig)
SETTINGS = AUTOSTART + CONFIGURE
LIMITS = ('max_linear_speed', 'max_linear_acceleration', 'max_angular_speed',
          'max_angular_acceleration')


class Setup(NamedTuple):
    """What the parameters make: the loop's and the follower's configuration, the timing."""

    tracking: TrackingConfig
    config: FollowerConfig
    loop: TrackingLoop
    plans: PlanTiming
    collision: CollisionConfig


def setup(values: Mapping[str, Any]) -> Setup:
    """Return what checked parameter values make; ValueError (one line) for what cannot run."""
    tracking = tracking_config(values)
    if tracking.error_origin_mode == 'auto':
        raise ValueError("parameter 'error_origin_mode': auto needs a lap on reference_path, "
                         'which a followed plan has not: follow or fixed')
    config = from_values(FollowerConfig, values)
    limits = [getattr(tracking, name) for name in LIMITS]
    if not all(math.isfinite(v) and v > 0.0 for v in limits):
        raise ValueError(f"the speed and acceleration limits ({', '.join(LIMITS)}) must all "
                         'be set: the path is timed within them')
    fraction = config.path_speed_fraction
    plans = PlanTiming(MotionLimits(*(fraction * v for v in limits)),
                       fraction * config.max_lateral_acceleration, config.path_tolerance,
                       config.path_timing)
    return Setup(tracking, config, build_loop(tracking), plans,
                 from_values(CollisionConfig, values))


class Ending(NamedTuple):
    """How a goal ends: ``how`` one of succeed / abort / canceled, and its result."""

    how: str
    code: int
    message: str


class Goal:
    """A goal taken in: its handle, path (or the error code and why it cannot be followed)."""

    def __init__(self, handle: Any, frame: str, waypoints: Waypoints | None = None,
                 end: Pose | None = None, error: tuple[int, str] | None = None) -> None:
        self.handle, self.frame, self.waypoints, self.end = handle, frame, waypoints, end
        self.error = error
        # the path length left, for the feedback (made here: off the control loop)
        self.length = PathLength(waypoints.points) if waypoints is not None else None
        self.start_ns = 0
        self.ending: Ending | None = None
        self.ended = threading.Event()

    def finish(self, how: str, code: int, message: str) -> None:
        """End the goal (its execute callback answers): once; later endings are ignored."""
        if self.ending is None:
            self.ending = Ending(how, code, message)
            self.ended.set()


class PathFollower(CommandingNode):
    """The command path of :class:`CommandingNode`, its reference from the goals' paths."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__('path_follower', CONFIGURE, **node_options)
        self.goal: Goal | None = None
        self.inbox: deque[Goal] = deque()  # goals taken in, for the control loop to start
        self.goals: ActionThread | None = None
        self.answering: set[bytes] = set()  # the goal ids of execute callbacks not yet returned
        self.bond = None
        self.tf_listener = None
        self.closing = False

    def setup(self, values: Mapping[str, Any]) -> Setup:
        """Return the loop's and the follower's configuration of checked values."""
        return setup(values)

    # --- lifecycle --------------------------------------------------------
    def configure_source(self, made: Setup) -> None:
        """Create the action server, TF and the tick; cmd_vel stays free until a goal."""
        import tf2_ros  # where the feature needs it: the paper study runs without tf2
        self.config, self.plans = made.config, made.plans
        self.gate.release()  # no goal yet: nothing to command, cmd_vel is free
        self.goal_checker = GoalChecker(self.config.xy_goal_tolerance,
                                        self.config.yaw_goal_tolerance)
        self.progress = ProgressChecker(self.config.required_movement_radius,
                                        self.config.movement_time_allowance)
        self.limits, self.speed_request = made.loop.limits, (NO_SPEED_LIMIT, False)
        self.failures = FailureTolerance(self.config.failure_tolerance)
        self.timeline = self.new_timeline()
        self.tf_watch = TransformWatch(self.config.transform_tolerance, TF_GRACE)
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer, self)
        self.entities.append(self.create_timer(1.0 / self.config.controller_frequency,
                                               self.tick))
        from nav2_msgs.action import FollowPath
        from nav2_msgs.msg import SpeedLimit
        self.entities.append(self.create_subscription(SpeedLimit, 'speed_limit',
                                                      self.on_speed_limit, 10))
        self.watch_costmap(made)
        self.action = FollowPath
        self.closing = False
        self.goals = ActionThread(self, FollowPath, 'follow_path', execute_callback=self.execute,
                                  goal_callback=self.on_goal,
                                  cancel_callback=lambda _: CancelResponse.ACCEPT)
        self.get_logger().info(f'controller {made.tracking.controller}, path timing '
                               f'{self.config.path_timing}')

    def watch_costmap(self, made: Setup) -> None:
        """Take local_costmap/costmap and its updates (latched, as Nav2's); the footprint out."""
        from nav2_msgs.msg import CostmapUpdate
        self.collisions = CollisionWatch(
            made.collision, ramp=RAMP, tick=1.0 / self.config.controller_frequency,
            deceleration=made.plans.limits.max_linear_acceleration,
            max_speed=made.plans.limits.max_linear_speed)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)
        self.footprint_publisher = self.create_publisher(PolygonStamped, 'published_footprint',
                                                         10)
        self.entities += [
            self.create_subscription(OccupancyGrid, 'local_costmap/costmap', self.on_costmap,
                                     latched),
            self.create_subscription(CostmapUpdate, 'local_costmap/costmap_raw_updates',
                                     self.on_costmap_update, 10),
            self.footprint_publisher]

    def on_costmap(self, msg: Any) -> None:
        """Take a whole local costmap (nav_msgs/OccupancyGrid)."""
        try:
            grid = read_grid(msg)
        except BadMessage as error:
            report_dropped(self, 'local_costmap/costmap', error)
            return
        for line in self.collisions.on_grid(grid):
            self.get_logger().info(line)

    def on_costmap_update(self, msg: Any) -> None:
        """Write a costmap update (nav2_msgs/CostmapUpdate) into the costmap."""
        try:
            self.collisions.on_update(read_update(msg))
        except (BadMessage, ValueError) as error:
            report_dropped(self, 'local_costmap/costmap_raw_updates', BadMessage(str(error)))

    def reconfigure_source(self, made: Setup) -> None:
        """Time the next plan (a replan) within the new limits; keep the speed limit in force."""
        self.plans = made.plans
        self.timeline.plans = made.plans
        self.limits = made.loop.limits
        self.apply_speed_limit()

    def on_speed_limit(self, msg: Any) -> None:
        """Take a Nav2 speed limit (m/s, or percent of max_linear_speed; 0: none)."""
        if self.gate is None:
            return
        try:
            allowed_speed(msg.speed_limit, msg.percentage, self.tracking.max_linear_speed)
        except ValueError as error:
            self.get_logger().warn(f'speed_limit: {error}')
            return
        self.speed_request = (msg.speed_limit, msg.percentage)
        self.apply_speed_limit()

    def apply_speed_limit(self) -> None:
        """Bound the commands by the speed limit, and drive the rest of the reference within it."""
        speed = allowed_speed(*self.speed_request, self.tracking.max_linear_speed)
        self.gate.loop.limits = self.limits if speed is None else replace(
            self.limits, max_linear_speed=min(self.limits.max_linear_speed, speed))
        self.timeline.limit_speed(self.reference_speed_limit())

    def reference_speed_limit(self) -> float | None:
        """Return the speed (m/s) the reference may drive at under the speed limit, or None."""
        speed = allowed_speed(*self.speed_request, self.tracking.max_linear_speed)
        return None if speed is None else self.config.path_speed_fraction * speed

    def new_timeline(self) -> ReferenceTimeline:
        """Return an empty reference timeline for plans (in their own frame)."""
        line = ReferenceTimeline(None, SampleGrid(PERIOD_NS, LOOKAHEAD_NS), TimeScaling(RAMP),
                                 plans=self.plans, wait=WAIT)
        line.resume(0)
        line.limit_speed(self.reference_speed_limit())
        return line

    def on_activate(self, state: object) -> TransitionCallbackReturn:
        """Start commanding; form the bond with a lifecycle manager."""
        from bondpy.bondpy import Bond
        self.bond = Bond(self, BOND_TOPIC, self.get_name())
        self.bond.set_heartbeat_period(BOND_HEARTBEAT_PERIOD)
        self.bond.set_heartbeat_timeout(BOND_HEARTBEAT_TIMEOUT)
        self.bond.start()
        return super().on_activate(state)

    def on_deactivate(self, state: object) -> TransitionCallbackReturn:
        """End every goal (aborted), the zeros, then silence; break the bond."""
        self.end_all(self.action.Result.UNKNOWN, 'the controller was deactivated')
        done = super().on_deactivate(state)
        self.break_bond()
        return done

    def forget(self) -> None:
        """Answer the goals, destroy the action server and what configure made."""
        if self.goals is not None:
            self.end_all(self.action.Result.UNKNOWN, 'the controller is shutting down')
            self.closing = True
            self.goals.close(lambda: not self.answering, ANSWER_TIMEOUT)
            self.goals = None
        if self.tf_listener is not None:
            self.tf_listener.unregister()
            self.tf_listener = None
        super().forget()

    def break_bond(self) -> None:
        """
        Shut the bond down (the manager then sees this node leave on purpose).

        bondpy destroys its subscription and publisher behind the node's
        back, and the node's executor then fails on the subscription's dead
        handle (the process ended at every deactivate): they are destroyed
        through the node, the subscription before, the publisher after the
        bond's last message.
        """
        bond, self.bond = self.bond, None
        if bond is None:
            return
        self.destroy_subscription(bond.sub)
        bond.shutdown()
        self.destroy_publisher(bond.pub)

    # --- the action (its own thread: ros.action_thread) --------------------
    def on_goal(self, _: Any) -> GoalResponse:
        """Accept goals while active."""
        gate = self.gate
        return GoalResponse.ACCEPT if gate is not None and gate.active else GoalResponse.REJECT

    def execute(self, handle: Any) -> Any:
        """Take the path in, hand it to the control loop, and answer when the goal ends."""
        goal_id = bytes(handle.goal_id.uuid)
        self.answering.add(goal_id)
        try:
            goal = self.take_in(handle)
            if goal.error is None:
                goal.error = self.unknown_plugin(handle.request)
            self.inbox.append(goal)
            while not goal.ended.wait(WAIT_SLICE):
                if self.closing:
                    goal.finish('abort', self.action.Result.UNKNOWN, 'the controller stopped')
            how, code, message = goal.ending
            getattr(handle, how)()
            return self.action.Result(error_code=code, error_msg=message)
        finally:
            self.answering.discard(goal_id)

    def unknown_plugin(self, request: Any) -> tuple[int, str] | None:
        """Return INVALID_CONTROLLER and why for a goal naming a plugin this node does not have."""
        config = self.config
        for kind, asked, known in (
                ('controller', request.controller_id, config.controller_plugins),
                ('goal checker', request.goal_checker_id, config.goal_checker_plugins),
                ('progress checker', request.progress_checker_id,
                 config.progress_checker_plugins)):
            if asked and asked not in known:
                return (self.action.Result.INVALID_CONTROLLER,
                        f"no {kind} '{asked}' (this node has: {', '.join(known)})")
        return None

    def take_in(self, handle: Any) -> Goal:
        """
        Read a goal's path (off the control loop); a path that cannot be driven says why.

        Orientations are read as :func:`~unicycle_tracking.ros.conversions.read_path`
        does: the last pose's is the goal yaw; the others only where the path
        carries them, a planner's reversing segments driven backing up when
        ``allow_reversing`` is set (else forward, turning in place at the
        cusps). A path at one point is a turn in place to its yaw.
        """
        path, invalid = handle.request.path, self.action.Result.INVALID_PATH
        frame = path.header.frame_id or self.tracking.odom_frame_id
        if len(path.poses) > MAX_PATH_POSES:
            count = len(path.poses)
            _free_poses(path)
            return Goal(handle, frame, error=(invalid, f'invalid path: {count} poses, at most '
                                              f'{MAX_PATH_POSES} are taken'))
        try:
            waypoints = read_path(path, frame, self.tracking.allow_reversing)
            return Goal(handle, frame, waypoints, _end_pose(waypoints))
        except (BadMessage, ValueError) as error:
            return Goal(handle, frame, error=(invalid, f'invalid path: {error}'))

    def start_goal(self, new: Goal) -> None:
        """Follow a goal taken in: take over from the running one (a replan) at speed."""
        running, result = self.goal, self.action.Result
        if running is not None and running.handle.is_cancel_requested:
            self.end_goal('canceled', result.NONE, 'canceled')
            running = None
        moved = None
        if new.error is None and running is not None and running.frame != new.frame:
            moved = self.frame_moved(running.frame, new.frame)
            if isinstance(moved, str):
                new.error, moved = (result.TF_ERROR, moved), None
        if new.error is None and self.timeline.reference is None:
            new.waypoints = self.from_the_robot(new)
        if new.error is None:
            try:
                line = self.timeline.new_plan(new.waypoints, moved)
            except ValueError as error:
                new.error = (result.INVALID_PATH, f'invalid path: {error}')
            except Exception as error:  # noqa: B902 - a defect in the timing ends the goal only
                self.get_logger().error(f'timing the path failed: {error!r}')
                new.error = (result.INVALID_PATH, f'the path could not be timed: {error!r}')
        if new.error is not None:  # as Nav2: the goal it was to replace ends too
            self.end_goal('abort', *new.error)
            new.finish('abort', *new.error)
            return
        if running is not None:  # no zero: the robot drives on under the new goal
            running.finish('abort', result.NONE, 'replaced by a new goal')
        else:  # as Nav2: a replacement (a replan) keeps the progress and failures counted,
            # or a robot stuck under bt_navigator's replans would never fail
            self.failures = FailureTolerance(self.config.failure_tolerance)
            self.progress.reset()
        new.start_ns = clock_ns(self.get_clock())
        self.goal = new
        self.tf_watch = TransformWatch(self.config.transform_tolerance, TF_GRACE)
        self.get_logger().info(line)

    def from_the_robot(self, goal: Goal) -> Waypoints:
        """
        Return a plan from rest that starts at the robot's own heading, when it is known.

        The reference then joins the path from where the robot faces,
        turning in place first only beyond ``ALIGNED`` (not from the first
        pose's orientation, which a planner may leave as the identity).
        """
        known = self.transform(goal.frame) if self.gate.latest is not None else None
        if known is None or isinstance(known, str):
            return goal.waypoints
        robot = se2.compose_poses(se2.invert_pose(known[0]), self.gate.latest.pose)
        return replace(goal.waypoints, start_heading=robot.theta)

    def start_from_the_robot(self, goal: Goal, robot: Pose) -> None:
        """Start the rest of the goal's path again from rest at the robot (path frame)."""
        try:
            line = self.timeline.restart(goal.waypoints.rest_from(robot))
        except ValueError:
            return  # nothing left to drive (only a heading): the progress checker decides
        self.gate.loop.references.clear()  # the reference comes back to the robot
        self.get_logger().info(f'robot short of the arrived reference: {line}, from the robot')

    def end_goal(self, how: str, code: int, message: str) -> None:
        """End the running goal (succeed / abort / canceled): the zeros, then silence."""
        goal, self.goal = self.goal, None
        if goal is None:
            return
        goal.finish(how, code, message)
        self.collisions.reset()
        self.timeline = self.new_timeline()
        self.carry_out(self.gate.end_reference(clock_ns(self.get_clock())))

    def end_all(self, code: int, message: str) -> None:
        """End the running goal and those waiting to start (aborted)."""
        self.end_goal('abort', code, message)
        while self.inbox:
            self.inbox.popleft().finish('abort', code, message)

    def transform(self, frame: str) -> tuple[Pose, int] | str:
        """Return ``frame``'s pose in odom_frame_id (latest TF) and its stamp, or why not."""
        odom = self.tracking.odom_frame_id
        if frame == odom:
            return Pose(0.0, 0.0, 0.0), 0  # stamp 0: a static transform
        from rclpy.time import Time
        try:
            stamped = self.tf_buffer.lookup_transform(odom, frame, Time())
        except Exception as error:  # noqa: B902 - tf2's lookup raises several kinds
            return f'no transform from {frame} to {odom}: {str(error).splitlines()[0]}'
        stamp = stamped.header.stamp.sec * 1_000_000_000 + stamped.header.stamp.nanosec
        t, q = stamped.transform.translation, stamped.transform.rotation
        try:
            return Pose(t.x, t.y, se2.yaw_from_quaternion(q.x, q.y, q.z, q.w)), stamp
        except ValueError as error:
            return f'the transform from {frame} to {odom}: {error}'

    def frame_pose(self, frame: str) -> Pose | str:
        """Return the running goal's frame in odom_frame_id, or why not: TF, or its age."""
        known = self.transform(frame)
        if isinstance(known, str):
            return known
        stale = self.tf_watch.age_error(known[1], clock_ns(self.get_clock()))
        if stale is not None:
            return f'the transform from {frame} to {self.tracking.odom_frame_id} is {stale}'
        return known[0]

    def frame_moved(self, old: str, new: str) -> Pose | str:
        """Return frame ``old``'s pose in frame ``new`` (through odom), or why not."""
        known = [self.transform(frame) for frame in (old, new)]
        for pose in known:
            if isinstance(pose, str):
                return pose
        return se2.compose_poses(se2.invert_pose(known[1][0]), known[0][0])

    # --- the loop ---------------------------------------------------------
    def tick(self) -> None:
        """
        Start goals taken in and follow the running one.

        An error while following ends the goal aborted (UNKNOWN) with a zero
        command, and the node serves the next goal; one in ending it, or with
        no goal running, ends the node (:func:`~unicycle_tracking.ros.runner.run`:
        a zero command, exit 1).
        """
        if self.gate is None:
            return
        while self.inbox:
            self.start_goal(self.inbox.popleft())
        goal = self.goal
        self.publish_footprint()
        if goal is None:
            return
        try:
            self.follow(goal)
        except Exception as error:  # noqa: B902 - as Nav2's controller server: the goal ends
            self.get_logger().error(f'following the path failed: {one_line(error)}')
            self.get_logger().debug(traceback.format_exc())
            self.end_goal('abort', self.action.Result.UNKNOWN,
                          f'the controller failed: {one_line(error)}')

    def follow(self, goal: Goal) -> None:
        """Send the goal's reference (moved into odom); end it when done, failed or canceled."""
        if goal.handle.is_cancel_requested:
            self.end_goal('canceled', self.action.Result.NONE, 'canceled')
            return
        into_odom = self.frame_pose(goal.frame)
        now_ns = clock_ns(self.get_clock())
        if isinstance(into_odom, str):
            # a listener that just started may not have heard the transform yet
            if (now_ns - goal.start_ns) * 1e-9 > max(TF_GRACE, self.config.transform_tolerance) \
                    and self.failures.exceeded(now_ns * 1e-9, True):
                self.end_goal('abort', self.action.Result.TF_ERROR, into_odom)
            return
        output = self.last_output
        if self.failures.exceeded(now_ns * 1e-9,
                                  output is not None and output.status in LAW_FAILURES):
            self.end_goal('abort', self.action.Result.NO_VALID_CONTROL,
                          f'no valid command: {output.status.value}')
            return
        latest = self.gate.latest
        if latest is not None:  # the reference waits for a robot that falls behind
            robot = se2.compose_poses(se2.invert_pose(into_odom), latest.pose)  # path frame
            self.timeline.on_odometry(latest.stamp_ns, robot)
        wall = time.monotonic()
        for sample in self.timeline.window(now_ns, wall):  # re-sent: the latest transform wins
            self.carry_out(self.gate.on_reference(ReferenceSample(
                sample.stamp_ns * 1e-9, se2.compose_poses(into_odom, sample.pose),
                sample.control_input, sample.waiting), wall))
        if self.guard_obstacles(into_odom, now_ns):
            return
        if latest is not None:
            self.check_goal(goal, robot, now_ns)

    def guard_obstacles(self, into_odom: Pose, now_ns: int) -> bool:
        """Slow the reference to stop short of an obstacle ahead; return True if the goal ended."""
        tau = committed_tau(self.timeline)
        into = self.into_costmap(into_odom)
        if tau is None or into is None:
            return False
        decision = self.collisions.check(now_ns, self.timeline.reference, tau, into)
        decision.apply(self.timeline.scaling)
        for line in decision.lines:
            self.get_logger().warn(line)
        if decision.abort is not None:
            self.end_goal('abort', decision.abort.code, decision.abort.message)
            return True
        return False

    def into_costmap(self, into_odom: Pose) -> Pose | None:
        """Return the path frame's pose in the costmap's frame (None: that frame is unknown)."""
        grid = self.collisions.grid
        if grid is None or grid.frame_id == self.tracking.odom_frame_id:
            return into_odom
        known = self.transform(grid.frame_id)
        if isinstance(known, str):
            self.get_logger().warn(f'costmap not used: {known}', throttle_duration_sec=2.0)
            return None
        return se2.compose_poses(se2.invert_pose(known[0]), into_odom)

    def publish_footprint(self) -> None:
        """Publish the footprint at the robot's latest pose (odom) to whoever listens."""
        latest = self.gate.latest
        if latest is not None and matched_subscriptions(self.footprint_publisher):
            self.footprint_publisher.publish(footprint_msg(
                self.collisions.footprint.at(latest.pose), self.tracking.odom_frame_id,
                latest.stamp_ns))

    def check_goal(self, goal: Goal, robot: Pose, now_ns: int) -> None:
        """
        End the goal reached, or not getting anywhere; else feed its progress back.

        ``robot`` is in the path's frame. A robot short of a reference that
        has arrived, and given a zero (RAMSETE's gains vanish at a standing
        reference), is driven on by a reference that starts again from it.
        """
        done = self.timeline.arrived(now_ns)
        if self.goal_checker.reached(robot, goal.end, done):
            self.end_goal('succeed', self.action.Result.NONE, '')
            return
        if done and not self.gate.moving:
            self.start_from_the_robot(goal, robot)
        # only the plan's own turns in place keep the robot where it is on purpose
        excused = self.timeline.turns_in_place(now_ns)
        if not self.progress.progressing(now_ns * 1e-9, robot, excused):
            self.end_goal('abort', self.action.Result.FAILED_TO_MAKE_PROGRESS,
                          f'the robot moved less than {self.progress.radius:g} m in '
                          f'{self.progress.allowance:g} s')
            return
        feedback = self.action.Feedback()
        feedback.distance_to_goal = goal.length.left(robot.x, robot.y)
        feedback.speed = float(self.last_command.v)
        goal.handle.publish_feedback(feedback)

    def graph_facts(self) -> GraphFacts:
        """Return the publishers on cmd_vel (the reference is the node's own)."""
        return GraphFacts(None, self.gate.cmd_vel_publishers)

    def on_exit(self) -> None:
        """Leave the robot stopped; answer every goal (aborted); break the bond."""
        if self.gate is not None:
            self.end_all(self.action.Result.UNKNOWN, 'the controller is shutting down')
        super().on_exit()
        self.forget()
        self.break_bond()


def _free_poses(path: Any) -> None:
    """Drop a refused path's poses a chunk at a time (one free of all is one long pause)."""
    poses = path.poses
    path.poses = []
    while poses:
        del poses[-FREE_CHUNK:]


def _end_pose(waypoints: Waypoints) -> Pose:
    """
    Return the goal: the path's last position, and its orientation or else the last heading.

    The last heading is the last segment's direction, or against it when
    that segment is driven backing up (Waypoints.backward); a path at one
    point always has its orientation (read_path refuses one without).
    """
    x, y = (float(c) for c in waypoints.points[-1])
    if waypoints.end_heading is not None:
        return Pose(x, y, waypoints.end_heading)
    a, b = waypoints.points[-2], waypoints.points[-1]
    direction = math.atan2(b[1] - a[1], b[0] - a[0])
    backward = waypoints.backward is not None and bool(waypoints.backward[-1])
    return Pose(x, y, float(se2.wrap_angle(direction + math.pi)) if backward else direction)


def main(argv: list[str] | None = None) -> int:
    return run('path_follower', PathFollower, __doc__, SETTINGS, argv, executor='events',
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
