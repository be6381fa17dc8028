# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Hostile requests to the running nodes, over DDS: each leaves a safe robot and a live node.

* a lifecycle request the current state has no transition for (activate an
  active node, configure while active, activate before configure) fails the
  request; the node keeps its state and keeps commanding;
* a parameter of a lifecycle node that is read at configure can be set
  while the node is unconfigured (a bad file fixed without a restart), and
  is refused with the reason while it is configured.
"""

from lifecycle_msgs.msg import State, Transition
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_harness import NodeProcess, Probe
from test_lifecycle_dds import call, Driver, SECOND, state, transition

pytestmark = pytest.mark.dds


@pytest.mark.parametrize('node_name', ['tracking_controller', 'reference_publisher'])
def test_an_invalid_lifecycle_request_is_refused_and_the_node_goes_on(node_name):
    with Probe() as probe, NodeProcess(node_name, '-p', 'autostart:=false',
                                       '-p', 'odom_timeout:=5.0') as node:
        assert not transition(probe, node_name, Transition.TRANSITION_ACTIVATE)  # unconfigured
        assert state(probe, node_name) == State.PRIMARY_STATE_UNCONFIGURED
        assert transition(probe, node_name, Transition.TRANSITION_CONFIGURE)
        assert transition(probe, node_name, Transition.TRANSITION_ACTIVATE)
        assert not transition(probe, node_name, Transition.TRANSITION_ACTIVATE)
        assert not transition(probe, node_name, Transition.TRANSITION_CONFIGURE)
        assert state(probe, node_name) == State.PRIMARY_STATE_ACTIVE
        assert node.running()
        if node_name == 'tracking_controller':
            driver = Driver(probe)
            probe.wait_for(lambda: driver.odom_pub.get_subscription_count() > 0, 10, 'odom')
            driver.answer(20 * SECOND)  # still commanding
        assert "no such transition from state 'active'" in node.log()
        assert node.stop() == 0


def set_parameter(probe, node_name, name, value):
    request = SetParameters.Request(parameters=[ParameterMsg(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_STRING, string_value=value))])
    return call(probe, SetParameters, f'/{node_name}/set_parameters', request).results[0]


def test_a_bad_file_is_fixed_without_a_restart(tmp_path):
    good = tmp_path / 'poses.csv'
    good.write_text('t,x,y,theta\n0,0,0,0\n1,0.5,0,0\n2,1.0,0,0\n')
    with Probe() as probe, NodeProcess('reference_publisher', '-p', 'autostart:=false',
                                       '-p', 'trajectory:=file',
                                       '-p', f'trajectory_file:={tmp_path / "missing.csv"}'):
        assert not transition(probe, 'reference_publisher', Transition.TRANSITION_CONFIGURE)
        result = set_parameter(probe, 'reference_publisher', 'trajectory_file', str(good))
        assert result.successful, result.reason
        assert transition(probe, 'reference_publisher', Transition.TRANSITION_CONFIGURE)
        result = set_parameter(probe, 'reference_publisher', 'trajectory_file', 'other.csv')
        assert not result.successful and 'cleanup' in result.reason


def lap_msg(poses, radius=1.0, centre=(0.0, 0.0)):
    import math
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    msg = Path()
    msg.header.frame_id = 'odom'
    for k in range(poses + 1):
        angle = 2 * math.pi * k / poses
        pose = PoseStamped()
        pose.header.frame_id = 'odom'
        stamp = k * 10_000_000
        pose.header.stamp.sec, pose.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        pose.pose.position.x = centre[0] + radius * math.cos(angle)
        pose.pose.position.y = centre[1] + radius * math.sin(angle)
        pose.pose.orientation.z = math.sin((angle + math.pi / 2) / 2)
        pose.pose.orientation.w = math.cos((angle + math.pi / 2) / 2)
        msg.poses.append(pose)
    return msg


def test_auto_origin_refuses_a_huge_lap_and_a_lap_repeated_every_second_does_not_hold_the_exit():
    import time
    from nav_msgs.msg import Path
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from unicycle_tracking.ros.runner import EXIT_DEADLINE
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         reliability=ReliabilityPolicy.RELIABLE)
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'error_origin_mode:=auto',
                                       '-p', 'odom_timeout:=5.0') as node:
        driver = Driver(probe)
        laps = probe.publisher(Path, 'reference_path', latched)
        probe.wait_for(lambda: laps.get_subscription_count() > 0, 10, 'reference_path')
        laps.publish(lap_msg(100_000))
        probe.wait_for(lambda: 'the search takes at most' in node.log(), 30, 'the refusal')
        driver.answer(20 * SECOND)  # still commanding
        small = lap_msg(400, radius=30.0)  # 60 m across: refused by the search, after decoding
        for k in range(20):
            laps.publish(small)
            driver.send(21 * SECOND + k * 10**8)
            time.sleep(0.1)  # the pace of a publisher re-sending its lap, not a wait
        sent = time.monotonic()
        assert node.stop() == 0
        assert time.monotonic() - sent < EXIT_DEADLINE
        assert 'm across' in node.log()
