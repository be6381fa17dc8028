# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The parameter reference (``docs/parameters.md``), written from the nodes' settings.

One table per executable: name, type, default, allowed values, when a
change takes effect, description -- each from the one declaration of the
setting (:func:`unicycle_tracking.core.config.settings.setting`), so the
document cannot say what the code does not. ``test_parameter_reference``
fails when the file is stale; write it anew with::

    python -m unicycle_tracking.nodes.parameter_reference --output docs/parameters.md
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
import sys
from typing import Any, Sequence

from unicycle_tracking.core.config.settings import Setting
from unicycle_tracking.ros.parameters import allowed

LIFECYCLE = ('tracking_controller', 'reference_publisher', 'path_follower')


def executables() -> list[tuple[str, str, Sequence[Setting]]]:
    """Return (name, first line of its description, settings) of every node executable."""
    from unicycle_tracking.nodes import (
        fleet, fleet_simulator, path_follower, physics_base, recorder, reference_publisher,
        stack, tracking_controller, unicycle_simulator)
    modules = {'path_follower': path_follower, 'tracking_controller': tracking_controller,
               'reference_publisher': reference_publisher,
               'unicycle_simulator': unicycle_simulator, 'recorder': recorder, 'stack': stack,
               'fleet': fleet, 'fleet_simulator': fleet_simulator, 'physics_base': physics_base}
    return [(name, (module.__doc__ or '').strip().splitlines()[0], module.SETTINGS)
            for name, module in modules.items()]


def _type(value: Any) -> str:
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, (list, tuple)):
        return 'string[]' if value and all(isinstance(v, str) for v in value) else 'double[]'
    return {int: 'int', float: 'double', str: 'string'}[type(value)]


def _value(value: Any) -> str:
    if isinstance(value, float) and math.isnan(value):
        return '`.nan`'
    if isinstance(value, bool):
        return f'`{str(value).lower()}`'
    if isinstance(value, str):
        return f"`'{value}'`" if value else "`''`"
    return f'`{value!r}`'


def _cell(text: str) -> str:
    return text.replace('|', '\\|').replace('\n', ' ')


def markdown() -> str:
    """Return the whole reference as Markdown."""
    lines = ['# Parameters', '',
             'Written from the settings each node declares (`python -m '
             'unicycle_tracking.nodes.parameter_reference --output docs/parameters.md`); '
             '`--help` of each executable and `ros2 param describe` show the same. '
             '**When**: *live* takes effect at once (`ros2 param set`, checked as at start-up, '
             'refused with the reason); *configure* is read at the lifecycle configure '
             'transition (settable while the node is unconfigured); *start-up* is read once.',
             '']
    for name, summary, settings in executables():
        lines += [f'## {name}', '', _cell(summary.split(': ', 1)[-1]), '',
                  '| name | type | default | allowed | when | description |',
                  '|---|---|---|---|---|---|']
        for item in settings:
            when = ('live' if item.live else
                    'configure' if name in LIFECYCLE and item.name != 'autostart' else
                    'start-up')
            lines.append(f'| `{item.name}` | {_type(item.default)} | {_value(item.default)} | '
                         f"{_cell(allowed(item).removeprefix('allowed: '))} | {when} | "
                         f'{_cell(item.description)} |')
        lines.append('')
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Write (or check) the parameter reference; return the exit code."""
    parser = argparse.ArgumentParser(prog='parameter_reference', description=__doc__.strip()
                                     .splitlines()[0])
    parser.add_argument('--output', type=Path, help='file to write (default: standard output)')
    parser.add_argument('--check', action='store_true',
                        help='exit 1 if --output differs from what would be written')
    args = parser.parse_args(argv)
    text = markdown()
    if args.output is None:
        sys.stdout.write(text)
        return 0
    if args.check:
        current = args.output.read_text() if args.output.exists() else ''
        if current != text:
            print(f'parameter_reference: {args.output} is stale', file=sys.stderr)
            return 1
        return 0
    args.output.write_text(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
