# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
In-process delivery's decisions, with stand-ins for rclpy's endpoints (no DDS).

A publication goes to the local callbacks only while the publisher's
matched count is exactly its local subscriptions, as its fields (strings
here), encoded (to bytes here) only for DDS and for a subscription that
takes bytes (a recorder in the process); anyone else matched sends
it to DDS, for good; a subscription of another type or an incompatible QoS
is not local; what another thread publishes reaches the callbacks subscribed
when it is delivered, at most the newest of each history's depth.
``test_fleet_dds`` covers it live, and the one fact it rests on (Fast DDS
matches one participant's endpoints as they are made).
"""

from geometry_msgs.msg import Twist, TwistStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy

from unicycle_tracking.ros.intra_process import in_process, LocalTopics, TaskDelivery

RELIABLE = QoSProfile(depth=10)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)


class Endpoint:
    """A publisher's or a subscription's topic, type and QoS; a publisher's matches."""

    def __init__(self, topic='/robot0/cmd_vel', msg_type=Twist, qos=RELIABLE):
        self.topic_name, self.msg_type, self.qos_profile = topic, msg_type, qos
        self.matched = 0
        self.sent = []

    @property
    def handle(self):  # what ros.graph reads the matched count off
        return self

    def get_subscription_count(self):
        return self.matched

    def publish(self, data):
        self.sent.append(data)


class Executor:
    """Keeps the tasks posted to it; runs them when told."""

    def __init__(self):
        self.tasks = []

    def create_task(self, callback, *args):
        self.tasks.append((callback, args))

    def run(self):
        tasks, self.tasks = self.tasks, []
        for callback, args in tasks:
            callback(*args)


def subscribed(local, received, **endpoint):
    subscription = Endpoint(**endpoint)
    local.subscribe(subscription, received.append)
    return subscription


def test_without_a_registry_every_message_is_encoded_for_dds():
    publisher = Endpoint()
    in_process(None, publisher, str.encode).publish('command')
    assert publisher.sent == [b'command']


def test_the_only_matched_subscription_being_local_gets_the_fields_without_dds():
    local, received = LocalTopics(), []
    subscribed(local, received)
    publisher = Endpoint()
    publisher.matched = 1
    out = in_process(local, publisher, str.encode)
    out.publish('command')
    assert received == ['command']
    assert publisher.sent == []


def test_every_local_subscription_gets_it_and_nobody_is_called_twice():
    local, first, second = LocalTopics(), [], []
    subscribed(local, first)
    subscribed(local, second)
    publisher = Endpoint()
    publisher.matched = 2
    in_process(local, publisher, str.encode).publish('x')
    assert (first, second, publisher.sent) == (['x'], ['x'], [])


def test_a_subscription_that_takes_bytes_gets_the_encoded_message_in_process():
    local, fields, data = LocalTopics(), [], []
    subscribed(local, fields)
    recorder = Endpoint()
    local.subscribe(recorder, data.append, takes_bytes=True)  # a recorder in the process
    publisher = Endpoint()
    publisher.matched = 2
    out = in_process(local, publisher, str.encode)
    out.publish('x')
    executor, delivery = Executor(), TaskDelivery()
    delivery.publish(out, 'y')
    delivery.post(executor)
    executor.run()
    assert (fields, data, publisher.sent) == (['x', 'y'], [b'x', b'y'], [])


def test_someone_else_matched_sends_it_on_dds_for_good():
    local, received = LocalTopics(), []
    subscribed(local, received)
    publisher = Endpoint()
    publisher.matched = 2  # ours and a recorder's
    out = in_process(local, publisher, str.encode)
    out.publish('1')
    publisher.matched = 1  # the recorder left: older messages may still be queued in DDS
    out.publish('2')
    assert publisher.sent == [b'1', b'2']
    assert received == []  # the local subscription takes them from DDS like everyone's


def test_nothing_local_or_a_local_subscription_not_yet_matched_goes_to_dds():
    local, received = LocalTopics(), []
    publisher = Endpoint()
    out = in_process(local, publisher, str.encode)
    out.publish('nobody')
    subscribed(local, received)
    out.publish('not matched')  # cannot happen in one participant; DDS decides then
    publisher.matched = 1
    out.publish('matched')
    assert publisher.sent == [b'nobody', b'not matched']
    assert received == ['matched']


def test_another_type_another_topic_or_an_incompatible_qos_is_not_local():
    local, received = LocalTopics(), []
    subscribed(local, received, msg_type=TwistStamped)
    subscribed(local, received, topic='/robot1/cmd_vel')
    publisher = Endpoint(qos=BEST_EFFORT)
    subscribed(local, received)  # reliable: a best-effort writer cannot match it
    publisher.matched = 1  # whoever that is, it is none of ours
    in_process(local, publisher, str.encode).publish('x')
    assert received == []
    assert publisher.sent == [b'x']


def test_a_best_effort_subscription_takes_a_reliable_publishers_messages():
    local, received = LocalTopics(), []
    subscribed(local, received, qos=BEST_EFFORT)  # the controllers' odometry QoS
    publisher = Endpoint()
    publisher.matched = 1
    in_process(local, publisher, str.encode).publish('odometry')
    assert received == ['odometry']


def test_a_forgotten_subscription_gets_nothing_more():
    local, received = LocalTopics(), []
    subscription = subscribed(local, received)
    publisher = Endpoint()
    publisher.matched = 1
    out = in_process(local, publisher, str.encode)
    out.publish('1')
    local.forget(subscription)
    publisher.matched = 0  # destroyed
    out.publish('2')
    assert received == ['1']
    assert publisher.sent == [b'2']


def test_a_node_that_left_gets_nothing_more_from_a_task_still_queued():
    local, received, others = LocalTopics(), [], []
    node = type('Node', (), {})()
    node.subscriptions = [subscribed(local, received), subscribed(local, received,
                                                                  topic='/robot0/odom')]
    subscribed(local, others)  # another node's, on the same topic
    publisher = Endpoint()
    publisher.matched = 2
    executor, delivery = Executor(), TaskDelivery()
    delivery.publish(in_process(local, publisher, str.encode), 'late')
    delivery.post(executor)
    local.leave(node)  # its last words said (on_exit)
    executor.run()
    assert (received, others) == ([], ['late'])


def test_another_threads_messages_reach_the_executors_thread_in_one_task_in_order():
    local, received = LocalTopics(), []
    subscribed(local, received)
    publisher = Endpoint()
    publisher.matched = 1
    out = in_process(local, publisher, str.encode)
    executor, delivery = Executor(), TaskDelivery()
    delivery.publish(out, '1')
    delivery.publish(out, '2')
    assert received == []  # nothing runs in the publishing thread
    delivery.post(executor)
    assert len(executor.tasks) == 1
    executor.run()
    delivery.post(executor)  # nothing kept: nothing posted
    assert executor.tasks == []
    assert received == ['1', '2']
    assert publisher.sent == []


def test_an_executor_behind_gets_one_task_with_the_newest_messages_its_histories_keep():
    local, shallow, deep = LocalTopics(), [], []
    subscribed(local, shallow, qos=QoSProfile(depth=2))
    subscribed(local, deep, qos=QoSProfile(depth=50))
    publisher = Endpoint(qos=QoSProfile(depth=3))
    publisher.matched = 2
    out = in_process(local, publisher, str.encode)
    executor, delivery = Executor(), TaskDelivery()
    for tick in range(1, 8):  # the executor's thread is busy for seven ticks
        delivery.publish(out, '%d' % tick)
        delivery.post(executor)
    assert len(executor.tasks) == 1  # no queue of tasks growing while it is behind
    executor.run()
    assert shallow == ['6', '7']  # a reader's history: its newest two
    assert deep == ['5', '6', '7']  # the writer's history: its newest three
    delivery.publish(out, '8')
    delivery.post(executor)
    executor.run()
    assert (shallow[-1], deep[-1]) == ('8', '8')


def test_a_job_after_the_delivery_runs_at_once_unless_a_delivery_waits():
    local, received, jobs = LocalTopics(), [], []
    subscribed(local, received)
    publisher = Endpoint()
    publisher.matched = 1
    out = in_process(local, publisher, str.encode)
    executor, delivery = Executor(), TaskDelivery()
    delivery.after(executor, lambda: jobs.append(len(received)))
    assert (jobs, executor.tasks) == ([0], [])  # nothing waits: now
    delivery.publish(out, 'odometry')
    delivery.post(executor)
    delivery.after(executor, lambda: jobs.append(len(received)))
    assert jobs == [0]
    executor.run()
    assert jobs == [0, 1]  # behind the waiting delivery: after its message


def test_another_thread_publishes_on_dds_at_once_what_is_not_in_process():
    local, received = LocalTopics(), []
    subscribed(local, received)
    shared, plain = Endpoint(), Endpoint(topic='/robot0/odom')
    shared.matched = 2
    executor, delivery = Executor(), TaskDelivery()
    delivery.publish(in_process(local, shared, str.encode), 'shared')
    delivery.publish(in_process(None, plain, str.encode), 'plain')
    delivery.post(executor)
    assert (shared.sent, plain.sent, executor.tasks) == ([b'shared'], [b'plain'], [])


def test_a_subscription_forgotten_before_its_messages_are_delivered_gets_nothing():
    local, received = LocalTopics(), []
    subscription = subscribed(local, received)
    publisher = Endpoint()
    publisher.matched = 1
    executor, delivery = Executor(), TaskDelivery()
    delivery.publish(in_process(local, publisher, str.encode), 'late')
    delivery.post(executor)
    local.forget(subscription)  # the controller was cleaned up meanwhile
    executor.run()
    assert received == []
