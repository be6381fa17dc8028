# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The fleet executable: N robots' stacks and their simulator in one process, over DDS.

It speaks the separate executables' topics under each robot's namespace; the
robots converge (read from each controller's /diagnostics, the controllers'
own report); on SIGINT every robot gets a zero command and the process
exits 0.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
import pytest
from ros_harness import NodeProcess, Probe

from unicycle_tracking.ros.conversions import read_twist

pytestmark = pytest.mark.dds

ROBOTS = 3


def test_a_fleet_in_one_process_tracks_and_stops_every_robot():
    with Probe() as probe:
        diagnostics = probe.record(DiagnosticArray, '/diagnostics')
        commands = {i: probe.record(Twist, f'/robot{i}/cmd_vel') for i in range(ROBOTS)}
        references = probe.record(Odometry, '/robot1/reference')
        with NodeProcess('fleet', '-p', f'robots:={ROBOTS}', '-p', 'controller:=kanayama') \
                as fleet:
            def converged():
                with probe.lock:
                    latest = {}
                    for array in diagnostics:
                        for status in array.status:
                            latest[status.name] = status
                names = [f'/robot{i}/tracking_controller: tracking' for i in range(ROBOTS)]
                return all(
                    name in latest and latest[name].level == DiagnosticStatus.OK
                    and float({kv.key: kv.value for kv in latest[name].values}[
                        'position error (m)']) < 0.05 for name in names)
            probe.wait_for(converged, 60, 'every robot tracking within 5 cm')
            assert references  # the reference publishers speak the separate node's topics
            counts = {i: len(c) for i, c in commands.items()}
            assert fleet.stop() == 0, fleet.log()
            probe.wait_for(lambda: all(len(commands[i]) > counts[i] for i in commands), 5,
                           'the last commands')
            for i in commands:
                assert read_twist(commands[i][-1]) == (0.0, 0.0), i
