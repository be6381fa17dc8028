# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The controllers on a base that misbehaves, offline: the robustness study.

Each run is what the node does on such a base: the tracking loop
(:class:`~tracking.TrackingLoop`, with the real-robot speed limits and the
default discrete feed-forward and error-origin rule) is given the base's
*odometry* (noisy, from :class:`~unicycle_model.UnicycleModel` with
:class:`~unicycle_model.Impairments`) and the exact reference sample at every
odometry stamp; the base integrates its command. Runs are judged on the
*truth*: settling time (0.05 m and 0.05 rad), RMS and maximum position and
heading error over the last ``steady`` seconds, peak commands.

The reference is ``config/real_robot.yaml``'s ellipse (1 x 1.5 m, h = 0.3
rad/s, 50 Hz), the robot starting off it by (0.3, -0.2, 0.3).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from unicycle_tracking.core.control.base_compensation import BaseCompensation
from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.error_origin import FollowingOrigin
from unicycle_tracking.core.control.limits import CommandLimits
from unicycle_tracking.core.geometry.group_error import heading_error, position_error
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.loop.tracking import TrackingLoop
from unicycle_tracking.core.sim.simulation import run_node_loop, Trajectory
from unicycle_tracking.core.sim.unicycle_model import Impairments, UnicycleModel
from unicycle_tracking.core.trajectory.references import CurveReference, Ellipse
from unicycle_tracking.study.metrics import tracking_metrics

REAL_ROBOT_RATE_HZ = 50.0
REAL_ROBOT_LIMITS = CommandLimits(max_angular_speed=1.5, max_linear_speed=0.6)
START_OFFSET = (0.3, -0.2, 0.3)


@dataclass(frozen=True)
class Base:
    """A simulated base: impairments, odometry pose noise and acceleration limits."""

    impairments: Impairments = Impairments()
    pose_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    limits: CommandLimits = CommandLimits()


TYPICAL_BASE = Base(Impairments(latency=0.04, lag=0.1, track_scale=1.0 / 0.7,
                                twist_noise_std=(0.01, 0.01)),
                    (0.005, 0.005, 0.005),
                    CommandLimits(max_linear_acceleration=0.5, max_angular_acceleration=2.0))

#: Each impairment alone, and all of them: the "typical base".
BASES: dict[str, Base] = {
    'exact': Base(),
    'latency 40 ms': Base(Impairments(latency=0.04)),
    'lag 0.1 s': Base(Impairments(lag=0.1)),
    'turning loss 30 %': Base(Impairments(track_scale=1.0 / 0.7)),
    'noisy odometry': Base(Impairments(twist_noise_std=(0.01, 0.01)), (0.005, 0.005, 0.005)),
    'acceleration 0.5 m/s^2': Base(limits=TYPICAL_BASE.limits),
    'typical base': TYPICAL_BASE,
}


@dataclass(frozen=True)
class Outcome:
    """One run judged on the truth."""

    settling_time: float
    rms_position: float
    max_position: float
    rms_heading: float
    max_heading: float
    peak_linear_speed: float
    peak_angular_speed: float


def real_robot_ellipse() -> CurveReference:
    """Return ``config/real_robot.yaml``'s ellipse."""
    return Ellipse(semi_axes=(1.0, 1.5), angular_frequency=0.3)


def run(controller: str, base: Base, reference: CurveReference | None = None,
        duration: float = 40.0, steady: float = 10.0, seed: int = 0,
        compensate: bool = False) -> Outcome:
    """
    Run one controller on one base; judge it on the truth.

    With ``compensate`` the loop compensates the base as ``compensate_mismatch``
    does (:mod:`core.control.base_compensation`: scale, integral action,
    delay prediction), told the base's delay (latency + lag time constant) as
    a user would set ``base_delay``.
    """
    reference = reference or real_robot_ellipse()
    dt = 1.0 / REAL_ROBOT_RATE_HZ
    start = reference.pose(0.0)
    model = UnicycleModel(Pose(float(start.x) + START_OFFSET[0], float(start.y) + START_OFFSET[1],
                               float(start.theta) + START_OFFSET[2]), cmd_timeout=0.5,
                          limits=base.limits, noise_std=base.pose_noise, seed=seed,
                          impairments=base.impairments)
    delay = base.impairments.latency + base.impairments.lag
    loop = TrackingLoop(make_controller(controller), feedforward='discrete',
                        limits=REAL_ROBOT_LIMITS, origin=FollowingOrigin(),
                        mismatch=BaseCompensation(delay=delay) if compensate else None)
    return judge(run_node_loop(loop, model, reference, duration, dt), steady)


def judge(run: Trajectory, steady: float = 10.0) -> Outcome:
    """Judge a run (its state the truth) over its last ``steady`` seconds."""
    t, state, want = run.t, run.state, run.reference
    metrics = tracking_metrics(t, state, want, run.command)
    last = t >= t[-1] - steady
    pos = position_error(state, want, np)[last]
    head = np.abs(heading_error(state, want))[last]
    return Outcome(metrics.settling_time, float(np.sqrt(np.mean(pos ** 2))), float(pos.max()),
                   float(np.sqrt(np.mean(head ** 2))), float(head.max()),
                   metrics.peak_linear_speed, metrics.peak_angular_speed)


def simulator_parameters(base: Base) -> dict[str, object]:
    """Return the unicycle_simulator parameters that make its base ``base``."""
    imp, limits = base.impairments, base.limits
    off = (lambda bound: 0.0 if math.isinf(bound) else bound)  # the simulator's 0 = none
    return {'latency': imp.latency, 'actuator_lag': imp.lag, 'track_scale': imp.track_scale,
            'speed_scale': imp.speed_scale, 'twist_noise_std': list(imp.twist_noise_std),
            'odom_noise_std': list(base.pose_noise), 'wheel_radius': imp.wheel_radius,
            'track': imp.track, 'max_wheel_speed': off(imp.max_wheel_speed),
            'max_wheel_acceleration': off(imp.max_wheel_acceleration),
            'odometry_drift': imp.odometry_drift,
            'max_linear_acceleration': off(limits.max_linear_acceleration),
            'max_angular_acceleration': off(limits.max_angular_acceleration)}


def study(controllers: tuple[str, ...], bases: dict[str, Base] = BASES,
          compensate: bool = False) -> list[dict]:
    """Return one table row per controller x base."""
    rows = []
    for name, base in bases.items():
        for controller in controllers:
            rows.append(table_row(name, controller, run(controller, base, compensate=compensate)))
    return rows


def table_row(base: str, controller: str, outcome: Outcome) -> dict:
    """Return the study's table row of one run."""
    return {'base': base, 'controller': controller, 'settling (s)': outcome.settling_time,
            'RMS pos (m)': outcome.rms_position, 'max pos (m)': outcome.max_position,
            'RMS heading (rad)': outcome.rms_heading, 'max heading (rad)': outcome.max_heading,
            'peak v (m/s)': outcome.peak_linear_speed,
            'peak Omega (rad/s)': outcome.peak_angular_speed}
