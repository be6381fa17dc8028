# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Benchmarks 3 to 6, over DDS on loopback with the installed executables.

3. Loop latency: odometry published -> command received, against a bare
   echo node (same QoS, same process layout), at 100 Hz and 1 kHz.
4. Lockstep speed: real-time factor of the paper's run (three nodes and
   the recorder) against one echo round trip per step, taken while /clock
   advances over ``LOCKSTEP_DURATION`` (120 s) of it: a run of 30 s is over in
   about 2.5 s in one process, before a watcher that missed the first
   discovery announcements sees the stack at all (about one run in three).
5. Recorder: the Odometry rate it keeps without loss, against writing the
   same serialized messages straight to a rosbags MCAP writer.
6. A fleet of N namespaced robots in one domain: convergence, CPU per robot,
   missed cycles.
7. The same fleet in one process (the ``fleet`` executable: one executor,
   one DDS participant, one batch simulator), read from the controllers' own
   /diagnostics: converged, command rate, CPU; against benchmark 6's baseline
   of three processes per robot.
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
from typing import NamedTuple

from benchmarks.timing import Row, verdict
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.processes import executable, NodeProcess
from unicycle_tracking.ros.background import BackgroundNode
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


def _echo_round_trips(steps: int) -> float:
    """Return the wall seconds of ``steps`` strictly sequential odometry -> echo round trips."""
    process = subprocess.Popen([sys.executable, str(HERE / 'echo_node.py')],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    driver = Driver()
    try:
        driver.wait_matched()
        time.sleep(0.5)
        base = 2_000_000_000_000
        start = time.perf_counter()
        for k in range(steps):
            stamp = base + k
            driver.send(stamp)
            while stamp not in driver.latency:
                driver.executor.spin_once(timeout_sec=0.01)
        return time.perf_counter() - start
    finally:
        driver.close()
        process.send_signal(signal.SIGINT)
        process.wait(timeout=20)


LOCKSTEP_DURATION = 120.0  # s simulated: longer than any discovery delay in one process


def _lockstep_factor(one_process: bool) -> float:
    """Return the paper run's simulated seconds per wall second while its /clock advances."""
    from unicycle_tracking.experiment import clock_watcher, run_one, RunSpec
    watcher = clock_watcher()
    marks: dict[str, tuple[float, float]] = {}

    def report(total: float) -> None:  # the span over which the clock advanced
        if watcher.seconds > 0.0 and 'start' not in marks:
            marks['start'] = (time.perf_counter(), watcher.seconds)
        if watcher.seconds > marks.get('last', (0.0, 0.0))[1]:
            marks['last'] = (time.perf_counter(), watcher.seconds)

    with tempfile.TemporaryDirectory() as directory:
        run_one(RunSpec('3_3', 'spatial', LOCKSTEP_DURATION), Path(directory) / 'run', report,
                observer=watcher, one_process=one_process)
    watcher.close()
    if 'start' not in marks or marks['last'][0] <= marks['start'][0]:
        return math.nan  # the watcher matched /clock too late to see it advance (discovery)
    (t0, s0), (t1, s1) = marks['start'], marks['last']
    return (s1 - s0) / (t1 - t0)


def lockstep_speed() -> list[Row]:
    separate, together = _lockstep_factor(False), _lockstep_factor(True)
    floor = 30.0 / _echo_round_trips(3000)
    return [Row(f'4. lockstep speed, paper run ({LOCKSTEP_DURATION:g} s) at 100 Hz, 3 nodes + '
                'recorder, 4 processes',
                f'{separate:.1f}x real time', f'{floor:.1f}x (one echo round trip a step)',
                f'{separate / floor:.2f} of the floor', '>= 10x real time',
                verdict(separate >= 10)),
            Row('4. lockstep speed, the same as one `stack` process (experiment --one-process)',
                f'{together:.1f}x real time', f'{separate:.1f}x in 4 processes',
                f'{together / separate:.1f}x faster', '>= 10x real time',
                verdict(together >= 10))]


WRITERS = 20  # one odometry writer per robot, as a fleet publishes (each KEEP_LAST 10)


def recorder_throughput(count: int = 20000) -> list[Row]:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rclpy.serialization import serialize_message
    sample = serialize_message(odometry_msg(0, 'odom', 'base_link', Pose(1.0, 2.0, 0.3),
                                            UnicycleInput(0.1, 1.0)))
    with tempfile.TemporaryDirectory() as directory:
        start = time.perf_counter()
        with Writer(Path(directory) / 'direct', version=9,
                    storage_plugin=StoragePlugin.MCAP) as writer:
            from rosbags.typesys import get_typestore, Stores
            connection = writer.add_connection('/odom', 'nav_msgs/msg/Odometry',
                                               typestore=get_typestore(Stores.ROS2_JAZZY))
            for i in range(count):
                writer.write(connection, i, sample)
        direct = count / (time.perf_counter() - start)
        best = 0.0
        results = []
        topics = [f'robot{i}/odom' for i in range(WRITERS)]
        for rate in (5000, 10000, 20000, 30000, 40000):
            bag = Path(directory) / f'rate{rate}'
            n = min(count, rate * 3)
            # serialized ahead, published as bytes: the driver's own rclpy cost
            # (about 60 us a message) must not be what limits the rate
            messages = [serialize_message(odometry_msg(k, 'odom', 'base_link',
                                                       Pose(1.0, 2.0, 0.3),
                                                       UnicycleInput(0.1, 1.0)))
                        for k in range(n)]
            with NodeProcess('recorder', '-p', f'output:={bag}', '-p',
                             f'topics:=[{",".join(topics)}]') as recorder:
                driver = Driver()
                writers = [driver.node.create_publisher(Odometry, topic, 10) for topic in topics]
                deadline = time.monotonic() + 20
                while (not all(w.get_subscription_count() for w in writers)
                       and time.monotonic() < deadline):
                    driver.executor.spin_once(timeout_sec=0.05)
                time.sleep(0.5)
                period, begin = 1.0 / rate, time.perf_counter()
                for k, data in enumerate(messages):
                    while time.perf_counter() < begin + k * period:
                        pass
                    writers[k % WRITERS].publish(data)
                achieved = n / (time.perf_counter() - begin)
                for writer in writers:
                    writer.wait_for_all_acked()
                driver.close()
                recorder.stop()
            from unicycle_tracking.bag.reader import Bag
            with Bag(bag) as reader:
                got = reader.message_count
            results.append(f'{achieved:.0f}/s: {got}/{n}')
            if got == n:
                best = max(best, achieved)
    label = f'5. recorder, Odometry without loss, {WRITERS} writers (one per robot)'
    return [Row(label, f'{best:.0f} msg/s kept (' + '; '.join(results) + ')',
                f'{direct:.0f} msg/s rosbags writer, direct',
                f'{best / direct:.2f} of direct', '>= 20000 msg/s kept',
                verdict(best >= 20000))]


def _cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


STOP_TIMEOUT = 60.0  # s: a 50-robot fleet destroys about 5,000 DDS endpoints on exit


def _stop_all(processes: list[NodeProcess]) -> None:
    """
    Stop every process (SIGINT; SIGKILL after ``STOP_TIMEOUT``), each whatever the others do.

    One that had to be killed is reported in one line: a benchmark must not
    leave a process running to load the machine of every later measurement.
    """
    for process in processes:
        try:
            process.stop(timeout=STOP_TIMEOUT)
        except RuntimeError as error:
            print(f'bench: {str(error).splitlines()[0]} (killed)', file=sys.stderr, flush=True)


def _machine_ticks() -> tuple[int, int]:
    """Return the machine's CPU time (all cores) and its steal time, in clock ticks."""
    fields = [int(x) for x in Path('/proc/stat').read_text().split('\n', 1)[0].split()[1:9]]
    return sum(fields), fields[7]  # user nice system idle iowait irq softirq steal


def fleet(sizes: tuple[int, ...] = (1, 5, 10), window: float = 10.0) -> list[Row]:
    from unicycle_tracking.core.loop.reference_buffer import ReferenceBuffer
    from unicycle_tracking.core.trajectory.references import Ellipse
    from unicycle_tracking.ros.conversions import read_odometry, read_reference
    rows = []
    for n in sizes:
        processes, names = [], [f'robot{i}' for i in range(n)]
        for i, ns in enumerate(names):
            origin = (12.0 * (i % 10), 12.0 * (i // 10))
            start = Ellipse(origin=origin).pose(0.0)
            initial = f'[{float(start.x) + 0.5}, {float(start.y) - 0.3}, {float(start.theta)}]'
            r = ['-r', f'__ns:=/{ns}']
            processes += [NodeProcess('reference_publisher', *r, '-p', f'origin:={list(origin)}'),
                          NodeProcess('unicycle_simulator', *r, '-p', f'initial_pose:={initial}'),
                          NodeProcess('tracking_controller', *r, '-p', 'controller:=kanayama')]
        probe = BackgroundNode('fleet_probe')
        odom = {ns: [] for ns in names}
        refs = {ns: [] for ns in names}
        for ns in names:
            probe.node.create_subscription(Odometry, f'/{ns}/odom', odom[ns].append, KEEP_ALL)
            probe.node.create_subscription(Odometry, f'/{ns}/reference', refs[ns].append,
                                           KEEP_ALL)
        time.sleep(8.0 + 0.3 * n)  # start-up and convergence
        cpu0 = sum(_cpu_seconds(p.process.pid) for p in processes)
        counts0 = {ns: len(odom[ns]) for ns in names}
        time.sleep(window)
        cpu1 = sum(_cpu_seconds(p.process.pid) for p in processes)
        counts1 = {ns: len(odom[ns]) for ns in names}
        probe.close()
        _stop_all(processes)
        converged = 0
        for ns in names:
            buffer = ReferenceBuffer(horizon=math.inf)
            for msg in refs[ns]:
                buffer.add(read_reference(msg, 'odom'))
            last = [read_odometry(m, 'odom', 'base_link') for m in odom[ns][-50:]]
            if buffer.latest and last and max(
                    math.hypot(p.x - buffer.at(t).pose.x, p.y - buffer.at(t).pose.y)
                    for t, p, _ in last) < 0.1:
                converged += 1
        expected = 100.0 * window
        missed = sum(max(0.0, expected - (counts1[ns] - counts0[ns])) for ns in names)
        rows.append(Row(f'6. fleet of {n} robot(s), real time, 100 Hz',
                        f'{converged}/{n} converged, CPU {100 * (cpu1 - cpu0) / window / n:.0f}% '
                        f'of a core per robot', f'{expected:.0f} odometry per robot expected',
                        f'{missed / (expected * n):.1%} missed', 'all converge, none missed',
                        verdict(converged == n and missed == 0)))
    return rows


STALL = """
import sys, time
window, late, stalled = float(sys.argv[1]), [], []
end = time.monotonic() + window
while time.monotonic() < end:
    start = time.monotonic()
    time.sleep(0.001)
    late.append(time.monotonic() - start - 0.001)
    if late[-1] > 0.01:
        stalled.append(start)
print(max(late), *stalled)
"""  # a bare process's 1 ms sleeps: how late the machine wakes it, and when it lost a cycle


def _machine_stalls(window: float) -> subprocess.Popen:
    """
    Start a bare process that measures, over ``window`` s, how late its 1 ms sleeps wake.

    It prints the latest wake (s), then the monotonic time (one clock for
    every process of the machine) of each sleep that woke more than a 10 ms
    cycle late.
    """
    return subprocess.Popen([sys.executable, '-c', STALL, str(window)], stdout=subprocess.PIPE,
                            text=True)


def fleet_in_one_process(sizes: tuple[int, ...] = (1, 10, 20, 30, 50), window: float = 10.0,
                         processes: int = 1, own_simulator: bool = False,
                         phases: int = 1, intra_process: bool = True) -> list[Row]:
    """
    Run ``fleet`` with N robots at 100 Hz in real time; judge it cycle by cycle.

    Each fleet process simulates its own robots (its ``fleet_simulator``
    node; with ``own_simulator`` one ``fleet_simulator`` process simulates
    them all), their odometry in ``phases`` groups over the period. The
    simulator counts every odometry and whether the command stamped like it
    came back before the robot's next one went out (``stamped_cmd_vel``, its
    ``cycles`` status on /diagnostics); a missed cycle is an unanswered
    odometry or a tick the simulator itself lost. Convergence is each
    controller's own report. With ``processes`` > 1 the robots are shared
    among that many fleet processes (``first_robot``), one core each; the CPU
    is their sum. Nothing subscribes to the robots' topics but the fleet
    itself (the tracking_error topics are then not built), so the messages
    between one process's nodes go without DDS unless ``intra_process`` is
    false (``use_intra_process_comms``). The baseline is the machine's own:
    how late a bare process's 1 ms sleeps woke in the same window (a cycle
    has 10 ms), and the share of the machine's CPU time its hypervisor took
    (steal, from /proc/stat).
    """
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    rows = []
    for n in sizes:
        probe = BackgroundNode('fleet_probe')
        reports: list[tuple[float, float, object]] = []  # received, stamped, status

        def on_diagnostics(array: DiagnosticArray) -> None:
            stamp = array.header.stamp.sec + 1e-9 * array.header.stamp.nanosec
            for status in array.status:
                reports.append((time.monotonic(), stamp, status))
        probe.node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 100)
        shares = [n // processes + (1 if i < n % processes else 0) for i in range(processes)]
        phased = ('-p', f'odometry_phases:={phases}')
        simulator = NodeProcess('fleet_simulator', '-p', f'robots:={n}', *phased,
                                '-p', 'stamped_cmd_vel:=true') if own_simulator else None
        fleets = [NodeProcess('fleet', '-p', f'robots:={share}', '-p',
                              f'first_robot:={sum(shares[:i])}', '-p', 'controller:=kanayama',
                              '-p', 'stamped_cmd_vel:=true',
                              '-p', f'simulate:={str(not own_simulator).lower()}', *phased,
                              '-p', f'use_intra_process_comms:={str(intra_process).lower()}',
                              *_own_names(i, processes))
                  for i, share in enumerate(shares)]
        others = [simulator.process.pid] if simulator else []
        names = {f'/robot{i}/tracking_controller: tracking' for i in range(n)}
        deadline = time.monotonic() + 60.0
        while {s.name for _, _, s in reports} < names and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(8.0)  # convergence from the initial offset
        cpu0, start = sum(_cpu_seconds(f.process.pid) for f in fleets), time.monotonic()
        simulator_cpu0 = sum(_cpu_seconds(pid) for pid in others)
        stalls, ticks0 = _machine_stalls(window), _machine_ticks()
        time.sleep(window)
        worst_stall, *stalled = (float(x) for x in stalls.communicate()[0].split())
        ticks1 = _machine_ticks()
        steal = (ticks1[1] - ticks0[1]) / max(ticks1[0] - ticks0[0], 1)
        cpu = (sum(_cpu_seconds(f.process.pid) for f in fleets) - cpu0) / window
        simulator_cpu = (sum(_cpu_seconds(pid) for pid in others) - simulator_cpu0) / window
        end = time.monotonic()
        _stop_all([*fleets, *([simulator] if simulator else [])])
        probe.close()
        per_robot: dict[str, list] = {}
        for t, _, status in reports:
            if start <= t <= end and status.name in names:
                per_robot.setdefault(status.name, []).append(status)
        converged = 0
        for name in names:
            values = [{kv.key: kv.value for kv in s.values} for s in per_robot.get(name, [])]
            if values and all(s.level == DiagnosticStatus.OK for s in per_robot[name]) and max(
                    float(v['position error (m)']) for v in values) < 0.05:
                converged += 1
        sent = unanswered = lost = in_stalled_seconds = 0
        rate = 0.0
        slowest: list[float] = []
        for totals, seconds in _cycle_windows(reports, start, end):
            sent += totals['odometry sent']
            unanswered += totals['unanswered']
            lost += totals['simulator ticks lost']
            rate += totals['odometry sent'] / totals['seconds'] / n
            slowest += [second.slowest for second in seconds]
            in_stalled_seconds += sum(second.missed for second in seconds if any(
                second.since - 0.05 < t <= second.until for t in stalled))
        missed = unanswered + lost
        where = 'one process' if processes == 1 else f'{processes} processes'
        where += ', simulator in its own' if own_simulator else ''
        where += '' if intra_process else ', every message through DDS'
        rows.append(Row(f'7. fleet of {n} robot(s) in {where}, real time, 100 Hz',
                        f'{converged}/{n} converged (< 5 cm, all OK), {rate:.1f} odometry/s per '
                        f'robot, {unanswered} unanswered + {lost} simulator ticks lost of '
                        f'{sent} cycles, slowest answer of each second: median '
                        f'{np.median(slowest) if slowest else math.nan:.1f} ms, max '
                        f'{max(slowest, default=math.nan):.1f} ms, CPU {100 * cpu:.0f}% of a core'
                        + (f' (+ the simulator {100 * simulator_cpu:.0f}%)' if simulator else ''),
                        f'100 odometry/s per robot, each answered in its cycle; a bare '
                        f'process woken up to {1e3 * worst_stall:.1f} ms late '
                        f'({len(stalled)} times > 10 ms); the hypervisor took '
                        f"{steal:.1%} of the machine's CPU time (steal)",
                        f'{missed / max(sent, 1):.2%} missed ({in_stalled_seconds} of them in '
                        f'the reports of a second in which the bare process lost a cycle)',
                        'all converge, 0 missed',
                        verdict(converged == n and sent > 0 and missed == 0)))
    return rows


def _own_names(index: int, processes: int) -> list[str]:
    """Return the remaps that name the fleet's own nodes apart when there are several."""
    if processes == 1:
        return []
    return [argument for node in ('fleet', 'fleet_simulator')
            for argument in ('-r', f'{node}:__node:={node}_{index}')]


class Second(NamedTuple):
    """One fleet simulator report's second: when, what it missed, its slowest answer (ms)."""

    since: float
    until: float
    missed: int
    slowest: float


def _cycle_windows(reports: list[tuple[float, float, object]], start: float,
                   end: float) -> list[tuple[dict[str, float], list[Second]]]:
    """
    Return each fleet simulator's counts between its last reports before start and end.

    With them, every report in between as a :class:`Second`: the span
    since the report before (received times, this process's monotonic
    clock), the cycles missed in it (unanswered and simulator ticks lost)
    and its slowest answer.
    """
    by_fleet: dict[str, list[tuple[float, float, dict[str, str]]]] = {}
    for t, stamp, status in reports:
        if (status.name.startswith('/fleet_simulator') and status.name.endswith(': cycles')
                and t <= end):
            values = {kv.key: kv.value for kv in status.values}
            by_fleet.setdefault(values['namespaces'], []).append((t, stamp, values))
    windows = []
    for series in by_fleet.values():
        before = [r for r in series if r[0] <= start]
        if not before or series[-1] is before[-1]:
            continue
        (_, stamp0, first), (_, stamp1, last) = before[-1], series[-1]
        totals = {key: int(last[key]) - int(first[key]) for key in (
            'odometry sent', 'unanswered', 'simulator ticks lost')}
        within = series[series.index(before[-1]):]
        seconds = [Second(t0, t1, sum(int(now[key]) - int(then[key]) for key in (
            'unanswered', 'simulator ticks lost')),
            float(now['slowest answer since the last report (ms)']))
            for (t0, _, then), (t1, _, now) in zip(within, within[1:])]
        windows.append(({**totals, 'seconds': stamp1 - stamp0}, seconds))
    return windows
