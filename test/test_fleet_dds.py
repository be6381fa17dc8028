# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The fleet executable: N robots' stacks and their simulator in one process, over DDS.

It speaks the separate executables' topics under each robot's namespace; the
robots converge (read from each controller's /diagnostics, the controllers'
own report); the fleet simulator's cycle count on /diagnostics adds up (every
odometry sent is answered, unanswered, or the one still open per robot); on
SIGINT every robot gets a zero command and the process exits 0. With
TwistStamped and with Twist.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
import pytest
from ros_harness import NodeProcess, Probe

from unicycle_tracking.ros.conversions import read_twist

pytestmark = pytest.mark.dds

ROBOTS = 3


@pytest.mark.parametrize('stamped', [True, False])
def test_a_fleet_in_one_process_tracks_and_stops_every_robot(stamped):
    command_type = TwistStamped if stamped else Twist
    with Probe() as probe:
        diagnostics = probe.record(DiagnosticArray, '/diagnostics')
        commands = {i: probe.record(command_type, f'/robot{i}/cmd_vel') for i in range(ROBOTS)}
        references = probe.record(Odometry, '/robot1/reference')
        with NodeProcess('fleet', '-p', f'robots:={ROBOTS}', '-p', 'controller:=kanayama',
                         '-p', f'stamped_cmd_vel:={str(stamped).lower()}') as fleet:
            def latest():
                with probe.lock:
                    return {status.name: {kv.key: kv.value for kv in status.values} | {
                        'level': status.level} for array in diagnostics
                        for status in array.status}

            def converged():
                names = [f'/robot{i}/tracking_controller: tracking' for i in range(ROBOTS)]
                statuses = latest()
                return all(name in statuses and statuses[name]['level'] == DiagnosticStatus.OK
                           and float(statuses[name]['position error (m)']) < 0.05
                           for name in names)
            probe.wait_for(converged, 60, 'every robot tracking within 5 cm')
            assert references  # the reference publishers speak the separate node's topics
            cycles = latest()['/fleet_simulator: cycles']
            sent, answered, unanswered = (int(cycles[key]) for key in (
                'odometry sent', 'answered in cycle', 'unanswered'))
            assert cycles['namespaces'] == f'robot0 ... robot{ROBOTS - 1}'
            assert answered > 0
            assert 0 <= sent - answered - unanswered <= ROBOTS  # at most one open cycle each
            counts = {i: len(c) for i, c in commands.items()}
            assert fleet.stop() == 0, fleet.log()
            probe.wait_for(lambda: all(len(commands[i]) > counts[i] for i in commands), 5,
                           'the last commands')
            for i in commands:
                last = commands[i][-1]
                assert read_twist(last.twist if stamped else last) == (0.0, 0.0), i
