# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The tracking loop's configuration: its settings, their ranges, and what they build.

:class:`TrackingConfig` holds every setting of the loop a commanding node
runs (the law, feed-forward, limits, error origin, base compensation,
timeouts, the command topic's shape), each declared once with its check
(:mod:`unicycle_tracking.core.config.settings`); :data:`GAIN_SETTINGS` adds
every registered law's gains as ``<law>.<gain>``. From checked values by
parameter name, :func:`tracking_config` builds the configuration (every
law with its gains, so switching law live cannot fail), :func:`build_loop`
the :class:`~unicycle_tracking.core.loop.tracking.TrackingLoop` and
:func:`gate_config` the :class:`~unicycle_tracking.core.loop.gate.GateConfig`.
The nodes (``tracking_controller``, ``path_follower``), the physics study and
the benches build their loops here: one construction, no copy of defaults.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any, Mapping

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import from_values, setting, settings_of
from unicycle_tracking.core.control.base_compensation import BaseCompensation
from unicycle_tracking.core.control.controllers import Controller, CONTROLLERS
from unicycle_tracking.core.control.error_origin import (
    AutoOrigin, DEFAULT_RADIUS, ERROR_ORIGIN_MODES, FollowingOrigin)
from unicycle_tracking.core.control.feedforward import FEEDFORWARD_MODES
from unicycle_tracking.core.control.limits import CommandLimits, from_optional, from_parameter
from unicycle_tracking.core.geometry.plausibility import (
    MAX_ANGULAR_SPEED, MAX_LINEAR_SPEED, MAX_POSITION)
from unicycle_tracking.core.loop.gate import GateConfig, STILL_CLOCK_WAIT
from unicycle_tracking.core.loop.reference_buffer import Continuity
from unicycle_tracking.core.loop.tracking import TrackingLoop

MAX_TIMEOUT = 5.0  # s: longer would let a robot run blind for longer than it can stop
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
        0.2, 'longest wait for the reference (s, wall); on a /clock that has stood still since '
        f'the odometry came (lockstep) up to {STILL_CLOCK_WAIT:g} s',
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
TRACKING_SETTINGS = settings_of(TrackingConfig) + GAIN_SETTINGS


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
    return TrackingLoop(config.laws[config.controller], feedforward=config.feedforward,
                        limits=limits, reference_timeout=config.reference_timeout,
                        continuity=continuity, origin=origin, mismatch=mismatch)


def gate_config(config: TrackingConfig, sim_time: bool) -> GateConfig:
    """Return the gate's timing parameters (``sim_time``: the node runs on /clock)."""
    wait = config.wait_for_reference
    return GateConfig(
        odom_timeout=config.odom_timeout, wait_for_reference=sim_time if wait == 'auto' else wait,
        reference_wait=config.reference_wait,
        command_period=1.0 / config.rate_hz if config.rate_hz > 0.0 else 0.0,
        sim_time=sim_time, idle_zeros=config.idle_zeros)


def default_values() -> dict[str, Any]:
    """Return every setting's default by parameter name (the gains of every law included)."""
    return {item.name: item.default for item in TRACKING_SETTINGS}


def loop_of(values: Mapping[str, Any]) -> TrackingLoop:
    """Return the loop of ``values`` (by parameter name), the defaults for the rest."""
    return build_loop(tracking_config({**default_values(), **values}))
