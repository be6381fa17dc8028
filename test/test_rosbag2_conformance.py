# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Our bags are what rosbag2 (Jazzy) writes and parses.

No rosbag2 here, so two stand-ins:

* rosbags' own v9 MCAP writer is the conformance reference: our
  ``metadata.yaml`` and ``rosbag2`` MCAP record must have its keys, with the
  same types, and the same values where the content is the same;
* :func:`parse_v9` does what rosbag2's ``YAML::convert<BagMetadata>::decode``
  (rosbag2_storage/yaml.hpp, qos.cpp on the jazzy branch) does with each
  field for a version 9 document: ``offered_qos_profiles`` must be a sequence
  of QoS mappings (the version 8 string fails there), policies by name,
  durations as {sec, nsec}.

Bags written before this (QoS as a string) stay readable by our tools.
"""

import shutil
import subprocess

from mcap.reader import make_reader
import pytest
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
from test_bag_format import odometry_bytes, ROOT
from test_bag_tools import good_bag, simulated  # noqa: F401 (fixtures)

from unicycle_tracking.bag.metadata import default_qos, TopicRecord
from unicycle_tracking.bag.reader import Bag
from unicycle_tracking.bag.recover import recover
from unicycle_tracking.bag.writer import BagWriter
from unicycle_tracking.processes import executable
import yaml

STORE = get_typestore(Stores.ROS2_JAZZY)
# rmw_qos_*_policy_to_str (rmw/qos_string_conversions.c) and rosbag2's 'unknown'
POLICIES = {
    'history': {'system_default', 'keep_last', 'keep_all', 'unknown'},
    'reliability': {'system_default', 'reliable', 'best_effort', 'best_available', 'unknown'},
    'durability': {'system_default', 'transient_local', 'volatile', 'best_available',
                   'unknown'},
    'liveliness': {'system_default', 'automatic', 'manual_by_topic', 'best_available',
                   'unknown'},
}
LATCHED = {**default_qos(), 'depth': 1, 'durability': 'transient_local'}
BEST_EFFORT = {**default_qos(), 'history': 'unknown', 'depth': 0,
               'reliability': 'best_effort'}
TOPICS = [('/odom', 'nav_msgs/msg/Odometry', [default_qos(), BEST_EFFORT]),
          ('/reference_path', 'nav_msgs/msg/Path', [LATCHED]),
          ('/reference', 'nav_msgs/msg/Odometry', [default_qos()])]


def _duration(node, what):
    assert isinstance(node, dict) and set(node) == {'sec', 'nsec'}, what
    assert all(isinstance(v, int) and v >= 0 for v in node.values()), what


def _qos(node, what):
    assert isinstance(node, dict), f'{what}: a QoS profile must be a mapping'
    for policy, names in POLICIES.items():
        assert node[policy] in names, f'{what}.{policy}: {node[policy]!r}'
    assert isinstance(node['depth'], int) and not isinstance(node['depth'], bool)
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        _duration(node[key], f'{what}.{key}')
    assert isinstance(node['avoid_ros_namespace_conventions'], bool)


def parse_v9(info):
    """Decode ``rosbag2_bagfile_information`` as rosbag2 Jazzy does; AssertionError if it fails."""
    assert info['version'] == 9
    assert isinstance(info['storage_identifier'], str)
    assert isinstance(info['duration']['nanoseconds'], int)
    assert isinstance(info['starting_time']['nanoseconds_since_epoch'], int)
    assert isinstance(info['message_count'], int)
    assert isinstance(info['topics_with_message_count'], list)
    for entry in info['topics_with_message_count']:
        topic = entry['topic_metadata']
        assert all(isinstance(topic[k], str) for k in (
            'name', 'type', 'serialization_format', 'type_description_hash'))
        profiles = topic['offered_qos_profiles']
        assert isinstance(profiles, list), (
            f"{topic['name']}: offered_qos_profiles must be a sequence in version 9, "
            f'got {type(profiles).__name__}')
        for i, profile in enumerate(profiles):
            _qos(profile, f"{topic['name']}[{i}]")
        assert isinstance(entry['message_count'], int)
    assert all(isinstance(p, str) for p in info['relative_file_paths'])
    assert isinstance(info['compression_format'], str)
    assert isinstance(info['compression_mode'], str)
    for file in info['files']:
        assert isinstance(file['path'], str) and isinstance(file['message_count'], int)
        assert isinstance(file['duration']['nanoseconds'], int)
        assert isinstance(file['starting_time']['nanoseconds_since_epoch'], int)
    custom = info['custom_data']
    assert custom is None or (isinstance(custom, dict) and all(
        isinstance(v, str) for v in custom.values()))
    assert isinstance(info['ros_distro'], str)
    return info


def rosbags_qos(profile):
    def duration(d):
        return QosTime(d['sec'], d['nsec'])
    return Qos(QosHistory[profile['history'].upper()], profile['depth'],
               QosReliability[profile['reliability'].upper()],
               QosDurability[profile['durability'].upper()], duration(profile['deadline']),
               duration(profile['lifespan']), QosLiveliness[profile['liveliness'].upper()],
               duration(profile['liveliness_lease_duration']),
               profile['avoid_ros_namespace_conventions'])


def write_both(root, count=20):
    """Write the same topics and messages with our writer and with rosbags' v9 writer."""
    ours = root / 'ours'
    with BagWriter(ours, chunk_size=4096) as writer:
        ids = [writer.add_topic(TopicRecord(name, msgtype, profiles))
               for name, msgtype, profiles in TOPICS]
        for i in range(count):
            writer.write(ids[0], odometry_bytes(i), 1_000 + i)
            writer.write(ids[2], odometry_bytes(i), 1_000 + i)
    reference = root / 'rosbags'
    with Writer(reference, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = [writer.add_connection(name, msgtype, typestore=STORE,
                                             offered_qos_profiles=[rosbags_qos(p) for p in q])
                       for name, msgtype, q in TOPICS]
        for i in range(count):
            writer.write(connections[0], 1_000 + i, odometry_bytes(i))
            writer.write(connections[2], 1_000 + i, odometry_bytes(i))
    return ours, reference


def information(bag):
    return yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


def rosbag2_records(bag):
    """Return the ``rosbag2`` metadata records of a bag's MCAP file."""
    (path,) = bag.glob('*.mcap')
    with open(path, 'rb') as stream:
        return [record.metadata for record in make_reader(stream).iter_metadata()
                if record.name == 'rosbag2']


def assert_same_shape(ours, reference, where='metadata'):
    """Assert the same keys and types, recursively (lists compared item by item)."""
    assert type(ours) is type(reference), f'{where}: {type(ours)} vs {type(reference)}'
    if isinstance(ours, dict):
        assert set(ours) == set(reference), f'{where}: {sorted(ours)} vs {sorted(reference)}'
        for key in ours:
            assert_same_shape(ours[key], reference[key], f'{where}.{key}')
    elif isinstance(ours, list):
        assert len(ours) == len(reference), where
        for i, (a, b) in enumerate(zip(ours, reference)):
            assert_same_shape(a, b, f'{where}[{i}]')


def test_metadata_matches_the_rosbags_v9_writer_key_for_key(tmp_path):
    ours, reference = write_both(tmp_path)
    mine, theirs = information(ours), information(reference)
    assert_same_shape(mine, theirs)
    parse_v9(mine)
    parse_v9(theirs)  # the stand-in parser accepts the reference writer's output
    # Same content, same values: all but the file name and the writer's name for itself.
    for key in ('version', 'storage_identifier', 'duration', 'starting_time', 'message_count',
                'topics_with_message_count', 'compression_format', 'compression_mode',
                'custom_data'):
        assert mine[key] == theirs[key], key
    assert mine['relative_file_paths'] == ['ours_0.mcap']  # rosbag2's <dir>_0.mcap
    assert mine['ros_distro'] == 'jazzy'


def test_the_mcap_file_carries_rosbag2_serialized_metadata(tmp_path):
    ours, reference = write_both(tmp_path)
    (mine,), (theirs,) = rosbag2_records(ours), rosbag2_records(reference)
    assert set(mine) == set(theirs) == {'serialized_metadata'}
    document = yaml.safe_load(mine['serialized_metadata'])
    assert document == information(ours)  # the same document as metadata.yaml
    assert_same_shape(document, yaml.safe_load(theirs['serialized_metadata']))


def test_channel_metadata_is_rosbag2s(tmp_path):
    ours, _ = write_both(tmp_path)
    (path,) = ours.glob('*.mcap')
    with open(path, 'rb') as stream:
        channels = make_reader(stream).get_summary().channels.values()
    by_topic = {c.topic: c.metadata for c in channels}
    for name, msgtype, profiles in TOPICS:
        # rosbag2_storage_mcap: the v9 sequence serialised to a string, and the type hash
        assert set(by_topic[name]) == {'offered_qos_profiles', 'topic_type_hash'}
        assert yaml.safe_load(by_topic[name]['offered_qos_profiles']) == profiles
        assert by_topic[name]['topic_type_hash'] == STORE.hash_rihs01(msgtype)


def test_rosbag2s_parser_stand_in_rejects_the_old_string_form():
    old = yaml.safe_load((ROOT / 'test' / 'data' / 'v9_string_qos_metadata.yaml').read_text())
    with pytest.raises(AssertionError, match='must be a sequence'):
        parse_v9(old['rosbag2_bagfile_information'])


@pytest.mark.parametrize('bag', sorted(p.parent for p in (ROOT / 'bags').rglob('metadata.yaml')),
                         ids=lambda p: p.parent.name)
def test_shipped_bags_are_rosbag2_v9(bag):
    info = parse_v9(information(bag))
    (record,) = rosbag2_records(bag)
    assert yaml.safe_load(record['serialized_metadata']) == info


def test_recovered_bag_is_rosbag2_v9(tmp_path):
    directory = tmp_path / 'bag'
    writer = BagWriter(directory, chunk_size=4096)
    topic = writer.add_topic(TopicRecord('/odom', 'nav_msgs/msg/Odometry', [BEST_EFFORT]))
    for i in range(300):
        writer.write(topic, odometry_bytes(i), i)
    writer.flush()  # killed here: no summary, no metadata.yaml
    _, kept = recover(directory)
    info = parse_v9(information(directory))
    assert info['topics_with_message_count'][0]['topic_metadata'][
        'offered_qos_profiles'] == [BEST_EFFORT]
    assert info['message_count'] == kept > 0
    (record,) = rosbag2_records(directory)
    assert yaml.safe_load(record['serialized_metadata']) == info


def as_old_bag(good, root):
    """Return a copy of a bag whose metadata.yaml has QoS as a string (what we wrote before)."""
    old = root / 'old'
    shutil.copytree(good, old)
    document = yaml.safe_load((old / 'metadata.yaml').read_text())
    for entry in document['rosbag2_bagfile_information']['topics_with_message_count']:
        meta = entry['topic_metadata']
        meta['offered_qos_profiles'] = yaml.safe_dump(meta['offered_qos_profiles'],
                                                      sort_keys=False)
    document['rosbag2_bagfile_information']['custom_data'] = {}
    (old / 'metadata.yaml').write_text(yaml.safe_dump(document, sort_keys=False))
    return old


def test_bags_of_the_old_form_stay_readable(good_bag, tmp_path):  # noqa: F811
    old = as_old_bag(good_bag, tmp_path)
    with pytest.raises(AssertionError):
        parse_v9(information(old))
    with Bag(old) as bag, Bag(good_bag) as new:
        assert bag.topics == new.topics
        assert list(bag.raw_messages()) == list(new.raw_messages())
    out = subprocess.run([executable('analyze'), str(old), '--output', str(tmp_path / 'a')],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / 'a' / 'metrics.csv').exists()
    out = subprocess.run([executable('replay'), str(old), '--rate', '100', '--start-delay', '0'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
