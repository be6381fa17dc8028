# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
tracking_controller: the trajectory-tracking controller, safe to put on cmd_vel.

Subscribes ``odom`` (sensor-data QoS: receives from reliable and best-effort
publishers, REP 2003) and ``reference`` (nav_msgs/Odometry); publishes
``cmd_vel`` (geometry_msgs/Twist, or TwistStamped stamped with the odometry's
stamp when ``stamped_cmd_vel``), one command per odometry message (or at
``rate_hz`` from the latest odometry), with the reference taken at the
odometry's stamp (exact sample, SE(2) interpolation, or propagation).

A managed (lifecycle) node, as Nav2 and ros2_control expect: configure reads
and checks the parameters and creates the topics; activate starts commanding;
deactivate sends one zero command, then nothing; cleanup forgets everything;
shutdown ends the process. With ``autostart`` (default) it configures and
activates itself, so ``ros2 run`` needs no lifecycle manager.

``/diagnostics`` (diagnostic_msgs/DiagnosticArray, 1 Hz): OK / WARN / ERROR
with the reason (odometry stale, reference missing / stale / ahead / jumping /
from two publishers, commands saturated, non-finite law output, inactive) and
the controller, L, position and heading error and command rate.

Diagnostics (stamped like the odometry): ``tracking_error``
(geometry_msgs/PoseStamped, the spatial error E = X X_d^-1 as a pose) and
``tracking_error_metrics`` (geometry_msgs/Vector3Stamped: x = Lyapunov value
L(E), y = position error |p - p_d| in m, z = heading error theta - theta_d in rad).

Safety (the timing rules are :mod:`unicycle_tracking.core.loop.gate`'s): never a
non-finite command. Odometry that stops for ``odom_timeout`` (wall time; on
/clock the clock must have moved that far past its arrival too, so a
lockstep simulation waiting for an answer never gets a zero for one):
zero velocity at 20 Hz and a throttled warning until it returns; before the
first odometry nothing is published (a base that was never commanded is
standing still). No reference sample within ``reference_timeout`` of an
odometry stamp, in either direction (missing, stale, or stamped ahead: clock
skew), a reference that jumps by more than ``reference_jump_tolerance``
between samples (until it continues), or more than one publisher on
``reference``: a zero command for that odometry and a throttled warning
naming the reason. Messages with NaN/Inf, a pose or twist beyond what a
wheeled robot can be (:mod:`unicycle_tracking.core.geometry.plausibility`), a
quaternion far from unit norm or an unexpected frame_id: dropped with a
throttled error. Time going backwards: state reset. A second publisher on
``cmd_vel``: a warning. SIGINT/SIGTERM: a zero command (when active), then
exit 0. Gains, limits and the controller itself can be changed live with
``ros2 param set``; an invalid value is refused with its reason and the old
one stays.

With ``wait_for_cmd_vel_subscribers`` = n (default 0) the answers wait
until ``cmd_vel`` has n matched subscriptions (a simulator and a recorder):
only the latest is kept meanwhile, so a lockstep run's recorder gets every
command and the simulator the answer to the instant it waits on, however
late discovery matches them.

With ``wait_for_reference`` (by default: under ``use_sim_time``) an odometry
message newer than what the reference reaches waits for the reference to
catch up, so lockstep runs use the exact reference sample at every step: at
most ``reference_wait`` of wall time once a reference has been seen, and until
the first one arrives (a lockstep start). With the default ``discrete``
feed-forward and the reference publisher's default ``lookahead`` (0.1 s), a
hand-written lockstep configuration is exact with nothing else tuned: the
spatial L never rises by more than 1e-8 in a step (``test_closed_loop_dds``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools
import math
import sys
import threading
import time
from typing import Any, Mapping

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import from_values, setting, settings_of
from unicycle_tracking.core.control.base_compensation import BaseCompensation
from unicycle_tracking.core.control.controllers import Controller, CONTROLLERS
from unicycle_tracking.core.control.error_origin import (
    auto_error_origin, AutoOrigin, DEFAULT_RADIUS, distance_to_lap, ERROR_ORIGIN_MODES,
    FollowingOrigin, LAP_FIT, MAX_LAP_POSES)
from unicycle_tracking.core.control.feedforward import FEEDFORWARD_MODES
from unicycle_tracking.core.control.limits import CommandLimits, from_optional, from_parameter
from unicycle_tracking.core.geometry.plausibility import (
    MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED, MAX_POSITION)
from unicycle_tracking.core.loop.gate import (
    AnswerHold, CommandGate, Event, GateConfig, Notice, Publish)
from unicycle_tracking.core.loop.health import GraphFacts, HealthReport, Level, TrackingHealth
from unicycle_tracking.core.loop.reference_buffer import Continuity
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop, TrackingOutput
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.cdr import (
    encode_pose_stamped, encode_twist_fields, encode_vector3_stamped, OdometryFields, stop_fields,
    TwistFields)
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.conversions import (
    BadMessage, check_reference, odometry_for_gate, odometry_from, read_timed_lap, report_dropped)
from unicycle_tracking.ros.diagnostics import diagnostic_array, DIAGNOSTICS_TOPIC
from unicycle_tracking.ros.graph import matched_publishers, matched_subscriptions, SubscriberWait
from unicycle_tracking.ros.intra_process import in_process, LocalTopics
from unicycle_tracking.ros.messages import ODOMETRY_QOS, per_step_depth
from unicycle_tracking.ros.parameters import live_update_callback, ParameterError, read_declared
from unicycle_tracking.ros.runner import AUTOSTART, ManagedLifecycleNode, run

WATCHDOG_PERIOD = 0.05  # s of wall time
DIAGNOSTICS_PERIOD = 1.0  # s of wall time
GRAPH_PERIOD = 5.0  # s of wall time between two counts of cmd_vel's publishers
MAX_TIMEOUT = 5.0  # s: longer would let a robot run blind for longer than it can stop
REFERENCE_DEPTH = 100  # samples queued: a second of a 100 Hz reference, many bursts
LAP_POSE_BYTES = 200  # CDR bytes of one PoseStamped with a frame id of up to 100 characters
MAX_ACCELERATION = 1000.0  # m/s^2 or rad/s^2: beyond any wheeled base
# m/s^2 or rad/s^2: a base that takes over 10 s to stop from 1 m/s is not braking; a
# limit this low would keep a robot driving metres past its reference's stop
MIN_ACCELERATION = 0.1
ACCELERATION_RANGE = validation.optional_bounded(MAX_ACCELERATION, MIN_ACCELERATION)


def wait_mode(value: Any) -> bool | str:
    """Accept true, false or 'auto' for wait_for_reference."""
    if isinstance(value, bool) or value == 'auto':
        return value
    raise ValueError('allowed: true, false or auto')


@dataclass(frozen=True)
class TrackingConfig:
    """The tracking loop: its law, limits, error origin, timing and topics."""

    controller: str = setting(
        'spatial', 'the tracking law', validation.one_of(tuple(sorted(CONTROLLERS))), live=True)
    feedforward: str = setting(
        'discrete', 'discrete: the held twist that carries the reference from one odometry stamp '
        'to the next (keeps E constant under zero-order hold; needs reference samples ahead: '
        'reference_publisher lookahead); continuous: u_d(t), as the paper',
        validation.one_of(FEEDFORWARD_MODES), live=True)
    error_origin_mode: str = setting(
        'follow', 'where the spatial error is computed: follow = at the reference (its first '
        'sample, moved when it is error_origin_radius away); fixed = at error_origin (the paper: '
        'the odometry origin); auto = follow until one lap of reference_path (timed poses) is '
        'known, then the origin with the fastest linearised decay for it (a reference that is not '
        'one closed lap keeps follow, with a warning)',
        validation.one_of(ERROR_ORIGIN_MODES), live=True)
    error_origin: list[float] = setting(
        [0.0, 0.0], 'origin [x, y] (m) of the frame of the spatial error with error_origin_mode '
        'fixed', validation.bounded_array(2, -MAX_POSITION, MAX_POSITION), live=True)
    error_origin_radius: float = setting(
        DEFAULT_RADIUS, 'with error_origin_mode follow, the origin moves to the reference once it '
        'is this far (m)', validation.bounded(0.0, 1e4, low_open=True), live=True)
    max_linear_speed: float = setting(
        0.0, '|v| saturation (m/s), 0 = none',
        validation.bounded(0.0, MAX_LINEAR_SPEED), live=True)
    max_angular_speed: float = setting(
        0.0, '|Omega| saturation (rad/s), 0 = none',
        validation.bounded(0.0, MAX_ANGULAR_SPEED), live=True)
    max_linear_acceleration: float = setting(
        math.nan, 'increase of |v| per s (m/s^2), NaN = none',
        ACCELERATION_RANGE, live=True)
    max_linear_deceleration: float = setting(
        math.nan, 'decrease of |v| per s (m/s^2), NaN = none (a stop for a reference or law '
        'problem is never limited)', ACCELERATION_RANGE, live=True)
    max_angular_acceleration: float = setting(
        math.nan, 'change of Omega per s (rad/s^2), NaN = none',
        ACCELERATION_RANGE, live=True)
    allow_reversing: bool = setting(
        True, 'false: never command v < 0 (the law may still turn in place); a robot that must '
        'not back up blindly', validation.boolean, live=True)
    keep_curvature: bool = setting(
        False, 'saturate by one factor on (Omega, v), keeping Omega/v (the commanded arc), '
        'instead of clipping each', validation.boolean, live=True)
    compensate_mismatch: bool = setting(
        False, "estimate the base's turning and speed scale (realised / commanded, e.g. a "
        'skid-steer base that turns less) from odometry and command through it, remove what it '
        'leaves by integral action, and act on the pose predicted base_delay ahead; off: the law '
        'as written', validation.boolean)
    base_delay: float = setting(
        0.0, 'with compensate_mismatch: how late the base acts on a command (s), counted from the '
        'odometry stamp: its latency plus its lag time constant', validation.bounded(0.0, 2.0))
    mismatch_integral_gain: float = setting(
        1.0, 'with compensate_mismatch: gain (1/s) of the integral action on the rotation and '
        'distance the base did not realise; 0 = none; times base_delay at most 1/e (refused '
        'above: it would oscillate), and lower on odometry whose pose jumps by a centimetre from '
        'one message to the next',
        validation.bounded(0.0, 10.0))
    mismatch_window: float = setting(
        1.0, 'with compensate_mismatch: odometry window (s) over which realised and commanded '
        'motion are compared', validation.bounded(0.1, 10.0))
    mismatch_time_constant: float = setting(
        10.0, 'with compensate_mismatch: time constant (s) of the estimate',
        validation.bounded(0.1, 100.0))
    odom_timeout: float = setting(
        0.5, 'odometry older than this (s, wall) stops the robot',
        validation.bounded(0.0, MAX_TIMEOUT, low_open=True), live=True)
    reference_timeout: float = setting(
        0.5, 'a reference sample further than this (s) from the odometry stamp, older or newer, '
        'stops the robot', validation.bounded(0.0, MAX_TIMEOUT, low_open=True), live=True)
    reference_jump_tolerance: list[float] = setting(
        [0.5, 0.5], '[m, rad]: a reference sample further than this from its predecessor '
        'propagated to its stamp is a jump (zero command until the reference continues)',
        validation.bounded_array(2, 0.0, 100.0, low_open=True), live=True)
    stamped_cmd_vel: bool = setting(
        False, 'publish TwistStamped (Jazzy diff_drive_controller)', validation.boolean)
    publish_tracking_error: bool = setting(
        True, 'publish tracking_error and tracking_error_metrics with every command (two messages '
        'per step; /diagnostics reports the errors either way)', validation.boolean)
    odom_frame_id: str = setting(
        'odom', 'expected frame_id of odometry and reference', validation.text)
    base_frame_id: str = setting(
        'base_link', 'expected child_frame_id of odometry', validation.text)
    rate_hz: float = setting(
        0.0, 'command rate (Hz); 0 = one command per odometry message',
        validation.bounded(0.0, 1000.0))
    wait_for_reference: str = setting(
        'auto', 'hold odometry until the reference reaches what its step needs: true, false, or '
        'auto = true with use_sim_time (the clock waits for the controller, so waiting costs '
        'nothing)', wait_mode)
    reference_wait: float = setting(
        0.2, 'longest wait for the reference (s, wall)',
        validation.bounded(0.0, MAX_TIMEOUT, low_open=True))
    idle_zeros: int = setting(
        0, 'zero commands sent once the reference is gone (none, or stale), then silence: '
        'cmd_vel is released for teleop, a mux or another controller until it is back; 0 = a '
        'zero for every odometry meanwhile', validation.bounded_integer(0, 1000), live=True)
    wait_for_cmd_vel_subscribers: int = setting(
        0, 'hold the answers until cmd_vel has this many matched subscriptions (e.g. 2: a '
        'simulator and a recorder), keeping only the latest; 0 = publish at once',
        validation.bounded_integer(0, 1000))
    laws: Mapping[str, Controller] = field(default_factory=dict)  # every law, by name: its gains


# one live parameter per gain of every registered controller, <name>.<gain>
GAIN_SETTINGS = tuple(item for name, cls in sorted(CONTROLLERS.items())
                      for item in settings_of(cls, f'{name}.'))
CONFIGURED = settings_of(TrackingConfig) + GAIN_SETTINGS
SETTINGS = AUTOSTART + CONFIGURED


def tracking_config(values: Mapping[str, Any]) -> TrackingConfig:
    """
    Return the configuration of checked values by parameter name, with every law.

    Every registered law is built with its declared gains (a bad gain of a
    law not in use is refused too: switching to it live must not fail);
    ValueError in one line naming the parameter.
    """
    origin = tuple(values['error_origin'])
    laws = {name: from_values(cls, values, f'{name}.').with_frame_origin(origin)
            for name, cls in CONTROLLERS.items()}
    return from_values(TrackingConfig, values, laws=laws)


def build_loop(config: TrackingConfig) -> TrackingLoop:
    """Return the tracking loop a configuration describes."""
    limits = CommandLimits(
        max_angular_speed=from_parameter(config.max_angular_speed),
        max_linear_speed=from_parameter(config.max_linear_speed),
        max_angular_acceleration=from_optional(config.max_angular_acceleration),
        max_linear_acceleration=from_optional(config.max_linear_acceleration),
        max_linear_deceleration=from_optional(config.max_linear_deceleration),
        keep_curvature=config.keep_curvature, allow_reversing=config.allow_reversing)
    position, heading = config.reference_jump_tolerance
    continuity = Continuity(position, heading, config.reference_timeout)
    rule = {'follow': FollowingOrigin, 'auto': AutoOrigin}.get(config.error_origin_mode)
    origin = rule(config.error_origin_radius) if rule is not None else None
    mismatch = (BaseCompensation(config.mismatch_window, config.mismatch_time_constant,
                                 config.base_delay, config.mismatch_integral_gain)
                if config.compensate_mismatch else None)
    return TrackingLoop(config.laws[config.controller], config.feedforward, limits,
                        config.reference_timeout, continuity, origin, mismatch)


def gate_config(config: TrackingConfig, sim_time: bool) -> GateConfig:
    """Return the gate's timing parameters (``sim_time``: the node runs on /clock)."""
    wait = config.wait_for_reference
    return GateConfig(config.odom_timeout, sim_time if wait == 'auto' else wait,
                      config.reference_wait,
                      1.0 / config.rate_hz if config.rate_hz > 0.0 else 0.0, sim_time,
                      config.idle_zeros)


class TrackingController(ManagedLifecycleNode):
    """Wire the command gate to odom, reference, cmd_vel and the diagnostics."""

    def __init__(self, polled: bool = False, local: LocalTopics | None = None,
                 **node_options: Any) -> None:
        """
        Declare the parameters (``polled``: no timers, a fleet calls the periodic methods).

        Those are :meth:`watchdog`, :meth:`publish_health` and
        :meth:`count_cmd_vel_publishers`. With ``local`` (a fleet) the
        reference samples and the commands go to and from the process's own
        nodes without DDS while nobody else subscribes
        (:mod:`unicycle_tracking.ros.intra_process`).
        """
        super().__init__('tracking_controller', **node_options)
        self.polled = polled
        self.local = local
        self.declare_settings(CONFIGURED)
        self.values: dict[str, Any] = {}
        self.gate: CommandGate | None = None
        self.add_on_set_parameters_callback(
            live_update_callback(CONFIGURED, self.values, self.apply_parameters))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.health = TrackingHealth('', time.monotonic())
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        if not polled:
            self.create_timer(DIAGNOSTICS_PERIOD, self.publish_health, clock=steady)

    # --- lifecycle --------------------------------------------------------
    def configure(self) -> None:
        """Read and check every parameter; create the topics and timers (inactive)."""
        values = read_declared(self, CONFIGURED)
        try:
            config = tracking_config(values)
            loop = build_loop(config)
        except ValueError as error:
            raise ParameterError(str(error)) from None
        self.values.clear()
        self.values.update(values)
        self.config = config
        self.gate = CommandGate(loop, gate_config(config, self.sim_time()), active=False)
        self.health = TrackingHealth(config.controller, time.monotonic())
        command_type = TwistStamped if config.stamped_cmd_vel else Twist
        depth = per_step_depth(self.sim_time())
        self.cmd_publisher = self.create_publisher(command_type, 'cmd_vel', depth)
        self.commands = in_process(self.local, self.cmd_publisher, functools.partial(
            encode_twist_fields, frame_id=config.base_frame_id))
        self.subscribers = SubscriberWait(self.cmd_publisher,
                                          config.wait_for_cmd_vel_subscribers)
        self.hold = AnswerHold()
        self.error_publisher = self.create_publisher(PoseStamped, 'tracking_error', depth)
        self.metrics_publisher = self.create_publisher(Vector3Stamped,
                                                       'tracking_error_metrics', depth)
        # already bytes: in process only a recorder takes them (a stack)
        self.errors = in_process(self.local, self.error_publisher, bytes)
        self.metrics = in_process(self.local, self.metrics_publisher, bytes)
        # raw: an rclpy Odometry object costs about 40 us to build, ros.cdr reads it in 4
        self.odom_subscription = self.create_subscription(Odometry, 'odom', self.on_odometry,
                                                          ODOMETRY_QOS, raw=True)
        # deep enough for a publisher's lookahead burst (reference_publisher: 11 samples)
        self.reference_subscription = self.create_subscription(
            Odometry, 'reference', self.on_reference, REFERENCE_DEPTH, raw=True)
        if self.local is not None:
            self.local.subscribe(self.odom_subscription, self.on_odometry)
            self.local.subscribe(self.reference_subscription, self.on_reference)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.entities = [self.cmd_publisher, self.error_publisher, self.metrics_publisher,
                         self.odom_subscription, self.reference_subscription]
        if not self.polled:
            self.entities += [self.create_timer(WATCHDOG_PERIOD, self.watchdog, clock=steady),
                              self.create_timer(GRAPH_PERIOD, self.count_cmd_vel_publishers,
                                                clock=steady)]
        if config.rate_hz > 0.0:
            self.entities.append(self.create_timer(1.0 / config.rate_hz, self.on_rate_timer))
        self.origin_search: threading.Thread | None = None
        self.search_cancel = threading.Event()
        self.searched = self.pending = None  # the lap (bytes) searched last, the one waiting
        if config.error_origin_mode == 'auto':
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                                 reliability=ReliabilityPolicy.RELIABLE)
            self.entities.append(self.create_subscription(
                Path, 'reference_path', self.on_reference_path, latched, raw=True))
        self.get_logger().info(f'controller {config.controller} ({loop.controller}), '
                               f'feedforward {config.feedforward}')

    def on_activate(self, state: object) -> TransitionCallbackReturn:
        """Start commanding from the next odometry."""
        self.gate.activate()
        return super().on_activate(state)

    def on_deactivate(self, state: object) -> TransitionCallbackReturn:
        """One zero command, then silence."""
        self.perform(self.gate.deactivate(self.get_clock().now().nanoseconds))
        return super().on_deactivate(state)

    def on_cleanup(self, state: object) -> TransitionCallbackReturn:
        """Destroy the topics and timers; forget the configuration."""
        self.forget()
        return super().on_cleanup(state)

    def on_shutdown(self, state: object) -> TransitionCallbackReturn:
        """Leave the robot stopped and end the process."""
        self.on_exit()
        self.forget()
        return super().on_shutdown(state)

    def forget(self) -> None:
        """Forget the configuration and the subscriptions it made."""
        if self.local is not None:
            self.local.leave(self)
        self.gate = None

    def apply_parameters(self, values: dict[str, Any]) -> None:
        """Take a live parameter change (raises ValueError to refuse it)."""
        if self.gate is None:
            return  # checked one by one; configure reads them all
        config = tracking_config(values)
        self.gate.loop.reconfigure(build_loop(config))
        self.gate.config = gate_config(config, self.sim_time())
        self.health.controller = config.controller
        self.config = config

    def sim_time(self) -> bool:
        """Return True when the node runs on /clock (use_sim_time)."""
        return bool(self.get_parameter('use_sim_time').value)

    # --- error origin: auto -------------------------------------------------
    def on_reference_path(self, data: bytes) -> None:
        """
        Search the fastest error origin for the lap ``data`` describes, off the control loop.

        The message comes as bytes: one too large for MAX_LAP_POSES is
        refused before it is decoded, and the same lap again (a latched
        re-send) starts nothing. One search runs at a time, in a daemon
        thread, decoding included; a newer lap cancels it and waits its
        turn; the loop keeps the follow rule meanwhile and the watchdog
        takes the result. Exit cancels it.
        """
        if len(data) > MAX_LAP_POSES * LAP_POSE_BYTES:
            self.keep_following(f'reference_path of {len(data)} bytes: the search takes at most '
                                f'{MAX_LAP_POSES} poses')
            return
        if data == self.searched:
            return
        self.searched = self.pending = data
        if self.origin_search is not None and self.origin_search.is_alive():
            self.search_cancel.set()  # the watchdog starts the pending one when it has ended
        else:
            self.start_origin_search()

    def start_origin_search(self) -> None:
        """Start the search for the pending lap in a daemon thread."""
        data, self.pending = self.pending, None
        controller = self.gate.loop.controller
        if not controller.has_error_frame:
            self.keep_following(f'{controller.name} has no error frame')
            return
        gains = controller.linearisation_gains()
        cancel = self.search_cancel = threading.Event()
        result = self.search_result = {}

        def search() -> None:
            try:
                t, lap = read_timed_lap(deserialize_message(data, Path))
            except Exception as error:  # noqa: B902 - BadMessage, or bytes rclpy cannot decode
                result['error'] = f'reference_path unusable: {error}'
                return
            try:
                result['found'] = auto_error_origin(t, lap, gains, cancel.is_set)
                result['lap'] = np.column_stack((lap.x, lap.y))
            except ValueError as error:
                result['error'] = str(error)
        self.origin_search = threading.Thread(target=search, name='origin search', daemon=True)
        self.origin_search.start()

    def take_origin_search(self) -> None:
        """Apply a finished origin search (auto): fixed while on its lap, or keep follow."""
        self.origin_search, result = None, self.search_result
        if self.search_cancel.is_set():
            pass  # a newer lap is pending
        elif 'error' in result:
            self.keep_following(result['error'])
        elif isinstance(self.gate.loop.origin, AutoOrigin):
            (origin, rate), lap = result['found'], result['lap']
            latest = self.gate.loop.references.latest
            off = math.inf if latest is None else distance_to_lap(lap, latest.pose)
            if off > LAP_FIT:
                self.keep_following(f'the lap on reference_path is {off:.3g} m from the '
                                    'reference tracked')
            else:
                self.gate.loop.origin.choose(origin, lap, f'{origin[0]:.6g}, {origin[1]:.6g} '
                                                          f'(decay rate {rate:.4g} /s)')
                self.get_logger().info(f'error origin auto: ({origin[0]:.3f}, {origin[1]:.3f}), '
                                       f'linearised decay rate {rate:.3f} /s')
        if self.pending is not None:
            self.start_origin_search()

    def keep_following(self, reason: str) -> None:
        """Auto found no lap to optimise for: say so once, follow (dropping a chosen origin)."""
        if isinstance(self.gate.loop.origin, AutoOrigin):
            self.gate.loop.origin.forget(f'keeping follow: {reason}')
        self.get_logger().warn(f'error origin auto: {reason}; keeping follow')

    # --- input ------------------------------------------------------------
    def on_reference(self, data: bytes | OdometryFields) -> None:
        """Hand a reference sample (raw, decoded by ros.cdr; or its fields) to the gate."""
        try:
            sample = check_reference(odometry_from(data), self.config.odom_frame_id)
        except BadMessage as error:
            report_dropped(self, 'reference', error)
            return
        self.perform(self.gate.on_reference(sample, time.monotonic()))

    def on_odometry(self, data: bytes | OdometryFields) -> None:
        """Hand an odometry message (raw, decoded by ros.cdr; or its fields) to the gate."""
        odometry = odometry_for_gate(self, data, self.config.odom_frame_id,
                                     self.config.base_frame_id)
        if odometry is not None:
            self.perform(self.gate.on_odometry(*odometry, time.monotonic(),
                                               clock_ns(self.get_clock())))

    def on_rate_timer(self) -> None:
        """Fixed-rate mode: command from the latest odometry."""
        self.perform(self.gate.on_rate_tick(time.monotonic(), clock_ns(self.get_clock())))

    def watchdog(self) -> None:
        """
        Read the publishers matched on reference, then run the gate's watchdog.

        The matched count is a counter in the DDS reader (about 1 us); the
        graph query behind ``count_publishers`` walks the whole graph (0.7
        ms in a fleet of 30 robots), which at the watchdog's rate made it a
        tenth of a fleet's process. Other publishers on cmd_vel (a warning,
        not a stop) are counted from the graph every GRAPH_PERIOD instead.
        Nothing before configure (a fleet polls every controller).
        """
        if self.gate is None:
            return
        if self.origin_search is not None and not self.origin_search.is_alive():
            self.take_origin_search()
        for held in self.hold.release(self.subscribers.check()):
            self.carry_out(held)
        self.gate.reference_publishers = matched_publishers(self.reference_subscription)
        self.perform(self.gate.on_watchdog(time.monotonic(), clock_ns(self.get_clock())))

    # --- output -----------------------------------------------------------
    def perform(self, events: list[Event]) -> None:
        """Carry out the gate's events: log notices; publish, or hold until subscribed."""
        for event in events:
            if isinstance(event, Notice):
                self.get_logger().warn(event.text)
            else:
                for publish in self.hold.offer(event, self.subscribers.check()):
                    self.carry_out(publish)

    def carry_out(self, event: Publish) -> None:
        """Publish a command and its tracking errors; record it for the diagnostics."""
        self.publish_command(event)
        self.health.record(event.output)
        if (event.output is not None and event.output.status is Status.OK
                and self.config.publish_tracking_error):
            self.publish_errors(event.output, event.stamp_ns)

    def publish_command(self, event: Publish) -> None:
        """Publish a (finite) command on cmd_vel (its fields; CDR bytes for DDS, no message)."""
        self.commands.publish(TwistFields.of(
            event.command, event.stamp_ns if self.config.stamped_cmd_vel else None))

    def publish_errors(self, output: TrackingOutput, stamp_ns: int) -> None:
        """
        Publish the spatial error and L, |p - p_d|, theta - theta_d, to whoever listens.

        Nothing is built for a topic nobody subscribes to (a fleet's robots
        unobserved): with volatile QoS a subscriber that comes later gets
        only later messages either way.
        """
        frame = self.config.odom_frame_id
        if matched_subscriptions(self.error_publisher):
            self.errors.publish(encode_pose_stamped(output.spatial_error, stamp_ns, frame))
        if matched_subscriptions(self.metrics_publisher):
            self.metrics.publish(encode_vector3_stamped(
                (output.lyapunov, output.position_error, output.heading_error), stamp_ns, frame))

    def loop_values(self) -> dict[str, str]:
        """Return the loop's adaptive state for /diagnostics: error origin, base scale."""
        if self.gate is None:
            return {}
        loop, values = self.gate.loop, {}
        if loop.controller.has_error_frame:
            origin = loop.controller.frame_origin
            values['error origin'] = f'{origin[0]:.6g}, {origin[1]:.6g}'
        if isinstance(loop.origin, AutoOrigin):
            values['error origin (auto)'] = loop.origin.outcome
        if loop.mismatch is not None and loop.mismatch.fault is not None:
            values['base fault'] = loop.mismatch.fault
        if loop.mismatch is not None:
            values['base scale (Omega, v)'] = (f'{loop.mismatch.scale.omega:.4g}, '
                                               f'{loop.mismatch.scale.v:.4g}')
        return values

    def count_cmd_vel_publishers(self) -> None:
        """Count the publishers on cmd_vel (ours included) from the ROS graph, once configured."""
        if self.gate is not None:
            self.gate.cmd_vel_publishers = self.count_publishers(self.cmd_publisher.topic_name)

    def publish_health(self) -> None:
        """Publish /diagnostics: the health of the last period."""
        wall, gate = time.monotonic(), self.gate
        graph = GraphFacts()
        if gate is not None:
            graph = GraphFacts(gate.reference_publishers, gate.cmd_vel_publishers)
        report = self.health.report(
            wall, active=gate is not None and gate.active,
            odometry_seen=gate is not None and gate.latest is not None,
            odometry_stale=gate is not None and gate.active and gate.odometry_stale(
                wall, self.get_clock().now().nanoseconds),
            graph=graph)
        values = {**report.values, **self.loop_values()}
        level, message = report.level, report.message
        if 'base fault' in values and level < Level.WARN:  # the base ignores its commands
            level, message = Level.WARN, values['base fault']
        self.diagnostics_publisher.publish(diagnostic_array(self, 'tracking', HealthReport(
            level, message, values)))

    def emergency_stop(self) -> None:
        """Publish a zero command from the signal's thread: the process ends at once."""
        if self.gate is not None and self.gate.active:
            self.commands.publish_on_dds(stop_fields(self.config.stamped_cmd_vel))

    def on_exit(self) -> None:
        """Leave the robot stopped (when this controller was commanding it); hear no more."""
        if self.gate is not None:
            self.search_cancel.set()
        if self.gate is not None and self.gate.active:
            self.perform(self.gate.stop(self.get_clock().now().nanoseconds))
        if self.local is not None:
            self.local.leave(self)


def main(argv: list[str] | None = None) -> int:
    return run('tracking_controller', TrackingController, __doc__, SETTINGS, argv,
               executor='events',
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
