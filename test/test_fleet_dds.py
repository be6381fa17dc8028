# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The fleet executable: N robots' stacks and their simulator in one process, over DDS.

It speaks the separate executables' topics under each robot's namespace; the
robots converge (read from each controller's /diagnostics, the controllers'
own report); the fleet simulator's cycle count on /diagnostics adds up (every
odometry sent is answered, unanswered, or the one still open per robot); on
SIGINT every robot gets a zero command and the process exits 0. With
TwistStamped and with Twist. Unobserved, the robots' messages go from node to
node inside the process (``use_intra_process_comms``); a subscriber from
outside gets them on DDS from then on.
"""

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
import pytest
from ros_harness import NodeProcess, Probe

from unicycle_tracking.ros.conversions import read_twist

pytestmark = pytest.mark.dds

ROBOTS = 3


class Diagnostics:
    """The latest status of every name on /diagnostics, as the probe received them."""

    def __init__(self, probe):
        self.probe = probe
        self.arrays = probe.record(DiagnosticArray, '/diagnostics')

    def latest(self):
        with self.probe.lock:
            return {status.name: {kv.key: kv.value for kv in status.values} | {
                'level': status.level} for array in self.arrays for status in array.status}

    def wait_converged(self, robots):
        names = [f'/robot{i}/tracking_controller: tracking' for i in range(robots)]

        def converged():
            statuses = self.latest()
            return all(name in statuses and statuses[name]['level'] == DiagnosticStatus.OK
                       and float(statuses[name]['position error (m)']) < 0.05
                       for name in names)
        self.probe.wait_for(converged, 60, 'every robot tracking within 5 cm')

    def assert_cycles_add_up(self, robots):
        """Every odometry is answered, unanswered, or the one still open per robot."""
        name = '/fleet_simulator: cycles'
        # its own report, once a second: the controllers may have converged before the first
        self.probe.wait_for(lambda: name in self.latest(), 10, "the fleet simulator's cycles")
        cycles = self.latest()[name]
        sent, answered, unanswered = (int(cycles[key]) for key in (
            'odometry sent', 'answered in cycle', 'unanswered'))
        assert cycles['namespaces'] == f'robot0 ... robot{robots - 1}'
        assert answered > 0
        assert 0 <= sent - answered - unanswered <= robots


@pytest.mark.parametrize('stamped', [True, False])
def test_a_fleet_in_one_process_tracks_and_stops_every_robot(stamped):
    command_type = TwistStamped if stamped else Twist
    with Probe() as probe:
        diagnostics = Diagnostics(probe)
        commands = {i: probe.record(command_type, f'/robot{i}/cmd_vel') for i in range(ROBOTS)}
        references = probe.record(Odometry, '/robot1/reference')
        with NodeProcess('fleet', '-p', f'robots:={ROBOTS}', '-p', 'controller:=kanayama',
                         '-p', f'stamped_cmd_vel:={str(stamped).lower()}') as fleet:
            diagnostics.wait_converged(ROBOTS)
            assert references  # the reference publishers speak the separate node's topics
            diagnostics.assert_cycles_add_up(ROBOTS)
            counts = {i: len(c) for i, c in commands.items()}
            assert fleet.stop() == 0, fleet.log()
            probe.wait_for(lambda: all(len(commands[i]) > counts[i] for i in commands), 5,
                           'the last commands')
            for i in commands:
                last = commands[i][-1]
                assert read_twist(last.twist if stamped else last) == (0.0, 0.0), i


def test_unobserved_robots_talk_in_process_and_an_outside_subscriber_then_hears_them():
    with Probe() as probe:
        diagnostics = Diagnostics(probe)
        with NodeProcess('fleet', '-p', f'robots:={ROBOTS}', '-p', 'controller:=kanayama',
                         '-p', 'stamped_cmd_vel:=true') as fleet:
            diagnostics.wait_converged(ROBOTS)  # nobody outside subscribes to a robot's topic
            heard = {topic: probe.record(msg_type, f'/robot0/{topic}') for topic, msg_type in (
                ('odom', Odometry), ('reference', Odometry), ('cmd_vel', TwistStamped))}
            probe.wait_for(lambda: all(len(messages) >= 50 for messages in heard.values()), 20,
                           "robot0's odometry, reference and commands, heard from outside")
            with probe.lock:
                odometry = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                            for m in heard['odom']}
                answered = [m for m in heard['cmd_vel'][5:]
                            if m.header.stamp.sec * 10**9 + m.header.stamp.nanosec in odometry]
            assert answered  # the commands it hears answer the odometry it hears
            diagnostics.wait_converged(ROBOTS)
            diagnostics.assert_cycles_add_up(ROBOTS)
            assert fleet.stop() == 0, fleet.log()


def test_a_fleet_drives_a_fleet_simulator_in_a_process_of_its_own():
    """The stand-in for N bases beside a fleet without its own simulation; bad commands."""
    with Probe() as probe:
        diagnostics = Diagnostics(probe)
        with NodeProcess('fleet_simulator', '-p', f'robots:={ROBOTS}') as simulator, \
                NodeProcess('fleet', '-p', f'robots:={ROBOTS}', '-p', 'controller:=kanayama',
                            '-p', 'simulate:=false') as fleet:
            diagnostics.wait_converged(ROBOTS)
            diagnostics.assert_cycles_add_up(ROBOTS)
            odometry = probe.record(Odometry, '/robot0/odom')
            bad = probe.publisher(Twist, '/robot0/cmd_vel')
            probe.wait_for(lambda: bad.get_subscription_count() > 0 and odometry, 10,
                           'the simulator')
            nan = Twist()
            nan.linear.x = math.nan
            bad.publish(nan)
            count = len(odometry)
            # taken, a NaN speed would make the pose NaN from the next step on, for good
            probe.wait_for(lambda: len(odometry) > count + 50, 10, '0.5 s more of odometry')
            with probe.lock:
                positions = [(m.pose.pose.position.x, m.pose.pose.position.y)
                             for m in odometry[count:]]
            assert all(math.isfinite(x) and math.isfinite(y) for x, y in positions)
            assert 'dropped cmd_vel: non-finite twist' in simulator.log()
            assert fleet.stop() == 0, fleet.log()
            assert simulator.stop() == 0, simulator.log()


def test_two_fleet_processes_share_the_robots_under_names_of_their_own():
    """first_robot splits the robots; node-targeted remaps keep every node name unique."""
    halves = [('a', 0), ('b', 2)]
    with Probe() as probe:
        diagnostics = Diagnostics(probe)
        fleets = [NodeProcess('fleet', '-p', 'robots:=2', '-p', f'first_robot:={first}',
                              '-p', 'controller:=kanayama', '-p', 'stamped_cmd_vel:=true',
                              '-r', f'fleet:__node:=fleet_{tag}',
                              '-r', f'fleet_simulator:__node:=fleet_simulator_{tag}')
                  for tag, first in halves]
        try:
            own = {f'/{node}_{tag}' for tag, _ in halves for node in ('fleet', 'fleet_simulator')}

            def names():  # the fleets' and the simulators' (not this test's own probe)
                return [f'{ns.rstrip("/")}/{name}'
                        for name, ns in probe.node.get_node_names_and_namespaces()
                        if (name, ns) != ('probe', '/')]
            probe.wait_for(lambda: own <= set(names()), 20, 'both fleets in the graph')
            diagnostics.wait_converged(4)
            # a participant seen twice while discovery settles (a loaded machine), or one of an
            # earlier test whose goodbye was lost, lists its nodes twice until Fast DDS drops it
            # at the end of its lease (20 s by default, announced every 3 s); a name taken
            # twice stays. The probe's own name is left out: a fresh-clone run listed '/probe'
            # twice for longer than that (the probes of earlier tests in this process share
            # the name; why one stayed listed was not found)
            try:
                probe.wait_for(lambda: len(names()) == len(set(names())), 20 + 3 + 2,
                               'each name once')
            except AssertionError:
                graph = names()
                raise AssertionError(
                    f'named twice: {sorted({n for n in graph if graph.count(n) > 1})}') from None
            graph = names()
            assert '/fleet' not in graph and '/fleet_simulator' not in graph
            reports = [f'/fleet_simulator_{tag}: cycles' for tag, _ in halves]

            def reported():
                statuses = diagnostics.latest()
                return all(int(statuses.get(name, {}).get('answered in cycle', 0)) > 0
                           for name in reports)
            probe.wait_for(reported, 10, 'answered cycles reported by both simulators')
            statuses = diagnostics.latest()
            for (tag, first), name in zip(halves, reports):
                assert statuses[name]['namespaces'] == f'robot{first} ... robot{first + 1}'
        finally:
            codes = [fleet.stop() for fleet in fleets]
        assert codes == [0, 0], [fleet.log() for fleet in fleets]
