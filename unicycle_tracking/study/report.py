# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""Metrics tables as Markdown and CSV."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Mapping, Sequence


def _cell(value: object) -> str:
    return f'{value:.4g}' if isinstance(value, float) else str(value)


def markdown_table(rows: Sequence[Mapping[str, object]]) -> str:
    """Render rows (same keys, in order) as a GitHub Markdown table."""
    if not rows:
        return ''
    keys = list(rows[0])
    lines = ['| ' + ' | '.join(keys) + ' |', '|' + '---|' * len(keys)]
    lines += ['| ' + ' | '.join(_cell(row[k]) for k in keys) + ' |' for row in rows]
    return '\n'.join(lines) + '\n'


def write_tables(rows: Sequence[Mapping[str, object]], stem: Path) -> tuple[Path, Path]:
    """Write ``stem.md`` and ``stem.csv``; return both paths."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    md_path, csv_path = stem.with_suffix('.md'), stem.with_suffix('.csv')
    md_path.write_text(markdown_table(rows))
    with csv_path.open('w', newline='') as handle:
        if rows:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return md_path, csv_path
