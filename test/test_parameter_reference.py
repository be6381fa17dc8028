# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""docs/parameters.md is what the settings say: written from them, never by hand."""

from pathlib import Path

from unicycle_tracking.nodes.parameter_reference import executables, markdown

ROOT = Path(__file__).resolve().parents[1]


def test_the_parameter_reference_is_up_to_date():
    assert (ROOT / 'docs' / 'parameters.md').read_text() == markdown(), (
        'docs/parameters.md is stale: python -m unicycle_tracking.nodes.parameter_reference '
        '--output docs/parameters.md')


def test_every_parameter_of_every_executable_has_its_row():
    text = markdown()
    for name, _, settings in executables():
        section = text.split(f'## {name}\n', 1)[1].split('\n## ', 1)[0]
        for item in settings:
            assert f'| `{item.name}` |' in section, (name, item.name)
