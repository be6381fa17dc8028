# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Recover a bag whose writer was killed: keep every complete chunk.

``recover_bag BAG`` reads the ``.mcap`` file from the start, record by
record, until the first incomplete or damaged record, rewrites the messages
read so far into a complete MCAP file, and writes ``metadata.yaml``. The
original file is kept next to it as ``*.mcap.orig``; run again, it rewrites
the bag from its current file and keeps that first original.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import shutil
import sys
from typing import Sequence

from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from unicycle_tracking.bag.errors import BagError
from unicycle_tracking.bag.metadata import TopicRecord
from unicycle_tracking.bag.writer import BagWriter
import yaml


def _salvage(mcap_path: Path) -> tuple[dict[int, Schema], dict[int, Channel], list[Message]]:
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    with open(mcap_path, 'rb') as stream:
        try:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
        except Exception:  # the cut: an incomplete or damaged record ends the salvage
            pass
    return schemas, channels, messages


def recover(directory: Path) -> tuple[Path, int]:
    """Rewrite a killed recorder's bag in place; return (directory, messages kept)."""
    directory = Path(directory)
    files = sorted(directory.glob('*.mcap'))
    if len(files) != 1:
        raise ValueError(f'{directory}: expected one .mcap file, found {len(files)}')
    original = files[0].with_suffix('.mcap.orig')
    if original.exists():  # recovered before: keep the first original
        schemas, channels, messages = _salvage(files[0])
    else:
        files[0].replace(original)
        schemas, channels, messages = _salvage(original)
    staging = directory.with_name(directory.name + '.recovering')
    shutil.rmtree(staging, ignore_errors=True)  # left by an interrupted recovery
    with BagWriter(staging, file_name=files[0].name) as writer:
        ids = {}
        for channel_id, channel in sorted(channels.items()):
            qos = yaml.safe_load(channel.metadata.get('offered_qos_profiles', '') or '[]') or []
            schema = schemas.get(channel.schema_id)
            ids[channel_id] = writer.add_topic(TopicRecord(
                channel.topic, schema.name if schema else '', qos,
                channel.metadata.get('topic_type_hash', '')))
        for message in messages:
            if message.channel_id in ids:
                writer.write(ids[message.channel_id], message.data, message.log_time,
                             message.publish_time)
    (staging / writer.file_name).replace(files[0])
    (directory / 'metadata.yaml').unlink(missing_ok=True)
    (staging / 'metadata.yaml').replace(directory / 'metadata.yaml')
    staging.rmdir()
    return directory, writer.message_count


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='recover_bag', description=__doc__.strip().split(
        '\n')[0])
    parser.add_argument('bag', type=Path, help='bag directory left by a killed recorder')
    args = parser.parse_args(argv)
    try:
        directory, count = recover(args.bag)
    except (OSError, ValueError, BagError) as error:
        print(f'recover_bag: {error}', file=sys.stderr)
        return 1
    print(f'recovered {count} messages into {directory}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
