# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The controller's health over the last period, as /diagnostics reports it.

:class:`TrackingHealth` is fed every command the controller publishes and
asked, about once a second, for a :class:`HealthReport`: a level, one message
naming every problem of the period, and key values. The levels
(diagnostic_msgs/DiagnosticStatus' OK, WARN, ERROR):

* ERROR: odometry stale (none within ``odom_timeout``); a zero command
  because of the reference (missing, stale, ahead, jumping, two publishers)
  or a non-finite law output;
* WARN: inactive (lifecycle) -- no command is sent; waiting for the first
  odometry; commands saturated by the speed limits; another node publishing
  on ``cmd_vel``; a base fault (``compensate_mismatch``: the base does not
  follow its commands);
* OK: tracking, or idle (no reference: cmd_vel released after the
  ``idle_zeros``).

The loop's adaptive state is reported with them (:func:`loop_values`): the
error origin and how auto chose it, the base's scale and fault.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import enum
import math

from unicycle_tracking.core.control.error_origin import AutoOrigin
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop, TrackingOutput


class Level(enum.IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels."""

    OK = 0
    WARN = 1
    ERROR = 2


@dataclass(frozen=True)
class HealthReport:
    """One diagnostic status: level, message and key values (as strings)."""

    level: Level
    message: str
    values: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class GraphFacts:
    """What the ROS graph says around the controller."""

    reference_publishers: int | None = 1  # None: the reference is the node's own (no topic)
    cmd_vel_publishers: int = 1  # the controller's own included


class TrackingHealth:
    """Accumulate the controller's outputs between reports."""

    def __init__(self, controller: str, wall: float = 0.0) -> None:
        self.controller = controller
        self._since = wall
        self._commands = 0
        self._saturated = 0
        self._problem: Status | None = None
        self._last_ok: TrackingOutput | None = None

    def record(self, output: TrackingOutput | None) -> None:
        """Count one published command (``output`` None: a stop with no law behind it)."""
        self._commands += 1
        if output is None:
            return
        if output.status is Status.OK:
            self._last_ok = output
            self._saturated += output.saturated
        else:
            self._problem = output.status

    def report(self, wall: float, *, active: bool, odometry_seen: bool, odometry_stale: bool,
               graph: GraphFacts = GraphFacts(), released: bool = False,
               loop: TrackingLoop | None = None) -> HealthReport:
        """
        Return the health since the last report and start a new period.

        ``released``: cmd_vel is released (no reference, its zeros sent);
        ``loop``: the loop whose adaptive state is reported.
        """
        adaptive = loop_values(loop) if loop is not None else {}
        problems: list[tuple[Level, str]] = []
        if not active:
            problems.append((Level.WARN, 'inactive: no command is sent'))
        elif not odometry_seen:
            problems.append((Level.WARN, 'waiting for the first odometry'))
        if odometry_stale:
            problems.append((Level.ERROR, 'odometry stale: none within odom_timeout'))
        if self._problem is not None:
            problems.append((Level.ERROR, f'zero commands: {self._problem.value}'))
        if 'base fault' in adaptive:  # the base ignores its commands
            problems.append((Level.WARN, adaptive['base fault']))
        publishers = graph.reference_publishers
        if publishers is not None and publishers > 1 \
                and self._problem is not Status.REFERENCE_PUBLISHERS:
            problems.append((Level.ERROR, f'{graph.reference_publishers} publishers on '
                             'reference'))
        if self._saturated:
            problems.append((Level.WARN, f'commands saturated ({self._saturated} of '
                             f'{self._commands})'))
        if graph.cmd_vel_publishers > 1:
            problems.append((Level.WARN, f'{graph.cmd_vel_publishers} publishers on cmd_vel'))
        level = max((p[0] for p in problems), default=Level.OK)
        message = '; '.join(p[1] for p in problems) or (
            'idle: no reference, cmd_vel released' if released else 'tracking')
        period = wall - self._since
        last = self._last_ok
        values = {
            'controller': self.controller,
            'command rate (Hz)': f'{self._commands / period:.1f}' if period > 0 else 'nan',
            'lyapunov L': _number(last.lyapunov if last else math.nan),
            'position error (m)': _number(last.position_error if last else math.nan),
            'heading error (rad)': _number(last.heading_error if last else math.nan),
            'saturated commands': str(self._saturated),
            'cmd_vel publishers': str(graph.cmd_vel_publishers),
        }
        if publishers is not None:
            values['reference publishers'] = str(publishers)
        values.update(adaptive)
        self._since, self._commands, self._saturated = wall, 0, 0
        self._problem, self._last_ok = None, None
        return HealthReport(level, message, values)


def loop_values(loop: TrackingLoop) -> dict[str, str]:
    """Return the loop's adaptive state: error origin (and auto's choice), base scale and fault."""
    values = {}
    if loop.controller.has_error_frame:
        origin = loop.controller.frame_origin
        values['error origin'] = f'{origin[0]:.6g}, {origin[1]:.6g}'
    if isinstance(loop.origin, AutoOrigin):
        values['error origin (auto)'] = loop.origin.outcome
    if loop.mismatch is not None:
        if loop.mismatch.fault is not None:
            values['base fault'] = loop.mismatch.fault
        values['base scale (Omega, v)'] = (f'{loop.mismatch.scale.omega:.4g}, '
                                           f'{loop.mismatch.scale.v:.4g}')
    return values


def _number(value: float) -> str:
    return f'{value:.6g}'
