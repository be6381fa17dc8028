# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The ``auto`` error origin's search, off the control loop.

With ``error_origin_mode`` auto the loop follows the reference until one lap
of it is known (``reference_path``: timed poses); :class:`OriginSearch` then
finds the origin with the fastest linearised decay for that lap
(:func:`~unicycle_tracking.core.control.error_origin.auto_error_origin`,
paper Section 5) in a daemon thread, and hands the result to the loop's
:class:`~unicycle_tracking.core.control.error_origin.AutoOrigin` when the
node polls it (its watchdog). The decisions:

* a lap larger than ``max_bytes`` is refused before it is decoded; the same
  lap again (a latched re-send) starts nothing;
* one search at a time: a newer lap cancels the running one and is
  searched when it has ended;
* the origin found is taken only while the reference tracked lies within
  ``LAP_FIT`` of the lap; otherwise, or for a law with no error frame, or a
  lap that cannot be searched, the loop keeps following, and says why once.
"""

from __future__ import annotations

import math
import threading
from typing import Callable, NamedTuple

import numpy as np

from unicycle_tracking.core.control.error_origin import (
    auto_error_origin, AutoOrigin, distance_to_lap, LAP_FIT)
from unicycle_tracking.core.geometry.se2 import FloatArray, Pose
from unicycle_tracking.core.loop.tracking import TrackingLoop

#: a lap's bytes to its pose times (s) and poses; raises ValueError (or any error) if unusable
Decode = Callable[[bytes], tuple[FloatArray, Pose]]


class Outcome(NamedTuple):
    """What a finished search did: ``chosen`` an origin (info), or kept following (a warning)."""

    chosen: bool
    text: str


class OriginSearch:
    """The search of the fastest error origin for the laps offered, one at a time."""

    def __init__(self, decode: Decode, max_bytes: int) -> None:
        self.decode = decode
        self.max_bytes = max_bytes
        self.searched: bytes | None = None  # the lap offered last
        self.pending: bytes | None = None  # the lap waiting for a search
        self._thread: threading.Thread | None = None
        self._cancel = threading.Event()
        self._result: dict = {}

    def offer(self, data: bytes, again: bool = False) -> str | None:
        """
        Queue a lap for the search; return why it cannot be searched (too large), or None.

        ``again``: search it even if it is the lap searched last (the rule
        that took that result was replaced).
        """
        if len(data) > self.max_bytes:
            return f'reference_path of {len(data)} bytes: the search takes at most ' \
                f'{self.max_bytes} bytes'
        if again or data != self.searched:
            self.searched = self.pending = data
            if self.running():
                self._cancel.set()  # the pending lap starts when it has ended
        return None

    def running(self) -> bool:
        """Return True while a search thread runs."""
        return self._thread is not None and self._thread.is_alive()

    def poll(self, loop: TrackingLoop) -> Outcome | None:
        """
        Apply a finished search to ``loop``'s origin rule; start the pending lap's search.

        Returns what was decided (for the node to log), or None when
        nothing finished. Only an :class:`AutoOrigin` rule is changed.
        """
        outcome = None
        if self._thread is not None and not self._thread.is_alive():
            self._thread = None
            if not self._cancel.is_set():
                outcome = self._apply(self._result, loop)
        if self._thread is None and self.pending is not None:
            refused = self._start(loop)
            if refused is not None:
                outcome = keep_following(loop, refused)
        return outcome

    def cancel(self) -> None:
        """Stop the running search (its thread ends at its next check); drop the pending lap."""
        self._cancel.set()
        self.pending = None

    def _start(self, loop: TrackingLoop) -> str | None:
        """Start the search of the pending lap for the loop's law; return why not, or None."""
        data, self.pending = self.pending, None
        controller = loop.controller
        if not controller.has_error_frame:
            return f'{controller.name} has no error frame'
        gains = controller.linearisation_gains()
        cancel = self._cancel = threading.Event()
        result = self._result = {}
        decode = self.decode

        def search() -> None:
            try:
                t, lap = decode(data)
            except Exception as error:  # noqa: B902 - whatever the decoder raises for bad bytes
                result['error'] = f'reference_path unusable: {error}'
                return
            try:
                result['found'] = auto_error_origin(t, lap, gains, cancel.is_set)
                result['lap'] = np.column_stack((lap.x, lap.y))
            except ValueError as error:
                result['error'] = str(error)
        self._thread = threading.Thread(target=search, name='origin search', daemon=True)
        self._thread.start()
        return None

    @staticmethod
    def _apply(result: dict, loop: TrackingLoop) -> Outcome | None:
        """Take a search's result: the origin while the reference is on its lap, or follow."""
        if 'error' in result:
            return keep_following(loop, result['error'])
        if not isinstance(loop.origin, AutoOrigin):
            return None  # the mode changed live meanwhile
        (origin, rate), lap = result['found'], result['lap']
        latest = loop.references.latest
        off = math.inf if latest is None else distance_to_lap(lap, latest.pose)
        if off > LAP_FIT:
            return keep_following(loop, f'the lap on reference_path is {off:.3g} m from the '
                                  'reference tracked')
        loop.origin.choose(origin, lap, f'{origin[0]:.6g}, {origin[1]:.6g} '
                                        f'(decay rate {rate:.4g} /s)')
        return Outcome(True, f'error origin auto: ({origin[0]:.3f}, {origin[1]:.3f}), '
                             f'linearised decay rate {rate:.3f} /s')


def keep_following(loop: TrackingLoop, reason: str) -> Outcome:
    """Drop a chosen origin (auto keeps following) and say why."""
    if isinstance(loop.origin, AutoOrigin):
        loop.origin.forget(f'keeping follow: {reason}')
    return Outcome(False, f'error origin auto: {reason}; keeping follow')
