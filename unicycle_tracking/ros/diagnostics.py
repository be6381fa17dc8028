# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""A node's report as the DiagnosticArray that ``/diagnostics`` carries."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from unicycle_tracking.core.loop.health import HealthReport

DIAGNOSTICS_TOPIC = '/diagnostics'


def diagnostic_array(node: Node, what: str, report: HealthReport) -> DiagnosticArray:
    """
    Return ``report`` as one status named ``<node>: <what>``, stamped now.

    The hardware id is the node's fully qualified name; the values keep
    their order.
    """
    name = node.get_fully_qualified_name()
    array = DiagnosticArray(status=[DiagnosticStatus(
        level=bytes([int(report.level)]), name=f'{name}: {what}', message=report.message,
        hardware_id=name, values=[KeyValue(key=k, value=v) for k, v in report.values.items()])])
    array.header.stamp = node.get_clock().now().to_msg()
    return array
