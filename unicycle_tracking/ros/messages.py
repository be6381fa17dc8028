# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Message classes from type names, QoS profiles as plain dictionaries, and the odometry QoS.

Every odometry subscription uses :data:`ODOMETRY_QOS`, the sensor-data
profile (best effort, keep last 5) REP 2003 advises for consumers of sensor
data: it matches best-effort publishers (many drivers) and reliable ones alike.
A node's own ``/clock`` reader uses :data:`CLOCK_QOS`, rclpy's time source's.
"""

from __future__ import annotations

import importlib
from typing import Any

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, LivelinessPolicy, qos_profile_sensor_data, QoSProfile,
    ReliabilityPolicy)

from unicycle_tracking.bag.metadata import INFINITE

ODOMETRY_QOS = qos_profile_sensor_data
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)  # rclpy.time_source
_INFINITE_NS = INFINITE['sec'] * 1_000_000_000 + INFINITE['nsec']


def per_step_depth(sim_time: bool) -> int:
    """
    Return the history of a writer that sends one message a step: 5,000 on /clock, else 10.

    In simulated time the steps come as fast as the nodes answer (about 2,000
    a second in lockstep). A reliable reader that falls behind (a recorder,
    a probe, on a loaded machine) gets a dropped sample re-sent only while it
    is still in the writer's history: rclpy's usual 10 are 5 ms of it, 5,000
    about 2.5 s (at most 3.5 MB of Odometry).
    Real time keeps 10.
    """
    return 5000 if sim_time else 10


def message_class(type_name: str) -> Any:
    """Import the class of ``pkg/msg/Type``; ValueError if there is none."""
    try:
        package, kind, name = type_name.split('/')
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ValueError, ImportError, AttributeError):
        raise ValueError(f'unknown message type {type_name!r}') from None


def _duration(duration: Duration) -> dict[str, int]:
    ns = duration.nanoseconds
    if ns <= 0 or ns >= _INFINITE_NS:
        return dict(INFINITE)
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def qos_to_dict(qos: QoSProfile) -> dict[str, Any]:
    """Return a QoS profile in rosbag2's offered_qos_profiles form."""
    return {'history': qos.history.short_key, 'depth': qos.depth,
            'reliability': qos.reliability.short_key, 'durability': qos.durability.short_key,
            'deadline': _duration(qos.deadline), 'lifespan': _duration(qos.lifespan),
            'liveliness': qos.liveliness.short_key,
            'liveliness_lease_duration': _duration(qos.liveliness_lease_duration),
            'avoid_ros_namespace_conventions': qos.avoid_ros_namespace_conventions}


def qos_from_dict(profile: dict[str, Any]) -> QoSProfile:
    """Return the QoS profile to offer when replaying a recorded topic."""
    def policy(enum: Any, value: Any, default: Any) -> Any:
        try:
            return enum(value if isinstance(value, int) else enum.get_from_short_key(value))
        except (KeyError, ValueError, AttributeError):
            return default
    history = policy(HistoryPolicy, profile.get('history'), HistoryPolicy.KEEP_LAST)
    if history not in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL):
        history = HistoryPolicy.KEEP_LAST
    return QoSProfile(
        history=history, depth=max(int(profile.get('depth', 10) or 10), 10),
        reliability=policy(ReliabilityPolicy, profile.get('reliability'),
                           ReliabilityPolicy.RELIABLE),
        durability=policy(DurabilityPolicy, profile.get('durability'),
                          DurabilityPolicy.VOLATILE),
        liveliness=policy(LivelinessPolicy, profile.get('liveliness'),
                          LivelinessPolicy.AUTOMATIC))
