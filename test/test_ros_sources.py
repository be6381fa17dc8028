# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The ROS 2 Jazzy packages that have no wheel, as tools/build_ros_sources.sh builds them.

On a machine without ROS they come from ../shared/ros-jazzy-src (install-ros/),
on a Jazzy machine from rosdep; either way they have to work, not just import:

* tf2: a static transform chain sent by one node's ``StaticTransformBroadcaster``
  and looked up through another node's ``TransformListener`` and ``Buffer``, over
  DDS (the listener joins late: /tf_static is transient local);
* nav2_msgs ``FollowPath``: the fields and result codes a controller server
  answers with, and a round trip through the C type support;
* bond's messages and ``bondpy.Bond``;
* the ``ros2`` command with the verbs a ROS user reaches for.
"""

import math
import shutil
import subprocess

from bond.msg import Constants, Status
import bondpy.bondpy
from geometry_msgs.msg import PoseStamped, TransformStamped
import launch_ros.actions
from nav2_msgs.action import FollowPath
from nav_msgs.msg import Path
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.time import Time
from ros_harness import Probe
import tf2_ros

YAW = math.pi / 2


def transform(parent, child, x, y, yaw):
    msg = TransformStamped()
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x = x
    msg.transform.translation.y = y
    msg.transform.rotation.z = math.sin(yaw / 2)
    msg.transform.rotation.w = math.cos(yaw / 2)
    return msg


@pytest.mark.dds
def test_static_transforms_reach_a_listener_over_dds():
    with Probe('tf_broadcaster') as sender, Probe('tf_listener') as receiver:
        broadcaster = tf2_ros.StaticTransformBroadcaster(sender.node)
        broadcaster.sendTransform([transform('odom', 'base_link', 1.0, 2.0, YAW),
                                   transform('base_link', 'laser', 0.5, 0.0, 0.0)])
        buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(buffer, receiver.node)
        receiver.wait_for(lambda: buffer.can_transform('odom', 'laser', Time()), 20.0,
                          'odom -> laser in the buffer of the listener')

        # composed by tf2's C++ core: the laser is 0.5 ahead of a robot facing +y
        found = buffer.lookup_transform('odom', 'laser', Time()).transform
        assert (found.translation.x, found.translation.y, found.translation.z) == \
            pytest.approx((1.0, 2.5, 0.0))
        assert (found.rotation.x, found.rotation.y, found.rotation.z, found.rotation.w) == \
            pytest.approx((0.0, 0.0, math.sin(YAW / 2), math.cos(YAW / 2)))
        inverse = buffer.lookup_transform('laser', 'odom', Time()).transform
        assert (inverse.translation.x, inverse.translation.y) == pytest.approx((-2.5, 1.0))
        with pytest.raises(tf2_ros.LookupException):
            buffer.lookup_transform('odom', 'nowhere', Time())


def test_follow_path_goal_feedback_and_result():
    assert FollowPath.Goal.get_fields_and_field_types() == {
        'path': 'nav_msgs/Path', 'controller_id': 'string', 'goal_checker_id': 'string',
        'progress_checker_id': 'string'}
    assert FollowPath.Feedback.get_fields_and_field_types() == {
        'distance_to_goal': 'float', 'speed': 'float'}
    fields = FollowPath.Result.get_fields_and_field_types()
    assert fields['error_code'] == 'uint16' and fields['error_msg'] == 'string'
    codes = {name: getattr(FollowPath.Result, name) for name in (
        'NONE', 'UNKNOWN', 'INVALID_CONTROLLER', 'TF_ERROR', 'INVALID_PATH',
        'PATIENCE_EXCEEDED', 'FAILED_TO_MAKE_PROGRESS', 'NO_VALID_CONTROL',
        'CONTROLLER_TIMED_OUT')}
    assert codes == {
        'NONE': 0, 'UNKNOWN': 100, 'INVALID_CONTROLLER': 101, 'TF_ERROR': 102,
        'INVALID_PATH': 103, 'PATIENCE_EXCEEDED': 104, 'FAILED_TO_MAKE_PROGRESS': 105,
        'NO_VALID_CONTROL': 106, 'CONTROLLER_TIMED_OUT': 107}


def pose(x):
    msg = PoseStamped()
    msg.header.frame_id = 'map'
    msg.pose.position.x = x
    msg.pose.orientation.w = 1.0
    return msg


def test_follow_path_messages_survive_serialisation():
    path = Path(poses=[pose(x) for x in (0.0, 0.5, 1.0)])
    path.header.frame_id = 'map'
    goal = FollowPath.Goal(path=path, controller_id='FollowPath', goal_checker_id='goal_checker',
                           progress_checker_id='progress_checker')
    result = FollowPath.Result(error_code=FollowPath.Result.INVALID_PATH, error_msg='too short')
    feedback = FollowPath.Feedback(distance_to_goal=1.5, speed=0.25)
    for msg in (goal, result, feedback):
        assert deserialize_message(serialize_message(msg), type(msg)) == msg


def test_bond_messages_and_bondpy():
    assert callable(bondpy.bondpy.Bond)
    for method in ('start', 'shutdown', 'wait_until_formed', 'wait_until_broken', 'break_bond'):
        assert callable(getattr(bondpy.bondpy.Bond, method)), method
    assert Constants.DEFAULT_HEARTBEAT_PERIOD > 0.0
    status = Status(id='controller_server', instance_id='x', active=True,
                    heartbeat_timeout=Constants.DEFAULT_HEARTBEAT_TIMEOUT,
                    heartbeat_period=Constants.DEFAULT_HEARTBEAT_PERIOD)
    assert deserialize_message(serialize_message(status), Status) == status


def test_launch_ros_node_action():
    node = launch_ros.actions.Node(package='unicycle_tracking', executable='stack', name='stack')
    assert node.node_package == 'unicycle_tracking' and node.node_executable == 'stack'


def ros2(*args):
    executable = shutil.which('ros2')
    assert executable, 'no ros2 on PATH (source tools/bootstrap.sh first)'
    return subprocess.run([executable, *args], capture_output=True, text=True, timeout=60,
                          stdin=subprocess.DEVNULL)


def test_ros2_lists_the_verbs():
    done = ros2('--help')
    assert done.returncode == 0, done.stderr
    commands = done.stdout.split('Commands:\n', 1)[1].split('\n\n', 1)[0]
    listed = {line.split()[0] for line in commands.splitlines() if line.strip()}
    assert {'launch', 'lifecycle', 'node', 'param', 'pkg', 'run', 'service', 'topic'} <= listed


@pytest.mark.parametrize('verb', ['lifecycle', 'launch', 'param'])
def test_ros2_verb_help(verb):
    done = ros2(verb, '--help')
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f'usage: ros2 {verb}')
