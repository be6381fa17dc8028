# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
ros.runner: a process whose executor is never idle still ends on SIGINT, with exit 0.

The runner spins in slices of 50 ms, and a signal also completes the
slice's future; this checks the outcome with both executors for a node
that always has another message waiting (an overloaded fleet).
"""

import signal
import subprocess
import sys

import pytest
from ros_harness import Probe

pytestmark = pytest.mark.dds

BUSY = '''
import sys
import time
from std_msgs.msg import Empty
from unicycle_tracking.ros.runner import ManagedNode, run


class Busy(ManagedNode):
    """Never idle: it sends itself five times the messages it can take (an overloaded fleet)."""

    def __init__(self):
        super().__init__('busy_node')
        publisher = self.create_publisher(Empty, 'flood', 1000)
        self.create_subscription(Empty, 'flood', lambda _: time.sleep(0.0001), 1000)
        self.create_timer(0.001, lambda: [publisher.publish(Empty()) for _ in range(50)])


sys.exit(run('busy', Busy, 'busy', (), sys.argv, executor=sys.argv[1]))
'''


@pytest.mark.parametrize('executor', ['events', 'single_threaded'])
def test_a_never_idle_process_ends_on_sigint(executor):
    with Probe() as probe:
        process = subprocess.Popen([sys.executable, '-c', BUSY, executor],
                                   stderr=subprocess.PIPE, text=True)
        try:
            probe.wait_for(lambda: 'busy_node' in probe.node.get_node_names(), 30,
                           'the busy node in the graph')
            process.send_signal(signal.SIGINT)
            assert process.wait(timeout=10) == 0, process.stderr.read()
        finally:
            process.kill()
            process.wait()
