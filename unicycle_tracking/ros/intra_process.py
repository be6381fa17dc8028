# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
In-process delivery: a process's own publisher hands a message's fields to its own subscriptions.

rclpy has no intra-process path (rclcpp has one): a message published and
taken inside one process still goes through Fast DDS -- the writer's
history, its delivery to the reader's history, the executor's event queue,
the take -- and in a fleet the reference sample and the command that every
robot-step sends inside the process were about half of its CPU (measured
with py-spy: docs/benchmarks.md). A :class:`LocalTopics` joins the raw publishers and raw
subscriptions that one process creates on one topic: a publication calls the
local subscriptions' callbacks in the publisher's thread and skips DDS, while
nobody else is matched.

What a local callback is handed is the message's fields
(:class:`~unicycle_tracking.ros.cdr.OdometryFields`,
:class:`~unicycle_tracking.ros.cdr.TwistFields`): what decoding the CDR
bytes DDS would have delivered reads, without writing and reading them (a
fleet of 20 robots in one process: 11 % less CPU per robot-step, benchmark
7). Each raw callback therefore takes either, its CDR bytes from DDS
or its fields in process (``conversions.odometry_from``,
``conversions.command_from``); a publisher encodes the fields only for DDS,
and for a local subscription that keeps the bytes themselves (``takes_bytes``:
a recorder in the process, which writes them to its bag as they are).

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

Only for volatile topics taken raw. In a fleet: the reference samples and,
with its simulator, the commands (both published in the executor's thread,
the callbacks called at once) and the odometry (published in the simulator's
thread: a :class:`TaskDelivery` hands it to the executor's thread). In a
``stack``: the same, the tracking errors and the ground truth too, and its
recorder takes them all as bytes; its simulator publishes the odometry in
the executor's thread, inside the answer that stepped it, and a
:class:`TaskDelivery` hands it over as a task: called at once, the answer to
it would step the simulator inside its own publication, and so on for the
whole run.

What is kept for a subscription that has not taken it yet is what DDS keeps:
the newest ``depth`` messages of each publisher (its QoS history), the
oldest overwritten. A process that falls behind therefore answers its newest
messages, as it would through DDS, instead of a queue growing without bound.
"""

from __future__ import annotations

from collections import deque
from itertools import islice
import threading
from typing import Any, Callable, NamedTuple

from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import HistoryPolicy, qos_check_compatible, QoSCompatibility, QoSProfile
from rclpy.subscription import Subscription

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting
from unicycle_tracking.ros.graph import matched_subscriptions

Message = Any  # a message's fields (:mod:`ros.cdr`), handed over in process
RawCallback = Callable[[Any], None]  # takes a message's CDR bytes (DDS) or its fields
Encoder = Callable[[Any], bytes]  # a message's fields to its CDR bytes


def intra_process_setting(what: str) -> Any:
    """Declare ``use_intra_process_comms`` (default true): hand ``what`` over in process."""
    return setting(True, f'hand {what} from node to node inside this process, without DDS, '
                   'while nobody outside subscribes to them', validation.boolean)


def history_depth(qos: QoSProfile) -> int | None:
    """Return how many messages an endpoint with ``qos`` keeps (None: all)."""
    return None if qos.history == HistoryPolicy.KEEP_ALL else qos.depth


class LocalCallback(NamedTuple):
    """A local subscription's callback, its history depth (None: keep all), what it takes."""

    callback: RawCallback
    depth: int | None
    takes_bytes: bool  # the message's CDR bytes, not its fields

    def hand_over(self, message: Message, encode: Encoder) -> None:
        """Call the callback with ``message``: its fields, or the bytes ``encode`` makes."""
        self.callback(encode(message) if self.takes_bytes else message)


class LocalTopics:
    """The raw subscriptions of one process (one executor thread), by topic."""

    def __init__(self) -> None:
        self._subscriptions: dict[str, list[tuple[Subscription, RawCallback, bool]]] = {}
        self.version = 0  # changes with every subscription added or forgotten

    def subscribe(self, subscription: Subscription, callback: RawCallback,
                  takes_bytes: bool = False) -> None:
        """
        Deliver this process's publications on the subscription's topic to ``callback``.

        It is handed a message's fields, or with ``takes_bytes`` its CDR bytes.
        """
        self._subscriptions.setdefault(subscription.topic_name, []).append(
            (subscription, callback, takes_bytes))
        self.version += 1

    def forget(self, subscription: Subscription) -> None:
        """Stop delivering to ``subscription`` (before it is destroyed)."""
        entries = self._subscriptions.get(subscription.topic_name, [])
        self._subscriptions[subscription.topic_name] = [
            entry for entry in entries if entry[0] is not subscription]
        self.version += 1

    def leave(self, node: Node) -> None:
        """
        Stop delivering to every subscription of ``node`` (its last words said, or cleaned up).

        As a node removed from the executor takes nothing more from DDS: a
        task still queued (a stack's recorder drains after the others have
        exited) must not reach a controller that has sent its last zero.
        """
        for subscription in node.subscriptions:
            self.forget(subscription)

    def callbacks_for(self, publisher: Publisher) -> list[LocalCallback]:
        """
        Return the callbacks of the local subscriptions ``publisher`` can match.

        Same type, and QoS not incompatible: rcl's check says WARNING for a
        policy left at the system default, which one process's one RMW
        resolves alike on both sides.
        """
        return [LocalCallback(callback, history_depth(subscription.qos_profile), takes_bytes)
                for subscription, callback, takes_bytes
                in self._subscriptions.get(publisher.topic_name, [])
                if subscription.msg_type is publisher.msg_type and qos_check_compatible(
                    publisher.qos_profile, subscription.qos_profile)[0]
                != QoSCompatibility.ERROR]


class EncodingPublisher:
    """A raw publisher given a message's fields: it publishes their CDR bytes on DDS."""

    def __init__(self, publisher: Publisher, encode: Encoder) -> None:
        self.publisher = publisher
        self.encode = encode

    def publish(self, message: Message) -> None:
        """Publish ``message`` (its fields)."""
        self.publish_on_dds(message)

    def publish_on_dds(self, message: Message) -> None:
        """Publish ``message``'s CDR bytes on DDS."""
        self.publisher.publish(self.encode(message))


class LocalPublisher(EncodingPublisher):
    """A raw publisher that hands its messages over in process while nobody else is matched."""

    def __init__(self, topics: LocalTopics, publisher: Publisher, encode: Encoder) -> None:
        super().__init__(publisher, encode)
        self.topics = topics
        self.shared = False  # someone outside the process has been matched: DDS for good
        self.depth = history_depth(publisher.qos_profile)
        self._version = -1
        self._callbacks: list[LocalCallback] = []

    def callbacks(self) -> list[LocalCallback]:
        """Return the callbacks of the local subscriptions this publisher matches now."""
        if self._version != self.topics.version:
            self._callbacks = self.topics.callbacks_for(self.publisher)
            self._version = self.topics.version
        return self._callbacks

    def in_process(self) -> bool:
        """Return whether the next message goes to the local callbacks only (else on DDS)."""
        if self.shared:
            return False
        local, matched = len(self.callbacks()), matched_subscriptions(self.publisher)
        if matched > local:
            self.shared = True
        return 0 < local == matched

    def publish(self, message: Message) -> None:
        """Publish ``message`` (its fields): to the local callbacks only, or on DDS."""
        if self.in_process():
            for callback in self._callbacks:
                callback.hand_over(message, self.encode)
        else:
            self.publish_on_dds(message)


class TaskDelivery:
    """
    Messages handed to the executor's thread as one task: from another thread, or from its own.

    The fleet simulator steps in a thread of its own; its subscribers'
    callbacks must run in the executor's. A stack's simulator publishes in
    the executor's thread, inside the answer that stepped it: its odometry
    must wait until that answer has returned. What a tick publishes is kept, and
    :meth:`post` hands it over as one task (rclpy's EventsExecutor takes tasks
    from any thread and wakes for them). While that task waits, later ticks
    add to what it will deliver, and each publisher keeps only its newest
    ``depth`` messages, each subscription takes at most its own newest
    ``depth``: what DDS's histories would hold for a reader that has fallen
    behind. The callbacks are those subscribed when the task runs, so a
    subscription forgotten meanwhile gets nothing.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()  # the publishing thread against the executor's
        self._kept: dict[LocalPublisher, deque[Message]] = {}
        self._posted = False  # a task that will deliver what is kept is waiting

    def publish(self, publisher: EncodingPublisher, message: Message) -> None:
        """Keep ``message`` for the executor's thread, or publish it on DDS now."""
        if isinstance(publisher, LocalPublisher) and publisher.in_process():
            with self._lock:
                kept = self._kept.get(publisher)
                if kept is None:
                    kept = self._kept[publisher] = deque(maxlen=publisher.depth)
                kept.append(message)
            return
        publisher.publish_on_dds(message)

    def after(self, executor: Executor, job: Callable[[], None]) -> None:
        """
        Run ``job`` now, or, while a delivery waits in ``executor``'s queue, as a task behind it.

        For work in the executor's thread that is due less urgently than the
        answers to what the delivery brings (a fleet's reference publications
        and watchdogs, all robots' at once: run first, they made every answer
        of the batch that much later).
        """
        if self._posted:
            executor.create_task(job)
        else:
            job()

    def post(self, executor: Executor) -> None:
        """Hand what is kept to ``executor``'s thread, unless a task for it already waits."""
        with self._lock:
            if not self._kept or self._posted:
                return
            self._posted = True
        executor.create_task(self._deliver)

    def _deliver(self) -> None:
        with self._lock:
            kept, self._kept, self._posted = self._kept, {}, False
        for publisher, messages in kept.items():
            for callback in publisher.callbacks():
                depth = callback.depth
                skip = 0 if depth is None else max(0, len(messages) - depth)
                for message in islice(messages, skip, None):
                    callback.hand_over(message, publisher.encode)


def in_process(local: LocalTopics | None, publisher: Publisher,
               encode: Encoder) -> EncodingPublisher:
    """Return ``publisher`` given fields, handing them over while only ``local``'s match."""
    if local is None:
        return EncodingPublisher(publisher, encode)
    return LocalPublisher(local, publisher, encode)
