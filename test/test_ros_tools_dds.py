# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The package under the ROS tools its users run, for real: bond, ros2 launch, ros2 lifecycle/param.

* a manager-side bond (bondpy, as Nav2's lifecycle_manager keeps one per
  node, default bond_timeout 4 s) forms with an active path_follower, whose
  heartbeats stop when the process is killed;
* ``ros2 launch`` of both launch files brings the lifecycle nodes up
  (autostart) or leaves them for a manager (autostart:=false), in a namespace;
  Ctrl-C ends it;
* ``ros2 lifecycle set`` and ``ros2 param set`` act on the running nodes.
"""

import signal
import subprocess
import time

from bondpy.bondpy import Bond
from lifecycle_msgs.msg import State
import pytest
from rclpy.duration import Duration
from ros_harness import NodeProcess, Probe
from test_lifecycle_dds import state

pytestmark = pytest.mark.dds


def test_a_lifecycle_manager_bond_forms_and_the_heartbeat_stops_when_the_follower_dies():
    """
    The bond forms; once the process is killed its heartbeats stop.

    A manager declares the bond broken when no heartbeat came for its
    bond_timeout (4 s): here the probe counts the follower's heartbeats on
    /bond (10 a second while alive) and, after the kill, sees none for the
    bond timeout and a second (an absence is only seen over an interval).
    bondpy's own manager side, in the probe's process, did not report the
    break within 30 s here (its timers in a background executor; NOTES).
    """
    from bond.msg import Status
    with Probe() as probe, NodeProcess('path_follower') as follower:
        probe.wait_for(lambda: reached(probe, 'path_follower'), 60, 'path_follower active')
        statuses = probe.record(Status, 'bond')
        bond = Bond(probe.node, 'bond', 'path_follower')
        bond.set_heartbeat_timeout(4.0)  # the manager's default bond_timeout
        bond.start()
        assert bond.wait_until_formed(Duration(seconds=30.0)), 'no bond with path_follower'

        def beats(instance):
            with probe.lock:
                return [m for m in statuses if m.instance_id == instance]

        def theirs():
            with probe.lock:
                return {m.instance_id for m in statuses} - {bond.instance_id}
        # the bond's own subscription may have the follower's status before the recorder does
        probe.wait_for(lambda: theirs(), 30, "the follower's status on bond")
        (follower_id,) = theirs()
        probe.wait_for(lambda: len(beats(follower_id)) > 20, 30, 'heartbeats at 10 Hz')
        follower.process.kill()  # a crash: no goodbye on the bond
        follower.process.wait()
        dead, killed = len(beats(follower_id)), time.monotonic()
        # an absence is seen only over an interval: the bond_timeout, 4 s, plus one
        probe.wait_for(lambda: time.monotonic() > killed + 5.0, 10, 'the bond timeout')
        assert len(beats(follower_id)) <= dead + 1  # at most one in flight at the kill
        bond.shutdown()


def ros2(*args, timeout=60.0):
    """
    Run the ros2 command line; return (exit code, output).

    A new ros2 process discovers the graph afresh; on a loaded machine it may
    not see the node yet ('Node not found', 'Node ... not found'): asked again
    until it does, within ``timeout``.
    """
    deadline = time.monotonic() + timeout
    while True:
        done = subprocess.run(['ros2', *args], capture_output=True, text=True, timeout=timeout)
        out = done.stdout + done.stderr
        if 'not found' not in out or time.monotonic() > deadline:
            return done.returncode, out


def reached(probe, node, wanted=State.PRIMARY_STATE_ACTIVE):
    """Return True once ``node`` answers get_state with ``wanted`` (False while it cannot)."""
    try:
        return state(probe, node) == wanted
    except AssertionError:  # its services are not matched yet
        return False


class Launch:
    """``ros2 launch unicycle_tracking <file> <arguments>`` as a child process."""

    def __init__(self, *args):
        self.process = subprocess.Popen(['ros2', 'launch', 'unicycle_tracking', *args],
                                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                        text=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()

    def stop(self, timeout=30.0):
        """Ctrl-C; return the exit code and the output."""
        self.process.send_signal(signal.SIGINT)
        out, _ = self.process.communicate(timeout=timeout)
        return self.process.returncode, out


def test_ros2_launch_starts_the_lifecycle_nodes_in_a_namespace_and_ros2_cli_drives_them():
    with Probe() as probe, Launch('tracking.launch.py', 'namespace:=robot1',
                                  'log_level:=warn') as launch:
        node = 'robot1/tracking_controller'
        probe.wait_for(lambda: reached(probe, node), 60, 'the launched controller active')
        assert state(probe, 'robot1/reference_publisher') == State.PRIMARY_STATE_ACTIVE
        code, out = ros2('param', 'set', '/robot1/tracking_controller', 'max_linear_speed', '0.3')
        assert code == 0 and 'Set parameter successful' in out, out
        code, out = ros2('param', 'set', '/robot1/tracking_controller', 'max_linear_speed', '-1')
        assert 'Setting parameter failed' in out and 'allowed' in out, out
        code, out = ros2('lifecycle', 'set', '/robot1/tracking_controller', 'deactivate')
        assert code == 0 and 'successful' in out, out
        assert state(probe, node) == State.PRIMARY_STATE_INACTIVE
        code, _ = launch.stop()
        assert code == 0


def test_under_a_lifecycle_manager_the_follower_launches_unconfigured():
    with Probe() as probe, Launch('path_follower.launch.py', 'autostart:=false') as launch:
        probe.wait_for(lambda: reached(probe, 'path_follower', State.PRIMARY_STATE_UNCONFIGURED),
                       60, 'path_follower waiting')
        code, out = ros2('lifecycle', 'set', '/path_follower', 'configure')
        assert code == 0 and 'successful' in out, out
        code, out = ros2('lifecycle', 'set', '/path_follower', 'activate')
        assert code == 0 and 'successful' in out, out
        code, _ = launch.stop()
        assert code == 0
