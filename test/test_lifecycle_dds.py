# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The nodes in a ROS user's world, over DDS.

* managed nodes driven through the standard lifecycle services
  (``change_state`` / ``get_state``, what ``ros2 lifecycle set`` and Nav2's
  lifecycle_manager call): no command while inactive, one zero on deactivate;
  the reference pauses and continues;
* /diagnostics levels and values;
* best-effort odometry publishers for every node that reads ``odom``;
* a reference clock an hour ahead, and two reference publishers.
"""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Odometry
import pytest
from rclpy.qos import qos_profile_sensor_data
from ros_harness import NodeProcess, Probe

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.trajectory.references import anchored_at, Ellipse
from unicycle_tracking.ros.conversions import (
    odometry_msg, read_odometry, read_twist, to_nanoseconds)

pytestmark = pytest.mark.dds

REFERENCE = Pose(1.0, 2.0, 0.4)
REFERENCE_INPUT = UnicycleInput(0.3, 1.5)
STATE = Pose(1.6, 1.7, 1.0)
SECOND = 1_000_000_000


def call(probe, service_type, name, request, timeout=10.0, resend_every=None):
    """
    Call a service from the probe, one client per service for the probe's life.

    A service's first response can be lost while the server has not yet
    matched the client's response reader (DDS discovery is not symmetric);
    an idempotent request (``resend_every`` seconds) is sent again until
    answered. A reused client's response path is matched from then on.
    """
    client = probe.client(service_type, name)
    assert client.wait_for_service(timeout_sec=timeout), name
    deadline = time.monotonic() + timeout
    while True:
        future = client.call_async(request)
        wait = (deadline - time.monotonic() if resend_every is None
                else min(resend_every, deadline - time.monotonic()))
        try:
            probe.wait_for(future.done, max(wait, 0.0), name)
            return future.result()
        except AssertionError:
            if resend_every is None or time.monotonic() >= deadline:
                raise


def transition(probe, node, transition_id):
    """
    Ask for a lifecycle change; the request is not idempotent, so it is never re-sent.

    The change_state client is made first and a get_state round trip (re-sent
    until answered) done after it, so the server has matched the client's
    response reader by the time the one request goes out.
    """
    probe.client(ChangeState, f'/{node}/change_state')
    state(probe, node)
    response = call(probe, ChangeState, f'/{node}/change_state',
                    ChangeState.Request(transition=Transition(id=transition_id)))
    return response.success


def state(probe, node):
    return call(probe, GetState, f'/{node}/get_state', GetState.Request(),
                resend_every=1.0).current_state.id


class Driver:
    """
    Plays reference and odometry to a tracking_controller; odometry best effort.

    The controllers run with ``wait_for_reference``: the two topics arrive in
    no set order, and odometry that came first waits for its reference
    instead of being answered with "no reference yet"; and with the
    continuous feed-forward, so that the law gets u_d as sent.
    """

    def __init__(self, probe, odom_qos=qos_profile_sensor_data):
        self.probe = probe
        self.commands = probe.record(Twist, 'cmd_vel')
        self.reference_pub = probe.publisher(Odometry, 'reference')
        self.odom_pub = probe.publisher(Odometry, 'odom', odom_qos)

    def send(self, stamp_ns, reference_stamp_ns=None):
        self.reference_pub.publish(odometry_msg(
            stamp_ns if reference_stamp_ns is None else reference_stamp_ns, 'odom', 'reference',
            REFERENCE, REFERENCE_INPUT))
        self.odom_pub.publish(odometry_msg(stamp_ns, 'odom', 'base_link', STATE,
                                           UnicycleInput(0.0, 0.0)))

    def answer(self, stamp_ns, timeout=10.0, **kwargs):
        """Send at ``stamp_ns`` until a command arrives (best effort may lose the first)."""
        count = len(self.commands)
        deadline = time.monotonic() + timeout
        while len(self.commands) == count and time.monotonic() < deadline:
            self.send(stamp_ns, **kwargs)
            time.sleep(0.1)  # the pace of re-sending, not a wait for a result
        assert len(self.commands) > count, 'no command'
        return read_twist(self.commands[count])


def law():
    """Return the node's command: the spatial law with its error origin at the reference."""
    return make_controller('spatial', error_origin=(REFERENCE.x, REFERENCE.y)).command(
        STATE, REFERENCE, REFERENCE_INPUT)


def test_the_controller_is_driven_through_the_lifecycle_services():
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'autostart:=false',
                                       '-p', 'odom_timeout:=5.0',
                                       '-p', 'wait_for_reference:=true',
                                       '-p', 'feedforward:=continuous') as node:
        driver = Driver(probe)
        assert state(probe, 'tracking_controller') == State.PRIMARY_STATE_UNCONFIGURED
        assert transition(probe, 'tracking_controller', Transition.TRANSITION_CONFIGURE)
        assert state(probe, 'tracking_controller') == State.PRIMARY_STATE_INACTIVE
        probe.wait_for(lambda: driver.odom_pub.get_subscription_count() > 0, 10, 'odom')
        for k in range(10):  # inactive: the law is never published
            driver.send(10 * SECOND + k * 10**7)
            time.sleep(0.05)
        assert driver.commands == []
        assert transition(probe, 'tracking_controller', Transition.TRANSITION_ACTIVATE)
        assert driver.answer(20 * SECOND) == pytest.approx(law(), abs=1e-12)
        count = len(driver.commands)
        assert transition(probe, 'tracking_controller', Transition.TRANSITION_DEACTIVATE)
        probe.wait_for(lambda: len(driver.commands) > count, 5, 'the zero on deactivate')
        for k in range(10):
            driver.send(30 * SECOND + k * 10**7)
            time.sleep(0.05)
        assert [read_twist(c) for c in driver.commands[count:]] == [(0.0, 0.0)]  # one, then none
        assert transition(probe, 'tracking_controller', Transition.TRANSITION_CLEANUP)
        assert state(probe, 'tracking_controller') == State.PRIMARY_STATE_UNCONFIGURED
        assert transition(probe, 'tracking_controller',
                          Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert node.wait(timeout=10) == 0, node.log()


def test_a_bad_parameter_fails_configure_and_the_node_stays_unconfigured():
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'autostart:=false',
                                       '-p', 'controller:=pid') as node:
        assert not transition(probe, 'tracking_controller', Transition.TRANSITION_CONFIGURE)
        assert state(probe, 'tracking_controller') == State.PRIMARY_STATE_UNCONFIGURED
        assert "parameter 'controller': got 'pid'" in node.log()
        assert node.running()


def test_the_reference_pauses_on_deactivate_and_continues():
    with Probe() as probe, NodeProcess('reference_publisher', '-p', 'autostart:=false',
                                       '-p', 'rate_hz:=50.0') as node:
        samples = probe.record(Odometry, 'reference')
        assert transition(probe, 'reference_publisher', Transition.TRANSITION_CONFIGURE)
        time.sleep(0.3)
        assert samples == []  # configured, not active: nothing
        assert transition(probe, 'reference_publisher', Transition.TRANSITION_ACTIVATE)
        probe.wait_for(lambda: len(samples) > 20, 10, 'samples')
        first = read_odometry(samples[0], 'odom', None)
        assert first[1] == pytest.approx(Pose(*map(float, Ellipse().pose(0.0))), abs=1e-9)
        assert transition(probe, 'reference_publisher', Transition.TRANSITION_DEACTIVATE)
        time.sleep(1.0)  # the pause itself, not a wait for a result
        assert transition(probe, 'reference_publisher', Transition.TRANSITION_ACTIVATE)

        def pauses():  # where consecutive stamps (50 Hz) jump by more than 0.9 s
            with probe.lock:
                stamps = [read_odometry(m, 'odom', None)[0] for m in samples]
            return [i for i in range(len(stamps) - 1) if stamps[i + 1] - stamps[i] > 0.9]
        # a sample sent while inactive would split the pause: it is one gap of the stamps,
        # whenever the samples in flight at the deactivation arrived
        probe.wait_for(lambda: pauses(), 10, 'samples after a pause of 1 s')
        (paused,) = pauses()
        last, resumed = (read_odometry(samples[i], 'odom', None) for i in (paused, paused + 1))
        # The stamp moved on by the pause, the curve did not: it continues from where it
        # stood (about a sample on: 0.1 m at its 5 m/s), not 1 s (over 3 m) further on.
        assert math.hypot(resumed[1].x - last[1].x, resumed[1].y - last[1].y) < 0.5
        assert node.stop() == 0


def test_best_effort_odometry_reaches_the_controller_and_the_reference_publisher():
    start = Pose(12.0, -7.0, 1.1)
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'odom_timeout:=5.0',
                                       '-p', 'wait_for_reference:=true',
                                       '-p', 'feedforward:=continuous'), \
            NodeProcess('reference_publisher', '-p', 'start_at_robot:=true', '-r',
                        'reference:=published_reference', '-r', 'odom:=robot_odom'):
        driver = Driver(probe)  # best-effort odometry publisher
        assert driver.answer(10 * SECOND) == pytest.approx(law(), abs=1e-12)
        samples = probe.record(Odometry, 'published_reference')
        odom = probe.publisher(Odometry, 'robot_odom', qos_profile_sensor_data)
        deadline = time.monotonic() + 10.0
        stamps = []
        while not samples and time.monotonic() < deadline:
            stamps.append(probe.node.get_clock().now().nanoseconds)  # a driver stamps now
            odom.publish(odometry_msg(stamps[-1], 'odom', 'base_link', start,
                                      UnicycleInput(0.0, 0.0)))
            time.sleep(0.1)
        assert samples, 'the reference did not start at the best-effort odometry'
        # t = 0 is the stamp of the odometry it anchored at, one of those sent
        pose = read_odometry(samples[0], 'odom', None)[1]
        stamp = to_nanoseconds(samples[0].header.stamp)
        curve = anchored_at(Ellipse(), start)
        assert any(pose == pytest.approx(Pose(*map(float, curve.pose((stamp - s) * 1e-9))),
                                         abs=1e-9) for s in stamps)


def diagnostics(probe):
    return probe.record(DiagnosticArray, '/diagnostics')


def latest_status(received):
    (status,) = received[-1].status
    return status, {kv.key: kv.value for kv in status.values}


def test_diagnostics_levels_and_values():
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'odom_timeout:=1.0',
                                       '-p', 'autostart:=false',
                                       '-p', 'wait_for_reference:=true',
                                       '-p', 'feedforward:=continuous'):
        received = diagnostics(probe)
        probe.wait_for(lambda: received, 10, '/diagnostics')
        status, values = latest_status(received)
        assert status.level == DiagnosticStatus.WARN and 'inactive' in status.message
        assert status.name == '/tracking_controller: tracking'
        assert transition(probe, 'tracking_controller', Transition.TRANSITION_CONFIGURE)
        assert transition(probe, 'tracking_controller', Transition.TRANSITION_ACTIVATE)
        driver = Driver(probe)
        driver.answer(10 * SECOND)
        count = len(received)
        for k in range(1, 200):  # 2 s of 100 Hz tracking
            driver.send(10 * SECOND + k * 10**7)
            time.sleep(0.01)
        ok = [latest_status(received[:i + 1]) for i in range(count, len(received))]
        status, values = ok[-1]
        assert status.level == DiagnosticStatus.OK and status.message == 'tracking', ok
        assert values['controller'] == 'spatial'
        assert float(values['command rate (Hz)']) > 10.0
        assert float(values['lyapunov L']) > 0.0 and float(values['position error (m)']) > 0.0
        probe.wait_for(lambda: latest_status(received)[0].level == DiagnosticStatus.ERROR, 10,
                       'an ERROR once odometry stopped')
        assert 'odometry stale' in latest_status(received)[0].message


def test_a_reference_an_hour_ahead_and_two_reference_publishers_stop_the_robot():
    with Probe() as probe, NodeProcess('tracking_controller', '-p', 'odom_timeout:=5.0',
                                       '-p', 'wait_for_reference:=true',
                                       '-p', 'feedforward:=continuous') as node:
        driver = Driver(probe)
        assert driver.answer(10 * SECOND) == pytest.approx(law(), abs=1e-12)
        command = driver.answer(20 * SECOND, reference_stamp_ns=3620 * SECOND)
        assert command == (0.0, 0.0)  # was v = -1799 m/s
        probe.wait_for(lambda: 'ahead of the odometry' in node.log(), 5, 'the warning')
        assert '-3600.000 s' in node.log()
        second = probe.publisher(Odometry, 'reference')
        probe.wait_for(lambda: second.get_subscription_count() > 0, 10, 'the second publisher')
        probe.wait_for(lambda: driver.answer(30 * SECOND) == (0.0, 0.0), 10,
                       'a zero for two reference publishers')
        assert 'more than one publisher on reference' in node.log()


def test_a_skidding_base_reports_best_effort_odometry_that_drifts_from_its_ground_truth():
    with Probe() as probe, NodeProcess('unicycle_simulator', '-p', 'best_effort_odometry:=true',
                                       '-p', 'track_scale:=1.5', '-p', 'odometry_drift:=true',
                                       '-p', 'cmd_timeout:=5.0') as simulator:
        odometry = probe.record(Odometry, 'odom', qos_profile_sensor_data)
        truth = probe.record(Odometry, 'ground_truth')
        command = probe.publisher(Twist, 'cmd_vel')
        probe.wait_for(lambda: odometry and truth and command.get_subscription_count() > 0, 20,
                       'odometry, ground truth and the command subscription')
        twist = Twist()
        twist.angular.z = 1.5
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:  # until the base has turned for a while
            command.publish(twist)
            time.sleep(0.05)  # the pace of a teleop, not a wait for a result
            reported = read_odometry(odometry[-1], 'odom', 'base_link')
            if reported[1].theta > 1.0:
                break
        reported, real = odometry[-1], truth[-1]
        assert reported.twist.twist.angular.z == pytest.approx(1.5)  # what the wheels say
        assert real.twist.twist.angular.z == pytest.approx(1.0)  # the skid: 1.5 / 1.5
        said = read_odometry(reported, 'odom', 'base_link')[1].theta
        true = read_odometry(real, 'odom', 'base_link')[1].theta
        assert said > 1.0 and true == pytest.approx(said / 1.5, abs=0.1)  # drifted
        assert simulator.stop() == 0


def test_stop_and_start_services_hold_and_run_the_reference_and_a_lost_robot_holds_it():
    """
    The probe owns /clock: each step it advances the clock by 10 ms and waits for the sample.

    stop slows the reference to a stand over pause_ramp (its speed falls by at most
    v / pause_ramp per second), start runs it again; with max_lag, odometry that
    stops holds it the same way.
    """
    from rosgraph_msgs.msg import Clock
    from std_srvs.srv import Trigger
    from unicycle_tracking.ros.conversions import to_stamp
    with Probe() as probe, NodeProcess(
            'reference_publisher', '-p', 'use_sim_time:=true', '-p', 'lookahead:=0.0',
            '-p', 'start_time:=0.0', '-p', 'pause_ramp:=0.5', '-p', 'max_lag:=0.5') as node:
        samples = probe.record(Odometry, 'reference')
        clock = probe.publisher(Clock, '/clock')
        odom = probe.publisher(Odometry, 'odom', qos_profile_sensor_data)
        probe.wait_for(lambda: clock.get_subscription_count() > 0
                       and odom.get_subscription_count() > 0, 30, 'the reference publisher')
        speeds = {}

        def step_to(k, robot_reports=True):
            stamp = k * SECOND // 100
            if robot_reports:  # the robot exactly on the reference (no lag)
                want = speeds.get(k - 1, (Ellipse().pose(0.0), 0.0))[0]
                odom.publish(odometry_msg(stamp, 'odom', 'base_link', want,
                                          UnicycleInput(0.0, 0.0)))
            sent = [-math.inf]

            def arrived():
                if time.monotonic() - sent[0] > 0.5:  # best effort, as a simulator re-sends
                    clock.publish(Clock(clock=to_stamp(stamp)))
                    sent[0] = time.monotonic()
                for msg in list(samples):
                    t_ns = to_nanoseconds(msg.header.stamp)
                    if t_ns % (SECOND // 100) == 0 and t_ns // (SECOND // 100) not in speeds:
                        _, pose, u = read_odometry(msg, 'odom', None)
                        speeds[t_ns // (SECOND // 100)] = (pose, u.v)
                return k in speeds
            probe.wait_for(arrived, 10, f'the sample at step {k}')
            return speeds[k][1]

        for k in range(0, 100):  # 1 s running with the robot on the reference
            step_to(k)
        running = speeds[99][1]
        assert running > 1.0  # the default ellipse at full speed
        # stop and start are idempotent: re-sent until answered
        stop = call(probe, Trigger, '/stop', Trigger.Request(), resend_every=1.0)
        assert stop.success and 'stop service' in stop.message
        for k in range(100, 200):
            step_to(k)
        held = [speeds[k][1] for k in range(100, 200)]
        assert held[-1] == 0.0 and speeds[199][0] == speeds[190][0]  # standing
        # slowed within the ramp: the rate falls 0.01 / 0.5 a step, so v by at most
        # about v x 0.02 plus the plan's own change along the curve
        assert max(abs(b - a) for a, b in zip(held, held[1:])) < 0.03 * running + 0.05
        assert call(probe, Trigger, '/start', Trigger.Request(), resend_every=1.0).success
        for k in range(200, 300):
            step_to(k)
        assert speeds[299][1] > 1.0  # running again after the ramp
        for k in range(300, 450):  # the robot goes silent: odometry lost after 0.5 s
            step_to(k, robot_reports=False)
        assert speeds[449][1] == 0.0 and speeds[449][0] == speeds[440][0]
        assert node.stop() == 0


@pytest.mark.parametrize('trajectory', ['ellipse', 'waypoints'])
def test_error_origin_auto_finds_the_fastest_origin_of_a_lap_or_keeps_following(
        trajectory, tmp_path):
    """The controller learns the lap from reference_path; /diagnostics says what it chose."""
    from unicycle_tracking.core.control.linearisation import best_error_origin
    from unicycle_tracking.core.trajectory.references import Ellipse
    points = tmp_path / 'points.csv'
    points.write_text('0,0\n2,0\n2,1\n')
    reference_args = (['-p', 'trajectory:=waypoints', '-p', f'trajectory_file:={points}']
                      if trajectory == 'waypoints' else [])
    with Probe() as probe, NodeProcess('reference_publisher', *reference_args), \
            NodeProcess('tracking_controller', '-p', 'error_origin_mode:=auto'):
        received = diagnostics(probe)
        probe.wait_for(lambda: received and 'searching' not in latest_status(received)[1].get(
            'error origin (auto)', 'searching'), 60, 'the auto origin search to finish')
        outcome = latest_status(received)[1]['error origin (auto)']
    if trajectory == 'waypoints':  # a path from rest to rest is no lap
        assert outcome.startswith('keeping follow: not one closed lap')
        return
    (x, y), rate = best_error_origin(Ellipse())  # the analytic curve the publisher samples
    found = [float(c) for c in outcome.split(' (')[0].split(', ')]
    # 400 geodesic segments stand in for the curve: the same origin to the search's own
    # resolution (its last grid spacing on the paper ellipse is about 3 mm), or its mirror
    # image: the rate map has the ellipse's symmetries, and rounding picks between equals
    assert min(math.hypot(found[0] - sx * x, found[1] - sy * y)
               for sx in (1, -1) for sy in (1, -1)) < 0.01
    assert float(outcome.split('rate ')[1].split(' ')[0]) == pytest.approx(rate, rel=1e-3)
