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


def finite(value: Any) -> float:
    """Any finite number."""
    number = _number(value)
    if not math.isfinite(number):
        raise ValueError('allowed: a finite number')
    return number


def positive(value: Any) -> float:
    """Accept a finite number > 0."""
    number = _number(value)
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError('allowed: a finite number > 0')
    return number


def non_negative(value: Any) -> float:
    """Accept a finite number >= 0 (0 usually meaning off)."""
    number = _number(value)
    if not (math.isfinite(number) and number >= 0.0):
        raise ValueError('allowed: a finite number >= 0')
    return number


def bounded(low: float, high: float, *, low_open: bool = False) -> Check:
    """Accept a number in [low, high], or (low, high] with ``low_open``."""
    interval = f'{"(" if low_open else "["}{low:g}, {high:g}]'
    message = f'allowed: a number in {interval}'

    def check(value: Any) -> float:
        try:
            number = _number(value)
        except ValueError:
            raise ValueError(message) from None
        if not (low < number <= high if low_open else low <= number <= high):
            raise ValueError(message)
        return number
    check.interval = interval
    return check


def bounded_array(length: int, low: float, high: float, *, low_open: bool = False) -> Check:
    """Accept an array of ``length`` numbers, each in [low, high] (or (low, high])."""
    item = bounded(low, high, low_open=low_open)
    return _array(length, lambda value: _passes(item, value), f'numbers in {item.interval}')


def _passes(check: Check, value: Any) -> bool:
    try:
        check(value)
    except ValueError:
        return False
    return True


def _array(length: int, condition: Callable[[float], bool], what: str) -> Check:
    message = f'allowed: an array of {length} {what}'

    def check(value: Any) -> list[float]:
        if hasattr(value, 'tolist'):
            value = value.tolist()
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            raise ValueError(message)
        try:
            items = [finite(item) for item in value]
        except ValueError:
            raise ValueError(message) from None
        if len(items) != length or not all(condition(item) for item in items):
            raise ValueError(message)
        return items
    return check


def finite_array(length: int) -> Check:
    """Accept an array of ``length`` finite numbers."""
    return _array(length, lambda item: True, 'finite numbers')


def non_negative_array(length: int) -> Check:
    """Accept an array of ``length`` finite numbers >= 0."""
    return _array(length, lambda item: item >= 0.0, 'finite numbers >= 0')


def positive_array(length: int) -> Check:
    """Accept an array of ``length`` finite numbers > 0."""
    return _array(length, lambda item: item > 0.0, 'finite numbers > 0')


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


def integer(value: Any) -> int:
    """Any integer."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError('allowed: an integer')
    return value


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
