# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
rosbag2's bag metadata (version 9): ``metadata.yaml`` and the ``rosbag2`` MCAP record.

What Jazzy's rosbag2 writes (``rosbag2_storage/yaml.hpp``, ``qos.cpp``):

* ``metadata.yaml`` holds ``rosbag2_bagfile_information``; in version 9 each
  topic's ``offered_qos_profiles`` is a YAML *sequence* of QoS mappings
  (policies by name: ``reliable``, ``keep_last``, ...; durations as
  ``{sec, nsec}``). A string there is version 8's form, which rosbag2's v9
  parser rejects.
* The MCAP file carries the same document (without the outer key) in a
  metadata record named ``rosbag2``, key ``serialized_metadata``.
* Each MCAP channel keeps ``offered_qos_profiles`` as a YAML string of the same
  sequence, and ``topic_type_hash``.

The QoS mappings are normalised and dumped by rosbags (``parse_qos``,
``dump_qos_v9``), the writer this project takes as the conformance reference;
``test_bag_format`` compares a whole document with one rosbags writes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
import yaml

INFINITE = {'sec': 9223372036, 'nsec': 854775807}
METADATA_VERSION = 9
RECORD_NAME = 'rosbag2'  # the MCAP metadata record rosbag2's MCAP storage reads
RECORD_KEY = 'serialized_metadata'

QosProfile = dict[str, Any]  # one offered QoS profile in rosbag2's v9 form


def default_qos() -> QosProfile:
    """Return the QoS profile of a default reliable, volatile, keep-last-10 publisher."""
    return {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
            'durability': 'volatile', 'deadline': dict(INFINITE), 'lifespan': dict(INFINITE),
            'liveliness': 'automatic', 'liveliness_lease_duration': dict(INFINITE),
            'avoid_ros_namespace_conventions': False}


def qos_sequence(profiles: list[QosProfile]) -> list[QosProfile]:
    """Return offered QoS profiles as rosbags' v9 writer dumps them (a list of mappings)."""
    return [dict(profile) for profile in dump_qos_v9(parse_qos(list(profiles)))]


def qos_to_yaml(profiles: list[QosProfile]) -> str:
    """Serialise offered QoS profiles as an MCAP channel stores them (a YAML string)."""
    return yaml.safe_dump(qos_sequence(profiles), sort_keys=False) if profiles else ''


@dataclass
class TopicRecord:
    """A topic as a bag records it, with its running message count."""

    name: str
    msgtype: str
    offered_qos_profiles: list[QosProfile] = field(default_factory=list)
    type_description_hash: str = ''
    serialization_format: str = 'cdr'
    message_count: int = 0


def bag_information(file_name: str, topics: list[TopicRecord], start_ns: int,
                    end_ns: int) -> dict[str, Any]:
    """Return the ``rosbag2_bagfile_information`` of a one-file MCAP bag."""
    count = sum(t.message_count for t in topics)
    duration = max(end_ns - start_ns, 0) if count else 0
    start = start_ns if count else 0
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [{
            'topic_metadata': {
                'name': t.name, 'type': t.msgtype, 'serialization_format': t.serialization_format,
                'offered_qos_profiles': qos_sequence(t.offered_qos_profiles),
                'type_description_hash': t.type_description_hash},
            'message_count': t.message_count} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': None,  # what rosbag2 and rosbags both write for no custom data
        'ros_distro': 'jazzy',
    }


def serialized_metadata(information: dict[str, Any]) -> str:
    """Return the text of the ``rosbag2`` MCAP record for a bag's information."""
    return yaml.safe_dump(information, sort_keys=False)


def write_metadata(directory: Path, information: dict[str, Any]) -> Path:
    """Write ``metadata.yaml`` atomically (a killed writer leaves no half file)."""
    path = directory / 'metadata.yaml'
    partial = directory / 'metadata.yaml.partial'
    partial.write_text(yaml.safe_dump({'rosbag2_bagfile_information': information},
                                      sort_keys=False))
    partial.replace(path)
    return path
