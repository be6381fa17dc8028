# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Obstacles on the path ahead (core.loop.collision, ros.costmap): footprint, check, guard.

The guard is run as path_follower would run it: the reference's samples
computed 100 ms ahead at 100 Hz, a decision each 50 ms tick from the last
sample sent on, its cap applied to the time scaling.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from unicycle_tracking.core.config.settings import checked_value, from_values, settings_of
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.loop import collision
from unicycle_tracking.core.loop.collision import (
    Ahead, CollisionConfig, CollisionGuard, CollisionWatch, committed_tau, CostmapGrid,
    Footprint, footprint_setting, FootprintCheck, GridPatch, parse_footprint, reference_ahead)
from unicycle_tracking.core.trajectory.path_timing import MotionLimits, Waypoints
from unicycle_tracking.core.trajectory.reference_grid import SampleGrid
from unicycle_tracking.core.trajectory.time_scaling import TimeScaling
from unicycle_tracking.core.trajectory.timeline import PlanTiming, ReferenceTimeline

MS = 1_000_000
RES = 0.05
RECTANGLE = '[[0.25, 0.2], [0.25, -0.2], [-0.25, -0.2], [-0.25, 0.2]]'
HALF_LENGTH = 0.25


class Line:
    """A reference along +x from (x0, y0) at speed v, standing at its end after ``period``."""

    def __init__(self, v=0.45, period=100.0, x0=0.0, y0=0.0):
        self.v, self.period, self.x0, self.y0 = v, period, x0, y0

    def pose(self, t):
        t = np.minimum(np.asarray(t, dtype=float), self.period)
        return Pose(self.x0 + self.v * t, self.y0 + 0.0 * t, 0.0 * t)

    def control_input(self, t):
        t = np.asarray(t, dtype=float)
        return UnicycleInput(0.0 * t, np.where(t < self.period, self.v, 0.0))


class Turn:
    """A turn in place at (0, 0) at omega rad/s from heading 0."""

    period = 100.0

    def __init__(self, omega=1.0):
        self.omega = omega

    def pose(self, t):
        t = np.asarray(t, dtype=float)
        return Pose(0.0 * t, 0.0 * t, self.omega * t)

    def control_input(self, t):
        t = np.asarray(t, dtype=float)
        return UnicycleInput(self.omega + 0.0 * t, 0.0 * t)


def grid(cells=None, size=(60, 200), origin=Pose(-0.5, -1.5, 0.0), stamp_ns=0, value=100):
    """Return a costmap (rows, columns) of RES cells, ``cells`` (column, row) set to ``value``."""
    data = np.zeros(size, dtype=np.int8)
    for column, row in cells or ():
        data[row, column] = value
    return CostmapGrid('odom', stamp_ns, RES, origin, data)


def wall_at(x, origin=Pose(-0.5, -1.5, 0.0), size=(60, 200)):
    """Return a costmap with a wall of lethal cells across y whose near side is at ``x``."""
    column = round((x - origin.x) / RES)
    return grid([(column, row) for row in range(size[0])], size, origin)


def rectangle(padding=0.0):
    return Footprint.from_parameters(RECTANGLE, padding=padding)


# --- the footprint ---------------------------------------------------------------------------
def test_a_footprint_string_is_read_as_nav2_reads_it():
    polygon = parse_footprint(RECTANGLE)
    assert polygon.tolist() == [[0.25, 0.2], [0.25, -0.2], [-0.25, -0.2], [-0.25, 0.2]]
    assert parse_footprint('[[.3,.1],[.3, -.1]  [-0.3, 0]]').tolist() == [
        [0.3, 0.1], [0.3, -0.1], [-0.3, 0.0]]  # parseVVF: commas and blanks alike
    assert parse_footprint('[]') is None and parse_footprint('  ') is None  # robot_radius
    assert parse_footprint('[ ]') is None
    assert footprint_setting(RECTANGLE) == RECTANGLE and footprint_setting('[]') == '[]'


@pytest.mark.parametrize('text, why', [
    ('[[0.1, 0.1], [0.1, -0.1]]', '2 points'),
    ('[[0.1, 0.1, 0.0], [0.1, -0.1], [-0.1, 0.0]]', 'a pair'),
    ('[[0.1, x], [0.1, -0.1], [-0.1, 0.0]]', 'not a number'),
    ('[[0.1, 0.1], [0.2, 0.2], [0.3, 0.3]]', 'no area'),
    ('[[[0.1, 0.1]], [0.1, -0.1], [-0.1, 0.0]]', 'deeper'),
    ('[[0.1, 0.1], [0.1, -0.1], [-0.1, 0.0]', 'unterminated'),
    ('[[0.1, 0.1], [0.1, -0.1], [-0.1, 0.0]]]', 'more ]'),
    ('0.1, 0.1', 'outside a point'),
    ('[[nan, 0.1], [0.1, -0.1], [-0.1, 0.0]]', 'not finite'),
    ('[[1e4, 0.1], [0.1, -0.1], [-0.1, 0.0]]', 'beyond'),
])
def test_a_bad_footprint_is_refused_in_one_line(text, why):
    with pytest.raises(ValueError) as error:
        parse_footprint(text)
    assert why in str(error.value) and '\n' not in str(error.value)
    item = {s.name: s for s in settings_of(CollisionConfig)}['footprint']
    with pytest.raises(ValueError) as error:
        checked_value(item, text)
    message = str(error.value)
    assert message.startswith("parameter 'footprint': got") and 'allowed: "[]"' in message
    assert why in message and '\n' not in message
    with pytest.raises(ValueError):
        Footprint.from_parameters(text)


def test_without_a_footprint_it_is_a_circle_of_robot_radius_padded_as_nav2_pads():
    circle = Footprint.from_parameters('[]', robot_radius=0.2, padding=0.0)
    assert len(circle.points) == 16
    assert np.allclose(np.hypot(*circle.points.T), 0.2)
    assert circle.circumscribed_radius == pytest.approx(0.2)
    padded = Footprint.from_parameters('[]', robot_radius=0.2, padding=0.01)
    assert padded.points[0].tolist() == pytest.approx([0.21, 0.0])  # sign0(0) = 0: y stays
    c, s = 0.2 * math.cos(math.pi / 8), 0.2 * math.sin(math.pi / 8)
    assert padded.points[1].tolist() == pytest.approx([c + 0.01, s + 0.01])
    assert rectangle(0.01).points[0].tolist() == pytest.approx([0.26, 0.21])
    assert from_values(CollisionConfig, {s.name: s.default for s in settings_of(
        CollisionConfig)}).robot_radius == 0.1  # Nav2's default
    for radius in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match='robot_radius'):
            Footprint.from_parameters('[]', robot_radius=radius)


def test_the_published_footprint_is_the_polygon_at_the_robot_pose():
    points = rectangle().at(Pose(1.0, 2.0, math.pi / 2))
    assert np.allclose(points, [(0.8, 2.25), (1.2, 2.25), (1.2, 1.75), (0.8, 1.75)])


# --- the check -------------------------------------------------------------------------------
def test_an_obstacle_on_a_straight_reference_is_found_within_a_cell():
    check = FootprintCheck(rectangle())
    reference = Line(v=0.5)
    ahead = reference_ahead(reference, 0.0, 4.0, spacing=RES / 2, reach=check.reach)
    assert np.max(np.diff(ahead.distance)) <= RES / 2 + 1e-12
    hit = check.first_collision(wall_at(1.5), ahead)
    # the front edge (x + 0.25) reaches the wall's near side at x = 1.25
    assert hit.distance >= 1.25 - 1e-9 and hit.distance - 1.25 <= RES
    assert hit.free_distance < 1.25 and hit.distance - hit.free_distance <= RES / 2 + 1e-12
    assert hit.time == pytest.approx(hit.distance / 0.5) and hit.index > 0
    assert check.first_collision(grid(), ahead) is None  # nothing lethal
    beside = grid([(40, row) for row in (15, 16, 44, 45)])  # y = -0.75, +0.7: beside the path
    assert check.first_collision(beside, ahead) is None
    for value in (99, -1, 98):  # inscribed, unknown, a cost: none stops the footprint
        assert check.first_collision(grid([(40, 30)], value=value), ahead) is None
    assert check.first_collision(grid([(40, 30)]), ahead).distance == pytest.approx(
        1.5 - 0.25, abs=RES)  # one lethal cell at x = 1.5, y = 0
    # the horizon: 1 s at 0.5 m/s does not reach it
    assert check.first_collision(wall_at(1.5), reference_ahead(
        reference, 0.0, 1.0, spacing=RES / 2, reach=check.reach)) is None


def test_the_poses_ahead_are_moved_into_the_costmap_frame():
    into = Pose(1.0, 2.0, math.pi / 2)  # the path frame in odom
    ahead = reference_ahead(Line(v=0.5), 0.0, 1.0, into, spacing=RES / 2)
    assert ahead.x == pytest.approx(np.full(len(ahead.x), 1.0))
    assert ahead.y == pytest.approx(2.0 + 0.5 * ahead.times)
    assert ahead.theta == pytest.approx(np.full(len(ahead.x), math.pi / 2))
    assert ahead.distance[-1] == pytest.approx(0.5) and ahead.speed == pytest.approx(0.5)
    ended = reference_ahead(Line(v=0.5, period=2.0), 1.8, 1.0, spacing=RES / 2)
    assert ended.times[-1] == pytest.approx(0.2) and ended.x[-1] == pytest.approx(1.0)


def test_a_lethal_cell_inside_the_footprint_at_the_first_pose_is_a_collision_at_once():
    check = FootprintCheck(rectangle())
    ahead = reference_ahead(Line(), 0.0, 1.0, spacing=RES / 2, reach=check.reach)
    hit = check.first_collision(grid([(10, 30)]), ahead)  # the cell at the robot's centre
    assert hit.index == 0 and hit.distance == 0.0 and hit.free_distance == 0.0


def test_a_rectangular_footprint_is_turned_with_the_pose():
    long = Footprint.from_parameters('[[0.3, 0.1], [0.3, -0.1], [-0.3, -0.1], [-0.3, 0.1]]',
                                     padding=0.0)
    check = FootprintCheck(long)
    costmap = grid([(10, 35)])  # the cell [0, 0.05) x [0.25, 0.3): left of the centre
    for theta, colliding in ((0.0, False), (math.pi, False), (math.pi / 2, True),
                             (-math.pi / 2, True)):
        ahead = Ahead(np.zeros(1), np.zeros(1), np.zeros(1), np.full(1, theta), np.zeros(1),
                      np.zeros(1))
        assert (check.first_collision(costmap, ahead) is not None) == colliding, theta
    # turning in place from 0: the corner (0.3, 0.1) sweeps the cell on the way to pi / 2
    ahead = reference_ahead(Turn(1.0), 0.0, 2.0, spacing=RES / 2, reach=check.reach)
    assert np.max(np.abs(np.diff(ahead.theta))) * check.reach <= RES / 2 + 1e-12
    hit = check.first_collision(costmap, ahead)
    assert hit.distance == 0.0 and 0.5 < hit.time < math.pi / 2  # hit before facing it
    # the first contact, from the outline at 1 mm turned by 1 mrad steps
    outline = long.outline(0.001)
    for first in np.arange(0.0, math.pi / 2, 0.001):
        c, s = math.cos(first), math.sin(first)
        x, y = c * outline[:, 0] - s * outline[:, 1], s * outline[:, 0] + c * outline[:, 1]
        if np.any((x >= 0.0) & (x < RES) & (y >= 0.25) & (y < 0.3)):
            break
    step = float(ahead.times[1])  # the poses' step (s at 1 rad/s): 3 cm at the corners
    assert first - 1e-3 <= hit.time <= first + 2 * step  # found within a sample of contact


def test_a_costmap_origin_turned_is_read_in_its_own_axes():
    turned = Pose(1.0, 0.0, math.pi / 2)  # its x along odom's y; cell (i, j) at (1 - j, i)
    costmap = grid([(20, 0)], size=(40, 40), origin=turned)  # x in [0.95, 1.0), y in [1, 1.05)
    check = FootprintCheck(rectangle())
    ahead = Ahead(np.zeros(1), np.array([1.0]), np.array([0.8]), np.zeros(1), np.zeros(1),
                  np.zeros(1))
    assert check.first_collision(costmap, ahead) is not None  # the front edge at y = 1.0
    ahead = ahead._replace(y=np.array([0.7]))
    assert check.first_collision(costmap, ahead) is None


def test_the_sweep_off_the_costmap_is_free_and_said():
    check = FootprintCheck(rectangle())
    ahead = reference_ahead(Line(v=0.5), 0.0, 4.0, spacing=RES / 2, reach=check.reach)
    small = grid(size=(20, 20))  # 1 m x 1 m from (-0.5, -1.5): the path is at its edge
    assert check.first_collision(small, ahead) is None and not check.covers(small, ahead)
    assert check.covers(grid(), reference_ahead(Line(v=0.5), 0.0, 1.0, spacing=RES / 2,
                                                reach=check.reach))


def test_the_check_takes_well_under_a_millisecond():
    import time
    check = FootprintCheck(rectangle(0.01))
    costmap = grid([(10 + k, 24) for k in range(20)], size=(60, 60),
                   origin=Pose(-1.5, -1.5, 0.0))  # cells near, never under, the sweep
    x = np.linspace(-1.0, 0.0, 100)
    ahead = Ahead(np.linspace(0, 1, 100), x, np.zeros(100), np.zeros(100), x - x[0],
                  np.full(100, 0.45))
    assert check.first_collision(costmap, ahead) is None
    start = time.perf_counter()
    for _ in range(200):
        check.first_collision(costmap, ahead)
    assert (time.perf_counter() - start) / 200 < 2e-3  # measured about 0.2 ms


# --- the grid and its updates ----------------------------------------------------------------
def test_an_update_patches_the_grid_and_one_that_does_not_fit_is_refused():
    costmap = grid(size=(10, 10), stamp_ns=5)
    patch = GridPatch('odom', 7, 2, 3, np.full((2, 4), 100, dtype=np.int8))
    patched = costmap.patched(patch)
    assert patched.stamp_ns == 7 and patched.lethal.sum() == 8
    assert patched.lethal[3:5, 2:6].all() and not costmap.lethal.any()  # a new grid
    for bad, why in ((patch._replace(frame_id='map'), 'map'), (patch._replace(stamp_ns=4),
                     'older'), (patch._replace(x=8), 'outside')):
        with pytest.raises(ValueError, match=why):
            costmap.patched(bad)
    with pytest.raises(ValueError):
        CostmapGrid('odom', 0, 0.0, Pose(0.0, 0.0, 0.0), np.zeros((2, 2), np.int8))
    assert collision.OCCUPANCY_OF_COST[[0, 1, 252, 253, 254, 255]].tolist() == [
        0, 1, 98, 99, 100, -1]  # costmap_2d's cost_translation_table


# --- the guard -------------------------------------------------------------------------------
def watch(patience=5.0, ramp=0.5, tick=0.05, deceleration=0.9, max_speed=0.45, **settings):
    values = {s.name: s.default for s in settings_of(CollisionConfig)}
    values.update(footprint=RECTANGLE, collision_patience=patience)
    values.update(settings)
    return CollisionWatch(from_values(CollisionConfig, values), ramp=ramp, tick=tick,
                          deceleration=deceleration, max_speed=max_speed)


class Follower:
    """path_follower's reference side: samples 100 ms ahead at 100 Hz, a decision a tick."""

    def __init__(self, guard, reference, tick=0.05, ramp=0.5):
        self.guard, self.reference, self.tick = guard, reference, tick
        self.scaling = TimeScaling(ramp)
        self.next_stamp, self.sent, self.k = 0, [], 0
        self.decisions = []

    def step(self, stamp_of=lambda now: now):
        now = self.k * self.tick
        self.k += 1
        while self.next_stamp * 0.01 <= now + 0.1 + 1e-9:  # the window
            self.sent.append(self.scaling.at(self.next_stamp * 0.01).tau)
            self.next_stamp += 1
        tau = self.scaling.peek((self.next_stamp - 1) * 0.01).tau  # the last one sent
        decision = self.guard.check(round(now * 1e9), self.reference, tau)
        decision.apply(self.scaling)
        self.decisions.append((now, decision))
        return decision


def front_of(follower, v=0.45):
    return np.array(follower.sent) * v + HALF_LENGTH + 0.01  # the padded front edge


@pytest.mark.parametrize('v, horizon', [
    (0.45, 1.0), (0.2, 1.0), (0.1, 1.0), (0.05, 1.0), (0.45, 0.2)])
def test_the_reference_stops_short_of_the_obstacle_and_never_enters_it(v, horizon):
    guard = watch(max_allowed_time_to_collision=horizon)  # a short one is stretched to stop
    guard.on_grid(wall_at(2.0))
    follower = Follower(guard, Line(v=v))
    for _ in range(round((2.0 / v + 5.0) / 0.05)):  # there, and 5 s more
        follower.step()
    front = front_of(follower, v)
    assert np.all(front <= 2.0)  # no sample's footprint reaches the wall
    gap = 2.0 - front[-1]
    # it stands the margin short of the last free pose (half a cell of poses before the
    # first colliding one); the blocked snap and the tick leave at most a few millimetres more
    assert collision.STOP_MARGIN - 1e-3 <= gap <= collision.STOP_MARGIN + RES / 2 + 0.01
    assert follower.scaling.rate == 0.0 and follower.scaling.holds == {collision.OBSTACLE}
    # it braked no harder than the scaling ramps: v / ramp (+ the plan's own, none here)
    speeds = np.diff(follower.sent) / 0.01 * v
    assert np.max(-np.diff(speeds)) / 0.01 <= v / 0.5 + 1e-6
    lines = [line for _, d in follower.decisions for line in d.lines]
    assert lines[0].startswith('obstacle') and any(line.startswith('blocked') for line in lines)


def test_a_turn_in_place_into_an_obstacle_is_held_where_it_is():
    guard = watch(footprint='[[0.3, 0.1], [0.3, -0.1], [-0.3, -0.1], [-0.3, 0.1]]')
    guard.on_grid(grid([(10, 35)]))  # the cell [0, 0.05) x [0.25, 0.3): the corner reaches it
    follower = Follower(guard, Turn(0.5))
    for _ in range(100):
        follower.step()
    assert follower.scaling.holds == {collision.OBSTACLE}
    assert max(follower.sent) * 0.5 < 0.97  # it stood before the first contact (0.97 rad)


def test_an_obstacle_seen_late_is_stopped_for_as_fast_as_the_ramp_allows():
    guard = watch()
    guard.on_grid(wall_at(2.0))
    follower = Follower(guard, Line(v=0.45, x0=1.3))  # the front edge 0.44 m from the wall
    follower.step()
    assert follower.decisions[0][1].reason == collision.OBSTACLE  # seen at the first tick
    for _ in range(100):
        follower.step()
    assert np.all(front_of(follower) + 1.3 <= 2.0)


def test_on_a_planned_path_the_timeline_stops_short_of_the_obstacle():
    limits = MotionLimits(0.45, 0.9, 0.9, 1.8)
    grid_ = SampleGrid(10 * MS, 100 * MS)
    line = ReferenceTimeline(None, grid_, TimeScaling(0.5), plans=PlanTiming(limits))
    line.resume(0)
    line.new_plan(Waypoints(np.array([[0.0, 0.0], [3.0, 0.0]])))
    guard = watch()
    guard.on_grid(wall_at(2.0))
    sent = {}
    for k in range(400):
        now_ns = k * 50 * MS
        for sample in line.window(now_ns, k * 0.05):
            sent[sample.stamp_ns] = sample.pose.x
        tau = committed_tau(line)
        guard.check(now_ns, line.reference, tau).apply(line.scaling)
    front = np.array(list(sent.values())) + HALF_LENGTH + 0.01
    assert np.all(front <= 2.0) and 2.0 - front.max() <= collision.STOP_MARGIN + RES
    assert line.scaling.holds == {collision.OBSTACLE}


def test_blocked_for_the_patience_the_goal_aborts_with_no_valid_control():
    guard = watch(patience=2.0)
    guard.on_grid(wall_at(2.0))
    follower = Follower(guard, Line())
    decision = follower.step()
    while not decision.blocked:
        assert decision.abort is None
        decision = follower.step()
    since = follower.decisions[-1][0]
    while decision.abort is None:
        assert decision.blocked and decision.cap == 0.0
        decision = follower.step()
    assert follower.decisions[-1][0] - since == pytest.approx(2.0, abs=0.051)
    assert decision.abort.error == 'NO_VALID_CONTROL' and decision.abort.code == 106
    assert 'collision_patience' in decision.abort.message
    guard.reset()  # the goal ended: a new one starts unblocked
    assert guard.guard.blocked_since is None


def test_when_the_cells_clear_the_cap_is_lifted_and_the_reference_runs_on():
    guard = watch(patience=30.0)
    guard.on_grid(wall_at(2.0))
    follower = Follower(guard, Line())
    for _ in range(200):
        follower.step()
    assert follower.scaling.rate == 0.0
    held = follower.sent[-1]
    guard.on_grid(grid(stamp_ns=round(follower.k * 0.05 * 1e9)))  # the obstacle left
    decision = follower.step()
    assert decision.cap is None and not decision.blocked and decision.lines == (
        'the path ahead is clear: the reference runs on',)
    assert follower.scaling.caps == {}
    for _ in range(40):
        decision = follower.step(), guard.on_grid(grid(stamp_ns=round(follower.k * 0.05e9)))
    assert follower.scaling.rate == 1.0 and follower.sent[-1] > held + 0.5  # ramped back


def test_a_stale_costmap_holds_the_reference_then_times_out():
    guard = watch(patience=1.0)
    guard.on_grid(grid(stamp_ns=0))
    reference = Line()
    assert guard.check(500 * MS, reference, 0.0).cap is None  # within the first wait
    for k in range(1, 5):  # a costmap at 5 Hz
        guard.on_grid(grid(stamp_ns=k * 200 * MS))
        assert guard.check(k * 200 * MS + 10 * MS, reference, 0.0).cap is None
    assert guard.check(800 * MS + 490 * MS, reference, 0.0).cap is None  # 0.2 + 0.3 s
    decision = guard.check(800 * MS + 510 * MS, reference, 0.0)  # none came
    assert decision.cap == 0.0 and decision.reason == collision.STALE and decision.blocked
    assert decision.lines[0].startswith('the costmap is 0.51 s old')
    assert decision.abort is None
    decision = guard.check(800 * MS + 1510 * MS, reference, 0.0)
    assert decision.abort.error == 'CONTROLLER_TIMED_OUT' and decision.abort.code == 107
    guard.on_grid(grid(stamp_ns=2400 * MS))  # it came back
    decision = guard.check(2400 * MS, reference, 0.0)
    assert decision.cap is None and not decision.blocked


def test_without_a_costmap_nothing_is_checked_and_it_says_so_once():
    guard = watch()
    first = guard.check(0, Line(), 0.0)
    assert first.cap is None and first.lines == (
        'no collision check along the path: no costmap received (as without a local '
        'costmap)',)
    assert guard.check(50 * MS, Line(), 0.0).lines == ()
    assert guard.on_grid(wall_at(0.6))[0].startswith('costmap received (200 x 60 cells')
    assert guard.check(100 * MS, Line(), 0.0).cap is not None
    off = watch(use_collision_detection=False)
    off.on_grid(wall_at(1.0))
    assert off.check(0, Line(), 0.0).cap is None
    with pytest.raises(ValueError, match='before any costmap'):
        watch().on_update(GridPatch('odom', 0, 0, 0, np.zeros((1, 1), np.int8)))


def test_the_decision_touches_only_the_guards_own_reasons():
    scaling = TimeScaling(0.5)
    scaling.cap('waiting for the robot', 0.5)
    collision.Decision(0.3, collision.OBSTACLE, False).apply(scaling)
    assert scaling.caps == {'waiting for the robot': 0.5, collision.OBSTACLE: 0.3}
    collision.Decision(0.0, collision.STALE, True).apply(scaling)
    assert scaling.caps == {'waiting for the robot': 0.5, collision.STALE: 0.0}
    collision.CLEAR.apply(scaling)
    assert scaling.caps == {'waiting for the robot': 0.5}
    with pytest.raises(ValueError):
        CollisionGuard(-1.0, 0.5, 0.05)


# --- the messages ----------------------------------------------------------------------------
def test_costmap_messages_become_grids_and_the_footprint_a_polygon():
    pytest.importorskip('nav_msgs')
    from nav_msgs.msg import OccupancyGrid
    from unicycle_tracking.ros.conversions import BadMessage
    from unicycle_tracking.ros.costmap import footprint_msg, read_grid, read_update
    msg = OccupancyGrid()
    msg.header.frame_id = 'odom'
    msg.header.stamp.sec, msg.header.stamp.nanosec = 3, 5
    msg.info.resolution, msg.info.width, msg.info.height = 0.05, 4, 3
    msg.info.origin.position.x, msg.info.origin.position.y = -0.1, -0.05
    msg.info.origin.orientation.w = 1.0
    values = [0] * 12
    values[1 * 4 + 2] = 100  # row 1, column 2
    values[0] = -1
    msg.data = values
    costmap = read_grid(msg)
    assert (costmap.width, costmap.height, costmap.stamp_ns) == (4, 3, 3_000_000_005)
    assert costmap.origin == Pose(-0.1, -0.05, 0.0) and costmap.frame_id == 'odom'
    assert np.argwhere(costmap.lethal).tolist() == [[1, 2]] and costmap.data[0, 0] == -1
    for field, value, why in (('data', [0] * 11, '4 x 3 cells with 11'),
                              ('data', [0] * 11 + [101], 'outside -1..100'),
                              ('resolution', 0.0, 'resolution')):
        bad = OccupancyGrid()
        bad.header, bad.info, bad.data = msg.header, msg.info, msg.data
        if field == 'data':
            bad.data = value
        else:
            bad.info.resolution = value
        with pytest.raises(BadMessage, match=why):
            read_grid(bad)
        msg.info.resolution = 0.05
    nameless = OccupancyGrid()
    with pytest.raises(BadMessage, match='frame_id'):
        read_grid(nameless)
    update = SimpleNamespace(  # map_msgs/OccupancyGridUpdate's fields
        header=msg.header, x=0, y=2, width=2, height=1, data=[100, 100])
    patch = read_update(update)
    assert (patch.x, patch.y, patch.data.tolist()) == (0, 2, [[100, 100]])
    assert costmap.patched(patch).lethal.sum() == 3
    polygon = footprint_msg(rectangle().at(Pose(1.0, 2.0, 0.0)), 'odom', 7_000_000_001)
    assert polygon.header.frame_id == 'odom' and polygon.header.stamp.sec == 7
    assert polygon.header.stamp.nanosec == 1
    assert [c for p in polygon.polygon.points for c in (p.x, p.y)] == pytest.approx(
        [1.25, 2.2, 1.25, 1.8, 0.75, 1.8, 0.75, 2.2])


def test_raw_costmap_messages_are_translated_as_costmap_2d_publishes_them():
    nav2 = pytest.importorskip('nav2_msgs.msg')
    from unicycle_tracking.ros.costmap import read_grid, read_update
    msg = nav2.Costmap()
    msg.header.frame_id = 'odom'
    msg.metadata.resolution, msg.metadata.size_x, msg.metadata.size_y = 0.05, 3, 2
    msg.metadata.origin.orientation.w = 1.0
    msg.data = [0, 254, 253, 255, 128, 1]
    costmap = read_grid(msg)
    assert costmap.data.tolist() == [[0, 100, 99], [-1, 50, 1]]
    update = nav2.CostmapUpdate()
    update.header.frame_id = 'odom'
    update.x, update.y, update.size_x, update.size_y = 2, 1, 1, 1
    update.data = [254]
    assert costmap.patched(read_update(update)).lethal.sum() == 2
