# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Keep DDS on this machine and give this test process a domain of its own.

Every test process claims a free ROS_DOMAIN_ID (1..100) with an exclusive
file lock (:mod:`unicycle_tracking.ros.domain`), so parallel runs (a
developer's and CI's, two pytest sessions) never see each other; discovery
is limited to localhost, over UDP only (no shared memory). Child processes
(the nodes under test) inherit all three.
"""

import os

from unicycle_tracking.ros.domain import isolate


def pytest_configure(config):
    isolate()
    # UDP on loopback only, no shared-memory transport: a node that a test kills (a crash,
    # a forced exit) leaves Fast DDS's shared-memory port locks behind, and every later
    # process then prints an RTPS_TRANSPORT_SHM error line at start -- noise on stderr,
    # where the tests read that a failure is one line
    os.environ.setdefault('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')


def pytest_report_header(config):
    return (f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}")
