# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
replay: publish a bag's messages on their topics with their recorded timing.

    replay BAG [--rate R] [--clock] [--topics T ...] [--loop] [--ros-args -r FROM:=TO ...]

Messages are published serialized, byte for byte, each after the recorded
gap since the previous one divided by ``--rate``, with the QoS its topic was
recorded with (so a latched path stays latched). ``--clock`` also publishes
``/clock`` from the recorded receive times (``/clock`` itself is then not
replayed), so nodes with ``use_sim_time`` follow the bag. ``--loop`` starts
over at the end: time goes backwards, which the controller treats as a
reset. Topics can be remapped like any node's (``-r /odom:=/robot1/odom``).
A corrupt or truncated bag gets one error line and exit code 1.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time
from typing import Sequence

from rclpy.duration import Duration
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock

from unicycle_tracking.bag.reader import Bag, BagError, RawMessage
from unicycle_tracking.nodes.parameter_names import package_parameter_names
from unicycle_tracking.ros.cdr import encode_clock
from unicycle_tracking.ros.messages import message_class, qos_from_dict
from unicycle_tracking.ros.runner import ManagedNode, run, StartupError


REPLAY_DEPTH = 1000  # writer history: a slow subscriber must not lose messages
ACK_TIMEOUT = 10.0  # s to wait for subscribers to acknowledge at the end


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='replay', description=__doc__.strip().split('\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('bag', type=Path, help='rosbag2 bag directory')
    parser.add_argument('--rate', type=float, default=1.0, help='speed-up of the playback')
    parser.add_argument('--clock', action='store_true', help='publish /clock from the bag')
    parser.add_argument('--topics', nargs='+', default=None, help='replay only these topics')
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    parser.add_argument('--start-delay', type=float, default=1.0,
                        help='wall seconds to wait for subscribers before the first message '
                             '(playback starts earlier once every topic has one)')
    return parser


class Replay(ManagedNode):
    """Publish the messages of a bag, paced by their receive times."""

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__('replay')
        self.args = args
        with Bag(args.bag) as bag:
            topics = {name: t for name, t in bag.topics.items()
                      if (args.topics is None or name in args.topics)
                      and not (args.clock and name == '/clock')}
            missing = set(args.topics or ()) - set(bag.topics)
            if missing:
                raise BagError(f'bag {args.bag} has no topic {", ".join(sorted(missing))}')
            self.messages: list[RawMessage] = list(bag.raw_messages(topics))
        self.topic_publishers = {}
        for name, topic in topics.items():
            profiles = topic.offered_qos_profiles
            qos = qos_from_dict(profiles[0]) if profiles else QoSProfile(depth=10)
            qos.depth = max(qos.depth, REPLAY_DEPTH)
            self.topic_publishers[name] = self.create_publisher(
                message_class(topic.msgtype), name, qos)
        self.clock_publisher = self.create_publisher(Clock, '/clock', 10) if args.clock else None
        self.index = 0
        self.origin_wall: float | None = None
        self.give_up_waiting = time.monotonic() + args.start_delay
        self.create_timer(0.001, self.publish_due)

    def ready(self) -> bool:
        """Return True once every topic has a subscriber or the start delay is over."""
        if self.origin_wall is None:
            now = time.monotonic()
            if now >= self.give_up_waiting or all(
                    p.get_subscription_count() > 0 for p in self.all_publishers()):
                self.origin_wall = now
        return self.origin_wall is not None

    def publish_due(self) -> None:
        """Publish every message whose (scaled) time has come."""
        if not self.messages:
            self.finished = True
            return
        if not self.ready():
            return
        start = self.messages[0].log_time_ns
        now = time.monotonic()
        while self.index < len(self.messages):
            message = self.messages[self.index]
            due = self.origin_wall + (message.log_time_ns - start) * 1e-9 / self.args.rate
            if due > now:
                return
            if self.clock_publisher is not None:
                self.clock_publisher.publish(encode_clock(message.log_time_ns))
            self.topic_publishers[message.topic].publish(message.data)
            self.index += 1
        if self.args.loop:
            self.index = 0
            self.origin_wall = now
        else:
            self.finished = True

    def all_publishers(self) -> list:
        """Return the publishers of the replayed topics and of /clock."""
        extra = [self.clock_publisher] if self.clock_publisher is not None else []
        return [*self.topic_publishers.values(), *extra]

    def on_exit(self) -> None:
        """Wait until reliable subscribers have every message (a fast replay outruns them)."""
        for publisher in self.all_publishers():
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    args = build_parser().parse_args(own)
    if not args.rate > 0.0:
        build_parser().error('--rate must be positive')

    def factory() -> Replay:
        try:
            return Replay(args)
        except (BagError, ValueError) as error:
            raise StartupError(str(error)) from None

    return run('replay', factory, __doc__, (), [argv[0], *argv[len(own) + 1:]],
               package_parameters=package_parameter_names)


if __name__ == '__main__':
    sys.exit(main())
