# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Write serialized messages into a rosbag2 MCAP bag, byte for byte.

Messages go into zstd-compressed chunks of ``chunk_size`` bytes; each full
chunk reaches the file at once and :meth:`BagWriter.flush` pushes it to the
OS, so a killed writer leaves every complete chunk readable
(:mod:`unicycle_tracking.bag.recover`). :meth:`BagWriter.close` writes the
summary and ``metadata.yaml``.

Schemas are the ``ros2msg`` definitions of the message types, generated from
rosbags' Jazzy type store.
"""

from __future__ import annotations

from pathlib import Path
import shutil
from typing import IO

from mcap.writer import CompressionType, Writer
from rosbags.typesys import get_typestore, Stores

from unicycle_tracking.bag.metadata import (
    metadata_document, qos_to_yaml, TopicRecord, write_metadata)

LIBRARY = 'unicycle_tracking recorder'
DEFAULT_CHUNK_SIZE = 256 * 1024
_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class BagExists(FileExistsError):
    """The output bag directory exists and overwriting was not asked for."""


def message_definition(msgtype: str) -> str:
    """Return the ros2msg text of a type with its dependencies ('' if unknown)."""
    try:
        text, _ = _TYPESTORE.generate_msgdef(msgtype, ros_version=2)
    except KeyError:
        return ''
    return text


def type_hash(msgtype: str) -> str:
    """Return the RIHS01 hash of a type ('' if unknown)."""
    try:
        return _TYPESTORE.hash_rihs01(msgtype)
    except KeyError:
        return ''


class BagWriter:
    """One rosbag2 bag directory being written."""

    def __init__(self, directory: Path, overwrite: bool = False,
                 chunk_size: int = DEFAULT_CHUNK_SIZE, file_name: str | None = None) -> None:
        directory = Path(directory)
        if directory.exists():
            if not overwrite:
                raise BagExists(f'{directory} exists; pass overwrite to replace it')
            shutil.rmtree(directory)
        directory.mkdir(parents=True)
        self.directory = directory
        self.file_name = file_name or f'{directory.name}_0.mcap'
        self._stream: IO[bytes] = open(directory / self.file_name, 'wb')
        self._mcap = Writer(self._stream, chunk_size=chunk_size,
                            compression=CompressionType.ZSTD)
        self._mcap.start(profile='ros2', library=LIBRARY)
        self.topics: list[TopicRecord] = []
        self._channels: list[int] = []
        self._schemas: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._sequence = 0
        self.closed = False

    def add_topic(self, topic: TopicRecord) -> int:
        """Register a topic; return the id to write its messages with."""
        if topic.msgtype not in self._schemas:
            self._schemas[topic.msgtype] = self._mcap.register_schema(
                topic.msgtype, 'ros2msg', message_definition(topic.msgtype).encode())
        if not topic.type_description_hash:
            topic.type_description_hash = type_hash(topic.msgtype)
        self._channels.append(self._mcap.register_channel(
            topic.name, 'cdr', self._schemas[topic.msgtype],
            {'offered_qos_profiles': qos_to_yaml(topic.offered_qos_profiles),
             'topic_type_hash': topic.type_description_hash}))
        self.topics.append(topic)
        return len(self.topics) - 1

    def write(self, topic_id: int, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Append one serialized message (kept exactly as given)."""
        self._sequence += 1
        self._mcap.add_message(self._channels[topic_id], log_time_ns, bytes(data),
                               log_time_ns if publish_time_ns is None else publish_time_ns,
                               self._sequence)
        self.topics[topic_id].message_count += 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        self._end_ns = max(self._end_ns, log_time_ns)

    def flush(self) -> None:
        """Push whatever complete chunks were written to the operating system."""
        self._stream.flush()

    @property
    def message_count(self) -> int:
        """Return the number of messages written so far."""
        return sum(t.message_count for t in self.topics)

    def close(self) -> Path:
        """Finish the MCAP file (summary) and write metadata.yaml; return the directory."""
        if not self.closed:
            self._mcap.finish()
            self._stream.close()
            write_metadata(self.directory, metadata_document(
                self.file_name, self.topics, self._start_ns or 0, self._end_ns))
            self.closed = True
        return self.directory
