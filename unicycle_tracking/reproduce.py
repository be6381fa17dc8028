# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Offline reproduction of the paper's Section 6, without ROS.

``reproduce_paper --output DIR`` simulates both ellipse origins with every
controller and writes ``DIR/<origin>.png`` (the four panels) and
``DIR/metrics.md`` / ``DIR/metrics.csv``, and ``DIR/rate_map.png``: the
spatial law's linearised decay rate for every error origin on a grid
around the paper's ellipse (the paper's open question), and
``DIR/planner_path.png``: a planner-style path driven with turns in place.
With
``--robustness`` it runs the robustness study instead
(:mod:`unicycle_tracking.study.robustness`: every controller on the real-robot
ellipse, on bases with each impairment alone and all of them, judged on the
truth, and the physics bases of :mod:`unicycle_tracking.study.physics.measure`
as rows ``physics <robot>``) into ``DIR/robustness.md`` / ``.csv``, and again
with ``compensate_mismatch`` into ``robustness_compensated``.
With ``--reading NAME`` it reproduces one reading of the paper's Figure 6
claim (:mod:`unicycle_tracking.study.paper_readings`) into
``DIR/reading_<NAME>_<run>.png`` and ``DIR/reading_<NAME>.md`` / ``.csv``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Sequence

import numpy as np

from unicycle_tracking.core.control.controllers import CONTROLLERS, make_controller
from unicycle_tracking.core.control.error_origin import FollowingOrigin
from unicycle_tracking.core.control.feedforward import FEEDFORWARD_MODES
from unicycle_tracking.core.control.limits import CommandLimits
from unicycle_tracking.core.control.linearisation import floquet_decay_rates
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop.tracking import TrackingLoop
from unicycle_tracking.core.sim.simulation import run_node_loop, simulate, Trajectory
from unicycle_tracking.core.sim.unicycle_model import UnicycleModel
from unicycle_tracking.core.trajectory.path_timing import MotionLimits, time_path
from unicycle_tracking.study import robustness
from unicycle_tracking.study.metrics import tracking_metrics
from unicycle_tracking.study.paper import PAPER_CASES, PAPER_DURATION, PAPER_RATE_HZ
from unicycle_tracking.study.paper_readings import reading, READINGS
from unicycle_tracking.study.physics import measure
from unicycle_tracking.study.plotting import four_panel_figure, rate_map_figure, robustness_figure
from unicycle_tracking.study.report import write_tables


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='reproduce_paper', description=__doc__.splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--output', type=Path, default=Path('output/offline'),
                        help='directory for the figures and the metrics table')
    parser.add_argument('--controllers', nargs='+', default=sorted(CONTROLLERS),
                        choices=sorted(CONTROLLERS), help='controllers to compare')
    parser.add_argument('--rate', type=float, default=PAPER_RATE_HZ, help='control rate (Hz)')
    parser.add_argument('--duration', type=float, default=PAPER_DURATION, help='seconds')
    parser.add_argument('--feedforward', default='continuous', choices=FEEDFORWARD_MODES,
                        help='feed-forward of the reference input')
    parser.add_argument('--robustness', action='store_true',
                        help='run the robustness study (real-robot ellipse, impaired bases)')
    parser.add_argument('--reading', choices=READINGS,
                        help="reproduce one reading of the paper's Figure 6 claim (the (3, 3) "
                        'ellipse converging slower) instead: the printed inputs integrated, or '
                        'high gains at a small step')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.reading:
        write_reading(args.reading, args.controllers, args.output)
        return 0
    if args.robustness:
        bars = []
        for compensate, name in ((False, 'robustness'), (True, 'robustness_compensated')):
            rows = robustness.study(tuple(args.controllers), compensate=compensate)
            rows += physics_rows(args.controllers, compensate)
            md_path, _ = write_tables(rows, args.output / name)
            print(f'{name}:\n{md_path.read_text()}', end='')
            bars += [{'base': r['base'], 'controller': r['controller'],
                      'compensated': compensate, 'rms_position': r['RMS pos (m)']}
                     for r in rows]
        print(f'wrote {robustness_figure(bars, args.output / "robustness.png")}')
        return 0
    rows = []
    for case in PAPER_CASES:
        runs = {}
        for name in args.controllers:
            run = simulate(make_controller(name), case.reference, case.initial_pose,
                           args.duration, 1.0 / args.rate, args.feedforward)
            runs[name] = run
            metrics = tracking_metrics(run.t, run.state, run.reference, run.command)
            rows.append({'origin': case.label, 'controller': name, **metrics.as_dict()})
        figure = four_panel_figure(runs, f'Ellipse centred at {case.origin}, offline',
                                   args.output / f'{case.label}.png')
        print(f'wrote {figure}')
    md_path, _ = write_tables(rows, args.output / 'metrics')
    print(md_path.read_text(), end='')
    print(f'wrote {write_rate_map(args.output / "rate_map.png")}')
    print(f'wrote {write_planner_path(args.output / "planner_path.png", args.controllers)}')
    return 0


def physics_rows(controllers: Sequence[str], compensate: bool) -> list[dict]:
    """Return the robustness rows of the physics bases, or none (one line) without pybullet."""
    try:
        return measure.robustness_rows(controllers, compensate)
    except ImportError as error:
        print(f'reproduce_paper: no physics bases in the robustness tables: pybullet is not '
              f'installed ({error})', file=sys.stderr)
        return []


READING_DURATION = {'printed-inputs': 60.0, 'high-gains': 30.0}


def write_reading(name: str, controllers: Sequence[str], output: Path) -> None:
    """
    Simulate a reading's runs; write a figure per run and ``reading_<name>.md`` / ``.csv``.

    The spatial law gets the reading's gain (k_omega = k_v = k); the
    body-fixed laws keep theirs (they do not depend on the centre).
    """
    rows = []
    for run in reading(name):
        runs = {}
        for controller in controllers:
            gains = {'k_omega': run.gain, 'k_v': run.gain} if controller == 'spatial' else {}
            result = simulate(make_controller(controller, **gains), run.reference,
                              run.initial_pose, READING_DURATION[name], run.dt)
            runs[controller] = result
            metrics = tracking_metrics(result.t, result.state, result.reference,
                                       result.command)
            rows.append({'run': run.label, 'controller': controller,
                         'gain': run.gain if controller == 'spatial' else 'own', 'dt': run.dt,
                         **metrics.as_dict()})
        figure = four_panel_figure(runs, f'Reading {name}: {run.label}',
                                   output / f'reading_{name}_{run.label}.png')
        print(f'wrote {figure}')
    md_path, _ = write_tables(rows, output / f'reading_{name}')
    print(md_path.read_text(), end='')


PLANNER_PATH = ((0.0, 0.0), (6.0, 0.0), (6.0, 4.0), (0.0, 4.0), (0.0, 0.0))


def write_planner_path(path: Path, controllers: Sequence[str]) -> Path:
    """
    Track a planner-style path (20 m, 90 degree corners) as the node does, from 2 cm off.

    The path is timed at 80 % of a base's limits (core.path_timing) and the
    controller commands within them (v 0.5 m/s, dv/dt 0.5 m/s^2, Omega 1
    rad/s, dOmega/dt 2 rad/s^2).
    """
    reference = time_path(PLANNER_PATH, MotionLimits(0.4, 0.4, 0.8, 0.8), start_heading=0.0)
    limits = CommandLimits(1.0, 0.5, 2.0, 0.5, 0.5)
    runs = {}
    for name in controllers:
        loop = TrackingLoop(make_controller(name), feedforward='discrete', limits=limits,
                            origin=FollowingOrigin())
        model = UnicycleModel(Pose(0.0, 0.02, 0.02), cmd_timeout=1.0)
        run = run_node_loop(loop, model, reference, reference.period + 2.0, 0.01)
        runs[name] = Trajectory(run.t, run.state, run.reference,
                                UnicycleInput(run.command.omega[:-1], run.command.v[:-1]))
    return four_panel_figure(runs, 'Planner-style path, turns in place, from 2 cm off '
                             '(offline, as the node runs)', path)


def write_rate_map(path: Path, half_width: float = 8.0, cells: int = 33) -> Path:
    """Map the decay rate over error origins around the paper's ellipse (centred at 0)."""
    reference = PAPER_CASES[0].reference
    xs = ys = np.linspace(-half_width, half_width, cells)
    grid_x, grid_y = np.meshgrid(xs, ys)
    rates = floquet_decay_rates(reference, np.stack([grid_x.ravel(), grid_y.ravel()], -1),
                                steps=1000).reshape(grid_x.shape)
    lap = reference.pose(np.linspace(0.0, reference.period, 400))
    return rate_map_figure((lap.x, lap.y), xs, ys, rates,
                           "Spatial law's decay rate by error origin, paper ellipse", path)


if __name__ == '__main__':
    sys.exit(main())
