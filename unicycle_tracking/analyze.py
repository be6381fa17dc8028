# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
analyze: a bag with a reference and an odometry topic -> four panels and metrics.

Works on bags recorded here or on a robot (topic names are options). A
corrupt or truncated bag gets one error line and exit code 1.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Sequence

from unicycle_tracking.bag.reader import BagError
from unicycle_tracking.bag.trajectory import trajectory_from_bag
from unicycle_tracking.study.metrics import tracking_metrics
from unicycle_tracking.study.plotting import four_panel_figure
from unicycle_tracking.study.report import markdown_table, write_tables


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='analyze', description=__doc__.strip().split('\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('bag', type=Path, help='rosbag2 bag directory (MCAP or SQLite)')
    parser.add_argument('--odom-topic', default='/odom', help='nav_msgs/Odometry of the robot')
    parser.add_argument('--reference-topic', default='/reference',
                        help='nav_msgs/Odometry of the reference')
    parser.add_argument('--output', type=Path, default=None,
                        help='directory for figure.png and metrics.md/.csv (default: the bag)')
    parser.add_argument('--label', default=None, help='name of the run in figure and table')
    parser.add_argument('--position-tolerance', type=float, default=0.05,
                        help='settling tolerance (m)')
    parser.add_argument('--heading-tolerance', type=float, default=0.05,
                        help='settling tolerance (rad)')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        run = trajectory_from_bag(args.bag, args.odom_topic, args.reference_topic)
    except BagError as error:
        print(f'analyze: {error}', file=sys.stderr)
        return 1
    label = args.label or args.bag.name
    output = args.output or args.bag
    figure = four_panel_figure({label: run}, f'{label}', output / 'figure.png')
    metrics = tracking_metrics(run.t, run.state, run.reference, run.command,
                               args.position_tolerance, args.heading_tolerance)
    rows = [{'run': label, **metrics.as_dict()}]
    write_tables(rows, output / 'metrics')
    print(markdown_table(rows), end='')
    print(f'figure: {figure}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
