# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
ros.runner: a process whose executor is never idle still ends on SIGINT, with exit 0.

The runner spins in slices; a signal completes the slice's future, so the
spin returns although there is always another callback ready (an
overloaded fleet ignored Ctrl-C before it did).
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
from unicycle_tracking.ros.runner import ManagedNode, run


class Busy(ManagedNode):
    """Never idle: every tick takes longer than the period."""

    def __init__(self):
        super().__init__('busy_node')
        self.create_timer(0.0005, lambda: time.sleep(0.001))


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
