# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Typed configuration: a frozen dataclass whose fields are the settings.

A field made with :func:`setting` is one setting, declared once: its name is
the parameter's name, its default gives the type, and its metadata holds
the description, the check (:mod:`core.validation`: it returns the value,
or raises ValueError saying what is allowed) and whether it may change
while running (``live``). A node's configuration is such a dataclass; a
controller's gains are fields of the same kind (``controllers.base.gain``),
declared under the controller's name (``kanayama.k_x``).

:func:`settings_of` lists a class's settings (for the ROS layer, which
declares them as parameters with descriptors, and for ``--help``);
:func:`from_values` builds the typed object from values by parameter name,
after checking each, so a node reads ``config.rate_hz`` where it once read
``params['rate_hz']``: the name is written once, in the field, and a
misspelt use is found by a type checker (or fails at its first use) instead
of reading a key nobody declared.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, TypeVar

from unicycle_tracking.core.config.validation import Check

Config = TypeVar('Config')
_KEY = 'setting'


@dataclasses.dataclass(frozen=True)
class Setting:
    """One setting: parameter name, default, description, check, live."""

    name: str
    default: Any
    description: str
    check: Check
    live: bool = False


def setting(default: Any, description: str, check: Check, *, live: bool = False) -> Any:
    """Declare a configuration field (a list default is copied for each instance)."""
    metadata = {_KEY: (description, check, live)}
    if isinstance(default, list):
        return dataclasses.field(default_factory=lambda: list(default), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def settings_of(cls: type, prefix: str = '') -> tuple[Setting, ...]:
    """Return the settings of a configuration class, in declaration order."""
    return tuple(
        Setting(prefix + f.name,
                f.default_factory() if f.default is dataclasses.MISSING else f.default,
                *f.metadata[_KEY])
        for f in dataclasses.fields(cls) if _KEY in f.metadata)


def from_values(cls: type[Config], values: Mapping[str, Any], prefix: str = '',
                **others: Any) -> Config:
    """
    Return ``cls`` built from checked values by parameter name (``prefix`` + field).

    ``others`` gives the fields that are not settings. ValueError names the
    parameter and what is allowed, on the first value its check refuses.
    """
    checked = {item.name[len(prefix):]: checked_value(item, values[item.name])
               for item in settings_of(cls, prefix)}
    return cls(**checked, **others)


def checked_value(item: Setting, value: Any) -> Any:
    """Return ``value`` as ``item``'s check normalises it; ValueError in one line naming it."""
    if isinstance(value, tuple) or hasattr(value, 'tolist'):  # a sequence rclpy hands over
        value = value.tolist() if hasattr(value, 'tolist') else list(value)
    try:
        return item.check(value)
    except ValueError as error:
        raise ValueError(f"parameter '{item.name}': got {value!r}, {error}") from None
