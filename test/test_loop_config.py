# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The loop's configuration in the core: one construction, keyword-only, the origin search."""

import math
import pickle
import threading

import numpy as np
import pytest

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.error_origin import AutoOrigin, DEFAULT_RADIUS, FollowingOrigin
from unicycle_tracking.core.geometry.se2 import Pose
from unicycle_tracking.core.loop import loop_config
from unicycle_tracking.core.loop.gate import GateConfig
from unicycle_tracking.core.loop.health import Level, TrackingHealth
from unicycle_tracking.core.loop.origin_search import OriginSearch
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.loop.tracking import TrackingLoop
from unicycle_tracking.core.trajectory.references import Ellipse
from unicycle_tracking.study.physics import measure


def test_the_defaults_build_the_documented_loop():
    loop = loop_config.loop_of({})
    assert loop.controller.name == 'spatial' and loop.feedforward == 'discrete'
    assert type(loop.origin) is FollowingOrigin and loop.origin.radius == DEFAULT_RADIUS
    assert loop.mismatch is None and loop.reference_timeout == 0.5
    limits = loop.limits
    assert all(math.isinf(v) for v in (
        limits.max_angular_speed, limits.max_linear_speed, limits.max_angular_acceleration,
        limits.max_linear_acceleration, limits.max_linear_deceleration))  # none


def test_the_physics_study_builds_the_nodes_loop_from_the_file_settings():
    loop = measure.real_robot_loop('kanayama', compensate=True)
    settings = measure.REAL_ROBOT_TRACKING
    assert loop.controller.name == 'kanayama' and loop.mismatch is not None
    assert loop.mismatch.delay == settings['base_delay']
    assert loop.limits.max_linear_speed == settings['max_linear_speed']
    assert loop.limits.max_linear_deceleration == settings['max_linear_deceleration']
    assert loop.limits.allow_reversing is settings['allow_reversing']
    assert loop.reference_timeout == settings['reference_timeout']


def test_loop_and_gate_settings_are_named_at_construction():
    with pytest.raises(TypeError):
        TrackingLoop(make_controller('spatial'), 'discrete')
    with pytest.raises(TypeError):
        GateConfig(0.5)


@pytest.mark.parametrize('wait, sim_time, waits', [
    ('auto', True, True), ('auto', False, False), (True, False, True), (False, True, False)])
def test_the_gate_waits_for_the_reference_as_the_mode_says(wait, sim_time, waits):
    values = {**loop_config.default_values(), 'wait_for_reference': wait, 'rate_hz': 50.0}
    gate = loop_config.gate_config(loop_config.tracking_config(values), sim_time)
    assert gate.wait_for_reference is waits and gate.sim_time is sim_time
    assert gate.command_period == pytest.approx(0.02)


def test_a_bad_value_is_refused_naming_its_parameter():
    values = {**loop_config.default_values(), 'max_linear_acceleration': 0.01}
    with pytest.raises(ValueError, match="parameter 'max_linear_acceleration'"):
        loop_config.tracking_config(values)


# --- the origin search -----------------------------------------------------
ELLIPSE = Ellipse(semi_axes=(1.0, 1.5), angular_frequency=0.3)


def lap_bytes(count: int = 101) -> bytes:
    """Return one lap of the ellipse (timed poses) as the test's decoder reads it."""
    t = np.linspace(0.0, ELLIPSE.period, count)
    return pickle.dumps((t, ELLIPSE.pose(t)))


def auto_loop(law: str = 'spatial') -> TrackingLoop:
    loop = TrackingLoop(make_controller(law), origin=AutoOrigin(DEFAULT_RADIUS))
    start = ELLIPSE.pose(0.0)
    loop.add_reference(ReferenceSample(0.0, Pose(float(start.x), float(start.y),
                                                 float(start.theta)), ELLIPSE.control_input(0.0)))
    return loop


def finished(search: OriginSearch, loop: TrackingLoop):
    """Poll until the search has decided (the node's watchdog does this every 50 ms)."""
    done = threading.Event()
    while not done.wait(0.01):
        outcome = search.poll(loop)
        if outcome is not None:
            return outcome


def test_the_search_chooses_an_origin_for_the_lap_the_reference_is_on():
    search, loop = OriginSearch(pickle.loads, 10**7), auto_loop()
    assert search.offer(lap_bytes()) is None
    outcome = finished(search, loop)
    assert outcome.chosen and loop.origin.chosen is not None
    assert 'linearised decay rate' in outcome.text
    assert search.offer(lap_bytes()) is None and not search.running()  # a latched re-send


def test_the_search_keeps_following_and_says_why():
    search = OriginSearch(pickle.loads, 1000)
    assert 'the search takes at most 1000 bytes' in search.offer(lap_bytes())
    search = OriginSearch(pickle.loads, 10**7)
    search.offer(lap_bytes())
    outcome = finished(search, auto_loop('kanayama'))
    assert not outcome.chosen and 'kanayama has no error frame' in outcome.text
    search.offer(b'not a lap')
    outcome = finished(search, auto_loop())
    assert not outcome.chosen and 'reference_path unusable' in outcome.text
    far = auto_loop()
    far.references.clear()
    far.add_reference(ReferenceSample(0.0, Pose(5.0, 5.0, 0.0), ELLIPSE.control_input(0.0)))
    search.offer(lap_bytes(103))
    outcome = finished(search, far)
    assert not outcome.chosen and 'from the reference tracked' in outcome.text
    assert far.origin.chosen is None


def test_a_newer_lap_cancels_the_running_search_and_is_searched_instead():
    search, loop = OriginSearch(pickle.loads, 10**7), auto_loop()
    search.offer(lap_bytes(301))
    search.offer(lap_bytes(101))
    outcome = finished(search, loop)
    assert outcome.chosen and search.pending is None and not search.running()


# --- the health the nodes report --------------------------------------------
def test_a_base_fault_warns_and_a_released_cmd_vel_is_idle():
    health, loop = TrackingHealth('spatial'), auto_loop()
    report = health.report(1.0, active=True, odometry_seen=True, odometry_stale=False,
                           released=True, loop=loop)
    assert report.level is Level.OK and report.message.startswith('idle')
    assert report.values['error origin (auto)'] == loop.origin.outcome
    loop = loop_config.loop_of({'compensate_mismatch': True})
    loop.mismatch.estimator.fault = 'the base does not turn'
    report = health.report(2.0, active=True, odometry_seen=True, odometry_stale=False,
                           loop=loop)
    assert report.level is Level.WARN and 'the base does not turn' in report.message
    assert not math.isnan(float(report.values['base scale (Omega, v)'].split(',')[0]))
