# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The launch files' arguments read once, in Python, inside their ``OpaqueFunction``.

``ros2 launch`` hands every argument over as a string, and a string compared
with ``'true'`` in a ``PythonExpression`` reads ``True`` and ``1`` as false.
Here a boolean is read by launch's own rule, the one ``IfCondition`` and
``UnlessCondition`` apply (:func:`launch.conditions.evaluate_condition_expression`:
stripped and lowercased, ``true`` or ``1`` is true, ``false`` or ``0`` false),
so ``true``, ``True``, ``TRUE`` and ``1`` all mean true, whichever argument
and whichever launch file. Any other boolean, an argument outside its
choices, or a parameter file that is not a file raises
:class:`LaunchArgumentError`; launch prints its one-line message as its one
error line (``Caught exception in launch ...``) and exits 1, having started
nothing.
"""

from __future__ import annotations

import os
from typing import Sequence

from launch import LaunchContext
from launch.conditions import evaluate_condition_expression, InvalidConditionExpressionError
from launch.substitutions import LaunchConfiguration

from unicycle_tracking import Error

BOOLEANS = 'true, false, 1 or 0, in any case'


class LaunchArgumentError(Error, ValueError):
    """A launch argument that cannot be used: ``launch argument 'x': got ..., allowed: ...``."""


def _refused(name: str, value: str, allowed: str) -> LaunchArgumentError:
    return LaunchArgumentError(f'launch argument {name!r}: got {value!r}, allowed: {allowed}')


def text(context: LaunchContext, name: str) -> str:
    """Return the argument ``name`` as given (or its declared default)."""
    return LaunchConfiguration(name).perform(context)


def boolean(context: LaunchContext, name: str) -> bool:
    """Return the argument ``name`` read as launch's conditions read a boolean."""
    try:
        return evaluate_condition_expression(context, [LaunchConfiguration(name)])
    except InvalidConditionExpressionError:
        raise _refused(name, text(context, name), BOOLEANS) from None


def choice(context: LaunchContext, name: str, choices: Sequence[str]) -> str:
    """Return the argument ``name``, one of ``choices``."""
    value = text(context, name)
    if value not in choices:
        raise _refused(name, value, ', '.join(choices))
    return value


def parameter_file(context: LaunchContext, name: str) -> str:
    """Return the argument ``name``: '' (none given) or the path of an existing file."""
    path = text(context, name)
    if path and not os.path.isfile(path):
        raise _refused(name, path, "'' or an existing parameter file")
    return path
