# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""An rclpy node in a context of its own, spun in a background thread."""

from __future__ import annotations

import threading
from typing import Any, Callable, TypeVar

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

T = TypeVar('T')


class BackgroundNode:
    """
    A node for tools that observe a running system (progress, tests, benchmarks).

    Its own :class:`rclpy.Context` keeps it apart from any other rclpy use in
    the process, and it installs no signal handlers (its host decides what
    Ctrl-C does); :meth:`close` shuts it down and joins the thread.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # the context was shut down under the spin
                return

    def call(self, function: Callable[[], T], timeout: float = 10.0) -> T:
        """
        Return ``function()`` as called in the spin thread; what it raises is raised here.

        rclpy's ActionClient files a goal, cancel or result request under its
        sequence number only after sending it, so a spin in another thread can
        take the answer first, drop it ("Ignoring unexpected goal response")
        and leave the future pending for ever (ros2/rclpy#1123). Sent from the
        spin thread, a request is filed before any answer is taken. TimeoutError
        after ``timeout`` s (the spin thread is held up); RuntimeError once closed.
        """
        if not self.context.ok():
            raise RuntimeError(f'{self.name} is closed: nothing spins to call {function}')
        outcome: list[tuple[Any, BaseException | None]] = []
        done = threading.Event()

        def run() -> None:  # an error raised in a task would end the spin thread
            try:
                outcome.append((function(), None))
            except Exception as error:  # noqa: B902 - handed to the caller
                outcome.append((None, error))
            finally:
                done.set()
        task = self.executor.create_task(run)
        if not done.wait(timeout):
            task.cancel()
            raise TimeoutError(f'the spin thread did not run {function} in {timeout} s')
        value, error = outcome[0]
        if error is not None:
            raise error
        return value

    def close(self) -> None:
        """Shut the context down, join the thread, destroy the node."""
        rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=2.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()

    def __enter__(self) -> 'BackgroundNode':
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
