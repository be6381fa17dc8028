# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
stack: one robot's simulated stack -- reference, simulator, controller, recorder -- in one process.

The same node classes as ``reference_publisher``, ``unicycle_simulator``,
``tracking_controller`` and (with ``record``) ``recorder``, sharing one
events executor and one DDS participant, so they speak exactly the separate
executables' topics and take the same parameters (a parameter file's node
sections by node name; ``-p`` values reach every node that declares them;
each executable's ``--help`` lists its own).
In lockstep a step then costs no process switches: benchmark 4 measures
it against the four separate processes.

With ``use_intra_process_comms`` (default true, as in ``fleet``) the
reference samples, the odometry and ground truth, the commands and the
tracking errors go from node to node, the recorder included, without DDS
while nobody outside the process subscribes to them
(:mod:`unicycle_tracking.ros.intra_process`); /clock, /reference_path and
/diagnostics go on DDS as always (rclpy's time source takes /clock from DDS).
A subscriber from outside gets that topic's messages on DDS from its
matching on, as without it. The process ends when the
simulator has simulated its ``duration`` (or on SIGINT / SIGTERM), after the
recorder, stopped last, has finished the bag.
"""

from __future__ import annotations

from dataclasses import dataclass
import sys

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import setting, settings_of
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.nodes.recorder import Recorder
from unicycle_tracking.nodes.reference_publisher import ReferencePublisher
from unicycle_tracking.nodes.tracking_controller import TrackingController
from unicycle_tracking.nodes.unicycle_simulator import UnicycleSimulator
from unicycle_tracking.ros.intra_process import intra_process_setting, LocalTopics
from unicycle_tracking.ros.parameters import declare
from unicycle_tracking.ros.runner import Managed, ManagedNode, run


@dataclass(frozen=True)
class StackConfig:
    """The stack's own parameters (its nodes read theirs)."""

    record: bool = setting(
        False, "also record (the recorder's parameters: output, topics, ...)", validation.boolean)
    use_intra_process_comms: bool = intra_process_setting(
        'the reference samples, odometry, commands and tracking errors')


SETTINGS = settings_of(StackConfig)


class Stack(ManagedNode):
    """The stack's own parameters; it builds the nodes."""

    def __init__(self) -> None:
        super().__init__('stack')
        self.config = declare(self, StackConfig)

    def nodes(self) -> list[Managed]:
        """Return the stack's nodes, the recorder last (its on_exit runs after the others')."""
        local = LocalTopics() if self.config.use_intra_process_comms else None
        nodes: list[Managed] = [ReferencePublisher(local=local), UnicycleSimulator(local),
                                TrackingController(local=local)]
        if self.config.record:
            nodes.append(Recorder(local))
        return nodes


def build() -> list[Managed]:
    """Build the stack node and its nodes."""
    stack = Stack()
    return [stack, *stack.nodes()]


def main(argv: list[str] | None = None) -> int:
    # the first finished node ends the stack: the simulator at its duration
    return run('stack', build, __doc__, SETTINGS, argv, executor='events', until_any=True,
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
