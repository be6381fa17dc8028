# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Benchmarks 1 and 2: the control law and the batch simulation (no ROS).

1. One ``spatial`` evaluation on scalars (the controller's own call) against
   a direct numpy transcription of the paper's matrix formula and against
   bare float arithmetic of the component form written inline; and the batch
   evaluation at N = 10^4 in ns per evaluation.
2. 10,000 initial conditions x 30 s at 100 Hz under ``spatial`` on the
   paper's ellipse, against looping the scalar path over the same runs
   (a sample of them timed and scaled).
8. The search for the best error origin (``core.control.linearisation.best_error_origin``),
   against one origin's Floquet rate.
"""

from __future__ import annotations

import math
import time

from benchmarks.timing import per_call, Row, verdict
import numpy as np

from unicycle_tracking.core.control.controllers import make_controller
from unicycle_tracking.core.control.controllers.spatial import spatial_correction_matrix
from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
from unicycle_tracking.core.sim.simulation import simulate
from unicycle_tracking.study.paper import PAPER_CASES, PAPER_DURATION


def bare_component_law(x, y, th, xd, yd, thd, omega_d, v_d):
    """Compute the component form as plain float arithmetic, nothing else."""
    c, s = math.cos(th - thd), math.sin(th - thd)
    wx = c * x + s * y - xd
    wy = -s * x + c * y - yd
    return (omega_d - 2.0 * s - (yd * wx - xd * wy),
            v_d - (math.cos(thd) * wx + math.sin(thd) * wy))


def control_law() -> list[Row]:
    controller = make_controller('spatial')
    state, reference = Pose(1.2, -0.7, 0.4), Pose(3.0, 1.0, 1.9)
    u_d = UnicycleInput(0.5, 2.0)
    X, X_d = se2.from_xy_theta(*state), se2.from_xy_theta(*reference)
    ours = per_call(lambda: controller.command(state, reference, u_d), 20000)
    matrix = per_call(lambda: spatial_correction_matrix(X, X_d), 2000)
    bare = per_call(lambda: bare_component_law(1.2, -0.7, 0.4, 3.0, 1.0, 1.9, 0.5, 2.0), 20000)
    n = 10_000
    rng = np.random.default_rng(0)
    states = Pose(*rng.normal(size=(3, n)))
    refs = Pose(*rng.normal(size=(3, n)))
    u_ds = UnicycleInput(rng.normal(size=n), rng.normal(size=n))
    batch = per_call(lambda: controller.command(states, refs, u_ds, np), 50) / n
    return [
        Row('1. spatial law, scalar vs matrix transcription', f'{ours * 1e9:.0f} ns',
            f'{matrix * 1e9:.0f} ns', f'{matrix / ours:.1f}x faster', '>= 10x faster',
            verdict(matrix / ours >= 10)),
        Row('1. spatial law, scalar vs bare float arithmetic', f'{ours * 1e9:.0f} ns',
            f'{bare * 1e9:.0f} ns', f'{ours / bare:.2f}x slower', '<= 1.5x slower',
            verdict(ours / bare <= 1.5)),
        Row('1. spatial law, batch N = 10^4', f'{batch * 1e9:.1f} ns/eval',
            f'{ours * 1e9:.0f} ns scalar', f'{ours / batch:.0f}x faster', '(reported)', '-'),
    ]


def batch_simulation() -> list[Row]:
    case = PAPER_CASES[0]
    controller = make_controller('spatial')
    n, dt = 10_000, 0.01
    rng = np.random.default_rng(1)
    start = case.reference.pose(0.0)
    initial = Pose(start.x + rng.uniform(-5, 5, n), start.y + rng.uniform(-5, 5, n),
                   start.theta + rng.uniform(-math.pi, math.pi, n))
    began = time.perf_counter()
    simulate(controller, case.reference, initial, PAPER_DURATION, dt, record_every=3000)
    batch = time.perf_counter() - began
    sample = 10
    began = time.perf_counter()
    for i in range(sample):
        simulate(controller, case.reference, Pose(*(float(f[i]) for f in initial)),
                 PAPER_DURATION, dt)
    loop = (time.perf_counter() - began) / sample * n
    return [Row('2. batch simulation, 10^4 runs x 30 s at 100 Hz', f'{batch:.2f} s',
                f'{loop:.0f} s (scalar loop, {sample} runs timed, scaled)',
                f'{loop / batch:.0f}x faster', '>= 50x faster and < 5 s',
                verdict(loop / batch >= 50 and batch < 5))]


def best_origin() -> list[Row]:
    """8. The best error origin for the paper's ellipse, against one origin's Floquet rate."""
    from unicycle_tracking.core.control.linearisation import best_error_origin, floquet_decay_rates
    reference = PAPER_CASES[0].reference
    single = per_call(lambda: floquet_decay_rates(reference, [[0.0, 0.0]], steps=400), 3, 3)
    search = per_call(lambda: best_error_origin(reference), 1, 3)
    origin, rate = best_error_origin(reference)
    # what error_origin_mode auto does: the lap as reference_path's 400 timed poses
    from unicycle_tracking.core.control.error_origin import auto_error_origin
    t = np.linspace(0.0, reference.period, 401)
    lap = reference.pose(t)
    auto = per_call(lambda: auto_error_origin(t, lap), 1, 3)
    (ax, ay), auto_rate = auto_error_origin(t, lap)
    return [Row('8. error_origin search, paper ellipse', f'{search:.2f} s -> origin '
                f'({origin[0]:.2f}, {origin[1]:.2f}), {rate:.3f} /s', f'{single * 1e3:.0f} ms one '
                'origin', f"{search / single:.0f} origins' worth", '< 1 s',
                verdict(search < 1.0)),
            Row('8. error_origin auto, from the 400-pose reference_path lap', f'{auto:.2f} s -> '
                f'({ax:.2f}, {ay:.2f}), {auto_rate:.3f} /s', f'{search:.2f} s on the analytic '
                'curve', f'{auto / search:.2f}x', '< 1 s', verdict(auto < 1.0))]
