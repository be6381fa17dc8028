# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Two namespaced robots in one domain, each tracking its own reference.

``-r __ns:=/robotN`` moves every (relative) topic of a stack under its
namespace. Both run in real time (one /clock could not serve two lockstep
simulators); each must converge onto its own ellipse, never the other's.
"""

import math

from nav_msgs.msg import Odometry
import numpy as np
import pytest
from ros_harness import NodeProcess, Probe

from unicycle_tracking.core.loop.reference_buffer import ReferenceBuffer
from unicycle_tracking.core.trajectory.references import Ellipse
from unicycle_tracking.ros.conversions import read_odometry, read_reference, to_seconds

pytestmark = pytest.mark.dds

ROBOTS = {'robot1': (0.0, 0.0), 'robot2': (20.0, -5.0)}
RUN_SECONDS = 10.0


def stack(namespace, origin):
    start = Ellipse(origin=origin).pose(0.0)
    initial = f'[{float(start.x) + 0.5}, {float(start.y) - 0.3}, {float(start.theta) + 0.3}]'
    ns = ['-r', f'__ns:=/{namespace}']
    return [NodeProcess('reference_publisher', *ns, '-p', f'origin:=[{origin[0]}, {origin[1]}]'),
            NodeProcess('unicycle_simulator', *ns, '-p', f'initial_pose:={initial}'),
            NodeProcess('tracking_controller', *ns, '-p', 'controller:=kanayama')]


def test_two_namespaced_robots_track_their_own_references():
    with Probe() as probe:
        odometry = {ns: probe.record(Odometry, f'/{ns}/odom') for ns in ROBOTS}
        references = {ns: probe.record(Odometry, f'/{ns}/reference') for ns in ROBOTS}
        processes = [p for ns, origin in ROBOTS.items() for p in stack(ns, origin)]

        def tracked_long_enough():
            for ns in ROBOTS:
                with probe.lock:
                    if not (references[ns] and odometry[ns]):
                        return False
                    span = (to_seconds(odometry[ns][-1].header.stamp)
                            - to_seconds(references[ns][0].header.stamp))
                if span < RUN_SECONDS:
                    return False
            return True
        try:
            probe.wait_for(tracked_long_enough, 60 + RUN_SECONDS,
                           f'{RUN_SECONDS:g} s of tracking by both robots')
            for process in processes:
                assert process.process.poll() is None, process.log()
            # what was heard while both stacks ran: the stops go one process after the other,
            # and a robot whose reference publisher has stopped is held, not tracking
            with probe.lock:
                odometry = {ns: list(msgs) for ns, msgs in odometry.items()}
                references = {ns: list(msgs) for ns, msgs in references.items()}
        finally:
            codes = [p.stop() for p in processes]
        assert codes == [0] * len(processes)
    for ns, origin in ROBOTS.items():
        buffer = ReferenceBuffer(horizon=math.inf)
        for msg in references[ns]:
            buffer.add(read_reference(msg, 'odom'))
        assert len(buffer) > 100, ns
        # judged where the reference was heard: odometry newer than the last reference
        # heard (its publisher late on a loaded machine) has nothing to compare with yet
        heard = buffer.latest.t
        tail = [read_odometry(m, 'odom', 'base_link') for m in odometry[ns]]
        tail = [(t, pose) for t, pose, _ in tail if t <= heard]
        tail = [(t, pose) for t, pose in tail if t > tail[-1][0] - 1.0]
        errors = [math.hypot(p.x - buffer.at(t).pose.x, p.y - buffer.at(t).pose.y)
                  for t, p in tail]
        assert max(errors) < 0.1, f'{ns} did not converge: {max(errors):.3f} m'
        centre = np.mean([[p.x, p.y] for _, p in tail], axis=0)
        assert np.hypot(*(centre - origin)) < 6.0, f'{ns} is not around its own ellipse'
