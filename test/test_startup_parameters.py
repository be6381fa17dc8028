# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Bad parameter files and values: exit 2 with one line naming the parameter.

The line says the parameter, the value given and what is allowed; nothing
else is printed (no traceback).
"""

import subprocess

import pytest
from ros_harness import CONFIG, executable, NodeProcess, Probe

CASES = [
    # (executable, parameter file text or None, -p overrides, expected line)
    ('tracking_controller', None, ['controller:=pid'],
     "parameter 'controller': got 'pid', allowed: kanayama, panteley, ramsete, spatial"),
    ('tracking_controller', 'tracking_controller:\n  ros__parameters:\n    kanayama.k_x: -2.0\n',
     [], "parameter 'kanayama.k_x': got -2.0, allowed: a number in (0, 100]"),
    ('tracking_controller', 'tracking_controller:\n  ros__parameters:\n    spatial.k_v: fast\n',
     [], "parameter 'spatial.k_v': got 'fast', allowed: a number in (0, 100]"),
    ('tracking_controller', None, ['odom_timeout:=.nan'],
     "parameter 'odom_timeout': got nan, allowed: a number in (0, 5]"),
    ('tracking_controller', None, ['rate_hz:=1e9'],
     "parameter 'rate_hz': got 1000000000.0, allowed: a number in [0, 1000]"),
    ('tracking_controller', None, ['spatial.k_omega:=1e300'],
     "parameter 'spatial.k_omega': got 1e+300, allowed: a number in (0, 100]"),
    ('tracking_controller', None, ['error_origin:=[1.0]'],
     "parameter 'error_origin': got [1.0], allowed: an array of 2 numbers in [-1e+06, 1e+06]"),
    ('tracking_controller', None, ['stamped_cmd_vel:=1'],
     "parameter 'stamped_cmd_vel': got 1, allowed: true or false"),
    ('unicycle_simulator', None, ['initial_pose:=[0.0, 1.0]'],
     "parameter 'initial_pose': got [0.0, 1.0], allowed: an array of 3 numbers in "
     '[-1e+06, 1e+06]'),
    ('unicycle_simulator', None, ['rate_hz:=-100.0'],
     "parameter 'rate_hz': got -100.0, allowed: a number in (0, 2000]"),
    ('unicycle_simulator', None, ['cmd_timeout:=1e9'],
     "parameter 'cmd_timeout': got 1000000000.0, allowed: a number in (0, 10]"),
    ('recorder', None, ['chunk_size:=0'],
     "parameter 'chunk_size': got 0, allowed: an integer in [1024, 1073741824]"),
    ('reference_publisher', None, ['rate_hz:=1e9'],
     "parameter 'rate_hz': got 1000000000.0, allowed: a number in (0, 1000]"),
    ('unicycle_simulator', None, ['lockstep:=true'],
     "parameter 'lockstep': got True, allowed: only with publish_clock: true"),
    ('reference_publisher', None, ['trajectory:=spiral'],
     "parameter 'trajectory': got 'spiral', allowed: ellipse, circle, figure_eight, file, "
     'waypoints, bag, path'),
    ('reference_publisher', None, ['semi_axes:=[3.0, .inf]'],
     "parameter 'semi_axes': got [3.0, inf], allowed: an array of 2 numbers in (0, 10000]"),
    ('tracking_controller', None, ['max_linear_acceleration:=0.0'],
     "parameter 'max_linear_acceleration': got 0.0, allowed: NaN (off) or a number in "
     '[0.1, 1000]'),
    ('tracking_controller', None, ['max_linear_deceleration:=1e-6'],  # no wheeled robot
     "parameter 'max_linear_deceleration': got 1e-06, allowed: NaN (off) or a number in "
     '[0.1, 1000]'),
    ('reference_publisher', None, ['direction:=0'],
     "parameter 'direction': got 0, allowed: 1 (anticlockwise) or -1 (clockwise)"),
    ('tracking_controller', None, ['compensate_mismatch:=true', 'base_delay:=1.0'],
     "parameters 'mismatch_integral_gain' x 'base_delay': got 1 x 1 s = 1, allowed: at most "
     '1/e = 0.368 (above it the integral action oscillates against the delay): lower the gain'),
    ('fleet_simulator', None, ['robots:=0'],
     "parameter 'robots': got 0, allowed: an integer in [1, 500]"),
    ('fleet', None, ['odometry_phases:=0'],  # a parameter of the fleet's simulator node
     "parameter 'odometry_phases': got 0, allowed: an integer in [1, 100]"),
    ('physics_base', None, ['initial_pose:=[900000.0, 0.0, 0.0]'],  # float32: 6 cm steps there
     "parameter 'initial_pose': got [900000.0, 0.0, 0.0], allowed: an array of 3 numbers "
     '[x, y, theta], |x| and |y| at most 99 m (the ground ends at 100 m), |theta| at most '
     '1e+06'),
]


@pytest.mark.parametrize('name, file_text, overrides, expected', CASES,
                         ids=[f'{c[0]}-{c[3].split(chr(39))[1]}' for c in CASES])
def test_bad_parameter_exits_with_one_clear_line(tmp_path, name, file_text, overrides, expected):
    args = []
    if file_text is not None:
        path = tmp_path / 'params.yaml'
        path.write_text(file_text)
        args += ['--params-file', str(path)]
    for override in overrides:
        args += ['-p', override]
    with NodeProcess(name, *args) as process:
        assert process.wait(timeout=30) == 2
        lines = process.log().strip().splitlines()
    assert lines == [f'{name}: {expected}']


@pytest.mark.parametrize('path', sorted(CONFIG.glob('*.yaml')), ids=lambda p: p.name)
def test_shipped_parameter_files_start_cleanly(path):
    with Probe() as probe, NodeProcess('tracking_controller', '--params-file',
                                       str(path)) as process:
        # configured with the file: its cmd_vel publisher is in the graph
        probe.wait_for(lambda: probe.node.count_publishers('/cmd_vel') > 0 or
                       not process.running(), 60, 'the configured controller')
        assert process.running(), process.log()
        assert process.stop() == 0, process.log()


def test_help_lists_parameters():
    out = subprocess.run([executable('tracking_controller'), '--help'], capture_output=True,
                         text=True, timeout=30)
    assert out.returncode == 0
    assert 'kanayama.k_theta (default 2.0, live)' in out.stdout
    assert 'usage: ros2 run unicycle_tracking tracking_controller' in out.stdout


def test_the_fleet_help_lists_its_simulator_parameters_too():
    out = subprocess.run([executable('fleet'), '--help'], capture_output=True, text=True,
                         timeout=30)
    assert out.returncode == 0
    assert 'simulate (default True)' in out.stdout
    assert 'odometry_phases (default 1)' in out.stdout
