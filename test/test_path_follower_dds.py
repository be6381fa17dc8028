# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
path_follower as Nav2's bt_navigator meets it, over DDS with the real nav2_msgs and tf2.

The probe plays bt_navigator: it publishes a moving ``map -> odom`` on /tf
(as AMCL does, post-dated), sends a map-frame plan through ``follow_path``, replans half
way from where the robot is, reads the feedback and the result; the
``unicycle_simulator`` in real time is the base. One test per error code,
and a cancel. Waits are on conditions (a result, odometry seen), never on
a fixed sleep.
"""

import math

from bond.msg import Status
from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
from nav2_msgs.action import FollowPath
from nav_msgs.msg import Odometry, Path
from plan_shapes import curve
import pytest
from rclpy.action import ActionClient
from ros_harness import NodeProcess, Probe
import tf2_ros

pytestmark = pytest.mark.dds

SIMULATOR = ('-p', 'rate_hz:=50.0', '-p', 'initial_pose:=[-0.5, 0.0, 0.0]')  # map (0, 0)
FOLLOWER = ('-p', 'xy_goal_tolerance:=0.05', '-p', 'yaw_goal_tolerance:=0.1')
AMCL_POST_DATE_NS = 1_000_000_000


def path_msg(points, frame='map'):
    msg = Path()
    msg.header.frame_id = frame
    for k, (x, y) in enumerate(points):
        pose = PoseStamped()
        pose.header.frame_id = frame
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        a, b = points[max(k - 1, 0)], points[min(k + 1, len(points) - 1)]
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        pose.pose.orientation.z, pose.pose.orientation.w = (math.sin(heading / 2),
                                                            math.cos(heading / 2))
        msg.poses.append(pose)
    return msg


class Navigator:
    """The probe as bt_navigator: TF map -> odom, the follow_path client, what comes back."""

    def __init__(self, probe, offset=(-0.5, 0.0), drift_step=0.0005):
        self.probe = probe
        self.offset = offset  # map -> odom: map's origin in odom, drifting slowly (AMCL)
        self.drift_step = drift_step  # m per transform (20 Hz): 1 cm/s of AMCL correction
        self.client = ActionClient(probe.node, FollowPath, 'follow_path')
        self.broadcaster = tf2_ros.TransformBroadcaster(probe.node)
        self.commands = probe.record(Twist, 'cmd_vel')
        self.odometry = probe.record(Odometry, 'odom')
        self.heartbeats = probe.record(Status, 'bond')  # the follower's start when active
        self.feedback = []
        self.drift = 0.0
        probe.node.create_timer(0.05, self.publish_tf)

    def publish_tf(self):
        self.drift += self.drift_step
        msg = TransformStamped()
        # post-dated by AMCL's default transform_tolerance (1 s), as AMCL stamps it: a
        # loaded machine has delivered this probe's transform 0.35 s late
        stamp = self.probe.node.get_clock().now().nanoseconds + AMCL_POST_DATE_NS
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        msg.header.frame_id, msg.child_frame_id = 'odom', 'map'
        msg.transform.translation.x = self.offset[0] + self.drift
        msg.transform.translation.y = self.offset[1]
        msg.transform.rotation.w = 1.0
        self.broadcaster.sendTransform(msg)

    def active(self):
        """Return True once the follower's bond heartbeats have been seen (it is active)."""
        return any(h.id == 'path_follower' for h in list(self.heartbeats))

    def send_goal(self, goal):
        """Send ``goal`` once the follower is active; return its handle, accepted or not."""
        assert self.client.wait_for_server(timeout_sec=30.0), 'follow_path'
        self.probe.wait_for(self.active, 30, 'an active follower')
        sent = self.probe.call(lambda: self.client.send_goal_async(
            goal, feedback_callback=self.feedback.append))
        self.probe.wait_for(sent.done, 30, 'the goal response')
        return sent.result()

    def send(self, path):
        """Send a path as a goal (an inactive follower rejects goals, as Nav2's); its handle."""
        handle = self.send_goal(FollowPath.Goal(path=path, controller_id='FollowPath'))
        assert handle.accepted
        return handle

    def ending(self, handle):
        """Return the future of ``handle``'s result (requested from the probe's spin)."""
        return self.probe.call(handle.get_result_async)

    def cancel(self, handle):
        """Return the future of the cancel of ``handle`` (requested from the probe's spin)."""
        return self.probe.call(handle.cancel_goal_async)

    def result(self, handle, timeout=120.0):
        future = self.ending(handle)
        self.probe.wait_for(future.done, timeout, 'the result')
        return future.result().result

    def robot(self):
        """Return the robot's latest position in map."""
        p = self.odometry[-1].pose.pose.position
        return p.x - (self.offset[0] + self.drift), p.y - self.offset[1]


def test_a_plan_through_follow_path_is_driven_and_replanned_then_cmd_vel_is_released():
    points = curve()
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER) as follower:
        navigator = Navigator(probe)
        probe.wait_for(lambda: navigator.odometry, 30, 'odometry')
        first = navigator.send(path_msg(points))
        probe.wait_for(lambda: len(navigator.feedback) > 20 and navigator.robot()[0] > 1.0, 60,
                       'the robot under way')
        x, y = navigator.robot()
        rest = [p for p in points if math.hypot(p[0] - x, p[1] - y) > 0.1
                and points.index(p) > min(range(len(points)), key=lambda k: math.hypot(
                    points[k][0] - x, points[k][1] - y))]
        second = navigator.send(path_msg([(x, y), *rest]))  # the replan, from the robot
        assert navigator.result(first).error_code == FollowPath.Result.NONE  # replaced
        result = navigator.result(second)
        assert result.error_code == FollowPath.Result.NONE, result.error_msg
        end = points[-1]
        assert math.dist(navigator.robot(), end) < 0.05 + 0.02
        speeds = [f.feedback.speed for f in navigator.feedback]
        assert max(speeds) > 0.3
        # silence: after the result at most idle_zeros (3) zeros, for a second of odometry
        with probe.lock:
            count, seen = len(navigator.commands), len(navigator.odometry)
        probe.wait_for(lambda: len(navigator.odometry) > seen + 50, 30, 'a second of odometry')
        later = [(c.linear.x, c.angular.z) for c in navigator.commands[count:]]
        assert len(later) <= 3 and all(c == (0.0, 0.0) for c in later), later
        assert follower.stop() == 0


def test_with_rate_hz_the_follower_commands_at_that_rate_and_reaches_the_goal():
    """``rate_hz`` 30 on 50 Hz odometry: commands from the rate timer, the plan driven."""
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER, '-p', 'rate_hz:=30.0') as follower:
        navigator = Navigator(probe)
        probe.wait_for(lambda: navigator.odometry, 30, 'odometry')
        result = navigator.result(navigator.send(path_msg(curve())))
        assert result.error_code == FollowPath.Result.NONE, result.error_msg
        assert math.dist(navigator.robot(), curve()[-1]) < 0.05 + 0.02
        assert follower.stop() == 0


@pytest.mark.parametrize('case', ['empty', 'nan', 'no_tf', 'stale_tf'])
def test_bad_paths_and_bad_tf_end_with_nav2_error_codes(case):
    expected = {'empty': FollowPath.Result.INVALID_PATH, 'nan': FollowPath.Result.INVALID_PATH,
                'no_tf': FollowPath.Result.TF_ERROR, 'stale_tf': FollowPath.Result.TF_ERROR}
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER):
        navigator = Navigator(probe)
        probe.wait_for(lambda: navigator.odometry, 30, 'odometry')
        path = {'empty': Path(), 'nan': path_msg([(0.0, 0.0), (math.nan, 1.0)]),
                'no_tf': path_msg(curve(), frame='elsewhere'),
                'stale_tf': path_msg(curve(), frame='stale')}[case]
        if case == 'stale_tf':  # a transform last heard 5 s ago
            msg = TransformStamped()
            stamp = probe.node.get_clock().now().nanoseconds - 5_000_000_000
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
            msg.header.frame_id, msg.child_frame_id = 'odom', 'stale'
            msg.transform.rotation.w = 1.0
            navigator.broadcaster.sendTransform(msg)
        if case == 'empty':
            path.header.frame_id = 'map'
        result = navigator.result(navigator.send(path))
        assert result.error_code == expected[case], result.error_msg


def test_a_robot_that_does_not_move_fails_to_make_progress_and_a_cancel_stops_it():
    with Probe() as probe, NodeProcess('path_follower', *FOLLOWER, '-p',
                                       'movement_time_allowance:=2.0'):
        navigator = Navigator(probe)
        odom = probe.publisher(Odometry, 'odom')

        def stand():  # a base that reports the same pose whatever it is told
            msg = Odometry()
            msg.header.stamp = probe.node.get_clock().now().to_msg()
            msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
            msg.pose.pose.position.x = -0.5
            msg.pose.pose.orientation.w = 1.0
            odom.publish(msg)
        probe.node.create_timer(0.02, stand)
        result = navigator.result(navigator.send(path_msg(curve())), timeout=60)
        assert result.error_code == FollowPath.Result.FAILED_TO_MAKE_PROGRESS, result.error_msg
        handle = navigator.send(path_msg(curve()))
        probe.wait_for(lambda: any(c.linear.x > 0.0 for c in navigator.commands[-5:]), 30,
                       'commands')
        cancel = navigator.cancel(handle)
        probe.wait_for(cancel.done, 30, 'the cancel')
        navigator.result(handle)
        probe.wait_for(lambda: navigator.commands[-1].linear.x == 0.0, 10, 'a zero')
