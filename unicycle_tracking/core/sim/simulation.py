# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Closed-loop simulation of the kinematic unicycle under zero-order hold.

Each step holds the command u_k for dt and integrates exactly on SE(2):
X_{k+1} = X_k exp(dt (B u_k)^wedge) (paper eq. (lie_group_dynamics)).

One loop serves both paths. Given a scalar initial pose it runs on Python
floats with ``math`` (the path a node takes once per message); given arrays
of N initial poses it runs all N at once with ``numpy`` -- a loop over time
steps, never over runs.

:func:`run_node_loop` runs what the controller node runs instead -- its
:class:`TrackingLoop` (limits, feed-forward, error origin) -- against a
:class:`UnicycleModel` base (impairments, limits, noise), offline: the
robustness study and the path tests judge the node's behaviour with it.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from unicycle_tracking.core.control.controllers.base import Controller
from unicycle_tracking.core.control.feedforward import reference_input
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import FloatArray, Pose, UnicycleInput
from unicycle_tracking.core.loop.reference_buffer import ReferenceSample
from unicycle_tracking.core.trajectory.references import CurveReference

LOOKAHEAD = 0.1  # s: how far ahead reference_publisher sends samples (its default lookahead)


@dataclass(frozen=True)
class Trajectory:
    """
    A recorded closed-loop run.

    ``t`` has shape (K+1,); ``state`` fields (K+1,) for one run or (K+1, N)
    for a batch; ``reference`` fields (K+1,); ``command`` fields (K,) or (K, N).
    With ``record_every = r`` only every r-th sample is kept.
    """

    t: FloatArray
    state: Pose
    reference: Pose
    command: UnicycleInput


def simulate(controller: Controller, reference: CurveReference, initial_pose: Pose,
             duration: float, dt: float, feedforward: str = 'continuous',
             record_every: int = 1) -> Trajectory:
    """Run the closed loop from ``initial_pose`` (floats, or arrays for a batch)."""
    if not (dt > 0.0 and duration > 0.0 and record_every >= 1):
        raise ValueError('dt and duration must be positive and record_every >= 1')
    steps = int(round(duration / dt))
    t = np.arange(steps + 1) * dt
    ref = reference.pose(t)
    ff = reference_input(reference, t[:-1], dt, feedforward)
    batch = np.ndim(initial_pose.x) > 0
    m: Any = np if batch else math
    if batch:
        state = Pose(*(np.asarray(f, dtype=float).copy() for f in initial_pose))
        ref_k, ff_k = ref, ff
    else:
        state = Pose(*(float(f) for f in initial_pose))
        ref_k = Pose(*(f.tolist() for f in ref))
        ff_k = UnicycleInput(*(f.tolist() for f in ff))
    kept = np.arange(0, steps + 1, record_every)
    width = np.shape(state.x)
    states = np.empty((len(kept), 3) + width)
    commands = np.empty(((steps + record_every - 1) // record_every, 2) + width)
    states[0] = state
    row = 1
    for k in range(steps):
        u = controller.command(state, Pose(ref_k.x[k], ref_k.y[k], ref_k.theta[k]),
                               UnicycleInput(ff_k.omega[k], ff_k.v[k]), m)
        if k % record_every == 0:
            commands[k // record_every] = u
        state = se2.plus(state, (dt * u.omega, dt * u.v, 0.0), m)
        if (k + 1) % record_every == 0:
            states[row] = state
            row += 1
    return Trajectory(t[kept], Pose(*np.moveaxis(states, 1, 0)),
                      Pose(*(f[kept] for f in ref)), UnicycleInput(*np.moveaxis(commands, 1, 0)))


def run_node_loop(loop: Any, model: Any, reference: Any, duration: float,
                  dt: float, lookahead: float = LOOKAHEAD) -> Trajectory:
    """
    Run a TrackingLoop on a UnicycleModel for ``duration``; judge on the truth.

    By step k the loop has the reference samples on the dt grid up to
    t_k + ``lookahead`` (at least one step ahead), as a publisher with that
    lookahead sends them, and the model's measured pose; the model holds the
    command for dt. The trajectory's state is the model's true pose, its
    command the loop's output at each of the K + 1 instants.
    """
    steps = int(round(duration / dt))
    t = np.arange(steps + 1) * dt
    ahead = max(1, math.ceil(round(lookahead / dt, 9)))
    truth, commands = [], []
    for k in range(steps + 1):
        for when in [(k + i) * dt for i in (range(ahead + 1) if k == 0 else [ahead])]:
            pose, u = reference.pose(when), reference.control_input(when)
            loop.add_reference(ReferenceSample(when, Pose(*map(float, pose)),
                                               UnicycleInput(float(u.omega), float(u.v))))
        truth.append(model.pose)
        command = loop.step(float(t[k]), model.measured_pose()).command
        commands.append(command)
        model.set_command(command, float(t[k]))
        model.step(float(t[k]), dt)
    return Trajectory(t, Pose(*(np.array(f) for f in zip(*truth))), reference.pose(t),
                      UnicycleInput(*(np.array(f) for f in zip(*commands))))
