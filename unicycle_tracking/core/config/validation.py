# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Checks of configuration values, each raising ValueError('allowed: ...').

Every check returns the value normalised (ints accepted where floats are
asked for), so a parameter file may write ``1`` for ``1.0``.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

Check = Callable[[Any], Any]


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError('allowed: a number')
    return float(value)


def _interval(low: float, high: float, low_open: bool, high_open: bool = False) -> str:
    return f'{"(" if low_open else "["}{low:g}, {high:g}{")" if high_open else "]"}'


def bounded(low: float, high: float, *, low_open: bool = False, high_open: bool = False
            ) -> Check:
    """Accept a number in [low, high]; ``low_open`` / ``high_open`` leave an end out."""
    message = f'allowed: a number in {_interval(low, high, low_open, high_open)}'

    def check(value: Any) -> float:
        try:
            number = _number(value)
        except ValueError:
            raise ValueError(message) from None
        if not ((low < number if low_open else low <= number)
                and (number < high if high_open else number <= high)):
            raise ValueError(message)
        return number
    return check


def optional_bounded(high: float, low: float = 0.0) -> Check:
    """Accept NaN (off, as diff_drive_controller's limits) or a number in (0 or low, high]."""
    inner = bounded(low, high, low_open=low == 0.0)
    message = f'allowed: NaN (off) or a number in {_interval(low, high, low == 0.0)}'

    def check(value: Any) -> float:
        if isinstance(value, float) and math.isnan(value):
            return value
        try:
            return inner(value)
        except ValueError:
            raise ValueError(message) from None
    return check


def duration_or_forever(high: float) -> Check:
    """Accept -1 (for ever) or a duration in [0, high] (s), as Nav2's failure_tolerance."""
    inner = bounded(0.0, high)
    message = f'allowed: -1 (for ever) or a number in [0, {high:g}]'

    def check(value: Any) -> float:
        try:
            return -1.0 if _number(value) == -1.0 else inner(value)
        except ValueError:
            raise ValueError(message) from None
    return check


def bounded_array(length: int, low: float, high: float, *, low_open: bool = False) -> Check:
    """Accept an array of ``length`` numbers, each in [low, high] (or (low, high])."""
    item = bounded(low, high, low_open=low_open)
    message = (f'allowed: an array of {length} numbers in '
               f'{_interval(low, high, low_open)}')

    def check(value: Any) -> list[float]:
        if hasattr(value, 'tolist'):
            value = value.tolist()
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            raise ValueError(message)
        try:
            items = [item(entry) for entry in value]
        except ValueError:
            raise ValueError(message) from None
        if len(items) != length:
            raise ValueError(message)
        return items
    return check


def one_of(choices: Sequence[str]) -> Check:
    """One of the given strings."""
    def check(value: Any) -> str:
        if value not in choices:
            raise ValueError(f'allowed: {", ".join(choices)}')
        return value
    return check


def boolean(value: Any) -> bool:
    """Accept true or false."""
    if not isinstance(value, bool):
        raise ValueError('allowed: true or false')
    return value


def text(value: Any) -> str:
    """Any non-empty string."""
    if not isinstance(value, str) or not value:
        raise ValueError('allowed: a non-empty string')
    return value


def optional_text(value: Any) -> str:
    """Any string, empty meaning none."""
    if not isinstance(value, str):
        raise ValueError('allowed: a string')
    return value


def text_array(value: Any) -> list[str]:
    """Accept an array of non-empty strings."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or not all(
            isinstance(item, str) and item for item in value):
        raise ValueError('allowed: an array of non-empty strings')
    return list(value)


def optional_text_array(value: Any) -> list[str]:
    """Accept an array of strings, dropping empty ones (an empty list is written [''])."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or not all(
            isinstance(item, str) for item in value):
        raise ValueError('allowed: an array of strings')
    return [item for item in value if item]


def bounded_integer(low: int, high: int) -> Check:
    """Accept an integer in [low, high]."""
    message = f'allowed: an integer in [{low}, {high}]'

    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise ValueError(message)
        return value
    return check


def direction(value: Any) -> int:
    """+1 (anticlockwise) or -1 (clockwise)."""
    if isinstance(value, bool) or value not in (1, -1):
        raise ValueError('allowed: 1 (anticlockwise) or -1 (clockwise)')
    return int(value)
