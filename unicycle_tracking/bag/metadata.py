# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
rosbag2's ``metadata.yaml`` (version 9) and the QoS profile strings in it.

QoS profiles are written the way Jazzy's rosbag2 writes them: a YAML list
in a string, policies by name (``reliable``, ``keep_last``, ...), durations
as ``{sec, nsec}`` with rmw's "infinite" 9223372036.854775807 s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

INFINITE = {'sec': 9223372036, 'nsec': 854775807}
METADATA_VERSION = 9


def default_qos() -> dict[str, Any]:
    """Return the QoS profile of a default reliable, volatile, keep-last-10 publisher."""
    return {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
            'durability': 'volatile', 'deadline': dict(INFINITE), 'lifespan': dict(INFINITE),
            'liveliness': 'automatic', 'liveliness_lease_duration': dict(INFINITE),
            'avoid_ros_namespace_conventions': False}


def qos_to_yaml(profiles: list[dict[str, Any]]) -> str:
    """Serialise offered QoS profiles as rosbag2 stores them (a YAML string)."""
    return yaml.safe_dump(profiles, sort_keys=False) if profiles else ''


@dataclass
class TopicRecord:
    """A topic as a bag records it, with its running message count."""

    name: str
    msgtype: str
    offered_qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_description_hash: str = ''
    serialization_format: str = 'cdr'
    message_count: int = 0


def metadata_document(file_name: str, topics: list[TopicRecord], start_ns: int,
                      end_ns: int) -> dict[str, Any]:
    """Return the ``metadata.yaml`` document of a one-file MCAP bag."""
    count = sum(t.message_count for t in topics)
    duration = max(end_ns - start_ns, 0) if count else 0
    start = start_ns if count else 0
    return {'rosbag2_bagfile_information': {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [{
            'topic_metadata': {
                'name': t.name, 'type': t.msgtype, 'serialization_format': t.serialization_format,
                'offered_qos_profiles': qos_to_yaml(t.offered_qos_profiles),
                'type_description_hash': t.type_description_hash},
            'message_count': t.message_count} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': {},
        'ros_distro': 'jazzy',
    }}


def write_metadata(directory: Path, document: dict[str, Any]) -> Path:
    """Write ``metadata.yaml`` atomically (a killed writer leaves no half file)."""
    path = directory / 'metadata.yaml'
    partial = directory / 'metadata.yaml.partial'
    partial.write_text(yaml.safe_dump(document, sort_keys=False))
    partial.replace(path)
    return path
