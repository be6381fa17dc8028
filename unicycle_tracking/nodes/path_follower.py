# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
path_follower: Nav2's controller server, with this package's laws: serves ``follow_path``.

Started instead of Nav2's ``controller_server``, under its lifecycle
manager (a lifecycle node with a bond heartbeat, as Nav2's servers have),
it serves the ``follow_path`` action (nav2_msgs/action/FollowPath) that
``bt_navigator`` sends a planner's path to, reads ``odom`` (nav_msgs/Odometry,
sensor-data QoS) and TF (``/tf``, ``/tf_static``), and publishes ``cmd_vel``
(Twist, or TwistStamped with ``stamped_cmd_vel``).

A goal's path (any frame TF knows, e.g. ``map``) becomes a reference in its
own frame -- timed along its tangent (``path_timing`` smooth: vertices
rounded within ``path_tolerance``, speed bounded by the limits below,
slowing only for curvature, cusps and the goal) -- and every sample is moved
into ``odom_frame_id`` with the *latest* transform each time it is used, so
an AMCL correction of ``map -> odom`` moves the reference with it. A new goal
while one runs (Nav2 replans about once a second) takes over at the
reference's pose, heading and speed, without braking; the goal it replaces
ends aborted with error code NONE.

Results, with Nav2's error codes (FollowPath.Result):

* NONE: the robot is within ``xy_goal_tolerance`` / ``yaw_goal_tolerance``
  of the path's last pose, with the reference there too;
* INVALID_PATH: an empty path, fewer than 2 distinct points, a non-finite
  or implausible pose;
* TF_ERROR: no transform from the path's frame to ``odom_frame_id`` (for
  longer than ``TF_GRACE`` after the goal came), or one older than
  ``transform_tolerance``;
* FAILED_TO_MAKE_PROGRESS: the robot moved less than
  ``required_movement_radius`` in ``movement_time_allowance`` of moving
  reference (Nav2's SimpleProgressChecker);
* a cancel: the robot is sent a zero command.

Feedback at ``controller_frequency``: ``distance_to_goal`` (m, straight
line from the robot to the goal) and ``speed`` (m/s, the last command's v).
When a goal ends the controller sends ``idle_zeros`` zero commands and
then nothing: cmd_vel is free for teleop, a mux or another controller.
Every safety rule of ``tracking_controller`` holds (the same
:class:`~unicycle_tracking.core.loop.gate.CommandGate`: watchdog, limits,
plausibility, SIGINT a zero); its parameters are this node's too, with
defaults for a robot (the RAMSETE law, measured the closest on planner paths;
no reversing; limits on).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
import sys
import time
from typing import Any

from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.task import Future

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import from_values, setting, settings_of
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.gate import CommandGate, Notice, Publish
from unicycle_tracking.core.loop.goal_checks import GoalChecker, ProgressChecker
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
from unicycle_tracking.core.trajectory.time_scaling import TimeScaling
from unicycle_tracking.core.trajectory.timeline import PATH_TIMINGS, PlanTiming, ReferenceTimeline
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.nodes.tracking_controller import (
    build_loop, CONFIGURED, gate_config, tracking_config)
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.conversions import BadMessage, odometry_for_gate, read_path
from unicycle_tracking.ros.messages import ODOMETRY_QOS
from unicycle_tracking.ros.parameters import ParameterError, read_declared
from unicycle_tracking.ros.runner import AUTOSTART, ManagedLifecycleNode, run

BOND_TOPIC = 'bond'  # Nav2's lifecycle_manager and servers: bond id = node name
BOND_HEARTBEAT_PERIOD = 0.1  # s, as nav2_util::LifecycleNode
BOND_HEARTBEAT_TIMEOUT = 4.0  # s, the manager's default bond_timeout
PERIOD_NS = 10_000_000  # the reference's sample grid: 100 Hz
LOOKAHEAD_NS = 100_000_000  # samples sent ahead of the clock (discrete feed-forward)
TF_GRACE = 1.0  # s a new goal may wait for its first transform before TF_ERROR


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
        10.0, '... within this much time (s) of moving reference, else FAILED_TO_MAKE_PROGRESS',
        validation.bounded(0.0, 3600.0, low_open=True))
    transform_tolerance: float = setting(
        0.1, 'a transform from the path frame to odom_frame_id older than this (s) is a '
        'TF_ERROR', validation.bounded(0.0, 100.0, low_open=True))
    controller_frequency: float = setting(
        20.0, 'rate (Hz) of the reference samples, TF lookups, checks and feedback (commands '
        'answer every odometry)', validation.bounded(1.0, 1000.0))
    path_timing: str = setting(
        'smooth', 'smooth: along the tangent, slowing for curvature, cusps and the goal; stop: '
        'straight segments with turns in place at every vertex',
        validation.one_of(PATH_TIMINGS))
    path_tolerance: float = setting(
        0.01, 'the reference keeps within this (m) of the path (vertex rounding)',
        validation.bounded(0.0, 10.0, low_open=True))
    max_lateral_acceleration: float = setting(
        1.0, 'bound on v^2 kappa along the path (m/s^2)', validation.bounded(0.01, 100.0))
    path_speed_fraction: float = setting(
        0.9, 'the path is timed at this fraction of each speed and acceleration limit (the '
        'law keeps the rest to correct errors)', validation.bounded(0.1, 1.0))


# the tracking controller's settings, with defaults for a robot that follows plans
ROBOT_DEFAULTS = {'controller': 'ramsete', 'allow_reversing': False, 'idle_zeros': 3,
                  'max_linear_speed': 0.5, 'max_angular_speed': 1.0,
                  'max_linear_acceleration': 1.0, 'max_linear_deceleration': 1.0,
                  'max_angular_acceleration': 2.0, 'wait_for_reference': False}
TRACKING = tuple(replace(item, default=ROBOT_DEFAULTS[item.name])
                 if item.name in ROBOT_DEFAULTS else item for item in CONFIGURED)
CONFIGURE = TRACKING + settings_of(FollowerConfig)
SETTINGS = AUTOSTART + CONFIGURE


class Goal:
    """The goal being followed: its handle, path frame, last pose, and the future it ends."""

    def __init__(self, handle: Any, frame: str, end: Pose, start_ns: int) -> None:
        self.handle, self.frame, self.end, self.start_ns = handle, frame, end, start_ns
        self.done: Future = Future()


class PathFollower(ManagedLifecycleNode):
    """Serve follow_path: a planner's path tracked by the package's laws."""

    def __init__(self, **node_options: Any) -> None:
        super().__init__('path_follower', **node_options)
        self.declare_settings(CONFIGURE)
        self.gate: CommandGate | None = None
        self.goal: Goal | None = None
        self.server: ActionServer | None = None
        self.bond = None

    # --- lifecycle --------------------------------------------------------
    def configure(self) -> None:
        """Read and check the parameters; create the action server, topics, TF and timers."""
        values = read_declared(self, CONFIGURE)
        try:
            tracking = tracking_config(values)
            self.config = from_values(FollowerConfig, values)
            loop = build_loop(tracking)
            limits = [getattr(tracking, name) for name in (
                'max_linear_speed', 'max_linear_acceleration', 'max_angular_speed',
                'max_angular_acceleration')]
            if not all(math.isfinite(v) and v > 0.0 for v in limits):
                raise ValueError('the speed and acceleration limits (max_linear_speed, '
                                 'max_linear_acceleration, max_angular_speed, '
                                 'max_angular_acceleration) must all be set: the path is '
                                 'timed within them')
            fraction = self.config.path_speed_fraction
            self.plans = PlanTiming(MotionLimits(*(fraction * v for v in limits)),
                                    fraction * self.config.max_lateral_acceleration,
                                    self.config.path_tolerance, self.config.path_timing)
        except ValueError as error:
            raise ParameterError(str(error)) from None
        import tf2_ros  # where the feature needs it: the paper study runs without tf2
        self.tracking = tracking
        self.gate = CommandGate(loop, gate_config(tracking, self.sim_time()), active=False)
        self.gate.release()  # no goal yet: nothing to command, cmd_vel is free
        self.goals = GoalChecker(self.config.xy_goal_tolerance, self.config.yaw_goal_tolerance)
        self.progress = ProgressChecker(self.config.required_movement_radius,
                                        self.config.movement_time_allowance)
        self.timeline = self.new_timeline()
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer, self)
        command_type = TwistStamped if tracking.stamped_cmd_vel else Twist
        self.cmd_publisher = self.create_publisher(command_type, 'cmd_vel', 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.entities = [
            self.cmd_publisher,
            self.create_subscription(Odometry, 'odom', self.on_odometry, ODOMETRY_QOS, raw=True),
            self.create_timer(1.0 / self.config.controller_frequency, self.tick),
            self.create_timer(0.05, self.watchdog, clock=steady)]
        if tracking.rate_hz > 0.0:  # commands at a fixed rate, as tracking_controller's
            self.entities.append(self.create_timer(1.0 / tracking.rate_hz, self.on_rate_timer))
        from nav2_msgs.action import FollowPath
        self.action = FollowPath
        self.server = ActionServer(
            self, FollowPath, 'follow_path', execute_callback=self.execute,
            goal_callback=self.on_goal, handle_accepted_callback=self.on_accepted,
            cancel_callback=lambda _: CancelResponse.ACCEPT)
        self.get_logger().info(f'controller {tracking.controller}, path timing '
                               f'{self.config.path_timing}')

    def new_timeline(self) -> ReferenceTimeline:
        """Return an empty reference timeline for plans (in their own frame)."""
        line = ReferenceTimeline(None, SampleGrid(PERIOD_NS, LOOKAHEAD_NS), TimeScaling(0.5),
                                 plans=self.plans)
        line.resume(0)
        return line

    def on_activate(self, state: object) -> TransitionCallbackReturn:
        """Start commanding; form the bond with a lifecycle manager."""
        self.gate.activate()
        from bondpy.bondpy import Bond
        self.bond = Bond(self, BOND_TOPIC, self.get_name())
        self.bond.set_heartbeat_period(BOND_HEARTBEAT_PERIOD)
        self.bond.set_heartbeat_timeout(BOND_HEARTBEAT_TIMEOUT)
        self.bond.start()
        return super().on_activate(state)

    def on_deactivate(self, state: object) -> TransitionCallbackReturn:
        """End any goal (aborted), one zero command, then silence; break the bond."""
        self.end_goal('abort', self.action.Result.UNKNOWN, 'the controller was deactivated')
        self.perform(self.gate.deactivate(clock_ns(self.get_clock())))
        self.break_bond()
        return super().on_deactivate(state)

    def on_cleanup(self, state: object) -> TransitionCallbackReturn:
        """Destroy the action server, topics and timers."""
        self.forget()
        return super().on_cleanup(state)

    def on_shutdown(self, state: object) -> TransitionCallbackReturn:
        """Leave the robot stopped and end the process."""
        self.on_exit()
        self.forget()
        return super().on_shutdown(state)

    def forget(self) -> None:
        """Destroy what configure made beyond the entities."""
        if self.server is not None:
            self.server.destroy()
            self.server = None
        self.gate = None

    def break_bond(self) -> None:
        """Shut the bond down (the manager then sees this node leave on purpose)."""
        if self.bond is not None:
            self.bond.shutdown()
            self.bond = None

    def sim_time(self) -> bool:
        """Return True when the node runs on /clock (use_sim_time)."""
        return bool(self.get_parameter('use_sim_time').value)

    # --- the action -------------------------------------------------------
    def on_goal(self, _: Any) -> GoalResponse:
        """Accept goals while active."""
        return GoalResponse.ACCEPT if self.gate is not None and self.gate.active else \
            GoalResponse.REJECT

    def on_accepted(self, handle: Any) -> None:
        """Execute a new goal at once: it takes over from the one running (a replan)."""
        handle.execute()

    async def execute(self, handle: Any) -> Any:
        """Check the path, take it over into the reference, and wait for the goal to end."""
        result = self.action.Result()
        path = handle.request.path
        frame = path.header.frame_id or self.tracking.odom_frame_id
        try:
            waypoints = read_path(path, frame)
            end = _end_pose(path, waypoints)
        except (BadMessage, ValueError) as error:
            result.error_code, result.error_msg = result.INVALID_PATH, f'invalid path: {error}'
            handle.abort()
            return result
        try:
            line = self.timeline.new_plan(waypoints)
        except ValueError as error:
            result.error_code, result.error_msg = result.INVALID_PATH, f'invalid path: {error}'
            handle.abort()
            return result
        self.end_goal('abort', result.NONE, 'replaced by a new goal')
        self.goal = Goal(handle, frame, end, clock_ns(self.get_clock()))
        self.progress.reset()
        self.get_logger().info(line)
        return await self.goal.done

    def end_goal(self, how: str, code: int, message: str) -> None:
        """End the running goal (succeed / abort / canceled) with its result code."""
        goal, self.goal = self.goal, None
        if goal is None:
            return
        result = self.action.Result(error_code=code, error_msg=message)
        getattr(goal.handle, {'succeed': 'succeed', 'abort': 'abort',
                              'cancel': 'canceled'}[how])()
        goal.done.set_result(result)
        if how != 'abort' or message != 'replaced by a new goal':
            self.timeline = self.new_timeline()
            self.gate.loop.references.clear()  # the reference is gone: idle zeros, silence

    def frame_pose(self, frame: str) -> Pose | str:
        """Return ``frame``'s pose in odom_frame_id from the latest TF, or the TF error line."""
        odom = self.tracking.odom_frame_id
        if frame == odom:
            return Pose(0.0, 0.0, 0.0)
        from rclpy.time import Time
        try:
            stamped = self.tf_buffer.lookup_transform(odom, frame, Time())
        except Exception as error:  # noqa: B902 - tf2's lookup raises several kinds
            return f'no transform from {frame} to {odom}: {str(error).splitlines()[0]}'
        stamp = stamped.header.stamp.sec * 1_000_000_000 + stamped.header.stamp.nanosec
        age = (clock_ns(self.get_clock()) - stamp) * 1e-9
        if stamp != 0 and age > self.config.transform_tolerance:  # 0: a static transform
            return (f'the transform from {frame} to {odom} is {age:.3g} s old '
                    f'(transform_tolerance {self.config.transform_tolerance:g} s)')
        t, q = stamped.transform.translation, stamped.transform.rotation
        try:
            return Pose(t.x, t.y, se2.yaw_from_quaternion(q.x, q.y, q.z, q.w))
        except ValueError as error:
            return f'the transform from {frame} to {odom}: {error}'

    # --- the loop ---------------------------------------------------------
    def tick(self) -> None:
        """Send the reference (moved into odom with the latest TF), check the goal, feed back."""
        goal = self.goal
        if goal is None or self.gate is None:
            return
        if goal.handle.is_cancel_requested:
            self.end_goal('cancel', self.action.Result.NONE, 'canceled')
            self.perform(self.gate.stop(clock_ns(self.get_clock())))
            return
        into_odom = self.frame_pose(goal.frame)
        now_ns = clock_ns(self.get_clock())
        if isinstance(into_odom, str):
            # a listener that just started may not have heard the transform yet
            if (now_ns - goal.start_ns) * 1e-9 > max(TF_GRACE, self.config.transform_tolerance):
                self.end_goal('abort', self.action.Result.TF_ERROR, into_odom)
            return
        wall = time.monotonic()
        samples = self.timeline.window(now_ns, wall)
        for sample in samples:  # re-sent ones replace theirs: the latest transform wins
            self.perform(self.gate.on_reference(ReferenceSample(
                sample.stamp_ns * 1e-9, se2.compose_poses(into_odom, sample.pose),
                sample.control_input), wall))
        latest = self.gate.latest
        if latest is None:
            return
        robot, end = latest.pose, se2.compose_poses(into_odom, goal.end)
        reference = self.timeline.reference
        tau, _ = self.timeline.scaling.peek(self.timeline.grid.time_of(now_ns))
        done = tau >= reference.period
        if self.goals.reached(robot, end, done):
            self.end_goal('succeed', self.action.Result.NONE, '')
            return
        moving = any(s.control_input != (0.0, 0.0) for s in samples)
        if not self.progress.progressing(now_ns * 1e-9, robot, moving):
            self.end_goal('abort', self.action.Result.FAILED_TO_MAKE_PROGRESS,
                          f'the robot moved less than {self.progress.radius:g} m in '
                          f'{self.progress.allowance:g} s')
            return
        feedback = self.action.Feedback()
        feedback.distance_to_goal = math.hypot(end.x - robot.x, end.y - robot.y)
        feedback.speed = self.last_v
        goal.handle.publish_feedback(feedback)

    last_v = 0.0

    def on_odometry(self, data: bytes) -> None:
        """Hand an odometry message to the gate."""
        if self.gate is None:
            return
        odometry = odometry_for_gate(self, data, self.tracking.odom_frame_id,
                                     self.tracking.base_frame_id)
        if odometry is not None:
            self.perform(self.gate.on_odometry(*odometry, time.monotonic(),
                                               clock_ns(self.get_clock())))

    def on_rate_timer(self) -> None:
        """Fixed-rate mode (``rate_hz``): command from the latest odometry."""
        if self.gate is not None:
            self.perform(self.gate.on_rate_tick(time.monotonic(), clock_ns(self.get_clock())))

    def watchdog(self) -> None:
        """Stop the robot on stale odometry: the gate's watchdog tick."""
        if self.gate is not None:
            self.perform(self.gate.on_watchdog(time.monotonic(), clock_ns(self.get_clock())))

    def perform(self, events: list) -> None:
        """Carry out the gate's events: log notices, publish commands."""
        for event in events:
            if isinstance(event, Notice):
                self.get_logger().warn(event.text)
            elif isinstance(event, Publish):
                self.publish_command(event.command, event.stamp_ns)

    def publish_command(self, command: UnicycleInput, stamp_ns: int) -> None:
        """Publish a command on cmd_vel."""
        self.last_v = float(command.v)
        msg = TwistStamped() if self.tracking.stamped_cmd_vel else Twist()
        twist = msg.twist if self.tracking.stamped_cmd_vel else msg
        twist.linear.x, twist.angular.z = float(command.v), float(command.omega)
        if self.tracking.stamped_cmd_vel:
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
            msg.header.frame_id = self.tracking.base_frame_id
        self.cmd_publisher.publish(msg)

    def emergency_stop(self) -> None:
        """Publish a zero command from the signal's thread: the process ends at once."""
        if self.gate is not None and self.gate.active:
            self.cmd_publisher.publish(
                TwistStamped() if self.tracking.stamped_cmd_vel else Twist())

    def on_exit(self) -> None:
        """Leave the robot stopped; end any goal; break the bond."""
        if self.gate is not None:
            self.end_goal('abort', self.action.Result.UNKNOWN, 'the controller is shutting down')
            if self.gate.active:
                self.perform(self.gate.stop(clock_ns(self.get_clock())))
        self.break_bond()


def _end_pose(path: Any, waypoints: Waypoints) -> Pose:
    """Return the path's last pose: its position, and its orientation or last direction."""
    x, y = (float(c) for c in waypoints.points[-1])
    if waypoints.end_heading is not None:
        return Pose(x, y, waypoints.end_heading)
    a, b = waypoints.points[-2], waypoints.points[-1]
    return Pose(x, y, math.atan2(b[1] - a[1], b[0] - a[0]))


def main(argv: list[str] | None = None) -> int:
    return run('path_follower', PathFollower, __doc__, SETTINGS, argv,
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
