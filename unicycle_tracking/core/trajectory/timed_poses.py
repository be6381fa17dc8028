# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A reference from a file of timed poses (t, x, y, theta): the user's own trajectory.

Between two rows the reference moves along the SE(2) geodesic, X_k exp(s
log(X_k^-1 X_{k+1})), s = (t - t_k) / (t_{k+1} - t_k): a constant body twist,
which is a unicycle motion (paper eq. (desired_trajectory_dynamics)) only
when its lateral part is zero. Rows that would make the robot slide
sideways (lateral speed above ``LATERAL_TOLERANCE``) are refused, naming the
first such segment: the file must describe something a unicycle can do.
Reference time 0 is the first row; after the last row the reference stands
at the last pose with zero input.

Files: CSV with columns ``t,x,y,theta`` (a header line is optional), or YAML,
a list of ``{t, x, y, theta}`` mappings or of ``[t, x, y, theta]`` lists.
Every problem is one :class:`ValueError` line.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
import functools
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from unicycle_tracking.core.geometry import se2
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput
import yaml

LATERAL_TOLERANCE = 1e-3  # m/s of sideways speed a segment may ask for (rounding of the file)
COLUMNS = ('t', 'x', 'y', 'theta')


@dataclass(frozen=True)
class TimedPoses:
    """Rows (t, x, y, theta), times strictly increasing from 0."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray

    @classmethod
    def from_rows(cls, rows: Sequence[Sequence[float]]) -> 'TimedPoses':
        """Check the rows (at least 2, finite, increasing times, feasible) and build it."""
        if len(rows) < 2:
            raise ValueError(f'needs at least 2 timed poses, got {len(rows)}')
        table = np.asarray(rows, dtype=float)
        if table.ndim != 2 or table.shape[1] != 4:
            raise ValueError('each row needs t, x, y, theta')
        require_finite(table, 'row')
        steps = np.diff(table[:, 0])
        if np.any(steps <= 0.0):
            row = int(np.flatnonzero(steps <= 0.0)[0])
            raise ValueError(f'times must increase: row {row + 2} (t = {table[row + 1, 0]:g}) '
                             f'does not come after row {row + 1}')
        poses = cls(table[:, 0] - table[0, 0], table[:, 1], table[:, 2], table[:, 3])
        lateral = np.abs(poses._segment_twists[2]) / steps
        if np.any(lateral > LATERAL_TOLERANCE):
            row = int(np.flatnonzero(lateral > LATERAL_TOLERANCE)[0])
            raise ValueError(f'rows {row + 1}-{row + 2} ask for {lateral[row]:.3g} m/s sideways: '
                             'not a unicycle motion (give theta along the direction of travel)')
        return poses

    @functools.cached_property
    def _segment_twists(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return each segment's log(X_k^-1 X_{k+1}), computed once."""
        start = Pose(self.x[:-1], self.y[:-1], self.theta[:-1])
        end = Pose(self.x[1:], self.y[1:], self.theta[1:])
        return se2.minus(end, start, np)

    @property
    def period(self) -> float:
        """Return the duration (s) from the first row to the last."""
        return float(self.t[-1])

    def _segment(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.t[-1])
        k = np.clip(np.searchsorted(self.t, t, side='right') - 1, 0, len(self.t) - 2)
        return k, (t - self.t[k]) / (self.t[k + 1] - self.t[k])

    def pose(self, t: Any) -> Pose:
        """Return X_d(t) (the last pose after the end)."""
        k, s = self._segment(t)
        omega, v_x, v_y = (c[k] for c in self._segment_twists)
        if np.ndim(t):
            return se2.plus(Pose(self.x[k], self.y[k], self.theta[k]),
                            (s * omega, s * v_x, s * v_y), np)
        s = float(s)  # one time (a node, the Floquet integration): Python floats
        return se2.plus(Pose(float(self.x[k]), float(self.y[k]), float(self.theta[k])),
                        (s * float(omega), s * float(v_x), s * float(v_y)))

    def control_input(self, t: Any) -> UnicycleInput:
        """Return u_d(t): the segment's twist over its duration (zero after the end)."""
        k, _ = self._segment(t)
        omega, v_x, _ = self._segment_twists
        duration = self.t[k + 1] - self.t[k]
        moving = np.asarray(t, dtype=float) < self.t[-1]
        u = UnicycleInput(np.where(moving, omega[k] / duration, 0.0),
                          np.where(moving, v_x[k] / duration, 0.0))
        return u if np.ndim(t) else UnicycleInput(float(u.omega), float(u.v))


def require_finite(table: np.ndarray, noun: str) -> None:
    """Raise ValueError naming the first row of ``table`` (``noun`` n) that is not finite."""
    if not np.all(np.isfinite(table)):
        row = int(np.flatnonzero(~np.all(np.isfinite(table), axis=1))[0])
        raise ValueError(f'{noun} {row + 1} is not finite: {table[row].tolist()}')


def load_timed_poses(path: Path) -> TimedPoses:
    """Read a CSV or YAML file of timed poses; ValueError (one line) on any problem."""
    rows = read_rows(path, COLUMNS, 'timed poses')
    try:
        return TimedPoses.from_rows(rows)
    except ValueError as error:
        raise ValueError(f'{path}: {error}') from None


def read_rows(path: Path, columns: Sequence[str], what: str) -> list[list[float]]:
    """
    Return the numeric rows of a CSV or YAML file (one-line ValueError naming ``what``).

    CSV: an optional header naming ``columns`` (or a leading part of them);
    YAML: a list of mappings by column name, or of lists.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ValueError(f'cannot read {path}: {error.strerror}') from None
    try:
        return (_yaml_rows(text, columns) if path.suffix in ('.yaml', '.yml')
                else _csv_rows(text, columns))
    except RecursionError:
        raise ValueError(f'{path} does not parse as {what}: nested too deeply') from None
    except (ValueError, TypeError, KeyError, yaml.YAMLError) as error:
        reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ValueError(f'{path} does not parse as {what}: {reason}') from None


def _csv_rows(text: str, columns: Sequence[str]) -> list[list[float]]:
    lines = [row for row in csv.reader(text.splitlines()) if row and row[0].strip()]
    header = [c.strip() for c in lines[0]] if lines else []
    if header and header == list(columns[:len(header)]):
        lines = lines[1:]
    return [[float(c) for c in row] for row in lines]


def _yaml_rows(text: str, columns: Sequence[str]) -> list[list[float]]:
    document = yaml.safe_load(text)
    if not isinstance(document, list):
        raise ValueError('expected a list')
    return [[_number(item[c]) for c in columns if c in item] if isinstance(item, dict)
            else [_number(c) for c in item] for item in document]


def _number(value: Any) -> float:
    """Return a YAML scalar as a float; true and false are not numbers (YAML 1.1 reads yes)."""
    if isinstance(value, bool):
        raise ValueError(f'{str(value).lower()} is not a number')
    return float(value)
