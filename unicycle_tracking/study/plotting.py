# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The paper's four-panel figure (Figures 5 and 6 of Section 6).

(a) trajectories, reference in black; (b) the Lyapunov function L of the
spatial error on a log axis; (c) heading error; (d) position error. One line
per run; runs are :class:`Trajectory` objects, simulated or read from a bag.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from unicycle_tracking.core.geometry.group_error import (  # noqa: E402
    heading_error, lyapunov_pose, position_error, spatial_error_pose)
from unicycle_tracking.core.sim.simulation import Trajectory  # noqa: E402

#: Fixed colours so that every figure shows a controller the same way.
COLOURS = {'spatial': 'tab:red', 'kanayama': 'tab:blue', 'panteley': 'tab:green',
           'ramsete': 'tab:purple'}


def four_panel_figure(runs: Mapping[str, Trajectory], title: str, path: Path) -> Path:
    """Write the four-panel comparison of ``runs`` (label -> trajectory) to a PNG."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 9), constrained_layout=True)
    ax_xy, ax_lyap, ax_head, ax_pos = axes.ravel()
    first = next(iter(runs.values()))
    ax_xy.plot(first.reference.x, first.reference.y, color='black', linewidth=2.5,
               label='reference')
    for label, run in runs.items():
        colour = COLOURS.get(label.split()[0])
        ax_xy.plot(run.state.x, run.state.y, color=colour, label=label)
        ax_xy.plot(run.state.x[0], run.state.y[0], 'o', color=colour)
        lyap = lyapunov_pose(spatial_error_pose(run.state, run.reference, np), np)
        ax_lyap.semilogy(run.t, np.maximum(lyap, 1e-16), color=colour, label=label)
        ax_head.plot(run.t, heading_error(run.state, run.reference), color=colour, label=label)
        ax_pos.plot(run.t, position_error(run.state, run.reference, np), color=colour,
                    label=label)
    ax_xy.set(title='(a) trajectories', xlabel='x (m)', ylabel='y (m)', aspect='equal')
    ax_lyap.set(title='(b) Lyapunov function L(E) of the spatial error', xlabel='t (s)',
                ylabel='L')
    ax_head.set(title='(c) heading error', xlabel='t (s)', ylabel='theta - theta_d (rad)')
    ax_pos.set(title='(d) position error', xlabel='t (s)', ylabel='|p - p_d| (m)')
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize='small')
    fig.suptitle(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def rate_map_figure(reference_path: tuple[np.ndarray, np.ndarray], xs: np.ndarray,
                    ys: np.ndarray, rates: np.ndarray, title: str, path: Path) -> Path:
    """
    Draw the spatial law's linearised decay rate as a function of the error origin.

    ``rates`` has shape (len(ys), len(xs)); the reference path is drawn in
    black, the best origin of the grid marked.
    """
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    mesh = ax.pcolormesh(xs, ys, rates, shading='auto', cmap='viridis')
    fig.colorbar(mesh, ax=ax, label='decay rate lambda (1/s): eps ~ exp(-lambda t)')
    ax.plot(*reference_path, color='black', linewidth=1.5, label='reference')
    row, col = np.unravel_index(np.argmax(rates), rates.shape)
    ax.plot(xs[col], ys[row], marker='*', color='red', markersize=14, linestyle='none',
            label=f'best origin ({xs[col]:g}, {ys[row]:g}): {rates[row, col]:.3f}/s')
    ax.set_xlabel('error origin x (m)')
    ax.set_ylabel('error origin y (m)')
    ax.set_title(title)
    ax.set_aspect('equal')
    ax.legend(loc='upper right', fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return path


def robustness_figure(rows: list[dict], path: Path) -> Path:
    """
    Draw the robustness study: steady RMS position error per base and controller.

    ``rows`` carry ``base``, ``controller``, ``compensated`` and ``rms_position``
    (m); bars without and with the mismatch compensation side by side, on a
    log scale, the goal (3 cm RMS) marked.
    """
    bases = list(dict.fromkeys(r['base'] for r in rows))
    controllers = sorted({r['controller'] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    width = 0.8 / len(controllers)
    for ax, compensated in zip(axes, (False, True)):
        for i, controller in enumerate(controllers):
            values = [next((r['rms_position'] for r in rows if r['base'] == b
                            and r['controller'] == controller
                            and r['compensated'] == compensated), np.nan) for b in bases]
            ax.bar(np.arange(len(bases)) + (i - (len(controllers) - 1) / 2) * width,
                   np.maximum(values, 1e-7), width, label=controller)
        ax.axhline(0.03, color='black', linestyle='--', linewidth=1, label='goal: 3 cm')
        ax.set_yscale('log')
        ax.set_xticks(np.arange(len(bases)), bases, rotation=30, ha='right', fontsize=8)
        ax.set_title('with compensate_mismatch' if compensated else 'the laws as written')
        ax.grid(True, axis='y', alpha=0.3)
    axes[0].set_ylabel('steady-state RMS position error (m), on the truth')
    axes[1].legend(fontsize=8)
    fig.suptitle('Robustness on simulated bases (real-robot ellipse; the model at 50 Hz, '
                 'the physics bases at 48 Hz)')
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return path
