# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The three installed executables in closed loop, over DDS, in lockstep.

Each paper configuration runs for 30 simulated seconds with every
controller. In lockstep the simulator integrates with exactly the held
command the core's offline simulation uses, and the controller takes the
reference sample stamped at the odometry's time, so the ROS run must match
:func:`core.simulation.simulate` at every one of the 3001 steps. The only
differences are rounding in the quaternions of the messages (~1e-16 rad), far
inside the 1e-6 m / 1e-6 rad the issue asks for.
"""

import math

from nav_msgs.msg import Odometry
import numpy as np
import pytest
from ros_harness import CONFIG, NodeProcess, Probe

from unicycle_tracking.core.control.controllers import CONTROLLERS, make_controller
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.group_error import lyapunov_pose, spatial_error_pose
from unicycle_tracking.core.sim.simulation import simulate
from unicycle_tracking.core.trajectory.references import Ellipse
from unicycle_tracking.study.paper import PAPER_CASES, PAPER_DURATION, PAPER_RATE_HZ

pytestmark = pytest.mark.dds


def poses_from(messages):
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in messages])
    x = np.array([m.pose.pose.position.x for m in messages])
    y = np.array([m.pose.pose.position.y for m in messages])
    theta = np.array([se2.yaw_from_quaternion(
        m.pose.pose.orientation.x, m.pose.pose.orientation.y, m.pose.pose.orientation.z,
        m.pose.pose.orientation.w) for m in messages])
    return stamps, se2.Pose(x, y, theta)


def lockstep_run(reference_args, simulator_args, controller_args, steps):
    """
    Run reference publisher, lockstep simulator and controller; return one pose per step.

    The simulator re-sends step 0 until answered: once the probe has it, the
    probe is matched and will see every step, so the controller starts then.
    Re-sent odometry repeats stamps; one is kept per step.
    """
    with Probe() as probe:
        odometry = probe.record(Odometry, 'odom')
        with NodeProcess('reference_publisher', *reference_args) as reference, \
                NodeProcess('unicycle_simulator', *simulator_args) as simulator:
            probe.wait_for(lambda: len(odometry) > 0, 30, 'the first odometry')
            with NodeProcess('tracking_controller', *controller_args) as tracker:
                assert simulator.wait(timeout=120) == 0, simulator.log()
                probe.wait_for(lambda: len(odometry) >= steps + 1, 10, 'all odometry')
                assert tracker.stop() == 0, tracker.log()
            assert reference.stop() == 0, reference.log()
        with probe.lock:
            messages = list(odometry)
    stamps, ros = poses_from(messages)
    _, first = np.unique(stamps, return_index=True)
    return stamps[first], se2.Pose(*(f[first] for f in ros))


def stack_run(params, controller, steps):
    """
    Run a parameter file's three nodes as one ``stack`` process; return one pose per step.

    The probe subscribes to odom and reference, and the stack's publishers wait
    for two subscribers each (the controller and the probe), so the probe has
    every step from t = 0 on.
    """
    with Probe() as probe:
        odometry = probe.record(Odometry, 'odom')
        probe.record(Odometry, 'reference')
        with NodeProcess('stack', '--params-file', params, '-p', f'controller:={controller}',
                         '-p', 'wait_for_subscribers:=2') as stack:
            assert stack.wait(timeout=120) == 0, stack.log()
            probe.wait_for(lambda: len(odometry) >= steps + 1, 10, 'all odometry')
        with probe.lock:
            messages = list(odometry)
    stamps, ros = poses_from(messages)
    _, first = np.unique(stamps, return_index=True)
    return stamps[first], se2.Pose(*(f[first] for f in ros))


@pytest.mark.parametrize('controller', sorted(CONTROLLERS))
@pytest.mark.parametrize('case', PAPER_CASES, ids=lambda c: c.label)
def test_lockstep_run_matches_offline_simulation_and_converges(case, controller):
    """The paper's runs in one stack process (the four-process path: test_recording_dds)."""
    params = str(CONFIG / f'paper_{case.label}.yaml')
    steps = int(PAPER_DURATION * PAPER_RATE_HZ)
    stamps, ros = stack_run(params, controller, steps)
    np.testing.assert_allclose(stamps, np.arange(steps + 1) / PAPER_RATE_HZ, atol=1e-9)
    offline = simulate(make_controller(controller), case.reference, case.initial_pose,
                       PAPER_DURATION, 1.0 / PAPER_RATE_HZ)
    assert np.max(np.abs(ros.x - offline.state.x)) < 1e-6
    assert np.max(np.abs(ros.y - offline.state.y)) < 1e-6
    assert np.max(np.abs(se2.wrap_angle(ros.theta - offline.state.theta))) < 1e-6
    final = case.reference.pose(PAPER_DURATION)
    assert math.hypot(ros.x[-1] - final.x, ros.y[-1] - final.y) < 0.05


def test_a_hand_written_lockstep_setup_is_exact_with_default_parameters():
    """
    Lockstep with nothing tuned: simulator lockstep, use_sim_time elsewhere.

    The defaults (reference published 0.1 s ahead, the controller waiting for
    it under sim time, the discrete feed-forward) give the exact reference
    sample at every step: the run equals the offline simulation of the same
    law, and L never rises by more than 1e-8 in a step (offline, with exact
    samples, it rises by at most 2e-10; with the continuous feed-forward by
    up to 6e-7 from the zero-order hold alone).
    """
    duration, rate = 10.0, 100.0
    stamps, ros = lockstep_run(['-p', 'use_sim_time:=true'],
                               ['-p', 'publish_clock:=true', '-p', 'lockstep:=true',
                                '-p', f'duration:={duration}'],
                               ['-p', 'use_sim_time:=true'], int(duration * rate))
    reference_curve = Ellipse()  # the reference publisher's default curve
    origin = tuple(float(c) for c in reference_curve.pose(0.0)[:2])  # error_origin_mode follow
    offline = simulate(make_controller('spatial', error_origin=origin), reference_curve,
                       se2.Pose(0.0, 0.0, 0.0), duration, 1.0 / rate, feedforward='discrete')
    assert np.max(np.abs(ros.x - offline.state.x)) < 1e-6
    assert np.max(np.abs(ros.y - offline.state.y)) < 1e-6
    # L of the run itself: the recorded poses against the reference at their stamps, in
    # the error frame (origin at the first reference sample)
    want = reference_curve.pose(stamps)
    lyapunov = np.array([lyapunov_pose(spatial_error_pose(
        se2.Pose(ros.x[k] - origin[0], ros.y[k] - origin[1], ros.theta[k]),
        se2.Pose(want.x[k] - origin[0], want.y[k] - origin[1], want.theta[k])))
        for k in range(len(stamps))])
    assert np.max(np.diff(lyapunov)) <= 1e-8
