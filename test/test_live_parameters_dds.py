# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Every parameter of every node that commands a base: live ones take effect, the others are refused.

The nodes run in this process (an rclpy context of the test's own domain);
each declared parameter is set while the node is active, as ``ros2 param
set`` does. A live one, set to another valid value, must leave the node in
the state a fresh configure with that value makes: the loop (law and
gains, feed-forward, limits, timeouts, continuity, error origin rule), the
gate's timing, and path_follower's path timing. A value the node cannot take
live is refused with the reason. Nothing is accepted and ignored.
"""

import math

import pytest
import rclpy
from rclpy.parameter import Parameter

from unicycle_tracking.core.config.settings import checked_value
from unicycle_tracking.core.loop.loop_config import gate_config
from unicycle_tracking.nodes.path_follower import PathFollower
from unicycle_tracking.nodes.tracking_controller import TrackingController

pytestmark = pytest.mark.dds

NODES = {'tracking_controller': TrackingController, 'path_follower': PathFollower}
CANDIDATES = (0.3, 0.7, 1.5, 2.0, 4.0, 0.05, 0.15)  # numbers tried for a new value
POLYGON = '[[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]]'  # a string a footprint takes


@pytest.fixture
def context():
    rclpy.init()
    yield
    rclpy.shutdown()


def active(name):
    node = NODES[name]()
    node.trigger_configure()
    node.trigger_activate()
    assert node.gate is not None and node.gate.active, node.configure_error
    return node


def alternatives(item, current):
    """Yield other values ``item``'s check takes (the node's setup judges the whole set)."""
    if isinstance(current, bool):
        yield not current
    elif isinstance(current, str):
        try:
            item.check(object())
        except ValueError as error:
            choices = str(error).removeprefix('allowed: ').split(', ')
        yield from (True, False) if current == 'auto' else (
            c for c in choices if c != current)
        yield from ('another', POLYGON)
    elif isinstance(current, list) and all(isinstance(v, str) for v in current):
        yield current + ['another']
    elif isinstance(current, list):
        yield [v * 0.5 + 0.1 for v in current]
    elif isinstance(current, int):
        yield from (current + 2, max(current - 1, 0))
    else:
        yield from (v for v in CANDIDATES if not math.isclose(v, current))


def new_value(node, item):
    """Return a value of ``item`` that differs and that the node's setup takes, or None."""
    for value in alternatives(item, node.values[item.name]):
        try:
            checked = checked_value(item, value)
            node.setup({**node.values, item.name: checked})
        except ValueError:
            continue
        return checked
    return None


def state(node, made):
    """Return what a live change must reach: the loop, the gate's timing, the path timing."""
    loop = made.loop
    origin = loop.origin
    facts = (loop.controller, loop.feedforward, loop.limits, loop.reference_timeout,
             loop.references.continuity, type(origin), getattr(origin, 'radius', None),
             gate_config(made.tracking, False))
    return facts + ((made.plans,) if hasattr(made, 'plans') else ())


def node_state(node):
    gate, loop = node.gate, node.gate.loop
    facts = (loop.controller, loop.feedforward, loop.limits, loop.reference_timeout,
             loop.references.continuity, type(loop.origin), getattr(loop.origin, 'radius', None),
             gate.config)
    return facts + ((node.plans,) if hasattr(node, 'plans') else ())


@pytest.mark.parametrize('name', NODES)
def test_every_live_parameter_takes_effect_and_every_other_is_refused_with_the_reason(
        context, name):
    node = active(name)
    try:
        changed, refused = [], []
        for item in node.settings:
            value = new_value(node, item)
            if value is None:
                refused.append(item.name)
                continue
            result = node.set_parameters([Parameter(item.name, value=value)])[0]
            if not item.live:
                assert not result.successful and 'cleanup' in result.reason, item.name
                continue
            assert result.successful, (item.name, value, result.reason)
            assert node.values[item.name] == value
            assert node_state(node) == state(node, node.setup(node.values)), item.name
            assert node.health.controller == node.values['controller']
            changed.append(item.name)
        live = {item.name for item in node.settings if item.live}
        assert set(changed) == live, live - set(changed)  # each live one was changed
        assert not refused, refused  # every parameter has another value to try
    finally:
        node.on_exit()
        node.destroy_node()


def test_path_follower_refuses_a_mode_it_cannot_run(context):
    node = active('path_follower')
    try:
        result = node.set_parameters([Parameter('error_origin_mode', value='auto')])[0]
        assert not result.successful and 'reference_path' in result.reason
        assert node.values['error_origin_mode'] == 'follow'
    finally:
        node.on_exit()
        node.destroy_node()
