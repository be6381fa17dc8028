# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""A parameter that no node declares is named, with the declared name it most likely misspells."""

import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.parameters import closest_name, unknown_parameters


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()


def node_given(context, name, declared, **given):
    node = Node(name, context=context, parameter_overrides=[
        Parameter(key, value=value) for key, value in given.items()])
    for key in declared:
        node.declare_parameter(key, 1.0)
    return node


def test_only_a_name_declared_nowhere_is_reported(context):
    # One -p reaches every node of a process: a name one of them declares, or
    # another executable of the package (a shared file's /** section), is no
    # mistake.
    controller = node_given(context, 'controller', ['spatial.k_omega'],
                            **{'spatial.k_omega': 2.0, 'lookahead': 0.2, 'k_omga': 2.0})
    publisher = node_given(context, 'publisher', ['lookahead'],
                           **{'spatial.k_omega': 2.0, 'lookahead': 0.2, 'k_omga': 2.0,
                              'qos_overrides./odom.subscription.depth': 3})
    lines = unknown_parameters([controller, publisher], lambda: {'duration'})
    assert lines == ["parameter 'k_omga' is not a parameter of any node here: ignored "
                     "(did you mean 'spatial.k_omega'?)"]
    for node in (controller, publisher):
        node.destroy_node()


def test_rclpy_s_own_parameters_are_declared(context):
    node = node_given(context, 'node', [], use_sim_time=True)
    assert unknown_parameters([node], frozenset) == []
    node.destroy_node()


@pytest.mark.parametrize('given, meant', [
    ('k_omega', 'spatial.k_omega'),  # a gain without its law's prefix
    ('k_omga', 'spatial.k_omega'),
    ('kx', 'kanayama.k_x'),
    ('rate', 'rate_hz'),
    ('lookahed', 'lookahead'),
    ('volume', None),
])
def test_the_hint_is_the_package_parameter_meant(given, meant):
    assert closest_name(given, package_parameter_names()) == meant


def test_the_package_names_cover_every_executable():
    names = package_parameter_names()
    # one of each executable's own: controller, publisher, simulators, recorder, fleet, stack
    for name in ('spatial.k_omega', 'lookahead', 'lockstep', 'odometry_phases', 'chunk_size',
                 'robots', 'record'):
        assert name in names


def test_a_p_value_that_a_file_entry_overrides_is_named(tmp_path):
    from unicycle_tracking.ros.parameters import shadowed_overrides
    path = tmp_path / 'robot.yaml'
    path.write_text('/**:\n  ros__parameters:\n    controller: spatial\n'
                    'tracking_controller:\n  ros__parameters:\n    compensate_mismatch: false\n')
    argv = ['tracking_controller', '--ros-args', '--params-file', str(path),
            '-p', 'compensate_mismatch:=true', '-p', 'controller:=kanayama']
    lines = shadowed_overrides(argv, ['tracking_controller', '/tracking_controller'])
    # the /** entry does not win over -p (same level: the later one); the node's own does
    assert len(lines) == 1 and lines[0].startswith('-p compensate_mismatch is overridden by ')
    assert shadowed_overrides(argv, ['reference_publisher', '/reference_publisher']) == []
    assert shadowed_overrides(['x'], ['tracking_controller']) == []
