# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Read a rosbag2 bag (MCAP or SQLite) with rosbags; every failure is a BagError.

A corrupt or truncated bag raises :class:`BagError` with one line saying
what is wrong, whatever the underlying library raised.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator

from rosbags.rosbag2 import Reader
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.typesys import get_typestore, Stores

from unicycle_tracking.bag.errors import BagError
from unicycle_tracking.bag.metadata import TopicRecord

__all__ = ['Bag', 'BagError', 'RawMessage', 'read_topics']

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


@dataclass(frozen=True)
class RawMessage:
    """A message as stored: topic, receive time (ns) and CDR bytes."""

    topic: str
    log_time_ns: int
    data: bytes


def _fail(path: Path, error: BaseException) -> BagError:
    reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    return BagError(f'cannot read bag {path}: {reason}')


class Bag:
    """An open bag; use as a context manager."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except Exception as error:  # rosbags raises many kinds on corrupt input
            raise _fail(self.path, error) from None

    def __enter__(self) -> 'Bag':
        return self

    def __exit__(self, *exc: Any) -> None:
        self._reader.close()

    @property
    def topics(self) -> dict[str, TopicRecord]:
        """Return the bag's topics by name, as the writer describes them (QoS in v9 form)."""
        return {c.topic: TopicRecord(
                    c.topic, c.msgtype, [dict(q) for q in dump_qos_v9(c.ext.offered_qos_profiles)],
                    c.digest, c.ext.serialization_format, c.msgcount)
                for c in self._reader.connections}

    @property
    def message_count(self) -> int:
        """Return the message count metadata.yaml declares."""
        return self._reader.message_count

    def raw_messages(self, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
        """Yield stored messages in time order (all topics, or those named)."""
        wanted = None if topics is None else set(topics)
        connections = [c for c in self._reader.connections if wanted is None or c.topic in wanted]
        try:
            for connection, timestamp, data in self._reader.messages(connections=connections):
                yield RawMessage(connection.topic, timestamp, bytes(data))
        except Exception as error:
            raise _fail(self.path, error) from None

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, Any]]:
        """Yield (topic, log time ns, deserialized message) in time order."""
        types = {name: topic.msgtype for name, topic in self.topics.items()}
        for raw in self.raw_messages(topics):
            try:
                yield raw.topic, raw.log_time_ns, _TYPESTORE.deserialize_cdr(
                    raw.data, types[raw.topic])
            except Exception as error:
                raise _fail(self.path, error) from None


def read_topics(path: Path, topics: Iterable[str], msgtype: str | None = None
                ) -> dict[str, list[tuple[int, Any]]]:
    """
    Read the named topics into lists of (log time ns, message); BagError on failure.

    With ``msgtype`` (``nav_msgs/msg/Odometry``) every topic must be of that type.
    """
    with Bag(path) as bag:
        missing = [t for t in topics if t not in bag.topics]
        if missing:
            raise BagError(f'bag {path} has no topic {", ".join(missing)} '
                           f'(it has: {", ".join(sorted(bag.topics))})')
        for topic in topics:
            if msgtype is not None and bag.topics[topic].msgtype != msgtype:
                raise BagError(f'bag {path}: topic {topic} is {bag.topics[topic].msgtype}, '
                               f'not {msgtype}')
        out: dict[str, list[tuple[int, Any]]] = {t: [] for t in topics}
        for topic, log_time, msg in bag.messages(topics):
            out[topic].append((log_time, msg))
    return out
