# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
experiment: run configurations end to end and turn the bags into figures.

Each run starts the installed recorder, reference_publisher,
unicycle_simulator and tracking_controller as separate processes (as a
launch file would), in lockstep simulated time, for ``--duration``
simulated seconds; stops them cleanly; then reads the bag back and writes
the run's four-panel figure and metrics row. Per ellipse origin a figure
compares the controllers (the paper's Figures 5 and 6), and a summary table
(Markdown and CSV) lists every run. With no arguments: the paper's Section 6,
both origins x every controller.

Output (``--output``, default ``output/experiment``)::

    runs/<origin>_<controller>/bag/       the rosbag2 MCAP bag
    runs/<origin>_<controller>/figure.png the run's four panels, from the bag
    runs/<origin>_<controller>/logs/      every node's output
    <origin>.png                          the controllers compared, from the bags
    summary.md, summary.csv               one row per run

A run that fails (a node dies, a time-out) is reported with that node's log
and makes the exit code 1; the runs that finished are kept. Runs are
deterministic: the same configuration gives the same numbers.

With ``--robustness`` the runs are the robustness study instead
(:mod:`unicycle_tracking.study.robustness`): the real-robot ellipse on each
simulated base, every controller as written and with ``compensate_mismatch``,
judged on ``/ground_truth``; each run's generated ``params.yaml`` is kept
beside its bag, and ``robustness.png`` compares them. ``--one-process`` runs
each configuration as one ``stack`` process (the main job does).

The output directory holds one invocation's results: what an earlier one left
there (``runs/``, the figures, the tables) is removed first.

Ctrl-C (SIGINT, to the whole process group from a terminal) or SIGTERM stops
the job within seconds: the run in progress is stopped cleanly -- its
recorder finishes the bag (partial, not analysed) -- the runs already done
keep their figures and table rows, no node is left running, and the exit
code is 130 with one line saying what was interrupted. A SIGINT inherited as
ignored (a background job of a non-interactive shell) stays ignored.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass
from pathlib import Path
import shutil
import signal
import sys
import time
from typing import Callable, Sequence

from unicycle_tracking import Error
from unicycle_tracking.bag.reader import BagError
from unicycle_tracking.bag.trajectory import trajectory_from_bag
from unicycle_tracking.core.config import validation
from unicycle_tracking.core.control.controllers import CONTROLLERS
from unicycle_tracking.processes import NodeProcess, share_file
from unicycle_tracking.study.metrics import tracking_metrics
from unicycle_tracking.study.paper import PAPER_CASES, PAPER_DURATION
from unicycle_tracking.study.plotting import four_panel_figure, robustness_figure
from unicycle_tracking.study.report import markdown_table, write_tables
from unicycle_tracking.study.robustness import BASES, judge

ORIGINS = {case.label.removeprefix('origin_'): case for case in PAPER_CASES}
CONTROLLER_TOPICS = ('cmd_vel=geometry_msgs/msg/TwistStamped',
                     'tracking_error=geometry_msgs/msg/PoseStamped',
                     'tracking_error_metrics=geometry_msgs/msg/Vector3Stamped')
START_TIMEOUT = 30.0  # s of wall time for the recorder to come up
SUBSCRIBERS = 2  # the recorder, and the controller (odom, reference) or simulator (cmd_vel)
MAX_DURATION = 3600.0  # simulated s per run
ROBUSTNESS_DURATION = 40.0  # s, as the offline study (core.robustness.run)
ROBUSTNESS_STEADY = 10.0  # s: the steady state is the last this many seconds
INTERRUPTED_EXIT = 130  # 128 + SIGINT, what a shell reports for Ctrl-C


class RunFailed(Error, RuntimeError):
    """A run that did not finish; the message carries the failing node's log."""


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived; the run in progress was stopped cleanly."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopRequest:
    """SIGINT / SIGTERM as a flag the runner checks while it waits (no KeyboardInterrupt)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def install(self) -> None:
        """Catch SIGINT and SIGTERM, leaving a SIGINT inherited as ignored ignored."""
        for signum in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(signum) is not signal.SIG_IGN:
                signal.signal(signum, self._set)

    def _set(self, signum: int, frame: object) -> None:
        self.signum = signum

    def check(self) -> None:
        """Raise Interrupted once a stop was asked for."""
        if self.signum is not None:
            raise Interrupted(self.signum)


@dataclass(frozen=True)
class RunSpec:
    """One configuration: a paper ellipse origin, or a robustness study base; a controller."""

    origin: str
    controller: str
    duration: float
    base: str = ''  # a core.robustness base: the real-robot ellipse on it, not the paper's
    compensate: bool = False  # with a base: compensate_mismatch on

    @property
    def label(self) -> str:
        """Return the run's directory name."""
        if self.base:
            slug = ''.join(c if c.isalnum() else '_' for c in self.base).strip('_')
            return f'{slug}_{self.controller}' + ('_compensated' if self.compensate else '')
        return f'origin_{self.origin}_{self.controller}'


def robustness_parameters(spec: RunSpec) -> dict:
    """
    Return the parameter file of a robustness run: the offline study's configuration.

    The real-robot ellipse at 50 Hz in lockstep, the robot started off it by
    the study's offset, the simulator's base from :data:`core.robustness.BASES`,
    the controller with the real-robot speed limits and, with ``compensate``,
    ``compensate_mismatch`` told the base's delay (latency + lag).
    """
    from unicycle_tracking.study import robustness
    base = robustness.BASES[spec.base]
    reference = robustness.real_robot_ellipse()
    start = reference.pose(0.0)
    offset = robustness.START_OFFSET
    limits = robustness.REAL_ROBOT_LIMITS
    rate = robustness.REAL_ROBOT_RATE_HZ
    return {
        '/**': {'ros__parameters': {'use_sim_time': True, 'controller': spec.controller,
                                    'duration': spec.duration}},
        'reference_publisher': {'ros__parameters': {
            'trajectory': 'ellipse', 'semi_axes': list(reference.semi_axes),
            'angular_frequency': reference.angular_frequency, 'rate_hz': rate,
            'start_time': 0.0}},
        'unicycle_simulator': {'ros__parameters': {
            'use_sim_time': False, 'rate_hz': rate, 'publish_clock': True, 'lockstep': True,
            'stamped_cmd_vel': True,
            'initial_pose': [float(start.x) + offset[0], float(start.y) + offset[1],
                             float(start.theta) + offset[2]],
            **robustness.simulator_parameters(base)}},
        'tracking_controller': {'ros__parameters': {
            'stamped_cmd_vel': True, 'max_linear_speed': limits.max_linear_speed,
            'max_angular_speed': limits.max_angular_speed,
            'compensate_mismatch': spec.compensate,
            'base_delay': base.impairments.latency + base.impairments.lag}},
    }


def clock_watcher() -> object:
    """Return a background node that keeps the latest /clock in ``seconds``."""
    from rosgraph_msgs.msg import Clock

    from unicycle_tracking.ros.background import BackgroundNode

    watcher = BackgroundNode('experiment_progress')
    watcher.seconds = 0.0

    def on_clock(msg: Clock) -> None:
        watcher.seconds = msg.clock.sec + msg.clock.nanosec * 1e-9
    watcher.node.create_subscription(Clock, '/clock', on_clock, 10)
    return watcher


def _wait_for_node(observer: object, name: str, processes: Sequence[NodeProcess],
                   timeout: float, stop: StopRequest) -> None:
    """Wait until ``name`` is in the ROS graph (its process is up and spinning)."""
    deadline = time.monotonic() + timeout
    while name not in observer.node.get_node_names():
        stop.check()
        _check_running(processes)
        if time.monotonic() > deadline:
            raise RunFailed(f'{name} did not appear in the ROS graph within {timeout:g} s')
        time.sleep(0.05)


def _check_running(processes: Sequence[NodeProcess]) -> None:
    """Raise :class:`RunFailed` with its log for a process of the run that has exited."""
    for node in processes:
        if not node.running():
            raise RunFailed(f'{node.name} exited with {node.process.returncode}:\n{node.log()}')


def _stop_all(processes: list[NodeProcess]) -> list[NodeProcess]:
    """Stop the nodes with SIGINT, the recorder (first in the list) last; return the failed."""
    recorder, others = processes[0], processes[1:]
    failed = [node for node in others if node.stop() != 0]
    time.sleep(0.3)  # let the last messages reach the recorder
    if recorder.stop() != 0:
        failed.append(recorder)
    return failed


def run_one(spec: RunSpec, directory: Path, report: Callable[[float], None],
            stop: StopRequest | None = None, observer: object | None = None,
            one_process: bool = False) -> Path:
    """
    Run one configuration; return its bag directory.

    RunFailed on failure; Interrupted once ``stop`` was asked for, after
    stopping every node cleanly (the recorder finishes the bag). The recorder
    is started first and the others once it is in the ROS graph, seen by
    ``observer`` (a BackgroundNode; one of its own when None): a Ctrl-C from
    then on finds a recorder that finishes its bag. With ``one_process`` the
    four nodes run as one ``stack`` process instead.
    """
    if observer is None:
        from unicycle_tracking.ros.background import BackgroundNode
        with BackgroundNode('experiment_graph') as own:
            return run_one(spec, directory, report, stop, own, one_process)
    stop = stop or StopRequest()
    if directory.exists():
        shutil.rmtree(directory)
    logs = directory / 'logs'
    bag = directory / 'bag'
    recording = ['-p', f'output:={bag}', '-p', f'topic_types:=[{",".join(CONTROLLER_TOPICS)}]']
    if spec.base:
        import yaml
        directory.mkdir(parents=True)
        params = str(directory / 'params.yaml')
        Path(params).write_text(yaml.safe_dump(robustness_parameters(spec), sort_keys=False))
        from unicycle_tracking.nodes.recorder import DEFAULT_TOPICS
        recording += ['-p', f'topics:=[{",".join((*DEFAULT_TOPICS, "ground_truth"))}]']
    else:
        params = str(share_file('config', f'paper_origin_{spec.origin}.yaml'))
    duration = ['-p', f'duration:={spec.duration}']
    # The recorder and the controller both subscribe to odom and reference,
    # the recorder and the simulator to cmd_vel: each publisher starts once
    # both are matched (a graph condition), so the bag has t = 0 and every
    # command whatever order the nodes come up in and discovery matches them
    # (in one process, matching is immediate).
    wait = ['-p', f'wait_for_subscribers:={SUBSCRIBERS}']
    controller = ['-p', f'controller:={spec.controller}']
    if one_process:
        simulator = NodeProcess('stack', '--params-file', params, '-p', 'record:=true',
                                *recording, *duration, *wait, *controller, log_dir=logs)
        processes = [simulator]
    else:
        processes = [NodeProcess('recorder', '-p', 'use_sim_time:=true', *recording,
                                 log_dir=logs)]
    try:
        if not one_process:
            _wait_for_node(observer, 'recorder', processes, START_TIMEOUT, stop)
            processes.append(NodeProcess('reference_publisher', '--params-file', params, *wait,
                                         log_dir=logs))
            simulator = NodeProcess('unicycle_simulator', '--params-file', params, *duration,
                                    *wait, log_dir=logs)
            processes.append(simulator)
            processes.append(NodeProcess('tracking_controller', '--params-file', params,
                                         *controller, '-p',
                                         f'wait_for_cmd_vel_subscribers:={SUBSCRIBERS}',
                                         log_dir=logs))
        timeout = max(120.0, 20.0 * spec.duration)
        deadline = time.monotonic() + timeout
        while simulator.running():
            stop.check()
            _check_running(processes)
            if time.monotonic() > deadline:
                raise RunFailed(f'time-out: the run did not finish in {timeout:g} s')
            report(spec.duration)
            time.sleep(0.1)
        stop.check()  # a Ctrl-C that also reached the simulator ended the loop
        if simulator.process.returncode != 0:
            raise RunFailed(f'{simulator.name} exited with {simulator.process.returncode}:\n'
                            f'{simulator.log()}')
        failed = _stop_all(processes)
        if failed:
            raise RunFailed(f'{failed[0].name} exited with {failed[0].process.returncode}:\n'
                            f'{failed[0].log()}')
    except Interrupted:
        _stop_all(processes)
        raise
    finally:
        for node in processes:
            node.kill()
    return bag


def judge_robustness_run(bag: Path) -> object:
    """
    Judge a robustness run from its bag as the offline study does.

    Errors on ``/ground_truth`` against the reference; the peaks are those of
    the commands sent (``/cmd_vel``), not of what the base realised.
    """
    from unicycle_tracking.bag.reader import read_topics
    outcome = judge(trajectory_from_bag(bag, '/ground_truth'), ROBUSTNESS_STEADY)
    twists = [msg.twist for _, msg in read_topics(bag, ['/cmd_vel'])['/cmd_vel']]
    return dataclasses.replace(
        outcome, peak_linear_speed=max((abs(t.linear.x) for t in twists), default=0.0),
        peak_angular_speed=max((abs(t.angular.z) for t in twists), default=0.0))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='experiment', description=__doc__.strip().split('\n')[0],
        epilog='Example: experiment --origins 3_3 --controllers spatial kanayama --duration 10',
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--output', type=Path, default=Path('output/experiment'),
                        help='directory for bags, figures and tables')
    parser.add_argument('--origins', nargs='+', default=list(ORIGINS), choices=list(ORIGINS),
                        help='ellipse origins (x_y)')
    parser.add_argument('--controllers', nargs='+', default=sorted(CONTROLLERS),
                        choices=sorted(CONTROLLERS), help='controllers to run')
    parser.add_argument('--one-process', action='store_true',
                        help='run each configuration as one stack process (the same nodes, '
                        'one executor: faster) instead of four processes, as a launch file '
                        'would start them')
    parser.add_argument('--domain-id', type=domain_id, default=None,
                        help='ROS_DOMAIN_ID to run in (to watch the runs, e.g. with Foxglove); '
                        'default: a free one claimed for this invocation')
    parser.add_argument('--duration', type=duration_seconds, default=None,
                        help=f'simulated seconds per run, in (0, {MAX_DURATION:g}] (default: '
                        f'{PAPER_DURATION:g}, with --robustness {ROBUSTNESS_DURATION:g})')
    parser.add_argument('--robustness', action='store_true',
                        help="instead of the paper's runs, the robustness study as lockstep ROS "
                        'runs: the real-robot ellipse on each simulated base, every controller '
                        'without and with compensate_mismatch, judged on ground_truth')
    parser.add_argument('--bases', nargs='+', default=None, choices=list(BASES),
                        help='with --robustness: the bases (default: all)')
    return parser


def checked(parse: Callable[[str], float], check: Callable[[float], float]
            ) -> Callable[[str], float]:
    """Return an argparse type: ``parse`` the text, then a core.validation ``check``."""
    def argument(text: str) -> float:
        try:
            value = parse(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
        try:
            return check(value)
        except ValueError as error:
            raise argparse.ArgumentTypeError(f'got {text}, {error}') from None
    return argument


#: --duration: a finite number of seconds in (0, MAX_DURATION].
duration_seconds = checked(float, validation.bounded(0.0, MAX_DURATION, low_open=True))
#: --domain-id: an integer in [0, 232] (REP 2005's usable range on Linux).
domain_id = checked(int, validation.bounded_integer(0, 232))


def clear_previous_results(output: Path) -> None:
    """Remove what an earlier invocation wrote into ``output`` (only our own outputs)."""
    shutil.rmtree(output / 'runs', ignore_errors=True)
    for path in [*output.glob('origin_*.png'), output / 'summary.md', output / 'summary.csv',
                 output / 'robustness.png']:
        path.unlink(missing_ok=True)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    stop = StopRequest()
    stop.install()
    clear_previous_results(args.output)
    from unicycle_tracking.ros.domain import isolate
    domain = isolate(args.domain_id)
    if args.robustness:
        args.duration = args.duration or ROBUSTNESS_DURATION
        specs = [RunSpec('', c, args.duration, base, compensate)
                 for base in args.bases or list(BASES) for compensate in (False, True)
                 for c in args.controllers]
    else:
        args.duration = args.duration or PAPER_DURATION
        specs = [RunSpec(o, c, args.duration) for o in args.origins for c in args.controllers]
    print(f'{len(specs)} runs, {args.duration:g} s each, ROS_DOMAIN_ID={domain} (localhost)',
          flush=True)
    watcher = clock_watcher()
    rows, failures, finished = [], [], {}
    interrupted: tuple[Interrupted, RunSpec | None] | None = None
    try:
        for index, spec in enumerate(specs, 1):
            if stop.signum is not None:  # between two runs
                interrupted = (Interrupted(stop.signum), None)
                break
            directory = args.output / 'runs' / spec.label
            started = time.monotonic()
            interactive = sys.stdout.isatty()

            def report(total: float, spec: RunSpec = spec, index: int = index,
                       started: float = started) -> None:
                if interactive:
                    elapsed = max(time.monotonic() - started, 1e-9)
                    print(f'\r[{index}/{len(specs)}] {spec.label}: {watcher.seconds:5.1f}/'
                          f'{total:g} s simulated, {watcher.seconds / elapsed:4.1f}x real time',
                          end='', flush=True)
            try:
                bag = run_one(spec, directory, report, stop, watcher, args.one_process)
                # robustness runs are judged on the truth, the paper's on the odometry
                run = trajectory_from_bag(bag, '/ground_truth' if spec.base else '/odom')
            except Interrupted as error:
                interrupted = (error, spec)
                break
            except (RunFailed, BagError) as error:
                print(f'\n[{index}/{len(specs)}] {spec.label}: FAILED\n{error}', flush=True)
                failures.append(spec.label)
                continue
            wall = time.monotonic() - started
            four_panel_figure({spec.controller: run}, f'{spec.label} (from its bag)',
                              directory / 'figure.png')
            metrics = tracking_metrics(run.t, run.state, run.reference, run.command)
            if spec.base:
                rows.append({'base': spec.base, 'controller': spec.controller,
                             'compensated': spec.compensate,
                             **dataclasses.asdict(judge_robustness_run(bag))})
            else:
                finished.setdefault(spec.origin, {})[spec.controller] = run
                rows.append({'origin': spec.origin, 'controller': spec.controller,
                             **metrics.as_dict()})
            print(f'\r[{index}/{len(specs)}] {spec.label}: done, {run.t[-1]:g} s simulated in '
                  f'{wall:.1f} s ({run.t[-1] / wall:.1f}x real time), final position error '
                  f'{metrics.final_position_error:.4g} m', flush=True)
    finally:
        watcher.close()
    for origin, runs in finished.items():
        path = four_panel_figure(runs, f'Ellipse centred at {ORIGINS[origin].origin} '
                                 '(lockstep ROS runs, from the bags)',
                                 args.output / f'origin_{origin}.png')
        print(f'figure: {path}')
    if rows:
        md_path, csv_path = write_tables(rows, args.output / 'summary')
        print(markdown_table(rows), end='')
        print(f'tables: {md_path}, {csv_path}')
    if rows and args.robustness:
        print(f'figure: {robustness_figure(rows, args.output / "robustness.png")}')
    if interrupted is not None:
        error, spec = interrupted
        where = 'between runs' if spec is None else (
            f'during {spec.label}, whose partial bag is kept, not analysed: '
            f'{args.output / "runs" / spec.label / "bag"}')
        print(f'experiment: interrupted by {error} {where}; {len(rows)} of {len(specs)} runs '
              'done', file=sys.stderr, flush=True)
        return INTERRUPTED_EXIT
    if failures:
        print(f'{len(failures)} of {len(specs)} runs failed: {", ".join(failures)}')
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
