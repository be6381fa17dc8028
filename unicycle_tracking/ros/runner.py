# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Run a node as an executable: ``--help``, bad parameters, signals, exit codes.

* ``--help`` prints the node's description and its parameters (name,
  default, live or not, allowed values) and exits 0.
* A bad parameter prints one line, ``<node>: parameter 'x': got ..., allowed:
  ...``, and exits 2; any other reason not to start (:class:`StartupError`,
  e.g. an unreadable bag) prints one line and exits 1.
* A lifecycle node (:class:`ManagedLifecycleNode`) with ``autostart`` true is
  configured and activated at once, so ``ros2 run`` works without a
  lifecycle manager; a failed configuration (a bad parameter) is one line and
  exit 2. With ``autostart`` false it waits, unconfigured, for
  ``ros2 lifecycle set`` or a lifecycle manager; the shutdown transition ends
  the process (exit 0).
* A lifecycle request the current state has no transition for (``activate``
  on an active node, ``configure`` while active) is refused (``success:
  false``, one warning) and the node stays as it was; rclpy's own service
  raises inside the executor there, which would end the process with no zero
  command. An exception in a transition callback is one error line and a
  failed transition; an exception escaping the spin loop is one line, every
  node's ``on_exit`` (the zero command), and exit 1.
* SIGINT and SIGTERM end the spin loop; then node by node, in order, a node
  that is ``busy`` (the recorder with messages still queued) is spun on until
  it is done, for at most ``DRAIN_TIMEOUT``, its ``on_exit`` runs while the
  context is still valid (the tracking controller publishes a zero command
  there) and it leaves the executor; then the nodes are destroyed and the
  process exits 0 -- or
  1 with one line when the node ended on a ``failure`` (the recorder on a
  full disk).
  rclpy's own handlers would shut the context down first, so they are not
  installed (``SignalHandlerOptions.NO``). A process that has not ended
  ``EXIT_DEADLINE`` seconds after the first signal (a callback or a start-up
  that does not return), or that gets a second one, calls each node's
  ``emergency_stop`` (the controller's zero command) from the signal's own
  thread and exits 1 with one line: a stop signal is always obeyed within
  seconds.
"""

from __future__ import annotations

from dataclasses import dataclass
import gc
import os
import signal
import sys
import threading
import time
import traceback
from typing import Any, Callable, Collection, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from unicycle_tracking import Error
from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import Setting, setting, settings_of
from unicycle_tracking.ros.parameters import (
    allowed, configure_time_callback, declare_only, ParameterError, read_config,
    shadowed_overrides, unknown_parameters)


SLICE = 0.05  # s the executor spins between two looks at rclpy.ok()
DRAIN_TIMEOUT = 2.0  # s a node may keep working after a stop signal (recorder backlog)
EXIT_DEADLINE = 5.0  # s from the first stop signal to the end of the process, whatever runs


class StartupError(Error):
    """A node that cannot start for a reason other than a parameter (exit 1)."""


@dataclass(frozen=True)
class LifecycleConfig:
    """What a lifecycle node reads before its configure transition."""

    autostart: bool = setting(True, 'configure and activate at start-up (false: wait for a '
                              'lifecycle manager or ros2 lifecycle set)', validation.boolean)


AUTOSTART = settings_of(LifecycleConfig)


class Managed:
    """
    What the runner asks of a node: ``on_spin`` starts, ``finished`` ends the loop, ``on_exit``.

    ``failure`` (one line), set by the node or by ``on_exit``, makes the
    process print it and exit 1.
    """

    failure: str | None = None
    _finished = False
    _on_finish: Callable[[], None] = staticmethod(lambda: None)  # the runner's wake-up

    @property
    def finished(self) -> bool:
        """Return True once the node is done; setting it wakes the runner at once."""
        return self._finished

    @finished.setter
    def finished(self, value: bool) -> None:
        self._finished = value
        if value:
            self._on_finish()

    def busy(self) -> bool:
        """Return True while the node still has work that must not be cut (drained at stop)."""
        return False

    def on_spin(self) -> None:
        """First work, once every node is in the executor and it is about to spin."""

    def on_exit(self) -> None:
        """Last words while the context is valid; nothing by default."""

    def emergency_stop(self) -> None:
        """Last words from another thread when the process must end now; nothing by default."""


class ManagedNode(Managed, Node):
    """A plain node run by :func:`run`."""


class ManagedLifecycleNode(Managed, LifecycleNode):
    """
    A lifecycle node run by :func:`run`: configure checks the parameters.

    Subclasses implement ``configure`` (raising ParameterError or
    StartupError), putting what it creates in ``entities``, and extend
    ``on_activate`` / ``on_deactivate`` / ``on_cleanup``; cleanup and
    shutdown destroy the entities; the shutdown transition ends the process.
    """

    def __init__(self, name: str, **node_options: Any) -> None:
        super().__init__(name, **node_options)
        self.entities: list[Any] = []  # publishers, subscriptions, timers made by configure
        self.declare_settings(AUTOSTART)
        self.autostart = read_config(self, LifecycleConfig).autostart
        self.configure_error: ParameterError | StartupError | None = None
        self._autostarting = False  # the runner prints the error line itself
        # rclpy's change_state service raises RCLError inside the executor for
        # a transition the current state does not have; refuse it instead
        service = self._service_change_state
        service.callback = self._refusing_invalid(service.callback)

    def _refusing_invalid(self, serve: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
        """Wrap rclpy's change_state handler: an invalid transition fails the request."""
        def guarded(request: Any, response: Any) -> Any:
            state = self._state_machine.current_state[1]
            try:
                return serve(request, response)
            except RCLError:
                wanted = request.transition.label or f'id {request.transition.id}'
                self.get_logger().warn(f"lifecycle request '{wanted}' refused: no such "
                                       f"transition from state '{state}'")
                response.success = False
                return response
        return guarded

    def configure(self) -> None:
        """Read and check the parameters, create what the node needs."""
        raise NotImplementedError

    def declare_settings(self, settings: Sequence[Setting]) -> None:
        """Declare settings read at configure: settable while unconfigured, then refused."""
        declare_only(self, settings, lifecycle=True)
        self.add_on_set_parameters_callback(configure_time_callback(settings, self.configured))

    def configured(self) -> bool:
        """Return True while the node is inactive or active (its parameters are in use)."""
        return self._state_machine.current_state[1] not in ('unconfigured', 'finalized')

    def on_configure(self, state: object) -> TransitionCallbackReturn:
        """Configure; a bad parameter (or any failure) fails the transition with one line."""
        self.configure_error = None
        try:
            self.configure()
        except (ParameterError, StartupError) as error:
            self.configure_error = error
        except Exception as error:  # noqa: B902 - one line and a failed transition, never a crash
            self.get_logger().debug(traceback.format_exc())
            self.configure_error = StartupError(f'configure failed: {one_line(error)}')
        if self.configure_error is not None:
            if not self._autostarting:  # for ros2 lifecycle and lifecycle managers
                self.get_logger().error(str(self.configure_error))
            self.destroy_entities()
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: object) -> TransitionCallbackReturn:
        """Leave the robot stopped after a transition callback raised; back to unconfigured."""
        self.get_logger().error(f"transition from state '{state.label}' failed: back to "
                                'unconfigured')
        self.on_exit()
        self.destroy_entities()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: object) -> TransitionCallbackReturn:
        """Destroy what configure created."""
        self.destroy_entities()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: object) -> TransitionCallbackReturn:
        """End the process after the shutdown transition (a finalized node does nothing)."""
        self.destroy_entities()
        self.finished = True
        return TransitionCallbackReturn.SUCCESS

    def destroy_entities(self) -> None:
        """Destroy the publishers, subscriptions and timers in ``entities``."""
        for entity in self.entities:
            for destroy in (self.destroy_publisher, self.destroy_subscription,
                            self.destroy_timer):
                if destroy(entity):
                    break
        self.entities = []

    def start(self) -> ParameterError | StartupError | None:
        """Configure and activate (autostart); return the configuration error, if any."""
        self._autostarting = True
        self.trigger_configure()
        self._autostarting = False
        if self.configure_error is None:
            self.trigger_activate()
        return self.configure_error


def one_line(error: BaseException) -> str:
    """Return an exception as one line: its type and the first line of its message."""
    text = str(error).strip()
    return f'{type(error).__name__}: {text.splitlines()[0]}' if text else type(error).__name__


def _make_executor(default: str) -> object:
    """
    Return the executor: ``single_threaded`` or rclpy's experimental ``events``.

    ``UNICYCLE_TRACKING_EXECUTOR`` overrides the node's default. Benchmark 3:
    with the EventsExecutor the controller's p99 latency at 1 kHz is 1.02x a
    bare echo node's with no missed cycle, against 4.8x and missed cycles with
    the SingleThreadedExecutor, so the tracking controller uses it.
    """
    if os.environ.get('UNICYCLE_TRACKING_EXECUTOR', default) == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def help_text(name: str, description: str, settings: Sequence[Setting]) -> str:
    """Format the ``--help`` page of a node executable."""
    lines = [f'usage: ros2 run unicycle_tracking {name} [--ros-args -p NAME:=VALUE '
             '--params-file FILE -r FROM:=TO ...]', '', description.strip(), '',
             'parameters (live: can be changed with ros2 param set; on a lifecycle node the '
             'others while it is unconfigured, read at the next configure):']
    for item in settings:
        live = ', live' if item.live else ''
        lines.append(f'  {item.name} (default {item.default!r}{live})')
        lines.append(f'      {item.description}; {allowed(item)}')
    return '\n'.join(lines) + '\n'


def run(name: str, factory: Callable[[], Managed | Sequence[Managed]], description: str,
        settings: Sequence[Setting], argv: Sequence[str] | None = None,
        executor: str = 'single_threaded', until_any: bool = False,
        package_parameters: Callable[[], Collection[str]] = frozenset) -> int:
    """
    Run the node(s) built by ``factory`` until a signal or all are ``finished``.

    Several nodes (the fleet, the stack) share one executor and one DDS
    participant; with ``until_any`` the first finished node ends the run (the
    stack's simulator at its duration, a recorder that failed). A parameter
    given that neither these nodes nor ``package_parameters()`` (the other
    executables' names, asked for only then: it imports them all) declare
    is warned about, once, by the first node. Return the exit code.
    """
    argv = list(sys.argv if argv is None else argv)
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    if '-h' in own or '--help' in own:
        sys.stdout.write(help_text(name, description, settings))
        return 0
    # A signal, or a node that finishes, completes the slice's future: the
    # executor's spin returns at once instead of at the end of the slice.
    stop, wake = threading.Event(), [Future()]

    def wake_up() -> None:
        wake[0].set_result(True)

    nodes: list[Managed] = []
    deadline: list[threading.Timer] = []

    def force_exit(reason: str) -> None:
        for node in nodes:
            try:
                node.emergency_stop()
            except Exception:  # noqa: B902 - the exit must happen whatever a node does
                pass
        print(f'{name}: {reason}: exiting', file=sys.stderr, flush=True)
        os._exit(1)

    def on_signal(*_: object) -> None:
        if stop.is_set():
            force_exit('a second stop signal')
        stop.set()
        wake_up()
        timer = threading.Timer(EXIT_DEADLINE, force_exit,
                                (f'not stopped {EXIT_DEADLINE:g} s after the stop signal',))
        timer.daemon = True
        timer.start()
        deadline.append(timer)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as error:  # unparsable --ros-args
        print(f'{name}: {str(error).splitlines()[0]}', file=sys.stderr, flush=True)
        return 2
    error: ParameterError | StartupError | None = None
    try:
        built = factory()
        nodes.extend(built if isinstance(built, (list, tuple)) else [built])
        for node in nodes:
            if isinstance(node, ManagedLifecycleNode) and node.autostart:
                error = error or node.start()
    except (ParameterError, StartupError) as raised:
        error = raised
    if error is not None:
        print(f'{name}: {error}', file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        return 2 if isinstance(error, ParameterError) else 1
    for line in unknown_parameters(nodes, package_parameters):
        nodes[0].get_logger().warn(line)
    names = [name for node in nodes for name in (node.get_name(),
                                                 node.get_fully_qualified_name())]
    for line in shadowed_overrides(argv, names):
        nodes[0].get_logger().warn(line)
    spinner = _make_executor(executor)
    for node in nodes:
        spinner.add_node(node)
    # What start-up built lives as long as the process: kept out of the
    # garbage collector's generations, a collection no longer walks it.
    gc.freeze()
    crash: str | None = None
    try:
        try:
            for node in nodes:
                node.on_spin()
            done = any if until_any else all
            # Spin until woken, not one event at a time: checking every node
            # between two events cost a fleet of 30 robots 6 % of its core.
            for node in nodes:
                node._on_finish = wake_up
            while not stop.is_set() and not done(n.finished for n in nodes) and rclpy.ok():
                wake[0] = Future()  # one per slice: each spin adds a done-callback to its future
                spinner.spin_until_future_complete(wake[0], timeout_sec=SLICE)
        except Exception as raised:  # noqa: B902 - the nodes still say their last words
            crash = f'stopped by an error in a callback: {one_line(raised)}'
            nodes[0].get_logger().debug(traceback.format_exc())
        # In order, each node drains its backlog, says its last words and
        # leaves the executor: a recorder listed last drains what the others
        # sent on exit, and their timers no longer keep it busy.
        for node in list(nodes):
            try:
                drain_until = time.monotonic() + DRAIN_TIMEOUT
                while crash is None and node.busy() and time.monotonic() < drain_until:
                    spinner.spin_once(timeout_sec=0.05)
                node.on_exit()
            except Exception as raised:  # noqa: B902 - the other nodes still stop
                crash = crash or f'stopped by an error on exit: {one_line(raised)}'
            spinner.remove_node(node)
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        for timer in deadline:
            timer.cancel()
    if crash is not None:
        print(f'{name}: {crash}', file=sys.stderr, flush=True)
        return 1
    failures = [n.failure for n in nodes if n.failure is not None]
    if failures:
        print(f'{name}: {failures[0]}', file=sys.stderr, flush=True)
        return 1
    return 0
