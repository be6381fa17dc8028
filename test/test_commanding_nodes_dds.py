# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The same safety cases against both nodes that command a base, over DDS.

``tracking_controller`` (its reference from ``reference_publisher``) and
``path_follower`` (a FollowPath goal in ``odom``) each drive the simulated
unicycle through a probe that relays its odometry: the probe poisons it
with NaN, cuts it, sets live parameters, adds a second publisher on
``cmd_vel`` and sends SIGINT. Each case holds for both by construction
(one :class:`~unicycle_tracking.ros.commanding_node.CommandingNode`); this
test is what says so. Waits are on conditions.
"""

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
import pytest
from ros_harness import NodeProcess, Probe
from test_path_follower_dds import Navigator, path_msg
from test_path_follower_endings_dds import started
from test_ros_tools_dds import ros2

pytestmark = pytest.mark.dds

NODES = ['tracking_controller', 'path_follower']
ODOM_TIMEOUT = 0.5  # s, both nodes' default
WATCHDOG_PERIOD = 0.05  # s: the zeros of stale odometry come at this period


class OdometryRelay:
    """The probe between the simulator (odom_raw) and the node (odom): poison, or cut."""

    def __init__(self, probe):
        self.out = probe.publisher(Odometry, 'odom', 10)
        self.cut = False
        self.poison = 0  # messages still to send with a NaN pose
        self.relayed = []
        probe.node.create_subscription(Odometry, 'odom_raw', self.forward, 10)

    def forward(self, msg):
        if self.cut:
            return
        if self.poison > 0:
            self.poison -= 1
            msg.pose.pose.position.x = math.nan
        self.out.publish(msg)
        self.relayed.append(msg)


class Commanding:
    """One node commanding the simulated robot: its processes, the relay, what comes back."""

    def __init__(self, probe, node):
        self.probe, self.node = probe, node
        self.relay = OdometryRelay(probe)
        self.commands = probe.record(Twist, 'cmd_vel')
        self.diagnostics = probe.record(DiagnosticArray, '/diagnostics')
        simulator = ('-r', 'odom:=odom_raw', '-p', 'rate_hz:=50.0')
        if node == 'tracking_controller':
            self.processes = [NodeProcess('unicycle_simulator', *simulator),
                              NodeProcess('reference_publisher'), NodeProcess(node)]
        else:
            self.processes = [NodeProcess('unicycle_simulator', *simulator,
                                          '-p', 'initial_pose:=[0.0, 0.0, 0.0]'),
                              NodeProcess(node)]
        self.navigator = None

    def __enter__(self):
        for process in self.processes:
            process.__enter__()
        try:
            if self.node == 'path_follower':
                self.navigator = started(self.probe, Navigator(self.probe, offset=(0.0, 0.0)))
                straight = [(0.05 * k, 0.0) for k in range(201)]  # 10 m: longer than any case
                self.goal = self.navigator.send(path_msg(straight, frame='odom'))
            self.probe.wait_for(self.moving, 60, f'{self.node} commanding the robot')
        except BaseException:
            self.__exit__(None, None, None)  # no process outlives a failed start
            raise
        return self

    def __exit__(self, *exc):
        for process in reversed(self.processes):
            process.__exit__(*exc)

    @property
    def process(self):
        return self.processes[-1]

    def moving(self):
        return bool(self.commands) and abs(self.commands[-1].linear.x) > 0.05

    def status(self):
        """Return the node's latest DiagnosticStatus, or None."""
        for array in reversed(list(self.diagnostics)):
            for status in array.status:
                if status.name.split(':')[0].lstrip('/') == self.node:
                    return status
        return None


def finite(command):
    values = (command.linear.x, command.linear.y, command.linear.z,
              command.angular.x, command.angular.y, command.angular.z)
    return all(math.isfinite(v) for v in values)


@pytest.mark.parametrize('node', NODES)
def test_poisoned_odometry_never_makes_a_non_finite_command_and_cut_odometry_stops(node):
    with Probe() as probe, Commanding(probe, node) as run:
        relayed = len(run.relay.relayed)
        run.relay.poison = 20
        probe.wait_for(lambda: run.relay.poison == 0 and len(run.relay.relayed) > relayed + 30,
                       30, 'poisoned odometry and good odometry after it')
        assert all(finite(c) for c in run.commands)
        probe.wait_for(run.moving, 30, 'commanding again after the poison')
        run.relay.cut = True
        cut_at = len(run.commands)
        probe.wait_for(lambda: len(run.commands) > cut_at + 5, 10, 'commands after the cut')
        zeros = run.commands[cut_at:]
        assert all(c.linear.x == 0.0 and c.angular.z == 0.0 for c in zeros[-3:])
        probe.wait_for(lambda: run.status() is not None
                       and run.status().level == DiagnosticStatus.ERROR
                       and 'odometry stale' in run.status().message, 10, 'ERROR: stale')
        assert run.process.running()


@pytest.mark.parametrize('node', NODES)
def test_a_live_limit_takes_effect_at_once_and_a_bad_value_is_refused(node):
    with Probe() as probe, Commanding(probe, node) as run:
        out = ros2('param', 'set', f'/{node}', 'max_linear_speed', '-5')[1]
        assert 'Setting parameter failed' in out and 'allowed' in out, out
        assert 'successful' in ros2('param', 'set', f'/{node}', 'max_linear_speed', '0.1')[1]
        count = len(run.commands)
        probe.wait_for(lambda: len(run.commands) > count + 50, 30, 'commands under the limit')
        assert max(abs(c.linear.x) for c in run.commands[count:]) <= 0.1
        out = ros2('param', 'set', f'/{node}', 'stamped_cmd_vel', 'true')[1]
        assert 'Setting parameter failed' in out and 'cleanup' in out, out


@pytest.mark.parametrize('node', NODES)
def test_a_second_cmd_vel_publisher_is_reported_and_sigint_leaves_a_zero(node):
    with Probe() as probe, Commanding(probe, node) as run:
        other = probe.publisher(Twist, 'cmd_vel')
        probe.wait_for(lambda: other.get_subscription_count() > 0, 30, 'the base subscribed')
        probe.wait_for(lambda: run.status() is not None
                       and '2 publishers on cmd_vel' in run.status().message, 30,
                       'WARN: two publishers on cmd_vel')
        probe.node.destroy_publisher(other)
        assert run.process.stop() == 0
        probe.wait_for(lambda: run.commands and run.commands[-1].linear.x == 0.0, 10,
                       'the last word a zero')
        assert run.commands[-1].angular.z == 0.0
