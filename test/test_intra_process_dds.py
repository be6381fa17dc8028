# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
In-process delivery over real rclpy endpoints (two participants in this process).

The fact :mod:`unicycle_tracking.ros.intra_process` rests on: Fast DDS
matches a participant's own publisher and subscription as soon as the
second is made, whichever comes first, so a matched count equal to the local
subscriptions leaves no room for anyone else. Then the handover itself: the
message's fields to the local callback and nothing through DDS while nobody
else listens; their CDR bytes on DDS for everyone, the local subscription
included, from the moment another participant's subscription is matched.
The matched counts and the clock read off rclpy's handles
(:mod:`unicycle_tracking.ros.graph`, :mod:`unicycle_tracking.ros.clock`)
are rclpy's own.
"""

import functools

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
import pytest
from rclpy._rclpy_pybind11 import RCLError
from ros_harness import Probe

from unicycle_tracking.core.geometry.se2 import UnicycleInput
from unicycle_tracking.ros.cdr import encode_twist_fields, TwistFields
from unicycle_tracking.ros.clock import clock_ns
from unicycle_tracking.ros.graph import matched_publishers, matched_subscriptions
from unicycle_tracking.ros.intra_process import in_process, LocalTopics
from unicycle_tracking.ros.messages import ODOMETRY_QOS

pytestmark = pytest.mark.dds


def test_one_participants_publisher_and_subscription_match_as_they_are_made():
    with Probe() as probe:
        node = probe.node
        for i in range(20):
            publisher = node.create_publisher(Odometry, f'/pair{i}', 10)
            subscription = node.create_subscription(Odometry, f'/pair{i}', lambda data: None,
                                                    ODOMETRY_QOS, raw=True)
            assert (publisher.get_subscription_count(), subscription.get_publisher_count()) == (
                1, 1), i
            subscription = node.create_subscription(Odometry, f'/reverse{i}',
                                                    lambda data: None, 10, raw=True)
            publisher = node.create_publisher(Odometry, f'/reverse{i}', 10)
            assert (publisher.get_subscription_count(), subscription.get_publisher_count()) == (
                1, 1), i


def test_counts_and_time_read_off_the_handles_are_rclpys_own():
    with Probe() as probe:
        node = probe.node
        publisher = node.create_publisher(Odometry, '/counted', 10)
        assert (matched_subscriptions(publisher), publisher.get_subscription_count()) == (0, 0)
        subscription = node.create_subscription(Odometry, '/counted', lambda data: None, 10)
        assert (matched_subscriptions(publisher), matched_publishers(subscription)) == (
            publisher.get_subscription_count(), subscription.get_publisher_count()) == (1, 1)
        clock = node.get_clock()
        before = clock.now().nanoseconds
        read = clock_ns(clock)
        assert before <= read <= clock.now().nanoseconds
        node.destroy_publisher(publisher)
        node.destroy_subscription(subscription)
        with pytest.raises(RCLError):  # after a destruction: an error, as rclpy's own raises
            matched_subscriptions(publisher)
        with pytest.raises(RCLError):
            matched_publishers(subscription)


def test_commands_go_in_process_until_another_participant_subscribes():
    with Probe('fleet_like') as fleet, Probe('outsider') as outsider:
        local, handed, through_dds = LocalTopics(), [], []

        def take(data):
            with fleet.lock:
                through_dds.append(data)
        subscription = fleet.node.create_subscription(Twist, '/robot0/cmd_vel', take, 10,
                                                      raw=True)
        local.subscribe(subscription, handed.append)
        encode = functools.partial(encode_twist_fields, frame_id='')
        commands = in_process(local, fleet.node.create_publisher(Twist, '/robot0/cmd_vel', 10),
                              encode)
        data = [TwistFields(UnicycleInput(0.1 * i, 0.5), None) for i in range(4)]
        commands.publish(data[0])
        assert handed == [data[0]]  # at once, in this thread, its fields
        heard = outsider.record(Twist, '/robot0/cmd_vel')
        outsider.wait_for(lambda: commands.publisher.get_subscription_count() == 2, 20,
                          "the outsider's subscription matched")
        for item in data[1:]:
            commands.publish(item)
        outsider.wait_for(lambda: len(heard) == 3 and len(through_dds) == 3, 20,
                          'the three later commands, on DDS')
        assert handed == [data[0]]
        assert through_dds == [encode(item) for item in data[1:]]
        assert [(m.angular.z, m.linear.x) for m in heard] == [(0.1 * i, 0.5) for i in (1, 2, 3)]
