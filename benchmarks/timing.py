# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""Timing helpers: best-of-repeats per-call times, and a result row."""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Callable


@dataclass
class Row:
    """One line of the benchmark table."""

    benchmark: str
    measured: str
    baseline: str
    ratio: str
    goal: str
    met: str


def per_call(function: Callable[[], object], calls: int, repeats: int = 5) -> float:
    """Return the best over ``repeats`` of the mean seconds per call of ``function``."""
    best = float('inf')
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        best = min(best, (time.perf_counter() - start) / calls)
    return best


def verdict(ok: bool) -> str:
    """Return 'yes' or 'NO'."""
    return 'yes' if ok else 'NO'
