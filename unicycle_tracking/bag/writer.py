# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Write serialized messages into a rosbag2 MCAP bag, byte for byte.

Messages go into zstd-compressed chunks of ``chunk_size`` bytes; each full
chunk reaches the file at once and :meth:`BagWriter.flush` pushes it to the
OS, so a killed writer leaves every complete chunk readable
(:mod:`unicycle_tracking.bag.recover`). :meth:`BagWriter.close` writes the
``rosbag2`` metadata record, the summary and ``metadata.yaml``
(:mod:`unicycle_tracking.bag.metadata`). Use it as a context manager.

Every I/O failure (a full disk, a read-only target) raises
:class:`BagWriteError` with one line naming the path; after one, nothing more
is written and :meth:`close` says how to keep what reached the disk.

Schemas are the ``ros2msg`` definitions of the message types, generated from
rosbags' Jazzy type store.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Any, IO, Iterator

from mcap.writer import CompressionType, Writer
from rosbags.typesys import get_typestore, Stores

from unicycle_tracking.bag.errors import BagExists, BagWriteError
from unicycle_tracking.bag.metadata import (
    bag_information, qos_to_yaml, RECORD_KEY, RECORD_NAME, serialized_metadata, TopicRecord,
    write_metadata)

LIBRARY = 'unicycle_tracking recorder'
DEFAULT_CHUNK_SIZE = 256 * 1024
_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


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


def _reason(error: OSError) -> str:
    return error.strerror or type(error).__name__


class BagWriter:
    """One new rosbag2 bag directory being written (an existing one is refused)."""

    def __init__(self, directory: Path, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 file_name: str | None = None) -> None:
        directory = Path(directory)
        try:
            directory.mkdir(parents=True)
        except FileExistsError:
            raise BagExists(f'{directory} exists already') from None
        except OSError as error:
            raise BagWriteError(f'cannot create {directory}: {_reason(error)}') from None
        self.directory = directory
        self.file_name = file_name or f'{directory.name}_0.mcap'
        self.path = directory / self.file_name
        self.failure: BagWriteError | None = None
        self.closed = False
        self.topics: list[TopicRecord] = []
        self._channels: list[int] = []
        self._schemas: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._sequence = 0
        with self._io():
            self._stream: IO[bytes] = open(self.path, 'wb')
            self._mcap = Writer(self._stream, chunk_size=chunk_size,
                                compression=CompressionType.ZSTD)
            self._mcap.start(profile='ros2', library=LIBRARY)

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @contextmanager
    def _io(self) -> Iterator[None]:
        """Turn an OSError into a BagWriteError and remember it: the bag takes no more."""
        if self.failure is not None:
            raise self.failure
        try:
            yield
        except OSError as error:
            raise self._failed(error) from None

    def _failed(self, error: OSError) -> BagWriteError:
        """Remember an I/O failure as the bag's: it takes nothing more."""
        self.failure = BagWriteError(f'cannot write {self.path}: {_reason(error)}')
        return self.failure

    def add_topic(self, topic: TopicRecord) -> int:
        """Register a topic; return the id to write its messages with."""
        if not topic.type_description_hash:
            topic.type_description_hash = type_hash(topic.msgtype)
        with self._io():
            if topic.msgtype not in self._schemas:
                self._schemas[topic.msgtype] = self._mcap.register_schema(
                    topic.msgtype, 'ros2msg', message_definition(topic.msgtype).encode())
            self._channels.append(self._mcap.register_channel(
                topic.name, topic.serialization_format, self._schemas[topic.msgtype],
                {'offered_qos_profiles': qos_to_yaml(topic.offered_qos_profiles),
                 'topic_type_hash': topic.type_description_hash}))
        self.topics.append(topic)
        return len(self.topics) - 1

    def write(self, topic_id: int, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Append one serialized message (kept exactly as given)."""
        if self.failure is not None:  # as _io, without a context manager per message
            raise self.failure
        self._sequence += 1
        try:
            self._mcap.add_message(self._channels[topic_id], log_time_ns, bytes(data),
                                   log_time_ns if publish_time_ns is None else publish_time_ns,
                                   self._sequence)
        except OSError as error:
            raise self._failed(error) from None
        self.topics[topic_id].message_count += 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        self._end_ns = max(self._end_ns, log_time_ns)

    def flush(self) -> None:
        """Push whatever complete chunks were written to the operating system."""
        with self._io():
            self._stream.flush()

    @property
    def message_count(self) -> int:
        """Return the number of messages written so far."""
        return sum(t.message_count for t in self.topics)

    def close(self) -> Path:
        """
        Finish the bag: ``rosbag2`` record, summary, ``metadata.yaml``; return the directory.

        After a write failure the MCAP file is left as it is on disk (every
        complete chunk is readable) and BagWriteError says to run recover_bag.
        """
        if self.closed:
            return self.directory
        self.closed = True
        if self.failure is None:
            information = bag_information(self.file_name, self.topics, self._start_ns or 0,
                                          self._end_ns)
            try:
                with self._io():
                    self._mcap.add_metadata(RECORD_NAME,
                                            {RECORD_KEY: serialized_metadata(information)})
                    self._mcap.finish()
                    self._stream.close()
                    write_metadata(self.directory, information)
                return self.directory
            except BagWriteError:
                pass
        try:
            self._stream.close()
        except OSError:
            pass  # the failure is already reported
        raise BagWriteError(f'{self.failure}; the complete chunks written before it are in '
                            f'{self.path}: free space, then run recover_bag {self.directory}')
