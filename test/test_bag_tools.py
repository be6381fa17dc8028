# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
analyze and replay on good, truncated and corrupted bags.

The good bag is written from the core's simulation (odometry and reference
as nav_msgs/Odometry): analyze must give the metrics of that simulation.
Damaged copies must give exactly one error line and exit 1, never a
traceback or a hang (each run has a time limit).
"""

import shutil
import subprocess

from mcap.reader import make_reader
import pytest
from rosbags.typesys import get_typestore, Stores
from test_bag_format import odometry_message

from unicycle_tracking.bag.metadata import default_qos, TopicRecord
from unicycle_tracking.bag.trajectory import trajectory_from_bag
from unicycle_tracking.bag.writer import BagWriter
from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.sim.simulation import simulate
from unicycle_tracking.processes import executable
from unicycle_tracking.study.metrics import tracking_metrics
from unicycle_tracking.study.paper import PAPER_CASES

STORE = get_typestore(Stores.ROS2_JAZZY)
TIME_LIMIT = 60  # s: a hang fails the test


@pytest.fixture(scope='module')
def simulated():
    case = PAPER_CASES[1]
    return case, simulate(make_controller('kanayama'), case.reference, case.initial_pose,
                          5.0, 0.01)


@pytest.fixture(scope='module')
def good_bag(tmp_path_factory, simulated):
    case, run = simulated
    directory = tmp_path_factory.mktemp('bags') / 'good'
    writer = BagWriter(directory, chunk_size=16384)
    odom = writer.add_topic(TopicRecord('/odom', 'nav_msgs/msg/Odometry', [default_qos()]))
    ref = writer.add_topic(TopicRecord('/reference', 'nav_msgs/msg/Odometry', [default_qos()]))
    u_d = case.reference.control_input(run.t)
    for k, t in enumerate(run.t):
        t_ns = round(t * 1e9)
        applied = (run.command.v[k - 1], run.command.omega[k - 1]) if k else (0.0, 0.0)
        writer.write(ref, bytes(STORE.serialize_cdr(odometry_message(
            t_ns, 'odom', 'reference', float(run.reference.x[k]), float(run.reference.y[k]),
            float(run.reference.theta[k]), float(u_d.v[k]), float(u_d.omega[k])),
            'nav_msgs/msg/Odometry')), t_ns)
        writer.write(odom, bytes(STORE.serialize_cdr(odometry_message(
            t_ns, 'odom', 'base_link', float(run.state.x[k]), float(run.state.y[k]),
            float(run.state.theta[k]), *map(float, applied)), 'nav_msgs/msg/Odometry')), t_ns)
    writer.close()
    return directory


def test_analyze_reproduces_the_simulation_metrics(good_bag, simulated, tmp_path):
    _, run = simulated
    from_bag = trajectory_from_bag(good_bag)
    expected = tracking_metrics(run.t, run.state, run.reference, run.command).as_dict()
    got = tracking_metrics(from_bag.t, from_bag.state, from_bag.reference,
                           from_bag.command).as_dict()
    # quaternions and nanosecond stamps round at 1e-16 rad / 1e-9 s
    assert got == pytest.approx(expected, rel=1e-9, abs=1e-9)
    out = subprocess.run([executable('analyze'), str(good_bag), '--output', str(tmp_path)],
                         capture_output=True, text=True, timeout=TIME_LIMIT)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / 'figure.png').stat().st_size > 10_000
    assert (tmp_path / 'metrics.csv').read_text().count('\n') == 2


def chunk_middle(mcap, fraction):
    """Return the middle of the chunk that starts nearest ``fraction`` of the file (offset)."""
    with open(mcap, 'rb') as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    target = mcap.stat().st_size * fraction
    chunk = min(chunks, key=lambda c: abs(c.chunk_start_offset - target))
    return chunk.chunk_start_offset + chunk.chunk_length // 2


def damaged_copies(good_bag, root):
    (mcap,) = good_bag.glob('*.mcap')
    size = mcap.stat().st_size
    cases = {}
    for fraction in (0.0, 0.1, 0.5, 0.9, 0.999):
        cases[f'truncated-{fraction}'] = ('truncate', int(size * fraction))
    for fraction in (0.0005, 0.95):  # the header; the summary
        cases[f'flipped-{fraction}'] = ('flip', int(size * fraction))
    for fraction in (0.3, 0.6):  # inside a compressed chunk
        cases[f'flipped-chunk-{fraction}'] = ('flip', chunk_middle(mcap, fraction))
    cases['metadata-garbage'] = ('metadata', 0)
    for name, (kind, offset) in cases.items():
        copy = root / name
        shutil.copytree(good_bag, copy)
        (target,) = copy.glob('*.mcap')
        data = bytearray(target.read_bytes())
        if kind == 'truncate':
            target.write_bytes(bytes(data[:offset]))
        elif kind == 'flip':
            for i in range(offset, min(offset + 8, len(data))):
                data[i] ^= 0xFF
            target.write_bytes(bytes(data))
        else:
            (copy / 'metadata.yaml').write_text('rosbag2_bagfile_information: [\n  : :')
        yield name, copy


@pytest.mark.parametrize('tool', ['analyze', 'replay'])
def test_damaged_bags_give_one_error_line(good_bag, tmp_path, tool):
    outcomes = {}
    for name, copy in damaged_copies(good_bag, tmp_path):
        args = [executable(tool), str(copy)]
        if tool == 'replay':
            args += ['--rate', '100', '--start-delay', '0']
        out = subprocess.run(args, capture_output=True, text=True, timeout=TIME_LIMIT)
        assert 'Traceback' not in out.stderr + out.stdout, f'{name}:\n{out.stderr}'
        outcomes[name] = out.returncode
        if out.returncode != 0:
            assert out.returncode == 1, f'{name}: {out.returncode}'
            assert len(out.stderr.strip().splitlines()) == 1, f'{name}:\n{out.stderr}'
            assert out.stderr.startswith(f'{tool}: '), out.stderr
    # Every truncation and every flip inside the compressed chunks must be caught.
    caught = {name for name, rc in outcomes.items() if rc != 0}
    assert {n for n in outcomes if n.startswith('truncated')} <= caught, outcomes
    assert {'flipped-chunk-0.3', 'flipped-chunk-0.6', 'metadata-garbage'} <= caught, outcomes
