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

Safety: every rule of docs/safety.md (never a non-finite command; stale or
bad odometry and references stopped for; SIGINT a zero; live parameters
checked as at start-up, or refused with the reason). The command path is
:class:`~unicycle_tracking.ros.commanding_node.CommandingNode`'s, the same
as ``path_follower``'s; the decisions are the core's
(:mod:`unicycle_tracking.core.loop.gate`, :mod:`unicycle_tracking.core.loop.tracking`).

With ``wait_for_cmd_vel_subscribers`` = n (default 0) the answers wait
until ``cmd_vel`` has n matched subscriptions (a simulator and a recorder):
only the latest is kept meanwhile, so a lockstep run's recorder gets every
command and the simulator the answer to the instant it waits on, however
late discovery matches them.

With ``wait_for_reference`` (by default: under ``use_sim_time``) an odometry
message newer than what the reference reaches waits for the reference to
catch up, so lockstep runs use the exact reference sample at every step: at
most ``reference_wait`` of wall time once a reference has been seen (while the
clock stands still for this answer, as in lockstep, up to 5 s: a reference
publisher held up on a loaded machine), and until the first one arrives (a
lockstep start). With the default ``discrete``
feed-forward and the reference publisher's default ``lookahead`` (0.1 s), a
hand-written lockstep configuration is exact with nothing else tuned: the
spatial L never rises by more than 1e-8 in a step (``test_closed_loop_dds``).
"""

from __future__ import annotations

import sys
import time
from typing import Any, Mapping, NamedTuple

from nav_msgs.msg import Odometry, Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from unicycle_tracking.core.control.error_origin import MAX_LAP_POSES
from unicycle_tracking.core.loop.loop_config import (
    build_loop, tracking_config, TRACKING_SETTINGS, TrackingConfig)
from unicycle_tracking.core.loop.origin_search import keep_following, OriginSearch, Outcome
from unicycle_tracking.core.loop.tracking import TrackingLoop
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.cdr import OdometryFields
from unicycle_tracking.ros.commanding_node import CommandingNode
from unicycle_tracking.ros.conversions import (
    BadMessage, check_reference, odometry_from, read_timed_lap, report_dropped)
from unicycle_tracking.ros.graph import matched_publishers
from unicycle_tracking.ros.intra_process import LocalTopics
from unicycle_tracking.ros.runner import AUTOSTART, run

REFERENCE_DEPTH = 100  # samples queued: a second of a 100 Hz reference, many bursts
LAP_POSE_BYTES = 200  # CDR bytes of one PoseStamped with a frame id of up to 100 characters
SETTINGS = AUTOSTART + TRACKING_SETTINGS


class Setup(NamedTuple):
    """What the parameters make: the loop's configuration and the loop."""

    tracking: TrackingConfig
    loop: TrackingLoop


def decode_lap(data: bytes) -> tuple[Any, Any]:
    """Return the timed lap a reference_path message's bytes describe (BadMessage if none)."""
    return read_timed_lap(deserialize_message(data, Path))


class TrackingController(CommandingNode):
    """The command path of :class:`CommandingNode`, its reference from the reference topic."""

    def __init__(self, polled: bool = False, local: LocalTopics | None = None,
                 **node_options: Any) -> None:
        super().__init__('tracking_controller', TRACKING_SETTINGS, polled, local,
                         **node_options)
        self.origin_search: OriginSearch | None = None

    def setup(self, values: Mapping[str, Any]) -> Setup:
        """Return the loop's configuration and the loop of checked values."""
        tracking = tracking_config(values)
        return Setup(tracking, build_loop(tracking))

    def configure_source(self, made: Setup) -> None:
        """Subscribe the reference (and with error_origin_mode auto, reference_path)."""
        # deep enough for a publisher's lookahead burst (reference_publisher: 11 samples)
        self.reference_subscription = self.create_subscription(
            Odometry, 'reference', self.on_reference, REFERENCE_DEPTH, raw=True)
        if self.local is not None:
            self.local.subscribe(self.reference_subscription, self.on_reference)
        self.entities.append(self.reference_subscription)
        self.origin_search = OriginSearch(decode_lap, MAX_LAP_POSES * LAP_POSE_BYTES)
        self.lap: bytes | None = None  # the last lap heard on reference_path
        self.lap_subscription = None
        self.follow_laps(made.tracking)
        self.get_logger().info(f'controller {made.tracking.controller} ({made.loop.controller}), '
                               f'feedforward {made.tracking.feedforward}')

    def reconfigure_source(self, made: Setup) -> None:
        """Take a live change of error_origin_mode to auto (:meth:`follow_laps`)."""
        self.follow_laps(made.tracking)

    def follow_laps(self, tracking: TrackingConfig) -> None:
        """
        With error_origin_mode auto, take reference_path's laps: subscribe, or search again.

        The topic is latched: a subscription made live gets the last lap at
        once. A rule made anew (auto set live) searches the last lap heard.
        """
        if tracking.error_origin_mode != 'auto':
            return
        if self.lap_subscription is None:
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                                 reliability=ReliabilityPolicy.RELIABLE)
            self.lap_subscription = self.create_subscription(
                Path, 'reference_path', self.on_reference_path, latched, raw=True)
            self.entities.append(self.lap_subscription)
        elif self.lap is not None and self.gate.loop.origin.chosen is None \
                and not self.origin_search.running():
            self.offer_lap(self.lap, again=True)

    def forget(self) -> None:
        """Stop a running origin search; forget the configuration."""
        if self.origin_search is not None:
            self.origin_search.cancel()
        super().forget()

    def on_exit(self) -> None:
        """Stop a running origin search; leave the robot stopped."""
        if self.origin_search is not None:
            self.origin_search.cancel()
        super().on_exit()

    # --- input ------------------------------------------------------------
    def on_reference(self, data: bytes | OdometryFields) -> None:
        """Hand a reference sample (raw, decoded by ros.cdr; or its fields) to the gate."""
        try:
            sample = check_reference(odometry_from(data), self.tracking.odom_frame_id)
        except BadMessage as error:
            report_dropped(self, 'reference', error)
            return
        self.carry_out(self.gate.on_reference(sample, time.monotonic()))

    def on_reference_path(self, data: bytes) -> None:
        """Keep the lap ``data`` describes; search it while error_origin_mode is auto."""
        self.lap = data
        if self.tracking.error_origin_mode == 'auto':
            self.offer_lap(data)

    def offer_lap(self, data: bytes, again: bool = False) -> None:
        """Offer a lap to the origin search; say why one is refused."""
        refused = self.origin_search.offer(data, again)
        if refused is not None:
            self.log_origin(keep_following(self.gate.loop, refused))

    def watch(self) -> None:
        """
        Take a finished origin search; read the publishers matched on reference.

        The matched count is a counter in the DDS reader (about 1 us); the
        graph query behind ``count_publishers`` walks the whole graph (0.7
        ms in a fleet of 30 robots), which at the watchdog's rate made it a
        tenth of a fleet's process.
        """
        outcome = self.origin_search.poll(self.gate.loop)
        if outcome is not None:
            self.log_origin(outcome)
        self.gate.reference_publishers = matched_publishers(self.reference_subscription)

    def log_origin(self, outcome: Outcome) -> None:
        """Log what the origin search decided: a choice (info), or why it keeps following."""
        log = self.get_logger()
        (log.info if outcome.chosen else log.warn)(outcome.text)


def main(argv: list[str] | None = None) -> int:
    return run('tracking_controller', TrackingController, __doc__, SETTINGS, argv,
               executor='events',
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
