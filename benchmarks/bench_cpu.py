# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Benchmark 9: the commanding nodes' CPU at 50 Hz odometry, against a bare rclpy node.

A feeder node in this process plays the robot: it publishes nav_msgs/Odometry
on ``odom`` at 50 Hz, integrating the last geometry_msgs/Twist heard on
``cmd_vel`` as a kinematic unicycle, and counts the commands. One node under
test runs at a time, in a process of its own, over DDS on loopback:

* the bare node (``bare_node.py``: one Twist per odometry), at the run's
  start and at its end, the baseline being the mean of the two;
* ``tracking_controller`` at rest (no reference publisher: a zero command
  per odometry) and tracking (``reference_publisher`` started at the robot,
  100 Hz: a command per odometry);
* ``path_follower`` at rest (no goal: no command) and tracking (a FollowPath
  goal in ``odom`` of a straight path 60 m long, about two minutes at its
  speed limits: a command per odometry all through the window).

The CPU of the node's process (user + system, from /proc) is taken over
``WINDOW`` seconds once it is matched and settled: its odometry subscription
and cmd_vel publisher matched (for path_follower its bond heartbeat and the
action server up, so it is active; for a goal, the goal accepted), then
``SETTLE`` more commands heard (or odometry sent, where none are expected).
Neither the feeder's CPU nor the reference publisher's is counted.

By default the installed executables run; with ``source`` (a source tree,
e.g. a git worktree of another commit) the nodes run as modules from it
(``python -m unicycle_tracking.nodes.NAME``, that tree first on PYTHONPATH).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable

from benchmarks.bench_ros import _cpu_seconds
from benchmarks.timing import Row, verdict
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry, Path as PathMsg
from rclpy.action import ActionClient
from unicycle_tracking.processes import executable
from unicycle_tracking.ros.background import BackgroundNode

HERE = Path(__file__).resolve().parent
ODOMETRY_HZ = 50.0
WINDOW = 10.0  # s of CPU measured in each case
SETTLE = 50  # commands heard (or odometry sent) after the match, before the window opens
READY_TIMEOUT = 60.0  # s for a node to start, match and settle
STOP_TIMEOUT = 20.0  # s for a node to exit after SIGINT (killed after)
PATH_LENGTH = 60.0  # m: about 130 s at path_follower's default speed limit (0.9 x 0.5 m/s)
PATH_STEP = 0.05  # m between two poses, as a planner's path


class Feeder(BackgroundNode):
    """The robot: 50 Hz odometry of a unicycle driven by cmd_vel; counts the commands."""

    def __init__(self) -> None:
        super().__init__('cpu_feeder')
        self.odom = self.node.create_publisher(Odometry, 'odom', 10)
        self.cmd = self.node.create_subscription(Twist, 'cmd_vel', self.on_command, 10)
        self.x = self.y = self.theta = 0.0
        self.v = self.omega = 0.0
        self.sent = self.commands = self.moving = 0
        self.period = 1.0 / ODOMETRY_HZ
        self.node.create_timer(self.period, self.tick)

    def on_command(self, msg: Twist) -> None:
        self.v, self.omega = msg.linear.x, msg.angular.z
        self.commands += 1
        self.moving += msg.linear.x != 0.0 or msg.angular.z != 0.0

    def tick(self) -> None:
        dt = self.period
        self.x += self.v * math.cos(self.theta) * dt
        self.y += self.v * math.sin(self.theta) * dt
        self.theta = math.remainder(self.theta + self.omega * dt, 2.0 * math.pi)
        msg = Odometry()
        stamp = self.node.get_clock().now().nanoseconds
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
        msg.pose.pose.position.x, msg.pose.pose.position.y = self.x, self.y
        msg.pose.pose.orientation.z = math.sin(self.theta / 2.0)
        msg.pose.pose.orientation.w = math.cos(self.theta / 2.0)
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = self.v, self.omega
        self.odom.publish(msg)
        self.sent += 1

    def matched(self) -> bool:
        """Return True once a node subscribes odom and publishes cmd_vel, both matched."""
        return bool(self.odom.get_subscription_count() and self.cmd.get_publisher_count())


def straight_path(length: float = PATH_LENGTH, step: float = PATH_STEP) -> PathMsg:
    """Return a nav_msgs/Path in odom from the origin along x, a pose every ``step``."""
    msg = PathMsg()
    msg.header.frame_id = 'odom'
    for k in range(round(length / step) + 1):
        pose = PoseStamped()
        pose.header.frame_id = 'odom'
        pose.pose.position.x = k * step
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


class NodeRun:
    """One node under test (or a helper) as a process: the installed executable or a module."""

    def __init__(self, name: str, *ros_args: str, source: Path | None = None,
                 script: Path | None = None) -> None:
        self.name = name
        env, cwd = dict(os.environ), None
        if script is not None:
            command = [sys.executable, str(script)]
        elif source is None:
            command = [executable(name)]
        else:  # the tree's own package first; cwd there, as -m puts cwd first on sys.path
            command = [sys.executable, '-m', f'unicycle_tracking.nodes.{name}']
            env['PYTHONPATH'] = os.pathsep.join([str(source), env.get('PYTHONPATH', '')])
            cwd = str(source)
        handle = tempfile.NamedTemporaryFile(prefix=f'bench9-{name}-', suffix='.log',
                                             delete=False)
        self.log_path = Path(handle.name)
        self.process = subprocess.Popen([*command, '--ros-args', *ros_args], stdout=handle,
                                        stderr=subprocess.STDOUT, env=env, cwd=cwd)
        handle.close()

    def cpu(self) -> float:
        """Return the process's CPU seconds so far (user + system, every thread)."""
        return _cpu_seconds(self.process.pid)

    def stop(self) -> None:
        """SIGINT, and SIGKILL if it has not exited within ``STOP_TIMEOUT``."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
                print(f'bench: {self.name} ignored SIGINT (killed)', file=sys.stderr, flush=True)
        self.log_path.unlink(missing_ok=True)

    def wait_for(self, condition: Callable[[], bool], what: str) -> None:
        """Poll ``condition`` until it holds; RuntimeError (with the log) on timeout or exit."""
        deadline = time.monotonic() + READY_TIMEOUT
        while not condition():
            if self.process.poll() is not None or time.monotonic() > deadline:
                log = self.log_path.read_text(errors='replace')[-2000:]
                raise RuntimeError(f'{self.name}: no {what} ({READY_TIMEOUT:g} s)\n{log}')
            time.sleep(0.02)


class Measured:
    """One case: CPU share of a core, odometry sent and commands heard in the window."""

    def __init__(self, cpu: float, seconds: float, sent: int, commands: int,
                 note: str = '') -> None:
        self.share = cpu / seconds
        self.sent, self.commands, self.note = sent, commands, note

    def text(self) -> str:
        return (f'{100 * self.share:.1f} % of a core; {self.commands} commands for {self.sent} '
                f'odometry' + (f'; {self.note}' if self.note else ''))


def _window(node: NodeRun, feeder: Feeder, window: float) -> Measured:
    cpu0, t0, sent0, commands0 = node.cpu(), time.monotonic(), feeder.sent, feeder.commands
    time.sleep(window)  # the window itself, not a wait for readiness
    cpu1, t1, sent1, commands1 = node.cpu(), time.monotonic(), feeder.sent, feeder.commands
    return Measured(cpu1 - cpu0, t1 - t0, sent1 - sent0, commands1 - commands0)


def _settle(node: NodeRun, feeder: Feeder, commands: bool) -> None:
    """Wait for ``SETTLE`` more commands heard (``commands``) or odometry sent."""
    count = (lambda: feeder.commands) if commands else (lambda: feeder.sent)
    target = count() + SETTLE
    what = 'commands heard' if commands else 'odometry sent'
    node.wait_for(lambda: count() >= target, f'{SETTLE} more {what}')


def measure_bare(window: float = WINDOW) -> Measured:
    """Return the bare node's CPU answering 50 Hz odometry."""
    feeder = Feeder()
    node = NodeRun('bare_node', script=HERE / 'bare_node.py')
    try:
        node.wait_for(feeder.matched, 'match on odom and cmd_vel')
        _settle(node, feeder, commands=True)
        return _window(node, feeder, window)
    finally:
        node.stop()
        feeder.close()


def measure_tracking_controller(tracking: bool, source: Path | None = None,
                                window: float = WINDOW) -> Measured:
    """Return tracking_controller's CPU at rest (no reference) or tracking."""
    feeder = Feeder()
    helpers = [NodeRun('reference_publisher', '-p', 'start_at_robot:=true', source=source)
               ] if tracking else []
    node = NodeRun('tracking_controller', source=source)
    try:
        node.wait_for(feeder.matched, 'match on odom and cmd_vel')
        if tracking:
            node.wait_for(lambda: feeder.moving, 'moving command (a reference)')
        _settle(node, feeder, commands=True)
        return _window(node, feeder, window)
    finally:
        for process in [node, *helpers]:
            process.stop()
        feeder.close()


def measure_path_follower(tracking: bool, source: Path | None = None,
                          window: float = WINDOW) -> Measured:
    """Return path_follower's CPU at rest (no goal) or following a long path."""
    from nav2_msgs.action import FollowPath
    feeder = Feeder()
    client = ActionClient(feeder.node, FollowPath, 'follow_path')
    node = NodeRun('path_follower', source=source)
    try:
        node.wait_for(lambda: feeder.matched() and client.server_is_ready()
                      and feeder.node.count_publishers('bond'),
                      'match on odom and cmd_vel, action server and bond')
        if not tracking:
            _settle(node, feeder, commands=False)
            return _window(node, feeder, window)
        sent = feeder.call(lambda: client.send_goal_async(FollowPath.Goal(
            path=straight_path(), controller_id='FollowPath')))
        node.wait_for(sent.done, 'goal response')
        if not sent.result().accepted:
            raise RuntimeError('path_follower refused the goal')
        result = feeder.call(sent.result().get_result_async)
        node.wait_for(lambda: feeder.moving, 'moving command')
        _settle(node, feeder, commands=True)
        measured = _window(node, feeder, window)
        if result.done():
            code = result.result().result
            measured.note = f'the goal ended in the window ({code.error_code} {code.error_msg})'
        return measured
    finally:
        node.stop()
        feeder.close()


def cpu_at_rest_and_tracking(source: Path | None = None, window: float = WINDOW) -> list[Row]:
    """Benchmark 9: each commanding node at rest and tracking, against the bare node."""
    where = '' if source is None else f' (nodes from {source})'
    first = measure_bare(window)
    cases = [('tracking_controller at rest (no reference)',
              lambda: measure_tracking_controller(False, source, window), False),
             ('tracking_controller tracking (reference_publisher, 100 Hz)',
              lambda: measure_tracking_controller(True, source, window), True),
             ('path_follower at rest (no goal)',
              lambda: measure_path_follower(False, source, window), False),
             ('path_follower tracking (a FollowPath goal)',
              lambda: measure_path_follower(True, source, window), True)]
    results = [(label, run(), tracking) for label, run, tracking in cases]
    last = measure_bare(window)
    bare = (first.share + last.share) / 2.0
    baseline = (f'bare rclpy node {100 * bare:.1f} % (odometry -> Twist; {100 * first.share:.1f} '
                f'/ {100 * last.share:.1f} % at the start / end of the run)')
    rows = []
    for label, measured, tracking in results:
        ratio = measured.share / bare
        limit = 1.5 if tracking else 1.0
        rows.append(Row(f'9. CPU at {ODOMETRY_HZ:g} Hz odometry{where}: {label}',
                        measured.text(), baseline, f'{ratio:.2f}x bare',
                        f'<= {limit:g}x bare' + (' tracking' if tracking else ' at rest'),
                        verdict(ratio <= limit and not measured.note)))
    return rows
