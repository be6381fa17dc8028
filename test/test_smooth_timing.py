# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A planner's dense path driven along its tangent (core.trajectory.smooth_timing), closed loop.

The plan: 10.5 m, a point every 5 cm, straight / arc r 1.5 m / arc r 2 m / straight, as
Nav2's planners make them. Bounds: the limits themselves (plus rounding), the path
tolerance, and the time a straight line of the same length would take at the speed
limit (a lower bound of the least time the limits allow).
"""

import math

import numpy as np
import pytest

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.limits import CommandLimits
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.loop.tracking import TrackingLoop
from unicycle_tracking.core.trajectory import smooth_timing
from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
from unicycle_tracking.core.trajectory.smooth_timing import STEP_LAG, takeover, time_smooth
from unicycle_tracking.core.trajectory.timeline import PlanTiming

LIMITS = MotionLimits(0.45, 0.9, 0.9, 1.8)  # 90 % of the base's below
BASE = CommandLimits(1.0, 0.5, 2.0, 1.0, 1.0, allow_reversing=False)


def plan(step=0.05):
    points, x, y, theta = [(0.0, 0.0)], 0.0, 0.0, 0.0
    for kind, radius, angle in (('line', 2.0, 0), ('arc', 1.5, math.pi / 2),
                                ('arc', -2.0, math.pi / 2), ('line', 3.0, 0)):
        if kind == 'line':
            for _ in range(round(radius / step)):
                x, y = x + step * math.cos(theta), y + step * math.sin(theta)
                points.append((x, y))
            continue
        r, sign = abs(radius), math.copysign(1.0, radius)
        cx, cy = x - sign * r * math.sin(theta), y + sign * r * math.cos(theta)
        n = round(r * angle / step)
        for _ in range(n):
            theta += sign * angle / n
            x, y = cx + sign * r * math.sin(theta), cy - sign * r * math.cos(theta)
            points.append((x, y))
    return np.array(points)


def distance_to(points, x, y):
    a, b = points[:-1], points[1:]
    d = b - a
    share = np.clip(((x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]) / np.sum(d * d, 1), 0, 1)
    return float(np.min(np.hypot(a[:, 0] + share * d[:, 0] - x, a[:, 1] + share * d[:, 1] - y)))


def test_the_reference_keeps_every_limit_and_stays_on_the_plan():
    points = plan()
    reference = time_smooth(points, LIMITS, 0.9, start_heading=0.0)
    dt = 1e-3
    t = np.arange(0.0, reference.period, dt)
    u, poses = reference.control_input(t), reference.pose(t)
    assert np.max(np.abs(u.v)) <= LIMITS.max_linear_speed * (1 + 1e-12)
    assert np.max(np.abs(u.omega)) <= LIMITS.max_angular_speed * (1 + 1e-12)
    # v is piecewise linear in t: its differences over dt are the acceleration x dt
    assert np.max(np.abs(np.diff(u.v))) <= LIMITS.max_linear_acceleration * dt * (1 + 1e-6)
    assert np.max(np.abs(u.v * u.omega)) <= 0.9 * (1 + 1e-9)  # v^2 kappa = v Omega
    worst = max(distance_to(points, x, y) for x, y in zip(poses.x[::50], poses.y[::50]))
    assert worst <= 0.01 + 1e-9  # path_tolerance: the rounding of each vertex
    length = float(np.sum(np.hypot(*np.diff(points, axis=0).T)))
    least = (length / LIMITS.max_linear_speed
             + LIMITS.max_linear_speed / LIMITS.max_linear_acceleration)
    assert reference.period <= 1.15 * least


def test_the_reference_is_a_unicycle_motion():
    """Integrating u_d from X_d(0) gives X_d(t) (paper eq. (desired_trajectory_dynamics))."""
    reference = time_smooth(plan(), LIMITS, 0.9, start_heading=1.0)
    dt = 1e-3
    state, worst = reference.pose(0.0), 0.0
    for t in np.arange(0.0, reference.period, dt):
        u = reference.control_input(t + dt / 2)  # midpoint: second order
        state = se2.plus(state, (dt * u.omega, dt * u.v, 0.0))
        want = reference.pose(t + dt)
        worst = max(worst, math.hypot(state.x - want.x, state.y - want.y))
    assert worst < 5e-3  # the integration error of dt = 1 ms over 25 s, incl. curvature steps


def closed_loop(reference_at, duration, law='ramsete', dt=0.02):
    loop = TrackingLoop(make_controller(law), feedforward='discrete', limits=BASE)
    state = reference_at(0.0)[0]
    rows = []
    for k in range(int(duration / dt)):
        t = k * dt
        for s in (t, t + dt):
            pose, u = reference_at(s)
            loop.add_reference(ReferenceSample(s, pose, u))
        out = loop.step(t, state)
        rows.append((t, state, out.command))
        state = se2.plus(state, (dt * out.command.omega, dt * out.command.v, 0.0))
    return rows


@pytest.mark.parametrize('law', ['ramsete', 'kanayama'])
def test_the_plan_is_driven_within_2_cm_in_the_kinematic_simulator(law):
    points = plan()
    reference = time_smooth(points, LIMITS, 0.9, start_heading=0.0)
    rows = closed_loop(lambda t: (reference.pose(t), reference.control_input(t)),
                       reference.period + 2.0, law)
    assert max(distance_to(points, s.x, s.y) for _, s, _ in rows) < 0.02
    assert math.dist((rows[-1][1].x, rows[-1][1].y), points[-1]) < 0.02
    commands = [u for *_, u in rows]
    assert max(abs(u.v) for u in commands) <= 0.5 + 1e-12
    assert max(abs(u.omega) for u in commands) <= 1.0 + 1e-12


def test_a_replan_at_1_hz_from_the_reference_costs_no_more_than_a_tenth_of_the_speed():
    points = plan()
    plans = PlanTiming(LIMITS, 0.9)
    reference = plans.timed(Waypoints(points, 0.0, None))
    speeds, start = [], 0.0
    for k in range(1, 21):  # replans every second, each from where the reference is
        t = float(k)
        for s in np.arange(t - 1.0, t, 0.01):
            speeds.append((s, reference.control_input(s - start).v))
        here = reference.pose(t - start)
        v = float(reference.control_input(t - start).v)
        nearest = int(np.argmin(np.hypot(points[:, 0] - here.x, points[:, 1] - here.y)))
        if nearest >= len(points) - 2:
            break
        reference = takeover(here, v, points[nearest:], LIMITS, 0.9)
        start = t
    cruise = [v for s, v in speeds if 2.0 < s < 20.0]
    assert min(cruise) >= 0.9 * LIMITS.max_linear_speed


def test_a_takeover_at_the_end_of_a_plan_it_has_reached_brakes_and_turns_to_its_yaw():
    """Nav2's replan once the reference stands on the goal: a plan of two, ending under it."""
    goal = se2.Pose(3.0, 3.0, math.pi / 2)
    reference = takeover(goal, 0.0, [[3.067, 2.957], [3.0, 3.0]], LIMITS, 0.9, math.pi / 2)
    end = reference.pose(reference.period)
    assert math.hypot(end.x - goal.x, end.y - goal.y) < 1e-6
    assert abs(se2.wrap_angle(end.theta - goal.theta)) < 1e-6


def test_a_takeover_on_the_plan_followed_joins_it_a_few_cm_on():
    """On a 1.5 m arc at speed: under 8 cm of the next 30 cm fed straight (17 cm at JOIN_TIME)."""
    radius, step = 1.5, 0.05
    angles = np.arange(0.0, 1.5, step / radius)
    arc = np.column_stack((radius * np.sin(angles), radius * (1.0 - np.cos(angles))))
    start = 0.4  # rad along the arc: the reference there, on its tangent
    here = se2.Pose(radius * math.sin(start), radius * (1.0 - math.cos(start)), start)
    reference = takeover(here, 0.45, arc, LIMITS, 0.9)
    t = np.linspace(0.0, 0.3 / 0.45, 400)  # the first 30 cm or so
    u = reference.control_input(t)
    assert float(u.v[0]) == pytest.approx(0.45, abs=1e-9)
    straight = np.mean(np.abs(u.omega / u.v) < 0.5 / radius) * 0.3  # m fed under half of it
    assert straight < 0.08


def heading_lag(reference, angular_acceleration, dt=0.001):
    """Return the largest heading lag of a robot whose Omega chases Omega_d at a bounded rate."""
    omega, lag, worst = 0.0, 0.0, 0.0
    for wanted in reference.control_input(np.arange(0.0, reference.period, dt)).omega:
        omega += min(max(wanted - omega, -angular_acceleration * dt), angular_acceleration * dt)
        lag += (wanted - omega) * dt
        worst = max(worst, abs(lag))
    return worst


def omega_steps(reference, dt=0.001):
    """Return the largest change of Omega_d between two samples dt apart (a step)."""
    return float(np.max(np.abs(np.diff(
        reference.control_input(np.arange(0.0, reference.period, dt)).omega))))


def test_where_the_curvature_steps_omega_steps_by_what_step_lag_allows(monkeypatch):
    """
    A right angle rounded by one arc (r 0.48 m): Omega steps where the line meets it.

    Capped, the step is sqrt(2 a STEP_LAG) (a = 1.8 rad/s^2, the plan's): what a robot
    ramping its Omega at a falls behind by, STEP_LAG, where Omega_d then stays; it rises
    on along the arc at most at a. Uncapped the step is the angular speed limit, 0.9 rad/s,
    and a robot ramping at its own 2.0 rad/s^2 falls further behind.
    """
    points = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)])
    capped = time_smooth(points, LIMITS, 0.9, tolerance=0.4)
    allowed = math.sqrt(2.0 * LIMITS.max_angular_acceleration * STEP_LAG)
    assert omega_steps(capped) == pytest.approx(allowed, abs=0.01)  # the grid's 1 cm
    monkeypatch.setattr(smooth_timing, 'STEP_LAG', math.inf)
    uncapped = time_smooth(points, LIMITS, 0.9, tolerance=0.4)
    assert omega_steps(uncapped) == pytest.approx(LIMITS.max_angular_speed, abs=1e-6)
    assert heading_lag(capped, 2.0) < heading_lag(uncapped, 2.0) - 0.02
