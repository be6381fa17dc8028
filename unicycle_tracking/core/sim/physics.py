# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A wheeled base in a rigid-body physics engine (pybullet): the physics test bench.

:class:`PhysicsBase` loads one of :data:`ROBOTS` on a plane in its own
pybullet world (DIRECT mode: no window, no other process) and steps it at a
fixed time step (240 Hz by default), so the same calls give the same
trajectory every time. A command (v, Omega) becomes left and right wheel
speeds on the nominal track and wheel radius, each clipped to the motor's
speed limit, and every wheel is driven by a velocity-controlled motor whose
torque is bounded (``VELOCITY_CONTROL`` with ``force``): the base accelerates
as its torque, its mass and the ground's friction allow, and a skid-steer
base turns by less than commanded because its wheels must slip sideways to
turn (nothing here scales a turn: it is what the contacts do).

The robots:

* ``husky``: pybullet_data's Clearpath Husky (``husky/husky.urdf``), four
  wheels on two sides, skid steering; about 50 kg.
* ``diff_drive``: a small differential-drive base written here
  (:func:`diff_drive_urdf`): a box chassis, two driven wheels on one axle and
  a frictionless ball caster behind; about 15 kg.

Bullet's friction is not isotropic: its two friction directions at a
contact are the world's x and y for a level ground (bullet3 issue #2590),
and a skid-steer base, whose wheels slide sideways in every turn, turns by a
fraction that depends on its heading (the Husky at v 0.4 m/s, Omega 0.3
rad/s: 0.17 of the command heading along x, 0.59 at 35 degrees, period
90 degrees, with the default cone friction). With ``body_friction_axes``
the world is turned and moved after every step so that the base stands at
the origin heading along x (the ground is uniform, so nothing else changes)
and its friction directions are its own; the pose is kept in a frame of
its own (:meth:`PhysicsBase.ground_truth` is in the world's as ever).
``cone_friction`` False uses Bullet's friction pyramid instead of its cone.
A differential-drive base hardly slides and hardly notices either.

Odometry (:meth:`PhysicsBase.odometry`) is the chassis pose (or, with
``odometry_source='wheels'``, the wheels' dead reckoning, as a
diff_drive_controller computes it: on a skid-steer base it turns as
commanded, not as the chassis does), reported ``odom_delay`` late (a ROS
driver stamps it with the time it describes: :attr:`PhysicsBase.odometry_delay`
before now);
:meth:`PhysicsBase.ground_truth` is the chassis now. Both come with the body
twist (Omega, v). A command takes effect ``cmd_delay`` after it was set
(the base's latency), and the base stops when no command took effect within
``cmd_timeout``, as a base's driver does.

The bench simulates a base within :data:`MAX_POSITION` (99 m) of the
origin on each axis and refuses one outside it (:func:`position_problem`:
an initial pose beyond it raises ValueError, and :meth:`PhysicsBase.range_problem`
says when the base has driven beyond it), for two reasons:

* float32. pybullet is built in single precision (Bullet's ``btScalar`` is
  ``float``): a position of magnitude in [2^e, 2^(e+1)) is kept to 2^(e-23) m.
  The bench's errors are read in millimetres (docs/robustness.md: 2-5 mm RMS
  on diff_drive, figures to 0.1 mm), so it needs that spacing two orders
  below a millimetre, at most 10 um: e <= 6, |x| < 2^7 = 128 m
  (:data:`FLOAT32_RANGE`; spacing 2^-17 m = 7.6 um; from 128 m 15 um, at 9e5 m
  6.25 cm, the centimetres an issue saw lost).
* the ground. pybullet_data's ``plane.urdf`` collides as a 200 m x 200 m
  box: at |x| = 100 m a base drives off its edge and falls
  (:data:`GROUND_HALF_SIZE`); less :data:`ROBOT_REACH` (1 m: the Husky's
  chassis corners are 0.58 m from base_link, the diff_drive's caster 0.3 m)
  that leaves 99 m, the tighter of the two.

Within it a 4 s drive ((v, Omega) = (0.4 m/s, 0.3 rad/s)) started from 1 m
to 98.5 m out follows the one from the origin within 2.2 mm on both robots,
with no trend in the distance (measured: the contacts' own sensitivity; 4 m
out already gives 1.2 mm).

pybullet is imported when the first base is made, never by importing this
module: nothing that does not simulate a physical robot needs it.
"""

from __future__ import annotations

from collections import deque
import contextlib
import ctypes
from dataclasses import dataclass, replace
import math
import os
from pathlib import Path
import tempfile
from typing import Any, Iterator

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.geometry import plausibility, se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

GRAVITY = 9.81  # m/s^2
SETTLE_TIME = 0.5  # s the robot stands on the ground before t = 0 (its suspension settles)
ODOMETRY_SOURCES = ('chassis', 'wheels')
GROUND_URDF = 'plane.urdf'
FLOAT32_RANGE = 128.0  # m: float32 keeps a position below it to 2^-17 m = 7.6 um
GROUND_HALF_SIZE = 100.0  # m: GROUND_URDF collides as a 200 m x 200 m box
ROBOT_REACH = 1.0  # m from base_link that no part of a robot reaches
MAX_POSITION = min(FLOAT32_RANGE, GROUND_HALF_SIZE - ROBOT_REACH)  # m, on each axis: 99 m
_POSE = validation.bounded_array(3, -plausibility.MAX_POSITION, plausibility.MAX_POSITION)


def check_initial_pose(value: Any) -> list[float]:
    """Accept [x (m), y (m), theta (rad)] with x and y where the bench simulates a base."""
    message = (f'allowed: an array of 3 numbers [x, y, theta], |x| and |y| at most '
               f'{MAX_POSITION:g} m (the ground ends at {GROUND_HALF_SIZE:g} m), |theta| at '
               f'most {plausibility.MAX_POSITION:g}')
    try:
        pose = _POSE(value)
    except ValueError:
        raise ValueError(message) from None
    if position_problem(*pose[:2]) is not None:
        raise ValueError(message)
    return pose


def position_problem(x: float, y: float) -> str | None:
    """Return why the bench cannot simulate a base at (x, y), or None (see the module)."""
    if math.isfinite(x) and math.isfinite(y) and max(abs(x), abs(y)) <= MAX_POSITION:
        return None
    return (f'({x:.6g}, {y:.6g}) m is beyond the {MAX_POSITION:g} m of the origin the physics '
            f'bench simulates on each axis (its ground ends at {GROUND_HALF_SIZE:g} m; pybullet '
            'is single precision)')


@dataclass(frozen=True)
class Robot:
    """A robot model: its URDF, its driven wheels, their geometry and motors."""

    urdf: str  # a path under pybullet_data, or '' for :func:`diff_drive_urdf`
    left_wheels: tuple[str, ...]  # joint names
    right_wheels: tuple[str, ...]
    wheel_radius: float  # m, nominal: the command is converted with it
    track: float  # m, nominal distance between the left and right wheels
    max_wheel_speed: float  # rad/s, each motor's speed limit
    max_wheel_torque: float  # N m, each motor's torque limit
    wheel_friction: float  # lateral (Coulomb) friction coefficient of the wheels
    skid_steer: bool  # turns by slipping its wheels sideways


ROBOTS: dict[str, Robot] = {
    # Clearpath's Husky: 1.0 m/s top speed; the wheel radius and track of its URDF's
    # collision cylinders and joints (wheels at y = +-0.2854 m); rubber on concrete.
    'husky': Robot('husky/husky.urdf', ('front_left_wheel', 'rear_left_wheel'),
                   ('front_right_wheel', 'rear_right_wheel'), 0.17775, 0.5708,
                   1.0 / 0.17775, 20.0, 0.8, True),
    # A small indoor base: 0.1 m wheels, 0.4 m track, 1.0 m/s, 4 N m per wheel.
    'diff_drive': Robot('', ('left_wheel',), ('right_wheel',), 0.1, 0.4, 10.0, 4.0, 0.8,
                        False),
}


def diff_drive_urdf(wheel_radius: float = 0.1, track: float = 0.4) -> str:
    """
    Return the URDF of the differential-drive base: box chassis, two wheels, a ball caster.

    The chassis (12 kg, 0.5 x 0.3 x 0.12 m, its centre of mass 0.08 m behind
    the axle) carries the wheels (1 kg each) on the axle through base_link
    and a caster sphere (0.5 kg) 0.25 m behind it, with no friction (a ball
    that rolls freely): the wheels carry most of the weight and alone push
    and turn the base. base_link is on the ground under the axle's middle.
    """
    r, half = wheel_radius, track / 2.0
    caster = r / 2.0

    def inertia(mass: float, ixx: float, iyy: float, izz: float) -> str:
        return (f'<inertial><mass value="{mass}"/><inertia ixx="{ixx:.6g}" ixy="0" ixz="0" '
                f'iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>')

    def wheel(side: str, y: float) -> str:
        width, mass = 0.04, 1.0
        ixx = mass * (3 * r * r + width * width) / 12.0
        return (f'<link name="{side}_wheel_link">'
                f'{inertia(mass, ixx, ixx, mass * r * r / 2.0)}'
                f'<collision><origin rpy="1.5707963 0 0" xyz="0 0 0"/><geometry>'
                f'<cylinder length="{width}" radius="{r}"/></geometry></collision></link>'
                f'<joint name="{side}_wheel" type="continuous"><parent link="base_link"/>'
                f'<child link="{side}_wheel_link"/><origin xyz="0 {y} {r}"/>'
                f'<axis xyz="0 1 0"/></joint>')

    mass, length, width, height = 12.0, 0.5, 0.3, 0.12
    box = (f'<box size="{length} {width} {height}"/>')
    chassis_z = r + 0.02
    return (
        '<?xml version="1.0"?><robot name="diff_drive">'
        '<link name="base_link"/>'
        '<link name="chassis_link">'
        f'<inertial><origin xyz="0 0 0"/><mass value="{mass}"/>'
        f'<inertia ixx="{mass * (width ** 2 + height ** 2) / 12.0:.6g}" ixy="0" ixz="0" '
        f'iyy="{mass * (length ** 2 + height ** 2) / 12.0:.6g}" iyz="0" '
        f'izz="{mass * (length ** 2 + width ** 2) / 12.0:.6g}"/></inertial>'
        f'<collision><origin xyz="0 0 0"/><geometry>{box}</geometry></collision></link>'
        '<joint name="chassis_joint" type="fixed"><parent link="base_link"/>'
        f'<child link="chassis_link"/><origin xyz="-0.08 0 {chassis_z}"/></joint>'
        f'{wheel("left", half)}{wheel("right", -half)}'
        f'<link name="caster_link">{inertia(0.5, 5e-4, 5e-4, 5e-4)}'
        f'<collision><geometry><sphere radius="{caster}"/></geometry></collision></link>'
        '<joint name="caster_joint" type="fixed"><parent link="base_link"/>'
        f'<child link="caster_link"/><origin xyz="-0.25 0 {caster}"/></joint>'
        '</robot>')


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Send what pybullet's C code prints (build time, URDF warnings) to /dev/null."""
    libc = ctypes.CDLL(None)
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, 'w') as null:
        try:
            libc.fflush(None)
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
        finally:
            libc.fflush(None)
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def _pybullet() -> tuple[Any, Any]:
    """Import pybullet and pybullet_data (quietly: it prints its build time at import)."""
    with _quiet():
        import pybullet
        import pybullet_data
    return pybullet, pybullet_data


class PhysicsBase:
    """One robot on a plane in its own pybullet world, stepped at a fixed time step."""

    def __init__(self, robot: str = 'husky', dt: float = 1.0 / 240.0, odom_rate: float = 48.0,
                 initial_pose: Pose = Pose(0.0, 0.0, 0.0), cmd_timeout: float = 0.5,
                 odom_delay: float = 0.0, cmd_delay: float = 0.0,
                 odometry_source: str = 'chassis',
                 ground_friction: float = 1.0, cone_friction: bool = True,
                 body_friction_axes: bool = False, **overrides: float) -> None:
        """
        Build the world and let the robot settle on the ground; t = 0 then.

        ``overrides`` replace fields of the robot's :class:`Robot`
        (``wheel_friction``, ``max_wheel_torque``, ``max_wheel_speed``).
        ``odom_rate`` must divide the physics rate 1/dt (an odometry every
        :attr:`steps_per_odometry` steps); ``cmd_timeout`` 0 holds a command
        for ever. The combined friction of a wheel on the ground is the
        product of the two coefficients (Bullet's rule).
        """
        if robot not in ROBOTS:
            raise ValueError(f'robot: got {robot!r}, allowed: {", ".join(ROBOTS)}')
        if odometry_source not in ODOMETRY_SOURCES:
            raise ValueError(f'odometry_source: got {odometry_source!r}, allowed: '
                             f'{", ".join(ODOMETRY_SOURCES)}')
        if not (dt > 0.0 and odom_rate > 0.0 and cmd_timeout >= 0.0 and odom_delay >= 0.0
                and cmd_delay >= 0.0):
            raise ValueError('dt and odom_rate must be > 0, cmd_timeout, odom_delay and '
                             'cmd_delay >= 0')
        outside = position_problem(initial_pose.x, initial_pose.y)
        if outside is not None:
            raise ValueError(f'initial_pose: {outside}')
        steps = round(1.0 / (dt * odom_rate))
        if steps < 1 or abs(steps * dt * odom_rate - 1.0) > 1e-9:
            raise ValueError(f'odom_rate: got {odom_rate!r}, allowed: the physics rate '
                             f'{1.0 / dt:g} Hz divided by a whole number')
        self.name = robot
        self.body_friction_axes = body_friction_axes
        self._frame = Pose(0.0, 0.0, 0.0)  # the pybullet world's pose in ours (body_friction_axes)
        self.robot = replace(ROBOTS[robot], **overrides)
        self.dt = dt
        self.steps_per_odometry = steps
        self.cmd_timeout = cmd_timeout
        self.odometry_source = odometry_source
        self.steps = 0  # physics steps since t = 0
        self._command = UnicycleInput(0.0, 0.0)
        self._command_step = -math.inf  # the step the held command arrived at
        self._wheel_targets = (math.nan, math.nan)
        self._delay_steps = round(odom_delay / dt)
        self._cmd_delay_steps = round(cmd_delay / dt)
        self._pending: deque[tuple[int, float, float]] = deque()  # (due step, v, Omega)
        self._history: deque[tuple[Pose, UnicycleInput]] = deque(maxlen=self._delay_steps + 1)
        p, data = _pybullet()
        self._p = p
        self._client = p.connect(p.DIRECT)
        self._closed = False
        call = self._call
        call(p.setGravity, 0.0, 0.0, -GRAVITY)
        call(p.setTimeStep, dt)
        call(p.setPhysicsEngineParameter, enableConeFriction=int(cone_friction))
        with _quiet():
            plane = call(p.loadURDF, str(Path(data.getDataPath()) / GROUND_URDF))
            self._body = self._load(p, data, initial_pose)
        call(p.changeDynamics, plane, -1, lateralFriction=ground_friction)
        joints = {call(p.getJointInfo, self._body, j)[1].decode(): j
                  for j in range(call(p.getNumJoints, self._body))}
        self._left = [joints[name] for name in self.robot.left_wheels]
        self._right = [joints[name] for name in self.robot.right_wheels]
        self._wheels = self._left + self._right
        for joint in self._wheels:
            call(p.changeDynamics, self._body, joint, lateralFriction=self.robot.wheel_friction,
                 rollingFriction=0.0, spinningFriction=0.0)
        if 'caster_joint' in joints:  # a ball that rolls freely
            call(p.changeDynamics, self._body, joints['caster_joint'], lateralFriction=0.0,
                 rollingFriction=0.0, spinningFriction=0.0)
        self._apply_wheels(0.0, 0.0)
        for _ in range(round(SETTLE_TIME / dt)):
            call(p.stepSimulation)
            self._recentre()
        self._dead_reckoned = self._chassis()[0], self.wheel_twist()
        self._record()

    # --- set-up -----------------------------------------------------------
    def _call(self, function: Any, *args: Any, **kwargs: Any) -> Any:
        return function(*args, physicsClientId=self._client, **kwargs)

    def _load(self, p: Any, data: Any, pose: Pose) -> int:
        orientation = p.getQuaternionFromEuler((0.0, 0.0, pose.theta))
        position = (pose.x, pose.y, 0.0)
        if self.robot.urdf:
            return self._call(p.loadURDF, str(Path(data.getDataPath()) / self.robot.urdf),
                              position, orientation)
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / 'diff_drive.urdf'
            path.write_text(diff_drive_urdf(self.robot.wheel_radius, self.robot.track))
            return self._call(p.loadURDF, str(path), position, orientation)

    def close(self) -> None:
        """Disconnect the world (the base cannot step after this)."""
        if not self._closed:
            self._closed = True
            self._p.disconnect(physicsClientId=self._client)

    def __enter__(self) -> PhysicsBase:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    # --- time -------------------------------------------------------------
    @property
    def t(self) -> float:
        """Return the simulated time (s) since the robot settled."""
        return self.steps * self.dt

    @property
    def odometry_period(self) -> float:
        """Return the time (s) between two odometry instants."""
        return self.steps_per_odometry * self.dt

    @property
    def odometry_delay(self) -> float:
        """Return how old (s) the pose :meth:`odometry` reports is: its stamp is t minus this."""
        return self._delay_steps * self.dt

    # --- commands ---------------------------------------------------------
    def set_command(self, v: float, omega: float) -> None:
        """Hold the command (v m/s, Omega rad/s), as wheel speeds, from ``cmd_delay`` on."""
        if self._cmd_delay_steps == 0:
            self._take(float(v), float(omega))
        else:
            self._pending.append((self.steps + self._cmd_delay_steps, float(v), float(omega)))

    def _take(self, v: float, omega: float) -> None:
        self._command = UnicycleInput(float(omega), float(v))
        self._command_step = self.steps
        self._apply_wheels(float(v), float(omega))

    @property
    def command(self) -> UnicycleInput:
        """Return the command held (zero once it timed out)."""
        return self._command

    def wheel_speeds(self, v: float, omega: float) -> tuple[float, float]:
        """Return the (left, right) wheel speeds (rad/s) for (v, Omega), each clipped."""
        robot = self.robot
        r, half, limit = robot.wheel_radius, robot.track / 2.0, robot.max_wheel_speed
        return tuple(min(max((v + sign * half * omega) / r, -limit), limit)  # type: ignore
                     for sign in (-1.0, 1.0))

    def _apply_wheels(self, v: float, omega: float) -> None:
        targets = self.wheel_speeds(v, omega)
        if targets == self._wheel_targets:
            return  # a motor keeps its target: nothing to send
        self._wheel_targets = targets
        left, right = targets
        torque = self.robot.max_wheel_torque
        self._call(self._p.setJointMotorControlArray, self._body, self._wheels,
                   self._p.VELOCITY_CONTROL,
                   targetVelocities=[left] * len(self._left) + [right] * len(self._right),
                   forces=[torque] * len(self._wheels))

    # --- stepping ---------------------------------------------------------
    def step(self, count: int = 1) -> None:
        """Advance ``count`` physics steps (a timed-out command stops the wheels first)."""
        for _ in range(count):
            while self._pending and self._pending[0][0] <= self.steps:
                self._take(*self._pending.popleft()[1:])
            if (self.cmd_timeout > 0.0 and self._command != UnicycleInput(0.0, 0.0)
                    and (self.steps - self._command_step) * self.dt >= self.cmd_timeout):
                self._command = UnicycleInput(0.0, 0.0)
                self._apply_wheels(0.0, 0.0)
            self._call(self._p.stepSimulation)
            self._recentre()
            self.steps += 1
            if self.odometry_source == 'wheels':
                self._dead_reckon()
            self._record()

    def step_odometry(self) -> None:
        """Advance to the next odometry instant (:attr:`steps_per_odometry` steps)."""
        self.step(self.steps_per_odometry)

    def _recentre(self) -> None:
        """With body_friction_axes: move the base to the origin, heading along x, in pybullet."""
        if not self.body_friction_axes:
            return
        p = self._p
        (x, y, z), q = self._call(p.getBasePositionAndOrientation, self._body)
        linear, angular = self._call(p.getBaseVelocity, self._body)
        theta = se2.yaw_from_quaternion(*q)
        c, s = math.cos(theta), math.sin(theta)
        turn = p.getQuaternionFromEuler((0.0, 0.0, -theta))
        _, level = p.multiplyTransforms((0.0, 0.0, 0.0), turn, (0.0, 0.0, 0.0), q)

        def back(u: tuple[float, float, float]) -> tuple[float, float, float]:
            return (c * u[0] + s * u[1], -s * u[0] + c * u[1], u[2])

        self._call(p.resetBasePositionAndOrientation, self._body, (0.0, 0.0, z), level)
        self._call(p.resetBaseVelocity, self._body, back(linear), back(angular))
        self._frame = se2.compose_poses(self._frame, Pose(x, y, theta))

    # --- state ------------------------------------------------------------
    def range_problem(self) -> str | None:
        """Return why the base, where it is in pybullet's world now, cannot be simulated."""
        (x, y, _), _ = self._call(self._p.getBasePositionAndOrientation, self._body)
        outside = position_problem(x, y)
        return None if outside is None else f'the base drove to {outside}'

    def _chassis(self) -> tuple[Pose, UnicycleInput]:
        p = self._p
        (x, y, _), q = self._call(p.getBasePositionAndOrientation, self._body)
        (vx, vy, _), (_, _, wz) = self._call(p.getBaseVelocity, self._body)
        theta = se2.yaw_from_quaternion(*q)
        v = math.cos(theta) * vx + math.sin(theta) * vy
        return se2.compose_poses(self._frame, Pose(x, y, theta)), UnicycleInput(wz, v)

    def wheel_twist(self) -> UnicycleInput:
        """Return the nominal twist of the measured wheel speeds (what encoders tell)."""
        states = self._call(self._p.getJointStates, self._body, self._wheels)
        speeds = [state[1] for state in states]
        n = len(self._left)
        left, right = sum(speeds[:n]) / n, sum(speeds[n:]) / n
        r, track = self.robot.wheel_radius, self.robot.track
        return UnicycleInput(r * (right - left) / track, r * (right + left) / 2.0)

    def _dead_reckon(self) -> None:
        twist = self.wheel_twist()
        pose = se2.plus(self._dead_reckoned[0], (self.dt * twist.omega, self.dt * twist.v, 0.0))
        self._dead_reckoned = pose, twist

    def _record(self) -> None:
        if self.odometry_source == 'wheels':
            self._history.append(self._dead_reckoned)
        elif self._delay_steps > 0:
            self._history.append(self._chassis())

    def ground_truth(self) -> tuple[Pose, UnicycleInput]:
        """Return the chassis pose and body twist (Omega, v) now."""
        return self._chassis()

    def odometry(self) -> tuple[Pose, UnicycleInput]:
        """Return what the base reports: pose and twist ``odom_delay`` ago (the oldest kept)."""
        if self.odometry_source == 'chassis' and self._delay_steps == 0:
            return self._chassis()
        return self._history[0]
