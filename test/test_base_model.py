# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""A simulated base that misbehaves like a real one (core.unicycle_model.Impairments)."""

import math

import pytest

from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.sim.unicycle_model import Impairments, UnicycleModel

DT = 0.01


def drive(model, command, seconds, start=0.0):
    """Command once at ``start`` and step for ``seconds``; return the applied twists."""
    model.set_command(command, start)
    applied = []
    for k in range(round(seconds / DT)):
        model.step(start + k * DT, DT)
        applied.append(model.applied)
    return applied


def test_all_off_is_the_exact_unicycle():
    exact = UnicycleModel(Pose(0.0, 0.0, 0.0))
    impaired = UnicycleModel(Pose(0.0, 0.0, 0.0), impairments=Impairments())
    drive(exact, UnicycleInput(0.5, 1.0), 0.3)
    drive(impaired, UnicycleInput(0.5, 1.0), 0.3)
    assert impaired.pose == exact.pose and impaired.reported == impaired.applied


def test_latency_delays_the_command():
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), impairments=Impairments(latency=0.04))
    applied = drive(model, UnicycleInput(0.0, 1.0), 0.1)
    assert [u.v for u in applied[:4]] == [0.0] * 4  # 0.00 .. 0.03: not yet
    assert all(u.v == 1.0 for u in applied[4:])


def test_actuator_lag_is_first_order():
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), impairments=Impairments(lag=0.1))
    applied = drive(model, UnicycleInput(0.0, 1.0), 0.3)
    # after one time constant (10 steps) 1 - 1/e of the step, exactly (the filter's state)
    assert applied[9].v == pytest.approx(1.0 - math.exp(-1.0), abs=1e-12)
    assert applied[29].v == pytest.approx(1.0 - math.exp(-3.0), abs=1e-12)


def test_wheel_speed_limits_saturate_the_turn():
    base = Impairments(wheel_radius=0.1, track=0.5, max_wheel_speed=10.0)
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), impairments=base)
    (u, *_) = drive(model, UnicycleInput(4.0, 0.0), DT)  # wants 10 rad/s a wheel... and more
    assert u.omega == pytest.approx(0.1 * 20.0 / 0.5)  # both wheels at 10 rad/s: 4 rad/s
    (u, *_) = drive(model, UnicycleInput(8.0, 0.0), DT, start=DT)
    assert u.omega == pytest.approx(4.0)  # capped
    accelerating = UnicycleModel(Pose(0.0, 0.0, 0.0), impairments=Impairments(
        wheel_radius=0.1, max_wheel_acceleration=100.0))
    (u, *_) = drive(accelerating, UnicycleInput(0.0, 1.0), DT)
    assert u.v == pytest.approx(0.1 * 1.0)  # 100 rad/s^2 x 0.01 s = 1 rad/s a wheel


def test_skid_turns_less_and_drifting_odometry_does_not_know():
    base = Impairments(track_scale=1.3, speed_scale=0.95, odometry_drift=True)
    model = UnicycleModel(Pose(0.0, 0.0, 0.0), cmd_timeout=5.0, impairments=base)
    applied = drive(model, UnicycleInput(1.3, 1.0), 1.0)
    assert applied[-1].omega == pytest.approx(1.0) and applied[-1].v == pytest.approx(0.95)
    assert model.reported == UnicycleInput(1.3, 1.0)  # what the wheels say
    assert model.pose.theta == pytest.approx(1.0)  # the truth turned 1 rad
    assert model.measured_pose().theta == pytest.approx(1.3)  # the odometry believes 1.3


def test_noise_is_deterministic_for_a_seed():
    def run(seed):
        model = UnicycleModel(Pose(0.0, 0.0, 0.0), noise_std=(0.01, 0.01, 0.001), seed=seed,
                              impairments=Impairments(twist_noise_std=(0.05, 0.02),
                                                      odometry_drift=True))
        drive(model, UnicycleInput(0.5, 1.0), 0.5)
        return model.measured_pose(), model.reported
    assert run(4) == run(4) and run(4) != run(5)


def test_the_robustness_study_finds_turning_loss_the_impairment_that_matters():
    """
    The robustness study, a subset (study.robustness; the whole table: docs/robustness.md).

    On the exact base Kanayama tracks the real-robot ellipse to micrometres
    and the spatial law to millimetres; 40 ms latency or 0.1 s lag cost them
    millimetres; a 30 % turning loss leaves 0.1 m and more of steady error for
    both, and no run on the typical base settles: what ``compensate_mismatch``
    corrects (test_mismatch.py).
    """
    from unicycle_tracking.study import robustness
    bases = {name: robustness.BASES[name]
             for name in ('exact', 'latency 40 ms', 'lag 0.1 s', 'turning loss 30 %')}
    rows = {(r['base'], r['controller']): r
            for r in robustness.study(('spatial', 'kanayama'), bases)}
    assert rows[('exact', 'kanayama')]['max pos (m)'] < 1e-5
    assert rows[('exact', 'spatial')]['max pos (m)'] < 0.005
    for base in ('latency 40 ms', 'lag 0.1 s'):
        for controller in ('spatial', 'kanayama'):
            assert rows[(base, controller)]['max pos (m)'] < 0.01, (base, controller)
    for controller in ('spatial', 'kanayama'):
        assert rows[('turning loss 30 %', controller)]['RMS pos (m)'] > 0.05
        assert rows[('turning loss 30 %', controller)]['settling (s)'] == math.inf
        # never beyond the configured limits
        assert rows[('turning loss 30 %', controller)]['peak v (m/s)'] <= 0.6 + 1e-12
        assert rows[('turning loss 30 %', controller)]['peak Omega (rad/s)'] <= 1.5 + 1e-12
