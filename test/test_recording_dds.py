# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Recorder, experiment runner and replay with the installed executables over DDS.

* experiment: a short lockstep run, twice: the same numbers both times; its
  bag passes both readers and holds what the recorder says it received.
* a failing node makes the run fail with that node's log.
* record -> replay -> record gives the same messages, byte for byte, in order.
* SIGTERM finishes the bag; SIGKILL leaves one that recover_bag repairs.
"""

import csv
import io
import os
import re
import resource
import signal
import subprocess
import time

from diagnostic_msgs.msg import DiagnosticArray
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from ros_harness import Probe
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from test_bag_format import assert_bag_readable

from unicycle_tracking.bag.reader import Bag
from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.sim.simulation import simulate
from unicycle_tracking.experiment import CONTROLLER_TOPICS, run_one, RunFailed, RunSpec
from unicycle_tracking.nodes.recorder import Recorder
from unicycle_tracking.processes import executable, NodeProcess, share_file
from unicycle_tracking.ros.background import BackgroundNode
from unicycle_tracking.study.metrics import tracking_metrics
from unicycle_tracking.study.paper import PAPER_CASES
import yaml

pytestmark = pytest.mark.dds


@pytest.fixture(scope='module')
def experiment_runs(tmp_path_factory):
    """Run the same configuration as four processes, then as one stack process."""
    outputs = []
    for attempt, mode in enumerate(([], ['--one-process'])):
        output = tmp_path_factory.mktemp(f'experiment{attempt}')
        done = subprocess.run([executable('experiment'), '--output', str(output), '--origins',
                               '3_3', '--controllers', 'ramsete', '--duration', '3', *mode],
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stdout + done.stderr
        outputs.append(output)
    return outputs


def test_experiment_is_the_same_in_one_process_and_matches_the_offline_simulation(
        experiment_runs):
    first, second = ((o / 'summary.csv').read_text() for o in experiment_runs)
    assert first == second and 'ramsete' in first
    row = next(csv.DictReader(io.StringIO(first)))
    case = PAPER_CASES[1]
    offline = simulate(make_controller('ramsete'), case.reference, case.initial_pose, 3.0, 0.01)
    expected = tracking_metrics(offline.t, offline.state, offline.reference, offline.command)
    # The lockstep run equals the offline one to 1e-6 at every step (test_closed_loop_dds),
    # so integrals over 3 s agree to a few 1e-6.
    for name, value in expected.as_dict().items():
        assert float(row[name]) == pytest.approx(value, rel=1e-5, abs=1e-5), name


def test_experiment_writes_its_outputs(experiment_runs):
    run = experiment_runs[0] / 'runs' / 'origin_3_3_ramsete'
    assert (run / 'figure.png').stat().st_size > 10_000
    assert (experiment_runs[0] / 'origin_3_3.png').stat().st_size > 10_000
    assert (experiment_runs[0] / 'summary.md').read_text().startswith('| origin |')


def test_experiment_bag_passes_both_readers_and_counts_match_the_recorder(experiment_runs):
    run = experiment_runs[0] / 'runs' / 'origin_3_3_ramsete'
    via_rosbags, _ = assert_bag_readable(run / 'bag')
    log = (run / 'logs' / 'recorder.log').read_text()
    received = int(re.search(r'wrote .* \((\d+) messages', log).group(1))
    assert received == len(via_rosbags)
    with Bag(run / 'bag') as bag:
        topics = bag.topics
    for topic in ('/odom', '/reference', '/cmd_vel', '/clock', '/tracking_error',
                  '/tracking_error_metrics', '/reference_path'):
        assert topics[topic].message_count > 0, topic
    assert topics['/odom'].message_count >= 301  # 3 s at 100 Hz, step 0 maybe re-sent


def _recorded_once(bag):
    """Return each topic's messages as stored, one re-sent unchanged kept where it came first."""
    topics, seen = {}, set()
    with Bag(bag) as opened:
        for message in opened.raw_messages():
            if (message.topic, message.data) not in seen:  # a lockstep start re-sends
                seen.add((message.topic, message.data))
                topics.setdefault(message.topic, []).append(message)
    return topics


def test_the_stack_in_process_records_what_dds_would_have_delivered(tmp_path):
    """
    ``use_intra_process_comms`` (the default) changes nothing in a lockstep stack's bag.

    Every topic holds the same messages in the same order, received at the
    same simulated time; only a reference sample (published ahead, at
    ``lookahead``) is logged when it is published instead of when the
    recorder took it from its queue behind other events.
    """
    bags = {}
    for in_process in (True, False):
        bag = tmp_path / f'in_process_{in_process}'
        hints = ','.join(CONTROLLER_TOPICS)
        with NodeProcess('stack', '--params-file',
                         str(share_file('config', 'paper_origin_3_3.yaml')), '-p', 'record:=true',
                         '-p', f'output:={bag}', '-p', f'topic_types:=[{hints}]',
                         '-p', 'duration:=3.0', '-p', 'wait_for_subscribers:=2',
                         '-p', f'use_intra_process_comms:={str(in_process).lower()}') as stack:
            assert stack.wait(timeout=120) == 0, stack.log()
        bags[in_process] = _recorded_once(bag)
    ours, theirs = bags[True], bags[False]
    assert set(ours) == set(theirs) and '/tracking_error_metrics' in ours
    assert len(ours['/odom']) == 301
    for topic in theirs:
        assert [m.data for m in ours[topic]] == [m.data for m in theirs[topic]], topic
        if topic != '/reference':
            assert ([m.log_time_ns for m in ours[topic]]
                    == [m.log_time_ns for m in theirs[topic]]), topic


def test_a_node_that_dies_fails_the_run_with_its_log(tmp_path):
    with pytest.raises(RunFailed, match="parameter 'controller': got 'pid'"):
        run_one(RunSpec('3_3', 'pid', 1.0), tmp_path / 'run', lambda total: None)


def recorder_progress(probe, topic):
    """Return a function: the messages on ``topic`` the recorder says it has written."""
    arrays = probe.record(DiagnosticArray, '/diagnostics')

    def written():
        with probe.lock:
            counts = [kv.value for array in arrays for status in array.status
                      if status.name == '/recorder: recording'
                      for kv in status.values if kv.key == f'messages on {topic}']
        return int(counts[-1]) if counts else 0
    return written


def test_record_replay_record_gives_the_same_messages(experiment_runs, tmp_path):
    source = experiment_runs[0] / 'runs' / 'origin_3_3_ramsete' / 'bag'
    with NodeProcess('recorder', '-p', f'output:={tmp_path / "again"}') as recorder:
        # replay waits (--start-delay) until its publishers have subscribers, which the
        # recorder creates as it discovers them, and for every acknowledgement at exit
        replay = subprocess.run([executable('replay'), str(source), '--rate', '5',
                                 '--start-delay', '20'],
                                capture_output=True, text=True, timeout=120)
        assert replay.returncode == 0, replay.stderr
        assert recorder.stop() == 0, recorder.log()
    with Bag(source) as a, Bag(tmp_path / 'again') as b:
        assert set(a.topics) == set(b.topics), recorder.log()
        for topic in a.topics:
            original = [m.data for m in a.raw_messages([topic])]
            again = [m.data for m in b.raw_messages([topic])]
            assert again == original, topic


def test_sigterm_finishes_the_bag_and_existing_output_is_refused(tmp_path):
    with Probe() as probe, NodeProcess('reference_publisher') as publisher, \
            NodeProcess('recorder', '-p', f'output:={tmp_path / "bag"}') as recorder:
        written = recorder_progress(probe, '/reference')
        probe.wait_for(lambda: written() > 100, 30, '100 reference samples recorded')
        reported = written()
        assert recorder.stop(signal.SIGTERM) == 0, recorder.log()
        publisher.stop()
    via_rosbags, _ = assert_bag_readable(tmp_path / 'bag')
    assert len(via_rosbags) >= reported  # what the recorder reported written is in the bag
    with NodeProcess('recorder', '-p', f'output:={tmp_path / "bag"}') as again:
        assert again.wait(timeout=30) == 2
        assert again.log().strip().splitlines() == [
            f"recorder: parameter 'output': {tmp_path / 'bag'} exists already; set "
            'overwrite:=true to replace it']


def test_a_message_taken_after_its_publisher_left_keeps_the_offered_qos(tmp_path):
    # A stack stopping (Ctrl-C) destroys its publishers while their last
    # messages wait in the recorder's queue: the bag still describes them with
    # the QoS offered when the recorder subscribed (an empty list was written).
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    recorder = Recorder(context=context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'bag')),
        Parameter('topics', value=['/leaving'])])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    try:
        with Probe() as probe:
            publisher = probe.publisher(String, '/leaving')
            while '/leaving' not in recorder.records or not publisher.get_subscription_count():
                executor.spin_once(timeout_sec=0.05)
            publisher.publish(String(data='last words'))
            probe.node.destroy_publisher(publisher)
            probe.wait_for(lambda: not recorder.get_publishers_info_by_topic('/leaving'), 10.0,
                           'the recorder sees the publisher gone')
            deadline = time.monotonic() + 10.0
            while not recorder.writer.message_count and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
        recorder.on_exit()
    finally:
        executor.shutdown()
        recorder.destroy_node()
        rclpy.try_shutdown(context=context)
    assert recorder.failure is None
    via_rosbags, _ = assert_bag_readable(tmp_path / 'bag')
    assert len(via_rosbags) == 1
    info = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    (topic,) = info['rosbag2_bagfile_information']['topics_with_message_count']
    (offered,) = topic['topic_metadata']['offered_qos_profiles']
    assert offered['reliability'] == 'reliable' and offered['durability'] == 'volatile'


def test_sigkill_leaves_a_bag_that_recover_bag_repairs(tmp_path):
    with NodeProcess('reference_publisher') as publisher, \
            NodeProcess('recorder', '-p', f'output:={tmp_path / "bag"}', '-p',
                        'chunk_size:=4096', '-p', 'flush_period:=0.2') as recorder, \
            Probe() as probe:
        written = recorder_progress(probe, '/reference')  # reported at every flush
        probe.wait_for(lambda: written() > 300, 30, '300 reference samples recorded')
        flushed = written()
        probe.wait_for(lambda: written() > flushed, 30, 'a flush more')
        recorder.process.kill()
        recorder.process.wait()
        publisher.stop()
    assert not (tmp_path / 'bag' / 'metadata.yaml').exists()
    done = subprocess.run([executable('recover_bag'), str(tmp_path / 'bag')],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    kept = int(re.search(r'recovered (\d+) messages', done.stdout).group(1))
    via_rosbags, _ = assert_bag_readable(tmp_path / 'bag')
    assert kept == len(via_rosbags) > 100  # ~3 s at 100 Hz, less the last chunk


def test_replay_topic_selection_clock_and_loop(experiment_runs, tmp_path):
    source = experiment_runs[0] / 'runs' / 'origin_3_3_ramsete' / 'bag'
    with Bag(source) as bag:
        recorded_odometry = bag.topics['/odom'].message_count
    with NodeProcess('recorder', '-p', f'output:={tmp_path / "selected"}',
                     '-p', 'topics:=[odom, /clock]') as recorder:
        done = subprocess.run([executable('replay'), str(source), '--rate', '5', '--topics',
                               '/odom', '--clock', '--start-delay', '20'],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        assert recorder.stop() == 0, recorder.log()
    with Bag(tmp_path / 'selected') as bag:
        assert set(bag.topics) == {'/odom', '/clock'}
        assert bag.topics['/odom'].message_count == recorded_odometry
        # one /clock per replayed message, from the recorded receive times
        assert bag.topics['/clock'].message_count == recorded_odometry
    looped = subprocess.Popen([executable('replay'), str(source), '--rate', '10', '--topics',
                               '/odom', '--loop', '--start-delay', '20'],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    with Probe() as probe, NodeProcess('recorder', '-p', f'output:={tmp_path / "looped2"}',
                                       '-p', 'topics:=[odom]') as recorder:
        # the recorder's own progress on /diagnostics, not a time: its reader may match the
        # replay's writer seconds late on a loaded machine
        written = recorder_progress(probe, '/odom')
        probe.wait_for(lambda: written() > 2 * recorded_odometry, 60,
                       'the looped bag recorded more than twice')
        looped.send_signal(signal.SIGINT)
        assert looped.wait(timeout=30) == 0, looped.stderr.read()
        reported = written()
        assert recorder.stop() == 0, recorder.log()
    with Bag(tmp_path / 'looped2') as bag:
        assert bag.topics['/odom'].message_count >= reported > 2 * recorded_odometry


def limit_file_size(limit):
    """preexec_fn: files larger than ``limit`` bytes fail with EFBIG (like a full disk)."""
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_a_write_failure_stops_the_recorder_with_one_line_and_keeps_the_bag(tmp_path):
    bag = tmp_path / 'bag'
    with NodeProcess('reference_publisher', '-p', 'rate_hz:=500.0') as publisher:
        recorder = subprocess.Popen(
            [executable('recorder'), '--ros-args', '-p', f'output:={bag}', '-p',
             'chunk_size:=4096', '-p', 'flush_period:=0.1'],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            preexec_fn=limit_file_size(64 * 1024))
        try:
            _, stderr = recorder.communicate(timeout=120)  # it stops by itself
        finally:
            recorder.kill()
        publisher.stop()
    assert recorder.returncode == 1, stderr
    assert 'Traceback' not in stderr
    errors = [line for line in stderr.splitlines() if line.startswith('recorder: ')]
    assert errors == [f'recorder: cannot write {bag / "bag_0.mcap"}: File too large; the '
                      f'complete chunks written before it are in {bag / "bag_0.mcap"}: free '
                      f'space, then run recover_bag {bag}'], stderr
    done = subprocess.run([executable('recover_bag'), str(bag)], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    via_rosbags, _ = assert_bag_readable(bag)
    assert len(via_rosbags) > 100  # about 60 KiB of 4 KiB chunks were complete


def test_an_output_that_cannot_be_created_is_one_line_at_start(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    with NodeProcess('recorder', '-p', f'output:={blocker / "bag"}') as recorder:
        assert recorder.wait(timeout=30) == 1
        assert recorder.log().strip().splitlines() == [
            f'recorder: cannot create {blocker / "bag"}: Not a directory']


def _experiment_interrupted(tmp_path, send):
    """
    Start a two-run experiment, interrupt it during the second run; return what is left.

    The second run is under way once this probe has heard its /clock pass
    1 s: it must discover the run's new simulator first. A run of 8 s ended
    in lockstep (about 1.5 s of wall time) before that, once in the suite;
    20 s give it about 3.5 s.
    """
    output = tmp_path / 'out'
    stale = output / 'runs' / 'origin_0_0_spatial'  # an earlier invocation's leftover
    stale.mkdir(parents=True)
    second = output / 'runs' / 'origin_3_3_ramsete'
    with BackgroundNode('interrupt_probe') as probe:  # in this test's domain, as the runs
        clock = []
        probe.node.create_subscription(
            Clock, '/clock', lambda msg: clock.append((second / 'logs').exists()
                                                      and msg.clock.sec >= 1), 10)
        process = subprocess.Popen(
            [executable('experiment'), '--output', str(output), '--origins', '3_3',
             '--controllers', 'kanayama', 'ramsete', '--duration', '20',
             '--domain-id', os.environ['ROS_DOMAIN_ID']],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            deadline = time.monotonic() + 180
            while not any(clock):  # run 2 under way: its clock has passed 1 s
                assert process.poll() is None, process.communicate()
                assert time.monotonic() < deadline, 'the second run did not start'
                time.sleep(0.05)
            assert not stale.exists()  # cleared: this invocation owns the output
            send(process)
            started = time.monotonic()
            stdout, stderr = process.communicate(timeout=30)
            stopped_in = time.monotonic() - started
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
    return output, second, process, stdout, stderr, stopped_in


@pytest.mark.parametrize('how', ['ctrl-c', 'sigterm'])
def test_experiment_stops_cleanly_on_ctrl_c_and_sigterm(tmp_path, how):
    def send(process):
        if how == 'ctrl-c':  # a terminal signals the whole foreground process group
            os.killpg(process.pid, signal.SIGINT)
        else:  # kill PID: the runner alone, which must stop its nodes itself
            process.send_signal(signal.SIGTERM)
    output, second, process, stdout, stderr, stopped_in = _experiment_interrupted(tmp_path, send)
    assert process.returncode == 130, stdout + stderr
    assert stopped_in < 20.0
    assert 'Traceback' not in stdout + stderr
    (line,) = [line for line in stderr.splitlines() if line.startswith('experiment: ')]
    signame = 'SIGINT' if how == 'ctrl-c' else 'SIGTERM'
    assert line.startswith(f'experiment: interrupted by {signame} during origin_3_3_ramsete')
    assert '1 of 2 runs done' in line
    # the run already done keeps its figure and its row
    assert (output / 'runs' / 'origin_3_3_kanayama' / 'figure.png').exists()
    rows = list(csv.DictReader((output / 'summary.csv').open()))
    assert [row['controller'] for row in rows] == ['kanayama']
    # the interrupted run's bag was finished by its recorder
    via_rosbags, _ = assert_bag_readable(second / 'bag')
    assert via_rosbags
    # no node is left behind: the runner's process group (its nodes') is empty
    with pytest.raises(ProcessLookupError):
        os.killpg(process.pid, 0)


def test_bad_durations_are_refused():
    for bad in ('nan', 'inf', '-1', '0', 'soon'):
        done = subprocess.run([executable('experiment'), '--duration', bad],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 2, bad
        assert 'argument --duration' in done.stderr.splitlines()[-1], done.stderr


def test_a_robustness_run_over_ros_equals_the_offline_study(tmp_path):
    """
    The robustness study as a lockstep ROS run: turning loss, Kanayama, compensate_mismatch.

    Without noise the simulator, controller and reference over DDS are the offline
    study's loop step for step, so the judged figures agree to rounding.
    """
    import dataclasses

    from unicycle_tracking.experiment import judge_robustness_run
    from unicycle_tracking.study import robustness
    spec = RunSpec('', 'kanayama', 20.0, 'turning loss 30 %', compensate=True)
    bag = run_one(spec, tmp_path / 'run', lambda total: None, one_process=True)
    ros = judge_robustness_run(bag)
    offline = robustness.run('kanayama', robustness.BASES['turning loss 30 %'], duration=20.0,
                             compensate=True)
    for name, value in dataclasses.asdict(offline).items():
        assert getattr(ros, name) == pytest.approx(value, rel=1e-6, abs=1e-9), name
