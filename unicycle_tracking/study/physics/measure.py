# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
What the real-robot configuration does on the physics bases, offline.

* :func:`probe`: a constant command (v 0.4 m/s, Omega 0.3 rad/s for 10 s)
  sent to a base at its odometry rate; the realised speed and turn rate of
  its chassis over the last half, as ratios to the command (k_v, k_Omega).
* :func:`track`: the tracking loop of ``config/real_robot.yaml``'s
  tracking_controller (:data:`REAL_ROBOT_TRACKING`: limits, timeouts, the
  default discrete feed-forward and following error origin; optionally
  ``compensate_mismatch``) on a base, tracking the file's ellipse started at
  the robot, one odometry -> one command, with the exact reference samples
  from t to a publisher's lookahead after it, the odometry stamped with the
  time it describes (``odom_delay`` before now); judged on the chassis (the
  truth) after the first lap (:func:`judge`), with the estimate of the
  turning and speed scale at every step.

``python -m unicycle_tracking.study.physics.measure`` prints the table.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import math
import sys
from typing import Any, Mapping, Sequence

import numpy as np

from unicycle_tracking.core.geometry.group_error import heading_error, position_error
from unicycle_tracking.core.geometry.se2 import FloatArray, Pose, UnicycleInput
from unicycle_tracking.core.loop.loop_config import loop_of
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.loop.tracking import Status, TrackingLoop
from unicycle_tracking.core.sim.physics import PhysicsBase, ROBOTS
from unicycle_tracking.core.sim.simulation import LOOKAHEAD
from unicycle_tracking.core.trajectory.references import anchored_at, Ellipse
from unicycle_tracking.study import robustness
from unicycle_tracking.study.metrics import tracking_metrics

#: ``config/real_robot.yaml``'s tracking_controller parameters that shape the loop
#: (the rest are topics and timeouts of the node); the test compares them with the file.
REAL_ROBOT_TRACKING: dict[str, Any] = {
    'controller': 'spatial', 'stamped_cmd_vel': True,
    'max_linear_speed': 0.6, 'max_angular_speed': 1.5,
    'max_linear_acceleration': 1.0, 'max_linear_deceleration': 2.0,
    'max_angular_acceleration': 4.0, 'allow_reversing': False,
    'compensate_mismatch': False, 'base_delay': 0.05, 'reference_timeout': 0.25,
}
#: ...and its reference_publisher's ellipse (started at the robot).
REAL_ROBOT_ELLIPSE = Ellipse(semi_axes=(1.0, 1.5), angular_frequency=0.3)
PROBE_COMMAND = (0.4, 0.3)  # v (m/s), Omega (rad/s)
PROBE_DURATION = 10.0  # s
LAWS = ('spatial', 'kanayama')


def real_robot_loop(controller: str, compensate: bool = False,
                    settings: Mapping[str, Any] = REAL_ROBOT_TRACKING) -> TrackingLoop:
    """Return the loop tracking_controller builds of these settings (its defaults for the rest)."""
    return loop_of({**settings, 'controller': controller, 'compensate_mismatch': compensate})


@dataclass(frozen=True)
class Probe:
    """What a base realised for a constant command."""

    v: float  # m/s, the chassis' path length over the measured time
    omega: float  # rad/s, its heading change over the measured time
    k_v: float  # realised / commanded
    k_omega: float


def probe(robot: str, v: float = PROBE_COMMAND[0], omega: float = PROBE_COMMAND[1],
          duration: float = PROBE_DURATION, **base: Any) -> Probe:
    """
    Send (v, Omega) at every odometry instant for ``duration``; measure the second half.

    The first half holds the start (the torque-limited acceleration); the
    realised v is the chassis' path length and Omega its heading change,
    each over the second half's time.
    """
    with PhysicsBase(robot, **base) as bench:
        instants = round(duration / bench.odometry_period)
        poses = []
        for _ in range(instants):
            bench.set_command(v, omega)
            bench.step_odometry()
            poses.append(bench.ground_truth()[0])
        period = bench.odometry_period
    xy = np.array([(p.x, p.y) for p in poses[instants // 2:]])
    theta = np.unwrap([p.theta for p in poses[instants // 2:]])
    time = (len(xy) - 1) * period
    realised_v = float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) / time
    realised_omega = float(theta[-1] - theta[0]) / time
    return Probe(realised_v, realised_omega, realised_v / v, realised_omega / omega)


@dataclass(frozen=True)
class Run:
    """A closed loop on a physics base: every odometry instant k."""

    t: FloatArray  # (K,) s
    truth: Pose  # the chassis, fields (K,)
    odometry: Pose  # what the loop was given
    reference: Pose
    command: UnicycleInput  # what the loop sent at t_k
    scale: UnicycleInput  # the estimate (k_Omega, k_v) after t_k (1 without compensation)
    statuses: tuple[Status, ...]
    period: float  # s, one lap of the reference


def track(robot: str, controller: str, compensate: bool = False, laps: float = 3.0,
          settings: Mapping[str, Any] = REAL_ROBOT_TRACKING, **base: Any) -> Run:
    """Run the real-robot loop on ``robot``: ``laps`` laps of its ellipse, started at the robot."""
    loop = real_robot_loop(controller, compensate, settings)
    with PhysicsBase(robot, **base) as bench:
        dt = bench.odometry_period
        reference = anchored_at(REAL_ROBOT_ELLIPSE, bench.odometry()[0])
        period = REAL_ROBOT_ELLIPSE.period
        rows: list[tuple[float, ...]] = []
        statuses = []
        ahead = math.ceil(round(LOOKAHEAD / dt, 9))  # samples ahead of t, as a publisher sends
        for k in range(round(laps * period / dt) + 1):
            t = k * dt
            for when in [(k + i) * dt for i in (range(-ahead, ahead + 1) if k == 0 else [ahead])]:
                pose, u = reference.pose(when), reference.control_input(when)
                loop.add_reference(ReferenceSample(when, Pose(*map(float, pose)),
                                                   UnicycleInput(*map(float, u))))
            measured, truth = bench.odometry()[0], bench.ground_truth()[0]
            output = loop.step(t - bench.odometry_delay, measured)  # stamped when it was true
            command = output.command
            bench.set_command(command.v, command.omega)
            scale = loop.mismatch.scale if loop.mismatch is not None else UnicycleInput(1.0, 1.0)
            want = reference.pose(t)
            rows.append((t, *truth, *measured, *map(float, want), *command, *scale))
            statuses.append(output.status)
            bench.step_odometry()
    columns = np.array(rows).T
    return Run(columns[0], Pose(*columns[1:4]), Pose(*columns[4:7]), Pose(*columns[7:10]),
               UnicycleInput(*columns[10:12]), UnicycleInput(*columns[12:14]), tuple(statuses),
               period)


@dataclass(frozen=True)
class Judged:
    """A run after its first lap, on the truth."""

    rms_position: float  # m
    max_position: float  # m
    rms_heading: float  # rad
    max_heading: float  # rad
    all_ok: bool  # every command a law's (no zero for a reference problem)


def judge(run: Run, after: float | None = None) -> Judged:
    """Judge ``run`` from ``after`` seconds on (default: after its first lap)."""
    after = run.period if after is None else after
    keep = run.t >= after
    pos = position_error(run.truth, run.reference, np)[keep]
    head = np.abs(heading_error(run.truth, run.reference))[keep]
    return Judged(float(np.sqrt(np.mean(pos ** 2))), float(pos.max()),
                  float(np.sqrt(np.mean(head ** 2))), float(head.max()),
                  all(status is Status.OK for status in run.statuses))


@dataclass(frozen=True)
class Estimate:
    """How the estimate of (k_Omega, k_v) behaved: converged value and its spread after."""

    k_omega: float  # the mean over the last lap: the converged value
    k_v: float
    settled_omega: float  # s: from then on k_Omega stays within ``band`` of its converged value
    settled_v: float
    spread_omega: float  # max |k / converged - 1| after the first lap
    spread_v: float


def estimate_behaviour(run: Run, band: float = 0.05) -> Estimate:
    """Return the converged estimate (last lap's mean), when it entered ``band``, its spread."""
    last = run.t >= run.t[-1] - run.period
    after = run.t >= run.period
    out = []
    for values in (run.scale.omega, run.scale.v):
        converged = float(np.mean(values[last]))
        off = np.abs(values / converged - 1.0)
        outside = np.flatnonzero(off > band)
        settled = (0.0 if outside.size == 0 else
                   math.inf if outside[-1] == len(off) - 1 else float(run.t[outside[-1] + 1]))
        out.append((converged, settled, float(off[after].max())))
    (k_omega, settled_omega, spread_omega), (k_v, settled_v, spread_v) = out
    return Estimate(k_omega, k_v, settled_omega, settled_v, spread_omega, spread_v)


def study(robots: Sequence[str] = tuple(ROBOTS), laws: Sequence[str] = LAWS,
          laps: float = 3.0, **base: Any) -> tuple[list[dict], list[dict]]:
    """
    Return the probe rows (one per robot) and the tracking rows (robot x law x compensation).

    ``base`` goes to every :class:`PhysicsBase` (``body_friction_axes``, ...).
    """
    probes, runs = [], []
    for robot in robots:
        result = probe(robot, **base)
        probes.append({'base': robot, 'v (m/s)': result.v, 'Omega (rad/s)': result.omega,
                       'k_v': result.k_v, 'k_Omega': result.k_omega})
        for law in laws:
            for compensate in (False, True):
                run = track(robot, law, compensate, laps, **base)
                judged = judge(run)
                row = {'base': robot, 'law': law, 'compensate': compensate,
                       'RMS pos (m)': judged.rms_position, 'max pos (m)': judged.max_position,
                       'max heading (rad)': judged.max_heading, 'all OK': judged.all_ok}
                if compensate:
                    estimate = estimate_behaviour(run)
                    row.update({'k_Omega est': estimate.k_omega, 'k_v est': estimate.k_v,
                                'within 5 % from (s)': max(estimate.settled_omega,
                                                           estimate.settled_v),
                                'spread after lap 1': max(estimate.spread_omega,
                                                          estimate.spread_v)})
                runs.append(row)
    return probes, runs


def robustness_rows(controllers: Sequence[str], compensate: bool,
                    robots: Sequence[str] = tuple(ROBOTS), laps: float = 3.0) -> list[dict]:
    """
    Return the robustness study's rows (:func:`robustness.table_row`) for the physics bases.

    Each robot is a base named ``physics <robot>``; a run is ``laps`` laps
    of the real-robot loop (:func:`track`), judged after its first lap (the
    goal's judgement); settling and peaks over the whole run.
    """
    rows = []
    for robot in robots:
        for controller in controllers:
            run = track(robot, controller, compensate, laps)
            judged = judge(run)
            metrics = tracking_metrics(run.t, run.truth, run.reference, run.command)
            rows.append(robustness.table_row(f'physics {robot}', controller, robustness.Outcome(
                metrics.settling_time, judged.rms_position, judged.max_position,
                judged.rms_heading, judged.max_heading, metrics.peak_linear_speed,
                metrics.peak_angular_speed)))
    return rows


def markdown(rows: list[dict]) -> str:
    """Format rows as a Markdown table (floats to 3 significant digits)."""
    names = list(dict.fromkeys(name for row in rows for name in row))
    cell = (lambda v: f'{v:.3g}' if isinstance(v, float) else '' if v is None else str(v))
    lines = ['| ' + ' | '.join(names) + ' |', '|' + ' --- |' * len(names)]
    lines += ['| ' + ' | '.join(cell(row.get(name)) for name in names) + ' |' for row in rows]
    return '\n'.join(lines) + '\n'


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='physics_study', description=__doc__.splitlines()[0])
    parser.add_argument('--robots', nargs='+', default=list(ROBOTS), choices=list(ROBOTS))
    parser.add_argument('--laws', nargs='+', default=list(LAWS))
    parser.add_argument('--laps', type=float, default=3.0, help='laps of the ellipse per run')
    parser.add_argument('--body-friction-axes', action='store_true',
                        help="the robot's own friction directions (heading-invariant skid)")
    parser.add_argument('--pyramid', action='store_true',
                        help="Bullet's friction pyramid instead of its cone")
    args = parser.parse_args(None if argv is None else list(argv)[1:])
    probes, runs = study(args.robots, args.laws, args.laps,
                         body_friction_axes=args.body_friction_axes,
                         cone_friction=not args.pyramid)
    sys.stdout.write(markdown(probes) + '\n' + markdown(runs))
    return 0


if __name__ == '__main__':
    sys.exit(main())
