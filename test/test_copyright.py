# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Every source file carries the Apache-2.0 copyright header.

ament_copyright is not published on PyPI, so this is the same check done
directly: a ``Copyright <year> <holder>`` line and the licence line within
the first lines of every Python and shell file of the package.
"""

from pathlib import Path
import re

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEADER_LINES = 5


def source_files():
    folders = ('unicycle_tracking', 'test', 'launch', 'benchmarks', 'tools', '.ci')
    files = [ROOT / 'setup.py']
    for folder in folders:
        files += [p for p in (ROOT / folder).rglob('*') if p.is_file() and (
            p.suffix in ('.py', '.sh') or p.parent.name in ('tools', '.ci'))]
    return sorted(files)


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    missing = []
    for path in source_files():
        head = '\n'.join(path.read_text().splitlines()[:HEADER_LINES])
        if not (re.search(r'Copyright \d{4} \S', head)
                and 'Licensed under the Apache License, Version 2.0' in head):
            missing.append(str(path.relative_to(ROOT)))
    assert source_files() and not missing, f'files without the licence header: {missing}'
