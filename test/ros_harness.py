# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Helpers for the DDS tests: a probe node, and the package's process helpers.

Executables are resolved and run with :mod:`unicycle_tracking.processes`
(the way ``ros2 run`` resolves them). :class:`Probe` is an in-process rclpy
node in a context of its own, spun in a background thread, that records what
it subscribes to and can publish.
"""

from __future__ import annotations

from pathlib import Path
import time
from typing import Any, Callable

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from unicycle_tracking.processes import executable, NodeProcess  # noqa: F401 re-exported
from unicycle_tracking.ros.background import BackgroundNode

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


class Probe(BackgroundNode):
    """A background node that records what it subscribes to and can publish."""

    def __init__(self, name: str = 'probe') -> None:
        super().__init__(name)
        self.received: dict[str, list[Any]] = {}
        self.clients: dict[str, Any] = {}

    def record(self, msg_type: Any, topic: str, qos: Any = KEEP_ALL) -> list[Any]:
        """Subscribe to ``topic``; return the (growing) list of received messages."""
        store = self.received.setdefault(topic, [])

        def callback(msg: Any) -> None:
            with self.lock:
                store.append(msg)
        self.node.create_subscription(msg_type, topic, callback, qos)
        return store

    def client(self, service_type: Any, name: str) -> Any:
        """Return the probe's client of service ``name`` (one for the probe's life)."""
        if name not in self.clients:
            self.clients[name] = self.node.create_client(service_type, name)
        return self.clients[name]

    def publisher(self, msg_type: Any, topic: str, qos: Any = 10) -> Any:
        """Create a publisher on ``topic``."""
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_for(self, condition: Callable[[], bool], timeout: float, what: str) -> None:
        """Poll ``condition`` until true; AssertionError naming ``what`` after ``timeout``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return
            time.sleep(0.01)
        raise AssertionError(f'timed out after {timeout} s waiting for {what}')
