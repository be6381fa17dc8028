# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Parameters declared from specs, with descriptors, checked at start and live.

A :class:`ParameterSpec` names a parameter, its default (which gives its
type), a description and a check from :mod:`core.validation`. Values are
read through the checks at start-up: the first bad one raises
:class:`ParameterError`, which the runner prints as one line and exits 2.
Specs marked ``live`` may be changed with ``ros2 param set``; the others are
read-only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable, Sequence

from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from unicycle_tracking.core.validation import Check

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


class ParameterError(ValueError):
    """A parameter value that cannot be used; the message is one line."""


@dataclass(frozen=True)
class ParameterSpec:
    """A parameter: name, default, description, check and whether it is live."""

    name: str
    default: Any
    description: str
    check: Check
    live: bool = False

    @property
    def descriptor(self) -> ParameterDescriptor:
        """Return the descriptor ``ros2 param describe`` shows."""
        if isinstance(self.default, (list, tuple)) and all(
                isinstance(item, str) for item in self.default):
            kind = ParameterType.PARAMETER_STRING_ARRAY
        elif isinstance(self.default, (list, tuple)):
            kind = ParameterType.PARAMETER_DOUBLE_ARRAY
        else:
            kind = _TYPES[type(self.default)]
        # Declared dynamically typed so that `1` is as good as `1.0` in a
        # parameter file and a wrong type gets the same one-line complaint as a
        # wrong value: the check enforces the type.
        return ParameterDescriptor(
            name=self.name, type=kind, description=self.description,
            additional_constraints=_allowed(self), read_only=not self.live,
            dynamic_typing=True)


def _allowed(spec: ParameterSpec) -> str:
    try:
        spec.check(object())
    except ValueError as error:
        return str(error)
    return ''


def problem(name: str, value: Any, error: Exception) -> str:
    """Format a one-line complaint about a parameter value."""
    return f"parameter '{name}': got {value!r}, {error}"


def declare(node: Node, specs: Iterable[ParameterSpec]) -> dict[str, Any]:
    """Declare the specs on ``node``; return their checked values by name."""
    specs = list(specs)
    declare_only(node, specs)
    return read_declared(node, specs)


def declare_only(node: Node, specs: Iterable[ParameterSpec]) -> None:
    """Declare the specs on ``node`` (a lifecycle node reads them at configure)."""
    for spec in specs:
        try:
            node.declare_parameter(spec.name, spec.default, spec.descriptor)
        except ParameterException as error:
            raise ParameterError(f"parameter '{spec.name}': {error}") from None


def read_declared(node: Node, specs: Iterable[ParameterSpec]) -> dict[str, Any]:
    """Return the checked values of declared specs by name; ParameterError on the first bad one."""
    return {spec.name: read(spec, node.get_parameter(spec.name).value) for spec in specs}


def read(spec: ParameterSpec, value: Any) -> Any:
    """Check one value against its spec; ParameterError on failure."""
    if isinstance(value, tuple):
        value = list(value)
    try:
        return spec.check(value)
    except ValueError as error:
        raise ParameterError(problem(spec.name, _plain(value), error)) from None


def _plain(value: Any) -> Any:
    return value.tolist() if hasattr(value, 'tolist') else value


def live_update_callback(specs: Sequence[ParameterSpec], current: dict[str, Any],
                         apply: Callable[[dict[str, Any]], None]
                         ) -> Callable[[list[Parameter]], SetParametersResult]:
    """
    Build an on-set-parameters callback.

    It checks each changed value, then calls ``apply`` with all values as
    they would be; ``apply`` raises ValueError to refuse the whole change
    (the old values stay in force) or takes the new configuration.
    """
    by_name = {spec.name: spec for spec in specs}

    def callback(parameters: list[Parameter]) -> SetParametersResult:
        candidate = dict(current)
        for parameter in parameters:
            spec = by_name.get(parameter.name)
            if spec is None:
                continue  # e.g. use_sim_time, handled by rclpy
            try:
                candidate[spec.name] = read(spec, parameter.value)
            except ParameterError as error:
                return SetParametersResult(successful=False, reason=str(error))
        try:
            apply(candidate)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        current.update(candidate)
        return SetParametersResult(successful=True)

    return callback
