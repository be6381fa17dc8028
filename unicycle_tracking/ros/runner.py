# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Run a node as an executable: ``--help``, bad parameters, signals, exit codes.

* ``--help`` prints the node's description and its parameters (name,
  default, live or not, allowed values) and exits 0.
* A bad parameter prints one line, ``<node>: parameter 'x': got ..., allowed:
  ...``, and exits 2.
* SIGINT and SIGTERM end the spin loop; the node's ``on_shutdown`` runs while
  the context is still valid (the tracking controller publishes a zero
  command there), then the node is destroyed and the process exits 0.
  rclpy's own handlers would shut the context down first, so they are not
  installed (``SignalHandlerOptions.NO``).
"""

from __future__ import annotations

import signal
import sys
import threading
from typing import Callable, Sequence

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from unicycle_tracking.ros.parameters import ParameterError, ParameterSpec


class ManagedNode(Node):
    """A node the runner can stop: ``finished`` ends the loop, ``on_shutdown`` cleans up."""

    finished = False

    def on_shutdown(self) -> None:
        """Last words while the context is valid; nothing by default."""


def help_text(name: str, description: str, specs: Sequence[ParameterSpec]) -> str:
    """Format the ``--help`` page of a node executable."""
    lines = [f'usage: ros2 run unicycle_tracking {name} [--ros-args -p NAME:=VALUE '
             '--params-file FILE -r FROM:=TO ...]', '', description.strip(), '',
             'parameters (live: can be changed with ros2 param set):']
    for spec in specs:
        live = ', live' if spec.live else ''
        allowed = spec.descriptor.additional_constraints
        lines.append(f'  {spec.name} (default {spec.default!r}{live})')
        lines.append(f'      {spec.description}; {allowed}')
    return '\n'.join(lines) + '\n'


def run(name: str, factory: Callable[[], ManagedNode], description: str,
        specs: Sequence[ParameterSpec], argv: Sequence[str] | None = None) -> int:
    """Run the node built by ``factory`` until a signal or ``finished``; return the exit code."""
    argv = list(sys.argv if argv is None else argv)
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    if '-h' in own or '--help' in own:
        sys.stdout.write(help_text(name, description, specs))
        return 0
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = factory()
    except ParameterError as error:
        print(f'{name}: {error}', file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop.is_set() and not node.finished and rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
        node.on_shutdown()
    finally:
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
