# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
recorder: record topics into a rosbag2 bag directory in MCAP storage.

Subscribes serialized (raw): messages are written byte for byte as they
arrived, stamped with their receive time on the node's clock (simulated
time with ``use_sim_time``), into zstd-compressed chunks. Topics are found
by discovery (their type and offered QoS come from the publishers); a hint
``topic=pkg/msg/Type`` in ``topic_types`` subscribes before any
publisher exists, so nothing published later is missed. Names are resolved like any
topic name (relative ones under the node's namespace).

On SIGINT/SIGTERM the recorder first takes the messages already queued for
it (until none has come for 0.2 s, at most 2 s), then finishes the bag:
summary, ``metadata.yaml`` with the message counts received. A bag left by
SIGKILL keeps every complete chunk: ``recover_bag BAG`` rewrites it. An
existing output directory is refused unless ``overwrite`` is true.

Progress: at every flush (``flush_period``) ``/diagnostics`` gets
``<recorder>: recording``, the messages written so far, in all and per topic
(``messages on /odom``), ERROR once a write failed.

A write that fails (a full disk, a file-size limit, a vanished target) stops
the recording: one line names the path and the error, every complete chunk
written before it stays in the bag (``recover_bag`` makes it whole once there
is room) and the recorder exits 1. An output it cannot create (a read-only
directory) is one line and exit 1 at start-up.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
import shutil
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from unicycle_tracking.bag.errors import BagError, BagExists
from unicycle_tracking.bag.metadata import TopicRecord
from unicycle_tracking.bag.writer import BagWriter, DEFAULT_CHUNK_SIZE
from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting, settings_of
from unicycle_tracking.core.loop.health import HealthReport, Level
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.diagnostics import diagnostic_array, DIAGNOSTICS_TOPIC
from unicycle_tracking.ros.intra_process import LocalTopics
from unicycle_tracking.ros.messages import message_class, qos_to_dict
from unicycle_tracking.ros.parameters import declare, ParameterError
from unicycle_tracking.ros.runner import ManagedNode, run, StartupError

DEFAULT_TOPICS = ['reference', 'reference_path', 'odom', 'cmd_vel', 'tracking_error',
                  'tracking_error_metrics', '/clock']
DISCOVERY_PERIOD = 0.1  # s of wall time
QUIET_BEFORE_CLOSE = 0.2  # s without a message before a stopped recorder closes the bag


@dataclass(frozen=True)
class RecorderConfig:
    """The recorder's parameters: where, what, how."""

    output: str = setting('bag', 'bag directory to write', validation.text)
    topics: list[str] = setting(DEFAULT_TOPICS, 'topics to record', validation.text_array)
    topic_types: list[str] = setting(
        [''], 'optional hints topic=pkg/msg/Type to subscribe before the topic has publishers',
        validation.optional_text_array)
    overwrite: bool = setting(False, 'replace an existing output directory', validation.boolean)
    chunk_size: int = setting(
        DEFAULT_CHUNK_SIZE, 'MCAP chunk size (bytes)', validation.bounded_integer(1024, 2**30))
    flush_period: float = setting(
        1.0, 'push complete chunks to disk every this many s',
        validation.bounded(0.0, 60.0, low_open=True))


SETTINGS = settings_of(RecorderConfig)


class Recorder(ManagedNode):
    """Subscribe raw and write every message to the bag."""

    def __init__(self, local: LocalTopics | None = None, **node_options: Any) -> None:
        """
        Declare the parameters, open the bag, subscribe to the hinted topics.

        With ``local`` (a ``stack``) the process's own publishers that hand
        their messages over in process (:mod:`unicycle_tracking.ros.intra_process`)
        hand this recorder their CDR bytes; it writes them as it writes what DDS
        delivers.
        """
        super().__init__('recorder', **node_options)
        self.local = local
        p = self.config = declare(self, RecorderConfig)
        self.writer = open_bag(Path(p.output), p.overwrite, p.chunk_size)
        self.wanted = [self.resolve_topic_name(t) for t in p.topics]
        self.records: dict[str, TopicRecord] = {}
        self.last_message = -math.inf
        for hint in p.topic_types:
            name, _, type_name = hint.partition('=')
            if not name or self.resolve_topic_name(name) not in self.wanted:
                raise ParameterError(f"parameter 'topic_types': got {hint!r}, allowed: "
                                     'topic=pkg/msg/Type for a recorded topic')
            try:
                self.start_recording(self.resolve_topic_name(name), type_name, None)
            except ValueError as error:
                raise ParameterError(f"parameter 'topic_types': {error}") from None
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(DISCOVERY_PERIOD, self.discover, clock=steady)
        self.create_timer(p.flush_period, self.flush, clock=steady)
        self.get_logger().info(f'recording {", ".join(self.wanted)} into {p.output}')

    def discover(self) -> None:
        """Subscribe to wanted topics that have publishers."""
        for name in self.wanted:
            if name not in self.records:
                infos = self.get_publishers_info_by_topic(name)
                if infos:
                    self.start_recording(name, infos[0].topic_type, infos)

    def describe(self, name: str, type_name: str, subscribed_to: list) -> TopicRecord:
        """
        Return the bag record of a topic: its type, offered QoS and type hash.

        Taken from the publishers subscribed to and those present when the
        first message arrives, and kept: the MCAP channel and metadata.yaml
        must carry the same description. A publisher that left before its
        first message was taken (a stack stopping) still describes it.
        """
        record = TopicRecord(name, type_name)
        for info in [*subscribed_to, *self.get_publishers_info_by_topic(name)]:
            profile = qos_to_dict(info.qos_profile)
            if profile not in record.offered_qos_profiles:
                record.offered_qos_profiles.append(profile)
            if not record.type_description_hash and str(info.topic_type_hash):
                record.type_description_hash = str(info.topic_type_hash)
        return record

    def start_recording(self, name: str, type_name: str, infos: list | None) -> None:
        """Subscribe raw to ``name`` with a QoS every publisher can serve."""
        msg_type = message_class(type_name)
        reliable = infos is None or all(
            i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
        latched = infos is not None and all(
            i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=1000,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        topic_ids: list[int] = []

        def on_message(data: bytes) -> None:
            now = clock_ns(self.get_clock())  # no Time object per message
            if self.failure is not None:
                return
            try:
                if not topic_ids:
                    record = self.describe(name, type_name, infos or [])
                    topic_ids.append(self.writer.add_topic(record))
                    self.get_logger().info(f'first message on {name}')
                self.writer.write(topic_ids[0], data, now)
            except BagError as error:
                self.stop_on(error)
            self.last_message = time.monotonic()

        self.records[name] = TopicRecord(name, type_name)  # subscribed, nothing written yet
        self.get_logger().debug(f'subscribed to {name} ({type_name})')
        subscription = self.create_subscription(msg_type, name, on_message, qos, raw=True)
        if self.local is not None:
            self.local.subscribe(subscription, on_message, takes_bytes=True)

    def flush(self) -> None:
        """Push complete chunks to disk (a killed recorder keeps them); report progress."""
        if self.failure is None:
            try:
                self.writer.flush()
            except BagError as error:
                self.stop_on(error)
        self.publish_progress()

    def publish_progress(self) -> None:
        """Publish /diagnostics: what has been written, per topic."""
        values = {'output': self.config.output, 'messages': str(self.writer.message_count),
                  **{f'messages on {r.name}': str(r.message_count) for r in self.writer.topics}}
        report = HealthReport(Level.OK, f'{self.writer.message_count} messages written', values)
        if self.failure is not None:
            report = HealthReport(Level.ERROR, self.failure, values)
        self.diagnostics_publisher.publish(diagnostic_array(self, 'recording', report))

    def stop_on(self, error: BagError) -> None:
        """Stop recording after a write failure; the runner reports it and exits 1."""
        self.failure = str(error)
        self.finished = True

    def busy(self) -> bool:
        """Return True while messages still arrive (drain the queues before closing)."""
        return (self.failure is None
                and time.monotonic() - self.last_message < QUIET_BEFORE_CLOSE)

    def on_exit(self) -> None:
        """Finish the bag: summary and metadata.yaml."""
        if self.local is not None:  # nothing more comes in process
            self.local.leave(self)
        started = time.monotonic()
        try:
            directory = self.writer.close()
        except BagError as error:
            self.failure = str(error)
            return
        counts = ', '.join(f'{r.name} {r.message_count}' for r in self.writer.topics)
        self.get_logger().info(f'wrote {directory} ({self.writer.message_count} messages: '
                               f'{counts}) in {time.monotonic() - started:.2f} s')


def open_bag(output: Path, overwrite: bool, chunk_size: int) -> BagWriter:
    """Start the bag: refuse an existing one unless ``overwrite``, one line on any failure."""
    if overwrite and output.exists():
        try:
            shutil.rmtree(output)
        except OSError as error:
            raise StartupError(f'cannot replace {output}: {error.strerror}') from None
    try:
        return BagWriter(output, chunk_size)
    except BagExists as error:
        raise ParameterError(f"parameter 'output': {error}; set overwrite:=true to replace "
                             'it') from None
    except BagError as error:
        raise StartupError(str(error)) from None


def main(argv: list[str] | None = None) -> int:
    # rclpy's EventsExecutor: benchmark 5 keeps 3x the messages a second the
    # SingleThreadedExecutor keeps (its wait set is rebuilt for every message).
    return run('recorder', Recorder, __doc__, SETTINGS, argv, executor='events',
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
