# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""SubscriberWait: publishing starts at the first moment enough subscribers matched, then stays."""

import pytest
from unicycle_tracking.core.config.settings import from_values
from unicycle_tracking.ros.graph import named_more_than_once, SubscriberWait, SubscriberWaitConfig


class CountingPublisher:
    """A publisher whose matched-subscription count the test sets."""

    def __init__(self) -> None:
        self.count = 0

    def get_subscription_count(self) -> int:
        return self.count


def test_zero_wanted_is_ready_at_once():
    assert SubscriberWait(CountingPublisher(), 0).check()


def test_waits_for_the_count_then_latches():
    publisher = CountingPublisher()
    wait = SubscriberWait(publisher, 2)
    assert not wait.check()
    publisher.count = 1
    assert not wait.check()
    publisher.count = 2
    assert wait.check()
    publisher.count = 0  # a subscriber leaving later does not stop a running publisher
    assert wait.check() and wait.ready


def test_parameter_refuses_negative_counts():
    with pytest.raises(ValueError, match=r'allowed: an integer in \[0, 1000\]'):
        from_values(SubscriberWaitConfig, {'wait_for_subscribers': -1})


def test_a_name_the_graph_holds_twice_is_found_with_its_namespace():
    graph = [('fleet', '/'), ('fleet_simulator', '/'), ('fleet', '/'),
             ('tracking_controller', '/robot0'), ('tracking_controller', '/robot1')]
    assert named_more_than_once(graph, ['/fleet', '/fleet_simulator']) == ['/fleet']
    assert named_more_than_once(graph, ['/robot0/tracking_controller']) == []
    assert named_more_than_once(graph + [('fleet_b', '/')], ['/fleet_b']) == []
