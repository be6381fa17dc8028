# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
An action server that never blocks its node's executor: a node and a thread of its own.

rclpy deserialises a goal request in the executor that spins the server's
node: a 1,000,000-pose nav_msgs/Path takes about 18 s to become Python
objects, and a controller whose odometry, watchdog and commands share that
executor would be blind for as long. :class:`ActionThread` puts the server
on an internal node (``<name>_goals``, in the owner's namespace and context,
as Nav2's servers keep an internal ``<name>_rclcpp_node``) spun by a
multi-threaded executor of ``GOAL_THREADS`` workers from a daemon thread of
its own: goals are taken in, checked and answered there while the owner's
executor goes on. An execute callback may block its worker until its goal
ends (a waiting coroutine would instead be resumed at every turn of an
rclpy executor, keeping a core busy for as long as a goal runs); the other
workers take replans, cancels and result requests meanwhile.

Python's cyclic garbage collector is paused while a request is taken, and
what was taken is frozen (``gc.freeze``, as the runner freezes what start-up
built) before it resumes: a collection that walks millions of new objects
holds the interpreter for hundreds of milliseconds, the other thread
included (measured for 200,000 poses, the longest gap in another thread's
1 ms loop: 176 ms while taken with the collector on; 227 ms at the first
collection after a pause alone; 46 ms paused and frozen). A message is a
tree, never a cycle: reference counting frees it as usual, frozen or not.
"""

from __future__ import annotations

import gc
import threading
import time
from typing import Any, Callable

import rclpy
from rclpy.action import ActionServer
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

SPIN_SLICE = 0.05  # s between two looks at the stop flag
GOAL_THREADS = 4  # a running goal, its replacement, cancels and results, one to spare
SETTLE = 0.1  # s the thread spins on after the goals are answered: their results go out


class _PausingCollector(ActionServer):
    """An ActionServer that takes its requests with the cyclic collector paused, then frozen."""

    def take_data(self) -> Any:
        """Take what is ready (a goal may be megabytes of poses) with the collector paused."""
        enabled = gc.isenabled()
        gc.disable()
        try:
            return super().take_data()
        finally:
            gc.freeze()  # no collection walks what was taken
            if enabled:
                gc.enable()


class ActionThread:
    """Serve one action from an internal node spun in a thread of its own."""

    def __init__(self, owner: Node, action_type: Any, action_name: str,
                 **callbacks: Callable[..., Any]) -> None:
        """Create the internal node and the server (``callbacks``: ActionServer's keywords)."""
        self.node = rclpy.create_node(f'{owner.get_name()}_goals',
                                      namespace=owner.get_namespace(), context=owner.context)
        self.executor = MultiThreadedExecutor(GOAL_THREADS, context=owner.context)
        self.executor.add_node(self.node)
        self.server = _PausingCollector(self.node, action_type, action_name, **callbacks)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name=f'{action_name} goals',
                                        daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.node.context.ok():
            try:
                self.executor.spin_once(timeout_sec=SPIN_SLICE)
            except Exception:  # noqa: B902 - the context shut down under the spin
                return

    def close(self, settled: Callable[[], bool] = lambda: True, timeout: float = 1.0) -> None:
        """
        Stop the thread once ``settled()`` (goals answered) or after ``timeout``; destroy all.

        A thread still inside a callback after the timeout (a request being
        taken) keeps its server and node: the process ends around them.
        """
        deadline = time.monotonic() + timeout
        while not settled() and time.monotonic() < deadline and self._thread.is_alive():
            time.sleep(0.01)
        time.sleep(min(SETTLE, max(deadline - time.monotonic(), 0.0)))  # the responses go out
        self._stop.set()
        self._thread.join(timeout=max(deadline - time.monotonic(), SPIN_SLICE * 2))
        if self._thread.is_alive():
            return
        self.executor.shutdown(timeout_sec=SPIN_SLICE)
        self.server.destroy()
        self.node.destroy_node()
