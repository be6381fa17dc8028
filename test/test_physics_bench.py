# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The physics test bench (pybullet): deterministic, plausible bases, a closed loop, the node.

Each base is stepped in pybullet's DIRECT mode at a fixed time step, so a run
repeats to the last bit; the constant-command probe gives each base's
realised / commanded ratios; the real-robot loop tracks a lap of its ellipse
on each; ``physics_base`` answers in lockstep over DDS.
"""

import math
from pathlib import Path
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.sim import physics
from unicycle_tracking.core.sim.physics import diff_drive_urdf, PhysicsBase, ROBOTS
from unicycle_tracking.study.physics import measure
import yaml

ROOT = Path(__file__).resolve().parents[1]


def test_the_same_run_gives_the_same_numbers():
    first, second = (measure.probe('husky', duration=3.0) for _ in range(2))
    assert first == second
    runs = [measure.track('diff_drive', 'kanayama', laps=0.2) for _ in range(2)]
    for name in ('truth', 'command', 'scale'):
        assert np.array_equal(np.array(getattr(runs[0], name)), np.array(getattr(runs[1], name)))


@pytest.mark.parametrize('robot, k_v, k_omega', [
    ('husky', (0.85, 1.05), (0.15, 0.9)),  # skid steering: turns by less than commanded
    ('diff_drive', (0.95, 1.05), (0.9, 1.05)),
])
def test_the_probe_gives_ratios_in_a_sane_range(robot, k_v, k_omega):
    result = measure.probe(robot)
    assert k_v[0] < result.k_v < k_v[1], result
    assert k_omega[0] < result.k_omega < k_omega[1], result
    assert result.v == pytest.approx(result.k_v * measure.PROBE_COMMAND[0])


@pytest.mark.parametrize('robot', sorted(ROBOTS))
def test_the_real_robot_loop_completes_a_lap(robot):
    run = measure.track(robot, 'spatial', compensate=True, laps=1.0)
    assert run.t[-1] == pytest.approx(run.period, abs=0.05)
    for name in ('truth', 'odometry', 'command', 'scale'):
        assert np.isfinite(np.array(getattr(run, name))).all(), name
    judged = measure.judge(run, after=0.0)
    assert judged.all_ok
    assert judged.max_position < 1.5  # it stays with the reference, however badly
    limits = measure.REAL_ROBOT_TRACKING
    assert np.abs(run.command.v).max() <= limits['max_linear_speed'] + 1e-9
    assert np.abs(run.command.omega).max() <= limits['max_angular_speed'] + 1e-9
    assert (run.command.v >= 0.0).all()  # allow_reversing: false


def test_the_study_uses_the_real_robot_configuration():
    document = yaml.safe_load((ROOT / 'config' / 'real_robot.yaml').read_text())
    controller = document['tracking_controller']['ros__parameters']
    shared = document['/**']['ros__parameters']
    for name, value in measure.REAL_ROBOT_TRACKING.items():
        assert {**shared, **controller}[name] == value, name
    reference = document['reference_publisher']['ros__parameters']
    assert tuple(reference['semi_axes']) == measure.REAL_ROBOT_ELLIPSE.semi_axes
    assert reference['angular_frequency'] == measure.REAL_ROBOT_ELLIPSE.angular_frequency
    assert reference['start_at_robot']


def turn_rate(robot, heading, **options):
    """Return the mean turn rate over 1-2 s of (v 0.4, Omega 0.3) from ``heading``."""
    with PhysicsBase(robot, initial_pose=Pose(1.0, -2.0, heading), **options) as bench:
        headings = []
        for _ in range(2 * 48):
            bench.set_command(0.4, 0.3)
            bench.step_odometry()
            headings.append(bench.ground_truth()[0].theta)
    headings = np.unwrap(headings)
    return (headings[-1] - headings[47]) / (48 * bench.odometry_period)


def test_body_friction_axes_turn_alike_at_every_heading():
    rates = [turn_rate('husky', heading, body_friction_axes=True, cone_friction=False)
             for heading in (0.0, math.pi / 5)]
    assert rates[0] == pytest.approx(rates[1], rel=0.01)
    assert 0.1 < rates[0] / 0.3 < 0.95  # it still skids


def test_the_base_starts_where_told_and_stops_without_commands():
    start = Pose(1.0, -2.0, 0.5)
    with PhysicsBase('diff_drive', initial_pose=start, cmd_timeout=0.25) as bench:
        pose, twist = bench.ground_truth()
        assert (pose.x, pose.y, pose.theta) == pytest.approx(tuple(start), abs=0.01)
        bench.set_command(0.3, 0.0)
        bench.step(round(1.0 / bench.dt))  # 0.25 s of driving, then the timeout stops it
        moved = math.hypot(bench.ground_truth()[0].x - start.x,
                           bench.ground_truth()[0].y - start.y)
        assert 0.02 < moved < 0.15
        assert bench.command == (0.0, 0.0)
        assert abs(bench.ground_truth()[1].v) < 0.01


def test_wheel_odometry_of_a_skid_steer_base_turns_as_commanded():
    with PhysicsBase('husky', odometry_source='wheels', odom_delay=0.1) as bench:
        for _ in range(3 * 48):
            bench.set_command(0.4, 0.3)
            bench.step_odometry()
        reported, truth = bench.odometry()[0], bench.ground_truth()[0]
    assert reported.theta > 1.5 * truth.theta > 0.0  # the wheels say it turned more


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match='robot'):
        PhysicsBase('racecar')
    with pytest.raises(ValueError, match='odom_rate'):
        PhysicsBase('diff_drive', odom_rate=50.0)  # 240 / 50 is not a whole number
    assert '<robot name="diff_drive">' in diff_drive_urdf()


def test_the_position_range_is_where_float32_and_the_ground_still_hold():
    below = np.nextafter(np.float32(physics.FLOAT32_RANGE), np.float32(0.0))
    assert np.spacing(below) <= 1e-5 < np.spacing(np.float32(physics.FLOAT32_RANGE))
    assert np.spacing(np.float32(9e5)) == 0.0625  # the centimetres
    ground = ET.parse(Path(physics._pybullet()[1].getDataPath()) / physics.GROUND_URDF)
    size = [float(v) for v in ground.find('.//collision/geometry/box').get('size').split()]
    assert size[:2] == [2.0 * physics.GROUND_HALF_SIZE] * 2
    assert physics.MAX_POSITION == 99.0
    assert physics.position_problem(99.0, -99.0) is None
    for x, y in ((99.01, 0.0), (0.0, -9e5), (math.nan, 0.0)):
        assert 'beyond the 99 m' in physics.position_problem(x, y)
    with pytest.raises(ValueError, match='initial_pose: .* beyond the 99 m'):
        PhysicsBase('diff_drive', initial_pose=Pose(9e5, 0.0, 0.0))


@pytest.mark.parametrize('robot', sorted(ROBOTS))
def test_at_the_edge_of_the_range_a_base_drives_as_at_the_origin(robot):
    """Within 3 mm over 4 s: what a start 1 mm away gives too (the contacts' sensitivity)."""
    def drive(x, y):
        with PhysicsBase(robot, initial_pose=Pose(x, y, 0.3)) as bench:
            start = bench.ground_truth()[0]
            for _ in range(4 * 48):
                bench.set_command(0.4, 0.3)
                bench.step_odometry()
            end = bench.ground_truth()[0]
        return end.x - start.x, end.y - start.y
    here, there = drive(0.0, 0.0), drive(-98.5, 98.5)
    assert math.dist(here, there) < 0.003


def test_a_base_that_drives_out_of_the_range_is_said_to():
    with PhysicsBase('diff_drive', initial_pose=Pose(98.8, 0.0, 0.0)) as bench:
        assert bench.range_problem() is None
        for _ in range(2 * 48):
            bench.set_command(0.4, 0.0)
            bench.step_odometry()
            if bench.range_problem() is not None:
                break
        assert bench.ground_truth()[0].x == pytest.approx(99.0, abs=0.01)
        assert bench.range_problem().startswith('the base drove to (99.0')
    # with body_friction_axes pybullet's world moves with the base, which stays at its origin
    with PhysicsBase('diff_drive', initial_pose=Pose(98.8, 0.0, 0.0),
                     body_friction_axes=True) as bench:
        for _ in range(2 * 48):
            bench.set_command(0.4, 0.0)
            bench.step_odometry()
        assert bench.ground_truth()[0].x > 99.1 and bench.range_problem() is None


@pytest.mark.dds
def test_in_real_time_a_machine_too_slow_for_the_physics_rate_stops_it_with_one_line():
    """
    A CPU share of 10 % (the test stops the processes 45 ms of every 50) makes a slow machine.

    The same bench at 10 kHz (this machine steps the diff_drive base at
    about 35 kHz) falls ever further behind and ends with one line and exit
    1; at 240 Hz it keeps up and runs on until stopped.
    """
    from ros_harness import NodeProcess
    common = ('-p', 'robot:=diff_drive')
    with NodeProcess('physics_base', *common, '-p', 'physics_rate_hz:=10000.0',
                     '-p', 'odom_rate_hz:=50.0') as fast, \
            NodeProcess('physics_base', *common) as slow:
        time.sleep(2.0)  # both started, stepping in real time
        deadline = time.monotonic() + 60.0
        try:
            while fast.running() and time.monotonic() < deadline:
                for process in (fast, slow):
                    process.process.send_signal(signal.SIGSTOP)
                time.sleep(0.045)
                for process in (fast, slow):
                    process.process.send_signal(signal.SIGCONT)
                time.sleep(0.005)
        finally:
            for process in (fast, slow):
                process.process.send_signal(signal.SIGCONT)
        assert fast.wait(timeout=30) == 1
        lines = fast.log().strip().splitlines()
        assert slow.running(), slow.log()
        assert slow.stop() == 0, slow.log()
    assert len(lines) == 1 and lines[0].startswith('physics_base: real time lost: '), lines
    assert 'cannot step physics_rate_hz 10000 in real time' in lines[0]


@pytest.mark.parametrize('odom_delay', [0.0, 0.1])
def test_the_node_answers_in_lockstep_over_dds(odom_delay):
    """Odometry odom_delay old is stamped with the time it describes: from 0, every 1/48 s."""
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from ros_harness import Probe
    with Probe() as probe:
        odometry = probe.record(Odometry, 'odom')
        commands = probe.publisher(TwistStamped, 'cmd_vel')
        process = subprocess.Popen(
            [sys.executable, '-m', 'unicycle_tracking.nodes.physics_base', '--ros-args',
             '-p', 'robot:=diff_drive', '-p', 'publish_clock:=true', '-p', 'lockstep:=true',
             '-p', 'stamped_cmd_vel:=true', '-p', 'duration:=0.5', '-p',
             'wait_for_subscribers:=1', '-p', f'odom_delay:={odom_delay}'],
            stderr=subprocess.PIPE, text=True)
        try:
            answered = 0
            while process.poll() is None and answered < 30:
                probe.wait_for(lambda: len(odometry) > answered or process.poll() is not None,
                               30, f'odometry {answered}')
                with probe.lock:
                    if len(odometry) <= answered:
                        break
                    stamp = odometry[answered].header.stamp
                message = TwistStamped()
                message.header.stamp = stamp
                message.header.frame_id = 'base_link'
                message.twist.linear.x = 0.3
                commands.publish(message)
                answered += 1
            assert process.wait(timeout=30) == 0, process.stderr.read()
        finally:
            process.kill()
            process.wait()
        with probe.lock:
            stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in odometry]
            last = odometry[-1].pose.pose.position.x
    steps = np.diff(sorted(set(stamps)))
    assert sorted(set(stamps))[0] == 0.0
    assert steps == pytest.approx(1.0 / 48.0, abs=1e-6)
    assert sorted(set(stamps))[-1] == pytest.approx(0.5, abs=1.0 / 48.0)
    assert 0.05 < last < 0.2  # 0.3 m/s from rest for about half a second


def test_the_lookahead_is_the_reference_publishers():
    from unicycle_tracking.core.sim.simulation import LOOKAHEAD
    from unicycle_tracking.nodes.reference_publisher import ReferenceConfig
    assert LOOKAHEAD == ReferenceConfig().lookahead


# the base's latency and odometry age; the file's base_delay (0.05 s) is right for the second
# and wrong for the others
BASE_DELAYS = [{}, {'odom_delay': 1 / 48, 'cmd_delay': 0.03}, {'cmd_delay': 0.1}]


@pytest.mark.parametrize('law', measure.LAWS)
@pytest.mark.parametrize('delays', BASE_DELAYS, ids=['none', 'as-set', 'cmd-0.1'])
def test_the_goal_holds_on_the_differential_drive_base(law, delays):
    """The issue's goal with the file's one line (compensate_mismatch: true) switched on."""
    run = measure.track('diff_drive', law, compensate=True, laps=3.0, **delays)
    judged = measure.judge(run)
    assert judged.all_ok
    assert judged.rms_position < 0.03 and judged.max_position < 0.06, judged
    assert judged.max_heading < 0.05, judged
    limits = measure.REAL_ROBOT_TRACKING
    assert np.abs(run.command.v).max() <= limits['max_linear_speed'] + 1e-9
    assert np.abs(run.command.omega).max() <= limits['max_angular_speed'] + 1e-9
    estimate = measure.estimate_behaviour(run)
    assert max(estimate.spread_omega, estimate.spread_v) < 0.05, estimate


def test_the_husky_cannot_turn_as_the_ellipse_asks_heading_along_a_world_axis():
    """
    Why the goal is not met on the husky: Bullet's friction directions are the world's axes.

    The ellipse's tightest turns (0.45 rad/s at 0.3 m/s) come heading along x;
    there the husky turns by at most about 0.4 rad/s for the largest command
    the file allows (1.5 rad/s), and by 0.6 of its command at 45 degrees.
    """
    def realised(heading, omega):
        with PhysicsBase('husky', initial_pose=Pose(0.0, 0.0, heading)) as bench:
            headings = []
            for _ in range(24):  # half a second
                bench.set_command(0.3, omega)
                bench.step_odometry()
                headings.append(bench.ground_truth()[0].theta)
        return (headings[-1] - headings[11]) / (12 * bench.odometry_period)
    assert realised(0.0, 1.5) < 0.45
    assert realised(math.pi / 4, 0.3) > 0.5 * 0.3


@pytest.mark.dds
@pytest.mark.parametrize('law, delays', [
    ('spatial', {}), ('kanayama', {}), ('spatial', {'odom_delay': 0.05, 'cmd_delay': 0.05})],
    ids=['spatial', 'kanayama', 'spatial-delayed'])
def test_real_robot_yaml_with_its_one_line_meets_the_goal_over_dds(law, delays, tmp_path):
    """
    The issue's own setup, in lockstep: physics_base (diff_drive) and the package's nodes.

    config/real_robot.yaml with ``compensate_mismatch: true``; for the lockstep
    bench also ``use_sim_time: true`` and no start service (wait_for_start
    false). Judged on ground_truth after the first lap of the reference. With
    ``delays`` the odometry is 50 ms old (stamped so) and commands act 50 ms
    late: the file's base_delay is 0.05 s, half of it.
    """
    from nav_msgs.msg import Odometry
    from ros_harness import CONFIG, NodeProcess, Probe
    text = (CONFIG / 'real_robot.yaml').read_text()
    for old, new in (('compensate_mismatch: false', 'compensate_mismatch: true'),
                     ('use_sim_time: false', 'use_sim_time: true'),
                     ('wait_for_start: true', 'wait_for_start: false'),
                     ('controller: spatial', f'controller: {law}')):
        assert old in text
        text = text.replace(old, new)
    params = tmp_path / 'real_robot.yaml'
    params.write_text(text)
    period = measure.REAL_ROBOT_ELLIPSE.period
    with Probe() as probe:
        truth = probe.record(Odometry, 'ground_truth')
        reference = probe.record(Odometry, 'reference')
        with NodeProcess('physics_base', '-p', 'robot:=diff_drive', '-p', 'publish_clock:=true',
                         '-p', 'lockstep:=true', '-p', 'stamped_cmd_vel:=true',
                         '-p', f'duration:={2.0 * period + 1.0}',
                         *(arg for name, value in delays.items()
                           for arg in ('-p', f'{name}:={value}'))) as base, \
                NodeProcess('reference_publisher', '--params-file', str(params)) as publisher:
            # the clock stands until the controller answers: start it once the reference is out,
            # or the reference would start (at the robot) whenever its publisher got going
            probe.wait_for(lambda: len(truth) > 0 and len(reference) > 0, 60,
                           'the first ground truth and reference')
            with NodeProcess('tracking_controller', '--params-file', str(params)) as tracker:
                assert base.wait(timeout=600) == 0, base.log()
                assert tracker.stop() == 0, tracker.log()
            assert publisher.stop() == 0, publisher.log()
        with probe.lock:
            truth_stamps, robot = poses_of(truth)
            reference_stamps, wanted = poses_of(reference)
    moving = np.hypot(wanted.x - wanted.x[0], wanted.y - wanted.y[0]) > 1e-6
    start = reference_stamps[np.argmax(moving)]
    keep = (truth_stamps >= start + period) & (truth_stamps <= reference_stamps[-1])
    assert keep.sum() > 0.9 * period * 48, (start, truth_stamps[-1])  # most of a lap judged
    t = truth_stamps[keep]
    x, y = (np.interp(t, reference_stamps, values) for values in (wanted.x, wanted.y))
    theta = np.interp(t, reference_stamps, np.unwrap(wanted.theta))
    position = np.hypot(robot.x[keep] - x, robot.y[keep] - y)
    heading = np.abs((robot.theta[keep] - theta + math.pi) % (2.0 * math.pi) - math.pi)
    assert np.sqrt(np.mean(position ** 2)) < 0.03 and position.max() < 0.06, law
    assert heading.max() < 0.05, law


def poses_of(messages):
    """Return (stamps, poses) of Odometry messages, one per stamp, in stamp order."""
    from unicycle_tracking.core.geometry import se2
    by_stamp = {m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec: m for m in messages}
    stamps = np.array(sorted(by_stamp))
    pose = [by_stamp[s].pose.pose for s in stamps]
    return stamps, Pose(np.array([p.position.x for p in pose]),
                        np.array([p.position.y for p in pose]),
                        np.array([se2.yaw_from_quaternion(p.orientation.x, p.orientation.y,
                                                          p.orientation.z, p.orientation.w)
                                  for p in pose]))
