# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The tracking_controller executable against a probe that plays odom and reference.

Real-time mode (wall clock); the probe stamps its messages itself, so every
check is about what the node does with given input. The rig's controller
publishes TwistStamped: an answer names the odometry it answers, so a step
waits for its own answer, not for a quiet spell.
"""

import math
import signal
import time

from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
import pytest
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter, parameter_value_to_python
from ros_harness import NodeProcess, Probe

from unicycle_tracking.core.control.controllers import CONTROLLERS, make_controller
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.ros.conversions import odometry_msg, read_twist, to_nanoseconds

pytestmark = pytest.mark.dds

REFERENCE = Pose(1.0, 2.0, 0.4)
REFERENCE_INPUT = UnicycleInput(0.3, 1.5)
STATE = Pose(1.6, 1.7, 1.0)
SECOND = 1_000_000_000


def node_law(name, reference=REFERENCE):
    """
    Return the law the node applies with default parameters.

    The spatial law's error origin follows the reference (``error_origin_mode:
    follow``): it is placed at the first reference sample used after a reset,
    here always ``reference``'s position.
    """
    gains = {'error_origin': (reference.x, reference.y)} if name == 'spatial' else {}
    return make_controller(name, **gains)


class Rig:
    """A running tracking_controller, a probe, and helpers to drive one step."""

    def __init__(self, probe, node, stamped=True, warm_up=True):
        self.probe, self.node, self.stamped = probe, node, stamped
        self.commands = probe.record(TwistStamped if stamped else Twist, 'cmd_vel')
        self.reference_pub = probe.publisher(Odometry, 'reference')
        self.odom_pub = probe.publisher(Odometry, 'odom')
        probe.wait_for(lambda: self.odom_pub.get_subscription_count() > 0
                       and self.reference_pub.get_subscription_count() > 0
                       and probe.node.count_publishers('cmd_vel') > 0, 20, 'discovery')
        if warm_up:
            self.warm_up()

    def warm_up(self):
        """
        Get one answer at stamp 1 s, re-sending the odometry until then.

        The node subscribes odom best effort: a sample sent before its reader
        has matched the probe's writer is lost (the writer's side of the match,
        which the probe can see, comes first). Extra answers to the re-sent
        odometry are stamped 1 s: no step takes them for its own.
        """
        deadline = time.monotonic() + 20.0
        self.send_reference(SECOND)
        while not self.answered(SECOND) and time.monotonic() < deadline:
            self.send_odometry(SECOND)
            time.sleep(0.1)  # the pace of re-sending, not a wait for a result
        assert self.answered(SECOND), 'no answer to the warm-up odometry'

    def twist(self, command):
        """Return (Omega, v) of a received command."""
        return read_twist(command.twist if self.stamped else command)

    def answered(self, stamp_ns):
        """Return the first command stamped ``stamp_ns``, or None."""
        with self.probe.lock:
            return next((c for c in self.commands
                         if to_nanoseconds(c.header.stamp) == stamp_ns), None)

    def send_reference(self, stamp_ns, pose=REFERENCE, control_input=REFERENCE_INPUT,
                       frame='odom'):
        self.reference_pub.publish(odometry_msg(stamp_ns, frame, 'reference', pose,
                                                control_input))

    def send_odometry(self, stamp_ns, pose=STATE, frame='odom', child='base_link'):
        self.odom_pub.publish(odometry_msg(stamp_ns, frame, child, pose,
                                           UnicycleInput(0.0, 0.0)))

    def step(self, stamp_ns, state=STATE, reference=REFERENCE, timeout=5.0):
        """Publish reference then odometry at one stamp; return the answer stamped so."""
        self.send_reference(stamp_ns, reference)
        self.send_odometry(stamp_ns, state)
        self.probe.wait_for(lambda: self.answered(stamp_ns), timeout, f'the answer to {stamp_ns}')
        return self.twist(self.answered(stamp_ns))

    def call(self, service_type, name, request):
        client = self.probe.node.create_client(service_type, f'/tracking_controller/{name}')
        assert client.wait_for_service(timeout_sec=10.0)
        future = client.call_async(request)
        self.probe.wait_for(future.done, 10, name)
        return future.result()

    def set_parameter(self, name, value):
        request = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg()])
        return self.call(SetParameters, 'set_parameters', request).results[0]

    def get_parameter(self, name):
        response = self.call(GetParameters, 'get_parameters', GetParameters.Request(names=[name]))
        return parameter_value_to_python(response.values[0])


@pytest.fixture
def rig():
    # A generous odom_timeout, so that a loaded machine does not put watchdog zeros
    # among the answers; the watchdog test shortens it live.
    # The continuous feed-forward: each step gives the law u_d itself (the default, discrete,
    # would derive it from the samples at this stamp and the next).
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'wait_for_reference:=true',
                                       '-p', 'odom_timeout:=5.0', '-p', 'stamped_cmd_vel:=true',
                                       '-p', 'feedforward:=continuous') as node:
        yield Rig(probe, node)


@pytest.mark.parametrize('name', sorted(CONTROLLERS))
def test_command_equals_the_core_law(rig, name):
    assert rig.set_parameter('controller', name).successful
    command = rig.step(100 * SECOND + sorted(CONTROLLERS).index(name) * 10_000_000)
    expected = node_law(name).command(STATE, REFERENCE, REFERENCE_INPUT)
    # The poses cross the wire as quaternions: ~1e-16 rad, times gains and |p| < 10.
    assert command == pytest.approx(expected, abs=1e-12)


def test_stale_odometry_gives_zero_then_resumes(rig):
    assert rig.step(50 * SECOND) != (0.0, 0.0)
    assert rig.set_parameter('odom_timeout', 0.3).successful
    count = len(rig.commands)
    rig.probe.wait_for(lambda: len(rig.commands) > count + 3, 3, 'watchdog zeros')
    assert all(rig.twist(c) == (0.0, 0.0) for c in rig.commands[count:])
    count = len(rig.commands)  # zeros go on until odometry returns; then the law again
    rig.send_reference(51 * SECOND)
    rig.send_odometry(51 * SECOND)
    rig.probe.wait_for(lambda: rig.answered(51 * SECOND), 5, 'the law once odometry returned')
    assert rig.twist(rig.answered(51 * SECOND)) != (0.0, 0.0)
    assert 'no odometry within odom_timeout' in rig.node.log()


def test_bad_odometry_is_dropped(rig):
    # one case over DDS, for the wiring; which odometry is bad is check_odometry's, unit-tested
    # (test_cdr, test_plausibility), as the gate's decisions are (test_gate)
    rig.step(70 * SECOND)
    msg = odometry_msg(71 * SECOND, 'odom', 'base_link', STATE, UnicycleInput(0.0, 0.0))
    msg.pose.pose.position.x = math.nan
    rig.send_reference(71 * SECOND)
    rig.odom_pub.publish(msg)
    assert rig.step(72 * SECOND) != (0.0, 0.0)  # good data is used again
    # one writer's odometry is taken in order: an answer to 71 s would have come first
    assert rig.answered(71 * SECOND) is None
    assert 'dropped odometry' in rig.node.log()


def test_bad_reference_is_dropped(rig):
    rig.step(80 * SECOND)
    rig.send_reference(81 * SECOND, Pose(math.nan, 0.0, 0.0))
    rig.send_reference(81 * SECOND, frame='map')
    # one writer's samples arrive in order: once the good step is answered, the bad
    # samples before it were taken -- and not used: the law still sees the good reference
    command = rig.step(81 * SECOND)
    assert rig.node.log().count('dropped reference') >= 1
    assert command == pytest.approx(node_law('spatial').command(
        STATE, REFERENCE, REFERENCE_INPUT), abs=1e-12)


def test_live_parameters_rejected_with_reason_and_old_value_kept(rig):
    result = rig.set_parameter('kanayama.k_x', -1.0)
    assert not result.successful
    assert "parameter 'kanayama.k_x': got -1.0, allowed: a number in (0, 100]" in result.reason
    assert rig.get_parameter('kanayama.k_x') == 1.0
    # implausible values are refused live as at start-up (1e300, a watchdog of 1e9 s)
    assert not rig.set_parameter('kanayama.k_x', 1e300).successful
    result = rig.set_parameter('odom_timeout', 1e9)
    assert not result.successful and 'allowed: a number in (0, 5]' in result.reason
    assert rig.get_parameter('odom_timeout') == 5.0
    result = rig.set_parameter('controller', 'pid')
    assert not result.successful
    assert 'allowed: kanayama, panteley, ramsete, spatial' in result.reason
    assert not rig.set_parameter('stamped_cmd_vel', False).successful  # read-only
    assert rig.set_parameter('kanayama.k_x', 3.0).successful
    assert rig.set_parameter('controller', 'kanayama').successful
    command = rig.step(90 * SECOND)
    assert command == pytest.approx(make_controller('kanayama', k_x=3.0).command(
        STATE, REFERENCE, REFERENCE_INPUT), abs=1e-12)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_zero_command_on_shutdown_and_exit_zero(rig, signum):
    assert rig.step(300 * SECOND) != (0.0, 0.0)
    count = len(rig.commands)
    assert rig.node.stop(signum) == 0
    rig.probe.wait_for(lambda: len(rig.commands) > count, 5, 'the final zero command')
    assert rig.twist(rig.commands[-1]) == (0.0, 0.0)


def test_fixed_rate_mode_commands_from_the_latest_odometry():
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'rate_hz:=50.0',
                                       '-p', 'odom_timeout:=5.0',
                                       '-p', 'feedforward:=continuous') as node:
        rig = Rig(probe, node, stamped=False, warm_up=False)  # commands never stop coming
        expected = node_law('spatial').command(STATE, REFERENCE, REFERENCE_INPUT)

        def law_commanded():
            return any(read_twist(c) == pytest.approx(expected, abs=1e-12) for c in rig.commands)
        rig.send_reference(400 * SECOND)
        deadline = time.monotonic() + 10.0
        while not law_commanded() and time.monotonic() < deadline:
            rig.send_odometry(400 * SECOND)  # best effort: re-send until matched
            time.sleep(0.1)
        assert law_commanded(), 'no command of the law'
        count, started = len(rig.commands), time.monotonic()
        probe.wait_for(lambda: len(rig.commands) >= count + 50, 10, '50 more commands')
        # the same odometry, yet commands keep coming, all the law's, at 50 a second: 50 of
        # them take about 1 s (not less than half of it, whatever the load)
        assert time.monotonic() - started >= 0.5
        assert all(read_twist(c) == pytest.approx(expected, abs=1e-12)
                   for c in rig.commands[count:])


def test_answers_wait_for_the_subscribers_asked_for_and_only_the_latest_is_kept():
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'wait_for_reference:=true',
                                       '-p', 'odom_timeout:=5.0',
                                       '-p', 'feedforward:=continuous',
                                       '-p', 'stamped_cmd_vel:=true',
                                       '-p', 'wait_for_cmd_vel_subscribers:=2') as node:
        rig = Rig(probe, node, warm_up=False)
        first, last = Pose(1.6, 1.7, 1.0), Pose(1.2, 2.4, 0.1)
        rig.send_reference(SECOND)
        rig.send_odometry(SECOND, first)
        for _ in range(5):  # the last step, re-sent: odometry is best effort
            rig.send_reference(2 * SECOND)
            rig.send_odometry(2 * SECOND, last)
            time.sleep(0.1)  # the pace of re-sending, not a wait for a result
        second = []  # one subscriber of the two asked for: nothing is published
        probe.node.create_subscription(TwistStamped, 'cmd_vel', second.append, 10)
        probe.wait_for(lambda: rig.commands and second, 10, 'the held answer')
        assert rig.step(3 * SECOND) == pytest.approx(  # then every odometry is answered
            node_law('spatial').command(STATE, REFERENCE, REFERENCE_INPUT), abs=1e-12)
        # the controller's commands arrive in order: before the answer to 3 s, one answer was
        # held and sent, the latest (nothing for 1 s, no re-sent copy)
        with probe.lock:
            before = rig.commands[:next(i for i, c in enumerate(rig.commands)
                                        if to_nanoseconds(c.header.stamp) == 3 * SECOND)]
        assert [to_nanoseconds(c.header.stamp) for c in before] == [2 * SECOND]
        expected = node_law('spatial').command(last, REFERENCE, REFERENCE_INPUT)
        assert rig.twist(before[0]) == rig.twist(second[0]) == pytest.approx(expected, abs=1e-12)
