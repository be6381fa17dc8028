# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Hostile trajectory inputs: one line and an exit code, a bounded time, never a traceback.

The core's readers refuse them with one ValueError line (tested here without
ROS); the reference publisher, started on them, exits 2 with that line. A
stop signal ends a start-up that is still reading a huge file within the
runner's deadline.
"""

import signal
import time

import numpy as np
import pytest
from ros_harness import NodeProcess, ROOT

from unicycle_tracking.core.trajectory.path_timing import load_waypoints, MotionLimits
from unicycle_tracking.core.trajectory.timeline import check_plausible, PlanTiming
from unicycle_tracking.ros.runner import EXIT_DEADLINE

BAG = ROOT / 'bags' / 'runs' / 'origin_3_3_spatial' / 'bag'


def test_a_yaml_file_nested_100000_deep_is_one_line(tmp_path):
    path = tmp_path / 'deep.yaml'
    path.write_text('[' * 100_000 + ']' * 100_000)
    with pytest.raises(ValueError, match='nested too deeply'):
        load_waypoints(path)


def test_yaml_booleans_are_not_coordinates(tmp_path):
    path = tmp_path / 'bools.yaml'
    path.write_text('- [true, false]\n- [1.0, 2.0]\n')
    with pytest.raises(ValueError, match='true is not a number'):
        load_waypoints(path)


def test_waypoints_beyond_the_plausible_range_are_refused_as_the_controller_would():
    points = load_waypoints_from([[1e7, 0.0], [1e7 + 1.0, 0.0]])
    for mode in ('stop', 'smooth'):
        with pytest.raises(ValueError, match='beyond'):
            check_plausible(PlanTiming(MotionLimits(0.5, 0.5, 1.0, 1.0), mode=mode)
                            .timed(points))


def load_waypoints_from(rows):
    from unicycle_tracking.core.trajectory.path_timing import Waypoints
    return Waypoints(np.asarray(rows, dtype=float))


def exits_with_one_line(*args):
    with NodeProcess('reference_publisher', *args) as process:
        code = process.wait(timeout=60)
        lines = process.log().strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in lines[0], lines
    return code, lines[0]


def test_the_publisher_refuses_a_deep_file_with_one_line(tmp_path):
    path = tmp_path / 'deep.yaml'
    path.write_text('[' * 100_000 + ']' * 100_000)
    code, line = exits_with_one_line('-p', 'trajectory:=waypoints',
                                     '-p', f'trajectory_file:={path}')
    assert code == 2 and 'nested too deeply' in line


@pytest.mark.parametrize('topic', ['/cmd_vel', '/clock', '/reference_path'])
def test_a_bag_topic_of_another_type_is_one_line(topic):
    code, line = exits_with_one_line('-p', 'trajectory:=bag', '-p', f'trajectory_file:={BAG}',
                                     '-p', f'bag_topic:={topic}')
    assert code == 2 and f'topic {topic} is ' in line and 'not nav_msgs/msg/Odometry' in line


def test_a_stop_signal_ends_a_start_up_reading_a_million_rows(tmp_path):
    n = 1_000_000
    rows = np.column_stack((np.arange(n) * 0.1, np.where(np.arange(n) % 2 == 0, 0.0, 0.1)))
    path = tmp_path / 'zigzag.csv'
    np.savetxt(path, rows, delimiter=',', fmt='%.3f')
    with NodeProcess('reference_publisher', '-p', 'trajectory:=waypoints',
                     '-p', f'trajectory_file:={path}', '-p', 'path_timing:=stop') as process:
        time.sleep(1.0)  # the signal comes while the file is being read: no condition to wait on
        sent = time.monotonic()
        process.process.send_signal(signal.SIGINT)
        process.wait(timeout=EXIT_DEADLINE + 10.0)
        assert time.monotonic() - sent < EXIT_DEADLINE + 2.0, process.log()
