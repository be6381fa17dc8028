# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Benchmarks 3 to 6, over DDS on loopback with the installed executables.

3. Loop latency: odometry published -> command received, against a bare
   echo node (same QoS, same process layout), at 100 Hz and 1 kHz.
4. Lockstep speed: real-time factor of the paper's 30 s run (three nodes and
   the recorder) against one echo round trip per step.
5. Recorder: the Odometry rate it keeps without loss, against writing the
   same serialized messages straight to a rosbags MCAP writer.
6. A fleet of N namespaced robots in one domain: convergence, CPU per robot,
   missed cycles.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import threading
import time

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from benchmarks.timing import Row, verdict
from unicycle_tracking.core.se2 import Pose, UnicycleInput
from unicycle_tracking.processes import executable, NodeProcess
from unicycle_tracking.ros.conversions import odometry_msg, to_nanoseconds

HERE = Path(__file__).resolve().parent
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


class Driver:
    """An in-process node: publishes odometry (and reference), times the answers."""

    def __init__(self) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('bench_driver', context=self.context)
        self.odom = self.node.create_publisher(Odometry, 'odom', 10)
        self.reference = self.node.create_publisher(Odometry, 'reference', 10)
        self.sent: dict[int, float] = {}
        self.latency: dict[int, float] = {}
        self.node.create_subscription(TwistStamped, 'cmd_vel', self.on_command, 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def on_command(self, msg: TwistStamped) -> None:
        stamp = to_nanoseconds(msg.header.stamp)
        if stamp in self.sent and stamp not in self.latency:
            self.latency[stamp] = time.perf_counter() - self.sent[stamp]

    def send(self, stamp_ns: int) -> None:
        self.reference.publish(odometry_msg(stamp_ns, 'odom', 'reference', Pose(1.0, 2.0, 0.4),
                                            UnicycleInput(0.3, 1.5)))
        self.sent[stamp_ns] = time.perf_counter()
        self.odom.publish(odometry_msg(stamp_ns, 'odom', 'base_link', Pose(1.5, 1.8, 0.9),
                                       UnicycleInput(0.0, 0.0)))

    def wait_matched(self, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
            if self.odom.get_subscription_count() and self.node.count_publishers('cmd_vel'):
                return
        raise RuntimeError('the node under test did not appear')

    def run(self, rate_hz: float, cycles: int) -> tuple[np.ndarray, int]:
        """Publish ``cycles`` odometry messages at rate_hz; return latencies and misses."""
        period = 1.0 / rate_hz
        start = time.perf_counter()
        base = 1_000_000_000_000
        for k in range(cycles):
            target = start + k * period
            while (now := time.perf_counter()) < target:
                self.executor.spin_once(timeout_sec=min(target - now, 0.001))
            self.send(base + k * 1_000_000)
        drain = time.perf_counter() + 1.0
        while time.perf_counter() < drain and len(self.latency) < cycles:
            self.executor.spin_once(timeout_sec=0.01)
        values = np.array([self.latency[base + k * 1_000_000] for k in range(cycles)
                           if base + k * 1_000_000 in self.latency])
        return values, cycles - len(values)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _latency_of(command: list[str], rate_hz: float, cycles: int,
                env: dict | None = None) -> tuple[np.ndarray, int]:
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               env=env)
    driver = Driver()
    try:
        driver.wait_matched()
        time.sleep(0.5)
        driver.run(rate_hz, min(200, cycles))  # warm-up
        driver.sent.clear()
        driver.latency.clear()
        return driver.run(rate_hz, cycles)
    finally:
        driver.close()
        process.send_signal(signal.SIGINT)
        process.wait(timeout=20)


def loop_latency(cycles: int) -> list[Row]:
    rows = []
    controller = [executable('tracking_controller'), '--ros-args', '-p',
                  'stamped_cmd_vel:=true']
    echo = [sys.executable, str(HERE / 'echo_node.py')]
    for rate in (100.0, 1000.0):
        base, base_missed = _latency_of(echo, rate, cycles)
        results = {}
        for executor in ('single_threaded', 'events'):
            env = dict(os.environ, UNICYCLE_TRACKING_EXECUTOR=executor)
            results[executor] = _latency_of(controller, rate, cycles, env)
        best = min(results, key=lambda e: np.percentile(results[e][0], 99))
        for executor, (values, missed) in results.items():
            p50, p99, worst = (np.percentile(values, 50) * 1e6, np.percentile(values, 99) * 1e6,
                               values.max() * 1e6)
            b99 = np.percentile(base, 99) * 1e6
            goal_ok = p99 <= 1.3 * b99 and (rate < 1000 or missed == 0)
            rows.append(Row(
                f'3. loop latency {rate:g} Hz, {cycles} cycles, {executor} executor'
                + (' (kept)' if executor == best else ''),
                f'p50 {p50:.0f} / p99 {p99:.0f} / max {worst:.0f} us, {missed} missed',
                f'echo p50 {np.percentile(base, 50) * 1e6:.0f} / p99 {b99:.0f} / max '
                f'{base.max() * 1e6:.0f} us, {base_missed} missed',
                f'p99 {p99 / b99:.2f}x echo', 'p99 <= 1.3x echo; 0 missed at 1 kHz',
                verdict(goal_ok)))
    return rows
