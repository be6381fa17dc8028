# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
In-process delivery: a process's own publisher hands its CDR bytes to its own subscriptions.

rclpy has no intra-process path (rclcpp has one): a message published and
taken inside one process still goes through Fast DDS -- the writer's
history, its delivery to the reader's history, the executor's event queue,
the take -- and in a fleet the reference sample and the command that every
robot-step sends inside the process were about half of its CPU (NOTES,
round 6). A :class:`LocalTopics` joins the raw publishers and raw
subscriptions that one process creates on one topic: a publication calls the
local subscriptions' callbacks with the same bytes DDS would have delivered,
in the publisher's thread, and skips DDS, while nobody else is matched.

When is nobody else matched? When the publisher's matched-subscription
count equals the number of its local subscriptions that can match it (same
type, compatible QoS): Fast DDS matches the endpoints of one participant
synchronously, as they are created (checked by ``test_intra_process_dds``),
so each of those is among the count, and the count has no room for another.

Once a publisher has seen anyone else matched (a recorder, ``ros2 topic
echo``), it publishes on DDS for good, and its local subscriptions take its
messages from DDS like everyone's. Never back: a message handed over in
process could otherwise overtake older ones still queued in DDS. What a
subscriber outside the process gets is what it would have got without this:
every message from its matching on (volatile QoS).

Only for volatile topics taken raw: the fleet's reference samples and, with
its simulator, its commands (both published in the executor's thread, the
callbacks called at once) and its odometry (published in the simulator's
thread: a :class:`CrossThreadBatch` hands a tick's messages to the
executor's thread).
"""

from __future__ import annotations

from typing import Callable

from rclpy.executors import Executor
from rclpy.publisher import Publisher
from rclpy.qos import qos_check_compatible, QoSCompatibility
from rclpy.subscription import Subscription

RawCallback = Callable[[bytes], None]


class LocalTopics:
    """The raw subscriptions of one process (one executor thread), by topic."""

    def __init__(self) -> None:
        self._subscriptions: dict[str, list[tuple[Subscription, RawCallback]]] = {}
        self.version = 0  # changes with every subscription added or forgotten

    def subscribe(self, subscription: Subscription, callback: RawCallback) -> None:
        """Deliver this process's publications on the subscription's topic to ``callback``."""
        self._subscriptions.setdefault(subscription.topic_name, []).append(
            (subscription, callback))
        self.version += 1

    def forget(self, subscription: Subscription) -> None:
        """Stop delivering to ``subscription`` (before it is destroyed)."""
        entries = self._subscriptions.get(subscription.topic_name, [])
        self._subscriptions[subscription.topic_name] = [
            entry for entry in entries if entry[0] is not subscription]
        self.version += 1

    def callbacks_for(self, publisher: Publisher) -> list[RawCallback]:
        """
        Return the callbacks of the local subscriptions ``publisher`` can match.

        Same type, and QoS not incompatible: rcl's check says WARNING for a
        policy left at the system default, which one process's one RMW
        resolves alike on both sides.
        """
        return [callback for subscription, callback in
                self._subscriptions.get(publisher.topic_name, [])
                if subscription.msg_type is publisher.msg_type and qos_check_compatible(
                    publisher.qos_profile, subscription.qos_profile)[0]
                != QoSCompatibility.ERROR]


class LocalPublisher:
    """A raw publisher that hands its bytes over in process while nobody else is matched."""

    def __init__(self, topics: LocalTopics, publisher: Publisher) -> None:
        self.topics = topics
        self.publisher = publisher
        self.shared = False  # someone outside the process has been matched: DDS for good
        self._version = -1
        self._callbacks: list[RawCallback] = []

    def callbacks(self) -> list[RawCallback]:
        """Return the callbacks of the local subscriptions this publisher matches now."""
        if self._version != self.topics.version:
            self._callbacks = self.topics.callbacks_for(self.publisher)
            self._version = self.topics.version
        return self._callbacks

    def in_process(self) -> bool:
        """Return whether the next message goes to the local callbacks only (else on DDS)."""
        if self.shared:
            return False
        local, matched = len(self.callbacks()), self.publisher.get_subscription_count()
        if matched > local:
            self.shared = True
        return 0 < local == matched

    def publish(self, data: bytes) -> None:
        """Publish ``data`` (CDR bytes): to the local callbacks only, or on DDS."""
        if self.in_process():
            for callback in self._callbacks:
                callback(data)
        else:
            self.publisher.publish(data)


class CrossThreadBatch:
    """
    Messages published in another thread, handed to the executor's thread in one task.

    The fleet simulator steps in a thread of its own; its subscribers'
    callbacks must run in the executor's. A batch collects a tick's
    publications and posts them as one task (rclpy's EventsExecutor takes
    tasks from any thread and wakes for them); the callbacks are those
    subscribed when the task runs, so a subscription forgotten meanwhile
    gets nothing.
    """

    def __init__(self) -> None:
        self.items: list[tuple[LocalPublisher, bytes]] = []

    def publish(self, publisher: Publisher | LocalPublisher, data: bytes) -> None:
        """Keep ``data`` for the executor's thread, or publish it on DDS now."""
        if isinstance(publisher, LocalPublisher):
            if publisher.in_process():
                self.items.append((publisher, data))
                return
            publisher = publisher.publisher
        publisher.publish(data)

    def post(self, executor: Executor) -> None:
        """Hand what was kept to ``executor``'s thread."""
        if self.items:
            executor.create_task(_deliver, self.items)
            self.items = []


def _deliver(items: list[tuple[LocalPublisher, bytes]]) -> None:
    for publisher, data in items:
        for callback in publisher.callbacks():
            callback(data)


def in_process(local: LocalTopics | None, publisher: Publisher) -> Publisher | LocalPublisher:
    """Return ``publisher``, publishing in process while only ``local``'s subscriptions match."""
    return publisher if local is None else LocalPublisher(local, publisher)
