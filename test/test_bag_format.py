# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The bag format without ROS: written by BagWriter, read by two independent readers.

rosbags (through metadata.yaml) and mcap + mcap-ros2-support (straight from
the MCAP file) must both read what was written, byte for byte, and agree
with metadata.yaml. A bag cut short (a killed writer) is recovered up to its
last complete chunk.
"""

import csv
import math
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores
from unicycle_tracking.bag.errors import BagExists
from unicycle_tracking.bag.metadata import default_qos, TopicRecord
from unicycle_tracking.bag.reader import Bag
from unicycle_tracking.bag.recover import recover
from unicycle_tracking.bag.writer import BagWriter, type_hash
from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.sim.simulation import simulate
from unicycle_tracking.study.metrics import tracking_metrics
from unicycle_tracking.study.paper import PAPER_CASES, PAPER_DURATION
import yaml

STORE = get_typestore(Stores.ROS2_JAZZY)
ROOT = Path(__file__).resolve().parents[1]


def odometry_message(t_ns, frame, child, x, y, theta, v, omega):
    """Return a planar nav_msgs/Odometry (rosbags' class)."""
    types = STORE.types
    time = types['builtin_interfaces/msg/Time'](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    return types['nav_msgs/msg/Odometry'](
        header=types['std_msgs/msg/Header'](stamp=time, frame_id=frame), child_frame_id=child,
        pose=types['geometry_msgs/msg/PoseWithCovariance'](
            pose=types['geometry_msgs/msg/Pose'](
                position=types['geometry_msgs/msg/Point'](x=x, y=y, z=0.0),
                orientation=types['geometry_msgs/msg/Quaternion'](
                    x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))),
            covariance=np.zeros(36)),
        twist=types['geometry_msgs/msg/TwistWithCovariance'](
            twist=types['geometry_msgs/msg/Twist'](
                linear=types['geometry_msgs/msg/Vector3'](x=v, y=0.0, z=0.0),
                angular=types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=omega)),
            covariance=np.zeros(36)))


def odometry(i):
    """Return an Odometry stamped i * 10 ms with x = i."""
    return odometry_message(i * 10_000_000, 'odom', 'base_link', float(i), 0.0, 0.0, 0.0, 0.0)


def odometry_bytes(i):
    return bytes(STORE.serialize_cdr(odometry(i), 'nav_msgs/msg/Odometry'))


def write_bag(directory, count, chunk_size=4096, close=True):
    writer = BagWriter(directory, chunk_size=chunk_size)
    topic = writer.add_topic(TopicRecord('/odom', 'nav_msgs/msg/Odometry', [default_qos()]))
    payloads = [odometry_bytes(i) for i in range(count)]
    for i, data in enumerate(payloads):
        writer.write(topic, data, 1_000_000_000 + i * 10_000_000)
    if close:
        writer.close()
    else:
        writer.flush()
    return writer, payloads


def read_with_mcap(directory, decode_every=1):
    """Read every record with mcap; decode every ``decode_every``-th message with mcap_ros2."""
    (path,) = directory.glob('*.mcap')
    decoder = DecoderFactory()
    decoders = {}
    out = []
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        for i, (schema, channel, message) in enumerate(reader.iter_messages()):
            decoded = None
            if i % decode_every == 0:
                if schema.id not in decoders:
                    decoders[schema.id] = decoder.decoder_for(channel.message_encoding, schema)
                decoded = decoders[schema.id](message.data)
            out.append((channel.topic, message.log_time, message.data, decoded, schema, channel))
    return header, out


def assert_bag_readable(directory, decode_every=1):
    """Both readers read the bag; they agree with each other and with metadata.yaml."""
    info = yaml.safe_load((directory / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    with Bag(directory) as bag:
        via_rosbags = [(m.topic, m.log_time_ns, m.data) for m in bag.raw_messages()]
        for name, topic in bag.topics.items():
            assert topic.type_description_hash == type_hash(topic.msgtype)
    header, via_mcap = read_with_mcap(directory, decode_every)
    assert header.profile == 'ros2'
    channels = {channel.id: (schema, channel) for *_, schema, channel in via_mcap}
    for schema, channel in channels.values():
        assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
        assert channel.metadata['topic_type_hash'] == type_hash(schema.name)
        assert yaml.safe_load(channel.metadata['offered_qos_profiles'])
    assert sorted(via_rosbags) == sorted((t, lt, bytes(d)) for t, lt, d, *_ in via_mcap)
    assert info['message_count'] == len(via_rosbags) == sum(counts.values())
    for name, count in counts.items():
        assert sum(1 for m in via_rosbags if m[0] == name) == count
    return via_rosbags, via_mcap


def test_written_bag_reads_identically_with_both_readers(tmp_path):
    _, payloads = write_bag(tmp_path / 'bag', 500)
    via_rosbags, via_mcap = assert_bag_readable(tmp_path / 'bag')
    assert [m[2] for m in via_rosbags] == payloads  # byte for byte, in order
    decoded = [entry[3] for entry in via_mcap]
    assert [d.pose.pose.position.x for d in decoded[:3]] == [0.0, 1.0, 2.0]
    assert decoded[-1].header.frame_id == 'odom'


def test_existing_bag_is_not_overwritten(tmp_path):
    write_bag(tmp_path / 'bag', 3)
    before = (tmp_path / 'bag' / 'metadata.yaml').read_text()
    with pytest.raises(BagExists):
        BagWriter(tmp_path / 'bag')
    assert (tmp_path / 'bag' / 'metadata.yaml').read_text() == before


@pytest.mark.parametrize('cut', [0.3, 0.6, 0.999])
def test_recovery_of_an_unfinished_bag_keeps_every_complete_chunk(tmp_path, cut):
    count, chunk_size = 2000, 8192
    _, payloads = write_bag(tmp_path / 'bag', count, chunk_size=chunk_size, close=False)
    # Like SIGKILL: no summary, no metadata.yaml, and the file cut at some byte.
    (path,) = (tmp_path / 'bag').glob('*.mcap')
    with open(path, 'r+b') as stream:
        stream.truncate(int(path.stat().st_size * cut))
    assert not (tmp_path / 'bag' / 'metadata.yaml').exists()
    _, kept = recover(tmp_path / 'bag')
    via_rosbags, _ = assert_bag_readable(tmp_path / 'bag')
    assert [m[2] for m in via_rosbags] == payloads[:kept]  # a prefix, byte for byte
    # Alike messages compress alike, so bytes are proportional to messages; the
    # chunk that was cut (about chunk_size / message size messages) is lost.
    per_chunk = chunk_size // len(payloads[0]) + 1
    assert cut * count - 2 * per_chunk <= kept <= cut * count + per_chunk


@pytest.mark.parametrize('bag', sorted(p.parent for p in (ROOT / 'bags').rglob('metadata.yaml')),
                         ids=lambda p: p.parent.name)
def test_shipped_bags_pass_both_readers(bag):
    # Every record read by both; every 50th message also decoded by mcap_ros2 (all
    # 18,000 would take most of a minute a bag in pure Python).
    _, via_mcap = assert_bag_readable(bag, decode_every=50)
    decoded = [entry[3] for entry in via_mcap if entry[3] is not None]
    assert len(decoded) >= len(via_mcap) // 50


def test_shipped_summary_matches_the_offline_simulation():
    """The recorded paper runs (bags/summary.csv, from the bags) equal the offline ones."""
    rows = list(csv.DictReader((ROOT / 'bags' / 'summary.csv').open()))
    assert len(rows) == 8
    for row in rows:
        case = next(c for c in PAPER_CASES if c.label == f'origin_{row["origin"]}')
        run = simulate(make_controller(row['controller']), case.reference, case.initial_pose,
                       PAPER_DURATION, 0.01)
        expected = tracking_metrics(run.t, run.state, run.reference, run.command).as_dict()
        for name, value in expected.items():
            assert float(row[name]) == pytest.approx(value, rel=1e-5, abs=1e-5), (row, name)


def test_recovering_twice_keeps_the_first_original(tmp_path):
    _, payloads = write_bag(tmp_path / 'bag', 2000, chunk_size=8192, close=False)
    (path,) = (tmp_path / 'bag').glob('*.mcap')
    with open(path, 'r+b') as stream:
        stream.truncate(path.stat().st_size // 2)
    damaged = path.read_bytes()
    _, first = recover(tmp_path / 'bag')
    _, second = recover(tmp_path / 'bag')  # run again by mistake
    assert path.with_suffix('.mcap.orig').read_bytes() == damaged  # still the damaged file
    assert second == first
    via_rosbags, _ = assert_bag_readable(tmp_path / 'bag')
    assert [m[2] for m in via_rosbags] == payloads[:first]
