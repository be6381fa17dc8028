# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The ROS graph as the nodes read it: matched counts, subscribers to wait for, names given twice.

A publisher node with ``wait_for_subscribers`` = n holds its first
publication until its main topic has n matched subscriptions, as its own
writer sees them. With a reliable writer, a subscription it has matched
receives everything written after (the writer re-sends until acknowledged),
so a script that starts a recorder, a controller and the publishers together
loses nothing of the first instant and never has to read anyone's log.

The matched counts are read several times a robot-step in a fleet (each
in-process publication, each tracking_error topic), so
:func:`matched_subscriptions` and :func:`matched_publishers` read them off
rclpy's handle, without the use guard of ``get_subscription_count`` /
``get_publisher_count`` (3.5 against 0.7 us a read, measured on a 2-core machine).
The guard defers a destruction requested while the handle is in use; a
count is read under the GIL, which no other thread can take to destroy the
endpoint meanwhile, and after a destruction the read raises rclpy's
RCLError (tested), as the guarded one raises InvalidHandle.
"""

from __future__ import annotations

from dataclasses import dataclass

from rclpy.publisher import Publisher
from rclpy.subscription import Subscription

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting


def matched_subscriptions(publisher: Publisher) -> int:
    """Return how many subscriptions ``publisher`` has matched (its ``get_subscription_count``)."""
    return publisher.handle.get_subscription_count()


def matched_publishers(subscription: Subscription) -> int:
    """Return how many publishers ``subscription`` has matched (its ``get_publisher_count``)."""
    return subscription.handle.get_publisher_count()


@dataclass(frozen=True)
class SubscriberWaitConfig:
    """The setting of a node whose first publication waits for subscriptions."""

    wait_for_subscribers: int = setting(
        0, 'hold the first publication until the main topic has this many matched subscriptions '
        '(e.g. 2: a recorder and a controller); 0 = start at once',
        validation.bounded_integer(0, 1000))


class SubscriberWait:
    """Latch: True from the first moment ``publisher`` has ``wanted`` subscriptions on."""

    def __init__(self, publisher: Publisher, wanted: int) -> None:
        self.publisher = publisher
        self.wanted = wanted
        self.ready = wanted == 0

    def check(self) -> bool:
        """Return whether publishing may start (polls the graph until it may)."""
        if not self.ready:
            self.ready = self.publisher.get_subscription_count() >= self.wanted
        return self.ready


def named_more_than_once(names_and_namespaces: list[tuple[str, str]],
                         fully_qualified: list[str]) -> list[str]:
    """
    Return which of ``fully_qualified`` node names the graph holds more than once.

    ``names_and_namespaces`` is what ``Node.get_node_names_and_namespaces``
    returns. Two nodes of one name (two fleet processes started alike) make
    ROS tools that address a node by name (``ros2 param``, lifecycle
    managers) reach either of them.
    """
    seen = [f'{namespace.rstrip("/")}/{name}' for name, namespace in names_and_namespaces]
    return [name for name in fully_qualified if seen.count(name) > 1]
