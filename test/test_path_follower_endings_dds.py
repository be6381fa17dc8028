# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
path_follower in a lifecycle manager's and a navigator's hands: how its goals end, over DDS.

Each way a goal ends -- reached, TF_ERROR, FAILED_TO_MAKE_PROGRESS, a
cancel, an invalid or oversized replacement, a deactivation, a stop
signal -- leaves a zero as the last word on cmd_vel and the follower alive
(or, for the signal, exited 0 with the goal answered). A robot held back
downstream (a relay that scales the follower's commands, as a collision
monitor's slowdown zone does) is waited for and driven to the end. The
lifecycle is driven with the real ``ros2 lifecycle`` and a manager-side
bond; live parameters with ``ros2 param set``. Waits are on conditions.
"""

import bisect
import math
import subprocess
import sys
import time

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Twist
from nav2_msgs.action import FollowPath
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from ros_harness import NodeProcess, Probe
from test_path_follower_dds import curve, FOLLOWER, Navigator, path_msg, SIMULATOR
from test_ros_tools_dds import ros2
from tf2_msgs.msg import TFMessage

from unicycle_tracking.ros.conversions import to_seconds

pytestmark = pytest.mark.dds

IDLE_ZEROS = 3  # path_follower's default


def straight(length, step=0.05):
    return [(k * step, 0.0) for k in range(round(length / step) + 1)]


def tail_after_motion(commands):
    """Return the commands after the last non-zero one."""
    values = [(c.linear.x, c.angular.z) for c in commands]
    moving = [k for k, c in enumerate(values) if c != (0.0, 0.0)]
    return values[moving[-1] + 1:] if moving else values


class Relay:
    """The probe between follower and base: cmd_vel_nav scaled by ``scale`` onto cmd_vel."""

    def __init__(self, probe):
        self.scale = 1.0
        self.out = probe.publisher(Twist, 'cmd_vel')
        self.received = probe.record(Twist, 'cmd_vel_nav')
        probe.node.create_subscription(Twist, 'cmd_vel_nav', self.forward, 10)

    def forward(self, msg):
        scaled = Twist()
        scaled.linear.x, scaled.angular.z = self.scale * msg.linear.x, self.scale * msg.angular.z
        self.out.publish(scaled)


def started(probe, navigator):
    """Wait for odometry and for the follower to be active (its bond heartbeats start then)."""
    probe.wait_for(lambda: navigator.odometry and navigator.active(), 30,
                   'odometry, an active follower')
    return navigator


def under_way(probe, navigator, commands, x=0.3):
    probe.wait_for(lambda: navigator.robot()[0] > x and commands and commands[-1].linear.x > 0.1,
                   60, 'the robot under way')


def test_deactivate_aborts_the_goal_with_a_zero_and_the_follower_configures_again():
    """ros2 lifecycle deactivate / cleanup / configure / activate under a manager's bond."""
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER) as follower:
        navigator = started(probe, Navigator(probe))
        heartbeats = probe.received['bond']
        from bondpy.bondpy import Bond
        bond = Bond(probe.node, 'bond', 'path_follower')  # the lifecycle manager's side
        bond.start()
        handle = navigator.send(path_msg(curve()))
        under_way(probe, navigator, navigator.commands)
        assert ros2('lifecycle', 'set', '/path_follower', 'deactivate')[0] == 0
        future = navigator.ending(handle)
        probe.wait_for(future.done, 30, 'the result')
        assert future.result().status == GoalStatus.STATUS_ABORTED
        probe.wait_for(lambda: navigator.commands[-1].linear.x == 0.0, 10, 'a zero')
        count = len(navigator.commands)
        for transition in ('cleanup', 'configure', 'activate'):
            code, out = ros2('lifecycle', 'set', '/path_follower', transition)
            assert code == 0, out
        assert follower.process.poll() is None, 'the follower is alive'
        assert len(navigator.commands) == count  # inactive: silence
        rest = navigator.robot()
        result = navigator.result(navigator.send(path_msg([rest, (rest[0] + 1.0, rest[1])])))
        assert result.error_code == FollowPath.Result.NONE, result.error_msg
        assert any(h.id == 'path_follower' and h.active for h in heartbeats)
        bond.shutdown()
        assert follower.stop() == 0


@pytest.mark.parametrize('node', ['tracking_controller', 'reference_publisher'])
def test_the_other_lifecycle_nodes_go_round_the_lifecycle_and_stay_alive(node):
    with Probe() as probe, NodeProcess(node) as process:
        probe.wait_for(lambda: node in probe.node.get_node_names(), 30, f'{node} discovered')
        for transition in ('deactivate', 'cleanup', 'configure', 'activate', 'deactivate',
                           'activate'):
            code, out = ros2('lifecycle', 'set', f'/{node}', transition)
            assert code == 0, out
        assert 'active' in ros2('lifecycle', 'get', f'/{node}')[1]
        assert process.process.poll() is None
        assert process.stop() == 0


BIG_GOAL = """
import sys, rclpy
from rclpy.action import ActionClient
from geometry_msgs.msg import PoseStamped
from nav2_msgs.action import FollowPath
rclpy.init()
node = rclpy.create_node('big_goal')
client = ActionClient(node, FollowPath, 'follow_path')
goal = FollowPath.Goal()
goal.path.header.frame_id = 'map'
for k in range(int(sys.argv[1])):
    pose = PoseStamped()
    pose.pose.position.x, pose.pose.orientation.w = 0.0001 * k, 1.0
    goal.path.poses.append(pose)
assert client.wait_for_server(timeout_sec=30.0)
sent = client.send_goal_async(goal)
rclpy.spin_until_future_complete(node, sent, timeout_sec=60.0)
result = sent.result().get_result_async()
rclpy.spin_until_future_complete(node, result, timeout_sec=60.0)
print(result.result().result.error_code, result.result().result.error_msg)
"""


def test_an_oversized_replan_never_blinds_the_command_path():
    """
    200,000 poses (14 MB) while a goal runs: refused INVALID_PATH; odometry answered meanwhile.

    The big goal comes from a process of its own, so that building and
    sending it does not hold up the probe that times the commands.
    """
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER) as follower:
        navigator = started(probe, Navigator(probe))
        commands, odometry = [], []  # when each was heard; a command: if it moves
        probe.node.create_subscription(Twist, 'cmd_vel', lambda msg: commands.append(
            (time.monotonic(), msg.linear.x != 0.0 or msg.angular.z != 0.0)), 100)
        probe.node.create_subscription(Odometry, 'odom', lambda _: odometry.append(
            time.monotonic()), 100)
        running = navigator.send(path_msg(straight(20.0)))
        under_way(probe, navigator, navigator.commands)
        sent = time.monotonic()
        done = subprocess.run([sys.executable, '-c', BIG_GOAL, '200000'], capture_output=True,
                              text=True, timeout=120)
        assert done.stdout.startswith(f'{FollowPath.Result.INVALID_PATH} '), done.stderr
        assert '200000 poses' in done.stdout
        # as Nav2: the goal it was to replace ends too, with a zero
        assert navigator.result(running).error_code == FollowPath.Result.INVALID_PATH
        with probe.lock:
            heard = [t for t, _ in commands]
            last = max(t for t, moving in commands if moving)  # the running goal's last
            asked = [t for t in odometry if sent <= t <= last]
        # each odometry heard while the goal ran is answered within odom_timeout (0.5 s);
        # a pause of the simulator, or of this probe, is no wait of the follower's
        waits = [heard[bisect.bisect_left(heard, t)] - t for t in asked]
        assert len(asked) > 50 and max(waits) < 0.5, max(waits)
        probe.wait_for(lambda: navigator.commands[-1].linear.x == 0.0, 10, 'a zero')
        assert follower.stop() == 0


class StoppableNavigator(Navigator):
    """A navigator whose map -> odom can stop (the localiser dies) or come on time at a rate."""

    tf_stopped = False

    def publish_tf(self):
        if not self.tf_stopped:
            super().publish_tf()


@pytest.mark.parametrize('ending', ['tf_error', 'no_progress', 'cancel', 'invalid_replan',
                                    'reached'])
def test_every_goal_ending_leaves_zeros_then_silence(ending):
    expected = {'tf_error': FollowPath.Result.TF_ERROR,
                'no_progress': FollowPath.Result.FAILED_TO_MAKE_PROGRESS,
                'cancel': FollowPath.Result.NONE, 'invalid_replan': FollowPath.Result.INVALID_PATH,
                'reached': FollowPath.Result.NONE}[ending]
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR, '-r',
                                       'cmd_vel:=cmd_vel'), \
            NodeProcess('path_follower', *FOLLOWER, '-p', 'movement_time_allowance:=2.0',
                        '-r', 'cmd_vel:=cmd_vel_nav'):
        relay = Relay(probe)
        navigator = started(probe, StoppableNavigator(probe))
        handle = navigator.send(path_msg(straight(1.5 if ending == 'reached' else 4.0)))
        under_way(probe, navigator, relay.received)
        if ending == 'tf_error':
            navigator.tf_stopped = True
        elif ending == 'no_progress':
            relay.scale = 0.0  # held: a person in the way
        elif ending == 'cancel':
            cancel = navigator.cancel(handle)
            probe.wait_for(cancel.done, 30, 'the cancel')
        elif ending == 'invalid_replan':
            navigator.result(navigator.send(path_msg([(0.0, 0.0), (math.nan, 1.0)])))
        result = navigator.result(handle)
        assert result.error_code == expected, result.error_msg
        with probe.lock:
            seen, answered = len(navigator.odometry), len(relay.received)
        probe.wait_for(lambda: len(navigator.odometry) > seen + 50, 30, 'a second of odometry')
        # the last word is a zero; after the result, zeros only and at most idle_zeros of
        # them, then silence (the law's own exact zeros at the end of a path come before)
        assert tail_after_motion(relay.received), 'no zero after the last motion'
        later = [(c.linear.x, c.angular.z) for c in relay.received[answered:]]
        assert len(later) <= IDLE_ZEROS and set(later) <= {(0.0, 0.0)}, later


def test_a_goal_running_at_a_stop_signal_is_answered_and_the_last_word_is_a_zero():
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER) as follower:
        navigator = started(probe, Navigator(probe))
        handle = navigator.send(path_msg(straight(4.0)))
        under_way(probe, navigator, navigator.commands)
        future = navigator.ending(handle)
        assert follower.stop() == 0  # SIGINT
        probe.wait_for(future.done, 10, 'the result')
        assert future.result().status == GoalStatus.STATUS_ABORTED
        probe.wait_for(lambda: navigator.commands[-1].linear.x == 0.0, 10, 'a zero')


@pytest.mark.parametrize('held, replanned', [(6.0, False), (None, False), (None, True)])
def test_a_robot_held_back_is_driven_to_the_end_once_freed_or_its_goal_fails(held, replanned):
    """
    A person in the way for 6 s on a 2 m line: the goal ends at its end (NONE); for good: it fails.

    The reference waits (it creeps on at a twentieth of its rate), arrives
    before the freed robot, and starts again from it; held for good, the
    goal ends FAILED_TO_MAKE_PROGRESS within ``movement_time_allowance``,
    also while bt_navigator sends the path again once a second (a
    replacement keeps the progress counted, as Nav2's controller server).
    """
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER, '-r', 'cmd_vel:=cmd_vel_nav'):
        relay = Relay(probe)
        navigator = started(probe, Navigator(probe))
        handle = navigator.send(path_msg(straight(2.0)))
        under_way(probe, navigator, relay.received)
        relay.scale = 0.0
        since = time.monotonic()
        if held is not None:
            probe.wait_for(lambda: time.monotonic() > since + held, held + 1.0, 'the hold')
            relay.scale = 1.0
        endings = [navigator.ending(handle)]

        def ended():
            """Return the result of the goal that ended: a replaced one ends aborted, NONE."""
            return next((f.result().result for f in endings if f.done() and (
                f.result().status == GoalStatus.STATUS_SUCCEEDED
                or f.result().result.error_code != FollowPath.Result.NONE)), None)
        replans = 0
        while replanned and time.monotonic() < since + 20.0:  # the path once a second
            probe.wait_for(lambda: ended() or time.monotonic() > since + replans + 1, 30,
                           'the next second or the end')
            if ended():  # a goal that ends as its replacement goes out is the one judged
                break
            handle, replans = navigator.send(path_msg(straight(2.0))), replans + 1
            endings.append(navigator.ending(handle))
        probe.wait_for(ended, 60, 'the end of the goal')
        result = ended()
        if held is None:
            assert result.error_code == FollowPath.Result.FAILED_TO_MAKE_PROGRESS
            assert time.monotonic() - since < 10.0 + 2.0  # the allowance, a tick, delivery
            assert replans >= 8 or not replanned
        else:
            assert result.error_code == FollowPath.Result.NONE, result.error_msg
            assert math.dist(navigator.robot(), (2.0, 0.0)) < 0.05 + 0.02
        probe.wait_for(lambda: relay.received[-1].linear.x == 0.0, 10, 'a zero')


def set_parameter(name, value):
    return ros2('param', 'set', '/path_follower', name, value)


def test_live_parameters_are_checked_as_at_start_up_and_take_effect_at_once():
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER) as follower:
        navigator = started(probe, Navigator(probe))
        for name, value, reason in (('max_linear_speed', '-5', 'allowed'),
                                    ('controller', 'bogus', 'allowed'),
                                    ('max_angular_speed', '1e6', 'allowed'),
                                    ('max_linear_speed', '0.0', 'must all be set')):
            out = set_parameter(name, value)[1]
            assert 'Setting parameter failed' in out and reason in out, out
        assert 'successful' in set_parameter('max_linear_speed', '0.2')[1]
        handle = navigator.send(path_msg(straight(4.0)))
        under_way(probe, navigator, navigator.commands, x=0.0)
        count = len(navigator.commands)
        probe.wait_for(lambda: len(navigator.commands) > count + 50, 30, 'commands')
        assert max(c.linear.x for c in navigator.commands[count:]) <= 0.2
        assert 'successful' in set_parameter('controller', 'kanayama')[1]
        navigator.cancel(handle)
        navigator.result(handle)
        for transition in ('deactivate', 'cleanup', 'configure', 'activate'):
            assert ros2('lifecycle', 'set', '/path_follower', transition)[0] == 0
        assert follower.stop() == 0


LOCALISER = """
import sys, threading, rclpy
from geometry_msgs.msg import TransformStamped
import tf2_ros
rclpy.init()
node = rclpy.create_node('localiser')
broadcaster = tf2_ros.TransformBroadcaster(node)
period = 1.0 / float(sys.argv[1])
stop = threading.Event()
while not stop.wait(period):
    msg = TransformStamped()
    msg.header.stamp = node.get_clock().now().to_msg()
    msg.header.frame_id, msg.child_frame_id = 'odom', 'map'
    msg.transform.translation.x, msg.transform.rotation.w = -0.5, 1.0
    broadcaster.sendTransform(msg)
"""


class OnTimeNavigator(Navigator):
    """A navigator that leaves map -> odom to a localiser process (stamped on time)."""

    def publish_tf(self):
        pass


def test_an_on_time_map_to_odom_at_5_hz_is_followed_without_tf_errors():
    """
    A localiser stamping map -> odom on time at 5 Hz, as robot_localization does.

    It runs in a process of its own, as a localiser does: a timer in the
    test's busy process slips by more than ``transform_tolerance``. On a
    loaded machine the localiser's own process can be late too (a fresh-clone
    run once stamped two transforms 0.43 s apart): then the goal ends
    TF_ERROR, as it must, and its stamps show the gap.
    """
    localiser = subprocess.Popen([sys.executable, '-c', LOCALISER, '5.0'])
    try:
        with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
                NodeProcess('path_follower', *FOLLOWER):
            transforms = probe.record(TFMessage, 'tf')
            navigator = started(probe, OnTimeNavigator(probe))
            # the localiser's process may start last on a loaded machine: a goal before
            # its first transform (and the grace after it) is a TF_ERROR by design
            probe.wait_for(lambda: len(transforms) >= 2, 60, "the localiser's map -> odom")
            before = len(transforms) - 1  # the last transform before the goal, and on
            result = navigator.result(navigator.send(path_msg(curve())))
            with probe.lock:
                stamps = [to_seconds(t.header.stamp) for m in transforms[before:]
                          for t in m.transforms]
            late = max(np.diff(stamps)) > 0.2 + 0.1  # its period and transform_tolerance
            if result.error_code == FollowPath.Result.TF_ERROR:
                assert late, (result.error_msg, np.round(np.diff(stamps), 3).tolist())
            else:
                assert result.error_code == FollowPath.Result.NONE, result.error_msg
    finally:
        localiser.kill()
        localiser.wait()


def test_a_replan_in_another_frame_takes_over_at_speed_and_a_cancel_then_a_goal_is_canceled():
    with Probe() as probe, NodeProcess('unicycle_simulator', *SIMULATOR), \
            NodeProcess('path_follower', *FOLLOWER):
        navigator = started(probe, Navigator(probe))
        first = navigator.send(path_msg(straight(4.0)))
        under_way(probe, navigator, navigator.commands, x=0.5)
        count = len(navigator.commands)
        # the same line ahead, now in odom (map's origin is at (-0.5 + drift, 0) in odom)
        p = navigator.odometry[-1].pose.pose.position
        second = navigator.send(path_msg([(p.x + 0.05 * k, 0.0) for k in range(40)],
                                         frame='odom'))
        assert navigator.result(first).error_code == FollowPath.Result.NONE  # replaced
        probe.wait_for(lambda: len(navigator.commands) > count + 40, 30, 'commands')
        assert min(c.linear.x for c in navigator.commands[count:count + 40]) > 0.1
        cancel = navigator.cancel(second)
        third = navigator.send(path_msg(straight(1.0)))
        probe.wait_for(cancel.done, 30, 'the cancel')
        future = navigator.ending(second)
        probe.wait_for(future.done, 30, 'the result')
        assert future.result().status == GoalStatus.STATUS_CANCELED
        navigator.cancel(third)
