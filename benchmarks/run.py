# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Run the benchmarks and print one markdown table (``tools/bench``).

Every figure is a ratio against a baseline measured in the same run: these
machines are noisy. ``--quick`` shortens the latency runs (1,000 cycles);
``--source DIR`` runs benchmark 9's nodes as modules from that source tree
(e.g. a git worktree of another commit) instead of the installed executables.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import platform
import sys

from benchmarks import bench_core, bench_cpu, bench_ros
from unicycle_tracking.ros.domain import isolate
from unicycle_tracking.study.report import markdown_table


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='bench', description=__doc__.strip().split('\n')[0])
    parser.add_argument('--quick', action='store_true', help='1,000 latency cycles, not 10,000')
    parser.add_argument('--only', nargs='+', type=int, choices=range(1, 10),
                        default=range(1, 10), help='benchmark numbers to run')
    parser.add_argument('--source', type=Path, default=None,
                        help="benchmark 9: run the nodes from this source tree's modules")
    args = parser.parse_args(argv)
    isolate()
    cycles = 1000 if args.quick else 10000
    jobs = {1: bench_core.control_law, 2: bench_core.batch_simulation,
            3: lambda: bench_ros.loop_latency(cycles), 4: bench_ros.lockstep_speed,
            5: bench_ros.recorder_throughput, 6: bench_ros.fleet,
            7: lambda: bench_ros.fleet_in_one_process((1, 10, 20, 30, 40, 50))
            + bench_ros.fleet_in_one_process((50, 60), processes=2)
            + bench_ros.fleet_in_one_process((50,), processes=2, intra_process=False)
            + bench_ros.fleet_in_one_process((40,), own_simulator=True),
            8: bench_core.best_origin,
            9: lambda: bench_cpu.cpu_at_rest_and_tracking(args.source)}
    rows = []
    for number in args.only:
        print(f'running benchmark {number} ...', file=sys.stderr, flush=True)
        rows += [vars(row) for row in jobs[number]()]
    print(f'machine: {platform.processor() or platform.machine()}, {platform.python_version()}, '
          f'{__import__("os").cpu_count()} cores')
    print(markdown_table(rows), end='')
    return 0


if __name__ == '__main__':
    sys.exit(main())
